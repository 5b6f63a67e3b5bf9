#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "core/filters/gyro_integrator.hpp"
#include "core/filters/madgwick.hpp"
#include "core/filters/mahony.hpp"
#include "core/filters/vqf.hpp"
#include "sim_imu.hpp"

using namespace gimballab::core::filters;
using gimballab::test::inclinationDiffDeg;
using gimballab::test::simulate;
using gimballab::core::math::kDegPerRad;
using gimballab::core::math::kRadPerDeg;
namespace math = gimballab::core::math;

namespace {

Vec3 wobble(double t) { return Vec3(0.9 * std::sin(0.8 * t), 0.7 * std::cos(0.5 * t), 0.4 * std::sin(0.3 * t + 1.0)); }

bool isUnitFinite(const Quat& q) {
  return std::isfinite(q.w()) && std::isfinite(q.x()) && std::isfinite(q.y()) && std::isfinite(q.z()) &&
         std::abs(q.coeffs().norm() - 1.0) < 1e-9;
}

template <class F>
std::vector<Quat> stream(F f, const gimballab::test::SimImu& s) {
  std::vector<Quat> out;
  for (std::size_t i = 0; i < s.gyr.size(); ++i) {
    f.update(s.gyr[i], s.acc[i], s.dt);
    out.push_back(f.q_ES());
  }
  return out;
}

void expectIdentical(const std::vector<Quat>& a, const std::vector<Quat>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].w(), b[i].w()) << "sample " << i;
    ASSERT_EQ(a[i].x(), b[i].x()) << "sample " << i;
    ASSERT_EQ(a[i].y(), b[i].y()) << "sample " << i;
    ASSERT_EQ(a[i].z(), b[i].z()) << "sample " << i;
  }
}

}  // namespace

// ---- gyro integration ---------------------------------------------------------------------

TEST(GyroIntegrator, ConstantRateIsExact) {
  // 1 rad/s about a fixed axis for 10 s at 100 Hz: exactly a 10 rad turn.
  const Vec3 axis = Vec3(1, 2, -0.5).normalized();
  GyroIntegrator g({}, Quat::Identity());
  for (int i = 0; i < 1000; ++i) g.update(axis * 1.0, Vec3(0, 0, 9.81), 0.01);
  const Quat expected(Eigen::AngleAxisd(10.0, axis));
  EXPECT_LT(math::geodesicAngle(g.q_ES(), expected), 1e-11);
}

TEST(GyroIntegrator, FollowsSimulatedMotion) {
  const auto s = simulate(4000, 0.005, math::rotX(0.3), wobble);
  const auto q = gyroIntegratorBatch({}, {s.gyr, s.acc, s.dt}, math::rotX(0.3));
  EXPECT_LT(math::geodesicAngle(q.back(), s.q_true.back()), 1e-10);
}

TEST(GyroIntegrator, SinCosPolynomialMatchesLibrary) {
  for (double x : {0.0, 1e-9, 1e-4, 0.01, 0.05, 0.0999, -0.07, 0.1, 0.5, 2.0}) {
    double s = 0, c = 0;
    detail::sinCos(x, s, c);
    EXPECT_NEAR(s, std::sin(x), 2e-16) << x;
    EXPECT_NEAR(c, std::cos(x), 2e-16) << x;
  }
}

// ---- convergence to the true inclination ----------------------------------------------------

TEST(Filters, ConvergeFromWrongInitialInclination) {
  // Sensor at rest, tilted 30 deg about X and 20 deg about Y; filters start at identity.
  const Quat q_true = math::rotY(20 * kRadPerDeg) * math::rotX(30 * kRadPerDeg);
  const auto s = simulate(12000, 0.005, q_true, [](double) { return Vec3::Zero(); });
  const BatchInput in{s.gyr, s.acc, s.dt};
  const auto qm = madgwickBatch({}, in, Quat::Identity());
  const auto qh = mahonyBatch({}, in, Quat::Identity());
  const auto qv = vqfBatch({}, in, Quat::Identity());
  EXPECT_GT(inclinationDiffDeg(qm[10], q_true), 20.0);  // not yet converged
  // Madgwick's normalised gradient step keeps chattering by about beta * dt around the
  // solution; Mahony's integral term decays slowly (sqrt(Ki) = 0.14 rad/s).
  EXPECT_LT(inclinationDiffDeg(qm.back(), q_true), 0.2);
  EXPECT_LT(inclinationDiffDeg(qh.back(), q_true), 0.1);
  // VQF's first acc sample already initialises the inclination.
  EXPECT_LT(inclinationDiffDeg(qv[0], q_true), 1e-6);
  EXPECT_LT(inclinationDiffDeg(qv.back(), q_true), 1e-5);
}

TEST(Filters, TrackMotionWithNoise) {
  const auto s = simulate(24000, 0.005, math::rotX(0.2), wobble, Vec3::Zero(), 0.003, 0.05);
  const BatchInput in{s.gyr, s.acc, s.dt};
  const Quat q0 = initialOrientation(s.acc, InitMode::First);
  for (const auto& [name, q] : {std::pair{"madgwick", madgwickBatch({}, in, q0)},
                                std::pair{"mahony", mahonyBatch({}, in, q0)}, std::pair{"vqf", vqfBatch({}, in, q0)}}) {
    double se = 0;
    for (std::size_t i = 0; i < q.size(); ++i) se += std::pow(inclinationDiffDeg(q[i], s.q_true[i]), 2);
    const double rmse = std::sqrt(se / static_cast<double>(q.size()));
    EXPECT_LT(rmse, 1.0) << name;
  }
}

// ---- bias estimation -------------------------------------------------------------------------

TEST(Vqf, RestBiasEstimationRecoversKnownBias) {
  const Vec3 bias = Vec3(0.4, -0.3, 0.25) * kRadPerDeg;
  const auto s = simulate(20000, 0.005, math::rotX(0.4), [](double) { return Vec3::Zero(); }, bias, 0.002, 0.02);
  Vqf f({}, s.dt, initialOrientation(s.acc, InitMode::First));
  for (std::size_t i = 0; i < s.gyr.size(); ++i) f.update(s.gyr[i], s.acc[i], s.dt);
  const FilterDiagnostics d = f.diagnostics();
  EXPECT_TRUE(d.has_rest);
  EXPECT_TRUE(d.rest_detected);
  EXPECT_LT((d.bias_rad_s - bias).norm() * kDegPerRad, 0.01);
  EXPECT_GT(d.bias_sigma_rad_s, 0.0);
  EXPECT_LT(d.bias_sigma_rad_s * kDegPerRad, 0.05);
}

TEST(Vqf, MotionBiasEstimationReducesHorizontalBias) {
  // Continuous motion (no rest): the motion update must pull the bias estimate towards truth.
  const Vec3 bias = Vec3(0.5, -0.4, 0.3) * kRadPerDeg;
  const auto s = simulate(60000, 0.005, Quat::Identity(), wobble, bias);
  Vqf f({}, s.dt, Quat::Identity());
  for (std::size_t i = 0; i < s.gyr.size(); ++i) f.update(s.gyr[i], s.acc[i], s.dt);
  EXPECT_FALSE(f.diagnostics().rest_detected);
  EXPECT_LT((f.diagnostics().bias_rad_s - bias).norm(), 0.3 * bias.norm());
}

TEST(Vqf, RestDetectionNeedsMinimumTime) {
  VqfParams p;
  const double dt = 0.01;
  Vqf f(p, dt, Quat::Identity());
  // 1.0 s of rest (< rest_min_t 1.5 s): not yet; after 2.5 s: rest.
  for (int i = 0; i < 100; ++i) f.update(Vec3::Zero(), Vec3(0, 0, 9.81), dt);
  EXPECT_FALSE(f.diagnostics().rest_detected);
  for (int i = 0; i < 150; ++i) f.update(Vec3::Zero(), Vec3(0, 0, 9.81), dt);
  EXPECT_TRUE(f.diagnostics().rest_detected);
  // A jolt in the accelerometer ends rest at once.
  f.update(Vec3::Zero(), Vec3(3, 0, 9.81), dt);
  EXPECT_FALSE(f.diagnostics().rest_detected);
}

TEST(Mahony, IntegralEstimatesHorizontalBias) {
  const Vec3 bias = Vec3(0.3, -0.2, 0.0) * kRadPerDeg;
  const auto s = simulate(60000, 0.005, Quat::Identity(), [](double) { return Vec3::Zero(); }, bias);
  Mahony f({0.28, 0.02}, Quat::Identity());
  for (std::size_t i = 0; i < s.gyr.size(); ++i) f.update(s.gyr[i], s.acc[i], s.dt);
  const Vec3 b = f.diagnostics().bias_rad_s;
  EXPECT_NEAR(b.x(), bias.x(), 1e-4);
  EXPECT_NEAR(b.y(), bias.y(), 1e-4);
}

TEST(Mahony, IntegralResetWhenKiZero) {
  Mahony f({0.28, 0.0}, math::rotX(0.5));
  for (int i = 0; i < 100; ++i) f.update(Vec3(0.01, 0, 0), Vec3(0, 0, 9.81), 0.01);
  EXPECT_EQ(f.state().integral_rad_s, Vec3::Zero());
  MahonyState st = f.state();
  st.integral_rad_s = Vec3(1, 2, 3);
  f.setState(st);
  f.update(Vec3::Zero(), Vec3(0, 0, 9.81), 0.01);
  EXPECT_EQ(f.state().integral_rad_s, Vec3::Zero());
}

// ---- batch == streaming, state round trip ----------------------------------------------------

TEST(Filters, BatchEqualsStreamingExactly) {
  const auto s = simulate(6000, 0.005, math::rotY(0.3), wobble, Vec3(0.01, 0.0, -0.01), 0.003, 0.1);
  const BatchInput in{s.gyr, s.acc, s.dt};
  const Quat q0 = initialOrientation(s.acc, InitMode::Median100);
  expectIdentical(gyroIntegratorBatch({}, in, q0), stream(GyroIntegrator({}, q0), s));
  expectIdentical(madgwickBatch({0.05}, in, q0), stream(Madgwick({0.05}, q0), s));
  expectIdentical(mahonyBatch({0.5, 0.01}, in, q0), stream(Mahony({0.5, 0.01}, q0), s));
  expectIdentical(vqfBatch({}, in, q0), stream(Vqf({}, s.dt, q0), s));
}

TEST(Filters, StateSplitAndResumeIsIdentical) {
  const auto s = simulate(4000, 0.005, math::rotY(0.3), wobble, Vec3(0.01, 0.0, -0.01), 0.003, 0.1);
  const std::size_t half = 2500;
  auto check = [&](auto f) {
    auto g = f;
    for (std::size_t i = 0; i < half; ++i) f.update(s.gyr[i], s.acc[i], s.dt);
    for (std::size_t i = 0; i < half; ++i) g.update(s.gyr[i], s.acc[i], s.dt);
    auto h = g;  // fresh copy, state set from f
    h.setState(f.state());
    for (std::size_t i = half; i < s.gyr.size(); ++i) {
      f.update(s.gyr[i], s.acc[i], s.dt);
      h.update(s.gyr[i], s.acc[i], s.dt);
    }
    EXPECT_EQ(f.q_ES().coeffs(), h.q_ES().coeffs());
  };
  check(GyroIntegrator({}, Quat::Identity()));
  check(Madgwick({}, Quat::Identity()));
  check(Mahony({}, Quat::Identity()));
  check(Vqf({}, s.dt, Quat::Identity()));
}

TEST(Filters, BatchCancelReturnsEmpty) {
  const auto s = simulate(20000, 0.005, Quat::Identity(), wobble);
  std::size_t calls = 0;
  const auto q = madgwickBatch({}, {s.gyr, s.acc, s.dt}, Quat::Identity(),
                               [&](std::size_t done, std::size_t total) {
                                 ++calls;
                                 EXPECT_EQ(total, 20000u);
                                 return done < 8192;
                               });
  EXPECT_TRUE(q.empty());
  EXPECT_EQ(calls, 2u);
}

// ---- degenerate input --------------------------------------------------------------------------

namespace {
template <class F>
void degenerate(F f, const char* name) {
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  const Vec3 up(0, 0, 9.81);
  for (int i = 0; i < 50; ++i) f.update(Vec3(0.1, 0, 0), up, 0.01);
  const Quat before = f.q_ES();
  f.update(Vec3(0.1, 0, 0), Vec3::Zero(), 0.01);  // acc = 0
  EXPECT_TRUE(isUnitFinite(f.q_ES())) << name << " acc=0";
  f.update(Vec3(0.1, 0, 0), Vec3(nan, 0, 9.81), 0.01);  // NaN acc
  EXPECT_TRUE(isUnitFinite(f.q_ES())) << name << " acc NaN";
  f.update(Vec3(nan, 0, 0), up, 0.01);  // NaN gyr
  EXPECT_TRUE(isUnitFinite(f.q_ES())) << name << " gyr NaN";
  f.update(Vec3(inf, 0, 0), Vec3(0, inf, 0), 0.01);  // Inf both
  EXPECT_TRUE(isUnitFinite(f.q_ES())) << name << " Inf";
  f.update(Vec3::Zero(), up, nan);  // NaN dt
  EXPECT_TRUE(isUnitFinite(f.q_ES())) << name << " dt NaN";
  // acc exactly opposite to the estimated up direction, repeatedly.
  for (int i = 0; i < 200; ++i) {
    const Vec3 down = -(f.q_ES().conjugate() * Vec3::UnitZ()) * 9.81;
    f.update(Vec3::Zero(), down, 0.01);
    ASSERT_TRUE(isUnitFinite(f.q_ES())) << name << " acc opposite, step " << i;
  }
  EXPECT_GT(f.diagnostics().n_invalid_samples, 0u) << name;
  EXPECT_TRUE(std::isfinite(f.diagnostics().acc_error_rad)) << name;
  (void)before;
}
}  // namespace

TEST(Filters, DegenerateInputNeverNaN) {
  degenerate(GyroIntegrator({}, Quat::Identity()), "gyro");
  degenerate(Madgwick({}, Quat::Identity()), "madgwick");
  degenerate(Mahony({}, Quat::Identity()), "mahony");
  degenerate(Vqf({}, 0.01, Quat::Identity()), "vqf");
}

TEST(Filters, ZeroAccSkipsCorrectionOnly) {
  // acc = 0 must behave like pure gyro integration for that sample.
  Madgwick m({}, Quat::Identity());
  GyroIntegrator g({}, Quat::Identity());
  m.update(Vec3(0.2, 0, 0), Vec3::Zero(), 0.01);
  g.update(Vec3(0.2, 0, 0), Vec3::Zero(), 0.01);
  EXPECT_LT(math::geodesicAngle(m.q_ES(), g.q_ES()), 1e-6);  // first-order vs exact step
  EXPECT_EQ(m.diagnostics().n_invalid_samples, 1u);
}

TEST(Vqf, OppositeAccFlipsInclination) {
  // The estimate says upright, the (filtered) acc says upside down: VQF turns 180 deg.
  Vqf f({}, 0.01, Quat::Identity());
  f.update(Vec3::Zero(), Vec3(0, 0, -9.81), 0.01);
  EXPECT_NEAR(inclinationDiffDeg(f.q_ES(), math::rotX(math::kPi)), 0.0, 1e-6);
  EXPECT_TRUE(isUnitFinite(f.q_ES()));
}

// ---- init modes and params ---------------------------------------------------------------------

TEST(InitMode, Median100IgnoresOutliersFirstUsesFirstSample) {
  std::vector<Vec3> acc(150, Vec3(0, 9.81, 0));  // Y up
  acc[0] = Vec3(0, 0, 9.81);                      // an outlier at the start
  acc[3] = Vec3(std::numeric_limits<double>::quiet_NaN(), 0, 0);
  const Quat qm = initialOrientation(acc, InitMode::Median100);
  const Quat qf = initialOrientation(acc, InitMode::First);
  EXPECT_LT((qm * Vec3(0, 1, 0) - Vec3::UnitZ()).norm(), 1e-12);
  EXPECT_LT((qf * Vec3(0, 0, 1) - Vec3::UnitZ()).norm(), 1e-12);
  EXPECT_EQ(initialOrientation({}, InitMode::Median100).coeffs(), Quat::Identity().coeffs());
  std::vector<Vec3> zeros(5, Vec3::Zero());
  EXPECT_EQ(initialOrientation(zeros, InitMode::First).coeffs(), Quat::Identity().coeffs());
}

TEST(Params, ValidateListsProblems) {
  EXPECT_TRUE(MadgwickParams{}.validate().empty());
  EXPECT_TRUE(MahonyParams{}.validate().empty());
  EXPECT_TRUE(VqfParams{}.validate().empty());
  EXPECT_EQ(MadgwickParams{-1.0}.validate().size(), 1u);
  EXPECT_EQ((MahonyParams{-1.0, std::numeric_limits<double>::quiet_NaN()}.validate().size()), 2u);
  VqfParams v;
  v.tau_acc_s = 0.0;
  v.rest_th_acc_m_s2 = -1;
  const auto p = v.validate();
  ASSERT_EQ(p.size(), 2u);
  EXPECT_NE(p[0].find("tau_acc"), std::string::npos);
  EXPECT_NE(p[1].find("rest_th_acc"), std::string::npos);
}

TEST(Params, DefaultsArePublishedValues) {
  EXPECT_EQ(MadgwickParams{}.beta, 0.18);
  EXPECT_EQ(MahonyParams{}.kp, 0.28);
  EXPECT_EQ(MahonyParams{}.ki, 0.02);
  const VqfParams v;
  EXPECT_EQ(v.tau_acc_s, 3.0);
  EXPECT_EQ(v.bias_sigma_init_deg_s, 0.5);
  EXPECT_EQ(v.bias_forgetting_time_s, 100.0);
  EXPECT_EQ(v.bias_clip_deg_s, 2.0);
  EXPECT_EQ(v.bias_sigma_motion_deg_s, 0.1);
  EXPECT_EQ(v.bias_vertical_forgetting_factor, 0.0001);
  EXPECT_EQ(v.bias_sigma_rest_deg_s, 0.03);
  EXPECT_EQ(v.rest_min_t_s, 1.5);
  EXPECT_EQ(v.rest_filter_tau_s, 0.5);
  EXPECT_EQ(v.rest_th_gyr_deg_s, 2.0);
  EXPECT_EQ(v.rest_th_acc_m_s2, 0.5);
}

TEST(Vqf, ButterworthHasUnitDcGainAndSteadyStart) {
  const auto c = VqfCoefficients::compute({}, 0.01);
  const double dc = (c.acc_lp_b[0] + c.acc_lp_b[1] + c.acc_lp_b[2]) / (1.0 + c.acc_lp_a[0] + c.acc_lp_a[1]);
  EXPECT_NEAR(dc, 1.0, 1e-9);
  // Steady gravity: the filtered direction stays exactly vertical, no correction at all.
  Vqf f({}, 0.01, Quat::Identity());
  for (int i = 0; i < 1000; ++i) f.update(Vec3::Zero(), Vec3(0, 0, 9.81), 0.01);
  EXPECT_LT(math::geodesicAngle(f.q_ES(), Quat::Identity()), 1e-12);
  EXPECT_NEAR(f.lastAccCorrectionRate_rad_s(), 0.0, 1e-6);
}

TEST(VqfOffline, RecoversBiasBetterThanNothing) {
  // Rest - motion - rest with a constant bias: offline fuses both rest phases.
  const Vec3 bias = Vec3(0.5, -0.5, 0.4) * kRadPerDeg;
  auto rate = [](double t) { return (t > 10.0 && t < 50.0) ? wobble(t) : Vec3::Zero(); };
  const auto s = simulate(12000, 0.005, Quat::Identity(), rate, bias, 0.002, 0.02);
  const BatchInput in{s.gyr, s.acc, s.dt};
  const auto qo = vqfOfflineBatch({}, in, Quat::Identity());
  const auto qg = gyroIntegratorBatch({}, in, Quat::Identity());
  ASSERT_EQ(qo.size(), s.gyr.size());
  double eo = 0, eg = 0;
  for (std::size_t i = 0; i < qo.size(); ++i) {
    ASSERT_TRUE(isUnitFinite(qo[i]));
    eo = std::max(eo, inclinationDiffDeg(qo[i], s.q_true[i]));
    eg = std::max(eg, inclinationDiffDeg(qg[i], s.q_true[i]));
  }
  EXPECT_LT(eo, 0.5);
  EXPECT_GT(eg, 5.0);
}
