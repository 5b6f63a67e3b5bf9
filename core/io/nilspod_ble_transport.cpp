#include "core/io/nilspod_ble_transport.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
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

Result<SensorConfig> Sensor::connect(const std::string& address, double timeout_s) {
  m_address = address;
  if (!m_transport) return std::unexpected(deviceError(address, "Bluetooth LE is not available (no transport)"));
  if (auto r = m_transport->connect(address, timeout_s); !r) return std::unexpected(r.error());
  const auto svc = m_transport->services();
  for (const auto want : {kStreamingService, kConfigurationService})
    if (std::none_of(svc.begin(), svc.end(), [&](const std::string& s) { return same(s, want); })) {
      m_transport->disconnect();
      return std::unexpected(deviceError(address, "is no NilsPod: service " + std::string(want) + " is missing", "service"));
    }
  auto named = [&](Error e, const char* what) {
    e.message = "ble " + address + ": reading the " + what + ": " + e.message;
    if (e.where.file.empty()) e.where.file = address;
    return e;
  };
  SensorConfig c;
  auto cfg = m_transport->read(kConfigurationService, kSensorConfigCharacteristic, timeout_s);
  if (!cfg) return std::unexpected(named(cfg.error(), "sensor configuration"));
  if (auto r = parseSensorConfig(*cfg, c); !r) return std::unexpected(named(r.error(), "sensor configuration"));
  auto rate = m_transport->read(kConfigurationService, kSamplingRateCharacteristic, timeout_s);
  if (!rate) return std::unexpected(named(rate.error(), "sampling rate"));
  auto hz = parseSamplingRate(*rate);
  if (!hz) return std::unexpected(named(hz.error(), "sampling rate"));
  c.rate_hz = *hz;
  auto state = m_transport->read(kConfigurationService, kSystemStateCharacteristic, timeout_s);
  if (!state) return std::unexpected(named(state.error(), "system state"));
  auto st = parseSystemState(*state);
  if (!st) return std::unexpected(named(st.error(), "system state"));
  m_state = *st;
  if (auto r = m_transport->subscribe(kStreamingService, kStreamingCharacteristic); !r) return std::unexpected(r.error());
  if (auto r = m_transport->subscribe(kConfigurationService, kSystemStateCharacteristic); !r) return std::unexpected(r.error());
  m_config = c;
  m_decoder = PacketDecoder(c);
  return c;
}

Result<void> Sensor::send(Command c) {
  if (!m_transport || !m_transport->connected())
    return fail(ErrorKind::State, "ble " + m_address + ": not connected (" + std::string(toString(c)) + ")", {m_address, {}, {}, {}});
  return m_transport->write(kStreamingService, kCommandCharacteristic, commandBytes(c));
}

Result<void> Sensor::startStreaming() {
  m_decoder.restart();
  return send(Command::StartStreaming);
}
Result<void> Sensor::stopStreaming() { return send(Command::StopStreaming); }
Result<void> Sensor::startLogging() { return send(Command::StartLogging); }
Result<void> Sensor::stopLogging() { return send(Command::StopLogging); }

Result<Recording> Sensor::read(double max_wait_s) {
  Recording out;
  out.format = "nilspod-ble";
  out.rate_hz = m_config.rate_hz;
  out.units = {"m/s^2", "rad/s"};
  out.metadata["device"] = "NilsPod " + m_address;
  if (!m_transport || !m_transport->connected())
    return fail(ErrorKind::Device, "ble " + m_address + ": the connection was lost", {m_address, {}, {}, {}});
  auto n = m_transport->wait(max_wait_s);
  if (!n) return std::unexpected(n.error());
  for (const auto& note : *n) {
    if (same(note.characteristic, kStreamingCharacteristic)) {
      Recording part = m_decoder.decode(note.value);
      if (part.n() > 0) {
        out.t_s.insert(out.t_s.end(), part.t_s.begin(), part.t_s.end());
        out.acc_m_s2.insert(out.acc_m_s2.end(), part.acc_m_s2.begin(), part.acc_m_s2.end());
        out.gyr_rad_s.insert(out.gyr_rad_s.end(), part.gyr_rad_s.begin(), part.gyr_rad_s.end());
      }
    } else if (same(note.characteristic, kSystemStateCharacteristic)) {
      if (auto st = parseSystemState(note.value)) m_state = *st;
    }
  }
  return out;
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
  (void)m_sensor.stopStreaming();
  m_sensor.disconnect();
  m_open = false;
}

// ---------------------------------------------------------------------------------------------
// FakePeripheral

FakePeripheral::FakePeripheral(Options o) : m_o(std::move(o)) { std::sort(m_o.lost.begin(), m_o.lost.end()); }

Result<std::vector<Advertisement>> FakePeripheral::scan(double) {
  if (!m_reachable) return std::vector<Advertisement>{};
  return std::vector<Advertisement>{{m_o.address, m_o.name, -58}};
}

void FakePeripheral::flashFull() {
  if (m_state != OperationState::Logging) return;
  m_state = OperationState::Idle;
  m_error = 4;
  m_stateChanged = true;
}

Result<void> FakePeripheral::connect(const std::string& address, double) {
  if (!same(address, m_o.address) || !m_reachable)
    return std::unexpected(deviceError(address, "no such device in range (not found while scanning)"));
  m_connected = true;
  m_notifyStream = m_notifyState = false;  // a new link has no subscriptions
  return {};
}

std::vector<std::string> FakePeripheral::services() const {
  if (!m_connected) return {};
  return {"00001800-0000-1000-8000-00805f9b34fb", std::string(kStreamingService), std::string(kConfigurationService)};
}

Result<Bytes> FakePeripheral::read(std::string_view service, std::string_view ch, double) {
  if (!m_connected) return fail(ErrorKind::State, "ble " + m_o.address + ": not connected");
  if (same(service, kConfigurationService)) {
    if (same(ch, kSensorConfigCharacteristic)) return encodeSensorConfig(m_o.config);
    if (same(ch, kSamplingRateCharacteristic)) return encodeSamplingRate(m_o.config.rate_hz);
    if (same(ch, kSystemStateCharacteristic)) {
      SystemState s;
      s.error_code = m_error;
      s.state = m_state;
      s.battery_percent = 87;
      return encodeSystemState(s);
    }
  }
  return std::unexpected(deviceError(m_o.address, "characteristic " + std::string(ch) + " not found", "characteristic"));
}

Result<void> FakePeripheral::write(std::string_view service, std::string_view ch, const Bytes& value) {
  if (!m_connected) return fail(ErrorKind::State, "ble " + m_o.address + ": not connected");
  if (!same(service, kStreamingService) || !same(ch, kCommandCharacteristic) || value.empty())
    return std::unexpected(deviceError(m_o.address, "characteristic " + std::string(ch) + " cannot be written", "characteristic"));
  m_commands.push_back(value);
  const auto before = m_state;
  const auto errorBefore = m_error;
  m_error = 0;
  switch (value[0]) {
    case 0xC2:
      if (m_state == OperationState::Idle) {
        m_state = OperationState::Streaming;
        m_counter = 0;
      }
      break;
    case 0xC1:
      if (m_state == OperationState::Streaming) m_state = OperationState::Idle;
      break;
    case 0xC4:
      if (m_o.logging_error != 0)
        m_error = m_o.logging_error;
      else if (m_state == OperationState::Idle)
        m_state = OperationState::Logging;
      break;
    case 0xC3:
      if (m_state == OperationState::Logging) m_state = OperationState::Idle;
      break;
    default: break;
  }
  m_stateChanged |= before != m_state || errorBefore != m_error || m_error != 0;
  return {};
}

Result<void> FakePeripheral::subscribe(std::string_view service, std::string_view ch) {
  if (!m_connected) return fail(ErrorKind::State, "ble " + m_o.address + ": not connected");
  if (same(service, kStreamingService) && same(ch, kStreamingCharacteristic)) m_notifyStream = true;
  else if (same(service, kConfigurationService) && same(ch, kSystemStateCharacteristic)) m_notifyState = true;
  else return std::unexpected(deviceError(m_o.address, "characteristic " + std::string(ch) + " cannot notify", "characteristic"));
  return {};
}

Result<std::vector<Notification>> FakePeripheral::wait(double) {
  if (!m_connected) return std::unexpected(deviceError(m_o.address, "the connection was lost"));
  std::vector<Notification> out;
  if (m_stateChanged && m_notifyState) {
    SystemState s;
    s.error_code = m_error;
    s.state = m_state;
    s.battery_percent = 87;
    out.push_back({std::string(kSystemStateCharacteristic), encodeSystemState(s)});
  }
  m_stateChanged = false;
  const std::size_t n = m_o.samples.n();
  if (m_state == OperationState::Logging && n > 0) m_logged += static_cast<std::size_t>(m_o.per_notification * m_o.notifications_per_wait);
  if (m_state != OperationState::Streaming || !m_notifyStream || n == 0) return out;
  const double accLsb = m_o.config.accLsbPerG() / 9.81, gyrLsb = m_o.config.gyrLsbPerDps() * 180.0 / 3.14159265358979323846;
  for (int k = 0; k < m_o.notifications_per_wait; ++k) {
    if (m_o.lose_link_after_notifications && m_notifications >= m_o.link_lost_after) {
      m_connected = false;
      if (out.empty()) return std::unexpected(deviceError(m_o.address, "the connection was lost"));
      return out;
    }
    Bytes value;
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
      value.insert(value.end(), s.begin(), s.end());
      ++m_sent;
    }
    ++m_notifications;
    if (!value.empty()) out.push_back({std::string(kStreamingCharacteristic), std::move(value)});
  }
  return out;
}

}  // namespace gimballab::core::io::nilspod_ble
