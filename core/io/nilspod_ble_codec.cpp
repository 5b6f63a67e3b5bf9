#include "core/io/nilspod_ble_codec.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>

#include "core/math/rotation.hpp"

namespace gimballab::core::io::nilspod_ble {

namespace {

struct RangeCode {
  std::uint8_t code;
  double range;
};
constexpr RangeCode kAccRanges[] = {{0x03, 2.0}, {0x05, 4.0}, {0x08, 8.0}, {0x0C, 16.0}};
constexpr RangeCode kGyrRanges[] = {{0x00, 2000.0}, {0x10, 1000.0}, {0x20, 500.0}, {0x30, 250.0}, {0x40, 125.0}};
constexpr int kRateCodes[] = {1, 2, 4, 5, 10, 20, 40, 80, 160};

std::string hex(std::uint8_t b) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "0x%02X", b);
  return buf;
}

Error protocolError(std::string what, std::string field) {
  return Error{"NilsPod over Bluetooth LE: " + std::move(what), ErrorKind::Protocol, Where{{}, std::nullopt, std::move(field), {}}};
}

std::int16_t int16le(const std::uint8_t* p) {
  return static_cast<std::int16_t>(static_cast<std::uint16_t>(p[0] | (p[1] << 8)));
}

}  // namespace

Bytes commandBytes(Command c) {
  if (c == Command::Reset) return {0xCF, 0xFF};
  return {static_cast<std::uint8_t>(c)};
}

std::string_view toString(Command c) {
  switch (c) {
    case Command::ClearEvents: return "clear events";
    case Command::StopStreaming: return "stop streaming";
    case Command::StartStreaming: return "start streaming";
    case Command::StopLogging: return "stop logging";
    case Command::StartLogging: return "start logging";
    case Command::ReadSessionList: return "read session list";
    case Command::DefaultConfig: return "default configuration";
    case Command::Reset: return "reset";
  }
  return "command";
}

std::string_view toString(OperationState s) {
  switch (s) {
    case OperationState::Idle: return "idle";
    case OperationState::Streaming: return "streaming";
    case OperationState::Logging: return "logging";
    case OperationState::SessionDownload: return "session download";
    case OperationState::SessionList: return "session list";
    case OperationState::FlashErase: return "flash erase";
    case OperationState::SavingConfig: return "saving configuration";
  }
  return "unknown";
}

Result<SystemState> parseSystemState(std::span<const std::uint8_t> b) {
  if (b.size() < 5)
    return std::unexpected(protocolError("system state has " + std::to_string(b.size()) + " bytes, expected 5", "system_state"));
  if (b[1] > static_cast<std::uint8_t>(OperationState::SavingConfig))
    return std::unexpected(protocolError("unknown operation state " + hex(b[1]) + " in the system state", "system_state"));
  SystemState s;
  s.error_code = b[0];
  s.state = static_cast<OperationState>(b[1]);
  s.power_state = b[2];
  s.error_flags = b[3];
  s.battery_percent = b[4];
  return s;
}

Bytes encodeSystemState(const SystemState& s) {
  return {s.error_code, static_cast<std::uint8_t>(s.state), s.power_state, s.error_flags,
          static_cast<std::uint8_t>(std::clamp(s.battery_percent, 0, 100))};
}

int minimumSampleSize(std::uint16_t sensors) {
  int n = 2;  // counter
  if (sensors & kGyr) n += 6;
  if (sensors & kAcc) n += 6;
  if (sensors & kMag) n += 6;
  if (sensors & kBaro) n += 2;
  if (sensors & kAnalog) n += 3;
  if (sensors & kEcg) n += 4;
  if (sensors & kPpg) n += 4;
  if (sensors & kTemperature) n += 2;
  return n;
}

bool FirmwareRevision::atLeast(int ma, int mi, int pa) const {
  if (major != ma) return major > ma;
  if (minor != mi) return minor > mi;
  return patch >= pa;
}

std::string FirmwareRevision::text() const {
  return std::to_string(major) + "." + std::to_string(minor) + "." + std::to_string(patch);
}

Result<FirmwareRevision> parseFirmwareRevision(std::span<const std::uint8_t> b) {
  std::string text(b.begin(), b.end());
  while (!text.empty() && (text.back() == '\0' || std::isspace(static_cast<unsigned char>(text.back())))) text.pop_back();
  std::size_t at = 0;
  while (at < text.size() && std::isspace(static_cast<unsigned char>(text[at]))) ++at;
  if (at < text.size() && (text[at] == 'v' || text[at] == 'V')) ++at;
  int parts[3] = {0, 0, 0};
  int n = 0;
  for (; n < 3; ++n) {
    if (n > 0) {
      if (at >= text.size() || text[at] != '.') break;
      ++at;
    }
    const std::size_t digits = at;
    long v = 0;
    while (at < text.size() && std::isdigit(static_cast<unsigned char>(text[at])) && at - digits < 6) v = v * 10 + (text[at++] - '0');
    if (at == digits) break;
    parts[n] = static_cast<int>(v);
  }
  if (n < 2) {
    std::string shown;
    for (const char ch : text) shown += std::isprint(static_cast<unsigned char>(ch)) ? ch : '?';
    return std::unexpected(protocolError("firmware revision \"" + shown + "\" is not major.minor.patch", "firmware_revision"));
  }
  FirmwareRevision fw;
  fw.major = parts[0];
  fw.minor = parts[1];
  fw.patch = parts[2];
  return fw;
}

Bytes encodeFirmwareRevision(const FirmwareRevision& fw) {
  const std::string t = fw.text();
  return Bytes(t.begin(), t.end());
}

ConfigLayout configLayout(const FirmwareRevision& fw) {
  return fw.atLeast(0, 16, 0) ? ConfigLayout::WithRanges : ConfigLayout::WithoutRanges;
}

Bytes encodeDateTime(std::uint32_t unix_s) {
  return {static_cast<std::uint8_t>(unix_s >> 24), static_cast<std::uint8_t>(unix_s >> 16),
          static_cast<std::uint8_t>(unix_s >> 8), static_cast<std::uint8_t>(unix_s)};
}

Result<std::uint32_t> parseDateTime(std::span<const std::uint8_t> b) {
  if (b.size() != 4)
    return std::unexpected(protocolError("date time has " + std::to_string(b.size()) + " bytes, expected 4", "date_time"));
  return (static_cast<std::uint32_t>(b[0]) << 24) | (static_cast<std::uint32_t>(b[1]) << 16) |
         (static_cast<std::uint32_t>(b[2]) << 8) | static_cast<std::uint32_t>(b[3]);
}

std::string SensorConfig::describe() const {
  char buf[200];
  const char* assumed = ranges_reported ? "" : " (assumed: not reported by the firmware)";
  std::snprintf(buf, sizeof buf, "acc %s+-%g g, gyro %s+-%g deg/s%s, %g Hz, %d-byte samples", has(kAcc) ? "" : "(off) ",
                acc_range_g, has(kGyr) ? "" : "(off) ", gyr_range_dps, assumed, rate_hz, sample_size);
  return buf;
}

Result<void> parseSensorConfig(std::span<const std::uint8_t> b, SensorConfig& into, ConfigLayout layout) {
  const bool ranges = layout == ConfigLayout::WithRanges;
  const std::size_t need = ranges ? 4 : 3;
  if (b.size() < need)
    return std::unexpected(protocolError("sensor configuration has " + std::to_string(b.size()) + " bytes, expected at least " +
                                             std::to_string(need),
                                         "sensor_config"));
  SensorConfig c = into;
  c.sensors = static_cast<std::uint16_t>(b[0] | (b[1] << 8));
  if (ranges) {
    const std::uint8_t acc = b[2] & 0x0F, gyr = b[2] & 0xF0;
    std::optional<double> a, g;
    for (const auto& r : kAccRanges)
      if (r.code == acc) a = r.range;
    for (const auto& r : kGyrRanges)
      if (r.code == gyr) g = r.range;
    if (!a) return std::unexpected(protocolError("unknown accelerometer range code " + hex(acc), "acc_range"));
    if (!g) return std::unexpected(protocolError("unknown gyroscope range code " + hex(gyr), "gyro_range"));
    c.acc_range_g = *a;
    c.gyr_range_dps = *g;
  } else {
    // No range byte before firmware 0.16.0: the firmware's defaults.
    c.acc_range_g = 16.0;
    c.gyr_range_dps = 2000.0;
  }
  c.ranges_reported = ranges;
  c.sample_size = b.back();
  if (!c.has(kAcc) || !c.has(kGyr))
    return std::unexpected(protocolError("the sensor streams no " + std::string(!c.has(kAcc) ? "accelerometer" : "gyroscope") +
                                             " data: enable it in the sensor's configuration",
                                         "sensors"));
  if (c.sample_size < minimumSampleSize(c.sensors))
    return std::unexpected(protocolError("sample size " + std::to_string(c.sample_size) + " bytes is smaller than the " +
                                             std::to_string(minimumSampleSize(c.sensors)) + " the enabled sensors need",
                                         "sample_size"));
  into = c;
  return {};
}

Result<double> parseSamplingRate(std::span<const std::uint8_t> b) {
  if (b.empty()) return std::unexpected(protocolError("sampling rate characteristic is empty", "sampling_rate"));
  for (const int k : kRateCodes)
    if (b[0] == k) return 1024.0 / k;
  return std::unexpected(protocolError("unknown sampling rate code " + std::to_string(b[0]), "sampling_rate"));
}

Result<Bytes> encodeSensorConfig(const SensorConfig& c, ConfigLayout layout) {
  if (layout == ConfigLayout::WithoutRanges)
    return Bytes{static_cast<std::uint8_t>(c.sensors & 0xFF), static_cast<std::uint8_t>(c.sensors >> 8),
                 static_cast<std::uint8_t>(c.sample_size)};
  std::optional<std::uint8_t> a, g;
  for (const auto& r : kAccRanges)
    if (r.range == c.acc_range_g) a = r.code;
  for (const auto& r : kGyrRanges)
    if (r.range == c.gyr_range_dps) g = r.code;
  if (!a || !g) return fail(ErrorKind::Usage, "NilsPod over Bluetooth LE: no range code for " + c.describe());
  return Bytes{static_cast<std::uint8_t>(c.sensors & 0xFF), static_cast<std::uint8_t>(c.sensors >> 8),
               static_cast<std::uint8_t>(*a | *g), static_cast<std::uint8_t>(c.sample_size)};
}

Result<Bytes> encodeSamplingRate(double rate_hz) {
  for (const int k : kRateCodes)
    if (std::abs(1024.0 / k - rate_hz) < 1e-9) return Bytes{static_cast<std::uint8_t>(k)};
  return fail(ErrorKind::Usage, "NilsPod over Bluetooth LE: no sampling rate code for " + std::to_string(rate_hz) + " Hz");
}

Bytes encodeSample(const SensorConfig& c, const std::int16_t gyr[3], const std::int16_t acc[3], std::uint16_t counter) {
  Bytes out(static_cast<std::size_t>(c.sample_size), 0);
  std::size_t o = 0;
  const auto put = [&](std::int16_t v) {
    const auto u = static_cast<std::uint16_t>(v);
    out[o++] = static_cast<std::uint8_t>(u & 0xFF);
    out[o++] = static_cast<std::uint8_t>(u >> 8);
  };
  if (c.has(kGyr))
    for (int i = 0; i < 3; ++i) put(gyr[i]);
  if (c.has(kAcc))
    for (int i = 0; i < 3; ++i) put(acc[i]);
  out[out.size() - 2] = static_cast<std::uint8_t>(counter & 0xFF);
  out[out.size() - 1] = static_cast<std::uint8_t>(counter >> 8);
  return out;
}

PacketDecoder::PacketDecoder(SensorConfig config) : m_config(config) {}

void PacketDecoder::restart() {
  m_last.reset();
  m_unwrapped = m_first = 0;
  m_partial.clear();
}

void PacketDecoder::setNotificationLimit(std::size_t bytes) {
  m_limit = bytes;
  m_partial.clear();
}

Recording PacketDecoder::decode(std::span<const std::uint8_t> n) {
  Recording out;
  out.format = "nilspod-ble";
  out.rate_hz = m_config.rate_hz;
  out.units = {"m/s^2", "rad/s"};
  const auto size = static_cast<std::size_t>(m_config.sample_size);
  if (size < static_cast<std::size_t>(minimumSampleSize(m_config.sensors))) {
    ++m_malformed;
    m_problem = std::to_string(size) + "-byte samples are too small for the enabled sensors";
    return out;
  }
  if (n.empty()) {
    ++m_malformed;
    m_problem = "empty notification";
    return out;
  }
  if (!reassembling()) {
    if (n.size() % size != 0) {
      ++m_malformed;
      m_problem = "notification of " + std::to_string(n.size()) + " bytes is not a whole number of " + std::to_string(size) +
                  "-byte samples";
      return out;
    }
    decodeSamples(n, out);
    return out;
  }
  // A sample larger than a notification comes in pieces, in order.
  m_partial.insert(m_partial.end(), n.begin(), n.end());
  const std::size_t whole = m_partial.size() / size * size;
  if (whole > 0) {
    decodeSamples(std::span<const std::uint8_t>(m_partial.data(), whole), out);
    m_partial.erase(m_partial.begin(), m_partial.begin() + static_cast<std::ptrdiff_t>(whole));
  }
  if (n.size() < m_limit && !m_partial.empty()) {
    // A short piece is a sample's last: the sample still open lost a piece.
    ++m_malformed;
    m_problem = "a " + std::to_string(size) + "-byte sample split across " + std::to_string(m_limit) +
                "-byte notifications lost a piece: " + std::to_string(m_partial.size()) + " bytes dropped";
    m_partial.clear();
  }
  return out;
}

void PacketDecoder::decodeSamples(std::span<const std::uint8_t> n, Recording& out) {
  const auto size = static_cast<std::size_t>(m_config.sample_size);
  const double acc = math::kGravity_m_s2 / m_config.accLsbPerG(), gyr = math::kRadPerDeg / m_config.gyrLsbPerDps();
  for (std::size_t at = 0; at < n.size(); at += size) {
    const std::uint8_t* p = n.data() + at;
    std::size_t o = 0;
    std::int16_t g[3] = {0, 0, 0}, a[3] = {0, 0, 0};
    if (m_config.has(kGyr))
      for (auto& v : g) {
        v = int16le(p + o);
        o += 2;
      }
    if (m_config.has(kAcc))
      for (auto& v : a) {
        v = int16le(p + o);
        o += 2;
      }
    const auto counter = static_cast<std::uint16_t>(p[size - 2] | (p[size - 1] << 8));
    if (!m_last) {
      m_unwrapped = counter;
      m_first = counter;
    } else {
      const int step = (static_cast<int>(counter) - static_cast<int>(*m_last) + 65536) % 65536;
      if (step == 0) {
        // The same counter again: a repeated notification, not a new sample.
        continue;
      }
      if (step > 1) m_drops += step - 1;
      m_unwrapped += step;
    }
    m_last = counter;
    ++m_samples;
    out.t_s.push_back(static_cast<double>(m_unwrapped - m_first) / m_config.rate_hz);
    out.gyr_rad_s.emplace_back(g[0] * gyr, g[1] * gyr, g[2] * gyr);
    out.acc_m_s2.emplace_back(a[0] * acc, a[1] * acc, a[2] * acc);
    out.counter.push_back(static_cast<std::uint32_t>(m_unwrapped));
  }
}

}  // namespace gimballab::core::io::nilspod_ble
