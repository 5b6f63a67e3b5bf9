// The replay workspace's model without widgets: cursor and play clock, session timeline,
// errors against each kind of reference, background runs, export and the drawing envelope.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <mutex>
#include <random>
#include <thread>

#include "core/evaluation/replay_model.hpp"
#include "core/evaluation/step_errors.hpp"
#include "core/filters/broad_metric.hpp"
#include "core/filters/filter_registry.hpp"
#include "core/io/recording_csv.hpp"
#include "core/protocols/protocol.hpp"
#include "replay_session.hpp"
#include "test_paths.hpp"

using namespace gimballab;
using namespace gimballab::core::replay;
using gimballab::core::math::Quat;

namespace {
std::vector<double> times(std::size_t n, double rate) {
  std::vector<double> t(n);
  for (std::size_t i = 0; i < n; ++i) t[i] = static_cast<double>(i) / rate;
  return t;
}
core::Recording stillRecording(std::size_t n, double rate) {
  core::Recording r;
  r.t_s = times(n, rate);
  r.rate_hz = rate;
  r.acc_m_s2.assign(n, Eigen::Vector3d(0, 0, 9.81));
  r.gyr_rad_s.assign(n, Eigen::Vector3d::Zero());
  r.format = "simulated";
  return r;
}
}  // namespace

TEST(ReplayClock, SeekStepsAndClamps) {
  const auto t = times(101, 10.0);  // 0 .. 10 s
  ReplayClock c(t);
  EXPECT_EQ(c.sample(), 0u);
  c.seek(3.04);
  EXPECT_EQ(c.sample(), 30u);
  EXPECT_DOUBLE_EQ(c.cursor(), 3.04);
  c.stepFrames(1);
  EXPECT_EQ(c.sample(), 31u);
  EXPECT_DOUBLE_EQ(c.cursor(), 3.1);
  c.stepFrames(-1000);
  EXPECT_EQ(c.sample(), 0u);
  c.seek(99.0);
  EXPECT_DOUBLE_EQ(c.cursor(), 10.0);
  c.seek(std::nan(""));
  EXPECT_DOUBLE_EQ(c.cursor(), 10.0);
  EXPECT_EQ(nearestSample(t, 0.049), 0u);
  EXPECT_EQ(nearestSample(t, 0.051), 1u);
}

TEST(ReplayClock, PlaysAtItsSpeedStopsAtTheEndAndLoops) {
  const auto t = times(1001, 100.0);  // 0 .. 10 s
  ReplayClock c(t);
  c.setSpeed(100.0);
  EXPECT_DOUBLE_EQ(c.speed(), ReplayClock::kMaxSpeed);
  c.setSpeed(0.0);
  EXPECT_DOUBLE_EQ(c.speed(), ReplayClock::kMinSpeed);
  c.setSpeed(2.0);
  EXPECT_DOUBLE_EQ(c.advance(1.0), 0.0) << "a paused clock does not move";
  c.play();
  EXPECT_NEAR(c.advance(0.5), 1.0, 1e-12);
  c.faster();
  EXPECT_DOUBLE_EQ(c.speed(), 4.0);
  c.slower();
  c.slower();
  EXPECT_DOUBLE_EQ(c.speed(), 1.0);
  EXPECT_NEAR(c.advance(100.0), 10.0, 1e-12);
  EXPECT_FALSE(c.playing()) << "stops at the end";
  c.setLoop(std::make_pair(6.0, 4.0));
  ASSERT_TRUE(c.loop().has_value());
  EXPECT_DOUBLE_EQ(c.loop()->first, 4.0);
  c.play();
  EXPECT_DOUBLE_EQ(c.cursor(), 4.0) << "playing outside the loop starts at its beginning";
  EXPECT_NEAR(c.advance(1.5), 5.5, 1e-12);
  EXPECT_NEAR(c.advance(1.0), 4.5, 1e-9) << "wraps to the loop's start";
  EXPECT_TRUE(c.playing());
  c.setLoop(std::nullopt);
  EXPECT_FALSE(c.loop().has_value());
}

TEST(ReplayClock, JumpsBetweenMarks) {
  const auto t = times(1001, 100.0);
  ReplayClock c(t);
  const std::vector<double> marks{2.0, 5.0, 7.5};
  EXPECT_FALSE(c.jumpPrevious(marks));
  ASSERT_TRUE(c.jumpNext(marks));
  EXPECT_DOUBLE_EQ(c.cursor(), 2.0);
  ASSERT_TRUE(c.jumpNext(marks));
  EXPECT_DOUBLE_EQ(c.cursor(), 5.0);
  ASSERT_TRUE(c.jumpPrevious(marks));
  EXPECT_DOUBLE_EQ(c.cursor(), 2.0) << "from a mark, previous goes to the one before";
  c.seek(9.0);
  EXPECT_FALSE(c.jumpNext(marks));
  ASSERT_TRUE(c.jumpPrevious(marks));
  EXPECT_DOUBLE_EQ(c.cursor(), 7.5);
}

TEST(SessionTimeline, StepsRedoSkipNotesAndWarnings) {
  auto protocol =
      core::protocols::loadProtocolFile(test::resources("protocols/steps18-pitch.json"));
  ASSERT_TRUE(protocol.has_value()) << protocol.error().message;
  core::Recording rec = stillRecording(2000, 100.0);  // 0 .. 19.99 s
  rec.warnings.emplace_back(core::WarningKind::SamplesLost, "3 samples lost",
                            core::Where("x", 1500));
  using core::session::StepRecord;
  using core::session::StepStatus;
  std::vector<StepRecord> steps;
  const auto rec_of = [](int idx, std::string id, StepStatus st, std::optional<std::size_t> a,
                         std::optional<std::size_t> b, std::optional<double> t0, std::string note) {
    StepRecord s;
    s.step_index = idx;
    s.step_id = std::move(id);
    s.status = st;
    s.start_sample = a;
    s.end_sample = b;
    s.start_t_s = t0;
    s.note = std::move(note);
    return s;
  };
  steps.push_back(rec_of(0, "pos_00", StepStatus::kActive, {}, {}, 0.0, "hold still"));
  steps.push_back(rec_of(0, "pos_00", StepStatus::kDone, 0, 500, 0.0, "hold complete"));
  steps.push_back(rec_of(1, "step_01", StepStatus::kActive, {}, {}, 5.0, ""));
  steps.push_back(rec_of(1, "step_01", StepStatus::kRedo, {}, {}, 5.0, "turned the wrong way"));
  steps.push_back(rec_of(1, "step_01", StepStatus::kActive, {}, {}, 7.0, ""));
  steps.push_back(rec_of(1, "step_01", StepStatus::kDone, 700, 900, 7.0, "rotation complete"));
  steps.push_back(rec_of(2, "pos_01", StepStatus::kSkipped, {}, {}, 9.0, "clamp loose"));
  using core::session::NoteKind;
  std::vector<core::session::NoteRecord> notes{{"bumped", 3.0, "", NoteKind::kHold},
                                               {"level checked", 1.0, ""},
                                               {"wrong pose", 8.5, "", NoteKind::kEvent},
                                               {"tap", 12.0, "", NoteKind::kMarker},
                                               {"rate 0.6 % off", {}, "", NoteKind::kWarning}};
  const SessionTimeline tl = buildSessionTimeline(steps, notes, rec, *protocol, "steps18-pitch");
  ASSERT_EQ(tl.rows.size(), 4u);
  EXPECT_EQ(tl.rows[0].status, StepStatus::kDone);
  EXPECT_EQ(*tl.rows[0].end, 500u);
  EXPECT_DOUBLE_EQ(tl.rows[0].t1_s, 4.99);
  EXPECT_EQ(tl.rows[1].status, StepStatus::kRedo);
  EXPECT_EQ(tl.rows[1].note, "turned the wrong way");
  EXPECT_EQ(tl.rows[2].status, StepStatus::kDone);
  EXPECT_DOUBLE_EQ(tl.rows[2].t0_s, 7.0);
  EXPECT_EQ(tl.rows[3].status, StepStatus::kSkipped);
  // Log in time order, with its kinds.
  std::vector<LogKind> kinds;
  for (const auto& e : tl.log) kinds.push_back(e.kind);
  EXPECT_EQ(std::count(kinds.begin(), kinds.end(), LogKind::Redo), 1);
  EXPECT_EQ(std::count(kinds.begin(), kinds.end(), LogKind::Skip), 1);
  EXPECT_EQ(std::count(kinds.begin(), kinds.end(), LogKind::Event), 1);
  EXPECT_EQ(std::count(kinds.begin(), kinds.end(), LogKind::Hold), 1);
  EXPECT_EQ(std::count(kinds.begin(), kinds.end(), LogKind::Note), 1)
      << "a note without a kind (old files) is a generic note";
  EXPECT_EQ(std::count(kinds.begin(), kinds.end(), LogKind::Marker), 1);
  EXPECT_EQ(std::count(kinds.begin(), kinds.end(), LogKind::Warning), 1);
  EXPECT_EQ(std::count(kinds.begin(), kinds.end(), LogKind::Gap), 1);
  EXPECT_EQ(kinds.back(), LogKind::Warning) << "entries without a time come last";
  for (LogKind k : kLogKinds) EXPECT_NE(std::string(logKindName(k)), "") << static_cast<int>(k);
  EXPECT_EQ(std::string(logKindName(LogKind::Hold)), "hold");
  EXPECT_EQ(logKindOf(NoteKind::kGap), LogKind::Gap);
  for (std::size_t i = 1; i < tl.log.size(); ++i) {
    if (std::isfinite(tl.log[i].t_s)) {
      EXPECT_LE(tl.log[i - 1].t_s, tl.log[i].t_s);
    }
  }
  const auto gap = std::find_if(tl.log.begin(), tl.log.end(),
                                [](const LogEntry& e) { return e.kind == LogKind::Gap; });
  EXPECT_DOUBLE_EQ(gap->t_s, 15.0);
  const auto event = std::find_if(tl.log.begin(), tl.log.end(),
                                  [](const LogEntry& e) { return e.kind == LogKind::Hold; });
  ASSERT_TRUE(event->row.has_value());
  EXPECT_EQ(*event->row, 0u) << "the note lies in the first step";
  // Marks and the dials: the rotation step moves from 0 to 18 deg outer.
  const auto marks = tl.marks();
  EXPECT_EQ(marks.front(), 0.0);
  EXPECT_EQ(tl.rowAt(8.0), std::optional<std::size_t>(2));
  const auto& rot = protocol->steps[1];
  ASSERT_EQ(rot.kind, core::protocols::StepKind::Rotation);
  const double mid = 0.5 * (tl.rows[2].t0_s + tl.rows[2].t1_s);
  const auto d = tl.dialsAt(mid);
  ASSERT_TRUE(d.has_value());
  EXPECT_NEAR(d->outer_deg, 0.5 * (rot.dials.outer_deg + rot.end_dials.outer_deg), 1e-9);
  EXPECT_EQ(tl.dialsAt(2.0)->outer_deg, protocol->steps[0].dials.outer_deg);
}

// The replay tests' session file, opened as the replay opens it: the protocol found by its
// name, the redo and the skip in the rows, each note with its kind in the log.
TEST(SessionTimeline, ReadFromASessionFile) {
  using C = test::ReplaySessionContent;
  const std::string path = test::tempPath("replay_model", "timeline.gimbal");
  std::filesystem::remove(path);
  ASSERT_TRUE(test::writeReplaySession(path, false).has_value());
  auto opened = test::openReplaySession(path);
  std::filesystem::remove(path);
  ASSERT_TRUE(opened.has_value()) << opened.error().message;
  const SessionTimeline& tl = opened->timeline;
  EXPECT_TRUE(tl.problems.empty()) << tl.problems.front();
  ASSERT_TRUE(tl.protocol.has_value());
  EXPECT_EQ(tl.protocol->name, C::kProtocol);
  EXPECT_TRUE(opened->recording->true_q_ES.empty());
  ASSERT_EQ(tl.rows.size(), tl.protocol->steps.size() + 1) << "one step redone";
  EXPECT_EQ(tl.rows[1].status, core::session::StepStatus::kRedo);
  EXPECT_EQ(tl.rows[1].note, C::kRedoReason);
  EXPECT_EQ(tl.rows.back().status, core::session::StepStatus::kSkipped);
  EXPECT_EQ(tl.rows.back().note, C::kSkipReason);
  const auto kindOf = [&](const std::string& text) -> std::optional<LogKind> {
    for (const LogEntry& e : tl.log)
      if (e.text.find(text) != std::string::npos) return e.kind;
    return std::nullopt;
  };
  EXPECT_EQ(kindOf(C::kHoldNote), LogKind::Hold);
  EXPECT_EQ(kindOf(C::kPlainNote), LogKind::Note);
  EXPECT_EQ(kindOf(C::kMarkerNote), LogKind::Marker);
  EXPECT_EQ(kindOf(C::kGapNote), LogKind::Gap);
  EXPECT_EQ(kindOf(C::kRedoReason), LogKind::Redo);
  EXPECT_EQ(kindOf(C::kSkipReason), LogKind::Skip);
  EXPECT_EQ(referenceOf(*opened->recording, &tl), ReferenceKind::ExpectedPose);
}

TEST(ReplayErrors, BroadErrorSeriesGivesTheBroadMetric) {
  core::Recording rec = stillRecording(3000, 100.0);
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 0.05);
  rec.ref_q_ES.resize(rec.n());
  rec.movement.resize(rec.n());
  std::vector<Quat> est(rec.n());
  for (std::size_t i = 0; i < rec.n(); ++i) {
    rec.ref_q_ES[i] = core::math::rotZ(0.001 * static_cast<double>(i)) * core::math::rotX(0.3);
    est[i] = core::math::rotX(noise(rng)) * core::math::rotY(noise(rng)) * rec.ref_q_ES[i];
    rec.movement[i] = (i / 500) % 2;
    if (i % 97 == 0) rec.ref_q_ES[i] = Quat(NAN, NAN, NAN, NAN);
  }
  ASSERT_EQ(referenceOf(rec, nullptr), ReferenceKind::Broad);
  FilterTrack tr;
  tr.q_ES = est;
  computeErrors(tr, rec, nullptr);
  const auto b = core::filters::broadErrors(est, rec);
  ASSERT_TRUE(b.has_value());
  EXPECT_NEAR(tr.rmse_deg, b->inclination_rmse_deg, 1e-9);
  EXPECT_EQ(tr.n_scored, b->n_scored);
  EXPECT_TRUE(std::isnan(tr.error_deg[0])) << "movement 0 is not scored";
}

TEST(ReplayErrors, ExpectedPoseErrorIsZeroForAHeadingOffsetEstimate) {
  auto protocol =
      core::protocols::loadProtocolFile(test::resources("protocols/defined-steps-pitch.json"));
  ASSERT_TRUE(protocol.has_value()) << protocol.error().message;
  const auto statics = protocol->staticSteps();
  ASSERT_GE(statics.size(), 3u);
  core::Recording rec = stillRecording(100 * statics.size(), 100.0);
  std::vector<core::session::StepRecord> steps;
  FilterTrack tr;
  tr.q_ES.resize(rec.n());
  const Quat offset = core::math::rotZ(0.7);  // the 6D filter's arbitrary heading
  for (std::size_t k = 0; k < statics.size(); ++k) {
    core::session::StepRecord s;
    s.step_index = static_cast<int>(statics[k]);
    s.step_id = protocol->steps[statics[k]].id;
    s.status = core::session::StepStatus::kDone;
    s.start_sample = 100 * k + 10;
    s.end_sample = 100 * k + 90;
    steps.push_back(s);
    for (std::size_t i = 100 * k; i < 100 * (k + 1); ++i)
      tr.q_ES[i] = offset * protocol->steps[statics[k]].expected_q_ES;
  }
  const SessionTimeline tl = buildSessionTimeline(steps, {}, rec, *protocol, protocol->name);
  ASSERT_EQ(referenceOf(rec, &tl), ReferenceKind::ExpectedPose);
  computeErrors(tr, rec, &tl);
  EXPECT_EQ(tr.n_scored, 80 * statics.size());
  EXPECT_LT(tr.rmse_deg, 1e-6);
  EXPECT_TRUE(std::isnan(tr.error_deg[5])) << "before the first hold";
  ASSERT_TRUE(tr.thesis_rmse_deg.has_value());
  EXPECT_LT(*tr.thesis_rmse_deg, 1e-6);
  EXPECT_EQ(tr.thesis_method, "defined-steps");
  // A tilt of 2 deg in every hold after the first is seen as 2 deg.
  for (std::size_t i = 100; i < rec.n(); ++i)
    tr.q_ES[i] = tr.q_ES[i] * core::math::rotX(2.0 * core::math::kRadPerDeg);
  computeErrors(tr, rec, &tl);
  EXPECT_NEAR(tr.error_deg[150], 2.0, 1e-6);
  EXPECT_NEAR(*tr.thesis_rmse_deg, 2.0, 1e-6);
}

// A simulated session has the truth and the expected poses: the truth is the track's error,
// the expected pose's error is kept beside it; a calibrated gimbal model changes the latter.
TEST(ReplayErrors, ExpectedPoseBesideTheTruthAndThroughAGimbalModel) {
  auto protocol =
      core::protocols::loadProtocolFile(test::resources("protocols/defined-steps-pitch.json"));
  ASSERT_TRUE(protocol.has_value()) << protocol.error().message;
  const auto statics = protocol->staticSteps();
  ASSERT_GE(statics.size(), 5u);
  core::Recording rec = stillRecording(100 * statics.size(), 100.0);
  rec.true_q_ES.resize(rec.n());
  std::vector<core::session::StepRecord> steps;
  FilterTrack tr;
  tr.q_ES.resize(rec.n());
  const Quat offset = core::math::rotZ(-0.4);
  const Quat tilt = core::math::rotY(1.5 * core::math::kRadPerDeg);
  for (std::size_t k = 0; k < statics.size(); ++k) {
    core::session::StepRecord s;
    s.step_index = static_cast<int>(statics[k]);
    s.step_id = protocol->steps[statics[k]].id;
    s.status = core::session::StepStatus::kDone;
    s.start_sample = 100 * k + 10;
    s.end_sample = 100 * k + 90;
    steps.push_back(s);
    for (std::size_t i = 100 * k; i < 100 * (k + 1); ++i) {
      // The truth is the expected pose; the estimate is off by 1.5 deg of tilt after the
      // first hold (the first sets the heading).
      rec.true_q_ES[i] = protocol->steps[statics[k]].expected_q_ES;
      tr.q_ES[i] = offset * rec.true_q_ES[i] * (k > 0 ? tilt : Quat::Identity());
    }
  }
  SessionTimeline tl = buildSessionTimeline(steps, {}, rec, *protocol, protocol->name);
  ASSERT_TRUE(hasExpectedPoses(&tl));
  ASSERT_EQ(referenceOf(rec, &tl), ReferenceKind::Truth);
  computeErrors(tr, rec, &tl);
  EXPECT_EQ(tr.n_scored, rec.n()) << "the truth scores every sample";
  ASSERT_EQ(tr.pose_error_deg.size(), rec.n());
  EXPECT_EQ(tr.pose_n_scored, 80 * statics.size());
  EXPECT_TRUE(std::isnan(tr.pose_error_deg[95])) << "between holds";
  EXPECT_NEAR(tr.pose_error_deg[50], 0.0, 1e-6);
  EXPECT_NEAR(tr.pose_error_deg[250], 1.5, 1e-6);
  const double k1 = static_cast<double>(statics.size() - 1);
  EXPECT_NEAR(tr.pose_rmse_deg, std::sqrt(k1 / static_cast<double>(statics.size())) * 1.5, 1e-6);
  // The selection's RMSE: the samples of one hold only.
  const auto [r, m] = rmseOver(tr.pose_error_deg, 200, 300);
  EXPECT_EQ(m, 80u);
  EXPECT_NEAR(r, 1.5, 1e-6);
  EXPECT_EQ(rmseOver(tr.pose_error_deg, 92, 98).second, 0u);
  EXPECT_TRUE(std::isnan(rmseOver(tr.pose_error_deg, 92, 98).first));
  // Through a gimbal whose outer dial has a zero offset the expected poses are that gimbal's:
  // the errors are those against its chain, no longer the 1.5 deg of the ideal one.
  core::gimbal::GimbalErrors g;
  g.outer_zero_deg = 1.5;
  tl.gimbal = g;
  const core::gimbal::GimbalModel model(g);
  EXPECT_TRUE(expectedPose(tl, statics[2]).isApprox(model.q_ES(protocol->steps[statics[2]].dials)));
  computeErrors(tr, rec, &tl);
  const Quat align = core::evaluation::headingAlignment(
      model.q_ES(protocol->steps[statics[0]].dials),
      core::math::quaternionMean(std::span<const Quat>(tr.q_ES.data() + 10, 80)));
  for (std::size_t i : {std::size_t{50}, std::size_t{250}, std::size_t{450}})
    EXPECT_NEAR(tr.pose_error_deg[i],
                core::math::geodesicAngle(model.q_ES(protocol->steps[statics[i / 100]].dials),
                                          align * tr.q_ES[i]) *
                    core::math::kDegPerRad,
                1e-9);
  EXPECT_GT(std::abs(tr.pose_error_deg[250] - 1.5), 0.1);
}

TEST(ReplayRuns, OnlyTheNewestSubmissionDelivers) {
  auto rec = std::make_shared<core::Recording>(stillRecording(200000, 200.0));
  BackgroundRuns runs;
  std::mutex m;
  std::vector<std::uint64_t> delivered;
  std::vector<FilterTrack> got;
  const auto done = [&](std::uint64_t gen, core::Result<std::vector<FilterTrack>> r) {
    std::lock_guard lock(m);
    delivered.push_back(gen);
    if (r) got = std::move(*r);
  };
  runs.submit(rec, nullptr, {{"madgwick", {}}, {"mahony", {}}}, core::filters::InitMode::First,
              done);
  const auto g2 = runs.submit(rec, nullptr, {{"madgwick", {{"beta", 0.05}}}},
                              core::filters::InitMode::First, done);
  runs.wait();
  ASSERT_EQ(delivered.size(), 1u);
  EXPECT_EQ(delivered[0], g2);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].choice.params.at("beta"), 0.05);
  auto direct =
      core::filters::runFilter("madgwick", {{"beta", 0.05}}, *rec, core::filters::InitMode::First);
  ASSERT_TRUE(direct.has_value());
  EXPECT_TRUE(got[0].q_ES.back().isApprox(direct->back(), 0.0));
  // A bad parameter is an error, delivered.
  delivered.clear();
  runs.submit(rec, nullptr, {{"madgwick", {{"nope", 1.0}}}}, core::filters::InitMode::First,
              [&](std::uint64_t gen, core::Result<std::vector<FilterTrack>> r) {
                std::lock_guard lock(m);
                delivered.push_back(gen);
                EXPECT_FALSE(r.has_value());
              });
  runs.wait();
  EXPECT_EQ(delivered.size(), 1u);
}

TEST(ReplayExport, RangeWithOrientationColumnsReadsBack) {
  core::Recording rec = stillRecording(500, 100.0);
  for (std::size_t i = 0; i < rec.n(); ++i) rec.gyr_rad_s[i] = Eigen::Vector3d(0.1, 0.0, 0.0);
  FilterTrack a, b;
  a.choice.name = b.choice.name = "madgwick";
  a.q_ES = *core::filters::runFilter("madgwick", {}, rec, core::filters::InitMode::First);
  b.q_ES = *core::filters::runFilter("gyro", {}, rec, core::filters::InitMode::First);
  std::vector<FilterTrack> tracks{a, b};
  EXPECT_EQ(trackColumnPrefixes(tracks), (std::vector<std::string>{"madgwick", "madgwick_2"}));
  const core::Recording out = exportRange(rec, 100, 300, tracks);
  const std::string path = test::tempPath("replay", "range.csv");
  core::io::CsvWriteOptions opt;
  opt.all_channels = true;
  ASSERT_TRUE(core::io::writeRecordingCsv(out, path, opt).has_value());
  auto back = core::io::readRecordingCsv(path);
  ASSERT_TRUE(back.has_value()) << back.error().message;
  ASSERT_EQ(back->n(), 200u);
  EXPECT_DOUBLE_EQ(back->t_s.front(), rec.t_s[100]);
  ASSERT_TRUE(back->extra.count("madgwick_2_q_x"));
  for (std::size_t i = 0; i < 200; ++i) {
    EXPECT_EQ(back->extra.at("madgwick_q_w")[i], a.q_ES[100 + i].w());
    EXPECT_EQ(back->extra.at("madgwick_2_q_x")[i], b.q_ES[100 + i].x());
  }
  std::remove(path.c_str());
  std::remove((path + ".json").c_str());
}

TEST(ReplayEnvelope, EveryBucketKeepsItsMinimumAndMaximum) {
  const std::size_t n = 100000;
  const auto t = times(n, 100.0);
  std::vector<double> v(n);
  std::mt19937 rng(5);
  std::normal_distribution<double> g(0.0, 1.0);
  for (double& x : v) x = g(rng);
  for (std::size_t i = 50000; i < 50100; ++i) v[i] = NAN;
  const Envelope env(t, {v.data(), 1, 2.0});
  EXPECT_GT(env.levelBytes(), 0u);
  for (std::size_t bucket :
       {std::size_t{8}, std::size_t{64}, std::size_t{1024}, std::size_t{8192}}) {
    std::vector<double> k, p;
    env.points(1000, 90000, bucket, k, p);
    const std::size_t first = 1000 - 1000 % bucket;
    ASSERT_EQ(k.size(), 2 * ((90000 - first + bucket - 1) / bucket)) << bucket;
    for (std::size_t b = 0; b < k.size() / 2; ++b) {
      double lo = INFINITY, hi = -INFINITY;
      for (std::size_t i = first + b * bucket; i < std::min(n, first + (b + 1) * bucket); ++i)
        if (std::isfinite(v[i])) {
          lo = std::min(lo, 2.0 * v[i]);
          hi = std::max(hi, 2.0 * v[i]);
        }
      if (!std::isfinite(lo)) {
        EXPECT_TRUE(std::isnan(p[2 * b]));
        continue;
      }
      EXPECT_EQ(std::min(p[2 * b], p[2 * b + 1]), lo) << "bucket " << bucket << " #" << b;
      EXPECT_EQ(std::max(p[2 * b], p[2 * b + 1]), hi);
      EXPECT_LE(k[2 * b], k[2 * b + 1]) << "time order";
    }
  }
  std::vector<double> k, p;
  env.points(10, 20, 1, k, p);
  ASSERT_EQ(k.size(), 10u);
  EXPECT_EQ(p[3], 2.0 * v[13]);
  EXPECT_EQ(envelopeBucket(1000, 4000), 1u);
  EXPECT_EQ(envelopeBucket(737280, 4000), 512u);
}

TEST(ReplayFilters, OfflineFiltersComeFirst) {
  const auto names = offeredFilters();
  ASSERT_EQ(names.size(), core::filters::listFilters().size());
  ASSERT_FALSE(names.empty());
  EXPECT_EQ(names.front(), "smoother") << "the offline smoother is offered first";
  bool streaming_seen = false;
  for (const auto& n : names) {
    const bool streaming = core::filters::findFilter(n)->streaming;
    if (streaming) streaming_seen = true;
    EXPECT_FALSE(!streaming && streaming_seen)
        << n << " is batch-only but comes after a streaming filter";
  }
}
