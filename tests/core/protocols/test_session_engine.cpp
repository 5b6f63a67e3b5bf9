// Session engine: driven by the simulated operator (known true step spans) and by the manual
// dial-driven stream (scripted operator mistakes).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <random>

#include "core/protocols/engine_step_log.hpp"
#include "core/protocols/session_engine.hpp"
#include "core/protocols/simulated_stream.hpp"
#include "core/session/session_reader.hpp"
#include "protocols/protocol_test_util.hpp"

using namespace gimballab::core;
using namespace gimballab::core::protocols;

namespace {

Protocol load(const std::string& name) { return gimballab::test::loadBundledProtocol(name); }

/// Realistic sensor and build: BMI160-like errors and noise, thesis-size construction errors.
gimbal::SimulationParams realistic(uint64_t seed) { return gimballab::test::realisticSimulation(seed); }

/// Feeds the whole stream in chunks of random size (1 .. 400 samples); returns the true
/// orientation of every sample.
std::vector<Eigen::Quaterniond> feedAll(SimulatedStream& stream, SessionEngine& engine, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<std::size_t> size(1, 400);
  std::vector<Eigen::Quaterniond> truth;
  while (!stream.finished()) {
    const Recording chunk = stream.nextSamples(size(rng));
    truth.insert(truth.end(), chunk.true_q_ES.begin(), chunk.true_q_ES.end());
    auto ok = engine.push(chunk);
    EXPECT_TRUE(ok.has_value()) << ok.error().message;
  }
  engine.endOfData();
  return truth;
}

/// Largest true rotation within samples [start, end) relative to the middle sample, deg.
double trueSpread_deg(const std::vector<Eigen::Quaterniond>& q, std::size_t start, std::size_t end) {
  double worst = 0.0;
  const Eigen::Quaterniond& mid = q[(start + end) / 2];
  for (std::size_t k = start; k < end && k < q.size(); ++k) worst = std::max(worst, math::geodesicAngle(q[k], mid));
  return worst * math::kDegPerRad;
}

std::size_t countEvents(const SessionEngine& e, EngineEventKind k) {
  return static_cast<std::size_t>(std::count_if(e.events().begin(), e.events().end(),
                                                [k](const EngineEvent& ev) { return ev.kind == k; }));
}

const EngineEvent* firstEvent(const SessionEngine& e, EngineEventKind k) {
  for (const auto& ev : e.events())
    if (ev.kind == k) return &ev;
  return nullptr;
}

std::string allMessages(const SessionEngine& e) {
  std::string out;
  for (const auto& ev : e.events()) out += std::string(toString(ev.kind)) + ": " + ev.message + "\n";
  return out;
}

/// Manual stream helper: turn to `d`, then produce `seconds` of samples into the engine.
struct Operator {
  SimulatedStream stream;
  SessionEngine* engine;
  void dials(const DialAngles& d) { stream.setTargetDials(d); }
  void run(double seconds) {
    auto ok = engine->push(stream.advance(seconds));
    ASSERT_TRUE(ok.has_value()) << ok.error().message;
  }
};

Operator manualOperator(SessionEngine& engine, DialAngles start, uint64_t seed = 3) {
  ManualStreamParams mp;
  mp.start = start;
  auto s = SimulatedStream::manual(realistic(seed), mp);
  EXPECT_TRUE(s.has_value());
  return Operator{*s, &engine};
}

// Tolerances of the markers against the simulator's true spans (at 204.8 Hz). The true
// spans begin and end where a cycloidal move mathematically departs from rest, which no
// threshold sees, so the limits are stated both in time and in motion:
// - static: each end of the engine's span is within kStaticEdge_s of the true hold's, and the
//   true orientation inside the engine's span varies by less than kStaticSpread_deg (the swing
//   after a move is 0.25 deg; a hold never includes a real move).
// - rotation: the engine's span covers the true motion except at most kRotMiss_s at either
//   end, and exceeds it by at most the pad plus kRotExtra_s.
constexpr double kStaticEdge_s = 0.6;
/// The uncalibrated gyro's scale error bound (typical preset: up to 3 %) with a margin.
constexpr double kGyroScale = 0.04;
constexpr double kStaticSpread_deg = 0.5;
constexpr double kRotMiss_s = 0.35;
constexpr double kRotExtra_s = 0.45;

struct SpanDeviation {
  double worstStaticEdge_s = 0, worstStaticSpread_deg = 0, worstRotMiss_s = 0, worstRotExtra_s = 0,
         worstAngle_deg = 0;
};

void checkAgainstTruth(const SessionEngine& engine, const std::vector<StepSpan>& truth,
                       const std::vector<Eigen::Quaterniond>& q, int rep, double rate, double angleTol_deg,
                       SpanDeviation& dev) {
  for (const auto& span : truth) {
    const StepMarker* m = engine.marker(span.step, rep);
    ASSERT_NE(m, nullptr) << span.id;
    ASSERT_EQ(m->status, EngineStepStatus::Done) << span.id << " rep " << rep;
    ASSERT_TRUE(m->start && m->end) << span.id;
    EXPECT_TRUE(m->span_final) << span.id;
    const double s = static_cast<double>(*m->start), e = static_cast<double>(*m->end);
    const double ts = static_cast<double>(span.start), te = static_cast<double>(span.end);
    if (span.kind == StepKind::Static) {
      // Between repetitions the operator holds on (outer 360 = 0): one rest, which the true
      // spans split at the simulator's run boundary and the engine at the hold's completion.
      const bool lastOfRun = span.step + 1 == engine.protocol().steps.size() && rep + 1 < engine.progress().repetitions;
      const bool firstOfRun = span.step == 0 && rep > 0;
      if (lastOfRun) {
        EXPECT_EQ(*m->end, *engine.marker(0, rep + 1)->start) << "repetitions meet";
      }
      const double edge = std::max(firstOfRun ? 0.0 : std::abs(s - ts), lastOfRun ? 0.0 : std::abs(te - e)) / rate;
      EXPECT_LE(edge, kStaticEdge_s) << span.id << " rep " << rep << " engine [" << s << "," << e << ") true [" << ts
                                     << "," << te << ")";
      const double spread = trueSpread_deg(q, *m->start, *m->end);
      EXPECT_LT(spread, kStaticSpread_deg) << span.id << " rep " << rep;
      dev.worstStaticEdge_s = std::max(dev.worstStaticEdge_s, edge);
      dev.worstStaticSpread_deg = std::max(dev.worstStaticSpread_deg, spread);
    } else {
      const double miss = std::max({0.0, s - ts, te - e}) / rate;
      const double extra = std::max({0.0, ts - s, e - te}) / rate;
      EXPECT_LE(miss, kRotMiss_s) << span.id << " rep " << rep << " engine [" << s << "," << e << ") true [" << ts << ","
                                  << te << ")";
      EXPECT_LE(extra, engine.params().rotation_pad_s + kRotExtra_s) << span.id << " rep " << rep;
      dev.worstRotMiss_s = std::max(dev.worstRotMiss_s, miss);
      dev.worstRotExtra_s = std::max(dev.worstRotExtra_s, extra);
      const double target = engine.protocol().steps[span.step].rotation_angle_deg;
      EXPECT_NEAR(m->angle_deg, target, angleTol_deg) << span.id;
      dev.worstAngle_deg = std::max(dev.worstAngle_deg, std::abs(m->angle_deg - target));
    }
  }
}

void printDeviation(const char* what, const SpanDeviation& d) {
  std::printf("%s: static edge <= %.3f s, static true spread <= %.3f deg, rotation miss <= %.3f s, "
              "rotation extra <= %.3f s, rotation angle error <= %.2f deg\n",
              what, d.worstStaticEdge_s, d.worstStaticSpread_deg, d.worstRotMiss_s, d.worstRotExtra_s, d.worstAngle_deg);
}

}  // namespace

TEST(SimulatedStream, ChunksEqualTheBatchSimulation) {
  const Protocol p = load("ferraris-gimbal");
  const auto params = realistic(11);
  const ProtocolSimulation batch = simulateProtocol(p, params);
  auto stream = SimulatedStream::autoOperator(p, params);
  ASSERT_TRUE(stream.has_value()) << stream.error().message;
  ASSERT_EQ(stream->totalSamples(), batch.recording.n());
  std::mt19937_64 rng(5);
  std::uniform_int_distribution<std::size_t> size(0, 700);
  std::size_t k = 0;
  while (!stream->finished()) {
    const Recording c = stream->nextSamples(size(rng));
    for (std::size_t i = 0; i < c.n(); ++i, ++k) {
      ASSERT_EQ(c.t_s[i], batch.recording.t_s[k]) << k;
      ASSERT_EQ(c.acc_m_s2[i], batch.recording.acc_m_s2[k]) << k;
      ASSERT_EQ(c.gyr_rad_s[i], batch.recording.gyr_rad_s[k]) << k;
    }
  }
  EXPECT_EQ(k, batch.recording.n());
  ASSERT_EQ(stream->spans().size(), 1u);
  for (std::size_t i = 0; i < batch.spans.size(); ++i) {
    EXPECT_EQ(stream->spans()[0][i].start, batch.spans[i].start);
    EXPECT_EQ(stream->spans()[0][i].end, batch.spans[i].end);
  }
}

TEST(SimulatedStream, SpeedFactorScalesSampleTime) {
  const Protocol p = load("ferraris-gimbal");
  auto stream = SimulatedStream::autoOperator(p, realistic(1));
  ASSERT_TRUE(stream.has_value());
  stream->setSpeed(10.0);
  // 0.1 s of wall time at 10x = 1 s of sample time = 204.8 samples; fractions carry over.
  std::size_t n = 0;
  for (int i = 0; i < 10; ++i) n += stream->advance(0.1).n();
  EXPECT_EQ(n, 2048u);
  EXPECT_NEAR(stream->nextTime_s(), 10.0, 1e-9);
}

TEST(SimulatedStream, ManualModeFollowsTheDials) {
  auto stream = SimulatedStream::manual(gimbal::SimulationParams{});
  ASSERT_TRUE(stream.has_value());
  stream->setTargetDials({0.0, 90.0, 0.0});
  const Recording r = stream->advance(3.0);  // 90 deg at 90 deg/s: there after 1 s
  ASSERT_GT(r.n(), 600u);
  EXPECT_EQ(stream->currentDials(), (DialAngles{0.0, 90.0, 0.0}));
  // Ideal IMU at outer 90, inner 0: +X_S up reads +g on x.
  EXPECT_NEAR(r.acc_m_s2.back().x(), math::kGravity_m_s2, 1e-9);
  EXPECT_NEAR(r.gyr_rad_s.back().norm(), 0.0, 1e-12);
  // During the turn the outer device turns the sensor about Y_S at 90 deg/s (clockwise).
  EXPECT_NEAR(std::abs(r.gyr_rad_s[100].y()) * math::kDegPerRad, 90.0, 1e-6);
  EXPECT_FALSE(stream->finished());
  auto autoStream = SimulatedStream::autoOperator(load("ferraris-gimbal"), gimbal::SimulationParams{});
  EXPECT_FALSE(autoStream->setTargetDials({0, 0, 0}));
  EXPECT_FALSE(SimulatedStream::manual(gimbal::SimulationParams{}, ManualStreamParams{-1.0, {}}).has_value());
}

TEST(SessionEngine, FerrarisGimbalCompletesOnTheSimulatedOperator) {
  const Protocol p = load("ferraris-gimbal");
  SpanDeviation realDev, idealDev;
  // Seeds 1-3: an uncalibrated, noisy sensor on a real build (gyro scale errors up to 3 %, so
  // a full turn integrates to 360 +- 11 deg). Seed 4: ideal sensor and gimbal.
  for (uint64_t seed : {1u, 2u, 3u, 4u}) {
    const bool ideal = seed == 4;
    gimbal::SimulationParams sp = ideal ? gimbal::SimulationParams{} : realistic(seed);
    sp.seed = seed;
    auto stream = SimulatedStream::autoOperator(p, sp);
    ASSERT_TRUE(stream.has_value());
    SessionEngine engine(p);
    EXPECT_TRUE(engine.warnings().empty());
    const auto q = feedAll(*stream, engine, seed);
    ASSERT_TRUE(engine.finished()) << allMessages(engine);
    EXPECT_EQ(countEvents(engine, EngineEventKind::WrongPose), 0u) << allMessages(engine);
    EXPECT_EQ(countEvents(engine, EngineEventKind::HoldRestarted), 0u) << allMessages(engine);
    EXPECT_EQ(countEvents(engine, EngineEventKind::WrongSense), 0u);
    EXPECT_EQ(countEvents(engine, EngineEventKind::WrongAxis), 0u);
    EXPECT_EQ(countEvents(engine, EngineEventKind::RotationIncomplete), 0u) << allMessages(engine);
    EXPECT_EQ(countEvents(engine, EngineEventKind::RotationStarted), 3u);
    checkAgainstTruth(engine, stream->spans()[0], q, 0, 204.8, ideal ? 1.0 : kGyroScale * 360.0, ideal ? idealDev : realDev);

    // The imucal section list: every label; static sections hold no real motion.
    auto sections = engine.imucalSections();
    ASSERT_TRUE(sections.has_value()) << sections.error().message;
    const auto truthSections = simulateProtocol(p, sp).imucalSections();
    for (const auto& [label, truth] : truthSections.items()) {
      ASSERT_TRUE(sections->contains(label)) << label;
      const auto start = (*sections)[label]["start"].get<std::size_t>();
      const auto end = (*sections)[label]["end"].get<std::size_t>();
      EXPECT_LT(start, end) << label;
      if (label.find("_rot") == std::string::npos) {
        EXPECT_LT(trueSpread_deg(q, start, end), 0.2) << label;
        EXPECT_GT(static_cast<double>(end - start), 0.8 * static_cast<double>(truth["end"].get<std::size_t>() - truth["start"].get<std::size_t>())) << label;
      } else {
        EXPECT_LE(start, truth["start"].get<std::size_t>() + 72) << label;  // 0.35 s
        EXPECT_GE(end + 72, truth["end"].get<std::size_t>()) << label;
      }
    }
  }
  printDeviation("ferraris-gimbal, uncalibrated sensor", realDev);
  printDeviation("ferraris-gimbal, ideal sensor", idealDev);
}

TEST(SessionEngine, Steps18PitchTwoRepetitions) {
  const Protocol p = load("steps18-pitch");
  ASSERT_EQ(p.repetitions, 5);
  auto stream = SimulatedStream::autoOperator(p, realistic(21), {}, 2);
  ASSERT_TRUE(stream.has_value());
  EngineParams ep;
  ep.repetitions = 2;
  SessionEngine engine(p, ep);
  const auto q = feedAll(*stream, engine, 4);
  ASSERT_TRUE(engine.finished()) << allMessages(engine);
  const EngineEvent* rep = firstEvent(engine, EngineEventKind::RepetitionStarted);
  ASSERT_NE(rep, nullptr);
  EXPECT_EQ(rep->message, "repetition 2 of 2");
  EXPECT_EQ(rep->repetition, 1);
  EXPECT_EQ(countEvents(engine, EngineEventKind::RotationStarted), 40u);
  SpanDeviation dev;
  for (int r = 0; r < 2; ++r)
    checkAgainstTruth(engine, stream->spans()[static_cast<std::size_t>(r)], q, r, 204.8, 9.0, dev);
  printDeviation("steps18-pitch x2, uncalibrated sensor", dev);
  // A fresh engine defaults to the protocol's five repetitions and names them in its text.
  SessionEngine five(p);
  EXPECT_EQ(five.progress().repetitions, 5);
  EXPECT_NE(five.progress().text.find("repetition 1 of 5"), std::string::npos) << five.progress().text;
  // Evaluation protocols have no imucal sections.
  EXPECT_FALSE(engine.imucalSections().has_value());
}

TEST(SessionEngine, ChunkingDoesNotChangeTheOutcome) {
  const Protocol p = load("ferraris-gimbal");
  const ProtocolSimulation sim = simulateProtocol(p, realistic(8));
  SessionEngine one(p), whole(p);
  for (std::size_t k = 0; k < sim.recording.n(); ++k)
    ASSERT_TRUE(one.push(sim.recording.t_s[k], sim.recording.acc_m_s2[k], sim.recording.gyr_rad_s[k]));
  ASSERT_TRUE(whole.push(sim.recording));
  ASSERT_EQ(one.events().size(), whole.events().size());
  for (std::size_t i = 0; i < one.events().size(); ++i) {
    EXPECT_EQ(one.events()[i].sample, whole.events()[i].sample);
    EXPECT_EQ(one.events()[i].message, whole.events()[i].message);
  }
  ASSERT_TRUE(one.finished());
}

TEST(SessionEngine, MovementDuringAHoldRestartsTheCountdown) {
  const Protocol p = load("ferraris-gimbal");  // x_p: outer 90, inner 0, hold 5 s
  SessionEngine engine(p);
  Operator op = manualOperator(engine, {0.0, 90.0, 0.0});
  op.run(3.0);
  ASSERT_EQ(engine.progress().status, EngineStepStatus::Settling);
  EXPECT_GT(engine.progress().held_s, 2.0);
  EXPECT_LT(engine.progress().held_s, 3.0);
  // A bump: the inner device turned 4 deg and back (the pose stays within tolerance).
  op.dials({0.0, 90.0, 4.0});
  op.run(0.3);
  op.dials({0.0, 90.0, 0.0});
  const std::size_t bumpEnd = engine.samplesSeen();
  op.run(0.2);
  const EngineEvent* restart = firstEvent(engine, EngineEventKind::HoldRestarted);
  ASSERT_NE(restart, nullptr) << allMessages(engine);
  EXPECT_NE(restart->message.find("x_p"), std::string::npos);
  EXPECT_EQ(engine.marker(0)->status, EngineStepStatus::Active);
  op.run(4.0);  // not yet 5 s since the bump
  EXPECT_NE(engine.marker(0)->status, EngineStepStatus::Done);
  op.run(2.0);
  ASSERT_EQ(engine.marker(0)->status, EngineStepStatus::Done) << allMessages(engine);
  EXPECT_GE(*engine.marker(0)->start, bumpEnd - 30);  // the new hold starts after the bump
  EXPECT_EQ(engine.progress().step, 1u);
  // In the session file the restart is a note of kind "hold" (other events are "event": see
  // EventsGoIntoTheSessionStepLog).
  const std::string path = (std::filesystem::temp_directory_path() / ("engine_hold_" + std::to_string(::getpid()) + ".gimbal")).string();
  std::filesystem::remove(path);
  session::SessionMeta meta;
  meta.protocol = p.name;
  meta.rate_hz = 204.8;
  {
    auto writer = session::SessionWriter::create(path, meta);
    ASSERT_TRUE(writer.has_value()) << writer.error().message;
    ASSERT_TRUE(logEngineEvents(*writer, engine, engine.events()).has_value());
    ASSERT_TRUE(writer->close());
  }
  auto reader = session::SessionReader::open(path);
  ASSERT_TRUE(reader.has_value()) << reader.error().message;
  std::size_t holds = 0;
  for (const auto& n : reader->notes()) {
    const bool hold = n.text.starts_with("[hold_restarted]");
    EXPECT_EQ(n.kind, hold ? session::NoteKind::kHold : session::NoteKind::kEvent) << n.text;
    holds += hold;
  }
  EXPECT_EQ(holds, countEvents(engine, EngineEventKind::HoldRestarted));
  EXPECT_GE(holds, 1u);
  std::filesystem::remove(path);
}

TEST(SessionEngine, WrongPoseNamesTheAxisUpAndTheDial) {
  const Protocol p = load("ferraris-gimbal");  // x_p expects +X up: outer 90, inner 0
  SessionEngine engine(p);
  Operator op = manualOperator(engine, {0.0, 90.0, 90.0});  // inner at 90: +Y up
  op.run(2.0);
  const EngineEvent* wrong = firstEvent(engine, EngineEventKind::WrongPose);
  ASSERT_NE(wrong, nullptr) << allMessages(engine);
  EXPECT_NE(wrong->message.find("+Y is up"), std::string::npos) << wrong->message;
  EXPECT_NE(wrong->message.find("inner dial is probably at 90.0 deg instead of 0.0 deg"), std::string::npos) << wrong->message;
  EXPECT_EQ(wrong->message.find("outer dial"), std::string::npos) << wrong->message;
  EXPECT_EQ(engine.progress().status, EngineStepStatus::Active);
  EXPECT_EQ(engine.progress().up_axis_now, "+Y");
  EXPECT_EQ(countEvents(engine, EngineEventKind::WrongPose), 1u);  // reported once, not per sample

  // Outer left at 0 (zero position): +Z up, the outer dial is to blame.
  op.dials({0.0, 0.0, 0.0});
  op.run(3.0);
  ASSERT_EQ(countEvents(engine, EngineEventKind::WrongPose), 2u) << allMessages(engine);
  std::string msg;
  for (const auto& ev : engine.events())
    if (ev.kind == EngineEventKind::WrongPose) msg = ev.message;
  EXPECT_NE(msg.find("+Z is up"), std::string::npos) << msg;
  EXPECT_NE(msg.find("outer dial is probably at 0.0 deg instead of 90.0 deg"), std::string::npos) << msg;
  EXPECT_EQ(msg.find("inner dial"), std::string::npos) << msg;

  // Corrected: the hold runs and completes.
  op.dials({0.0, 90.0, 0.0});
  op.run(8.0);
  EXPECT_EQ(engine.marker(0)->status, EngineStepStatus::Done) << allMessages(engine);
}

namespace {
/// Skips the six static steps of ferraris-gimbal so that z_rot (inner 0 -> 360 at zero
/// position) is active.
void skipToZRot(SessionEngine& engine) {
  for (int i = 0; i < 6; ++i) ASSERT_TRUE(engine.skip("tested elsewhere"));
  ASSERT_EQ(engine.protocol().steps[engine.progress().step].id, "z_rot");
}
}  // namespace

TEST(SessionEngine, ReversedRotationIsReported) {
  const Protocol p = load("ferraris-gimbal");
  SessionEngine engine(p);
  skipToZRot(engine);
  Operator op = manualOperator(engine, {0.0, 0.0, 0.0});
  op.run(1.5);
  op.dials({0.0, 0.0, -90.0});  // counter-clockwise: the wrong way
  op.run(2.5);
  const EngineEvent* wrong = firstEvent(engine, EngineEventKind::WrongSense);
  ASSERT_NE(wrong, nullptr) << allMessages(engine);
  EXPECT_EQ(wrong->step_id, "z_rot");
  EXPECT_NE(wrong->message.find("turning counter-clockwise"), std::string::npos) << wrong->message;
  EXPECT_NE(wrong->message.find("-360.0 deg (clockwise about +Z)"), std::string::npos) << wrong->message;
  EXPECT_NE(engine.marker(6)->status, EngineStepStatus::Done);
  // Done properly from where it stands now: a full clockwise turn.
  op.dials({0.0, 0.0, 270.0});
  op.run(6.0);
  ASSERT_EQ(engine.marker(6)->status, EngineStepStatus::Done) << allMessages(engine);
  EXPECT_NEAR(engine.marker(6)->angle_deg, -360.0, kGyroScale * 360.0);
}

TEST(SessionEngine, IncompleteRotationIsReportedAndCanContinue) {
  const Protocol p = load("ferraris-gimbal");
  SessionEngine engine(p);
  skipToZRot(engine);
  Operator op = manualOperator(engine, {0.0, 0.0, 0.0});
  op.run(1.0);
  op.dials({0.0, 0.0, 180.0});
  op.run(4.0);
  const EngineEvent* inc = firstEvent(engine, EngineEventKind::RotationIncomplete);
  ASSERT_NE(inc, nullptr) << allMessages(engine);
  EXPECT_NE(inc->message.find("rotation incomplete, stopped at -1"), std::string::npos) << inc->message;
  EXPECT_NE(inc->message.find("of -360.0 deg"), std::string::npos) << inc->message;
  EXPECT_NEAR(engine.progress().fraction, 0.5, kGyroScale);
  op.dials({0.0, 0.0, 360.0});
  op.run(4.0);
  ASSERT_EQ(engine.marker(6)->status, EngineStepStatus::Done) << allMessages(engine);
  EXPECT_NEAR(engine.marker(6)->angle_deg, -360.0, kGyroScale * 360.0);
  EXPECT_EQ(engine.protocol().steps[engine.progress().step].id, "x_rot");
}

TEST(SessionEngine, RotationAboutTheWrongAxisIsReported) {
  const Protocol p = load("ferraris-gimbal");
  SessionEngine engine(p);
  skipToZRot(engine);  // needs the inner device (about Z_S)
  Operator op = manualOperator(engine, {0.0, 0.0, 0.0});
  op.run(1.0);
  op.dials({0.0, 90.0, 0.0});  // the outer device turns the sensor about Y_S instead
  op.run(3.0);
  const EngineEvent* wrong = firstEvent(engine, EngineEventKind::WrongAxis);
  ASSERT_NE(wrong, nullptr) << allMessages(engine);
  EXPECT_NE(wrong->message.find("about -Y instead of +Z"), std::string::npos) << wrong->message;
}

TEST(SessionEngine, DataGapPausesAndResumes) {
  const Protocol p = load("steps18-pitch");
  ProtocolSimulation sim = simulateProtocol(p, realistic(31));
  // Drop 2 s in the middle of the hold pos_05 (timestamps jump).
  const StepSpan& hold = sim.spans[10];
  ASSERT_EQ(hold.id, "pos_05");
  const std::size_t cut0 = (hold.start + hold.end) / 2 - 205, cut1 = cut0 + 410;
  Recording gapped = sim.recording.slice(0, cut0);
  const Recording after = sim.recording.slice(cut1, sim.recording.n());
  for (std::size_t i = 0; i < after.n(); ++i) {
    gapped.t_s.push_back(after.t_s[i]);
    gapped.acc_m_s2.push_back(after.acc_m_s2[i]);
    gapped.gyr_rad_s.push_back(after.gyr_rad_s[i]);
  }
  gapped.true_q_ES.clear();
  EngineParams ep;
  ep.repetitions = 1;
  SessionEngine engine(p, ep);
  ASSERT_TRUE(engine.push(gapped));
  ASSERT_TRUE(engine.finished()) << allMessages(engine);
  const EngineEvent* paused = firstEvent(engine, EngineEventKind::Paused);
  const EngineEvent* resumed = firstEvent(engine, EngineEventKind::Resumed);
  ASSERT_NE(paused, nullptr);
  ASSERT_NE(resumed, nullptr);
  EXPECT_EQ(paused->sample, cut0);
  EXPECT_EQ(resumed->sample, cut0);
  EXPECT_NE(paused->message.find("timestamp jumps by 2.0 s"), std::string::npos) << paused->message;
  EXPECT_EQ(paused->step_id, "pos_05");
  // The pause carries the gap's span: the last sample before it and the first after it.
  ASSERT_TRUE(paused->gap.has_value());
  EXPECT_DOUBLE_EQ(paused->gap->from_s, gapped.t_s[cut0 - 1]);
  ASSERT_TRUE(paused->gap->to_s.has_value());
  EXPECT_DOUBLE_EQ(*paused->gap->to_s, gapped.t_s[cut0]);
  EXPECT_FALSE(resumed->gap.has_value()) << "the pause already told the whole gap";
  for (const auto& e : engine.events()) {
    if (e.kind != EngineEventKind::Paused && e.kind != EngineEventKind::Resumed) {
      EXPECT_FALSE(e.gap) << e.message;
    }
  }
  // What was recorded before the gap is kept: the hold's span starts before the gap.
  const StepMarker* m = engine.marker(10);
  ASSERT_EQ(m->status, EngineStepStatus::Done);
  EXPECT_LT(*m->start, cut0);
  EXPECT_GT(*m->end, cut0);

  // A live source that goes silent: dataTimeout pauses, contiguous data resumes.
  SessionEngine live(p, ep);
  ASSERT_TRUE(live.push(sim.recording.slice(0, 1000)));
  live.dataTimeout(0.1);  // below gap_s: nothing
  EXPECT_FALSE(live.progress().paused);
  live.dataTimeout(1.5);
  EXPECT_TRUE(live.progress().paused);
  EXPECT_EQ(live.events().back().kind, EngineEventKind::Paused);
  EXPECT_NE(live.events().back().message.find("no data for 1.5 s"), std::string::npos);
  ASSERT_TRUE(live.events().back().gap.has_value());
  EXPECT_DOUBLE_EQ(live.events().back().gap->from_s, sim.recording.t_s[999]);
  EXPECT_FALSE(live.events().back().gap->to_s.has_value()) << "the end is not known yet";
  const std::size_t silentAt = live.events().size();
  ASSERT_TRUE(live.push(sim.recording.slice(1000, sim.recording.n())));
  EXPECT_FALSE(live.progress().paused);
  EXPECT_TRUE(live.finished()) << allMessages(live);
  ASSERT_EQ(live.events()[silentAt].kind, EngineEventKind::Resumed);
  EXPECT_FALSE(live.events()[silentAt].gap.has_value()) << "no samples were lost";
}

// A silent source whose data come back with a jump in time: the pause opens the gap, the
// resume closes it. In the session file both are notes of kind 'gap' at the gap's start that
// name its span; the other engine events stay 'event'.
TEST(SessionEngine, GapsGoIntoTheSessionFileAsGapNotes) {
  const Protocol p = load("steps18-pitch");
  ProtocolSimulation sim = simulateProtocol(p, realistic(31));
  EngineParams ep;
  ep.repetitions = 1;
  SessionEngine engine(p, ep);
  // Two gaps of 1 s in the middle of two holds: a silence, then a jump in time.
  ASSERT_EQ(sim.spans[4].id, "pos_02");
  ASSERT_EQ(sim.spans[10].id, "pos_05");
  const std::size_t silent0 = (sim.spans[4].start + sim.spans[4].end) / 2 - 102, silent1 = silent0 + 205;
  const std::size_t cut0 = (sim.spans[10].start + sim.spans[10].end) / 2 - 102, cut1 = cut0 + 205;
  ASSERT_TRUE(engine.push(sim.recording.slice(0, silent0)));
  engine.dataTimeout(1.0);
  ASSERT_TRUE(engine.push(sim.recording.slice(silent1, cut0)));
  ASSERT_TRUE(engine.push(sim.recording.slice(cut1, sim.recording.n())));
  ASSERT_TRUE(engine.finished()) << allMessages(engine);
  const double tSilent = sim.recording.t_s[silent0 - 1], tBack = sim.recording.t_s[silent1];
  const double tCut = sim.recording.t_s[cut0 - 1], tAfter = sim.recording.t_s[cut1];
  std::vector<const EngineEvent*> gapEvents;
  for (const auto& e : engine.events())
    if (e.gap) gapEvents.push_back(&e);
  ASSERT_EQ(gapEvents.size(), 3u) << allMessages(engine);
  EXPECT_EQ(gapEvents[0]->kind, EngineEventKind::Paused);
  EXPECT_FALSE(gapEvents[0]->gap->to_s.has_value());
  EXPECT_EQ(gapEvents[1]->kind, EngineEventKind::Resumed);
  EXPECT_DOUBLE_EQ(gapEvents[1]->gap->from_s, tSilent);
  EXPECT_DOUBLE_EQ(*gapEvents[1]->gap->to_s, tBack);
  EXPECT_EQ(gapEvents[2]->kind, EngineEventKind::Paused);
  EXPECT_DOUBLE_EQ(gapEvents[2]->gap->from_s, tCut);
  EXPECT_DOUBLE_EQ(*gapEvents[2]->gap->to_s, tAfter);

  const std::string path =
      (std::filesystem::temp_directory_path() / ("engine_gap_" + std::to_string(::getpid()) + ".gimbal")).string();
  std::filesystem::remove(path);
  session::SessionMeta meta;
  meta.protocol = p.name;
  meta.rate_hz = sim.recording.rate_hz;
  {
    auto writer = session::SessionWriter::create(path, meta);
    ASSERT_TRUE(writer.has_value()) << writer.error().message;
    ASSERT_TRUE(logEngineEvents(*writer, engine, engine.events()).has_value());
    ASSERT_TRUE(writer->close());
  }
  auto reader = session::SessionReader::open(path);
  ASSERT_TRUE(reader.has_value()) << reader.error().message;
  std::vector<session::NoteRecord> gaps;
  for (const auto& n : reader->notes()) {
    if (n.kind == session::NoteKind::kGap)
      gaps.push_back(n);
    else
      EXPECT_EQ(n.kind, session::NoteKind::kEvent) << n.text;
  }
  std::filesystem::remove(path);
  ASSERT_EQ(gaps.size(), 3u);
  EXPECT_EQ(gaps[0].t_s, std::optional<double>(tSilent));
  EXPECT_NE(gaps[0].text.find("[paused] no data for 1.0 s"), std::string::npos) << gaps[0].text;
  EXPECT_NE(gaps[0].text.find(gapSpanText({tSilent, std::nullopt})), std::string::npos) << gaps[0].text;
  EXPECT_EQ(gaps[1].t_s, std::optional<double>(tSilent));
  EXPECT_NE(gaps[1].text.find("[resumed]"), std::string::npos) << gaps[1].text;
  EXPECT_NE(gaps[1].text.find(gapSpanText({tSilent, tBack})), std::string::npos) << gaps[1].text;
  EXPECT_EQ(gaps[2].t_s, std::optional<double>(tCut));
  EXPECT_NE(gaps[2].text.find("[paused] data gap: timestamp jumps by"), std::string::npos) << gaps[2].text;
  EXPECT_NE(gaps[2].text.find(gapSpanText({tCut, tAfter})), std::string::npos) << gaps[2].text;
  EXPECT_EQ(gapSpanText({1.25, 3.25}), "samples missing between t = 1.250 s and t = 3.250 s");
  EXPECT_EQ(gapSpanText({1.25, std::nullopt}), "no samples after t = 1.250 s yet");
}

TEST(SessionEngine, GapDuringARotationMeansRedo) {
  const Protocol p = load("ferraris-gimbal");
  SessionEngine engine(p);
  skipToZRot(engine);
  Operator op = manualOperator(engine, {0.0, 0.0, 0.0});
  op.run(1.0);
  op.dials({0.0, 0.0, 360.0});
  op.run(1.5);
  ASSERT_NE(firstEvent(engine, EngineEventKind::RotationStarted), nullptr);
  engine.dataTimeout(2.0);
  op.stream.advance(2.0);  // lost samples
  op.run(3.0);             // data returns with a jump in time
  bool redo = false;
  for (const auto& ev : engine.events())
    if (ev.kind == EngineEventKind::StepStatus && ev.status == EngineStepStatus::Redo && ev.step_id == "z_rot") redo = true;
  EXPECT_TRUE(redo) << allMessages(engine);
  EXPECT_EQ(engine.marker(6)->status, EngineStepStatus::Active);  // a new attempt waits
}

TEST(SessionEngine, OperatorCommands) {
  const Protocol p = load("ferraris-gimbal");
  SessionEngine engine(p);
  // next() is refused while the hold is not done, with a message naming the step.
  auto n = engine.next();
  ASSERT_FALSE(n.has_value());
  EXPECT_NE(n.error().message.find("'x_p' is not done"), std::string::npos) << n.error().message;
  // skip needs a reason.
  EXPECT_FALSE(engine.skip("").has_value());
  ASSERT_TRUE(engine.skip("axis cable in the way"));
  EXPECT_EQ(engine.marker(0)->status, EngineStepStatus::Skipped);
  EXPECT_EQ(engine.marker(0)->note, "axis cable in the way");
  EXPECT_EQ(engine.progress().step, 1u);
  // redo of the current step: a new attempt, the old one is kept as redo.
  engine.redo();
  EXPECT_EQ(engine.progress().step, 1u);
  EXPECT_EQ(std::count_if(engine.markers().begin(), engine.markers().end(),
                          [](const StepMarker& m) { return m.step == 1 && m.status == EngineStepStatus::Redo; }),
            1);
  // redo from an earlier step: x_p is active again.
  EXPECT_FALSE(engine.redo(5).has_value());   // not reached
  EXPECT_FALSE(engine.redo(99).has_value());  // out of range
  ASSERT_TRUE(engine.redo(0));
  EXPECT_EQ(engine.progress().step, 0u);
  EXPECT_EQ(engine.marker(0)->status, EngineStepStatus::Active);

  // Pause: samples are counted but not evaluated, so the hold does not run.
  Operator op = manualOperator(engine, {0.0, 90.0, 0.0});
  engine.pause();
  op.run(7.0);
  EXPECT_EQ(engine.marker(0)->status, EngineStepStatus::Active);
  EXPECT_TRUE(engine.progress().paused);
  engine.resume();
  op.run(7.0);
  EXPECT_EQ(engine.marker(0)->status, EngineStepStatus::Done) << allMessages(engine);

  // A skipped calibration step leaves its section out, with a message naming it.
  SessionEngine skipped(p);
  ASSERT_TRUE(skipped.skip("sensor loose"));
  Operator op2 = manualOperator(skipped, {0.0, 90.0, 0.0});
  op2.run(1.0);
  auto sec = skipped.imucalSections();
  ASSERT_FALSE(sec.has_value());
  EXPECT_NE(sec.error().message.find("section 'x_p'"), std::string::npos) << sec.error().message;
  EXPECT_NE(sec.error().message.find("sensor loose"), std::string::npos) << sec.error().message;
}

TEST(SessionEngine, ManualNextWithoutAutoAdvance) {
  const Protocol p = load("ferraris-gimbal");
  EngineParams ep;
  ep.auto_advance = false;
  SessionEngine engine(p, ep);
  Operator op = manualOperator(engine, {0.0, 90.0, 0.0});
  op.run(7.0);
  EXPECT_EQ(engine.marker(0)->status, EngineStepStatus::Done);
  EXPECT_EQ(engine.progress().step, 0u);  // waits for the operator
  ASSERT_TRUE(engine.next());
  EXPECT_EQ(engine.progress().step, 1u);
}

TEST(SessionEngine, BadInputIsRefusedWithAMessage) {
  const Protocol p = load("ferraris-gimbal");
  EngineParams bad;
  bad.still_window_s = -1.0;
  SessionEngine engine(p, bad);
  ASSERT_FALSE(engine.warnings().empty());
  EXPECT_NE(engine.warnings().front().find("still_window_s"), std::string::npos);
  EXPECT_EQ(engine.params().still_window_s, EngineParams{}.still_window_s);
  Recording raw;
  raw.units.acc = "a.u.";
  raw.t_s = {0.0};
  raw.acc_m_s2 = {Eigen::Vector3d::Zero()};
  raw.gyr_rad_s = {Eigen::Vector3d::Zero()};
  auto r = engine.push(raw);
  ASSERT_FALSE(r.has_value());
  EXPECT_NE(r.error().message.find("a.u."), std::string::npos);
  auto nan = engine.push(0.0, Eigen::Vector3d::Constant(std::nan("")), Eigen::Vector3d::Zero());
  ASSERT_FALSE(nan.has_value());
  EXPECT_NE(nan.error().message.find("sample 0"), std::string::npos);
  EXPECT_EQ(engine.samplesSeen(), 1u);
}

TEST(SessionEngine, EventsGoIntoTheSessionStepLog) {
  const Protocol p = load("ferraris-gimbal");
  const auto params = realistic(4);
  auto stream = SimulatedStream::autoOperator(p, params);
  ASSERT_TRUE(stream.has_value());
  const std::string path = (std::filesystem::temp_directory_path() / ("engine_log_" + std::to_string(::getpid()) + ".gimbal")).string();
  std::filesystem::remove(path);
  session::SessionMeta meta;
  meta.protocol = p.name;
  meta.rate_hz = params.rate_hz;
  auto writer = session::SessionWriter::create(path, meta);
  ASSERT_TRUE(writer.has_value()) << writer.error().message;
  SessionEngine engine(p);
  while (!stream->finished()) {
    Recording chunk = stream->nextSamples(256);
    ASSERT_TRUE(engine.push(chunk));
    ASSERT_TRUE(writer->appendSamples(chunk)) << "append";
    const auto events = engine.takeEvents();
    auto ok = logEngineEvents(*writer, engine, events);
    ASSERT_TRUE(ok.has_value()) << ok.error().message;
  }
  ASSERT_TRUE(engine.finished());
  ASSERT_TRUE(writer->close());
  auto reader = session::SessionReader::open(path);
  ASSERT_TRUE(reader.has_value()) << reader.error().message;
  // The last log entry of every step is "done" with the engine's final span.
  for (std::size_t i = 0; i < p.steps.size(); ++i) {
    std::optional<session::StepRecord> last;
    for (const auto& r : reader->steps())
      if (r.step_id == p.steps[i].id) last = r;
    ASSERT_TRUE(last.has_value()) << p.steps[i].id;
    EXPECT_EQ(last->status, session::StepStatus::kDone) << p.steps[i].id;
    ASSERT_TRUE(last->start_sample && last->end_sample) << p.steps[i].id;
    EXPECT_EQ(*last->start_sample, *engine.marker(i)->start) << p.steps[i].id;
    EXPECT_EQ(*last->end_sample, *engine.marker(i)->end) << p.steps[i].id;
  }
  EXPECT_FALSE(reader->notes().empty());  // rotation_started, span_final, finished
  for (const auto& n : reader->notes()) EXPECT_EQ(n.kind, session::NoteKind::kEvent) << n.text;
  std::filesystem::remove(path);
}

TEST(SessionEngine, EveryBundledProtocolCompletesOnTheSimulatedOperator) {
  // Defined steps return to 0 and go to 360 (the same pose as 0, reached only by moving);
  // the construction checks turn 1080 deg; cube and turntable protocols have no gimbal dials
  // for the diagnosis. Every one must run through without a false report.
  for (const char* name : {"ferraris-cube", "ferraris-turntable", "steps18-roll", "defined-steps-pitch",
                           "defined-steps-roll", "construction-check-z", "construction-check-y"}) {
    const Protocol p = load(name);
    auto stream = SimulatedStream::autoOperator(p, realistic(41));
    ASSERT_TRUE(stream.has_value()) << name;
    EngineParams ep;
    ep.repetitions = 1;
    SessionEngine engine(p, ep);
    const auto q = feedAll(*stream, engine, 9);
    ASSERT_TRUE(engine.finished()) << name << "\n" << allMessages(engine);
    for (auto kind : {EngineEventKind::WrongPose, EngineEventKind::HoldRestarted, EngineEventKind::WrongSense,
                      EngineEventKind::WrongAxis, EngineEventKind::RotationIncomplete})
      EXPECT_EQ(countEvents(engine, kind), 0u) << name << " " << toString(kind) << "\n" << allMessages(engine);
    SpanDeviation dev;
    checkAgainstTruth(engine, stream->spans()[0], q, 0, 204.8, kGyroScale * 1080.0, dev);
    printDeviation(name, dev);
  }
}

TEST(SessionEngine, MoveStepWaitsForTheNewPoseAtRest) {
  const char* json = R"({"name": "move-test", "purpose": "evaluation", "method": "test", "steps": [
    {"id": "flat", "kind": "static", "dials": {"outer": 0}, "hold_s": 2, "instruction": "Hold flat."},
    {"id": "tilt", "kind": "move", "dials": {"outer": 90}, "instruction": "Outer to 90 deg."},
    {"id": "side", "kind": "static", "dials": {"outer": 90}, "hold_s": 2, "instruction": "Hold."}]})";
  auto p = parseProtocol(json, "move-test.json");
  ASSERT_TRUE(p.has_value()) << p.error().message;
  SessionEngine engine(*p);
  Operator op = manualOperator(engine, {0.0, 0.0, 0.0});
  op.run(3.0);
  ASSERT_EQ(engine.progress().step, 1u) << allMessages(engine);
  op.run(2.0);  // still flat: the move is not done
  EXPECT_EQ(engine.marker(1)->status, EngineStepStatus::Active);
  op.dials({0.0, 90.0, 0.0});
  op.run(3.0);
  EXPECT_EQ(engine.marker(1)->status, EngineStepStatus::Done) << allMessages(engine);
  op.run(3.0);
  EXPECT_TRUE(engine.finished()) << allMessages(engine);
  // The operator may also confirm a move by hand.
  SessionEngine manual(*p);
  ASSERT_TRUE(manual.skip("already held"));
  ASSERT_TRUE(manual.next());
  EXPECT_EQ(manual.marker(1)->status, EngineStepStatus::Done);
  EXPECT_EQ(manual.progress().step, 2u);
}
