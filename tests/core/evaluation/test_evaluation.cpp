// The evaluation pipeline on simulated sessions with known truth.
#include "core/evaluation/evaluation.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "eval_test_util.hpp"

namespace gimballab::test {
namespace {

struct Case {
  const char* protocol;
  ev::SectionMethod method;
};

std::string caseName(const testing::TestParamInfo<Case>& info) {
  std::string s = std::string(info.param.protocol) + "_" + ev::sectionMethodName(info.param.method);
  for (char& c : s)
    if (c == '-') c = '_';
  return s;
}

class IdealSession : public testing::TestWithParam<Case> {};

// An ideal IMU on an ideal gimbal: gyro integration reproduces the truth exactly, so its errors
// measure the pipeline (sections, means, step errors). Madgwick and Mahony carry their own
// discretisation errors on ideal data: Madgwick's normalised gradient step of beta * dt keeps q
// in a limit cycle about the truth (dead band 2 beta dt = 0.1 deg at 204.8 Hz), and both filters
// compare acc_k with the orientation before the gyro update, which shifts Mahony's estimate during
// large turns (decaying with 1/Kp = 3.6 s in the hold).
TEST_P(IdealSession, ErrorsAreNearZeroAndSectionsLieInsideTheHolds) {
  const Case c = GetParam();
  const auto p = protocolNamed(c.protocol);
  const auto sim = simulate(p, 7, false);
  std::vector<ev::EvaluationInput> in(1);
  in[0].recording = sim.recording;
  in[0].sensor = "sim";
  ev::EvaluationOptions o;
  o.sections = c.method;
  const auto r = ev::evaluate(in, p, o);
  ASSERT_TRUE(r) << r.error().message;
  const std::size_t n_static = p.staticSteps().size();
  ASSERT_EQ(r->table.size(), 3u);
  for (const auto& row : r->table) {
    EXPECT_EQ(row.n_steps, static_cast<int>(n_static - 1));
    const double bound = row.filter == "gyro" ? 0.01 : row.filter == "madgwick" ? 0.1 : 0.15;
    EXPECT_LT(row.roll.max_abs_deg, bound) << row.filter;
    EXPECT_LT(row.pitch.max_abs_deg, bound) << row.filter;
    EXPECT_LT(row.angle.max_abs_deg, bound) << row.filter;
    EXPECT_LT(row.roll.rmse_mean_deg, row.filter == "gyro" ? 0.005 : 0.06) << row.filter;
    EXPECT_LT(row.pitch.rmse_mean_deg, row.filter == "gyro" ? 0.005 : 0.06) << row.filter;
  }
  // Every section found lies inside the true hold of its static step.
  const auto truth = trueStaticSpans(sim);
  ASSERT_EQ(truth.size(), n_static);
  ASSERT_FALSE(r->sections.empty());
  for (const auto& s : r->sections) {
    ASSERT_EQ(s.ranges.size(), n_static) << s.filter;
    for (std::size_t k = 0; k < n_static; ++k) {
      EXPECT_GE(s.ranges[k].start, truth[k].start) << s.filter << " section " << k;
      EXPECT_LE(s.ranges[k].end, truth[k].end) << s.filter << " section " << k;
      EXPECT_GT(s.ranges[k].size(), 500u) << s.filter << " section " << k;
    }
  }
  EXPECT_EQ(r->sections.size(), c.method == ev::SectionMethod::Rest ? 1u : 3u);
}

INSTANTIATE_TEST_SUITE_P(Protocols, IdealSession,
                         testing::Values(Case{"steps18-pitch", ev::SectionMethod::Rest},
                                         Case{"steps18-pitch", ev::SectionMethod::Thesis},
                                         Case{"steps18-roll", ev::SectionMethod::Rest},
                                         Case{"steps18-roll", ev::SectionMethod::Thesis},
                                         Case{"defined-steps-pitch", ev::SectionMethod::Rest},
                                         Case{"defined-steps-pitch", ev::SectionMethod::Thesis},
                                         Case{"defined-steps-roll", ev::SectionMethod::Rest},
                                         Case{"defined-steps-roll", ev::SectionMethod::Thesis}),
                         caseName);

TEST(IdealSessionLowGain, MadgwickWithSmallBetaIsBelowAHundredthOfADegree) {
  // With beta = 0.005 the dead band 2 beta dt is 0.003 deg: the pipeline then shows what the
  // filter does, to well under 0.01 deg.
  for (const char* name : {"steps18-pitch", "defined-steps-roll"}) {
    const auto p = protocolNamed(name);
    std::vector<ev::EvaluationInput> in(1);
    in[0].recording = simulate(p, 11, false).recording;
    in[0].sensor = "sim";
    ev::EvaluationOptions o;
    o.filters = {{"madgwick", {{"beta", 0.005}}}};
    const auto r = ev::evaluate(in, p, o);
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_LT(r->table[0].roll.max_abs_deg, 0.01) << name;
    EXPECT_LT(r->table[0].pitch.max_abs_deg, 0.01) << name;
  }
}

/// Two simulated sensors (different error seeds) x five repetitions (noise seeds).
std::vector<ev::EvaluationInput> typicalInputs(const pr::Protocol& p) {
  std::vector<ev::EvaluationInput> in;
  for (int sensor = 1; sensor <= 2; ++sensor)
    for (int rep = 1; rep <= 5; ++rep) {
      ev::EvaluationInput e;
      e.recording = simulate(p, static_cast<uint64_t>(100 * sensor + rep), true,
                             static_cast<uint64_t>(sensor))
                        .recording;
      e.sensor = "Sensor " + std::to_string(sensor);
      e.repetition = rep;
      in.push_back(std::move(e));
    }
  return in;
}

class TypicalSession : public testing::TestWithParam<const char*> {};

// As in the thesis the sensors are calibrated first (here with their exact calibration, as a
// perfect turntable would give); what remains are noise, quantisation and the gyro bias walk,
// which gyro integration cannot correct.
TEST_P(TypicalSession, TablesAndGyroIntegrationWorst) {
  const auto p = protocolNamed(GetParam());
  const auto inputs = typicalInputs(p);
  for (auto method : {ev::SectionMethod::Rest, ev::SectionMethod::Thesis}) {
    ev::EvaluationOptions o;
    o.sections = method;
    for (int sensor = 1; sensor <= 2; ++sensor)
      o.sensor_calibrations["Sensor " + std::to_string(sensor)] =
          calibrationFromTruth(gm::ImuErrors::typical(static_cast<uint64_t>(sensor)));
    const auto r = ev::evaluate(inputs, p, o);
    ASSERT_TRUE(r) << r.error().message;
    ASSERT_EQ(r->table.size(), 6u);
    const std::size_t n_steps = p.staticSteps().size() - 1;
    EXPECT_EQ(r->steps.size(), 2u * 3u * 5u * n_steps);
    for (const char* sensor : {"Sensor 1", "Sensor 2"}) {
      const auto* gyro = ev::findRow(*r, sensor, "gyro");
      const auto* madg = ev::findRow(*r, sensor, "madgwick");
      const auto* mah = ev::findRow(*r, sensor, "mahony");
      ASSERT_TRUE(gyro && madg && mah);
      EXPECT_EQ(gyro->n_repetitions, 5);
      EXPECT_EQ(gyro->roll.per_step_rmse_deg.size(), n_steps);
      // The protocol's own axis is the thesis' table column.
      auto main = [&](const ev::TableRow* row) {
        return p.axis == "roll" ? row->roll : row->pitch;
      };
      EXPECT_GT(main(gyro).rmse_mean_deg, main(madg).rmse_mean_deg)
          << sensor << " " << ev::sectionMethodName(method);
      EXPECT_GT(main(gyro).rmse_mean_deg, main(mah).rmse_mean_deg)
          << sensor << " " << ev::sectionMethodName(method);
      EXPECT_GT(main(madg).rmse_mean_deg, 0.0);
      EXPECT_GT(main(gyro).rmse_std_deg, 0.0);
      EXPECT_GT(gyro->angle.rmse_mean_deg, madg->angle.rmse_mean_deg) << sensor;
    }
    for (const auto& row : r->table)
      std::printf("  %s %s %s: roll %.4f (STD %.4f) pitch %.4f (STD %.4f) deg\n", GetParam(),
                  ev::sectionMethodName(method), (row.sensor + " " + row.filter).c_str(),
                  row.roll.rmse_mean_deg, row.roll.rmse_std_deg, row.pitch.rmse_mean_deg,
                  row.pitch.rmse_std_deg);
    const auto j = ev::resultToJson(*r);
    EXPECT_EQ(j["aggregation"], "steps");
    EXPECT_EQ(j["tables"].size(), 6u);
    EXPECT_EQ(j["per_step"][0]["rmse_pitch_deg"].size(), n_steps);
  }
}

INSTANTIATE_TEST_SUITE_P(Protocols, TypicalSession,
                         testing::Values("steps18-pitch", "steps18-roll", "defined-steps-pitch",
                                         "defined-steps-roll"),
                         [](const testing::TestParamInfo<const char*>& i) {
                           std::string s = i.param;
                           for (char& c : s)
                             if (c == '-') c = '_';
                           return s;
                         });

TEST(Evaluation, UncalibratedTypicalSensorsStillGiveTables) {
  const auto p = protocolNamed("steps18-pitch");
  const auto r = ev::evaluate(typicalInputs(p), p, {});
  ASSERT_TRUE(r) << r.error().message;
  ASSERT_EQ(r->table.size(), 6u);
  // Uncalibrated acc biases of up to 0.6 m/s^2 tilt the filters' references: errors of degrees.
  for (const auto& row : r->table)
    EXPECT_GT(row.pitch.rmse_mean_deg, 0.05) << row.sensor << " " << row.filter;
}

TEST(Evaluation, WrongProtocolGivesTheCountMismatch) {
  const auto p18 = protocolNamed("steps18-pitch");
  const auto pdef = protocolNamed("defined-steps-pitch");
  std::vector<ev::EvaluationInput> in(1);
  in[0].recording = simulate(p18, 3, true).recording;
  in[0].recording.source_path = "rep1.csv";
  in[0].sensor = "s";
  for (auto method : {ev::SectionMethod::Rest, ev::SectionMethod::Thesis}) {
    ev::EvaluationOptions o;
    o.sections = method;
    const auto r = ev::evaluate(in, pdef, o);
    ASSERT_FALSE(r);
    const std::string& m = r.error().message;
    EXPECT_NE(m.find("rep1.csv"), std::string::npos) << m;
    EXPECT_NE(m.find("found 21 static sections"), std::string::npos) << m;
    EXPECT_NE(m.find("expects 13 static steps"), std::string::npos) << m;
    EXPECT_NE(m.find(ev::sectionMethodName(method)), std::string::npos) << m;
  }
}

TEST(Evaluation, AggregationModeChangesTheTableNotTheSteps) {
  const auto p = protocolNamed("steps18-roll");
  std::vector<ev::EvaluationInput> in;
  for (int rep = 1; rep <= 3; ++rep) {
    ev::EvaluationInput e;
    e.recording = simulate(p, static_cast<uint64_t>(rep), true, 5).recording;
    e.sensor = "S";
    e.repetition = rep;
    in.push_back(std::move(e));
  }
  ev::EvaluationOptions o;
  o.filters = {{"gyro", {}}};
  const auto a = ev::evaluate(in, p, o);
  o.aggregation = ev::Aggregation::Repetitions;
  const auto b = ev::evaluate(in, p, o);
  ASSERT_TRUE(a && b);
  ASSERT_EQ(a->steps.size(), b->steps.size());
  for (std::size_t k = 0; k < a->steps.size(); ++k)
    EXPECT_EQ(a->steps[k].error.roll_err_deg, b->steps[k].error.roll_err_deg);
  // Recompute both modes from the step rows.
  std::vector<std::vector<double>> e(3);
  for (const auto& s : a->steps)
    e[static_cast<std::size_t>(s.repetition - 1)].push_back(s.error.roll_err_deg);
  EXPECT_DOUBLE_EQ(a->table[0].roll.rmse_mean_deg,
                   ev::aggregateErrors(e, ev::Aggregation::Steps).rmse_mean_deg);
  EXPECT_DOUBLE_EQ(b->table[0].roll.rmse_mean_deg,
                   ev::aggregateErrors(e, ev::Aggregation::Repetitions).rmse_mean_deg);
  EXPECT_NE(a->table[0].roll.rmse_std_deg, b->table[0].roll.rmse_std_deg);
  EXPECT_EQ(ev::resultToJson(*b)["aggregation"], "repetitions");
}

TEST(Evaluation, CombinedThesisTableTakesEachColumnFromItsProtocol) {
  const auto pr_ = protocolNamed("steps18-roll");
  const auto pp = protocolNamed("steps18-pitch");
  std::vector<ev::EvaluationInput> ir(1), ip(1);
  ir[0].recording = simulate(pr_, 1, true, 9).recording;
  ip[0].recording = simulate(pp, 2, true, 9).recording;
  ir[0].sensor = ip[0].sensor = "S";
  const auto rr = ev::evaluate(ir, pr_, {});
  const auto rp = ev::evaluate(ip, pp, {});
  ASSERT_TRUE(rr && rp);
  const auto t = ev::combineRollPitch(*rr, *rp);
  ASSERT_EQ(t.size(), 3u);
  EXPECT_EQ(t[1].roll.rmse_mean_deg, rr->table[1].roll.rmse_mean_deg);
  EXPECT_EQ(t[1].pitch.rmse_mean_deg, rp->table[1].pitch.rmse_mean_deg);
}

TEST(Evaluation, CsvHasTheContractColumns) {
  const auto p = protocolNamed("defined-steps-pitch");
  std::vector<ev::EvaluationInput> in(1);
  in[0].recording = simulate(p, 4, false).recording;
  in[0].sensor = "a,b";
  const auto r = ev::evaluate(in, p, {});
  ASSERT_TRUE(r) << r.error().message;
  const std::string steps = ev::stepsCsv(*r);
  EXPECT_EQ(steps.substr(0, steps.find('\n')),
            "sensor,repetition,filter,step,expected_deg,roll_err_deg,pitch_err_deg,angle_err_deg");
  EXPECT_EQ(std::count(steps.begin(), steps.end(), '\n'), 1 + 3 * 12);
  EXPECT_NE(steps.find("\n\"a,b\",1,gyro,7,180,"), std::string::npos);  // step 7 is outer 180 deg
  const std::string sum = ev::summaryCsv(*r);
  EXPECT_EQ(sum.substr(0, sum.find('\n')),
            "sensor,filter,rmse_roll_deg,rmse_pitch_deg,std_roll_deg,std_pitch_deg,n_repetitions");
  EXPECT_EQ(std::count(sum.begin(), sum.end(), '\n'), 4);
}

TEST(Evaluation, ConstructionCheckZ) {
  const auto p = protocolNamed("construction-check-z");
  std::vector<ev::EvaluationInput> in(1);
  const auto sim = simulate(p, 5, false);
  in[0].recording = sim.recording;
  in[0].sensor = "S";
  const auto r = ev::evaluate(in, p, {});
  ASSERT_TRUE(r) << r.error().message;
  ASSERT_EQ(r->z_turns.size(), 1u);
  const auto& z = r->z_turns[0];
  // Ideal IMU, ideal gimbal, sensor flat: acc_z = 1 g throughout, no spread.
  EXPECT_NEAR(z.inner_mean_g, 1.0, 1e-6);
  EXPECT_NEAR(z.bearing_mean_g, 1.0, 1e-6);
  EXPECT_LT(z.inner_std_g, 1e-6);
  // The turn sections cover the true rotations.
  std::vector<pr::StepSpan> rot;
  for (const auto& s : sim.spans)
    if (s.kind == pr::StepKind::Rotation) rot.push_back(s);
  ASSERT_EQ(rot.size(), 2u);
  EXPECT_LE(z.inner_turns.start, rot[0].start + 50);
  EXPECT_GE(z.inner_turns.end + 50, rot[0].end);
  EXPECT_LE(z.bearing_turns.start, rot[1].start + 50);
  EXPECT_GE(z.bearing_turns.end + 50, rot[1].end);
  EXPECT_LT(z.inner_turns.end, z.bearing_turns.start);

  // A tilted bearing axis makes acc_z wobble during the bearing turns only.
  gm::SimulationParams sp;
  sp.seed = 5;
  sp.gimbal = gm::GimbalErrors::typical(3);
  in[0].recording = pr::simulateProtocol(p, sp).recording;
  const auto r2 = ev::evaluate(in, p, {});
  ASSERT_TRUE(r2) << r2.error().message;
  EXPECT_GT(r2->z_turns[0].bearing_std_g, 1e-5);
}

TEST(Evaluation, ConstructionCheckY) {
  const auto p = protocolNamed("construction-check-y");
  std::vector<ev::EvaluationInput> in(1);
  in[0].recording = simulate(p, 5, false).recording;
  in[0].sensor = "S";
  ev::EvaluationOptions o;
  o.filters = {{"madgwick", {{"beta", 0.18}}}};
  const auto r = ev::evaluate(in, p, o);
  ASSERT_TRUE(r) << r.error().message;
  ASSERT_EQ(r->y_axis.size(), 1u);
  EXPECT_LT(r->y_axis[0].max_abs_qx, 1e-6);
  EXPECT_LT(r->y_axis[0].max_abs_qz, 1e-6);

  gm::SimulationParams sp;
  sp.seed = 5;
  sp.gimbal = gm::GimbalErrors::typical(3);
  in[0].recording = pr::simulateProtocol(p, sp).recording;
  const auto r2 = ev::evaluate(in, p, o);
  ASSERT_TRUE(r2) << r2.error().message;
  EXPECT_GT(std::max(r2->y_axis[0].max_abs_qx, r2->y_axis[0].max_abs_qz), 1e-3);
}

TEST(Evaluation, BadOptionsAndInputsAreErrors) {
  const auto p = protocolNamed("steps18-pitch");
  std::vector<ev::EvaluationInput> in(1);
  in[0].recording = simulate(p, 1, false).recording;
  in[0].sensor = "S";
  ev::EvaluationOptions o;
  o.filters = {{"kalman", {}}};
  auto r = ev::evaluate(in, p, o);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("kalman"), std::string::npos);
  o.filters = {{"madgwick", {{"gain", 1.0}}}};
  EXPECT_FALSE(ev::evaluate(in, p, o));
  EXPECT_FALSE(ev::evaluate({}, p, {}));
  const auto cal = protocolNamed("ferraris-gimbal");
  r = ev::evaluate(in, cal, {});
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("ferraris"), std::string::npos);
  // Raw units without a calibration.
  in[0].recording.units.acc = "a.u.";
  r = ev::evaluate(in, p, {});
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("calibration"), std::string::npos);
}

TEST(Evaluation, ProgressReachesOneAndCancelStops) {
  const auto p = protocolNamed("steps18-pitch");
  std::vector<ev::EvaluationInput> in(2);
  for (auto& e : in) {
    e.recording = simulate(p, 1, false).recording;
    e.sensor = "S";
  }
  ev::EvaluationOptions o;
  double last = 0.0;
  o.progress = [&](double f, const std::string&) {
    EXPECT_GE(f, last - 1e-12);
    last = f;
    return true;
  };
  o.threads = 1;
  ASSERT_TRUE(ev::evaluate(in, p, o));
  EXPECT_NEAR(last, 1.0, 1e-12);
  o.progress = [](double f, const std::string&) { return f < 0.3; };
  o.threads = 2;
  const auto r = ev::evaluate(in, p, o);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("cancelled"), std::string::npos);
}

TEST(Evaluation, ThreadCountDoesNotChangeResults) {
  const auto p = protocolNamed("defined-steps-roll");
  const auto inputs = typicalInputs(p);
  ev::EvaluationOptions o;
  o.threads = 1;
  const auto a = ev::evaluate(inputs, p, o);
  o.threads = 4;
  const auto b = ev::evaluate(inputs, p, o);
  ASSERT_TRUE(a && b);
  EXPECT_EQ(ev::stepsCsv(*a), ev::stepsCsv(*b));
}

}  // namespace
}  // namespace gimballab::test

namespace gimballab::test {
namespace {

// Regression: holds much longer than the peak distance (operators who wait 15-20 s) gave noise
// maxima inside the hold that passed a plain height-ratio test; the thesis detector must still
// find exactly one section per hold, also for uncalibrated sensors (drifting gyro integration).
TEST(Evaluation, ThesisDetectorWithLongHolds) {
  const auto p = protocolNamed("steps18-pitch");
  pr::OperatorTiming timing;
  timing.hold_extra_min_s = 4.0;
  timing.hold_extra_max_s = 12.0;
  std::vector<ev::EvaluationInput> in;
  for (int sensor = 1; sensor <= 2; ++sensor) {
    gm::SimulationParams sp;
    sp.seed = static_cast<uint64_t>(100 * sensor + 1);
    sp.imu = gm::ImuErrors::typical(static_cast<uint64_t>(sensor));
    ev::EvaluationInput e;
    e.recording = pr::simulateProtocol(p, sp, timing).recording;
    e.sensor = "S" + std::to_string(sensor);
    in.push_back(std::move(e));
  }
  ev::EvaluationOptions o;
  o.sections = ev::SectionMethod::Thesis;
  const auto r = ev::evaluate(in, p, o);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->sections.size(), 6u);
  for (const auto& s : r->sections) EXPECT_EQ(s.ranges.size(), 21u);
}

}  // namespace
}  // namespace gimballab::test
