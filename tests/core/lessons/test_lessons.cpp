// Lessons as data: the shipped course loads and every slide is valid; a broken lesson file is
// refused with its file and field named; the experiments behind the slides give the answers
// the lessons teach (readouts of known poses, drift of gyro integration against the corrected
// filters, a Ferraris calibration that recovers the injected errors, the effect of gimbal
// construction errors on the two evaluation methods).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <set>

#include "core/lessons/lesson.hpp"
#include "core/lessons/lesson_experiments.hpp"
#include "test_paths.hpp"

namespace fs = std::filesystem;
namespace ls = gimballab::core::lessons;
using nlohmann::json;

namespace {

json goodLesson() {
  return json::parse(R"({"id": "t", "title": "T", "slides": [{"title": "S", "text": "x",
    "gimbal": {"outer_deg": 90}, "experiment": {"kind": "drift", "params": {"bias_dps": 1}}}]})");
}

}  // namespace

TEST(Lessons, TheShippedCourseLoads) {
  const auto set = ls::loadLessons(gimballab::test::resources("lessons"));
  for (const auto& e : set.errors) ADD_FAILURE() << e.message;
  ASSERT_EQ(set.lessons.size(), 6u);
  const std::vector<std::string> ids = {"frames", "gimbal-lock", "sensors",
                                        "drift",  "ferraris",    "steps"};
  std::set<ls::ExperimentKind> kinds;
  for (std::size_t i = 0; i < ids.size(); ++i) {
    EXPECT_EQ(set.lessons[i].id, ids[i]);
    EXPECT_GE(set.lessons[i].slides.size(), 3u) << ids[i];
    for (const auto& s : set.lessons[i].slides) {
      EXPECT_FALSE(s.title.empty());
      EXPECT_GT(s.text.size(), 100u) << ids[i] << ": " << s.title;
      if (s.experiment) kinds.insert(s.experiment->kind);
    }
  }
  EXPECT_EQ(kinds.size(), 6u) << "every kind of experiment is used by a lesson";
  // Defaults are filled in for parameters a slide does not give.
  const auto& drift = set.lessons[3].slides[0].experiment;
  ASSERT_TRUE(drift.has_value());
  EXPECT_EQ(drift->params.size(), ls::experimentParams(ls::ExperimentKind::Drift).size());
}

TEST(Lessons, ErrorsNameTheFileAndTheField) {
  const std::string file = "lessons/x.json";
  ASSERT_TRUE(ls::lessonFromJson(goodLesson(), file).has_value());
  struct Case {
    std::function<void(json&)> spoil;
    std::string field;
  };
  const std::vector<Case> cases = {
      {[](json& j) { j.erase("title"); }, "title"},
      {[](json& j) { j["id"] = "Has Space"; }, "id"},
      {[](json& j) { j["slides"] = json::array(); }, "slides"},
      {[](json& j) { j["colour"] = 1; }, "colour"},
      {[](json& j) { j["slides"][0]["text"] = ""; }, "slides[0].text"},
      {[](json& j) { j["slides"][0]["gimbal"]["outer_deg"] = "ninety"; },
       "slides[0].gimbal.outer_deg"},
      {[](json& j) { j["slides"][0]["gimbal"]["middle_deg"] = 3; }, "slides[0].gimbal.middle_deg"},
      {[](json& j) { j["slides"][0]["experiment"]["kind"] = "magic"; },
       "slides[0].experiment.kind"},
      {[](json& j) { j["slides"][0]["experiment"]["params"]["bias_dps"] = 99; },
       "slides[0].experiment.params.bias_dps"},
      {[](json& j) { j["slides"][0]["experiment"]["params"]["beta"] = 0.1; },
       "slides[0].experiment.params.beta"},
  };
  for (const auto& c : cases) {
    json j = goodLesson();
    c.spoil(j);
    auto l = ls::lessonFromJson(j, file);
    ASSERT_FALSE(l.has_value()) << c.field;
    EXPECT_EQ(l.error().kind, gimballab::core::ErrorKind::Format);
    EXPECT_EQ(l.error().where.file, file);
    EXPECT_EQ(l.error().where.field, c.field);
    EXPECT_NE(l.error().message.find(file), std::string::npos) << l.error().message;
    EXPECT_NE(l.error().message.find(c.field), std::string::npos) << l.error().message;
  }
  // A folder with a broken file: the good one loads, the broken one is named.
  const fs::path dir = gimballab::test::tempPath("lessons", "dir");
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::ofstream(dir / "a.json") << goodLesson().dump();
  std::ofstream(dir / "b.json") << "{not json";
  const auto set = ls::loadLessons(dir.string());
  EXPECT_EQ(set.lessons.size(), 1u);
  ASSERT_EQ(set.errors.size(), 1u);
  EXPECT_EQ(set.errors[0].where.file, (dir / "b.json").string());
  fs::remove_all(dir);
}

TEST(Lessons, PoseReadoutsOfKnownPoses) {
  const auto zero = ls::poseReadout({0, 0, 0});
  EXPECT_NEAR((zero.acc_m_s2 - Eigen::Vector3d(0, 0, 9.81)).norm(), 0.0, 1e-9);
  EXPECT_NEAR(zero.lock_margin_deg, 0.0, 1e-6) << "outer 0: gimbal lock";
  EXPECT_NEAR(zero.euler_margin_deg, 90.0, 1e-6);
  EXPECT_EQ(zero.up, "+Z");
  const auto side = ls::poseReadout({0, 90, 0});
  EXPECT_NEAR(side.lock_margin_deg, 90.0, 1e-6);
  EXPECT_NEAR(side.euler_margin_deg, 0.0, 1e-6) << "pitch 90 deg: the Euler singularity";
  EXPECT_EQ(side.up, "+X");
  EXPECT_NEAR(side.acc_m_s2.x(), 9.81, 1e-9);
  // Heading does not change what the accelerometer reads.
  const auto a = ls::poseReadout({0, 36, 0}), b = ls::poseReadout({90, 36, 0});
  EXPECT_NEAR((a.acc_m_s2 - b.acc_m_s2).norm(), 0.0, 1e-9);
  EXPECT_NEAR(a.tilt_deg, 36.0, 1e-9);
  // The inner device turns about Z_S, whatever the other dials.
  const auto w = ls::gyroReading({54, 72, 18}, gimballab::core::gimbal::Joint::Inner, 30.0);
  EXPECT_NEAR(std::abs(w.z()), 30.0, 1e-9);
  EXPECT_NEAR(std::hypot(w.x(), w.y()), 0.0, 1e-9);
}

TEST(Lessons, GyroIntegrationDriftsWhileTheCorrectedFiltersStayFlat) {
  auto run =
      ls::runDrift({{"bias_dps", 1.0}, {"noise", 1.0}, {"duration_s", 60.0}, {"swing_deg", 40.0}});
  ASSERT_TRUE(run.has_value()) << run.error().message;
  ASSERT_EQ(run->filters.size(), 4u);
  for (const auto& f : run->filters) EXPECT_EQ(run->error_deg.at(f).size(), run->t_s.size());
  // The motion for a 3D replay: the dials of the hand motion are the true orientation on the
  // ideal gimbal, and each estimate's error is the one tracked.
  ASSERT_EQ(run->dials.size(), run->t_s.size());
  ASSERT_EQ(run->true_q_ES.size(), run->t_s.size());
  const gimballab::core::gimbal::GimbalModel ideal;
  double moved = 0.0;
  for (std::size_t i = 0; i < run->dials.size(); ++i) {
    EXPECT_LT(ideal.q_ES(run->dials[i]).angularDistance(run->true_q_ES[i]), 1e-6) << i;
    moved = std::max(moved, std::abs(run->dials[i].inner_deg - run->dials[0].inner_deg));
  }
  EXPECT_GT(moved, 45.0) << "the inner device turns during the run";
  for (const auto& f : run->filters) {
    ASSERT_EQ(run->q_ES.at(f).size(), run->t_s.size()) << f;
    const std::size_t last = run->t_s.size() - 1;
    const auto err = run->q_ES.at(f)[last] * run->true_q_ES[last].conjugate();
    EXPECT_NEAR(gimballab::core::math::inclinationHeading(err).inclination_rad * 180.0 / M_PI,
                run->error_deg.at(f)[last], 1e-9)
        << f;
  }
  const double gyro = run->final_deg.at("gyro");
  // A 1 deg/s bias over a minute: degrees of inclination error for integration alone (the
  // turns move the bias between the earth axes, so it does not all add up).
  EXPECT_GT(gyro, 5.0);
  for (const auto& f : run->filters)
    std::printf("drift, bias 1 deg/s, 60 s: %s %.3f deg\n", f.c_str(), run->final_deg.at(f));
  for (const char* f : {"madgwick", "mahony", "vqf"}) {
    EXPECT_LT(run->final_deg.at(f), 3.0) << f;
    EXPECT_LT(run->final_deg.at(f) * 5.0, gyro) << f;
  }
  // Twice the bias, twice the drift (roughly).
  auto run2 =
      ls::runDrift({{"bias_dps", 2.0}, {"noise", 1.0}, {"duration_s", 60.0}, {"swing_deg", 40.0}});
  ASSERT_TRUE(run2.has_value());
  EXPECT_GT(run2->final_deg.at("gyro"), 1.4 * gyro);
}

TEST(Lessons, FerrarisRecoversTheInjectedErrors) {
  auto run = ls::runFerraris({{"scale_pct", 3.0},
                              {"misalignment_deg", 1.5},
                              {"acc_bias_m_s2", 0.3},
                              {"gyr_bias_dps", 1.0}});
  ASSERT_TRUE(run.has_value()) << run.error().message;
  EXPECT_EQ(run->readings.rows.size(), 9u) << "six poses and three turns";
  // Where the gimbal is for each row: the poses lie still, the turns name their joint.
  ASSERT_EQ(run->poses.size(), run->readings.rows.size());
  int turns = 0;
  for (std::size_t r = 0; r < run->poses.size(); ++r) {
    const bool turn = run->readings.rows[r][1].rfind("turn", 0) == 0;
    EXPECT_EQ(run->poses[r].joint.has_value(), turn) << r;
    if (turn) {
      ++turns;
      EXPECT_NEAR(std::abs(run->poses[r].angle_deg), 360.0, 1e-9) << r;
    }
  }
  EXPECT_EQ(turns, 3);
  EXPECT_NE(run->poses[0].dials, run->poses[1].dials);
  ASSERT_EQ(run->recovered.rows.size(), 6u);
  // Injected (columns 1..3) against calibrated (4..6): scale within 0.1 %, misalignment within
  // 0.1 deg, acc bias within 0.02 m/s^2, gyro bias within 0.02 deg/s.
  const double tol[] = {0.1, 0.1, 0.1, 0.1, 0.02, 0.02};
  for (std::size_t r = 0; r < 6; ++r)
    for (std::size_t k = 0; k < 3; ++k)
      EXPECT_NEAR(run->recovered.values[r][1 + k], run->recovered.values[r][4 + k], tol[r])
          << run->recovered.rows[r][0] << " axis " << k;
  // The injected misalignment shows as what was asked for (1.5 deg between the axes).
  for (std::size_t r : {2u, 3u})
    for (std::size_t k = 0; k < 3; ++k) {
      EXPECT_GT(std::abs(run->recovered.values[r][1 + k]), 0.7)
          << run->recovered.rows[r][0] << " axis " << k;
      EXPECT_LT(std::abs(run->recovered.values[r][1 + k]), 1.6)
          << run->recovered.rows[r][0] << " axis " << k;
    }
  EXPECT_NEAR(std::abs(run->recovered.values[2][1]), 1.5, 0.05);
  EXPECT_GT(run->session_s, 60.0);
  EXPECT_LT(run->session_s, 180.0) << "calibrated in two minutes or less";
}

TEST(Lessons, ConstructionErrorsHurtDefinedStepsMoreThanThe18DegMethod) {
  auto run = ls::runSteps({{"gimbal_error", 2.0}, {"repetitions", 1.0}});
  ASSERT_TRUE(run.has_value()) << run.error().message;
  EXPECT_EQ(run->table.rows.size(), 4u);
  const double s18 =
      run->rmse_errors_deg.at("steps18-pitch") - run->rmse_ideal_deg.at("steps18-pitch");
  const double def = run->rmse_errors_deg.at("defined-steps-pitch") -
                     run->rmse_ideal_deg.at("defined-steps-pitch");
  EXPECT_GT(def, 0.1) << "defined steps count the gimbal's errors as the filter's";
  EXPECT_GT(def, 2.0 * std::abs(s18));
  // The run names the errors it drew; scaledErrors scales every angle but the wobble's phase.
  const auto typical = gimballab::core::gimbal::GimbalErrors::typical(1);
  EXPECT_DOUBLE_EQ(run->gimbal.inner_tilt_x_deg, 2.0 * typical.inner_tilt_x_deg);
  EXPECT_DOUBLE_EQ(run->gimbal.bearing_wobble_phase_deg, typical.bearing_wobble_phase_deg);
  const auto none = ls::scaledErrors(typical, 0.0);
  EXPECT_EQ(none.mount_yaw_deg, 0.0);
  EXPECT_EQ(none.bearing_zero_deg, 0.0);
  EXPECT_EQ(none.bearing_wobble_deg, 0.0);
  EXPECT_DOUBLE_EQ(ls::scaledErrors(typical, 10.0).outer_tilt_z_deg,
                   10.0 * typical.outer_tilt_z_deg);
}
