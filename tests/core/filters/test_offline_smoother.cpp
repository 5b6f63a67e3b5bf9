// The offline smoother ("smoother"): known answers on simulated recordings (bias recovered,
// rest found, linear acceleration rejected) and the BROAD trials shipped in tests/data/broad
// (BROAD: Laidig, Caruso, Cereatti, Seel, Data 6(7):72, 2021, CC BY 4.0), where it must beat VQF
// on every trial and the original offline VQF on the mean.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <random>

#include "core/filters/broad_metric.hpp"
#include "core/filters/filter_registry.hpp"
#include "core/filters/offline_smoother.hpp"
#include "core/io/broad_reader.hpp"
#include "sim_imu.hpp"
#include "test_paths.hpp"

using namespace gimballab::core;
using namespace gimballab::core::filters;
using gimballab::test::inclinationDiffDeg;

namespace {

constexpr double kDt = 1.0 / 200.0;

/// A sensor resting for rest_s, then turning and translating for move_s, then resting again.
/// Position in E oscillates with amplitude pos_amp_m (m) at 0.8 Hz and 1.3 Hz on x and y, so the
/// specific force holds a linear acceleration of up to (2 pi f)^2 amp.
struct Scenario {
  std::vector<Vec3> gyr, acc;
  std::vector<Quat> q_true;
};

Scenario makeScenario(double rest_s, double move_s, double pos_amp_m, const Vec3& bias, double gyr_noise,
                      double acc_noise, unsigned seed) {
  Scenario s;
  std::mt19937 rng(seed);
  std::normal_distribution<double> nd;
  const auto n_rest = static_cast<std::size_t>(rest_s / kDt);
  const auto n_move = static_cast<std::size_t>(move_s / kDt);
  Quat q = math::orientationFromGravity(Vec3(0.2, -0.1, 1.0));
  const double w1 = 2.0 * math::kPi * 0.8, w2 = 2.0 * math::kPi * 1.3;
  for (std::size_t i = 0; i < 2 * n_rest + n_move; ++i) {
    Vec3 w = Vec3::Zero();
    Vec3 lin = Vec3::Zero();
    if (i >= n_rest && i < n_rest + n_move) {
      const double t = static_cast<double>(i - n_rest) * kDt;
      // Motion ramps up and down within 0.5 s, rates up to about 1.5 rad/s.
      const double env = std::min({1.0, t / 0.5, (move_s - t) / 0.5});
      w = env * Vec3(1.2 * std::sin(0.9 * t), 0.9 * std::cos(0.55 * t + 0.3), 0.7 * std::sin(0.35 * t + 1.0));
      lin = -env * pos_amp_m * Vec3(w1 * w1 * std::sin(w1 * t), w2 * w2 * std::sin(w2 * t + 0.5), 0.0);
    }
    q = (q * detail::gyroStep(w, kDt)).normalized();
    s.q_true.push_back(q);
    s.gyr.push_back(w + bias + gyr_noise * Vec3(nd(rng), nd(rng), nd(rng)));
    s.acc.push_back(q.conjugate() * (Vec3(0, 0, math::kGravity_m_s2) + lin) +
                    acc_noise * Vec3(nd(rng), nd(rng), nd(rng)));
  }
  return s;
}

double rmsInclinationDeg(const std::vector<Quat>& est, const std::vector<Quat>& truth) {
  double s = 0.0;
  for (std::size_t i = 0; i < est.size(); ++i) s += std::pow(inclinationDiffDeg(est[i], truth[i]), 2);
  return std::sqrt(s / static_cast<double>(est.size()));
}

}  // namespace

TEST(OfflineSmoother, RecoversConstantGyroBias) {
  const Vec3 bias = Vec3(0.5, -0.3, 0.2) * math::kRadPerDeg;
  const Scenario s = makeScenario(10.0, 60.0, 0.0, bias, 0.002, 0.02, 3);
  BatchInput in{s.gyr, s.acc, kDt};
  std::vector<Vec3> b;
  const auto q = smootherBatch({}, in, s.q_true.front(), {}, &b);
  ASSERT_EQ(q.size(), s.gyr.size());
  ASSERT_EQ(b.size(), s.gyr.size());
  // The smoothed bias is the same everywhere, in the middle of the motion too (forward filters
  // only know it after the first rest).
  for (std::size_t i : {std::size_t{0}, s.gyr.size() / 2, s.gyr.size() - 1})
    EXPECT_LT((b[i] - bias).norm() * math::kDegPerRad, 0.01) << "sample " << i;
  EXPECT_LT(rmsInclinationDeg(q, s.q_true), 0.05);
  // Without the bias correction the inclination would drift by degrees.
  const auto g = runFilter("gyro", {}, in, s.q_true.front());
  ASSERT_TRUE(g);
  EXPECT_GT(rmsInclinationDeg(*g, s.q_true), 2.0);
}

TEST(OfflineSmoother, RejectsLinearAcceleration) {
  // 0.3 m oscillations: linear accelerations up to 20 m/s^2, more than gravity.
  const Scenario s = makeScenario(5.0, 60.0, 0.3, Vec3(0.3, 0.1, -0.2) * math::kRadPerDeg, 0.002, 0.02, 5);
  BatchInput in{s.gyr, s.acc, kDt};
  const auto q = runFilter("smoother", {}, in, s.q_true.front());
  ASSERT_TRUE(q) << q.error().message;
  const auto v = runFilter("vqf", {}, in, s.q_true.front());
  ASSERT_TRUE(v);
  const double e_s = rmsInclinationDeg(*q, s.q_true), e_v = rmsInclinationDeg(*v, s.q_true);
  EXPECT_LT(e_s, 0.3);
  EXPECT_LT(e_s, 0.5 * e_v) << "vqf " << e_v;
}

TEST(OfflineSmoother, DetectsRestOnlyWhereTheSensorRests) {
  const Scenario s = makeScenario(4.0, 10.0, 0.0, Vec3::Zero(), 0.002, 0.02, 9);
  BatchInput in{s.gyr, s.acc, kDt};
  const auto rest = smootherRestFlags({}, in);
  ASSERT_EQ(rest.size(), s.gyr.size());
  const auto n_rest = static_cast<std::size_t>(4.0 / kDt);
  // Inside the rest phases (away from the edges, where the centred window sees motion).
  for (std::size_t i = 0; i < n_rest - 200; ++i) ASSERT_TRUE(rest[i]) << i;
  for (std::size_t i = rest.size() - n_rest + 200; i < rest.size(); ++i) ASSERT_TRUE(rest[i]) << i;
  // In the middle of the motion.
  for (std::size_t i = n_rest + 400; i < rest.size() - n_rest - 400; ++i) ASSERT_FALSE(rest[i]) << i;
}

TEST(OfflineSmoother, SurvivesInvalidSamples) {
  Scenario s = makeScenario(3.0, 10.0, 0.0, Vec3::Zero(), 0.002, 0.02, 11);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (std::size_t i = 1000; i < 1010; ++i) s.acc[i] = Vec3(nan, 0, 0);
  s.gyr[1500] = Vec3(0, nan, 0);
  s.acc[1600] = Vec3::Zero();
  BatchInput in{s.gyr, s.acc, kDt};
  const auto q = smootherBatch({}, in, s.q_true.front());
  ASSERT_EQ(q.size(), s.gyr.size());
  for (const Quat& x : q) ASSERT_TRUE(std::isfinite(x.coeffs().sum()));
  EXPECT_LT(rmsInclinationDeg(q, s.q_true), 0.2);
}

TEST(OfflineSmoother, RegisteredBatchOnlyWithCheckedParameters) {
  const FilterInfo* f = findFilter("smoother");
  ASSERT_NE(f, nullptr);
  EXPECT_FALSE(f->streaming);
  // Every tunable field of SmootherParams is listed with its default.
  const SmootherParams d;
  std::map<std::string, double> defaults;
  for (const auto& p : f->params) defaults[p.name] = p.default_value;
  EXPECT_EQ(defaults.size(), 11u);
  EXPECT_EQ(defaults["gyr_noise"], d.gyr_noise_deg_s_rhz);
  EXPECT_EQ(defaults["vel_noise"], d.vel_noise_m_s_rhz);
  EXPECT_EQ(defaults["rest_th_acc"], d.rest_th_acc_m_s2);
  EXPECT_FALSE(createFilter("smoother", {}, kDt));
  const auto bad = checkFilterParams("smoother", {{"gyr_noise", -1.0}});
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("gyr_noise"), std::string::npos);
  EXPECT_FALSE(checkFilterParams("smoother", {{"beta", 0.1}}));
  EXPECT_TRUE(checkFilterParams("smoother", {{"vel_noise", 0.05}, {"rest_min_t", 0.0}}));
  // Cancelling through the progress callback gives an error, not a partial result.
  const Scenario s = makeScenario(1.0, 30.0, 0.0, Vec3::Zero(), 0.0, 0.0, 1);
  BatchInput in{s.gyr, s.acc, kDt};
  EXPECT_FALSE(runFilter("smoother", {}, in, s.q_true.front(), [](std::size_t, std::size_t) { return false; }));
}

TEST(OfflineSmoother, BeatsVqfOnBroadTrials) {
  // Per trial: file and the original offline VQF's inclination RMSE (deg) for reference.
  const std::vector<std::pair<const char*, double>> trials = {
      {"02_undisturbed_slow_rotation_B.hdf5", 0.312},  {"16_undisturbed_fast_translation_B.hdf5", 0.427},
      {"25_disturbed_tapping_B.hdf5", 0.266},          {"27_disturbed_phone_vibration_B.hdf5", 0.282},
      {"32_disturbed_attached_magnet_1cm.hdf5", 0.373},
  };
  for (const auto& t : trials) GIMBALLAB_SKIP_WITHOUT_TEST_DATA(std::string("broad/") + t.first);
  double sum = 0.0;
  for (const auto& [file, offline_vqf] : trials) {
    auto rec = io::readBroadHdf5(gimballab::test::testData(std::string("broad/") + file));
    ASSERT_TRUE(rec) << rec.error().message;
    auto qs = runFilter("smoother", {}, *rec, InitMode::First);
    auto qv = runFilter("vqf", {}, *rec, InitMode::First);
    ASSERT_TRUE(qs) << qs.error().message;
    ASSERT_TRUE(qv) << qv.error().message;
    auto es = broadErrors(*qs, *rec);
    auto ev = broadErrors(*qv, *rec);
    ASSERT_TRUE(es && ev);
    EXPECT_LT(es->inclination_rmse_deg, ev->inclination_rmse_deg) << file;
    // Within a few hundredths of a degree of the original offline VQF on every trial.
    EXPECT_LT(es->inclination_rmse_deg, offline_vqf + 0.02) << file;
    sum += es->inclination_rmse_deg;
  }
  // The original offline VQF's mean over these five trials is 0.332.
  EXPECT_LT(sum / 5.0, 0.332);
}
