// The NilsPod's Bluetooth LE protocol without a radio: command bytes, the configuration
// characteristics and the streamed sample packets, all on byte strings written here from the
// protocol's description (nilspod_ble_codec.hpp) and from the NilsPod's Android client,
// SensorLib (mad-lab-fau/SensorLib; "SensorLib NilsPodSensor.java:263" is sls-portabiles/.../
// sensors/NilsPodSensor.java line 263, AbstractNilsPodSensor.java, GenericBleSensor.java and
// FirmwareRevision.java likewise), and the whole scan - connect - read the configuration -
// stream - stop flow and the flash logging against a simulated peripheral.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "core/io/nilspod_ble_codec.hpp"
#include "core/io/nilspod_ble_transport.hpp"
#include "core/math/rotation.hpp"

using namespace gimballab::core;
using namespace gimballab::core::io::nilspod_ble;

namespace {

/// A little-endian int16 (the sensor values) and a little-endian uint16 (the sample counter,
/// read with Android's getIntValue(FORMAT_UINT16), which is little-endian: SensorLib
/// NilsPodSensor.java:263).
void le16(Bytes& b, int v) {
  const auto u = static_cast<std::uint16_t>(static_cast<std::int16_t>(v));
  b.push_back(static_cast<std::uint8_t>(u & 0xFF));
  b.push_back(static_cast<std::uint8_t>(u >> 8));
}
void counter16(Bytes& b, unsigned v) {
  b.push_back(static_cast<std::uint8_t>(v & 0xFF));
  b.push_back(static_cast<std::uint8_t>((v >> 8) & 0xFF));
}
void le32(Bytes& b, std::int32_t v) {
  const auto u = static_cast<std::uint32_t>(v);
  for (int k = 0; k < 4; ++k) b.push_back(static_cast<std::uint8_t>(u >> (8 * k)));
}

using Kind = FakePeripheral::Event::Kind;

/// The index of the first event at or after `from` that `pred` accepts, or events.size().
template <class Pred>
std::size_t findEvent(const std::vector<FakePeripheral::Event>& ev, std::size_t from, Pred pred) {
  for (std::size_t i = from; i < ev.size(); ++i)
    if (pred(ev[i])) return i;
  return ev.size();
}

Recording rampRecording(std::size_t n, double rate_hz) {
  Recording r;
  r.rate_hz = rate_hz;
  r.units = {"m/s^2", "rad/s"};
  for (std::size_t i = 0; i < n; ++i) {
    r.t_s.push_back(static_cast<double>(i) / rate_hz);
    r.acc_m_s2.emplace_back(0.0, 0.0, 9.81);
    // 30 deg/s about z, a slow swing about x.
    r.gyr_rad_s.emplace_back(0.2 * std::sin(0.01 * static_cast<double>(i)), 0.0, 30.0 * math::kRadPerDeg);
  }
  return r;
}

}  // namespace

TEST(NilsPodBleCodec, CommandsAreTheDocumentedBytes) {
  EXPECT_EQ(commandBytes(Command::StartStreaming), Bytes{0xC2});
  EXPECT_EQ(commandBytes(Command::StopStreaming), Bytes{0xC1});
  EXPECT_EQ(commandBytes(Command::StartLogging), Bytes{0xC4});
  EXPECT_EQ(commandBytes(Command::StopLogging), Bytes{0xC3});
  EXPECT_EQ(commandBytes(Command::ClearEvents), Bytes{0xC0});
  EXPECT_EQ(commandBytes(Command::Reset), (Bytes{0xCF, 0xFF}));
}

TEST(NilsPodBleCodec, ConfigurationCharacteristicsParse) {
  // Acc + gyro (mask 0x0003), +-16 g (0x0C) and +-2000 deg/s (0x00), 14-byte samples.
  SensorConfig c;
  ASSERT_TRUE(parseSensorConfig(Bytes{0x03, 0x00, 0x0C, 0x0E}, c).has_value());
  EXPECT_TRUE(c.has(kAcc));
  EXPECT_TRUE(c.has(kGyr));
  EXPECT_FALSE(c.has(kMag));
  EXPECT_DOUBLE_EQ(c.acc_range_g, 16.0);
  EXPECT_DOUBLE_EQ(c.gyr_range_dps, 2000.0);
  EXPECT_EQ(c.sample_size, 14);
  EXPECT_DOUBLE_EQ(c.accLsbPerG(), 2048.0);
  EXPECT_DOUBLE_EQ(c.gyrLsbPerDps(), 16.4);
  // +-4 g (0x05) and +-250 deg/s (0x30); with the barometer (0x0008) and a 16-byte sample.
  ASSERT_TRUE(parseSensorConfig(Bytes{0x0B, 0x00, 0x35, 0x10}, c).has_value());
  EXPECT_DOUBLE_EQ(c.acc_range_g, 4.0);
  EXPECT_DOUBLE_EQ(c.gyr_range_dps, 250.0);
  EXPECT_DOUBLE_EQ(c.accLsbPerG(), 8192.0);
  EXPECT_DOUBLE_EQ(c.gyrLsbPerDps(), 131.2);
  EXPECT_TRUE(c.has(kBaro));
  // Wrong: an unknown range code, a sample too small for the sensors, too few bytes, no gyro.
  SensorConfig keep = c;
  auto bad = parseSensorConfig(Bytes{0x03, 0x00, 0x07, 0x0E}, c);
  ASSERT_FALSE(bad.has_value());
  EXPECT_EQ(bad.error().kind, ErrorKind::Protocol);
  EXPECT_EQ(bad.error().where.field, "acc_range");
  EXPECT_EQ(c.acc_range_g, keep.acc_range_g);  // unchanged on error
  EXPECT_EQ(parseSensorConfig(Bytes{0x03, 0x00, 0x0C, 0x0A}, c).error().where.field, "sample_size");
  EXPECT_EQ(parseSensorConfig(Bytes{0x03, 0x00}, c).error().where.field, "sensor_config");
  EXPECT_EQ(parseSensorConfig(Bytes{0x01, 0x00, 0x0C, 0x08}, c).error().where.field, "sensors");
  // Sampling rate: 1024 / k.
  EXPECT_DOUBLE_EQ(*parseSamplingRate(Bytes{10}), 102.4);
  EXPECT_DOUBLE_EQ(*parseSamplingRate(Bytes{5}), 204.8);
  EXPECT_DOUBLE_EQ(*parseSamplingRate(Bytes{1}), 1024.0);
  EXPECT_FALSE(parseSamplingRate(Bytes{3}).has_value());
  EXPECT_FALSE(parseSamplingRate(Bytes{}).has_value());
  // System state: error code, operation state, power state, error flags, battery.
  auto st = parseSystemState(Bytes{0x00, 0x01, 0x10, 0x00, 76});
  ASSERT_TRUE(st.has_value());
  EXPECT_EQ(st->state, OperationState::Streaming);
  EXPECT_EQ(st->power_state, 0x10);
  EXPECT_EQ(st->battery_percent, 76);
  EXPECT_FALSE(parseSystemState(Bytes{0x00, 0x09, 0, 0, 0}).has_value());
  EXPECT_FALSE(parseSystemState(Bytes{0x00, 0x01}).has_value());
  // What a simulated sensor writes reads back.
  SensorConfig d;
  d.acc_range_g = 8.0;
  d.gyr_range_dps = 500.0;
  SensorConfig back;
  ASSERT_TRUE(parseSensorConfig(*encodeSensorConfig(d), back).has_value());
  EXPECT_DOUBLE_EQ(back.acc_range_g, 8.0);
  EXPECT_DOUBLE_EQ(back.gyr_range_dps, 500.0);
  EXPECT_EQ(*encodeSamplingRate(102.4), Bytes{10});
  EXPECT_FALSE(encodeSamplingRate(100.0).has_value());
}

TEST(NilsPodBleCodec, PacketsBecomeSamplesTimedByTheCounter) {
  SensorConfig c;  // acc + gyro, 16 g, 2000 deg/s, 14 bytes, 102.4 Hz
  PacketDecoder d(c);
  // Two samples in one notification: counters 1 and 3 (2 was lost on the radio).
  Bytes n;
  le16(n, 164), le16(n, -328), le16(n, 16);   // gyro: 10, -20, ~0.98 deg/s
  le16(n, 2048), le16(n, 0), le16(n, -2048);  // acc: 1, 0, -1 g
  counter16(n, 1);
  le16(n, 0), le16(n, 0), le16(n, 0);
  le16(n, 0), le16(n, 1024), le16(n, 0);
  counter16(n, 3);
  const Recording r = d.decode(n);
  ASSERT_EQ(r.n(), 2u);
  EXPECT_NEAR(r.gyr_rad_s[0].x(), 10.0 * math::kRadPerDeg, 1e-12);
  EXPECT_NEAR(r.gyr_rad_s[0].y(), -20.0 * math::kRadPerDeg, 1e-12);
  EXPECT_NEAR(r.acc_m_s2[0].x(), 9.81, 1e-12);
  EXPECT_NEAR(r.acc_m_s2[0].z(), -9.81, 1e-12);
  EXPECT_NEAR(r.acc_m_s2[1].y(), 9.81 / 2.0, 1e-12);
  EXPECT_DOUBLE_EQ(r.t_s[0], 0.0);
  EXPECT_DOUBLE_EQ(r.t_s[1], 2.0 / 102.4);  // the counter, not the arrival, times it
  EXPECT_EQ(d.counterDrops(), 1);
  // Across the wrap: 65535 then 0 is one step.
  PacketDecoder w(c);
  Bytes a, b;
  for (int i = 0; i < 6; ++i) le16(a, 0), le16(b, 0);
  counter16(a, 65535);
  counter16(b, 0);
  (void)w.decode(a);
  const Recording after = w.decode(b);
  ASSERT_EQ(after.n(), 1u);
  EXPECT_DOUBLE_EQ(after.t_s[0], 1.0 / 102.4);
  EXPECT_EQ(w.counterDrops(), 0);
  // A notification that is not whole samples is refused and named.
  Bytes cut(13, 0);
  EXPECT_EQ(w.decode(cut).n(), 0u);
  EXPECT_EQ(w.malformed(), 1);
  EXPECT_NE(w.lastProblem().find("14-byte samples"), std::string::npos) << w.lastProblem();
}

TEST(NilsPodBleFlow, ScanConnectReadConfigStreamStopAndLog) {
  FakePeripheral::Options o;
  o.config.rate_hz = 102.4;
  o.config.gyr_range_dps = 1000.0;
  o.samples = rampRecording(2000, 102.4);
  o.per_notification = 3;
  o.lost = {100, 101, 555};
  auto fake = std::make_unique<FakePeripheral>(o);
  FakePeripheral* peer = fake.get();
  Sensor s(std::move(fake));
  // Scan, then connect and read the configuration.
  auto seen = s.transport().scan(2.0);
  ASSERT_TRUE(seen.has_value());
  ASSERT_EQ(seen->size(), 1u);
  EXPECT_EQ((*seen)[0].name, "NilsPodX-6F13");
  auto cfg = s.connect((*seen)[0].address);
  ASSERT_TRUE(cfg.has_value()) << cfg.error().message;
  EXPECT_DOUBLE_EQ(cfg->rate_hz, 102.4);
  EXPECT_DOUBLE_EQ(cfg->gyr_range_dps, 1000.0);
  EXPECT_EQ(s.state().state, OperationState::Idle);
  EXPECT_EQ(s.state().battery_percent, 87);
  // Stream: the samples arrive in SI units, timed by the counter; lost ones are counted.
  ASSERT_TRUE(s.startStreaming().has_value());
  Recording got;
  while (got.n() < 900) {
    auto r = s.read(0.05);
    ASSERT_TRUE(r.has_value()) << r.error().message;
    got.append(*r);
  }
  EXPECT_EQ(s.state().state, OperationState::Streaming);  // from the state notification
  EXPECT_EQ(s.decoder().counterDrops(), 3);
  EXPECT_NEAR(got.gyr_rad_s[10].z(), 30.0 * math::kRadPerDeg, 0.5 / 32.8 * math::kRadPerDeg);
  EXPECT_NEAR(got.acc_m_s2[10].z(), 9.81, 9.81 / 2048.0);
  // The time of sample 102 (after the two lost ones) is 102 intervals, not 100.
  EXPECT_NEAR(got.t_s[100], 102.0 / 102.4, 1e-12);
  ASSERT_TRUE(s.stopStreaming().has_value());
  EXPECT_EQ(peer->state(), OperationState::Idle);
  const std::size_t sent = peer->sentSamples();
  (void)s.read(0.05);
  EXPECT_EQ(peer->sentSamples(), sent);  // nothing more once stopped
  // "Sensor records internally": logging to the flash, then stopping.
  ASSERT_TRUE(s.startLogging().has_value());
  EXPECT_EQ(peer->state(), OperationState::Logging);
  ASSERT_TRUE(s.read(0.05).has_value());
  EXPECT_EQ(s.state().state, OperationState::Logging);
  EXPECT_GT(peer->loggedSamples(), 0u);
  ASSERT_TRUE(s.stopLogging().has_value());
  EXPECT_EQ(peer->state(), OperationState::Idle);
  const std::vector<Bytes> want = {{0xC2}, {0xC1}, {0xC4}, {0xC3}};
  EXPECT_EQ(peer->commands(), want);
  s.disconnect();
  EXPECT_FALSE(s.send(Command::StartStreaming).has_value());
}

TEST(NilsPodBleFlow, StreamThroughTheFactoryAndALostLink) {
  FakePeripheral::Options o;
  o.samples = rampRecording(500, 102.4);
  o.lose_link_after_notifications = true;
  o.link_lost_after = 40;
  setTransportFactory([o] { return std::make_unique<FakePeripheral>(o); });
  ASSERT_TRUE(transportAvailable());
  BleStream stream("C4:9E:8A:12:6F:13", makeTransport());
  ASSERT_TRUE(stream.open().has_value());
  EXPECT_EQ(stream.name(), "ble C4:9E:8A:12:6F:13");
  std::size_t n = 0;
  Result<Recording> r;
  for (int i = 0; i < 20; ++i) {
    r = stream.read(0.05);
    if (!r) break;
    n += r->n();
  }
  EXPECT_EQ(n, 40u);
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().kind, ErrorKind::Device);
  EXPECT_NE(r.error().message.find("connection was lost"), std::string::npos) << r.error().message;
  // Not a NilsPod address: named.
  BleStream other("00:11:22:33:44:55", makeTransport());
  auto bad = other.open();
  ASSERT_FALSE(bad.has_value());
  EXPECT_NE(bad.error().message.find("00:11:22:33:44:55"), std::string::npos);
  // Without a transport (a build without Qt Bluetooth).
  setTransportFactory({});
  EXPECT_FALSE(transportAvailable());
  BleStream none("C4:9E:8A:12:6F:13", makeTransport());
  auto no = none.open();
  ASSERT_FALSE(no.has_value());
  EXPECT_NE(no.error().message.find("not available"), std::string::npos) << no.error().message;
}

TEST(NilsPodBleCodec, SensorLibBuiltSamplesHaveALittleEndianCounter) {
  // A notification is whole samples (SensorLib NilsPodSensor.java:188-191). Per sample only the
  // enabled sensors, little-endian: gyro 3 x int16 (NilsPodSensor.java:207-213), acc 3 x int16
  // (216-222), then mag, baro int16, analog, ECG, PPG, temperature int16 (225-260); the
  // counter is a UINT16 at i + sampleSize - 2 through getIntValue, little-endian (263), and
  // wraps at 65536 (266-275). Here acc, gyro, baro and temperature: mask 0x008B, 18 bytes.
  SensorConfig c;
  ASSERT_TRUE(parseSensorConfig(Bytes{0x8B, 0x00, 0x0C, 18}, c).has_value());
  EXPECT_TRUE(c.has(kBaro));
  EXPECT_TRUE(c.has(kTemperature));
  EXPECT_EQ(minimumSampleSize(c.sensors), 18);
  c.rate_hz = 204.8;
  Bytes n;
  for (unsigned k = 0; k < 4; ++k) {
    le16(n, 164 * static_cast<int>(k + 1)), le16(n, 0), le16(n, -164);  // gyro: 10 (k + 1), 0, -10 deg/s
    le16(n, 0), le16(n, 2048), le16(n, 0);                                // acc: 0, 1, 0 g
    le16(n, -1325);                                                       // baro: (v + 101325) / 100 = 1000 mbar
    le16(n, 512);                                                         // temperature: v / 512 + 23 = 24 degC
    counter16(n, 0x00FE + k);  // 254, 255, 256, 257: across the byte boundary
  }
  ASSERT_EQ(n.size(), 72u);
  PacketDecoder d(c);
  const Recording r = d.decode(n);
  ASSERT_EQ(r.n(), 4u) << d.lastProblem();
  ASSERT_EQ(r.counter.size(), 4u);
  EXPECT_EQ(r.counter[0], 254u);
  // Read big-endian the counters would be 0xFE00, 0xFF00, 0x0001, 0x0101: steps of 256.
  for (std::size_t k = 1; k < 4; ++k) EXPECT_EQ(r.counter[k] - r.counter[k - 1], 1u) << k;
  EXPECT_EQ(d.counterDrops(), 0);
  EXPECT_DOUBLE_EQ(r.t_s[3], 3.0 / 204.8);
  EXPECT_NEAR(r.gyr_rad_s[2].x(), 30.0 * math::kRadPerDeg, 1e-12);
  EXPECT_NEAR(r.gyr_rad_s[2].z(), -10.0 * math::kRadPerDeg, 1e-12);
  EXPECT_NEAR(r.acc_m_s2[3].y(), 9.81, 1e-12);
  EXPECT_NEAR(r.acc_m_s2[3].x(), 0.0, 1e-12);
  // Counters 1, 2, 3 step by one (big-endian: 256, 512, 768, a step of 256).
  Bytes small;
  for (unsigned k = 1; k <= 3; ++k) {
    for (int v = 0; v < 8; ++v) le16(small, 0);
    counter16(small, k);
  }
  PacketDecoder e(c);
  const Recording q = e.decode(small);
  ASSERT_EQ(q.n(), 3u);
  EXPECT_EQ(q.counter[1] - q.counter[0], 1u);
  EXPECT_EQ(q.counter[2] - q.counter[1], 1u);
  EXPECT_EQ(e.counterDrops(), 0);
  EXPECT_DOUBLE_EQ(q.t_s[2], 2.0 / 204.8);
  // The simulated sensor writes the same layout: counter low byte first.
  const std::int16_t g[3] = {1, 2, 3}, a[3] = {4, 5, 6};
  const Bytes enc = encodeSample(c, g, a, 0x1234);
  ASSERT_EQ(enc.size(), 18u);
  EXPECT_EQ(enc[0], 1);
  EXPECT_EQ(enc[6], 4);
  EXPECT_EQ(enc[16], 0x34);
  EXPECT_EQ(enc[17], 0x12);
}

TEST(NilsPodBleCodec, FirmwareRevisionDecidesTheRangeByte) {
  // SensorLib reads the Device Information firmware revision string (GenericBleSensor.java:
  // 474-481, 644-647) as "major.minor.patch" (FirmwareRevision.java:36-52), and the range byte
  // of the sensor configuration from firmware 0.16.0 on only (AbstractNilsPodSensor.java:
  // 1016-1024).
  const auto text = [](std::string_view t) { return Bytes(t.begin(), t.end()); };
  auto fw = parseFirmwareRevision(text("0.15.2"));
  ASSERT_TRUE(fw.has_value()) << fw.error().message;
  EXPECT_EQ(fw->major, 0);
  EXPECT_EQ(fw->minor, 15);
  EXPECT_EQ(fw->patch, 2);
  EXPECT_EQ(fw->text(), "0.15.2");
  EXPECT_EQ(configLayout(*fw), ConfigLayout::WithoutRanges);
  Bytes nul = text("0.16.0");
  nul.push_back(0);
  EXPECT_EQ(configLayout(*parseFirmwareRevision(nul)), ConfigLayout::WithRanges);
  EXPECT_EQ(parseFirmwareRevision(text("v0.17.1-rc1"))->text(), "0.17.1");
  EXPECT_EQ(configLayout(*parseFirmwareRevision(text("0.9"))), ConfigLayout::WithoutRanges);
  EXPECT_EQ(configLayout(*parseFirmwareRevision(text("1.0.0"))), ConfigLayout::WithRanges);
  for (const char* bad : {"", "abc", "1", "1."}) {
    auto e = parseFirmwareRevision(text(bad));
    ASSERT_FALSE(e.has_value()) << bad;
    EXPECT_EQ(e.error().kind, ErrorKind::Protocol);
    EXPECT_EQ(e.error().where.field, "firmware_revision");
  }
  // Before 0.16 the configuration is the mask and the sample size (NilsPodSensor.java:654,
  // 702-706); the ranges are the defaults, 16 g and 2000 deg/s (AbstractNilsPodSensor.java:
  // 196-198).
  SensorConfig c;
  c.acc_range_g = 4.0;
  c.gyr_range_dps = 250.0;
  ASSERT_TRUE(parseSensorConfig(Bytes{0x03, 0x00, 0x0E}, c, ConfigLayout::WithoutRanges).has_value());
  EXPECT_DOUBLE_EQ(c.acc_range_g, 16.0);
  EXPECT_DOUBLE_EQ(c.gyr_range_dps, 2000.0);
  EXPECT_FALSE(c.ranges_reported);
  EXPECT_EQ(c.sample_size, 14);
  EXPECT_NE(c.describe().find("assumed"), std::string::npos) << c.describe();
  EXPECT_EQ(*encodeSensorConfig(c, ConfigLayout::WithoutRanges), (Bytes{0x03, 0x00, 0x0E}));
  // The same 3 bytes read as 0.16 bytes are too short: the layout matters.
  EXPECT_EQ(parseSensorConfig(Bytes{0x03, 0x00, 0x0E}, c).error().where.field, "sensor_config");
  EXPECT_EQ(parseSensorConfig(Bytes{0x03, 0x00}, c, ConfigLayout::WithoutRanges).error().where.field, "sensor_config");
  // From 0.16 the range byte, with the BMI160 codes (2 g is 0x03, 8 g 0x08: not an ordinal).
  ASSERT_TRUE(parseSensorConfig(Bytes{0x03, 0x00, 0x43, 0x0E}, c).has_value());
  EXPECT_DOUBLE_EQ(c.acc_range_g, 2.0);
  EXPECT_DOUBLE_EQ(c.gyr_range_dps, 125.0);
  EXPECT_TRUE(c.ranges_reported);
  ASSERT_TRUE(parseSensorConfig(Bytes{0x03, 0x00, 0x28, 0x0E}, c).has_value());
  EXPECT_DOUBLE_EQ(c.acc_range_g, 8.0);
  EXPECT_DOUBLE_EQ(c.gyr_range_dps, 500.0);
  // The sensor clock: Unix seconds, 4 bytes big-endian (NilsPodSensor.java:755-769).
  EXPECT_EQ(encodeDateTime(1750000123u), (Bytes{0x68, 0x4E, 0xE1, 0xFB}));
  EXPECT_EQ(*parseDateTime(Bytes{0x68, 0x4E, 0xE1, 0xFB}), 1750000123u);
  EXPECT_FALSE(parseDateTime(Bytes{0x68, 0x4E, 0xE1}).has_value());
  // Error flag 0x80 is a power-loss warning, no failed part (AbstractNilsPodSensor.java:948-951).
  EXPECT_EQ(hardwareErrorFlags(0x80), 0);
  EXPECT_EQ(hardwareErrorFlags(0x84), 0x04);
}

TEST(NilsPodBleCodec, SamplesLargerThanANotificationAreJoinedFromPieces) {
  // acc, gyro, mag, baro, ECG, PPG and temperature: 6 + 6 + 6 + 2 + 4 + 4 + 2 + the counter =
  // 32 bytes. At the default ATT MTU of 23 a notification carries 20 bytes (SensorLib asks for
  // MTU 247 for that: GenericBleSensor.java:96, 219, 237, 351-362), so such a sample comes in
  // two pieces, 20 and 12 bytes; SensorLib itself refuses a notification that is not whole
  // samples (NilsPodSensor.java:188-191).
  SensorConfig c;
  ASSERT_TRUE(parseSensorConfig(Bytes{0xEF, 0x00, 0x0C, 32}, c).has_value());
  EXPECT_EQ(minimumSampleSize(c.sensors), 32);
  std::vector<Bytes> pieces;
  for (unsigned k = 0; k < 6; ++k) {
    Bytes s;
    le16(s, 164 * static_cast<int>(k)), le16(s, 0), le16(s, 0);  // gyro: 10 k deg/s about x
    le16(s, 0), le16(s, 0), le16(s, 2048);                         // acc: 1 g along z
    le16(s, 7), le16(s, 8), le16(s, 9);                            // mag
    le16(s, 0);                                                    // baro
    le32(s, -5);                                                   // ECG
    le32(s, 6);                                                    // PPG
    le16(s, 0);                                                    // temperature
    counter16(s, 100 + k);
    ASSERT_EQ(s.size(), 32u);
    pieces.emplace_back(s.begin(), s.begin() + 20);
    pieces.emplace_back(s.begin() + 20, s.end());
  }
  // Without the limit a piece is no whole sample: refused.
  PacketDecoder plain(c);
  EXPECT_EQ(plain.decode(pieces[0]).n(), 0u);
  EXPECT_EQ(plain.malformed(), 1);
  // With the 20-byte limit the pieces are joined.
  PacketDecoder d(c);
  d.setNotificationLimit(static_cast<std::size_t>(notificationPayload(kDefaultMtu)));
  EXPECT_EQ(d.notificationLimit(), 20u);
  EXPECT_TRUE(d.reassembling());
  Recording got;
  for (const auto& p : pieces) {
    ASSERT_LE(p.size(), 20u);
    got.append(d.decode(p));
  }
  ASSERT_EQ(got.n(), 6u) << d.lastProblem();
  EXPECT_EQ(d.malformed(), 0);
  EXPECT_EQ(d.counterDrops(), 0);
  for (std::size_t k = 0; k < 6; ++k) {
    EXPECT_NEAR(got.gyr_rad_s[k].x(), 10.0 * static_cast<double>(k) * math::kRadPerDeg, 1e-12) << k;
    EXPECT_NEAR(got.acc_m_s2[k].z(), 9.81, 1e-12) << k;
    EXPECT_DOUBLE_EQ(got.t_s[k], static_cast<double>(k) / c.rate_hz) << k;
  }
  // The first piece of sample 2 lost: its rest is dropped, the samples after it decode.
  PacketDecoder l(c);
  l.setNotificationLimit(20);
  Recording rest;
  for (std::size_t i = 0; i < pieces.size(); ++i)
    if (i != 4) rest.append(l.decode(pieces[i]));
  ASSERT_EQ(rest.n(), 5u);
  EXPECT_EQ(l.malformed(), 1);
  EXPECT_NE(l.lastProblem().find("lost a piece"), std::string::npos) << l.lastProblem();
  EXPECT_EQ(l.counterDrops(), 1);
  EXPECT_NEAR(rest.gyr_rad_s[2].x(), 30.0 * math::kRadPerDeg, 1e-12);
  EXPECT_DOUBLE_EQ(rest.t_s[2], 3.0 / c.rate_hz);
  // Whole samples in one notification still decode with the limit set (a larger MTU).
  PacketDecoder w(c);
  w.setNotificationLimit(244);
  EXPECT_FALSE(w.reassembling());
  Bytes both(pieces[0]);
  for (int i = 1; i < 4; ++i) both.insert(both.end(), pieces[i].begin(), pieces[i].end());
  EXPECT_EQ(w.decode(both).n(), 2u);
}

TEST(NilsPodBleFlow, ConnectReadsTheFirmwareThenAsksForTheMtuAndFirmware015UsesDefaultRanges) {
  FakePeripheral::Options o;
  o.firmware = FirmwareRevision{0, 15, 0};
  o.samples = rampRecording(300, 102.4);
  auto fake = std::make_unique<FakePeripheral>(o);
  FakePeripheral* peer = fake.get();
  Sensor s(std::move(fake));
  auto cfg = s.connect(o.address);
  // Before 0.16 the configuration has no range byte (3 bytes): read with the defaults.
  ASSERT_TRUE(cfg.has_value()) << cfg.error().message;
  ASSERT_TRUE(s.firmware().has_value());
  EXPECT_EQ(s.firmware()->text(), "0.15.0");
  EXPECT_DOUBLE_EQ(cfg->acc_range_g, 16.0);
  EXPECT_DOUBLE_EQ(cfg->gyr_range_dps, 2000.0);
  EXPECT_FALSE(cfg->ranges_reported);
  ASSERT_EQ(s.notes().size(), 1u);
  EXPECT_NE(s.notes()[0].message.find("firmware 0.15.0"), std::string::npos) << s.notes()[0].message;
  EXPECT_NE(s.notes()[0].message.find("+-16 g and +-2000 deg/s assumed"), std::string::npos) << s.notes()[0].message;
  // SensorLib's order: the reads, then MTU 247 (GenericBleSensor.java:96, 219, 237), then the
  // notifications.
  const auto& ev = peer->events();
  const auto readOf = [&](std::string_view ch) {
    return findEvent(ev, 0, [&](const FakePeripheral::Event& e) { return e.kind == Kind::Read && e.characteristic == ch; });
  };
  const std::size_t fw = readOf(kFirmwareRevisionCharacteristic), config = readOf(kSensorConfigCharacteristic),
                    rate = readOf(kSamplingRateCharacteristic), state = readOf(kSystemStateCharacteristic);
  const std::size_t mtu = findEvent(ev, 0, [](const FakePeripheral::Event& e) { return e.kind == Kind::MtuRequest; });
  const std::size_t sub = findEvent(ev, 0, [](const FakePeripheral::Event& e) { return e.kind == Kind::Subscribe; });
  ASSERT_LT(sub, ev.size());
  EXPECT_LT(fw, config);
  EXPECT_LT(config, rate);
  EXPECT_LT(rate, state);
  EXPECT_LT(state, mtu);
  EXPECT_LT(mtu, sub);
  EXPECT_EQ(ev[mtu].mtu, 247);
  EXPECT_EQ(s.mtu(), 247);
  // The samples are scaled with the defaults, and the first chunk carries the note.
  ASSERT_TRUE(s.startStreaming().has_value());
  auto first = s.read(0.05);
  ASSERT_TRUE(first.has_value());
  ASSERT_EQ(first->warnings.size(), 1u);
  EXPECT_EQ(first->warnings[0].kind, WarningKind::Units);
  EXPECT_EQ(first->metadata.at("firmware"), "0.15.0");
  ASSERT_GT(first->n(), 0u);
  EXPECT_NEAR(first->acc_m_s2[0].z(), 9.81, 9.81 / 2048.0);
  EXPECT_NEAR(first->gyr_rad_s[0].z(), 30.0 * math::kRadPerDeg, 0.5 / 16.4 * math::kRadPerDeg);
  auto second = s.read(0.05);
  ASSERT_TRUE(second.has_value());
  EXPECT_TRUE(second->warnings.empty());
}

TEST(NilsPodBleFlow, TwentyByteNotificationsCarryA32ByteSampleInPieces) {
  FakePeripheral::Options o;
  o.config.sensors = 0x00EF;  // acc, gyro, mag, baro, ECG, PPG, temperature
  o.config.sample_size = 32;
  o.samples = rampRecording(300, 102.4);
  o.per_notification = 3;
  o.max_mtu = kDefaultMtu;  // the link stays at MTU 23: 20 bytes a notification
  {
    // What the simulated sensor sends: every notification at most 20 bytes, a sample in two.
    FakePeripheral f(o);
    ASSERT_TRUE(f.connect(o.address, 1.0).has_value());
    EXPECT_EQ(*f.requestMtu(kRequestedMtu, 1.0), kDefaultMtu);
    ASSERT_TRUE(f.subscribe(kStreamingService, kStreamingCharacteristic).has_value());
    ASSERT_TRUE(f.write(kStreamingService, kCommandCharacteristic, commandBytes(Command::StartStreaming)).has_value());
    auto n = f.wait(0.0);
    ASSERT_TRUE(n.has_value());
    ASSERT_EQ(n->size(), 2u * 3u * 8u);
    for (std::size_t i = 0; i < n->size(); ++i) EXPECT_EQ((*n)[i].value.size(), i % 2 == 0 ? 20u : 12u) << i;
  }
  Sensor s(std::make_unique<FakePeripheral>(o));
  auto cfg = s.connect(o.address);
  ASSERT_TRUE(cfg.has_value()) << cfg.error().message;
  EXPECT_EQ(s.mtu(), kDefaultMtu);
  EXPECT_TRUE(s.decoder().reassembling());
  ASSERT_EQ(s.notes().size(), 1u);
  EXPECT_NE(s.notes()[0].message.find("32-byte samples do not fit one notification at ATT MTU 23"), std::string::npos)
      << s.notes()[0].message;
  ASSERT_TRUE(s.startStreaming().has_value());
  Recording got;
  for (int i = 0; i < 50 && got.n() < 200; ++i) {
    auto r = s.read(0.05);
    ASSERT_TRUE(r.has_value()) << r.error().message;
    got.append(*r);
  }
  ASSERT_GE(got.n(), 200u);
  EXPECT_EQ(s.decoder().malformed(), 0) << s.decoder().lastProblem();
  EXPECT_EQ(s.decoder().counterDrops(), 0);
  EXPECT_NEAR(got.gyr_rad_s[150].z(), 30.0 * math::kRadPerDeg, 0.5 / 16.4 * math::kRadPerDeg);
  EXPECT_NEAR(got.acc_m_s2[150].z(), 9.81, 9.81 / 2048.0);
  EXPECT_DOUBLE_EQ(got.t_s[150], 150.0 / 102.4);
}

TEST(NilsPodBleFlow, CloseStopsStreamingWaitsForIdleThenDisconnects) {
  // SensorLib sends stop streaming and disconnects only once the system state went from
  // streaming to idle (AbstractNilsPodSensor.java:629-648, 662-667).
  FakePeripheral::Options o;
  o.samples = rampRecording(500, 102.4);
  o.state_notify_delay_waits = 3;  // the idle state is notified three waits after the command
  auto fake = std::make_unique<FakePeripheral>(o);
  FakePeripheral* peer = fake.get();
  {
    BleStream stream(o.address, std::move(fake));
    ASSERT_TRUE(stream.open().has_value());
    for (int i = 0; i < 5; ++i) ASSERT_TRUE(stream.read(0.05).has_value());
    stream.close();
    const auto& ev = peer->events();
    const std::size_t stop = findEvent(ev, 0, [](const FakePeripheral::Event& e) {
      return e.kind == Kind::Write && e.value == commandBytes(Command::StopStreaming);
    });
    ASSERT_LT(stop, ev.size());
    const std::size_t idle = findEvent(ev, stop + 1, [](const FakePeripheral::Event& e) {
      return e.kind == Kind::StateNotified && e.state == OperationState::Idle;
    });
    const std::size_t gone = findEvent(ev, 0, [](const FakePeripheral::Event& e) { return e.kind == Kind::Disconnect; });
    ASSERT_LT(idle, ev.size()) << "the idle state was not awaited";
    ASSERT_LT(gone, ev.size());
    EXPECT_LT(stop, idle);
    EXPECT_LT(idle, gone);
    EXPECT_EQ(std::count_if(ev.begin(), ev.end(), [](const FakePeripheral::Event& e) { return e.kind == Kind::Disconnect; }), 1);
    EXPECT_FALSE(peer->connected());
    EXPECT_EQ(peer->state(), OperationState::Idle);
  }
}

TEST(NilsPodBleFlow, ACommandWaitsWhileTheSensorSavesItsConfiguration) {
  // SensorLib sends no command while the state is SAVING_CONFIG, it waits (AbstractNilsPodSensor.
  // java:745-751); the states: IDLE, STREAMING, LOGGING, SESSION_DOWNLOAD, SESSION_LIST,
  // FLASH_ERASE, SAVING_CONFIG (447-455).
  FakePeripheral::Options o;
  o.samples = rampRecording(100, 102.4);
  o.saving_config_waits = 4;
  auto fake = std::make_unique<FakePeripheral>(o);
  FakePeripheral* peer = fake.get();
  Sensor s(std::move(fake));
  ASSERT_TRUE(s.connect(o.address).has_value());
  EXPECT_EQ(s.state().state, OperationState::SavingConfig);
  ASSERT_TRUE(s.startStreaming().has_value());
  ASSERT_EQ(peer->commands(), std::vector<Bytes>{Bytes{0xC2}});
  const auto& ev = peer->events();
  const std::size_t w = findEvent(ev, 0, [](const FakePeripheral::Event& e) { return e.kind == Kind::Write; });
  ASSERT_LT(w, ev.size());
  EXPECT_EQ(ev[w].state, OperationState::Idle) << "written while the sensor was saving";
  EXPECT_EQ(peer->state(), OperationState::Streaming);
  // A sensor that never ends saving: the command is not sent, the error names the state.
  o.saving_config_waits = -1;
  auto stuck = std::make_unique<FakePeripheral>(o);
  FakePeripheral* stuckPeer = stuck.get();
  Sensor t(std::move(stuck));
  ASSERT_TRUE(t.connect(o.address).has_value());
  t.setSavingConfigTimeout(0.3);
  auto r = t.startStreaming();
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().kind, ErrorKind::State);
  EXPECT_NE(r.error().message.find("still reports saving configuration after 0.3 s"), std::string::npos) << r.error().message;
  EXPECT_TRUE(stuckPeer->commands().empty());
}
