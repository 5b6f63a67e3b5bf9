// Time stamps are the truth (docs/ALGORITHMS.md, "Time stamps"): what the time stamps of a
// recording show (core/sample_timing.hpp), each reader's gap detection, every filter on varying
// intervals, and the results that lost samples used to bend: a Ferraris calibration and a
// steps18 evaluation with 1 % of their samples dropped at random, and NilsPodLib's synchronised
// session, whose slave repeats a counter value.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>

#include "core/calibration/calibrate_recording.hpp"
#include "core/evaluation/evaluation.hpp"
#include "core/filters/filter_registry.hpp"
#include "core/filters/vqf.hpp"
#include "core/io/recording_csv.hpp"
#include "core/io/recording_loader.hpp"
#include "core/math/rotation.hpp"
#include "core/protocols/protocol_simulator.hpp"
#include "core/sample_timing.hpp"
#include "core/session/session_reader.hpp"
#include "core/session/session_writer.hpp"
#include "test_paths.hpp"

namespace gimballab::test {
namespace {

using core::Recording;
using core::SampleTiming;
using core::Warning;
using core::WarningKind;
namespace flt = core::filters;
namespace cal = core::calibration;
namespace ev = core::evaluation;
namespace pr = core::protocols;
namespace gm = core::gimbal;

/// t_s of n samples at `rate`, as i / rate.
std::vector<double> evenTimes(std::size_t n, double rate) {
  std::vector<double> t(n);
  for (std::size_t i = 0; i < n; ++i) t[i] = static_cast<double>(i) / rate;
  return t;
}

Recording withTimes(std::vector<double> t, double rate) {
  Recording r;
  r.t_s = std::move(t);
  r.acc_m_s2.assign(r.t_s.size(), Eigen::Vector3d(0, 0, 9.81));
  r.gyr_rad_s.assign(r.t_s.size(), Eigen::Vector3d::Zero());
  r.rate_hz = rate;
  r.source_path = "timing.csv";
  return r;
}

/// A copy of `rec` without a random `fraction` of its samples (never the first or last): the
/// time stamps keep the gaps, as a device losing packets or a CSV export leaves them.
Recording dropSamples(const Recording& rec, double fraction, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Recording out = rec;
  out.t_s.clear();
  out.acc_m_s2.clear();
  out.gyr_rad_s.clear();
  out.true_q_ES.clear();
  out.sections.clear();
  out.extra.clear();
  for (std::size_t i = 0; i < rec.n(); ++i) {
    if (i > 0 && i + 1 < rec.n() && u(rng) < fraction) continue;
    out.t_s.push_back(rec.t_s[i]);
    out.acc_m_s2.push_back(rec.acc_m_s2[i]);
    out.gyr_rad_s.push_back(rec.gyr_rad_s[i]);
    if (!rec.true_q_ES.empty()) out.true_q_ES.push_back(rec.true_q_ES[i]);
  }
  return out;
}

bool hasWarning(const Recording& r, WarningKind kind, const std::string& text) {
  return std::any_of(r.warnings.begin(), r.warnings.end(), [&](const Warning& w) {
    return w.kind == kind && w.message.find(text) != std::string::npos;
  });
}

std::size_t countKind(const std::vector<Warning>& ws, WarningKind kind) {
  return static_cast<std::size_t>(
      std::count_if(ws.begin(), ws.end(), [&](const Warning& w) { return w.kind == kind; }));
}

// ---- what the time stamps show --------------------------------------------------------------

TEST(SampleTiming, EvenAndRoundedStampsAreUniform) {
  const Recording r = withTimes(evenTimes(5000, 204.8), 204.8);
  const SampleTiming t = core::analyseTiming(r);
  EXPECT_TRUE(t.uniform);
  EXPECT_EQ(t.gaps, 0u);
  EXPECT_NEAR(t.measured_rate_hz, 204.8, 1e-9);
  EXPECT_TRUE(core::sampleSteps(r).empty());
  // Stamps rounded to 6 decimals (a CSV export) are still the nominal steps.
  Recording rounded = r;
  for (double& v : rounded.t_s) v = std::round(v * 1e6) / 1e6;
  EXPECT_TRUE(core::analyseTiming(rounded).uniform);
  EXPECT_TRUE(core::sampleSteps(rounded).empty());
  EXPECT_TRUE(core::timingWarnings(rounded, core::analyseTiming(rounded)).empty());
}

TEST(SampleTiming, GapsAreCountedWithTheirMissingSamplesAndPlace) {
  std::vector<double> t;
  for (int i = 0; i < 200; ++i)
    if (i != 10 && i != 11 && i != 50 && !(i >= 120 && i < 130)) t.push_back(i * 0.01);
  const Recording r = withTimes(t, 100.0);
  const SampleTiming tm = core::analyseTiming(r);
  EXPECT_FALSE(tm.uniform);
  EXPECT_EQ(tm.gaps, 3u);
  EXPECT_EQ(tm.missing_samples, 13u);
  EXPECT_NEAR(tm.longest_gap_s, 0.11, 1e-9);
  EXPECT_EQ(tm.longest_gap_index, 117u);  // sample 130 of the complete run, index 117 here
  ASSERT_EQ(tm.gap_list.size(), 3u);
  EXPECT_EQ(tm.gap_list[0].index, 10u);
  EXPECT_EQ(tm.gap_list[0].missing, 2u);
  EXPECT_NEAR(tm.gap_list[0].start_s, 0.09, 1e-12);
  EXPECT_EQ(tm.irregular_steps, 0u);
  EXPECT_NEAR(tm.measured_rate_hz, 100.0, 1e-6);
  const auto w = core::timingWarnings(r, tm);
  ASSERT_FALSE(w.empty());
  EXPECT_EQ(w[0].kind, WarningKind::SamplesLost);
  EXPECT_NE(w[0].message.find("3 gaps in the time stamps, 13 samples missing"), std::string::npos) << w[0].message;
  EXPECT_NE(w[0].message.find("timing.csv"), std::string::npos);
  EXPECT_EQ(w[0].where.line, 117u);
  EXPECT_EQ(countKind(w, WarningKind::SamplesLost), 4u);  // the summary and the three gaps
  // The steps: nominal except after each gap.
  const auto steps = core::sampleSteps(r);
  ASSERT_EQ(steps.size(), r.n());
  EXPECT_EQ(steps[9], 0.01);
  EXPECT_NEAR(steps[10], 0.03, 1e-12);
  EXPECT_NEAR(steps[117], 0.11, 1e-12);
}

TEST(SampleTiming, RepeatedAndBackwardStampsPassNoTimeAndMakeNoPhantomGap) {
  std::vector<double> t = evenTimes(100, 100.0);
  t[40] = t[39];         // repeated
  t[70] = t[69] - 0.05;  // back by 5 samples, then on as before
  const Recording r = withTimes(t, 100.0);
  const SampleTiming tm = core::analyseTiming(r);
  EXPECT_EQ(tm.non_increasing, 2u);
  EXPECT_EQ(tm.first_non_increasing, 40u);
  // Sample 41 (71) comes two steps after the time already reached, and the sample whose stamp
  // did not increase took one of them: no gap, no irregular step.
  EXPECT_EQ(tm.gaps, 0u);
  EXPECT_EQ(tm.irregular_steps, 0u);
  const auto steps = core::sampleSteps(r);
  ASSERT_EQ(steps.size(), r.n());
  EXPECT_EQ(steps[40], 0.0);
  EXPECT_NEAR(steps[41], 0.02, 1e-12);
  EXPECT_EQ(steps[70], 0.0);
  EXPECT_NEAR(steps[71], 0.02, 1e-12);
  const auto w = core::timingWarnings(r, tm);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_EQ(w[0].kind, WarningKind::Timing);
  EXPECT_NE(w[0].message.find("time does not increase at sample 40"), std::string::npos) << w[0].message;
}

TEST(SampleTiming, IntegrationWeightsSplitAGapBetweenItsNeighbours) {
  std::vector<double> t = evenTimes(20, 10.0);
  t.erase(t.begin() + 10);  // one sample missing before index 10
  const Recording r = withTimes(t, 10.0);
  const auto steps = core::sampleSteps(r);
  const auto w = core::integrationWeights(steps, 0.1, 0, r.n());
  ASSERT_EQ(w.size(), r.n());
  EXPECT_NEAR(w[9], 0.15, 1e-12);
  EXPECT_NEAR(w[10], 0.15, 1e-12);
  double sum = 0.0;
  for (double x : w) sum += x;
  EXPECT_NEAR(sum, 2.0, 1e-12);  // the whole 20 samples' time
  // Ranges with nominal steps only need no weights.
  EXPECT_TRUE(core::integrationWeights(steps, 0.1, 0, 10).empty());
  EXPECT_TRUE(core::integrationWeights(core::sampleSteps(withTimes(evenTimes(20, 10.0), 10.0)), 0.1, 0, 20).empty());
}

// ---- each reader -----------------------------------------------------------------------------

std::string writeText(const std::string& name, const std::string& text) {
  const std::string p = tempPath("timing", name);
  std::ofstream(p) << text;
  return p;
}

TEST(ReaderGaps, CsvTimeColumnGapsAreTypedWarningsNamingTheFile) {
  std::string csv = "t_s,acc_x_m_s2,acc_y_m_s2,acc_z_m_s2,gyr_x_rad_s,gyr_y_rad_s,gyr_z_rad_s\n";
  for (int i = 0; i < 300; ++i)
    if (i != 100 && i != 101 && i != 102) csv += std::to_string(i * 0.005) + ",0,0,9.81,0,0,0\n";
  const std::string path = writeText("gaps.csv", csv);
  auto r = core::io::loadRecording(path);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_TRUE(hasWarning(*r, WarningKind::SamplesLost, "1 gap in the time stamps, 3 samples missing")) << core::warningTexts(*r).front();
  EXPECT_TRUE(hasWarning(*r, WarningKind::SamplesLost, path));
  EXPECT_TRUE(hasWarning(*r, WarningKind::SamplesLost, "between samples 99 and 100"));
  std::filesystem::remove(path);
}

TEST(ReaderGaps, CsvWithoutGapsHasNoTimingWarning) {
  std::string csv = "t_s,acc_x_m_s2,acc_y_m_s2,acc_z_m_s2,gyr_x_rad_s,gyr_y_rad_s,gyr_z_rad_s\n";
  for (int i = 0; i < 300; ++i) csv += std::to_string(i * 0.005) + ",0,0,9.81,0,0,0\n";
  const std::string path = writeText("even.csv", csv);
  auto r = core::io::loadRecording(path);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_TRUE(r->warnings.empty()) << core::warningTexts(*r).front();
  std::filesystem::remove(path);
}

TEST(ReaderGaps, NilsPodCounterJumpIsReportedOnceByTheCounter) {
  // The 11_2 sample's header promises more samples than it holds, but its counter runs through:
  // no gap. A copy with 20 samples cut out of its middle has one counter jump, reported once
  // (by the counter, not again by the time stamps).
  GIMBALLAB_SKIP_WITHOUT_TEST_DATA({"nilspod/18_0_sample/NilsPodX-6F13_20210109_162824.bin"});
  const std::string src = testData("nilspod/18_0_sample/NilsPodX-6F13_20210109_162824.bin");
  std::ifstream in(src, std::ios::binary);
  std::vector<char> b((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::size_t header = static_cast<unsigned char>(b[0]), ss = static_cast<unsigned char>(b[1]);
  std::vector<char> cut(b.begin(), b.begin() + static_cast<std::ptrdiff_t>(header + 300 * ss));
  cut.insert(cut.end(), b.begin() + static_cast<std::ptrdiff_t>(header + 320 * ss), b.end());
  // The header's sample count follows the cut (bytes 23-26 of the file, little-endian).
  std::uint32_t n_header = 0;
  std::memcpy(&n_header, &cut[23], 4);
  n_header -= 20;
  std::memcpy(&cut[23], &n_header, 4);
  const std::string path = tempPath("timing", "jump.bin");
  std::ofstream(path, std::ios::binary).write(cut.data(), static_cast<std::streamsize>(cut.size()));
  auto r = core::io::loadRecording(path);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(countKind(r->warnings, WarningKind::SamplesLost), 1u) << core::warningTexts(*r).front();
  EXPECT_TRUE(hasWarning(*r, WarningKind::SamplesLost, "20 samples lost between samples 299 and 300"));
  const SampleTiming tm = core::analyseTiming(*r);
  EXPECT_EQ(tm.gaps, 1u);
  EXPECT_EQ(tm.missing_samples, 20u);
  std::filesystem::remove(path);
}

TEST(ReaderGaps, SessionFileGapsAreTypedWarnings) {
  // A live session stores the device's time stamps; a stretch the link lost shows as a gap.
  core::io::setSessionRecordingLoader(core::session::loadSessionRecording);
  const std::string path = tempPath("timing", "gap.gimbal");
  std::filesystem::remove(path);
  core::session::SessionMeta meta;
  meta.sensor_id = "sim1";
  meta.protocol = "ferraris-gimbal";
  meta.created_utc = "2026-12-25T08:00:00.000Z";
  meta.rate_hz = 100.0;
  {
    auto w = core::session::SessionWriter::create(path, meta);
    ASSERT_TRUE(w) << w.error().message;
    std::vector<double> t;
    for (int i = 0; i < 500; ++i)
      if (i < 200 || i >= 250) t.push_back(i * 0.01);
    ASSERT_TRUE(w->appendSamples(withTimes(t, 100.0)));
    ASSERT_TRUE(w->close());
  }
  auto r = core::io::loadRecording(path);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->n(), 450u);
  EXPECT_TRUE(hasWarning(*r, WarningKind::SamplesLost, "1 gap in the time stamps, 50 samples missing"))
      << (r->warnings.empty() ? std::string("no warnings") : r->warnings.front().message);
  EXPECT_TRUE(hasWarning(*r, WarningKind::SamplesLost, "between samples 199 and 200"));
  core::io::setSessionRecordingLoader({});
  std::filesystem::remove(path);
}

TEST(ReaderGaps, BroadTrialsAreUniformByConstruction) {
  // BROAD stores no time stamps (time is i / rate): nothing to find, and nothing is invented.
  GIMBALLAB_SKIP_WITHOUT_TEST_DATA({"broad/02_undisturbed_slow_rotation_B.hdf5"});
  auto r = core::io::loadRecording(testData("broad/02_undisturbed_slow_rotation_B.hdf5"));
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_TRUE(core::analyseTiming(*r).uniform);
  EXPECT_EQ(countKind(r->warnings, WarningKind::SamplesLost), 0u);
}

// ---- NilsPod counters as NilsPodLib reads them -----------------------------------------------

TEST(NilsPodCounters, SyncedSlaveKeepsTheHeaderCountWithOneRepeatedCounterWarning) {
  // NilsPodLib (nilspodlib/utils.py, read_binary_uint8) keeps the header's n_samples when the
  // file's data differ from it by at most 2048 // sample_size bytes: 9597 of 9604 samples here;
  // it does not check the counter, so 922A's repeated value (samples 830 and 831 both
  // 5569752) is one sample more, not a corrupted stretch.
  GIMBALLAB_SKIP_WITHOUT_TEST_DATA({"nilspod/synced_sample_session/NilsPodX-922A_20190430_0933.bin"});
  auto r = core::io::loadRecording(testData("nilspod/synced_sample_session/NilsPodX-922A_20190430_0933.bin"));
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->n(), 9597u);
  std::size_t repeats = 0;
  for (const auto& w : r->warnings) {
    EXPECT_EQ(w.message.find("corrupted"), std::string::npos) << w.message;
    if (w.message.find("repeats the one before it") != std::string::npos) {
      ++repeats;
      EXPECT_EQ(w.kind, WarningKind::Timing);
      EXPECT_EQ(w.where.line, 831u);
    }
  }
  EXPECT_EQ(repeats, 1u);
  EXPECT_TRUE(hasWarning(*r, WarningKind::Metadata, "the 7 samples after sample 9596 are left out")) << core::warningTexts(*r).back();
  EXPECT_EQ(r->counter[830], r->counter[831]);
  EXPECT_EQ(r->t_s[831], r->t_s[830]);
  EXPECT_NEAR(r->t_s[832] - r->t_s[831], 1.0 / 204.8, 1e-12);
  EXPECT_NEAR(r->t_s.back(), (r->counter.back() - r->counter.front()) / 204.8, 1e-9);
  EXPECT_EQ(countKind(r->warnings, WarningKind::SamplesLost), 0u);
}

TEST(NilsPodCounters, SyncedMasterKeepsTheHeaderCount) {
  GIMBALLAB_SKIP_WITHOUT_TEST_DATA({"nilspod/synced_sample_session/NilsPodX-7FAD_20190430_0933.bin"});
  auto r = core::io::loadRecording(testData("nilspod/synced_sample_session/NilsPodX-7FAD_20190430_0933.bin"));
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->n(), 9597u);
  EXPECT_TRUE(core::analyseTiming(*r).uniform);
  EXPECT_TRUE(hasWarning(*r, WarningKind::Metadata, "they do not continue the counter"));
}

// ---- filters on varying intervals ------------------------------------------------------------

/// An ideal IMU at rest, turning about a tilted axis at a varying rate, at rest again.
Recording turningRecording(double rate, double seconds) {
  Recording r;
  r.rate_hz = rate;
  const std::size_t n = static_cast<std::size_t>(seconds * rate);
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  const Eigen::Vector3d axis = Eigen::Vector3d(0.3, 1.0, 0.2).normalized();
  for (std::size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) / rate;
    const double w = (t > 2.0 && t < seconds - 2.0) ? 0.8 * std::sin(0.7 * (t - 2.0)) + 0.6 : 0.0;
    // Exact integration of the rate held over the step before sample i.
    if (i > 0) q = q * Eigen::Quaterniond(Eigen::AngleAxisd(w / rate, axis));
    q.normalize();
    r.t_s.push_back(t);
    r.gyr_rad_s.push_back(w * axis);
    r.acc_m_s2.push_back(q.conjugate() * Eigen::Vector3d(0, 0, 9.81));
    r.true_q_ES.push_back(q);
  }
  return r;
}

double inclinationErrorDeg(const Eigen::Quaterniond& est, const Eigen::Quaterniond& truth) {
  const Eigen::Vector3d a = est.conjugate() * Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d b = truth.conjugate() * Eigen::Vector3d::UnitZ();
  return std::atan2(a.cross(b).norm(), a.dot(b)) * core::math::kDegPerRad;
}

TEST(VaryingInterval, EveryFilterStepsByTheTimeStamps) {
  const Recording full = turningRecording(200.0, 30.0);
  const Recording dropped = dropSamples(full, 0.05, 11);
  ASSERT_LT(dropped.n() * 100, full.n() * 97);
  for (const auto& f : flt::listFilters()) {
    SCOPED_TRACE(f.name);
    auto qf = flt::runFilter(f.name, {}, full, flt::InitMode::First);
    auto qd = flt::runFilter(f.name, {}, dropped, flt::InitMode::First);
    ASSERT_TRUE(qf && qd);
    // The last sample (at rest, after the turns): the dropped run ends where the full one does.
    const double e_full = inclinationErrorDeg(qf->back(), full.true_q_ES.back());
    const double e_drop = inclinationErrorDeg(qd->back(), dropped.true_q_ES.back());
    if (f.name == "gyro") {
      EXPECT_LT(e_drop, 0.05) << "gyro integration over the time stamps";
    }
    EXPECT_LT(std::abs(e_drop - e_full), 0.05) << e_full << " vs " << e_drop;
  }
  // The same dropped samples stepped by the nominal interval: the turn comes up short. This is
  // what the filters did before; it shows the check above can fail.
  std::vector<double> nominal(dropped.n(), 1.0 / 200.0);
  const flt::BatchInput in{dropped.gyr_rad_s, dropped.acc_m_s2, 0.0, nominal};
  auto qn = flt::runFilter("gyro", {}, in, flt::initialOrientation(dropped.acc_m_s2, flt::InitMode::First));
  ASSERT_TRUE(qn);
  EXPECT_GT(inclinationErrorDeg(qn->back(), dropped.true_q_ES.back()), 1.0);
}

TEST(VaryingInterval, UniformRecordingsGiveTheConstantStepResultsBitForBit) {
  const Recording full = turningRecording(200.0, 10.0);
  for (const auto& f : flt::listFilters()) {
    auto a = flt::runFilter(f.name, {}, full, flt::InitMode::Median100);
    const flt::BatchInput in{full.gyr_rad_s, full.acc_m_s2, 1.0 / 200.0};
    auto b = flt::runFilter(f.name, {}, in, flt::initialOrientation(full.acc_m_s2, flt::InitMode::Median100));
    ASSERT_TRUE(a && b);
    for (std::size_t i = 0; i < a->size(); ++i)
      ASSERT_EQ((*a)[i].coeffs(), (*b)[i].coeffs()) << f.name << " sample " << i;
  }
}

TEST(VaryingInterval, VqfKeepsItsCoefficientsOnAJitteryClockAndCountsRestInTime) {
  flt::Vqf v({}, 0.01, Eigen::Quaterniond::Identity());
  const auto c0 = v.coefficients();
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> jitter(0.008, 0.012);
  double t = 0.0;
  for (int i = 0; i < 200; ++i) {
    const double dt = jitter(rng);
    t += dt;
    v.update(Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 0, 9.81), dt);
  }
  EXPECT_EQ(v.coefficients().ts_s, c0.ts_s);
  EXPECT_EQ(v.coefficients().acc_lp_b, c0.acc_lp_b);
  EXPECT_NEAR(v.state().rest_t_s, t, 1e-9) << "the rest timer adds each sample's own interval";
  // A gyro sample held over twice the nominal interval turns twice as far.
  flt::VqfParams basic;
  basic.motion_bias_est = false;
  basic.rest_bias_est = false;
  flt::Vqf a(basic, 0.01, Eigen::Quaterniond::Identity()), b(basic, 0.01, Eigen::Quaterniond::Identity());
  a.update(Eigen::Vector3d(0, 0, 1.0), Eigen::Vector3d(0, 0, 9.81), 0.02);
  b.update(Eigen::Vector3d(0, 0, 1.0), Eigen::Vector3d(0, 0, 9.81), 0.01);
  b.update(Eigen::Vector3d(0, 0, 1.0), Eigen::Vector3d(0, 0, 9.81), 0.01);
  EXPECT_NEAR(core::math::geodesicAngle(a.state().gyr_quat, b.state().gyr_quat), 0.0, 1e-12);
}

// ---- the results lost samples used to bend --------------------------------------------------

TEST(TimeTruth, FerrarisWithOnePercentDroppedKeepsTheGyroScales) {
  // calibrate --auto on a CSV export of a simulated Ferraris session with 1 % of its samples
  // lost: the gyro scales were 1.3-1.8 % off the truth with sums over samples.
  const auto protocol = pr::findProtocol("ferraris-gimbal");
  ASSERT_TRUE(protocol) << protocol.error().message;
  gm::SimulationParams sp;
  sp.seed = 5;
  sp.imu = gm::ImuErrors::typical(5);
  const auto sim = pr::simulateProtocol(*protocol, sp);
  const Recording lossy = dropSamples(sim.recording, 0.01, 5);
  const std::string path = tempPath("timing", "ferraris_lossy.csv");
  ASSERT_TRUE(core::io::writeRecordingCsv(lossy, path));
  auto rec = core::io::loadRecording(path);
  ASSERT_TRUE(rec) << rec.error().message;
  const SampleTiming tm = core::analyseTiming(*rec);
  EXPECT_GT(tm.gaps, 100u);
  EXPECT_TRUE(hasWarning(*rec, WarningKind::SamplesLost, "samples missing"));
  cal::CalibrationRequest req;
  req.sections.use_annotated = false;
  req.sections.expected_turn_deg = std::abs(protocol->expected_angle_deg);
  req.params.expected_angle_deg = protocol->expected_angle_deg;
  auto run = cal::calibrateRecording(*rec, req);
  ASSERT_TRUE(run) << run.error().message;
  const Eigen::Vector3d kg = run->outcome.result.info.K_g.diagonal().cwiseQuotient(sp.imu.K_g.diagonal());
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(kg(k), 1.0, 1e-3) << "gyro scale " << k;
  EXPECT_EQ(run->timing.gaps, tm.gaps);
  std::size_t gaps_in_turns = 0;
  for (const auto& q : run->outcome.result.quality.rotations) gaps_in_turns += q.gaps;
  EXPECT_GT(gaps_in_turns, 0u);
  std::cout << "[ 1 % dropped ] K_g / truth - 1: " << (kg - Eigen::Vector3d::Ones()).transpose() << ", grade "
            << cal::gradeName(run->outcome.grades.overall.grade) << "\n";
  std::filesystem::remove(path);
}

TEST(TimeTruth, Steps18PitchWithOnePercentDroppedEvaluatesLikeTheCompleteSession) {
  auto p = pr::findProtocol("steps18-pitch");
  ASSERT_TRUE(p) << p.error().message;
  gm::SimulationParams sp;
  sp.seed = 7;
  sp.imu = gm::ImuErrors::none();
  sp.gimbal = gm::GimbalErrors::none();
  const auto sim = pr::simulateProtocol(*p, sp);
  std::vector<ev::EvaluationInput> in(1);
  in[0].recording = dropSamples(sim.recording, 0.01, 7);
  in[0].sensor = "sim";
  ev::EvaluationOptions o;
  o.filters = {{"gyro", {}}, {"vqf", {}}};
  auto r = ev::evaluate(in, *p, o);
  ASSERT_TRUE(r) << r.error().message;
  const ev::TableRow* gyro = ev::findRow(*r, "sim", "gyro");
  const ev::TableRow* vqf = ev::findRow(*r, "sim", "vqf");
  ASSERT_TRUE(gyro && vqf);
  EXPECT_LT(gyro->pitch.rmse_mean_deg, 0.01);
  EXPECT_LT(vqf->pitch.rmse_mean_deg, 0.005);
  std::cout << "[ 1 % dropped ] pitch RMSE gyro " << gyro->pitch.rmse_mean_deg << " deg, vqf "
            << vqf->pitch.rmse_mean_deg << " deg\n";
}

}  // namespace
}  // namespace gimballab::test
