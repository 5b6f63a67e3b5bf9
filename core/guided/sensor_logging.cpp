#include "core/guided/sensor_logging.hpp"

#include <algorithm>
#include <cmath>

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

Result<SensorLogging> SensorLogging::start(const std::string& address, double timeout_s) {
  return start(address, ble::makeTransport(), timeout_s);
}

Result<SensorLogging> SensorLogging::start(const std::string& address, std::unique_ptr<ble::Transport> transport,
                                           double timeout_s) {
  if (!transport)
    return std::unexpected(deviceError(address,
                                       "Bluetooth LE is not available in this build (Qt Bluetooth missing): start the "
                                       "sensor's recording by hand, or choose the source without an address"));
  SensorLogging s(address, std::make_unique<ble::Sensor>(std::move(transport)));
  if (auto c = s.m_sensor->connect(address, timeout_s); !c) {
    Error e = c.error();
    e.message = "Starting the sensor's recording: " + e.message;
    return std::unexpected(std::move(e));
  }
  const auto state = s.m_sensor->state().state;
  if (state == ble::OperationState::Logging) {
    s.m_already = true;
    s.m_state = State::Logging;
    return s;
  }
  if (state == ble::OperationState::Streaming) {
    if (auto r = s.m_sensor->stopStreaming(); !r) return std::unexpected(r.error());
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
  for (int i = 0; i < slices; ++i) {
    auto r = m_sensor->read(kSlice_s);
    if (!r) return std::unexpected(deviceError(m_address, prefixed("waiting for the sensor to confirm " + cmd, r.error())));
    const auto& st = m_sensor->state();
    if (st.error_code != 0)
      return std::unexpected(deviceError(m_address, "the sensor refused " + cmd + ": " + sensorErrorText(st.error_code)));
    if (st.state == want) return {};
  }
  // No notification said so: read the state itself.
  auto bytes = m_sensor->transport().read(ble::kConfigurationService, ble::kSystemStateCharacteristic, timeout_s);
  if (!bytes) return std::unexpected(deviceError(m_address, prefixed("reading its state after " + cmd, bytes.error())));
  auto st = ble::parseSystemState(*bytes);
  if (!st) return std::unexpected(deviceError(m_address, prefixed("reading its state after " + cmd, st.error())));
  if (st->error_code != 0)
    return std::unexpected(deviceError(m_address, "the sensor refused " + cmd + ": " + sensorErrorText(st->error_code)));
  if (st->state == want) return {};
  char secs[32];
  std::snprintf(secs, sizeof secs, "%.1f", timeout_s);
  return std::unexpected(deviceError(m_address, "the sensor did not confirm " + cmd + " within " + secs + " s (it reports " +
                                                    std::string(ble::toString(st->state)) + ")"));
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
    case State::Logging: return who + " records to its flash (" + m_sensor->config().describe() + ")";
    case State::Lost: return who + ": Bluetooth link lost, it keeps recording on its own";
    case State::Stopped: return who + ": recording stopped";
    case State::Failed: return who + ": stopped recording on its own";
  }
  return who;
}

}  // namespace gimballab::core::guided
