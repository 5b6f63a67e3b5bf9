// The filters against the original implementations on the five BROAD trials shipped in
// tests/data/broad (BROAD: Laidig, Caruso, Cereatti, Seel, Data 6(7):72, 2021, CC BY 4.0).
// Expected values: 6D inclination RMSE (deg) over movement samples of the original C/C++
// implementations as BROAD runs them (example_code/madgwick_mahony_c_code, float arithmetic,
// exact inverse square root), started from BROAD's initialisation (quatFromAccMag of the
// first accelerometer and magnetometer sample, output rotated to ENU). Madgwick and Mahony:
// those originals compiled and run on these files with that initialisation, 6 decimals; gyro
// integration and VQF: the published per-trial values of the original code, fewer decimals.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>

#include "core/filters/broad_metric.hpp"
#include "core/filters/filter_registry.hpp"
#include "core/filters/vqf.hpp"
#include "core/io/broad_reader.hpp"
#include "test_paths.hpp"

using namespace gimballab::core;
using namespace gimballab::core::filters;

namespace {

struct Config {
  const char* label;
  const char* filter;
  std::map<std::string, double> params;
  double tol_deg;
};

// Madgwick and Mahony run in double precision; the float originals differ from them by less
// than 3e-5 deg on every trial, so 0.001 deg is a tight bound that still leaves room for the
// rounding of another compiler. Gyro integration and VQF: the reference's own rounding.
const std::vector<Config> kConfigs = {
    {"gyro", "gyro", {}, 0.006},
    {"madgwick 0.18", "madgwick", {{"beta", 0.18}}, 0.001},
    {"madgwick 0.03", "madgwick", {{"beta", 0.03}}, 0.001},
    {"mahony 0.28/0.02", "mahony", {{"kp", 0.28}, {"ki", 0.02}}, 0.001},
    {"mahony 0.18/0.002", "mahony", {{"kp", 0.18}, {"ki", 0.002}}, 0.001},
    {"vqf", "vqf", {}, 0.0015},
};

struct Trial {
  const char* file;
  double expected[6];
};

const std::vector<Trial> kTrials = {
    {"02_undisturbed_slow_rotation_B.hdf5", {20.88, 1.179668, 0.615287, 0.400748, 0.873485, 0.429}},
    {"16_undisturbed_fast_translation_B.hdf5", {28.00, 5.550039, 4.580953, 15.811461, 9.922445, 0.539}},
    {"25_disturbed_tapping_B.hdf5", {57.77, 4.169225, 2.010386, 1.263812, 1.346012, 0.382}},
    {"27_disturbed_phone_vibration_B.hdf5", {56.63, 2.078759, 4.019395, 1.088782, 1.932570, 0.370}},
    {"32_disturbed_attached_magnet_1cm.hdf5", {3.22, 4.953965, 1.132187, 3.774728, 0.922741, 0.560}},
};

}  // namespace

TEST(BroadTrials, MatchOriginalImplementations) {
  for (const Trial& t : kTrials) GIMBALLAB_SKIP_WITHOUT_TEST_DATA(std::string("broad/") + t.file);
  for (const Trial& t : kTrials) {
    const std::string path = gimballab::test::testData(std::string("broad/") + t.file);
    auto rec = io::readBroadHdf5(path);
    ASSERT_TRUE(rec) << rec.error().message;
    for (std::size_t c = 0; c < kConfigs.size(); ++c) {
      const Config& cfg = kConfigs[c];
      auto q = runFilter(cfg.filter, cfg.params, *rec, InitMode::BroadFirst);
      ASSERT_TRUE(q) << q.error().message;
      auto e = broadErrors(*q, *rec);
      ASSERT_TRUE(e) << e.error().message;
      EXPECT_NEAR(e->inclination_rmse_deg, t.expected[c], cfg.tol_deg) << t.file << " " << cfg.label;
    }
  }
}

TEST(BroadTrials, OfflineVqfScoresLikeOfflineVqfNotLikeOnline) {
  // Offline VQF (its authors' offlineVQF: fused forward / backward bias, zero-phase inclination)
  // scores like the other offline estimate, the smoother (on unseen BROAD trials the original
  // offline VQF scored 0.573 deg, the smoother 0.5725), and well below online VQF; the
  // earlier forward-backward bias variant scored like online VQF (0.778 deg there).
  const char* trials[] = {"02_undisturbed_slow_rotation_B.hdf5", "16_undisturbed_fast_translation_B.hdf5",
                          "25_disturbed_tapping_B.hdf5", "27_disturbed_phone_vibration_B.hdf5",
                          "32_disturbed_attached_magnet_1cm.hdf5"};
  double sum_off = 0.0, sum_on = 0.0, sum_sm = 0.0;
  for (const char* t : trials) {
    GIMBALLAB_SKIP_WITHOUT_TEST_DATA(std::string("broad/") + t);
    auto rec = io::readBroadHdf5(gimballab::test::testData(std::string("broad/") + t));
    ASSERT_TRUE(rec) << rec.error().message;
    auto on = runFilter("vqf", {}, *rec, InitMode::BroadFirst);
    auto off = runFilter("vqf_offline", {}, *rec, InitMode::BroadFirst);
    auto sm = runFilter("smoother", {}, *rec, InitMode::BroadFirst);
    ASSERT_TRUE(on && off && sm);
    const double e_on = broadErrors(*on, *rec)->inclination_rmse_deg;
    const double e_off = broadErrors(*off, *rec)->inclination_rmse_deg;
    const double e_sm = broadErrors(*sm, *rec)->inclination_rmse_deg;
    EXPECT_NEAR(e_off, e_sm, 0.02) << t;
    EXPECT_LT(e_off, 0.85 * e_on) << t;
    sum_off += e_off;
    sum_on += e_on;
    sum_sm += e_sm;
  }
  std::printf("[ BROAD, 5 trials ] mean inclination RMSE: vqf %.4f, vqf_offline %.4f, smoother %.4f deg\n", sum_on / 5,
              sum_off / 5, sum_sm / 5);
  EXPECT_NEAR(sum_off / 5, sum_sm / 5, 0.01);
}

TEST(BroadTrials, OfflineVqfLowPassHasNoPhaseLag) {
  // A sensor held still, then tilted 30 deg about X within 0.2 s and held: the zero-phase
  // low-pass puts the tilt where it happened (half of it at the middle of the move), where a
  // causal low-pass with tau_acc = 3 s would lag by seconds. Gyro is zero (not measured), so
  // only the accelerometer tells.
  const double dt = 0.01;
  std::vector<Vec3> gyr(3000, Vec3::Zero()), acc;
  for (std::size_t i = 0; i < 3000; ++i) {
    const double t = static_cast<double>(i) * dt;
    const double a = std::clamp((t - 15.0) / 0.2, 0.0, 1.0) * 30.0 * math::kRadPerDeg;
    acc.push_back(Vec3(0.0, std::sin(a), std::cos(a)) * 9.81);
  }
  const BatchInput in{gyr, acc, dt};
  const auto q = vqfOfflineBatch({}, in, Quat::Identity());
  ASSERT_EQ(q.size(), acc.size());
  const auto tilt = [&](std::size_t i) { return broadInclinationError(q[i], Quat::Identity()) * math::kDegPerRad; };
  EXPECT_NEAR(tilt(1510), 15.0, 3.0) << "at the middle of the move";
  EXPECT_LT(tilt(1000), 3.0);
  EXPECT_GT(tilt(2000), 27.0);
  EXPECT_NEAR(tilt(1000) + tilt(2000), 30.0, 1.0) << "symmetric about the move";
}

TEST(BroadInit, MirrorsTheSensorOrientationAsBroadDoes) {
  // A sensor tilted by 8 deg about one axis and 5 deg about another, heading 40 deg (ENU).
  const Quat q_ES = Quat(Eigen::AngleAxisd(40.0 * math::kRadPerDeg, Vec3::UnitZ())) *
                    Quat(Eigen::AngleAxisd(8.0 * math::kRadPerDeg, Vec3::UnitX())) *
                    Quat(Eigen::AngleAxisd(-5.0 * math::kRadPerDeg, Vec3::UnitY()));
  const Vec3 acc_S = q_ES.conjugate() * Vec3(0.0, 0.0, 9.81);
  const Vec3 mag_S = q_ES.conjugate() * Vec3(0.0, 20.0, -44.0);  // north and down, uT
  const auto q = broadInitialOrientation(acc_S, mag_S);
  ASSERT_TRUE(q);
  const Quat rz90(Eigen::AngleAxisd(0.5 * M_PI, Vec3::UnitZ()));
  const Quat expected = rz90 * q_ES.conjugate() * rz90.conjugate();
  EXPECT_LT(math::geodesicAngle(*q, expected), 1e-12);
  // So it starts with an inclination error of up to twice the tilt, depending on the heading:
  // 8.0 deg here for a tilt of 9.4 deg.
  const double tilt = broadInclinationError(q_ES, Quat::Identity());
  EXPECT_NEAR(tilt * math::kDegPerRad, 9.42, 0.01);
  EXPECT_NEAR(broadInclinationError(*q, q_ES) * math::kDegPerRad, 7.99, 0.01);
  // Unusable samples: nothing.
  EXPECT_FALSE(broadInitialOrientation(acc_S, Vec3::Zero()));
  EXPECT_FALSE(broadInitialOrientation(Vec3::Zero(), mag_S));
  EXPECT_FALSE(broadInitialOrientation(acc_S, acc_S));  // mag along gravity: no heading
  EXPECT_FALSE(broadInitialOrientation(acc_S, Vec3(NAN, 1.0, 0.0)));
}

TEST(BroadInit, UsesTheFirstUsableSampleAndFallsBackToGravity) {
  const std::vector<Vec3> acc = {Vec3(0.0, 0.0, 0.0), Vec3(0.5, 0.2, 9.7), Vec3(1.0, 0.0, 9.7)};
  const std::vector<Vec3> mag = {Vec3(20.0, 0.0, -40.0), Vec3(20.0, 3.0, -40.0), Vec3(0.0, 20.0, -40.0)};
  const Quat q = initialOrientation(acc, mag, InitMode::BroadFirst);
  EXPECT_LT(math::geodesicAngle(q, *broadInitialOrientation(acc[1], mag[1])), 1e-15);
  // No magnetometer: the gravity direction of the first sample, as InitMode::First.
  EXPECT_EQ(initialOrientation(acc, {}, InitMode::BroadFirst).coeffs(), initialOrientation(acc, InitMode::First).coeffs());
  // The other modes ignore the magnetometer.
  EXPECT_EQ(initialOrientation(acc, mag, InitMode::First).coeffs(), initialOrientation(acc, InitMode::First).coeffs());
  EXPECT_STREQ(initModeName(InitMode::BroadFirst), "broad-first");
}

TEST(BroadTrials, BroadInitialisationIsWhatMovesMahonyToTheOriginal) {
  // Trial 16, Mahony 0.18 / 0.002: from the gravity direction of the first sample our filter
  // gives 9.871 deg, from BROAD's initialisation 9.922 deg like the original.
  GIMBALLAB_SKIP_WITHOUT_TEST_DATA("broad/16_undisturbed_fast_translation_B.hdf5");
  auto rec = io::readBroadHdf5(gimballab::test::testData("broad/16_undisturbed_fast_translation_B.hdf5"));
  ASSERT_TRUE(rec) << rec.error().message;
  const std::map<std::string, double> p = {{"kp", 0.18}, {"ki", 0.002}};
  auto g = runFilter("mahony", p, *rec, InitMode::First);
  auto b = runFilter("mahony", p, *rec, InitMode::BroadFirst);
  ASSERT_TRUE(g && b);
  EXPECT_NEAR(broadErrors(*g, *rec)->inclination_rmse_deg, 9.871, 0.001);
  EXPECT_NEAR(broadErrors(*b, *rec)->inclination_rmse_deg, 9.922445, 0.001);
}
