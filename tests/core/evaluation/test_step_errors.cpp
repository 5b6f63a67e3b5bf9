// Step errors and aggregation against hand-computed answers.
#include "core/evaluation/step_errors.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "core/evaluation/aggregation.hpp"

namespace gimballab::test {
namespace {

namespace ev = core::evaluation;
namespace math = core::math;
using math::Quat;

Quat ry(double deg) { return math::rotY(deg * math::kRadPerDeg); }
Quat rx(double deg) { return math::rotX(deg * math::kRadPerDeg); }
Quat rz(double deg) { return math::rotZ(deg * math::kRadPerDeg); }

TEST(StepErrors, DefinedStepsRecoverSmallErrorsAtPitch90And270) {
  // Expected poses of defined-steps-pitch: Ry(-outer). Estimates: a heading offset of 40 deg
  // (6D filters do not know heading) times expected times a known small error in S.
  const std::vector<double> dial = {0, 18, 0, 90, 0, 270};
  std::vector<Quat> expected, means;
  const Quat err_ES = math::fromEulerZyxDeg({0.2, 0.3, 0.0});  // roll 0.2, pitch 0.3, in S
  for (std::size_t i = 0; i < dial.size(); ++i) {
    expected.push_back(ry(-dial[i]));
    means.push_back(rz(40.0) * expected.back() * (i == 0 ? Quat::Identity() : err_ES));
  }
  const auto e = ev::definedStepsErrors(means, expected, dial);
  ASSERT_EQ(e.size(), dial.size() - 1);
  for (std::size_t i = 0; i < e.size(); ++i) {
    EXPECT_NEAR(e[i].roll_err_deg, 0.2, 1e-9) << i;
    EXPECT_NEAR(e[i].pitch_err_deg, 0.3, 1e-9) << i;
    EXPECT_NEAR(e[i].yaw_err_deg, 0.0, 1e-9) << i;
    EXPECT_NEAR(e[i].angle_err_deg,
                math::geodesicAngle(err_ES, Quat::Identity()) * math::kDegPerRad, 1e-9);
    EXPECT_DOUBLE_EQ(e[i].expected_deg, dial[i + 1]);
  }
}

TEST(StepErrors, DefinedStepsIdealIsZeroForEveryHeading) {
  const std::vector<double> dial = {0, 90, 0, 180, 0, 270, 0, 360};
  for (double heading : {0.0, 90.0, -135.0, 180.0}) {
    std::vector<Quat> expected, means;
    for (double d : dial) {
      expected.push_back(ry(-d) * rz(-90.0));  // roll protocol: inner at 90
      means.push_back(rz(heading) * expected.back());
    }
    for (const auto& e : ev::definedStepsErrors(means, expected, dial)) {
      EXPECT_NEAR(e.roll_err_deg, 0.0, 1e-9);
      EXPECT_NEAR(e.pitch_err_deg, 0.0, 1e-9);
      EXPECT_NEAR(e.angle_err_deg, 0.0, 1e-6);
    }
  }
}

TEST(StepErrors, Steps18DeviationFromTheExpectedStep) {
  // 21 poses 18 deg apart about Y_S; the estimate overshoots step i by 0.01 * i deg in pitch.
  std::vector<Quat> expected, means;
  double est = 0.0;
  for (int i = 0; i <= 20; ++i) {
    expected.push_back(ry(-18.0 * i));
    if (i > 0) est += -18.0 - 0.01 * i;
    means.push_back(rz(25.0) * ry(est));
  }
  const auto e = ev::steps18Errors(means, expected);
  ASSERT_EQ(e.size(), 20u);
  for (int i = 1; i <= 20; ++i) {
    const auto& s = e[static_cast<std::size_t>(i - 1)];
    EXPECT_NEAR(s.expected_deg, 18.0, 1e-9);
    EXPECT_NEAR(s.pitch_err_deg, -0.01 * i, 1e-9) << i;
    EXPECT_NEAR(s.roll_err_deg, 0.0, 1e-9);
    EXPECT_NEAR(s.angle_err_deg, 0.01 * i, 1e-9);
  }
}

TEST(StepErrors, HeadingPartOfAPureTiltIsIdentity) {
  const Quat h = ev::headingPart(rx(180.0));
  EXPECT_NEAR(h.w(), 1.0, 1e-12);
  const Quat k = ev::headingPart(rz(30.0) * ry(10.0));
  EXPECT_NEAR(math::geodesicAngle(k, rz(30.0)) * math::kDegPerRad, 0.0, 2.0);  // twist close to 30
  EXPECT_NEAR(k.x(), 0.0, 1e-15);
  EXPECT_NEAR(k.y(), 0.0, 1e-15);
}

TEST(Aggregation, StepsAndRepetitionsKnownAnswers) {
  const std::vector<std::vector<double>> e = {{1.0, 2.0, -2.0}, {3.0, -4.0, 2.0}};
  const auto s = ev::aggregateErrors(e, ev::Aggregation::Steps);
  ASSERT_EQ(s.per_step_rmse_deg.size(), 3u);
  EXPECT_NEAR(s.per_step_rmse_deg[0], std::sqrt(5.0), 1e-12);
  EXPECT_NEAR(s.per_step_rmse_deg[1], std::sqrt(10.0), 1e-12);
  EXPECT_NEAR(s.per_step_rmse_deg[2], 2.0, 1e-12);
  const double m = (std::sqrt(5.0) + std::sqrt(10.0) + 2.0) / 3.0;
  EXPECT_NEAR(s.rmse_mean_deg, m, 1e-12);
  const double v =
      (std::pow(std::sqrt(5.0) - m, 2) + std::pow(std::sqrt(10.0) - m, 2) + std::pow(2.0 - m, 2)) /
      2.0;
  EXPECT_NEAR(s.rmse_std_deg, std::sqrt(v), 1e-12);
  EXPECT_NEAR(s.mae_deg, 14.0 / 6.0, 1e-12);
  EXPECT_NEAR(s.mean_deg, 2.0 / 6.0, 1e-12);
  EXPECT_NEAR(s.max_abs_deg, 4.0, 0.0);

  const auto r = ev::aggregateErrors(e, ev::Aggregation::Repetitions);
  const double r0 = std::sqrt(9.0 / 3.0), r1 = std::sqrt(29.0 / 3.0);
  EXPECT_NEAR(r.rmse_mean_deg, (r0 + r1) / 2.0, 1e-12);
  EXPECT_NEAR(r.rmse_std_deg, std::abs(r1 - r0) / std::sqrt(2.0), 1e-12);
  EXPECT_EQ(r.per_step_rmse_deg, s.per_step_rmse_deg);  // the series is the same in both modes
}

TEST(Aggregation, EmptyAndSingle) {
  EXPECT_EQ(ev::aggregateErrors({}, ev::Aggregation::Steps).rmse_mean_deg, 0.0);
  const auto one = ev::aggregateErrors({{-3.0}}, ev::Aggregation::Steps);
  EXPECT_DOUBLE_EQ(one.rmse_mean_deg, 3.0);
  EXPECT_DOUBLE_EQ(one.rmse_std_deg, 0.0);
  EXPECT_FALSE(ev::aggregationFromName("mean"));
}

}  // namespace
}  // namespace gimballab::test
