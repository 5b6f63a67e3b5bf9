// The device clock as the truth for live data: a real NilsPod Ferraris recording streamed as
// device lines over UDP at 102.4 Hz behind a profile that says 100 Hz gives the gyro scales of
// the same recording with its given sections; the rate warning and the drops are stored in
// the session; 1 % random drops and a 2 s gap are counted and leave the turn angles right;
// the statistics and the counter of the line decoder.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>

#include "core/calibration/ferraris_calibration.hpp"
#include "core/calibration/ferraris_sections.hpp"
#include "core/calibration/section_source.hpp"
#include "core/guided/guided_session.hpp"
#include "core/io/device_lines.hpp"
#include "core/io/live_stream.hpp"
#include "core/io/nilspod_ble_transport.hpp"
#include "core/guided/source_factory.hpp"
#include "core/protocols/protocol_simulator.hpp"
#include "core/io/recording_loader.hpp"
#include "core/io/stream_statistics.hpp"
#include "core/math/rotation.hpp"
#include "core/protocols/simulated_stream.hpp"
#include "core/session/session_reader.hpp"
#include "protocols/protocol_test_util.hpp"
#include "test_paths.hpp"

namespace {

using namespace gimballab::core;
namespace fs = std::filesystem;
namespace cal = gimballab::core::calibration;

constexpr double kDeviceHz = 102.4;
constexpr double kLsbPerG = 2048.0;     // BMI160 at +-16 g
constexpr double kLsbPerDps = 16.4;     // BMI160 at +-2000 deg/s

struct TempDir {
  std::string path;
  explicit TempDir(const std::string& name) : path(gimballab::test::tempPath("live_timing", name)) {
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() { fs::remove_all(path); }
};

/// The imucal NilsPod session (raw counts, 204.8 Hz, nine labelled sections) at 102.4 Hz:
/// every second sample, as a NilsPod set to 102.4 Hz records it. Raw counts and the given
/// sections on the new sample indices.
struct RawSession {
  std::vector<std::array<double, 6>> counts;
  cal::FerrarisSections sections;
};

std::optional<RawSession> realSessionAt102Hz() {
  io::LoadOptions opt;
  opt.from_acc_unit = "a.u.";
  opt.from_gyr_unit = "a.u.";
  opt.rate_hz = 204.8;
  auto rec = io::loadRecording(gimballab::test::testData("imucal/annotated_session.csv"), opt);
  if (!rec) return std::nullopt;
  auto given = cal::sectionsFromRecording(*rec);
  if (!given || !*given) return std::nullopt;
  RawSession s;
  for (std::size_t i = 0; i < rec->n(); i += 2) {
    const auto& a = rec->acc_m_s2[i];
    const auto& g = rec->gyr_rad_s[i];
    s.counts.push_back({a.x(), a.y(), a.z(), g.x(), g.y(), g.z()});
  }
  for (std::size_t k = 0; k < 9; ++k) {
    const auto r = *(**given).ranges[k];
    s.sections.ranges[k] = cal::SampleRange{(r.start + 1) / 2, (r.end + 1) / 2};
  }
  return s;
}

/// The samples in SI units at the true rate (the oracle's input).
Recording siRecording(const RawSession& s) {
  Recording r;
  r.rate_hz = kDeviceHz;
  r.units = {"m/s^2", "rad/s"};
  for (std::size_t k = 0; k < s.counts.size(); ++k) {
    const auto& c = s.counts[k];
    r.t_s.push_back(static_cast<double>(k) / kDeviceHz);
    const double a = math::kGravity_m_s2 / kLsbPerG, g = math::kRadPerDeg / kLsbPerDps;
    r.acc_m_s2.emplace_back(c[0] * a, c[1] * a, c[2] * a);
    r.gyr_rad_s.emplace_back(c[3] * g, c[4] * g, c[5] * g);
  }
  return r;
}

/// A BMI160 profile in raw counts that claims 100 Hz.
io::DeviceProfile claims100Hz() {
  io::DeviceProfile p;
  p.name = "NilsPod raw counts, rate left at 100 Hz";
  p.acc_scale = 1.0 / kLsbPerG;
  p.gyr_scale = 1.0 / kLsbPerDps;
  p.rate_hz = 100.0;
  return p;
}

/// Sends the session as device lines (t_ms from the sample counter, raw counts) to a UDP
/// stream on 127.0.0.1 and returns what the stream decoded. `integer_ms`: the time stamps
/// are whole milliseconds, as from an Arduino's millis().
Recording streamOverUdp(const RawSession& s, io::UdpStream& stream, bool integer_ms) {
  const int tx = socket(AF_INET, SOCK_DGRAM, 0);
  EXPECT_GE(tx, 0);
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(static_cast<std::uint16_t>(stream.boundPort()));
  to.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  Recording got;
  std::string lines;
  char buf[160];
  for (std::size_t k = 0; k < s.counts.size(); ++k) {
    const auto& c = s.counts[k];
    const double t_ms = static_cast<double>(k) * 1000.0 / kDeviceHz;
    if (integer_ms)
      std::snprintf(buf, sizeof buf, "%lld,%.0f,%.0f,%.0f,%.0f,%.0f,%.0f\n", static_cast<long long>(std::floor(t_ms)),
                    c[0], c[1], c[2], c[3], c[4], c[5]);
    else
      std::snprintf(buf, sizeof buf, "%.3f,%.0f,%.0f,%.0f,%.0f,%.0f,%.0f\n", t_ms, c[0], c[1], c[2], c[3], c[4], c[5]);
    lines += buf;
    if ((k + 1) % 10 == 0 || k + 1 == s.counts.size()) {
      // Ten samples per datagram, as the README's ESP32 sketch sends them.
      EXPECT_EQ(sendto(tx, lines.data(), lines.size(), 0, reinterpret_cast<sockaddr*>(&to), sizeof to),
                static_cast<ssize_t>(lines.size()));
      lines.clear();
      auto chunk = stream.read(0.0);
      EXPECT_TRUE(chunk.has_value());
      if (chunk) got.append(*chunk);
    }
  }
  close(tx);
  for (int i = 0; i < 50 && got.n() < s.counts.size(); ++i) {
    auto chunk = stream.read(0.05);
    if (chunk) got.append(*chunk);
  }
  return got;
}

double rel(double a, double b) { return std::abs(a / b - 1.0); }

}  // namespace

TEST(LiveTiming, RealNilsPodRecordingOverUdpGivesTheGyroScalesOfItsGivenSections) {
  GIMBALLAB_SKIP_WITHOUT_TEST_DATA("imucal/annotated_session.csv");
  const auto session = realSessionAt102Hz();
  ASSERT_TRUE(session.has_value());
  ASSERT_GT(session->counts.size(), 4000u);

  // The oracle: the recording with its given sections at its true rate.
  cal::FerrarisParams fp;
  fp.expected_angle_deg = -360.0;  // imucal's convention for this recording (example_cal.json)
  fp.rate_hz = kDeviceHz;
  const auto oracle = cal::computeFerraris(siRecording(*session), session->sections, fp);
  ASSERT_TRUE(oracle.has_value()) << oracle.error().message;

  for (const bool integer_ms : {false, true}) {
    SCOPED_TRACE(integer_ms ? "whole-millisecond time stamps" : "time stamps with 3 decimals");
    io::UdpStream stream(0, claims100Hz(), "127.0.0.1");
    ASSERT_TRUE(stream.open().has_value());
    Recording live = streamOverUdp(*session, stream, integer_ms);
    ASSERT_EQ(live.n(), session->counts.size());
    EXPECT_EQ(stream.decoder()->malformedCount(), 0);
    EXPECT_EQ(stream.decoder()->droppedSamples(), 0);

    // The device clock gives the real rate and the warning against the profile's 100 Hz.
    const auto stats = io::streamStatistics(live, stream.decoder()->profile().rate_hz);
    EXPECT_NEAR(stats.measuredRate_hz(), kDeviceHz, kDeviceHz * 1e-4);
    EXPECT_NEAR(stream.decoder()->measuredRate_hz(), kDeviceHz, kDeviceHz * 1e-4);
    EXPECT_NEAR(guided::measuredRate_hz(live), kDeviceHz, kDeviceHz * 1e-4);
    EXPECT_EQ(stats.droppedSamples(), 0);
    const auto warning = stats.rateWarning("udp 127.0.0.1");
    ASSERT_TRUE(warning.has_value());
    EXPECT_EQ(warning->kind, WarningKind::Timing);
    EXPECT_NE(warning->message.find("102.4 Hz"), std::string::npos) << warning->message;
    EXPECT_NE(warning->message.find("100 Hz"), std::string::npos) << warning->message;

    // The live data finds its own sections (no operator's marks) and is calibrated with the
    // rate of its time stamps: the gyro scales are those of the given sections.
    live.rate_hz = guided::measuredRate_hz(live);
    cal::SectionRequest req;
    req.use_annotated = false;
    const auto choice = cal::chooseSections(live, req);
    ASSERT_TRUE(choice.has_value()) << choice.error().message;
    cal::FerrarisParams lp = fp;
    lp.rate_hz = live.rate_hz;
    const auto streamed = cal::computeFerraris(live, choice->sections, lp);
    ASSERT_TRUE(streamed.has_value()) << streamed.error().message;
    const auto& o = oracle->info;
    const auto& s = streamed->info;
    for (int i = 0; i < 3; ++i) {
      std::printf("[ gyro scale %c ] device lines %.5f  given sections %.5f  (%+.3f %%)\n", "xyz"[i], s.K_g(i, i),
                  o.K_g(i, i), 100.0 * (s.K_g(i, i) / o.K_g(i, i) - 1.0));
      EXPECT_LT(rel(s.K_g(i, i), o.K_g(i, i)), 1e-3) << "K_g " << i;
      EXPECT_LT(rel(s.K_a(i, i), o.K_a(i, i)), 1e-3) << "K_a " << i;
    }
    // With the profile's nominal rate (the field test's 2.4 % off when sums over samples were
    // divided by it) the turns are still integrated over the device's time stamps.
    lp.rate_hz = 100.0;
    const auto nominal = cal::computeFerraris(live, choice->sections, lp);
    ASSERT_TRUE(nominal.has_value());
    for (int i = 0; i < 3; ++i) EXPECT_LT(rel(nominal->info.K_g(i, i), o.K_g(i, i)), 1e-3) << "K_g " << i;
  }
}

namespace {

/// A simulated Ferraris session at 102.4 Hz pushed into a guided session as a device whose
/// profile says 100 Hz, losing the samples `lost(i)` says. Returns the result and the count
/// of samples lost.
struct DeviceRun {
  guided::GuidedResult result;
  std::size_t lost = 0;
  std::string path;
  Recording stored;
  std::vector<protocols::StepMarker> markers;
  std::int64_t dropped_live = 0;
  std::optional<Warning> live_warning;
};

template <class Lost>
DeviceRun runDevice(const TempDir& dir, const gimbal::SimulationParams& sim, Lost lost) {
  DeviceRun out;
  guided::GuidedSessionSetup setup;
  setup.sensor_id = "NilsPodX-6F13";
  setup.protocol = "ferraris-gimbal";
  setup.repetitions = 1;
  setup.source = *guided::SourceSettings::fromSpec("udp:5005");
  setup.simulation = sim;
  setup.session_dir = dir.path + "/sessions";
  setup.store_root = dir.path + "/store";
  auto session = guided::GuidedSession::create(setup, 1.8e9);
  EXPECT_TRUE(session.has_value()) << (session ? "" : session.error().message);
  if (!session) return out;
  auto stream = protocols::SimulatedStream::autoOperator(session->protocol(), sim);
  EXPECT_TRUE(stream.has_value()) << (stream ? "" : stream.error().message);
  if (!stream) return out;
  std::size_t index = 0;
  while (!session->readyToFinish() && !stream->finished()) {
    const Recording r = stream->nextSamples(40);
    Recording kept;
    kept.rate_hz = 100.0;  // what the device profile claims
    kept.units = r.units;
    for (std::size_t i = 0; i < r.n(); ++i, ++index) {
      if (lost(index)) {
        ++out.lost;
        continue;
      }
      kept.t_s.push_back(r.t_s[i]);
      kept.acc_m_s2.push_back(r.acc_m_s2[i]);
      kept.gyr_rad_s.push_back(r.gyr_rad_s[i]);
    }
    if (kept.n() > 0) {
      EXPECT_TRUE(session->push(kept).has_value());
    }
  }
  if (!session->readyToFinish()) {
    std::string said;
    for (const auto& m : session->takeMessages()) said += m.text + "\n";
    ADD_FAILURE() << "not finished: " << session->engine()->progress().text << "\n" << said;
  }
  out.dropped_live = session->timing().droppedSamples();
  out.live_warning = session->timing().rateWarning();
  out.markers = session->markers();
  out.stored = session->recording();
  out.path = session->path();
  out.result = session->finish();
  return out;
}

/// Angle of a turn over [start, end) from the time stamps (trapezoid over the real sample
/// intervals), deg; and the same as a sample count over the rate (what drops shorten).
double turnAngle_deg(const Recording& r, cal::SampleRange range, const Eigen::Vector3d& bias) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (std::size_t i = range.start + 1; i < range.end; ++i)
    sum += 0.5 * (r.gyr_rad_s[i] + r.gyr_rad_s[i - 1] - 2.0 * bias) * (r.t_s[i] - r.t_s[i - 1]);
  return sum.norm() * math::kDegPerRad;
}
double countedAngle_deg(const Recording& r, cal::SampleRange range, const Eigen::Vector3d& bias, double rate_hz) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (std::size_t i = range.start; i < range.end; ++i) sum += r.gyr_rad_s[i] - bias;
  return sum.norm() / rate_hz * math::kDegPerRad;
}

void expectGyroNearTruth(const guided::GuidedResult& r, const gimbal::ImuErrors& truth) {
  ASSERT_TRUE(r.ok) << r.summary;
  ASSERT_TRUE(r.calibration.has_value());
  const auto& c = r.calibration->outcome.result.info;
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(c.K_g(i, i), truth.K_g(i, i), 3e-3) << "K_g " << i;
    EXPECT_NEAR(c.K_a(i, i), truth.K_a(i, i), 2e-3) << "K_a " << i;
  }
}

}  // namespace

TEST(LiveTiming, RateWarningAndRealRateAreStoredInTheSession) {
  TempDir dir("warning");
  auto sim = gimballab::test::realisticSimulation(31);
  sim.rate_hz = kDeviceHz;
  const DeviceRun run = runDevice(dir, sim, [](std::size_t) { return false; });
  ASSERT_TRUE(run.live_warning.has_value());  // known while the session runs
  EXPECT_EQ(run.live_warning->kind, WarningKind::Timing);
  expectGyroNearTruth(run.result, sim.imu);
  EXPECT_NEAR(run.result.measured_rate_hz, kDeviceHz, 1e-3);
  EXPECT_DOUBLE_EQ(run.result.nominal_rate_hz, 100.0);
  EXPECT_EQ(run.result.dropped_samples, 0);
  ASSERT_EQ(run.result.warnings.size(), 1u);
  EXPECT_EQ(run.result.warnings[0].kind, WarningKind::Timing);

  auto reader = session::SessionReader::open(run.path);
  ASSERT_TRUE(reader.has_value()) << reader.error().message;
  const auto& values = reader->meta().values;
  ASSERT_TRUE(values.count("measured_rate_hz"));
  EXPECT_NEAR(*guided::parseNumber(values.at("measured_rate_hz")), kDeviceHz, 1e-3);
  EXPECT_EQ(values.at("nominal_rate_hz"), "100");
  EXPECT_EQ(values.at("dropped_samples"), "0");
  ASSERT_TRUE(values.count("rate_warning"));
  EXPECT_EQ(values.at("rate_warning"), run.result.warnings[0].message);
  // Also a note of kind "warning".
  std::size_t warned = 0;
  for (const auto& n : reader->notes())
    if (n.text.starts_with("warning (timing)")) {
      ++warned;
      EXPECT_EQ(n.kind, session::NoteKind::kWarning) << n.text;
    }
  EXPECT_EQ(warned, 1u);

  // `gimballab-cli info` on the session reports the real rate and the typed warning.
  const char* cli = std::getenv("GIMBALLAB_CLI");
  if (!cli || !fs::exists(cli)) {
    GTEST_SKIP() << "GIMBALLAB_CLI not set: info not checked";
  }
  const std::string out = dir.path + "/info.json";
  ASSERT_EQ(std::system(("'" + std::string(cli) + "' info '" + run.path + "' --json > '" + out + "'").c_str()), 0);
  std::ifstream f(out);
  const auto j = nlohmann::json::parse(f, nullptr, false);
  ASSERT_FALSE(j.is_discarded());
  EXPECT_NEAR(j.at("sampling_rate_hz").get<double>(), kDeviceHz, 1e-3);
  bool timing = false;
  for (const auto& d : j.at("warning_details")) timing |= d.at("kind") == "timing" && d.at("field") == "rate_warning";
  EXPECT_TRUE(timing) << j.dump();
  const std::string text = dir.path + "/info.txt";
  ASSERT_EQ(std::system(("'" + std::string(cli) + "' info '" + run.path + "' > '" + text + "'").c_str()), 0);
  std::ifstream t(text);
  std::stringstream ss;
  ss << t.rdbuf();
  EXPECT_NE(ss.str().find("sampling rate:  102.4"), std::string::npos) << ss.str();
}

TEST(LiveTiming, RandomDropsAndAGapAreCountedAndTheTurnsStayRight) {
  TempDir dir("drops");
  auto sim = gimballab::test::realisticSimulation(32);
  sim.rate_hz = kDeviceHz;
  // 1 % of the samples lost at random, and 2 s (205 samples) lost in one piece while the
  // gimbal is moved from the first hold to the second (sample 700 on; a gap inside a hold
  // rightly costs the hold, which the simulated operator would not repeat).
  std::mt19937 rng(7);
  std::bernoulli_distribution drop(0.01);
  std::vector<bool> lostAt(200000);
  for (std::size_t i = 0; i < lostAt.size(); ++i) lostAt[i] = drop(rng);
  const std::size_t gapFrom = 700, gapLen = 205;
  for (std::size_t i = gapFrom; i < gapFrom + gapLen; ++i) lostAt[i] = true;
  // The neighbours of the gap arrive, so the gap is one step of 206 intervals.
  lostAt[gapFrom - 1] = lostAt[gapFrom + gapLen] = false;
  const DeviceRun run = runDevice(dir, sim, [&](std::size_t i) { return i < lostAt.size() && lostAt[i]; });
  ASSERT_GT(run.lost, gapLen + 50);
  // Every lost sample is counted (two neighbouring random drops make one longer gap: still
  // counted sample by sample).
  EXPECT_EQ(run.dropped_live, static_cast<std::int64_t>(run.lost));
  EXPECT_EQ(run.result.dropped_samples, static_cast<std::int64_t>(run.lost));
  bool lostWarning = false;
  for (const auto& w : run.result.warnings) lostWarning |= w.kind == WarningKind::SamplesLost;
  EXPECT_TRUE(lostWarning);
  // The engine integrated the turns on the device clock: each turn of 360 deg measures 360
  // (times the gyro scale error) on the stored data, and the calibration is right.
  expectGyroNearTruth(run.result, sim.imu);
  EXPECT_NEAR(run.result.measured_rate_hz, kDeviceHz, 1e-3);
  const auto& sections = run.result.calibration->sections.sections;
  // The gyro bias of the raw data (rad/s): its mean over the six holds.
  Eigen::Vector3d bias = Eigen::Vector3d::Zero();
  std::size_t still = 0;
  for (std::size_t k = 0; k < 6; ++k)
    for (std::size_t i = sections.ranges[k]->start; i < sections.ranges[k]->end; ++i, ++still) bias += run.stored.gyr_rad_s[i];
  bias /= static_cast<double>(still);
  std::size_t lostInTurns = 0;
  for (int axis = 0; axis < 3; ++axis) {
    const auto range = sections.ranges[static_cast<std::size_t>(6 + axis)];
    ASSERT_TRUE(range.has_value());
    // Raw gyro = K (omega) + b: a turn read from the raw data is 360 deg times the scale,
    // on the device clock; counted sample by sample it would come out short by the drops.
    const double scale = sim.imu.K_g(axis, axis);
    const double onClock = turnAngle_deg(run.stored, *range, bias) / scale;
    const double counted = countedAngle_deg(run.stored, *range, bias, kDeviceHz) / scale;
    std::printf("[ turn %c ] %.2f deg on the device clock, %.2f deg counting samples\n", "xyz"[axis], onClock, counted);
    EXPECT_NEAR(onClock, 360.0, 1.5) << "xyz"[axis];
    const double span_s = run.stored.t_s[range->end - 1] - run.stored.t_s[range->start];
    lostInTurns += static_cast<std::size_t>(std::lround(span_s * kDeviceHz)) + 1 - range->size();
  }
  EXPECT_GT(lostInTurns, 0u);  // the drops did hit the turns
}

TEST(StreamStatistics, RateJitterDropsAndTheWarning) {
  io::StreamStatistics s(100.0);
  EXPECT_EQ(s.measuredRate_hz(), 0.0);
  EXPECT_FALSE(s.rateWarning().has_value());
  // Whole-millisecond stamps of a 102.4 Hz device: steps of 9 and 10 ms.
  for (int k = 0; k < 1024; ++k) s.add(std::floor(k * 1000.0 / 102.4) / 1000.0);
  EXPECT_NEAR(s.measuredRate_hz(), 102.4, 0.01);
  EXPECT_GT(s.jitter_s(), 3e-4);
  EXPECT_LT(s.jitter_s(), 6e-4);
  EXPECT_EQ(s.droppedSamples(), 0);
  ASSERT_TRUE(s.rateWarning("udp x").has_value());
  EXPECT_EQ(s.rateWarning()->kind, WarningKind::Timing);
  // 0.4 % off is within the tolerance.
  io::StreamStatistics near(100.0);
  for (int k = 0; k < 500; ++k) near.add(k / 100.4);
  EXPECT_FALSE(near.rateWarning().has_value());
  // A gap of 2 s at 100 Hz: 200 samples missing; time going back is a restart, not a gap.
  io::StreamStatistics g(100.0);
  for (int k = 0; k < 100; ++k) g.add(k * 0.01);
  for (int k = 300; k < 400; ++k) g.add(k * 0.01);  // samples 100..299 missing
  g.add(0.0);
  g.add(0.01);
  EXPECT_EQ(g.droppedSamples(), 200);
  EXPECT_EQ(g.gaps(), 1);
  EXPECT_EQ(g.restarts(), 1);
  EXPECT_NEAR(g.longestGap_s(), 2.01, 1e-9);
  // A counter that saw the same loss does not count it twice; one that saw more wins.
  g.addCounterDrops(200);
  EXPECT_EQ(g.droppedSamples(), 200);
  g.addCounterDrops(3);
  EXPECT_EQ(g.droppedSamples(), 203);
  ASSERT_TRUE(g.dropWarning().has_value());
  EXPECT_EQ(g.dropWarning()->kind, WarningKind::SamplesLost);
  EXPECT_NE(g.summary().find("203 dropped"), std::string::npos) << g.summary();
}

TEST(DeviceLineDecoder, ASampleCounterCountsTheDropsAcrossItsWrap) {
  auto p = io::parseDeviceProfile(
      R"({"name": "with counter", "acc": {"unit": "g", "scale": 1}, "gyr": {"unit": "deg/s", "scale": 1},
          "rate_hz": 100, "counter": {"modulo": 256}})",
      "counter.json");
  ASSERT_TRUE(p.has_value()) << p.error().message;
  EXPECT_TRUE(p->counter);
  EXPECT_DOUBLE_EQ(p->counter_modulo, 256.0);
  io::DeviceLineDecoder d(*p);
  std::string lines;
  // Counters 250..259 modulo 256 with 253 and 2 missing; the time stamps show no gap (a device
  // that stamps on sending), so only the counter tells.
  int t = 0;
  for (int c = 250; c < 260; ++c) {
    if (c == 253 || c == 258) continue;
    lines += std::to_string(t) + ",0,0,1,0,0,0," + std::to_string(c % 256) + "\n";
    t += 10;
  }
  lines += "90,0,0,1,0,0,0\n";  // a line without the counter is malformed
  lines += "100,0,0,1,0,0,0,300\n";  // beyond the wrap: malformed
  const Recording r = d.feed(lines);
  EXPECT_EQ(r.n(), 8u);
  EXPECT_EQ(d.counterDrops(), 2);
  EXPECT_EQ(d.droppedSamples(), 2);
  const auto bad = d.takeMalformed();
  ASSERT_EQ(bad.size(), 2u);
  EXPECT_NE(bad[0].reason.find("expected 8 fields"), std::string::npos) << bad[0].reason;
  EXPECT_NE(bad[1].reason.find("counter"), std::string::npos) << bad[1].reason;
  // A profile with a bad modulo names the field.
  auto badProfile = io::parseDeviceProfile(
      R"({"name": "x", "acc": {"unit": "g", "scale": 1}, "gyr": {"unit": "deg/s", "scale": 1},
          "rate_hz": 100, "counter": {"modulo": 2.5}})",
      "bad.json");
  ASSERT_FALSE(badProfile.has_value());
  EXPECT_EQ(badProfile.error().where.field, "counter.modulo");
  auto badType = io::parseDeviceProfile(
      R"({"name": "x", "acc": {"unit": "g", "scale": 1}, "gyr": {"unit": "deg/s", "scale": 1},
          "rate_hz": 100, "counter": "yes"})",
      "bad.json");
  ASSERT_FALSE(badType.has_value());
  EXPECT_EQ(badType.error().where.field, "counter");
}

TEST(LiveTiming, ANilsPodOverBluetoothRunsTheSessionThroughTheSourceFactory) {
  // "ble:ADDRESS" made by the source factory, the radio a simulated NilsPod streaming a
  // simulated Ferraris session at 102.4 Hz in counts (+-16 g, +-2000 deg/s): the samples go
  // through the same pipeline as any device and give the simulated sensor's calibration.
  TempDir dir("ble");
  auto sim = gimballab::test::realisticSimulation(33);
  sim.rate_hz = kDeviceHz;
  guided::GuidedSessionSetup setup;
  setup.sensor_id = "NilsPodX-6F13";
  setup.protocol = "ferraris-gimbal";
  setup.repetitions = 1;
  setup.source = *guided::SourceSettings::fromSpec("ble:C4:9E:8A:12:6F:13");
  EXPECT_EQ(setup.source.spec(), "ble:C4:9E:8A:12:6F:13");
  setup.simulation = sim;
  setup.session_dir = dir.path + "/sessions";
  setup.store_root = dir.path + "/store";
  auto session = guided::GuidedSession::create(setup, 1.8e9);
  ASSERT_TRUE(session.has_value()) << session.error().message;
  // No transport registered: a clear error.
  io::nilspod_ble::setTransportFactory({});
  auto none = guided::makeSource(session->setup(), session->protocol());
  ASSERT_FALSE(none.has_value());
  EXPECT_NE(none.error().message.find("not available"), std::string::npos) << none.error().message;
  const auto p = protocols::findProtocol("ferraris-gimbal");
  ASSERT_TRUE(p.has_value());
  io::nilspod_ble::FakePeripheral::Options o;
  o.samples = protocols::simulateProtocol(*p, sim).recording;
  o.per_notification = 2;
  o.notifications_per_wait = 40;
  o.lost = {700, 701, 702, 4000};
  io::nilspod_ble::setTransportFactory([o] { return std::make_unique<io::nilspod_ble::FakePeripheral>(o); });
  auto source = guided::makeSource(session->setup(), session->protocol());
  ASSERT_TRUE(source.has_value()) << source.error().message;
  EXPECT_EQ((*source)->name(), "ble C4:9E:8A:12:6F:13");
  for (int i = 0; i < 100000 && !session->readyToFinish(); ++i) {
    auto chunk = (*source)->read(0.0);
    ASSERT_TRUE(chunk.has_value()) << chunk.error().message;
    ASSERT_TRUE(session->push(*chunk).has_value());
    session->setCounterDrops((*source)->counterDrops());
  }
  ASSERT_TRUE(session->readyToFinish());
  EXPECT_EQ((*source)->counterDrops(), 4);
  (*source)->close();
  const auto r = session->finish();
  expectGyroNearTruth(r, sim.imu);
  EXPECT_NEAR(r.measured_rate_hz, kDeviceHz, 1e-6);
  EXPECT_DOUBLE_EQ(r.nominal_rate_hz, kDeviceHz);
  // The counter and the time stamps (from the counter) tell the same drops: counted once.
  EXPECT_EQ(r.dropped_samples, 4);
  io::nilspod_ble::setTransportFactory({});
}
