// "Sensor records internally": the operator's step log (computer clock) is placed on a
// recording whose clock is off, and the placed steps give the calibration of the true steps.
#include <gtest/gtest.h>

#include "core/calibration/ferraris_calibration.hpp"
#include "core/protocols/protocol_simulator.hpp"
#include "core/protocols/step_log_alignment.hpp"
#include "protocols/protocol_test_util.hpp"

using namespace gimballab::core;
using namespace gimballab::core::protocols;

namespace {

Protocol load(const std::string& name) { return gimballab::test::loadBundledProtocol(name); }

gimbal::SimulationParams realistic(uint64_t seed) { return gimballab::test::realisticSimulation(seed); }

using gimballab::test::operatorLog;

}  // namespace

TEST(TimedStepLog, WalksStaticAndRotationStepsWithRedoSkipAndRepetitions) {
  const Protocol p = load("ferraris-gimbal");
  ASSERT_EQ(p.steps.front().kind, StepKind::Static);
  TimedStepLog log(p, 2);
  EXPECT_FALSE(log.mark(0.0).has_value());  // not started
  log.begin(100.0);
  const double hold = p.steps[0].hold_s;
  EXPECT_DOUBLE_EQ(log.holdRemaining_s(101.0), hold);
  ASSERT_TRUE(log.mark(102.0).has_value());
  EXPECT_TRUE(log.holding());
  log.tick(102.0 + hold / 2);
  EXPECT_EQ(log.step(), 0u);
  EXPECT_NEAR(log.holdRemaining_s(102.0 + hold / 2), hold / 2, 1e-12);
  ASSERT_TRUE(log.mark(103.0).has_value());  // bumped: the countdown restarts
  log.tick(103.0 + hold - 0.01);
  EXPECT_EQ(log.step(), 0u);
  log.tick(103.0 + hold + 5.0);
  ASSERT_EQ(log.step(), 1u);
  auto done = log.takeCompleted();
  ASSERT_EQ(done.size(), 1u);
  EXPECT_DOUBLE_EQ(done[0].shown_s, 100.0);
  EXPECT_DOUBLE_EQ(done[0].mark_s, 103.0);
  EXPECT_DOUBLE_EQ(done[0].done_s, 103.0 + hold);  // the end of the countdown, not the tick
  EXPECT_TRUE(log.takeCompleted().empty());

  log.redo(200.0);
  EXPECT_FALSE(log.skip("", 201.0).has_value());
  ASSERT_TRUE(log.skip("bumped the table", 201.0).has_value());
  EXPECT_TRUE(log.steps().back().skipped);
  EXPECT_DOUBLE_EQ(log.steps().back().shown_s, 200.0);
  double t = 300.0;
  while (!log.finished()) {
    const auto& s = p.steps[log.step()];
    ASSERT_TRUE(log.mark(t).has_value());
    if (s.kind == StepKind::Static) log.tick(t + s.hold_s);
    t += s.hold_s + 10.0;
  }
  EXPECT_EQ(log.steps().size(), 2 * p.steps.size());
  EXPECT_EQ(log.steps().back().repetition, 1);
  EXPECT_FALSE(log.mark(t).has_value());
  // A turn is logged from when it was shown to when it was confirmed.
  for (const auto& s : log.steps()) {
    if (s.kind == StepKind::Rotation) {
      EXPECT_DOUBLE_EQ(s.mark_s, s.shown_s);
    }
  }
}

TEST(TimedStepLog, StepRecordsRebuildTheLog) {
  const Protocol p = load("ferraris-gimbal");
  const auto sim = simulateProtocol(p, realistic(6));
  auto logged = operatorLog(p, sim, 5000.0, 6);
  logged[3].skipped = true;
  logged[3].note = "no time";
  logged[3].mark_s = logged[3].shown_s;
  std::vector<session::StepRecord> records;
  for (std::size_t i = 0; i < 6; ++i) records.push_back(toStepRecord(logged[i]));
  const TimedStepLog log = rebuildTimedStepLog(p, 1, logged[0].shown_s, records);
  ASSERT_EQ(log.steps().size(), 6u);
  EXPECT_EQ(log.step(), 6u);  // continues with the seventh step
  for (std::size_t i = 0; i < 6; ++i) {
    EXPECT_EQ(log.steps()[i].step, logged[i].step);
    EXPECT_EQ(log.steps()[i].skipped, logged[i].skipped);
    EXPECT_NEAR(log.steps()[i].done_s, logged[i].done_s, 1e-9) << i;
    if (!logged[i].skipped) {
      EXPECT_NEAR(log.steps()[i].mark_s, logged[i].mark_s, 1e-9) << i;
    }
  }
  EXPECT_EQ(log.steps()[3].note, "no time");
}

TEST(StepLogAlignment, FerrarisLogOnAnOffClockGivesTheCalibrationOfTheTrueSteps) {
  const Protocol p = load("ferraris-gimbal");
  for (uint64_t seed : {1u, 2u, 3u}) {
    const auto sim = simulateProtocol(p, realistic(seed));
    const double clock0 = 1.8e9 + 1234.5;
    const double sensorClockError = seed == 2 ? -7.35 : 4.3;  // the sensor's RTC is this far off
    Recording rec = sim.recording;
    rec.first_sample_unix_s = clock0 + sensorClockError;
    const auto log = operatorLog(p, sim, clock0, seed);

    auto a = alignStepLog(p, log, rec);
    ASSERT_TRUE(a.has_value()) << a.error().message;
    EXPECT_TRUE(a->from_timestamps);
    EXPECT_NEAR(a->correction_s, sensorClockError, 0.25) << "seed " << seed;
    EXPECT_EQ(a->refined, 9u);
    EXPECT_EQ(a->unrefined, 0u);
    EXPECT_GT(a->score, 0.8);
    for (const auto& w : a->warnings) ADD_FAILURE() << w;
    // Every static section lies inside the true hold (up to the 0.25 s edge of the rest
    // detector); every rotation section contains the whole true turn.
    const double fs = rec.rate_hz;
    for (const auto& m : a->markers) {
      ASSERT_TRUE(m.start && m.end);
      const auto& span = sim.spans[m.step];
      if (m.kind == StepKind::Static) {
        EXPECT_GE(static_cast<double>(*m.start), static_cast<double>(span.start) - 0.25 * fs) << m.step_id;
        EXPECT_LE(static_cast<double>(*m.end), static_cast<double>(span.end) + 0.25 * fs) << m.step_id;
        EXPECT_GT(*m.end - *m.start, static_cast<std::size_t>(0.8 * p.steps[m.step].hold_s * fs)) << m.step_id;
      } else if (m.kind == StepKind::Rotation) {
        EXPECT_LE(*m.start, span.start) << m.step_id;
        EXPECT_GE(*m.end, span.end) << m.step_id;
        // Uncalibrated: the gyro scale and axis errors of the simulated sensor are a few %.
        EXPECT_NEAR(m.angle_deg, p.steps[m.step].rotation_angle_deg, 0.05 * 360.0) << m.step_id;
        EXPECT_LT(*m.end - *m.start, span.end - span.start + static_cast<std::size_t>(4.0 * fs)) << m.step_id;
      }
    }
    auto sj = imucalSectionsFromMarkers(p, a->markers, 0, static_cast<std::size_t>(fs));
    ASSERT_TRUE(sj.has_value()) << sj.error().message;
    auto sections = calibration::sectionsFromJson(*sj, "aligned");
    auto truthSections = calibration::sectionsFromJson(sim.imucalSections(1.0), "truth");
    ASSERT_TRUE(sections && truthSections);
    calibration::FerrarisParams fp;
    fp.rate_hz = fs;
    fp.expected_angle_deg = p.expected_angle_deg;
    auto aligned = calibration::computeFerraris(rec, *sections, fp);
    auto truth = calibration::computeFerraris(rec, *truthSections, fp);
    ASSERT_TRUE(aligned && truth);
    EXPECT_LT((aligned->info.K_a - truth->info.K_a).cwiseAbs().maxCoeff(), 2e-4 * truth->info.K_a.norm());
    EXPECT_LT((aligned->info.b_a - truth->info.b_a).norm(), 2e-3);
    EXPECT_LT((aligned->info.K_g - truth->info.K_g).cwiseAbs().maxCoeff(), 2e-3 * truth->info.K_g.norm());
    EXPECT_LT((aligned->info.b_g - truth->info.b_g).norm(), 5e-3);  // deg/s
  }
}

TEST(StepLogAlignment, StepsWithoutTimestampsAreFoundBySearchingTheWholeRecording) {
  const Protocol p = load("steps18-pitch");
  const auto sim = simulateProtocol(p, realistic(4));
  Recording rec = sim.recording;
  rec.first_sample_unix_s.reset();
  // The computer clock starts anywhere; the sensor was started 30 s before the log.
  Recording longer = rec;
  const double pre = 30.0;
  {
    const std::size_t extra = static_cast<std::size_t>(pre * rec.rate_hz);
    Recording head = rec.slice(0, 1);
    longer.t_s.clear();
    longer.acc_m_s2.clear();
    longer.gyr_rad_s.clear();
    longer.true_q_ES.clear();
    for (std::size_t i = 0; i < extra; ++i) {
      longer.t_s.push_back(static_cast<double>(i) / rec.rate_hz);
      longer.acc_m_s2.push_back(head.acc_m_s2[0]);
      longer.gyr_rad_s.push_back(head.gyr_rad_s[0]);
      longer.true_q_ES.push_back(head.true_q_ES[0]);
    }
    for (std::size_t i = 0; i < rec.n(); ++i) {
      longer.t_s.push_back(pre + rec.t_s[i]);
      longer.acc_m_s2.push_back(rec.acc_m_s2[i]);
      longer.gyr_rad_s.push_back(rec.gyr_rad_s[i]);
      longer.true_q_ES.push_back(rec.true_q_ES[i]);
    }
    ASSERT_EQ(longer.checkConsistent(), "");
  }
  const double clock0 = 5000.0;
  const auto log = operatorLog(p, sim, clock0, 4);
  auto a = alignStepLog(p, log, longer);
  ASSERT_TRUE(a.has_value()) << a.error().message;
  EXPECT_FALSE(a->from_timestamps);
  EXPECT_NEAR(a->clock_to_recording_s, pre - clock0, 0.25);
  EXPECT_EQ(a->unrefined, 0u);
  const std::size_t shift = static_cast<std::size_t>(pre * rec.rate_hz);
  for (const auto& m : a->markers) {
    if (m.kind != StepKind::Static) continue;
    const auto& span = sim.spans[m.step];
    ASSERT_TRUE(m.start && m.end);
    const double overlap = static_cast<double>(std::min(*m.end, span.end + shift)) -
                           static_cast<double>(std::max(*m.start, span.start + shift));
    EXPECT_GT(overlap, 0.7 * static_cast<double>(span.end - span.start)) << m.step_id;
  }
  const auto range = repetitionRange(a->markers, 0);
  ASSERT_TRUE(range.has_value());
  EXPECT_LE(range->first, sim.spans.front().start + shift + static_cast<std::size_t>(rec.rate_hz));
  EXPECT_GE(range->second + static_cast<std::size_t>(rec.rate_hz), sim.spans.back().end + shift);
}

TEST(StepLogAlignment, SkippedStepsAndForeignRecordingsAreNamed) {
  const Protocol p = load("ferraris-gimbal");
  const auto sim = simulateProtocol(p, realistic(5));
  Recording rec = sim.recording;
  auto log = operatorLog(p, sim, 1000.0, 5);
  log[2].skipped = true;
  log[2].note = "sensor cable in the way";
  auto a = alignStepLog(p, log, rec, 1000.0);
  ASSERT_TRUE(a.has_value()) << a.error().message;
  EXPECT_EQ(a->markers[2].status, EngineStepStatus::Skipped);
  auto sj = imucalSectionsFromMarkers(p, a->markers, 0, 0);
  ASSERT_FALSE(sj.has_value());
  EXPECT_NE(sj.error().message.find("skipped (sensor cable in the way)"), std::string::npos) << sj.error().message;

  // Time stamps a day away from the log.
  auto far = alignStepLog(p, log, rec, 1000.0 + 86400.0);
  ASSERT_FALSE(far.has_value());
  EXPECT_NE(far.error().message.find("outside the recording"), std::string::npos) << far.error().message;
  // Without time stamps, a recording shorter than the log.
  auto shortRec = alignStepLog(p, log, rec.slice(0, rec.n() / 3));
  ASSERT_FALSE(shortRec.has_value());
  EXPECT_NE(shortRec.error().message.find("shorter than the logged steps"), std::string::npos)
      << shortRec.error().message;
  // Raw units are refused by name.
  Recording raw = rec;
  raw.units.acc = "a.u.";
  auto r = alignStepLog(p, log, raw, 1000.0);
  ASSERT_FALSE(r.has_value());
  EXPECT_NE(r.error().message.find("a.u."), std::string::npos);
}
