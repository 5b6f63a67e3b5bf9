#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/math/rotation.hpp"

using namespace gimballab::core::math;

namespace {
Quat randomQuat(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return Quat(n(rng), n(rng), n(rng), n(rng)).normalized();
}
double angleDeg(const Quat& a, const Quat& b) { return geodesicAngle(a, b) * kDegPerRad; }
}  // namespace

TEST(Rotation, EulerRoundTripRandom) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-179.0, 179.0), p(-89.0, 89.0);
  for (int i = 0; i < 2000; ++i) {
    EulerZyxDeg e{u(rng), p(rng), u(rng)};
    const EulerZyxDeg back = toEulerZyxDeg(fromEulerZyxDeg(e));
    EXPECT_NEAR(back.roll_deg, e.roll_deg, 1e-8);
    EXPECT_NEAR(back.pitch_deg, e.pitch_deg, 1e-8);
    EXPECT_NEAR(back.yaw_deg, e.yaw_deg, 1e-8);
  }
}

TEST(Rotation, EulerKnownAngles) {
  // Pure rotations about each axis map to one Euler angle.
  EXPECT_NEAR(toEulerZyxDeg(rotX(0.3)).roll_deg, 0.3 * kDegPerRad, 1e-12);
  EXPECT_NEAR(toEulerZyxDeg(rotY(0.3)).pitch_deg, 0.3 * kDegPerRad, 1e-12);
  EXPECT_NEAR(toEulerZyxDeg(rotZ(-0.3)).yaw_deg, -0.3 * kDegPerRad, 1e-12);
  const EulerZyxDeg id = toEulerZyxDeg(Quat::Identity());
  EXPECT_EQ(id.roll_deg, 0.0);
  EXPECT_EQ(id.pitch_deg, 0.0);
  EXPECT_EQ(id.yaw_deg, 0.0);
}

TEST(Rotation, EulerAtPitchSingularity) {
  for (double pitch : {90.0, -90.0}) {
    for (double yaw : {-120.0, 0.0, 35.0, 170.0}) {
      const Quat q = fromEulerZyxDeg({0.0, pitch, yaw});
      const EulerZyxDeg e = toEulerZyxDeg(q);
      EXPECT_NEAR(e.pitch_deg, pitch, 1e-6);
      EXPECT_TRUE(std::isfinite(e.roll_deg) && std::isfinite(e.yaw_deg));
      // Whatever split is chosen, it must describe the same rotation.
      EXPECT_LT(angleDeg(fromEulerZyxDeg(e), q), 1e-5);
    }
  }
}

TEST(Rotation, RotationBetweenCases) {
  std::mt19937 rng(2);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int i = 0; i < 500; ++i) {
    const Vec3 a(n(rng), n(rng), n(rng)), b(n(rng), n(rng), n(rng));
    const Quat q = rotationBetween(a, b);
    EXPECT_NEAR((q * a.normalized() - b.normalized()).norm(), 0.0, 1e-12);
  }
  // Identical, opposite and near-opposite vectors.
  EXPECT_LT(angleDeg(rotationBetween(Vec3::UnitZ(), Vec3::UnitZ()), Quat::Identity()), 1e-12);
  for (const Vec3& a : {Vec3(Vec3::UnitX()), Vec3(Vec3::UnitZ()), Vec3(1, 2, 3)}) {
    const Quat q = rotationBetween(a, -a);
    EXPECT_NEAR((q * a + a).norm(), 0.0, 1e-9);
    EXPECT_NEAR(std::abs(q.norm() - 1.0), 0.0, 1e-12);
  }
  const Quat near = rotationBetween(Vec3(1, 1e-9, 0), Vec3(-1, 0, 0));
  EXPECT_NEAR((near * Vec3::UnitX() + Vec3::UnitX()).norm(), 0.0, 1e-6);
  // Degenerate input gives identity, not NaN.
  const Quat z = rotationBetween(Vec3::Zero(), Vec3::UnitX());
  EXPECT_EQ(z.w(), 1.0);
  const Quat nanq = rotationBetween(Vec3(NAN, 0, 0), Vec3::UnitX());
  EXPECT_EQ(nanq.w(), 1.0);
}

TEST(Rotation, GeodesicAngle) {
  EXPECT_NEAR(geodesicAngle(Quat::Identity(), rotZ(0.5)), 0.5, 1e-12);
  const Quat q = rotY(1.0);
  Quat neg = q;
  neg.coeffs() = -neg.coeffs();
  EXPECT_NEAR(geodesicAngle(q, neg), 0.0, 1e-7);
  EXPECT_NEAR(geodesicAngle(Quat::Identity(), rotX(kPi)), kPi, 1e-7);
  // Tiny angles stay finite (acos near 1 loses precision but not validity).
  EXPECT_GE(geodesicAngle(q, q), 0.0);
}

TEST(Rotation, InclinationHeadingSplit) {
  // A pure heading error has no inclination; a pure tilt has no heading.
  const auto h = inclinationHeading(rotZ(0.4));
  EXPECT_NEAR(h.inclination_rad, 0.0, 1e-7);
  EXPECT_NEAR(h.heading_rad, 0.4, 1e-12);
  const auto t = inclinationHeading(rotX(0.3));
  EXPECT_NEAR(t.inclination_rad, 0.3, 1e-12);
  EXPECT_NEAR(t.heading_rad, 0.0, 1e-12);
  const auto both = inclinationHeading(rotZ(0.2) * rotY(0.1));
  EXPECT_NEAR(both.inclination_rad, 0.1, 1e-9);
}

TEST(Rotation, QuaternionMean) {
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0.0, 0.01);
  const Quat center = fromEulerZyxDeg({10, -20, 30});
  std::vector<Quat> qs;
  for (int i = 0; i < 1000; ++i) {
    Quat q = center * quatExp(Vec3(n(rng), n(rng), n(rng)));
    if (i % 2) q.coeffs() = -q.coeffs();  // sign flips must not matter
    qs.push_back(q);
  }
  EXPECT_LT(angleDeg(quaternionMean(qs), center), 0.05);
  EXPECT_EQ(quaternionMean({}).w(), 1.0);
  // Weighted: all weight on one sample gives that sample.
  std::vector<Quat> two{rotX(0.1), rotX(0.5)};
  std::vector<double> w{0.0, 1.0};
  EXPECT_LT(angleDeg(quaternionMean(two, w), rotX(0.5)), 1e-9);
}

TEST(Rotation, OrientationFromGravity) {
  std::mt19937 rng(4);
  for (int i = 0; i < 200; ++i) {
    const Quat q = randomQuat(rng);
    const Vec3 acc_S = q.conjugate() * Vec3(0, 0, kGravity_m_s2);
    const Quat est = orientationFromGravity(acc_S);
    EXPECT_NEAR((est * acc_S).normalized().z(), 1.0, 1e-12);
    // Inclination of the estimate equals the truth; heading is free.
    EXPECT_NEAR(inclinationHeading(est * q.conjugate()).inclination_rad, 0.0, 1e-6);
  }
  EXPECT_EQ(orientationFromGravity(Vec3::Zero()).w(), 1.0);
}

TEST(Rotation, ExpLog) {
  std::mt19937 rng(5);
  std::normal_distribution<double> n(0.0, 1.0);
  for (double scale : {1e-12, 1e-6, 0.1, 1.0, 3.0}) {
    for (int i = 0; i < 200; ++i) {
      Vec3 v(n(rng), n(rng), n(rng));
      v = v.normalized() * std::min(scale * std::abs(n(rng)) + 1e-15, 3.1);
      const Quat q = quatExp(v);
      EXPECT_NEAR(q.norm(), 1.0, 1e-14);
      EXPECT_NEAR((quatLog(q) - v).norm(), 0.0, 1e-9 * std::max(1.0, v.norm()));
    }
  }
  EXPECT_NEAR(quatLog(Quat::Identity()).norm(), 0.0, 0.0);
  // 180 deg: w = 0, the angle is pi.
  EXPECT_NEAR(quatLog(rotX(kPi)).norm(), kPi, 1e-12);
}

TEST(Rotation, MedianVector) {
  std::vector<Vec3> v{Vec3(1, 5, 0), Vec3(2, 4, 0), Vec3(100, 3, 0)};
  EXPECT_EQ(medianVector(v), Vec3(2, 4, 0));
  v.push_back(Vec3(3, 2, 0));
  EXPECT_EQ(medianVector(v), Vec3(2.5, 3.5, 0));
}

TEST(Rotation, AngleBetweenDirections) {
  EXPECT_NEAR(angleBetween_deg(Vec3::UnitX(), Vec3::UnitY()), 90.0, 1e-12);
  EXPECT_NEAR(angleBetween_deg(Vec3(2, 0, 0), Vec3(-1, 0, 0)), 180.0, 1e-12);
  // acos would lose this angle entirely; atan2 keeps it.
  EXPECT_NEAR(angleBetween_deg(Vec3::UnitZ(), Vec3(1e-9, 0, 1)), 1e-9 * kDegPerRad, 1e-15);
  EXPECT_EQ(angleBetween_deg(Vec3::Zero(), Vec3::UnitX()), 0.0);
  EXPECT_EQ(angleBetween_deg(Vec3::UnitX(), Vec3::Zero()), 0.0);
  // Only an exactly zero vector has no direction: a tiny one keeps its angle.
  EXPECT_NEAR(angleBetween_deg(Vec3(1e-13, 0, 0), Vec3::UnitY()), 90.0, 1e-12);
  EXPECT_NEAR(angleBetween_deg(Vec3(0, 0, -1e-200), Vec3::UnitZ()), 180.0, 1e-12);
  EXPECT_TRUE(std::isnan(angleBetween_deg(Vec3(NAN, 0, 0), Vec3::UnitX())));
}

TEST(Rotation, UpInSensor) {
  // Identity: earth and sensor frames agree, up is +Z_S.
  EXPECT_NEAR((upInSensor(Quat::Identity()) - Vec3::UnitZ()).norm(), 0.0, 1e-15);
  // Rolled by +90 deg about X_E: q_ES maps Y_S onto Z_E, so up is +Y_S.
  EXPECT_NEAR((upInSensor(rotX(kPi / 2)) - Vec3::UnitY()).norm(), 0.0, 1e-15);
  // Pitched by +90 deg about Y_E: X_S is mapped onto -Z_E, so up is -X_S.
  EXPECT_NEAR((upInSensor(rotY(kPi / 2)) + Vec3::UnitX()).norm(), 0.0, 1e-15);
  // Heading does not change where up is.
  EXPECT_NEAR((upInSensor(rotZ(1.1) * rotY(0.4)) - upInSensor(rotY(0.4))).norm(), 0.0, 1e-15);
  // What a resting accelerometer reads (+g along up) gives back the same up direction.
  const Quat q = fromEulerZyxDeg({25.0, -40.0, 130.0});
  EXPECT_NEAR(
      (orientationFromGravity(upInSensor(q) * kGravity_m_s2) * upInSensor(q) - Vec3::UnitZ())
          .norm(),
      0.0, 1e-12);
}
