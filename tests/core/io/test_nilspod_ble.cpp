// The NilsPod's Bluetooth LE protocol without a radio: command bytes, the configuration
// characteristics and the streamed sample packets, all on byte strings written here from the
// protocol's description (nilspod_ble_codec.hpp), and the whole scan - connect - read the
// configuration - stream - stop flow and the flash logging against a simulated peripheral.
#include <gtest/gtest.h>

#include <cmath>

#include "core/io/nilspod_ble_codec.hpp"
#include "core/io/nilspod_ble_transport.hpp"
#include "core/math/rotation.hpp"

using namespace gimballab::core;
using namespace gimballab::core::io::nilspod_ble;

namespace {

/// A little-endian int16 and a big-endian uint16, as the description says.
void le16(Bytes& b, int v) {
  const auto u = static_cast<std::uint16_t>(static_cast<std::int16_t>(v));
  b.push_back(static_cast<std::uint8_t>(u & 0xFF));
  b.push_back(static_cast<std::uint8_t>(u >> 8));
}
void be16(Bytes& b, unsigned v) {
  b.push_back(static_cast<std::uint8_t>((v >> 8) & 0xFF));
  b.push_back(static_cast<std::uint8_t>(v & 0xFF));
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
  be16(n, 1);
  le16(n, 0), le16(n, 0), le16(n, 0);
  le16(n, 0), le16(n, 1024), le16(n, 0);
  be16(n, 3);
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
  be16(a, 65535);
  be16(b, 0);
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
