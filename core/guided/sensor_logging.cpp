#include "core/guided/sensor_logging.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

namespace gimballab::core::guided {

namespace ble = io::nilspod_ble;

namespace {

/// Notifications are read in slices of this length while a command is being confirmed.
constexpr double kSlice_s = 0.1;

Error deviceError(const std::string& address, std::string what) {
  return Error{"ble " + address + ": " + std::move(what), ErrorKind::Device, Where{address, std::nullopt, "logging", {}}};
}

std::string prefixed(const std::string& what, const Error& e) { return what + ": " + e.message; }

}  // namespace

std::string sensorErrorText(int code) {
  switch (code) {
    case 0: return {};
    case 1: return "unknown command";
    case 2: return "not possible in its present state";
    case 3: return "invalid argument";
    case 4: return "no memory (the flash is full)";
    case 5: return "too many sessions on the flash";
    default: return "error code " + std::to_string(code);
  }
}

SensorLogging::SensorLogging(std::string address, std::unique_ptr<ble::Sensor> sensor)
    : m_address(std::move(address)), m_sensor(std::move(sensor)) {}
SensorLogging::SensorLogging(SensorLogging&&) noexcept = default;
SensorLogging& SensorLogging::operator=(SensorLogging&&) noexcept = default;
SensorLogging::~SensorLogging() = default;

double SensorLogging::systemClock() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

Result<SensorLogging> SensorLogging::start(const std::string& address, double timeout_s, Clock clock) {
  return start(address, ble::makeTransport(), timeout_s, std::move(clock));
}

void SensorLogging::takeSensorNotes() {
  for (const auto& w : m_sensor->notes())
    if (std::find(m_notes.begin(), m_notes.end(), w.message) == m_notes.end()) m_notes.push_back(w.message);
}

Result<SensorLogging> SensorLogging::start(const std::string& address, std::unique_ptr<ble::Transport> transport,
                                           double timeout_s, Clock clock) {
  if (!transport)
    return std::unexpected(deviceError(address,
                                       "Bluetooth LE is not available in this build (Qt Bluetooth missing): start the "
                                       "sensor's recording by hand, or choose the source without an address"));
  SensorLogging s(address, std::make_unique<ble::Sensor>(std::move(transport)));
  s.m_sensor->setSavingConfigTimeout(timeout_s);
  if (auto c = s.m_sensor->connect(address, timeout_s); !c) {
    Error e = c.error();
    e.message = "Starting the sensor's recording: " + e.message;
    return std::unexpected(std::move(e));
  }
  s.takeSensorNotes();
  // The error code read on connect is not looked at: it answers an earlier command (sensors
  // report 2, invalid state, on every connect). Saving its configuration is waited out.
  if (auto r = s.m_sensor->waitWhileSavingConfig(timeout_s); !r) {
    s.m_sensor->disconnect();
    return std::unexpected(r.error());
  }
  const auto state = s.m_sensor->state().state;
  if (state == ble::OperationState::Logging) {
    s.m_already = true;
    s.m_state = State::Logging;
    return s;
  }
  if (state == ble::OperationState::Streaming) {
    if (auto r = s.m_sensor->stopStreaming(); !r) {
      s.m_sensor->disconnect();
      return std::unexpected(r.error());
    }
    if (auto r = s.awaitState(ble::OperationState::Idle, ble::Command::StopStreaming, timeout_s); !r) {
      s.m_sensor->disconnect();
      return std::unexpected(r.error());
    }
  } else if (state != ble::OperationState::Idle) {
    s.m_sensor->disconnect();
    return fail(ErrorKind::State,
                "ble " + address + ": the sensor is busy (" + std::string(ble::toString(state)) +
                    "); wait until it is idle, then start the session again",
                {address, {}, "logging", {}});
  }
  // The sensor's clock (UTC) before its recording starts: the file's start time is on it.
  const double now = clock ? clock() : systemClock();
  if (auto r = s.m_sensor->setClock(now); !r) {
    s.m_clockProblem = r.error().message;
    s.m_notes.push_back("The sensor's clock was not set (" + r.error().message +
                        "): the start time in its file may not match the step log.");
  } else {
    s.m_clockSet = static_cast<std::uint32_t>(std::floor(now));
    // A sensor that saves after the write says so in its state; the command then waits.
    (void)s.m_sensor->readState(timeout_s);
  }
  if (auto r = s.m_sensor->startLogging(); !r) {
    s.m_sensor->disconnect();
    return std::unexpected(r.error());
  }
  if (auto r = s.awaitState(ble::OperationState::Logging, ble::Command::StartLogging, timeout_s); !r) {
    s.m_sensor->disconnect();
    return std::unexpected(r.error());
  }
  s.m_state = State::Logging;
  return s;
}

Result<void> SensorLogging::awaitState(ble::OperationState want, ble::Command sent, double timeout_s) {
  const int slices = std::max(1, static_cast<int>(std::ceil(timeout_s / kSlice_s)));
  const std::string cmd(ble::toString(sent));
  // Only a system state received after the command answers it.
  const std::int64_t before = m_sensor->stateUpdates();
  bool invalidState = false;
  const auto noteInvalidState = [&] {
    if (invalidState) return;
    invalidState = true;
    m_notes.push_back("The sensor answered " + cmd + " with error code 2 (" + sensorErrorText(ble::kInvalidState) +
                      "); not taken as a refusal, its state decides.");
  };
  for (int i = 0; i < slices; ++i) {
    auto r = m_sensor->read(kSlice_s);
    if (!r) return std::unexpected(deviceError(m_address, prefixed("waiting for the sensor to confirm " + cmd, r.error())));
    if (m_sensor->stateUpdates() == before) continue;
    const auto& st = m_sensor->state();
    if (st.error_code == ble::kInvalidState) noteInvalidState();
    if (st.state == want) return {};
    if (st.error_code != ble::kSuccess && st.error_code != ble::kInvalidState)
      return std::unexpected(deviceError(m_address, "the sensor refused " + cmd + ": " + sensorErrorText(st.error_code)));
  }
  // No notification said so: read the state itself.
  auto st = m_sensor->readState(timeout_s);
  if (!st) return std::unexpected(deviceError(m_address, prefixed("reading its state after " + cmd, st.error())));
  if (st->error_code == ble::kInvalidState) noteInvalidState();
  if (st->state == want) return {};
  if (st->error_code != ble::kSuccess && st->error_code != ble::kInvalidState)
    return std::unexpected(deviceError(m_address, "the sensor refused " + cmd + ": " + sensorErrorText(st->error_code)));
  char secs[32];
  std::snprintf(secs, sizeof secs, "%.1f", timeout_s);
  return std::unexpected(deviceError(m_address, "the sensor did not confirm " + cmd + " within " + secs + " s (it reports " +
                                                    std::string(ble::toString(st->state)) +
                                                    (invalidState ? ", error code 2: " + sensorErrorText(ble::kInvalidState) : "") +
                                                    ")"));
}

Result<void> SensorLogging::poll() {
  if (m_state != State::Logging) return {};
  const bool lost = !m_sensor->transport().connected() || !m_sensor->read(0.0).has_value();
  if (lost) {
    m_state = State::Lost;
    return std::unexpected(deviceError(m_address,
                                       "the Bluetooth link to the sensor was lost; it keeps recording on its own. Carry "
                                       "on with the steps: its recording is stopped over Bluetooth at the end when it "
                                       "is back in range, else stop it by hand"));
  }
  const auto& st = m_sensor->state();
  if (st.state != ble::OperationState::Logging) {
    m_state = State::Failed;
    const std::string why = st.error_code != 0 ? ", " + sensorErrorText(st.error_code) : std::string();
    return std::unexpected(deviceError(m_address, "the sensor stopped recording on its own (it reports " +
                                                      std::string(ble::toString(st.state)) + why +
                                                      "); the steps from now on are not in its file"));
  }
  return {};
}

Result<void> SensorLogging::stop(double timeout_s) {
  if (m_state == State::Stopped) return {};
  if (m_state == State::Failed) {
    m_sensor->disconnect();
    m_state = State::Stopped;
    return {};
  }
  const auto byHand = [&](const Error& e) {
    m_sensor->disconnect();
    return std::unexpected(deviceError(
        m_address, prefixed("stopping the sensor's recording", e) + "; stop it by hand (its button or the NilsPod app)"));
  };
  if (m_state == State::Lost || !m_sensor->transport().connected()) {
    m_state = State::Lost;
    auto c = m_sensor->connect(m_address, timeout_s);
    if (!c) return byHand(c.error());
    if (auto r = m_sensor->waitWhileSavingConfig(timeout_s); !r) return byHand(r.error());
    if (m_sensor->state().state != ble::OperationState::Logging) {
      m_sensor->disconnect();
      m_state = State::Stopped;
      return {};  // it stopped while away; nothing left to stop
    }
    m_state = State::Logging;
  }
  if (auto r = m_sensor->stopLogging(); !r) return byHand(r.error());
  if (auto r = awaitState(ble::OperationState::Idle, ble::Command::StopLogging, timeout_s); !r) return byHand(r.error());
  m_sensor->disconnect();
  m_state = State::Stopped;
  return {};
}

std::string SensorLogging::describe() const {
  const std::string who = "NilsPod " + m_address;
  switch (m_state) {
    case State::Logging:
      return who + " records to its flash (" + m_sensor->config().describe() + ")" +
             (m_clockSet || m_already ? std::string() : "; its clock was not set (" + m_clockProblem + ")");
    case State::Lost: return who + ": Bluetooth link lost, it keeps recording on its own";
    case State::Stopped: return who + ": recording stopped";
    case State::Failed: return who + ": stopped recording on its own";
  }
  return who;
}

}  // namespace gimballab::core::guided
