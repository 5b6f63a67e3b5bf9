#include <gtest/gtest.h>

#include "core/gimbal/imu_simulator.hpp"

using namespace gimballab::core;
using namespace gimballab::core::gimbal;
using math::Vec3;

namespace {
Eigen::Vector3d meanAcc(const Recording& r, std::size_t b, std::size_t e) {
  Eigen::Vector3d s = Eigen::Vector3d::Zero();
  for (std::size_t k = b; k < e; ++k) s += r.acc_m_s2[k];
  return s / static_cast<double>(e - b);
}
}  // namespace

TEST(ImuSimulator, IdealGyroIntegrationReproducesTruth) {
  MotionTimeline tl({0, 0, 0});
  tl.hold(1.0);
  tl.rotate(Joint::Inner, 360.0, 4.0);
  tl.move({40, 90, 72}, 3.0);
  tl.rotate(Joint::Bearing, -234.0, 2.5);
  tl.hold(2.0);
  SimulationParams p;
  p.gimbal = GimbalErrors::typical(3);  // construction errors must not break consistency
  const Recording r = simulateRecording(tl, p);
  ASSERT_GT(r.n(), 2000u);
  math::Quat q = r.true_q_ES[0];
  double maxErr = 0.0;
  for (std::size_t k = 1; k < r.n(); ++k) {
    q = (q * math::quatExp(r.gyr_rad_s[k] / p.rate_hz)).normalized();
    maxErr = std::max(maxErr, math::geodesicAngle(q, r.true_q_ES[k]));
  }
  EXPECT_LT(maxErr, 1e-6);
}

TEST(ImuSimulator, IdealImuReadsGravityOnExpectedAxis) {
  MotionTimeline tl({0, 90, 270});
  tl.hold(2.0);
  const Recording r = simulateRecording(tl, {});
  const Eigen::Vector3d a = meanAcc(r, 0, r.n());
  EXPECT_NEAR((a - Vec3(0, -math::kGravity_m_s2, 0)).norm(), 0.0, 1e-12);
  for (const auto& g : r.gyr_rad_s) EXPECT_NEAR(g.norm(), 0.0, 1e-12);
}

TEST(ImuSimulator, EachErrorParameterShowsUp) {
  MotionTimeline tl({0, 0, 0});
  tl.hold(5.0);
  SimulationParams p;
  // Acc bias and scale: at zero position the Z reading is K_zz * g + b_z.
  p.imu.K_a(2, 2) = 1.01;
  p.imu.b_a = Vec3(0.1, -0.2, 0.3);
  p.imu.b_g = Vec3(0.5, 0.0, -0.25);  // deg/s
  p.imu.K_ga(0, 2) = 1e-3;           // (deg/s)/(m/s^2): Z gravity leaks into X gyro
  const Recording r = simulateRecording(tl, p);
  const Eigen::Vector3d a = meanAcc(r, 0, r.n());
  EXPECT_NEAR(a.z(), 1.01 * math::kGravity_m_s2 + 0.3, 1e-9);
  EXPECT_NEAR(a.x(), 0.1, 1e-9);
  EXPECT_NEAR(r.gyr_rad_s[10].x() * math::kDegPerRad, 0.5 + 1e-3 * math::kGravity_m_s2, 1e-9);
  EXPECT_NEAR(r.gyr_rad_s[10].z() * math::kDegPerRad, -0.25, 1e-9);

  // Gyro scale: a full inner turn integrates to K_g,zz * -360 deg (no swing after the turn, so
  // the short recording ends at rest).
  MotionTimeline turn({0, 0, 0}, OscillationParams{0.0, 1.0, 1.0});
  turn.hold(0.5);
  turn.rotate(Joint::Inner, 360.0, 4.0);
  turn.hold(0.5);
  SimulationParams ps;
  ps.imu.K_g(2, 2) = 1.02;
  const Recording rt = simulateRecording(turn, ps);
  double sum = 0;
  for (const auto& g : rt.gyr_rad_s) sum += g.z();
  EXPECT_NEAR(sum / ps.rate_hz * math::kDegPerRad, -360.0 * 1.02, 1e-6);

  // Misalignment: part of the Z turn shows up on X.
  SimulationParams pm;
  pm.imu.R_g.row(0) = Vec3(1.0, 0.0, 0.01).normalized();
  const Recording rm = simulateRecording(turn, pm);
  double sx = 0;
  for (const auto& g : rm.gyr_rad_s) sx += g.x();
  EXPECT_NEAR(sx / pm.rate_hz * math::kDegPerRad, -360.0 * Vec3(1.0, 0.0, 0.01).normalized().z(), 1e-6);
}

TEST(ImuSimulator, NoiseQuantisationAndDeterminism) {
  MotionTimeline tl({0, 0, 0});
  tl.hold(20.0);
  SimulationParams p;
  p.imu.acc_noise_ug_rtHz = 180.0;
  p.imu.gyr_noise_dps_rtHz = 0.007;
  p.imu.quantise = true;
  const Recording a = simulateRecording(tl, p);
  const Recording b = simulateRecording(tl, p);
  ASSERT_EQ(a.n(), b.n());
  for (std::size_t k = 0; k < a.n(); ++k) ASSERT_EQ(a.acc_m_s2[k], b.acc_m_s2[k]);
  // Noise STD matches the density over the Nyquist band (within 5 %).
  double s = 0, s2 = 0;
  for (const auto& g : a.gyr_rad_s) {
    const double v = g.x() * math::kDegPerRad;
    s += v;
    s2 += v * v;
  }
  const double n = static_cast<double>(a.n());
  const double sd = std::sqrt(s2 / n - (s / n) * (s / n));
  EXPECT_NEAR(sd, 0.007 * std::sqrt(p.rate_hz / 2), 0.05 * 0.007 * std::sqrt(p.rate_hz / 2));
  // Every value sits on the 16-bit grid.
  const double lsb = 16.0 * math::kGravity_m_s2 / 32768.0;
  for (std::size_t k = 0; k < a.n(); k += 97) {
    const double q = a.acc_m_s2[k].z() / lsb;
    EXPECT_NEAR(q, std::round(q), 1e-9);
  }
  // Other seed, other noise.
  p.seed = 2;
  const Recording c = simulateRecording(tl, p);
  EXPECT_NE(a.acc_m_s2[5], c.acc_m_s2[5]);
}

TEST(ImuSimulator, Saturation) {
  MotionTimeline tl({0, 0, 0});
  tl.rotate(Joint::Inner, 3600.0, 1.0);  // far beyond 2000 deg/s at its peak
  SimulationParams p;
  p.imu.quantise = true;
  const Recording r = simulateRecording(tl, p);
  double peak = 0;
  for (const auto& g : r.gyr_rad_s) peak = std::max(peak, std::abs(g.z()) * math::kDegPerRad);
  EXPECT_NEAR(peak, 2000.0, 0.1);
}

TEST(ImuSimulator, TypicalErrorsAreInRangeAndValid) {
  for (uint64_t seed = 1; seed < 20; ++seed) {
    const ImuErrors e = ImuErrors::typical(seed);
    EXPECT_TRUE(e.validate().empty());
    for (int i = 0; i < 3; ++i) {
      EXPECT_LE(std::abs(e.K_a(i, i) - 1.0), 0.025 + 1e-12);
      EXPECT_GE(std::abs(e.K_a(i, i) - 1.0), 0.003 - 1e-12);
      EXPECT_LE(std::abs(e.b_a(i)), 0.6);
      EXPECT_LE(std::abs(e.b_g(i)), 0.6);
    }
    auto back = ImuErrors::fromJson(e.toJson(), "t");
    ASSERT_TRUE(back.has_value()) << back.error().message;
    EXPECT_EQ(back->toJson(), e.toJson());
  }
  EXPECT_FALSE(ImuErrors::fromJson({{"K_a", {{1, 0}, {0, 1}}}}, "x.json").has_value());
}
