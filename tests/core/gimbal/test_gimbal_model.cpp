#include <gtest/gtest.h>

#include "core/gimbal/gimbal_model.hpp"

using namespace gimballab::core;
using namespace gimballab::core::gimbal;
using math::Vec3;

namespace {
Vec3 upInSensor(const math::Quat& q) { return q.conjugate() * Vec3::UnitZ(); }
}  // namespace

// docs/DOMAIN.md, "Ferraris positions": the six Ferraris positions and the axis that points up.
struct PoseCase {
  double outer, inner;
  Vec3 up_S;
  const char* name;
};

class FerrarisPoses : public ::testing::TestWithParam<PoseCase> {};

TEST_P(FerrarisPoses, AxisUpMatchesTable) {
  const PoseCase c = GetParam();
  for (double bearing : {0.0, 54.0, 270.0}) {
    const auto q = GimbalModel::idealQ_ES({bearing, c.outer, c.inner});
    EXPECT_NEAR((upInSensor(q) - c.up_S).norm(), 0.0, 1e-12) << c.name << " bearing " << bearing;
    EXPECT_EQ(axisUp(q).axis, c.name);
    EXPECT_NEAR(axisUp(q).off_vertical_deg, 0.0, 1e-6);
  }
}

INSTANTIATE_TEST_SUITE_P(Table, FerrarisPoses,
                         ::testing::Values(PoseCase{90, 0, Vec3::UnitX(), "+X"},
                                           PoseCase{90, 180, -Vec3::UnitX(), "-X"},
                                           PoseCase{90, 90, Vec3::UnitY(), "+Y"},
                                           PoseCase{90, 270, -Vec3::UnitY(), "-Y"},
                                           PoseCase{0, 0, Vec3::UnitZ(), "+Z"},
                                           PoseCase{180, 0, -Vec3::UnitZ(), "-Z"}));

TEST(GimbalModel, OuterTurnsAboutYWithInnerZeroAndXWithInner90) {
  // Inner at 0: the outer device pitches the sensor (rotation about Y_S); inner at 90: roll.
  const auto q0 = GimbalModel::idealQ_ES({0, 0, 0});
  const auto q18 = GimbalModel::idealQ_ES({0, 18, 0});
  const Vec3 axis = math::quatLog(q0.conjugate() * q18);
  EXPECT_NEAR(axis.normalized().cwiseAbs().y(), 1.0, 1e-12);
  EXPECT_NEAR(axis.norm() * math::kDegPerRad, 18.0, 1e-9);
  const auto r0 = GimbalModel::idealQ_ES({0, 0, 90});
  const auto r18 = GimbalModel::idealQ_ES({0, 18, 90});
  EXPECT_NEAR(math::quatLog(r0.conjugate() * r18).normalized().cwiseAbs().x(), 1.0, 1e-12);
}

TEST(GimbalModel, ClockwiseDialIsNegativeAboutUpAxis) {
  // A positive (clockwise from the tip) inner turn at zero position turns the sensor
  // negatively about Z_S, which points up: imucal's -360 deg convention.
  const auto a = GimbalModel::idealQ_ES({0, 0, 0});
  const auto b = GimbalModel::idealQ_ES({0, 0, 10});
  EXPECT_NEAR(math::quatLog(a.conjugate() * b).z() * math::kDegPerRad, -10.0, 1e-9);
}

TEST(GimbalModel, GimbalLockAtOuter0And180) {
  const GimbalModel m;
  EXPECT_NEAR(m.lockMargin_deg({0, 0, 0}), 0.0, 1e-6);
  EXPECT_NEAR(m.lockMargin_deg({30, 180, 45}), 0.0, 1e-6);
  EXPECT_NEAR(m.lockMargin_deg({0, 90, 0}), 90.0, 1e-9);
  EXPECT_NEAR(m.lockMargin_deg({0, 36, 0}), 36.0, 1e-9);
  // At lock, bearing and inner turn the sensor about the same axis: same orientation change.
  const auto viaBearing = GimbalModel::idealQ_ES({20, 0, 0});
  const auto viaInner = GimbalModel::idealQ_ES({0, 0, 20});
  EXPECT_NEAR(math::geodesicAngle(viaBearing, viaInner), 0.0, 1e-7);
}

TEST(GimbalModel, ErrorsShowUpAsDesigned) {
  // Dial zero offset: the outer offset tilts the zero position by exactly that much.
  GimbalErrors e;
  e.outer_zero_deg = 0.4;
  EXPECT_NEAR(math::geodesicAngle(GimbalModel(e).q_ES({0, 0, 0}), math::Quat::Identity()) * math::kDegPerRad, 0.4, 1e-9);
  // Inner-axis tilt: turning the inner device no longer keeps Z_S vertical; half a turn tilts
  // the sensor by twice the axis tilt.
  GimbalErrors t;
  t.inner_tilt_x_deg = 1.0;
  const GimbalModel tilted(t);
  EXPECT_NEAR(axisUp(tilted.q_ES({0, 0, 0})).off_vertical_deg, 0.0, 1e-9);
  EXPECT_NEAR(axisUp(tilted.q_ES({0, 0, 180})).off_vertical_deg, 2.0, 1e-6);
  // Outer-axis tilt: with a perfectly aligned frame only w and y change when the outer device
  // turns; a misaligned one adds x/z parts (thesis 4.1).
  const auto ideal = GimbalModel::idealQ_ES({0, 90, 0});
  EXPECT_NEAR(ideal.x(), 0.0, 1e-12);
  EXPECT_NEAR(ideal.z(), 0.0, 1e-12);
  GimbalErrors o;
  o.outer_tilt_z_deg = 1.0;
  const auto q = GimbalModel(o).q_ES({0, 90, 0});
  EXPECT_NEAR(std::abs(q.x()) + std::abs(q.z()), std::sin(math::kPi / 4) * std::sin(1.0 * math::kRadPerDeg), 1e-6);
  // Mount rotation composes at the sensor.
  GimbalErrors m;
  m.mount_yaw_deg = 2.0;
  EXPECT_NEAR(math::geodesicAngle(GimbalModel(m).q_ES({0, 0, 0}), math::rotZ(2.0 * math::kRadPerDeg)), 0.0, 1e-7);
  // Bearing wobble changes the tilt with the bearing angle.
  GimbalErrors w;
  w.bearing_wobble_deg = 0.2;
  EXPECT_NEAR(axisUp(GimbalModel(w).q_ES({0, 0, 0})).off_vertical_deg, 0.2, 1e-9);
  EXPECT_NEAR(axisUp(GimbalModel(w).q_ES({123, 0, 0})).off_vertical_deg, 0.2, 1e-9);
}

TEST(GimbalModel, ErrorsJsonRoundTripAndValidation) {
  const GimbalErrors e = GimbalErrors::typical(7);
  auto back = GimbalErrors::fromJson(e.toJson(), "test");
  ASSERT_TRUE(back.has_value());
  EXPECT_EQ(back->toJson(), e.toJson());
  auto bad = GimbalErrors::fromJson({{"outer_zero_deg", 45.0}}, "f.json");
  ASSERT_FALSE(bad.has_value());
  EXPECT_NE(bad.error().message.find("outer_zero_deg"), std::string::npos);
  EXPECT_FALSE(GimbalErrors::fromJson({{"nonsense", 1.0}}, "f.json").has_value());
  EXPECT_TRUE(GimbalErrors::none().validate().empty());
}

TEST(GimbalModel, SnapToDetent) {
  EXPECT_EQ(snapToDetent(17.0), 18.0);
  EXPECT_EQ(snapToDetent(-10.0), -18.0);
  EXPECT_EQ(snapToDetent(8.0), 0.0);
}
