// The device line decoder (units, malformed lines, restarts, split lines, the device clock,
// measured rate and dropped samples) and the device profiles.
#include <gtest/gtest.h>

#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "core/io/device_lines.hpp"
#include "core/math/rotation.hpp"
#include "test_paths.hpp"

using namespace gimballab::core;
using namespace gimballab::core::io;

namespace {

/// BMI160 at +-16 g and +-2000 deg/s sending raw counts, claiming `rate_hz`.
DeviceProfile rawProfile(double rate_hz = 100.0) {
  DeviceProfile p;
  p.name = "test raw";
  p.acc_unit = "g";
  p.acc_scale = 1.0 / 2048.0;
  p.gyr_unit = "deg/s";
  p.gyr_scale = 1.0 / 16.4;
  p.rate_hz = rate_hz;
  p.stall_s = 0.3;
  return p;
}

/// A line at device time t_ms (shortest exact text of the number), flat and still.
std::string lineAt(double t_ms) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, t_ms);
  return std::string(buf, r.ptr) + ",0,0,2048,0,0,164\n";
}

/// Sample k of a device at exactly 102.4 Hz (9.765625 ms, exact in binary).
double t102(int k) { return k * 9.765625; }

std::string temp(const std::string& name) { return gimballab::test::tempPath("devlines", name); }

}  // namespace

TEST(DeviceLineDecoder, ConvertsUnitsAndCountsMalformedLines) {
  DeviceLineDecoder d(rawProfile());
  const std::string input =
      "# GimbalLab test device v1\n"
      "0,0,0,2048,0,0,164\n"
      "\n"
      "10,2048,-1024,0,-164,328,0\r\n"
      "garbage\n"
      "20,1,2,3\n"
      "30,1,2,3,4,5,nan\n"
      "40,1,2,3,4,5,6,7\n"
      "50,0,0,2048,0,0,0\n";
  const Recording c = d.feed(input);
  ASSERT_EQ(c.n(), 3u);
  EXPECT_TRUE(c.units.isSi());
  EXPECT_EQ(c.format, "device");
  EXPECT_EQ(c.metadata.at("device"), "test raw");
  EXPECT_EQ(c.rate_hz, 100.0);
  EXPECT_TRUE(c.checkConsistent().empty());
  EXPECT_EQ(c.t_s[0], 0.0);
  EXPECT_EQ(c.t_s[1], 0.01);
  EXPECT_EQ(c.t_s[2], 0.05);
  EXPECT_NEAR(c.acc_m_s2[0].z(), 9.81, 1e-12);
  EXPECT_NEAR(c.acc_m_s2[1].x(), 9.81, 1e-12);
  EXPECT_NEAR(c.acc_m_s2[1].y(), -4.905, 1e-12);
  EXPECT_NEAR(c.gyr_rad_s[0].z(), 10.0 * math::kRadPerDeg, 1e-12);
  EXPECT_NEAR(c.gyr_rad_s[1].x(), -10.0 * math::kRadPerDeg, 1e-12);
  EXPECT_NEAR(c.gyr_rad_s[1].y(), 20.0 * math::kRadPerDeg, 1e-12);
  EXPECT_EQ(d.malformedCount(), 4);
  EXPECT_EQ(d.sampleCount(), 3);
  const auto bad = d.takeMalformed();
  ASSERT_EQ(bad.size(), 4u);
  EXPECT_EQ(bad[0].text, "garbage");
  EXPECT_EQ(bad[0].line_no, 5);
  EXPECT_NE(bad[0].reason.find("got 1"), std::string::npos) << bad[0].reason;
  EXPECT_EQ(bad[1].text, "20,1,2,3");
  EXPECT_EQ(bad[1].line_no, 6);
  EXPECT_EQ(bad[2].text, "30,1,2,3,4,5,nan");
  EXPECT_NE(bad[2].reason.find("field 7"), std::string::npos) << bad[2].reason;
  EXPECT_NE(bad[3].reason.find("got 8"), std::string::npos) << bad[3].reason;
  EXPECT_TRUE(d.takeMalformed().empty());
}

TEST(DeviceLineDecoder, NumbersAreReadWithoutLocaleAndWholly) {
  DeviceLineDecoder d(rawProfile());
  // Spaces around fields, a leading '+', exponents and decimals are numbers; "1,5" style
  // decimals split into fields, and trailing text or "++1" is not a number.
  const Recording c = d.feed(
      " 0 , +2048 ,0,0 ,0,0,1.64e2\n"
      "10,0.5e3,0,0,0,0,0\n"
      "20,1x,0,0,0,0,0\n"
      "30,++1,0,0,0,0,0\n"
      "40,,0,0,0,0,0\n"
      "50,inf,0,0,0,0,0\n"
      "60,0x10,0,0,0,0,0\n");
  ASSERT_EQ(c.n(), 2u);
  EXPECT_NEAR(c.acc_m_s2[0].x(), 9.81, 1e-12);
  EXPECT_NEAR(c.gyr_rad_s[0].z(), 10.0 * math::kRadPerDeg, 1e-12);
  EXPECT_NEAR(c.acc_m_s2[1].x(), 500.0 / 2048.0 * 9.81, 1e-12);
  const auto bad = d.takeMalformed();
  ASSERT_EQ(bad.size(), 5u);
  for (const auto& m : bad)
    EXPECT_NE(m.reason.find("field 2"), std::string::npos) << m.text << ": " << m.reason;
}

TEST(DeviceLineDecoder, HandlesRestartsAndLongLines) {
  DeviceLineDecoder d(rawProfile());
  Recording c =
      d.feed("1000,0,0,2048,0,0,0\n1010,0,0,2048,0,0,0\n5,0,0,2048,0,0,0\n15,0,0,2048,0,0,0\n");
  ASSERT_EQ(c.n(), 4u);
  EXPECT_EQ(d.restarts(), 1);
  // The time axis continues one interval after the last sample, never backwards.
  EXPECT_NEAR(c.t_s[2], 0.02, 1e-12);
  EXPECT_NEAR(c.t_s[3], 0.03, 1e-12);
  // The step across the restart is neither an interval nor a gap.
  EXPECT_EQ(d.droppedSamples(), 0);
  EXPECT_EQ(d.gapCount(), 0);
  EXPECT_NEAR(d.measuredRate_hz(), 100.0, 1e-9);
  // Noise without line ends is reported once, then the decoder resynchronises.
  c = d.feed(std::string(600, 'x'));
  EXPECT_EQ(c.n(), 0u);
  EXPECT_EQ(d.malformedCount(), 1);
  c = d.feed(std::string(100, 'y') + "\n25,0,0,2048,0,0,0\n");
  EXPECT_EQ(c.n(), 1u);
  EXPECT_EQ(d.malformedCount(), 1);
  const auto bad = d.takeMalformed();
  ASSERT_EQ(bad.size(), 1u);
  EXPECT_NE(bad.front().reason.find("longer than 256"), std::string::npos);
  EXPECT_EQ(bad.front().text, std::string(256, 'x'));
  // A complete line over 256 characters is malformed as well.
  c = d.feed("35," + std::string(300, '0') + ",0,0,0,0,0\n");
  EXPECT_EQ(c.n(), 0u);
  EXPECT_EQ(d.malformedCount(), 2);
}

TEST(DeviceLineDecoder, ResultDoesNotDependOnHowTheBytesAreSplit) {
  // A sample line of exactly 256 characters ended by "\r\n" (a chunk may end between '\r'
  // and '\n'), a comment and a noise line over 256 characters, and short good lines.
  const std::string exact = "20," + std::string(239, '0') + "1,0,2048,0,0,0";
  ASSERT_EQ(exact.size(), 256u);
  const std::string input = "0,0,0,2048,0,0,0\n10,0,0,2048,0,0,0\r\n" + exact + "\r\n#" +
                            std::string(300, 'c') + "\n" + std::string(1000, 'n') +
                            "\n30,0,0,2048,0,0,0\r\nbad\n40,0,0,2048,0,0,0\n";
  DeviceLineDecoder whole(rawProfile());
  const Recording ref = whole.feed(input);
  ASSERT_EQ(ref.n(), 5u);
  EXPECT_EQ(ref.t_s[2], 0.02);
  EXPECT_NEAR(ref.acc_m_s2[2].x(), 1.0 / 2048.0 * 9.81, 1e-15);
  const auto refBad = whole.takeMalformed();
  ASSERT_EQ(refBad.size(), 3u);
  EXPECT_EQ(refBad[0].line_no, 4);  // the long comment
  EXPECT_EQ(refBad[1].line_no, 5);  // the noise
  EXPECT_EQ(refBad[2].line_no, 7);
  for (std::size_t piece : {1u, 2u, 7u, 255u, 256u, 257u, 258u, 300u}) {
    DeviceLineDecoder d(rawProfile());
    std::vector<double> t;
    for (std::size_t at = 0; at < input.size(); at += piece) {
      const Recording c = d.feed(std::string_view(input).substr(at, piece));
      ASSERT_TRUE(c.checkConsistent().empty());
      t.insert(t.end(), c.t_s.begin(), c.t_s.end());
    }
    EXPECT_EQ(t, ref.t_s) << "pieces of " << piece;
    const auto bad = d.takeMalformed();
    ASSERT_EQ(bad.size(), refBad.size()) << "pieces of " << piece;
    for (std::size_t i = 0; i < bad.size(); ++i) EXPECT_EQ(bad[i].line_no, refBad[i].line_no);
  }
}

TEST(DeviceLineDecoder, RestartContinuesWithTheMeasuredInterval) {
  // A device at 102.4 Hz with a profile claiming 100 Hz: after a restart the time goes on one
  // measured interval (9.765625 ms) after the last sample, not a nominal 10 ms.
  DeviceLineDecoder d(rawProfile(100.0));
  std::string in;
  for (int k = 0; k < 10; ++k) in += lineAt(500.0 + t102(k));
  in += lineAt(0.0) + lineAt(t102(1));
  const Recording c = d.feed(in);
  ASSERT_EQ(c.n(), 12u);
  EXPECT_EQ(d.restarts(), 1);
  EXPECT_NEAR(c.t_s[10], 10 * 0.009765625, 1e-12);
  EXPECT_NEAR(c.t_s[11], 11 * 0.009765625, 1e-12);
}

TEST(DeviceLineDecoder, SplitLinesAcrossChunks) {
  DeviceLineDecoder d(rawProfile());
  EXPECT_EQ(d.feed("0,0,0,20").n(), 0u);
  EXPECT_EQ(d.feed("48,0,0,164\n10,0,").n(), 1u);
  const Recording c = d.feed("0,2048,0,0,0\n");
  ASSERT_EQ(c.n(), 1u);
  EXPECT_EQ(c.t_s[0], 0.01);
  EXPECT_NEAR(c.acc_m_s2[0].z(), 9.81, 1e-12);
  EXPECT_EQ(d.malformedCount(), 0);
  // flushPartial ends a line without "\n" (end of a UDP datagram).
  EXPECT_EQ(d.feed("20,0,0,2048,0,0,0").n(), 0u);
  EXPECT_EQ(d.flushPartial().n(), 1u);
  EXPECT_EQ(d.flushPartial().n(), 0u);
  EXPECT_EQ(d.sampleCount(), 3);
}

TEST(DeviceLineDecoder, TimeIsTheDeviceClockAndTheRateIsMeasured) {
  // 102.4 Hz time stamps, a profile claiming 100 Hz, samples 100, 200 and 201 removed: 3
  // dropped in 2 gaps, the rate 102.4 Hz, and every sample at its own device time.
  DeviceLineDecoder d(rawProfile(100.0));
  EXPECT_EQ(d.measuredRate_hz(), 0.0);
  std::string in;
  std::vector<int> kept;
  for (int k = 0; k < 600; ++k) {
    if (k == 100 || k == 200 || k == 201) continue;
    in += lineAt(1234.0 + t102(k));
    kept.push_back(k);
  }
  EXPECT_EQ(d.feed(in.substr(0, 1)).n(), 0u);
  EXPECT_EQ(d.measuredRate_hz(), 0.0);
  const Recording c = d.feed(in.substr(1));
  ASSERT_EQ(c.n(), 597u);
  EXPECT_EQ(d.droppedSamples(), 3);
  EXPECT_EQ(d.gapCount(), 2);
  EXPECT_NEAR(d.measuredRate_hz(), 102.4, 1e-6);
  // The chunk carries the nominal rate; the times are the device's, never nominal ones.
  EXPECT_EQ(c.rate_hz, 100.0);
  for (std::size_t i = 0; i < c.n(); ++i)
    ASSERT_NEAR(c.t_s[i], t102(kept[i]) / 1000.0, 1e-12) << "sample " << i;
  EXPECT_NEAR(c.t_s.back(), 599 / 102.4, 1e-12);
}

TEST(DeviceLineDecoder, RandomDropsAreCountedExactly) {
  // 1 % of the samples of a 102.4 Hz device removed at random (some in a row).
  DeviceLineDecoder d(rawProfile(100.0));
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::string in;
  int removed = 0;
  for (int k = 0; k < 20000; ++k) {
    if (k > 0 && k < 19999 && u(rng) < 0.01) {
      ++removed;
      continue;
    }
    in += lineAt(t102(k));
  }
  ASSERT_GT(removed, 150);
  // Fed in pieces of 1000 bytes, as a serial port delivers them.
  std::size_t n = 0;
  for (std::size_t at = 0; at < in.size(); at += 1000)
    n += d.feed(std::string_view(in).substr(at, 1000)).n();
  EXPECT_EQ(n, static_cast<std::size_t>(20000 - removed));
  EXPECT_EQ(d.droppedSamples(), removed);
  EXPECT_NEAR(d.measuredRate_hz(), 102.4, 1e-6);
}

TEST(DeviceLineDecoder, IntegerMillisecondsAndATwoSecondGap) {
  // A device printing millis() at 102.4 Hz (steps of 9 and 10 ms) stops for about 2 s:
  // samples 1000..1203 are missing (204), the rate comes from the device clock.
  DeviceLineDecoder d(rawProfile(100.0));
  std::string in;
  for (int k = 0; k < 3000; ++k) {
    if (k >= 1000 && k < 1204) continue;
    in += std::to_string(std::llround(t102(k))) + ",0,0,2048,0,0,0\n";
  }
  const Recording c = d.feed(in);
  ASSERT_EQ(c.n(), 3000u - 204u);
  EXPECT_EQ(d.droppedSamples(), 204);
  EXPECT_EQ(d.gapCount(), 1);
  EXPECT_NEAR(d.measuredRate_hz(), 102.4, 0.01);
  EXPECT_NEAR(c.t_s.back(), std::round(t102(2999)) / 1000.0, 1e-12);
}

TEST(DeviceLineDecoder, SlowerDeviceThanItsProfile) {
  // Profile 200 Hz, device 100 Hz: every step is a "gap" by the nominal rule, yet the rate
  // is reported from the time stamps so the mismatch can be shown.
  DeviceLineDecoder d(rawProfile(200.0));
  std::string in;
  for (int k = 0; k < 50; ++k) in += lineAt(10.0 * k);
  ASSERT_EQ(d.feed(in).n(), 50u);
  EXPECT_NEAR(d.measuredRate_hz(), 100.0, 1e-9);
  EXPECT_EQ(d.gapCount(), 49);
}

TEST(DeviceProfile, BundledProfilesLoad) {
  const std::filesystem::path dir = gimballab::test::resources("devices");
  int count = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    if (e.path().extension() != ".json") continue;
    ++count;
    auto p = loadDeviceProfile(e.path().string());
    ASSERT_TRUE(p.has_value()) << p.error().message;
    EXPECT_FALSE(p->name.empty());
    EXPECT_TRUE(p->validate().empty());
  }
  EXPECT_GE(count, 3) << dir;
  auto bmi = loadDeviceProfile((dir / "bmi160-raw.json").string());
  ASSERT_TRUE(bmi.has_value());
  EXPECT_NEAR(bmi->accToSi() * 2048.0, 9.81, 1e-9);
  EXPECT_NEAR(bmi->gyrToSi() * 16.4, math::kRadPerDeg, 1e-9);
  EXPECT_EQ(bmi->baud, 115200);
  EXPECT_DOUBLE_EQ(bmi->rate_hz, 204.8);
  auto si = loadDeviceProfile((dir / "generic-si.json").string());
  ASSERT_TRUE(si.has_value());
  EXPECT_EQ(si->accToSi(), 1.0);
  EXPECT_EQ(si->gyrToSi(), 1.0);
}

TEST(DeviceProfile, DefaultsAndOptionalFields) {
  const DeviceProfile dflt;
  EXPECT_TRUE(dflt.validate().empty());
  EXPECT_EQ(dflt.baud, 115200);
  EXPECT_EQ(dflt.rate_hz, 100.0);
  auto p = parseDeviceProfile(
      R"({"name":"x","rate_hz":50,"acc":{"unit":"m/s^2","scale":2},"gyr":{"unit":"rad/s","scale":0.5}})",
      "x.json");
  ASSERT_TRUE(p.has_value()) << p.error().message;
  EXPECT_EQ(p->baud, 115200);
  EXPECT_EQ(p->stall_s, 1.0);
  EXPECT_EQ(p->accToSi(), 2.0);
  EXPECT_EQ(p->gyrToSi(), 0.5);
}

TEST(DeviceProfile, MissingFileIsAnIoError) {
  auto p = loadDeviceProfile("/nonexistent/profile.json");
  ASSERT_FALSE(p.has_value());
  EXPECT_EQ(p.error().kind, ErrorKind::Io);
  EXPECT_EQ(p.error().where.file, "/nonexistent/profile.json");
  EXPECT_EQ(p.error().message.rfind("/nonexistent/profile.json: cannot open device profile", 0), 0u)
      << p.error().message;
}

TEST(DeviceProfile, FileWithABadFieldNamesFileAndField) {
  const std::string path = temp("bad.json");
  std::ofstream(path)
      << R"({"name":"x","rate_hz":-5,"acc":{"unit":"g","scale":1},"gyr":{"unit":"deg/s","scale":1}})";
  auto p = loadDeviceProfile(path);
  std::filesystem::remove(path);
  ASSERT_FALSE(p.has_value());
  EXPECT_EQ(p.error().kind, ErrorKind::Format);
  EXPECT_EQ(p.error().where.file, path);
  EXPECT_EQ(p.error().where.field, "rate_hz");
  EXPECT_NE(p.error().message.find("rate_hz must be a positive number"), std::string::npos)
      << p.error().message;
}

struct BadProfile {
  const char* json;
  const char* expect;  // in the message
  const char* field;   // where.field
};

class BadProfiles : public testing::TestWithParam<BadProfile> {};

TEST_P(BadProfiles, NameTheField) {
  const BadProfile& b = GetParam();
  auto p = parseDeviceProfile(b.json, "my.json");
  ASSERT_FALSE(p.has_value());
  const Error& e = p.error();
  EXPECT_EQ(e.kind, ErrorKind::Format);
  EXPECT_EQ(e.where.file, "my.json");
  EXPECT_EQ(e.where.field, b.field);
  EXPECT_EQ(e.message.rfind("my.json: ", 0), 0u) << e.message;
  EXPECT_NE(e.message.find(b.expect), std::string::npos) << e.message;
}

INSTANTIATE_TEST_SUITE_P(
    DeviceProfile, BadProfiles,
    testing::Values(
        BadProfile{"{", "not valid JSON", ""},
        BadProfile{R"({"name":"x","rate_hz":1e400})", "not valid JSON", ""},
        BadProfile{
            R"({"name":"x","rate_hz":100,"acc":{"unit":"g","scale":1e308},"gyr":{"unit":"deg/s","scale":1}})",
            "acc scale is too large", "acc.scale"},
        BadProfile{"[1,2]", "must be a JSON object", ""},
        BadProfile{R"({"format":"other","name":"x"})", "'format'", "format"},
        BadProfile{
            R"({"rate_hz":100,"acc":{"unit":"g","scale":1},"gyr":{"unit":"deg/s","scale":1}})",
            "'name'", "name"},
        BadProfile{R"({"name":"","rate_hz":100})", "'name'", "name"},
        BadProfile{R"({"name":"x","acc":{"unit":"g","scale":1},"gyr":{"unit":"deg/s","scale":1}})",
                   "'rate_hz'", "rate_hz"},
        BadProfile{R"({"name":"x","rate_hz":"100"})", "'rate_hz' must be a number", "rate_hz"},
        BadProfile{
            R"({"name":"x","rate_hz":100,"acc":{"unit":"mg","scale":1},"gyr":{"unit":"deg/s","scale":1}})",
            "acc unit", "acc.unit"},
        BadProfile{
            R"({"name":"x","rate_hz":100,"acc":{"unit":"g","scale":1},"gyr":{"unit":"deg/s","scale":0}})",
            "gyr scale", "gyr.scale"},
        BadProfile{
            R"({"name":"x","rate_hz":100,"acc":{"unit":"g"},"gyr":{"unit":"deg/s","scale":1}})",
            "'acc.scale'", "acc.scale"},
        BadProfile{
            R"({"name":"x","rate_hz":100,"acc":{"scale":1},"gyr":{"unit":"deg/s","scale":1}})",
            "'acc.unit'", "acc.unit"},
        BadProfile{R"({"name":"x","rate_hz":100,"acc":{"unit":"g","scale":1}})", "'gyr'", "gyr"},
        BadProfile{
            R"({"name":"x","baud":"fast","rate_hz":100,"acc":{"unit":"g","scale":1},"gyr":{"unit":"deg/s","scale":1}})",
            "'baud'", "baud"},
        BadProfile{
            R"({"name":"x","baud":9600.5,"rate_hz":100,"acc":{"unit":"g","scale":1},"gyr":{"unit":"deg/s","scale":1}})",
            "'baud' must be a positive integer", "baud"},
        BadProfile{
            R"({"name":"x","rate_hz":100,"stall_s":0,"acc":{"unit":"g","scale":1},"gyr":{"unit":"deg/s","scale":1}})",
            "stall_s", "stall_s"}));
