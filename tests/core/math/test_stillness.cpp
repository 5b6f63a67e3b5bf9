#include <gtest/gtest.h>

#include <cmath>
#include <deque>
#include <limits>
#include <random>
#include <vector>

#include "core/math/stillness.hpp"

using namespace gimballab::core::math;

namespace {

/// A resting sensor with Z up: gravity plus white noise of `acc_sigma` per axis, gyro bias plus
/// noise of `gyr_sigma` per axis.
struct Samples {
  std::vector<Vec3> acc, gyr;
};
Samples rest(std::size_t n, double acc_sigma, double gyr_sigma, unsigned seed,
             const Vec3& bias = Vec3::Zero()) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> a(0.0, acc_sigma), g(0.0, gyr_sigma);
  Samples s;
  for (std::size_t i = 0; i < n; ++i) {
    s.acc.push_back(Vec3(a(rng), a(rng), kGravity_m_s2 + a(rng)));
    s.gyr.push_back(bias + Vec3(g(rng), g(rng), g(rng)));
  }
  return s;
}

}  // namespace

TEST(Stillness, KnownAnswerOfOneWindow) {
  // acc alternates +-0.1 m/s^2 on x about (0, 0, 9.81): per-axis variance 0.01 on x only.
  // Gyro norms 0.3 and 0.4 (3-4-5 vectors scaled) average to 0.35.
  const std::vector<Vec3> acc{{0.1, 0, 9.81}, {-0.1, 0, 9.81}, {0.1, 0, 9.81}, {-0.1, 0, 9.81}};
  const std::vector<Vec3> gyr{{0.3, 0, 0}, {0, 0.24, 0.32}, {0, 0, -0.3}, {0.4, 0, 0}};
  const WindowStillness w = windowStillness(acc, gyr);
  EXPECT_NEAR(w.acc_std, 0.1, 1e-15);
  EXPECT_NEAR(w.gyr_norm_mean, 0.35, 1e-15);
  EXPECT_NEAR((w.acc_mean - Vec3(0, 0, 9.81)).norm(), 0.0, 1e-15);
  EXPECT_TRUE((StillnessLimits{0.36, 0.11}).still(w));
  EXPECT_FALSE((StillnessLimits{0.34, 0.11}).still(w));
  EXPECT_FALSE((StillnessLimits{0.36, 0.09}).still(w));
}

TEST(Stillness, LimitsAreStrict) {
  const WindowStillness w{0.5, 0.25, Vec3::Zero()};
  EXPECT_TRUE((StillnessLimits{0.5000001, 0.2500001}).still(w));
  EXPECT_FALSE((StillnessLimits{0.5, 0.3}).still(w));
  EXPECT_FALSE((StillnessLimits{0.6, 0.25}).still(w));
}

TEST(Stillness, EmptyAndZeroWindows) {
  const std::vector<Vec3> none;
  const WindowStillness e = windowStillness(none, none);
  EXPECT_EQ(e.acc_std, 0.0);
  EXPECT_EQ(e.gyr_norm_mean, 0.0);
  // All-zero samples (a sensor that is not enabled) measure as perfectly still: the limits
  // alone cannot tell them from rest, so a caller that must refuses a zero mean acc itself.
  const std::vector<Vec3> zeros(10, Vec3::Zero());
  const WindowStillness z = windowStillness(zeros, zeros);
  EXPECT_EQ(z.acc_std, 0.0);
  EXPECT_EQ(z.gyr_norm_mean, 0.0);
  EXPECT_EQ(z.acc_mean, Vec3::Zero());
  EXPECT_TRUE((StillnessLimits{0.05, 0.15}).still(z));
  const auto sz = slidingStillness(zeros, gyroNorms(zeros), 2, 2);
  ASSERT_EQ(sz.size(), 10u);
  for (const auto& w : sz) {
    EXPECT_EQ(w.acc_std, 0.0);
    EXPECT_EQ(w.gyr_norm_mean, 0.0);
  }
  EXPECT_TRUE(slidingStillness({}, {}, 3, 3).empty());
}

TEST(Stillness, StillWindowWithNoiseBelowTheLimitsTurningOneAbove) {
  // BMI160-like rest noise at 204.8 Hz: 0.02 m/s^2 and 0.1 deg/s (0.0017 rad/s) per axis, a
  // gyro bias of 0.6 deg/s; limits of the session engine (0.05 rad/s, 0.15 m/s^2).
  const StillnessLimits limits{0.05, 0.15};
  const Samples s = rest(102, 0.02, 0.0017, 1, Vec3(0.0105, 0, 0));
  const WindowStillness still = windowStillness(s.acc, s.gyr);
  EXPECT_NEAR(still.acc_std, 0.02 * std::sqrt(3.0), 0.01);
  EXPECT_NEAR(still.gyr_norm_mean, 0.0105, 0.003);
  EXPECT_TRUE(limits.still(still));
  // Turning at 9 deg/s about Z (an 18 deg step in 2 s): the gyro norm is far above the limit,
  // while the acc (gravity along the turn axis) stays quiet.
  Samples turn = s;
  for (auto& g : turn.gyr) g += Vec3(0, 0, 9.0 * kRadPerDeg);
  const WindowStillness moving = windowStillness(turn.acc, turn.gyr);
  EXPECT_NEAR(moving.gyr_norm_mean, 9.0 * kRadPerDeg, 0.02);
  EXPECT_LT(moving.acc_std, limits.max_acc_std);
  EXPECT_FALSE(limits.still(moving));
  // A shaken sensor: acc STD of 0.3 m/s^2 per axis with a quiet gyro.
  const Samples shaken = rest(102, 0.3, 0.0017, 2);
  const WindowStillness shake = windowStillness(shaken.acc, shaken.gyr);
  EXPECT_GT(shake.acc_std, limits.max_acc_std);
  EXPECT_LT(shake.gyr_norm_mean, limits.max_gyr_norm_mean);
  EXPECT_FALSE(limits.still(shake));
}

TEST(Stillness, WorksOnDequesAsAStreamingWindow) {
  const Samples s = rest(40, 0.05, 0.01, 3);
  const std::deque<Vec3> acc(s.acc.begin(), s.acc.end()), gyr(s.gyr.begin(), s.gyr.end());
  const WindowStillness d = windowStillness(acc, gyr), v = windowStillness(s.acc, s.gyr);
  EXPECT_EQ(d.acc_std, v.acc_std);
  EXPECT_EQ(d.gyr_norm_mean, v.gyr_norm_mean);
  EXPECT_EQ(d.acc_mean, v.acc_mean);
}

TEST(Stillness, SlidingMatchesEachWindowAndFindsTheTurn) {
  // 2 s rest, 1 s turning at 30 deg/s about X (gravity swings through the y-z plane), 2 s rest.
  const double fs = 100.0;
  Samples s = rest(500, 0.02, 0.002, 4, Vec3(0.003, -0.002, 0.001));
  for (std::size_t i = 200; i < 300; ++i) {
    const double angle = 30.0 * kRadPerDeg * static_cast<double>(i - 200) / fs;
    s.gyr[i] += Vec3(30.0 * kRadPerDeg, 0, 0);
    s.acc[i] = rotX(-angle) * s.acc[i];
  }
  for (std::size_t i = 300; i < 500; ++i) s.acc[i] = rotX(-30.0 * kRadPerDeg) * s.acc[i];
  const std::size_t before = 24, after = 25;  // a 0.5 s window around each sample
  const auto ws = slidingStillness(s.acc, gyroNorms(s.gyr), before, after);
  ASSERT_EQ(ws.size(), 500u);
  for (std::size_t i = 0; i < 500; ++i) {
    const std::size_t b = i >= before ? i - before : 0,
                      e = std::min<std::size_t>(500, i + after + 1);
    const std::vector<Vec3> wa(s.acc.begin() + static_cast<std::ptrdiff_t>(b),
                               s.acc.begin() + static_cast<std::ptrdiff_t>(e));
    const std::vector<Vec3> wg(s.gyr.begin() + static_cast<std::ptrdiff_t>(b),
                               s.gyr.begin() + static_cast<std::ptrdiff_t>(e));
    const WindowStillness one = windowStillness(wa, wg);
    EXPECT_NEAR(ws[i].acc_std, one.acc_std, 1e-9) << "sample " << i;
    EXPECT_NEAR(ws[i].gyr_norm_mean, one.gyr_norm_mean, 1e-12) << "sample " << i;
    EXPECT_NEAR((ws[i].acc_mean - one.acc_mean).norm(), 0.0, 1e-12) << "sample " << i;
  }
  // With the evaluation's rest limits (0.035 rad/s, 0.1 m/s^2): windows wholly in a rest are
  // still, windows wholly in the turn are not, and the flag changes once at each transition.
  const StillnessLimits limits{0.035, 0.1};
  for (std::size_t i = 0; i + after < 200; ++i) EXPECT_TRUE(limits.still(ws[i])) << "sample " << i;
  for (std::size_t i = 300 + before; i < 500; ++i)
    EXPECT_TRUE(limits.still(ws[i])) << "sample " << i;
  for (std::size_t i = 200 + before; i + after < 300; ++i)
    EXPECT_FALSE(limits.still(ws[i])) << "sample " << i;
  int changes = 0;
  for (std::size_t i = 1; i < 500; ++i)
    changes += limits.still(ws[i]) != limits.still(ws[i - 1]) ? 1 : 0;
  EXPECT_EQ(changes, 2);
}

TEST(Stillness, NonFiniteSampleMakesItsWindowsNeverStill) {
  Samples s = rest(60, 0.01, 0.001, 5);
  s.gyr[30](1) = std::numeric_limits<double>::quiet_NaN();
  s.acc[10](2) = std::numeric_limits<double>::infinity();
  const auto ws = slidingStillness(s.acc, gyroNorms(s.gyr), 3, 3);
  const StillnessLimits limits{0.05, 0.15};
  for (std::size_t i = 0; i < ws.size(); ++i) {
    const bool bad = (i >= 7 && i <= 13) || (i >= 27 && i <= 33);
    EXPECT_EQ(limits.still(ws[i]), !bad) << "sample " << i;
    if (bad) {
      EXPECT_TRUE(std::isinf(ws[i].gyr_norm_mean) && std::isinf(ws[i].acc_std));
    }
  }
  // The samples after a bad one are measured as if it had never been there.
  const Samples clean = rest(60, 0.01, 0.001, 5);
  const auto wc = slidingStillness(clean.acc, gyroNorms(clean.gyr), 3, 3);
  // The prefix sums of a^2 (about 96 per sample) differ by the left-out sample, so the two
  // variances differ by rounding of order 1e-13 and the deviations (0.015) by some 1e-12.
  EXPECT_NEAR(ws[50].acc_std, wc[50].acc_std, 1e-10);
  EXPECT_NEAR(ws[50].gyr_norm_mean, wc[50].gyr_norm_mean, 1e-15);
}

TEST(Stillness, GyroNormsRemoveTheBias) {
  const std::vector<Vec3> g{{1, 2, 2}, {0, 0, 0}};
  const std::vector<double> raw = gyroNorms(g), off = gyroNorms(g, Vec3(1, 2, 2));
  EXPECT_DOUBLE_EQ(raw[0], 3.0);
  EXPECT_DOUBLE_EQ(raw[1], 0.0);
  EXPECT_DOUBLE_EQ(off[0], 0.0);
  EXPECT_DOUBLE_EQ(off[1], 3.0);
}
