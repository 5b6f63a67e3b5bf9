#include "core/io/nilspod_ble_transport.hpp"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <mutex>

namespace gimballab::core::io::nilspod_ble {

namespace {

std::mutex g_factoryMutex;
TransportFactory g_factory;

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

bool same(std::string_view a, std::string_view b) { return lower(a) == lower(b); }

Error deviceError(const std::string& address, std::string what, std::string field = {}) {
  return Error{"ble " + address + ": " + std::move(what), ErrorKind::Device, Where{address, std::nullopt, std::move(field), {}}};
}

std::int16_t counts(double v) { return static_cast<std::int16_t>(std::clamp(std::lround(v), -32768L, 32767L)); }

/// Notifications are read in slices of this length while waiting for a state.
constexpr double kSlice_s = 0.1;

std::string seconds(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f", s);
  return buf;
}

/// The end of a wait: `timeout_s` of wall time, or as many slices without any notification
/// (a transport whose wait() returns at once ends as soon as a quiet one would).
class Deadline {
 public:
  explicit Deadline(double timeout_s) : m_timeout_s(timeout_s), m_start(std::chrono::steady_clock::now()) {}
  void slice(std::size_t notifications) {
    if (notifications == 0) ++m_quiet;
  }
  bool over() const {
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - m_start).count();
    return elapsed >= m_timeout_s || static_cast<double>(m_quiet) * kSlice_s >= m_timeout_s;
  }

 private:
  double m_timeout_s;
  std::chrono::steady_clock::time_point m_start;
  int m_quiet = 0;
};

}  // namespace

Transport::~Transport() = default;

void setTransportFactory(TransportFactory f) {
  std::lock_guard lock(g_factoryMutex);
  g_factory = std::move(f);
}

std::unique_ptr<Transport> makeTransport() {
  std::lock_guard lock(g_factoryMutex);
  return g_factory ? g_factory() : nullptr;
}

bool transportAvailable() {
  std::lock_guard lock(g_factoryMutex);
  return static_cast<bool>(g_factory);
}

// ---------------------------------------------------------------------------------------------
// Sensor

Sensor::Sensor(std::unique_ptr<Transport> transport) : m_transport(std::move(transport)) {}

Recording Sensor::emptyChunk() const {
  Recording out;
  out.format = "nilspod-ble";
  out.rate_hz = m_config.rate_hz;
  out.units = {"m/s^2", "rad/s"};
  out.metadata["device"] = "NilsPod " + m_address;
  if (m_firmware) out.metadata["firmware"] = m_firmware->text();
  return out;
}

Result<SensorConfig> Sensor::connect(const std::string& address, double timeout_s) {
  m_address = address;
  m_notes.clear();
  m_notesPending = false;
  m_firmware.reset();
  m_stateUpdates = 0;
  m_pending = Recording{};
  if (!m_transport) return std::unexpected(deviceError(address, "Bluetooth LE is not available (no transport)"));
  if (auto r = m_transport->connect(address, timeout_s); !r) return std::unexpected(r.error());
  const auto svc = m_transport->services();
  const auto offers = [&](std::string_view want) {
    return std::any_of(svc.begin(), svc.end(), [&](const std::string& s) { return same(s, want); });
  };
  for (const auto want : {kStreamingService, kConfigurationService})
    if (!offers(want)) {
      m_transport->disconnect();
      return std::unexpected(deviceError(address, "is no NilsPod: service " + std::string(want) + " is missing", "service"));
    }
  auto named = [&](Error e, const char* what) {
    e.message = "ble " + address + ": reading the " + what + ": " + e.message;
    if (e.where.file.empty()) e.where.file = address;
    return e;
  };
  const auto note = [&](WarningKind kind, std::string text) {
    m_notes.emplace_back(kind, "ble " + address + ": " + std::move(text), Where{address, std::nullopt, "ble", {}});
  };
  // The firmware revision decides the layout of the sensor configuration.
  std::string fwProblem;
  if (offers(kDeviceInformationService)) {
    auto fw = m_transport->read(kDeviceInformationService, kFirmwareRevisionCharacteristic, timeout_s);
    if (!fw) {
      fwProblem = fw.error().message;
    } else if (auto v = parseFirmwareRevision(*fw); !v) {
      fwProblem = v.error().message;
    } else {
      m_firmware = *v;
    }
  } else {
    fwProblem = "no Device Information service";
  }
  SensorConfig c;
  auto cfg = m_transport->read(kConfigurationService, kSensorConfigCharacteristic, timeout_s);
  if (!cfg) return std::unexpected(named(cfg.error(), "sensor configuration"));
  // Without a firmware revision the length tells: 3 bytes have no range byte.
  const ConfigLayout layout = m_firmware ? configLayout(*m_firmware)
                                         : cfg->size() >= 4 ? ConfigLayout::WithRanges : ConfigLayout::WithoutRanges;
  if (auto r = parseSensorConfig(*cfg, c, layout); !r) return std::unexpected(named(r.error(), "sensor configuration"));
  if (!m_firmware)
    note(WarningKind::Metadata, "the firmware revision could not be read (" + fwProblem + "); the sensor configuration is read " +
                                    (layout == ConfigLayout::WithRanges ? "with" : "without") + " a range byte, as its " +
                                    std::to_string(cfg->size()) + " bytes say");
  if (!c.ranges_reported)
    note(WarningKind::Units, (m_firmware ? "firmware " + m_firmware->text() + " (before 0.16.0)" : std::string("the firmware")) +
                                 " does not report the sensor's ranges: +-16 g and +-2000 deg/s assumed (the firmware's "
                                 "defaults); samples of a sensor set to other ranges are scaled wrong");
  auto rate = m_transport->read(kConfigurationService, kSamplingRateCharacteristic, timeout_s);
  if (!rate) return std::unexpected(named(rate.error(), "sampling rate"));
  auto hz = parseSamplingRate(*rate);
  if (!hz) return std::unexpected(named(hz.error(), "sampling rate"));
  c.rate_hz = *hz;
  auto state = m_transport->read(kConfigurationService, kSystemStateCharacteristic, timeout_s);
  if (!state) return std::unexpected(named(state.error(), "system state"));
  auto st = parseSystemState(*state);
  if (!st) return std::unexpected(named(st.error(), "system state"));
  // The error code read here answers an earlier command, if any: sensors report 2 (invalid
  // state) right after a connect. It refuses nothing of this connection.
  m_state = *st;
  // A larger MTU after the reads and before the notifications are enabled.
  if (auto m = m_transport->requestMtu(kRequestedMtu, timeout_s))
    m_mtu = *m;
  else
    m_mtu = m_transport->mtu();
  if (m_mtu < kDefaultMtu) m_mtu = kDefaultMtu;
  m_decoder = PacketDecoder(c);
  m_decoder.setNotificationLimit(static_cast<std::size_t>(notificationPayload(m_mtu)));
  if (m_decoder.reassembling())
    note(WarningKind::Other, std::to_string(c.sample_size) + "-byte samples do not fit one notification at ATT MTU " +
                                 std::to_string(m_mtu) + " (at most " + std::to_string(notificationPayload(m_mtu)) +
                                 " bytes): samples sent in pieces are joined again; a sensor that does not split them "
                                 "sends none, then enable fewer sensors or use a link with a larger MTU");
  if (auto r = m_transport->subscribe(kStreamingService, kStreamingCharacteristic); !r) return std::unexpected(r.error());
  if (auto r = m_transport->subscribe(kConfigurationService, kSystemStateCharacteristic); !r) return std::unexpected(r.error());
  m_config = c;
  m_notesPending = !m_notes.empty();
  return c;
}

Result<void> Sensor::send(Command c) {
  if (!m_transport || !m_transport->connected())
    return fail(ErrorKind::State, "ble " + m_address + ": not connected (" + std::string(toString(c)) + ")", {m_address, {}, {}, {}});
  if (auto w = waitWhileSavingConfig(m_savingTimeout_s); !w) {
    Error e = w.error();
    e.message += " (" + std::string(toString(c)) + " not sent)";
    return std::unexpected(std::move(e));
  }
  return m_transport->write(kStreamingService, kCommandCharacteristic, commandBytes(c));
}

Result<void> Sensor::startStreaming() {
  m_decoder.restart();
  return send(Command::StartStreaming);
}
Result<void> Sensor::stopStreaming() { return send(Command::StopStreaming); }
Result<void> Sensor::startLogging() { return send(Command::StartLogging); }
Result<void> Sensor::stopLogging() { return send(Command::StopLogging); }

Result<void> Sensor::setClock(double unix_s) {
  if (!m_transport || !m_transport->connected())
    return fail(ErrorKind::State, "ble " + m_address + ": not connected (setting the clock)", {m_address, {}, {}, {}});
  if (!std::isfinite(unix_s) || unix_s < 0.0 || unix_s >= 4294967296.0)
    return fail(ErrorKind::Usage, "ble " + m_address + ": the time " + std::to_string(unix_s) + " s is no 32-bit Unix time",
                {m_address, {}, "date_time", {}});
  if (auto w = waitWhileSavingConfig(m_savingTimeout_s); !w) return w;
  return m_transport->write(kConfigurationService, kDateTimeCharacteristic,
                            encodeDateTime(static_cast<std::uint32_t>(std::floor(unix_s))));
}

Result<std::size_t> Sensor::pump(double max_wait_s) {
  if (!m_transport || !m_transport->connected())
    return fail(ErrorKind::Device, "ble " + m_address + ": the connection was lost", {m_address, {}, {}, {}});
  auto n = m_transport->wait(max_wait_s);
  if (!n) return std::unexpected(n.error());
  for (const auto& note : *n) {
    if (same(note.characteristic, kStreamingCharacteristic)) {
      Recording part = m_decoder.decode(note.value);
      if (part.n() > 0) {
        m_pending.t_s.insert(m_pending.t_s.end(), part.t_s.begin(), part.t_s.end());
        m_pending.acc_m_s2.insert(m_pending.acc_m_s2.end(), part.acc_m_s2.begin(), part.acc_m_s2.end());
        m_pending.gyr_rad_s.insert(m_pending.gyr_rad_s.end(), part.gyr_rad_s.begin(), part.gyr_rad_s.end());
      }
    } else if (same(note.characteristic, kSystemStateCharacteristic)) {
      if (auto st = parseSystemState(note.value)) {
        m_state = *st;
        ++m_stateUpdates;
      }
    }
  }
  return n->size();
}

Result<Recording> Sensor::read(double max_wait_s) {
  Recording out = emptyChunk();
  if (auto r = pump(max_wait_s); !r) return std::unexpected(r.error());
  out.t_s = std::move(m_pending.t_s);
  out.acc_m_s2 = std::move(m_pending.acc_m_s2);
  out.gyr_rad_s = std::move(m_pending.gyr_rad_s);
  m_pending = Recording{};
  if (m_notesPending && out.n() > 0) {
    out.warnings = m_notes;
    m_notesPending = false;
  }
  return out;
}

Result<SystemState> Sensor::readState(double timeout_s) {
  if (!m_transport || !m_transport->connected())
    return fail(ErrorKind::Device, "ble " + m_address + ": the connection was lost", {m_address, {}, {}, {}});
  auto bytes = m_transport->read(kConfigurationService, kSystemStateCharacteristic, timeout_s);
  if (!bytes) return std::unexpected(bytes.error());
  auto st = parseSystemState(*bytes);
  if (!st) return std::unexpected(st.error());
  m_state = *st;
  ++m_stateUpdates;
  return *st;
}

Result<bool> Sensor::waitForState(OperationState want, double timeout_s) {
  if (m_state.state == want) return true;
  for (Deadline d(timeout_s); !d.over();) {
    auto n = pump(kSlice_s);
    if (!n) return std::unexpected(n.error());
    if (m_state.state == want) return true;
    d.slice(*n);
  }
  // No notification said so: the state itself.
  auto st = readState(timeout_s);
  if (!st) return std::unexpected(st.error());
  return st->state == want;
}

Result<void> Sensor::waitWhileSavingConfig(double timeout_s) {
  if (m_state.state != OperationState::SavingConfig) return {};
  for (Deadline d(timeout_s); !d.over();) {
    auto n = pump(kSlice_s);
    if (!n) return std::unexpected(n.error());
    if (m_state.state != OperationState::SavingConfig) return {};
    d.slice(*n);
  }
  auto st = readState(timeout_s);
  if (!st) return std::unexpected(st.error());
  if (st->state != OperationState::SavingConfig) return {};
  return fail(ErrorKind::State,
              "ble " + m_address + ": the sensor still reports " + std::string(toString(OperationState::SavingConfig)) +
                  " after " + seconds(timeout_s) + " s; wait until it is idle (or switch it off and on), then try again",
              {m_address, {}, "state", {}});
}

void Sensor::disconnect() {
  if (m_transport) m_transport->disconnect();
}

// ---------------------------------------------------------------------------------------------
// BleStream

BleStream::BleStream(std::string address, std::unique_ptr<Transport> transport)
    : m_address(std::move(address)), m_sensor(std::move(transport)) {}

BleStream::~BleStream() { close(); }

Result<void> BleStream::open() {
  if (m_open) return {};
  if (auto c = m_sensor.connect(m_address); !c) return std::unexpected(c.error());
  if (auto r = m_sensor.startStreaming(); !r) {
    m_sensor.disconnect();
    return r;
  }
  m_open = true;
  return {};
}

Result<Recording> BleStream::read(double max_wait_s) {
  if (!m_open) return fail(ErrorKind::State, name() + ": not open", {m_address, {}, {}, {}});
  return m_sensor.read(max_wait_s);
}

void BleStream::close() {
  if (!m_open) return;
  m_open = false;
  // The write of stop streaming is confirmed by the sensor's state before the link goes:
  // disconnecting at once may lose the write, and the sensor would stream on.
  if (m_sensor.stopStreaming()) (void)m_sensor.waitForState(OperationState::Idle, kStopWait_s);
  m_sensor.disconnect();
}

// ---------------------------------------------------------------------------------------------
// FakePeripheral

FakePeripheral::FakePeripheral(Options o) : m_o(std::move(o)) {
  std::sort(m_o.lost.begin(), m_o.lost.end());
  m_savingLeft = m_o.saving_config_waits;
  if (m_savingLeft != 0) m_state = OperationState::SavingConfig;
}

Result<std::vector<Advertisement>> FakePeripheral::scan(double) {
  if (!m_reachable) return std::vector<Advertisement>{};
  return std::vector<Advertisement>{{m_o.address, m_o.name, -58}};
}

SystemState FakePeripheral::systemState() const {
  SystemState s;
  s.error_code = m_error;
  s.state = m_state;
  s.battery_percent = 87;
  return s;
}

void FakePeripheral::changed() {
  if (!m_stateChanged) m_notifyIn = m_o.state_notify_delay_waits;
  m_stateChanged = true;
}

void FakePeripheral::flashFull() {
  if (m_state != OperationState::Logging) return;
  m_state = OperationState::Idle;
  m_error = kNoMemory;
  changed();
}

Result<void> FakePeripheral::connect(const std::string& address, double) {
  if (!same(address, m_o.address) || !m_reachable)
    return std::unexpected(deviceError(address, "no such device in range (not found while scanning)"));
  m_connected = true;
  m_notifyStream = m_notifyState = false;  // a new link has no subscriptions
  m_mtu = kDefaultMtu;                     // nor a larger MTU
  m_error = m_o.error_code_at_connect;
  return {};
}

void FakePeripheral::disconnect() {
  if (m_connected) m_events.push_back({Event::Kind::Disconnect, {}, {}, m_state});
  m_connected = false;
}

Result<int> FakePeripheral::requestMtu(int mtu, double) {
  if (!m_connected) return fail(ErrorKind::State, "ble " + m_o.address + ": not connected");
  Event e{Event::Kind::MtuRequest, {}, {}, m_state};
  e.mtu = mtu;
  m_events.push_back(std::move(e));
  m_mtu = std::clamp(mtu, kDefaultMtu, std::max(kDefaultMtu, m_o.max_mtu));
  return m_mtu;
}

std::vector<std::string> FakePeripheral::services() const {
  if (!m_connected) return {};
  std::vector<std::string> out = {"00001800-0000-1000-8000-00805f9b34fb", std::string(kStreamingService),
                                  std::string(kConfigurationService)};
  if (m_o.firmware) out.emplace_back(kDeviceInformationService);
  return out;
}

Result<Bytes> FakePeripheral::read(std::string_view service, std::string_view ch, double) {
  if (!m_connected) return fail(ErrorKind::State, "ble " + m_o.address + ": not connected");
  m_events.push_back({Event::Kind::Read, lower(ch), {}, m_state});
  if (same(service, kConfigurationService)) {
    if (same(ch, kSensorConfigCharacteristic)) {
      const bool ranges = !m_o.firmware || configLayout(*m_o.firmware) == ConfigLayout::WithRanges;
      return encodeSensorConfig(m_o.config, ranges ? ConfigLayout::WithRanges : ConfigLayout::WithoutRanges);
    }
    if (same(ch, kSamplingRateCharacteristic)) return encodeSamplingRate(m_o.config.rate_hz);
    if (same(ch, kSystemStateCharacteristic)) return encodeSystemState(systemState());
  }
  if (m_o.firmware && same(service, kDeviceInformationService) && same(ch, kFirmwareRevisionCharacteristic))
    return encodeFirmwareRevision(*m_o.firmware);
  return std::unexpected(deviceError(m_o.address, "characteristic " + std::string(ch) + " not found", "characteristic"));
}

Result<void> FakePeripheral::write(std::string_view service, std::string_view ch, const Bytes& value) {
  if (!m_connected) return fail(ErrorKind::State, "ble " + m_o.address + ": not connected");
  const bool command = same(service, kStreamingService) && same(ch, kCommandCharacteristic);
  const bool clock = same(service, kConfigurationService) && same(ch, kDateTimeCharacteristic);
  if ((!command && !clock) || value.empty())
    return std::unexpected(deviceError(m_o.address, "characteristic " + std::string(ch) + " cannot be written", "characteristic"));
  m_events.push_back({Event::Kind::Write, lower(ch), value, m_state});
  if (clock) {
    auto t = parseDateTime(value);
    if (!t) return std::unexpected(t.error());
    m_clock.push_back(*t);
    return {};
  }
  m_commands.push_back(value);
  const auto before = m_state;
  const auto errorBefore = m_error;
  std::uint8_t error = kSuccess;
  // A command the present state does not allow: refused, error code 2.
  const auto expect = [&](OperationState s) {
    if (m_state == s) return true;
    error = kInvalidState;
    return false;
  };
  switch (value[0]) {
    case 0xC2:
      if (expect(OperationState::Idle)) {
        m_state = OperationState::Streaming;
        m_counter = 0;
      }
      break;
    case 0xC1:
      if (expect(OperationState::Streaming)) m_state = OperationState::Idle;
      break;
    case 0xC4:
      if (m_state == OperationState::Idle && m_o.logging_error != 0)
        error = m_o.logging_error;
      else if (expect(OperationState::Idle))
        m_state = OperationState::Logging;
      break;
    case 0xC3:
      if (expect(OperationState::Logging)) m_state = OperationState::Idle;
      break;
    default: break;
  }
  if (!m_o.error_code_sticks || error != kSuccess) m_error = error;
  if (before != m_state || errorBefore != m_error || m_error != 0) changed();
  return {};
}

Result<void> FakePeripheral::subscribe(std::string_view service, std::string_view ch) {
  if (!m_connected) return fail(ErrorKind::State, "ble " + m_o.address + ": not connected");
  if (same(service, kStreamingService) && same(ch, kStreamingCharacteristic)) m_notifyStream = true;
  else if (same(service, kConfigurationService) && same(ch, kSystemStateCharacteristic)) m_notifyState = true;
  else return std::unexpected(deviceError(m_o.address, "characteristic " + std::string(ch) + " cannot notify", "characteristic"));
  m_events.push_back({Event::Kind::Subscribe, lower(ch), {}, m_state});
  return {};
}

Result<std::vector<Notification>> FakePeripheral::wait(double) {
  if (!m_connected) return std::unexpected(deviceError(m_o.address, "the connection was lost"));
  std::vector<Notification> out;
  if (m_state == OperationState::SavingConfig && m_savingLeft > 0 && --m_savingLeft == 0) {
    m_state = OperationState::Idle;
    changed();
  }
  if (m_stateChanged && m_notifyState) {
    if (m_notifyIn > 0) {
      --m_notifyIn;
    } else {
      const SystemState s = systemState();
      out.push_back({std::string(kSystemStateCharacteristic), encodeSystemState(s)});
      Event e{Event::Kind::StateNotified, {}, {}, s.state};
      e.error_code = s.error_code;
      m_events.push_back(std::move(e));
      m_stateChanged = false;
    }
  } else {
    m_stateChanged = false;
  }
  const std::size_t n = m_o.samples.n();
  if (m_state == OperationState::Logging && n > 0) m_logged += static_cast<std::size_t>(m_o.per_notification * m_o.notifications_per_wait);
  if (m_state != OperationState::Streaming || !m_notifyStream || n == 0) return out;
  const double accLsb = m_o.config.accLsbPerG() / 9.81, gyrLsb = m_o.config.gyrLsbPerDps() * 180.0 / 3.14159265358979323846;
  const auto payload = static_cast<std::size_t>(std::max(1, notificationPayload(m_mtu)));
  const auto size = static_cast<std::size_t>(m_o.config.sample_size);
  // Whole samples as many as fit one notification; a sample larger than that in pieces.
  const std::size_t fit = std::max<std::size_t>(1, payload / size);
  const auto send = [&](const Bytes& value) {
    if (size <= payload) {
      out.push_back({std::string(kStreamingCharacteristic), value});
      return;
    }
    for (std::size_t at = 0; at < value.size(); at += payload)
      out.push_back({std::string(kStreamingCharacteristic),
                     Bytes(value.begin() + static_cast<std::ptrdiff_t>(at),
                           value.begin() + static_cast<std::ptrdiff_t>(std::min(value.size(), at + payload)))});
  };
  for (int k = 0; k < m_o.notifications_per_wait; ++k) {
    if (m_o.lose_link_after_notifications && m_notifications >= m_o.link_lost_after) {
      m_connected = false;
      if (out.empty()) return std::unexpected(deviceError(m_o.address, "the connection was lost"));
      return out;
    }
    Bytes value;
    std::size_t inValue = 0;
    for (int j = 0; j < m_o.per_notification; ++j) {
      const std::size_t i = m_next % n;
      ++m_next;
      const std::uint16_t counter = m_counter++;
      if (std::binary_search(m_o.lost.begin(), m_o.lost.end(), i)) continue;
      const auto& a = m_o.samples.acc_m_s2[i];
      const auto& g = m_o.samples.gyr_rad_s[i];
      const std::int16_t gc[3] = {counts(g.x() * gyrLsb), counts(g.y() * gyrLsb), counts(g.z() * gyrLsb)};
      const std::int16_t ac[3] = {counts(a.x() * accLsb), counts(a.y() * accLsb), counts(a.z() * accLsb)};
      const Bytes s = encodeSample(m_o.config, gc, ac, counter);
      if (inValue == fit || size > payload) {
        if (!value.empty()) send(value);
        value.clear();
        inValue = 0;
      }
      value.insert(value.end(), s.begin(), s.end());
      ++inValue;
      ++m_sent;
    }
    ++m_notifications;
    if (!value.empty()) send(value);
  }
  return out;
}

}  // namespace gimballab::core::io::nilspod_ble
