#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "core/filters/broad_metric.hpp"
#include "core/filters/filter_registry.hpp"
#include "core/filters/filter_speed.hpp"
#include "sim_imu.hpp"

using namespace gimballab::core;
using namespace gimballab::core::filters;
namespace math = gimballab::core::math;

namespace {
Recording simRecording(std::size_t n = 3000) {
  // At rest for the first sample, so gravity of sample 0 is the orientation before the motion.
  const auto s = gimballab::test::simulate(n, 0.005, math::rotX(0.3), [](double t) {
    return t < 0.001 ? Vec3::Zero() : Vec3(0.5 * std::sin(t), 0.3, -0.2 * std::cos(0.5 * t));
  });
  Recording r;
  for (std::size_t i = 0; i < n; ++i) r.t_s.push_back(static_cast<double>(i) * s.dt);
  r.acc_m_s2 = s.acc;
  r.gyr_rad_s = s.gyr;
  r.rate_hz = 200.0;
  r.true_q_ES = s.q_true;
  return r;
}
}  // namespace

TEST(Registry, ListsFiltersWithParams) {
  const auto& fs = listFilters();
  std::vector<std::string> names;
  for (const auto& f : fs) names.push_back(f.name);
  for (const char* n : {"gyro", "madgwick", "mahony", "vqf", "vqf_basic", "vqf_offline"})
    EXPECT_NE(std::find(names.begin(), names.end(), n), names.end()) << n;
  const FilterInfo* m = findFilter("madgwick");
  ASSERT_NE(m, nullptr);
  ASSERT_EQ(m->params.size(), 1u);
  EXPECT_EQ(m->params[0].name, "beta");
  EXPECT_EQ(m->params[0].default_value, 0.18);
  EXPECT_EQ(m->params[0].unit, "rad/s");
  const FilterInfo* h = findFilter("mahony");
  ASSERT_EQ(h->params.size(), 2u);
  EXPECT_EQ(h->params[0].default_value, 0.28);
  EXPECT_EQ(h->params[1].default_value, 0.02);
  const FilterInfo* v = findFilter("vqf");
  ASSERT_NE(v, nullptr);
  EXPECT_EQ(v->params[0].name, "tau_acc");
  EXPECT_EQ(v->params[0].default_value, 3.0);
  for (const auto& f : fs)
    for (const auto& p : f.params) {
      EXPECT_FALSE(p.unit.empty()) << f.name << "." << p.name;
      EXPECT_FALSE(p.description.empty()) << f.name << "." << p.name;
    }
  EXPECT_EQ(findFilter("kalman"), nullptr);
}

TEST(Registry, ErrorsNameTheProblem) {
  auto a = createFilter("kalman", {}, 0.01);
  ASSERT_FALSE(a);
  EXPECT_NE(a.error().message.find("unknown filter 'kalman'"), std::string::npos);
  auto b = createFilter("madgwick", {{"gain", 0.1}}, 0.01);
  ASSERT_FALSE(b);
  EXPECT_NE(b.error().message.find("unknown parameter 'gain'"), std::string::npos);
  auto c = createFilter("mahony", {{"kp", -1.0}}, 0.01);
  ASSERT_FALSE(c);
  EXPECT_NE(c.error().message.find("kp"), std::string::npos);
  auto d = createFilter("vqf", {{"rest_bias_est", 0.5}}, 0.01);
  ASSERT_FALSE(d);
  EXPECT_NE(d.error().message.find("rest_bias_est"), std::string::npos);
  auto e = createFilter("vqf_offline", {}, 0.01);
  ASSERT_FALSE(e);
  EXPECT_NE(e.error().message.find("whole recordings"), std::string::npos);
  auto f = createFilter("gyro", {}, 0.0);
  ASSERT_FALSE(f);
  EXPECT_FALSE(checkFilterParams("madgwick", {{"beta", std::numeric_limits<double>::quiet_NaN()}}));
  EXPECT_TRUE(checkFilterParams("vqf", {{"tau_acc", 1.0}, {"motion_bias_est", 0.0}}));
}

TEST(Registry, CreatedFilterEqualsBatch) {
  const Recording r = simRecording();
  for (const char* name : {"gyro", "madgwick", "mahony", "vqf", "vqf_basic"}) {
    const std::map<std::string, double> params;
    auto batch = runFilter(name, params, r, InitMode::Median100);
    ASSERT_TRUE(batch) << batch.error().message;
    auto f = createFilter(name, params, 1.0 / r.rate_hz, initialOrientation(r.acc_m_s2, InitMode::Median100));
    ASSERT_TRUE(f) << f.error().message;
    EXPECT_EQ((*f)->name(), name);
    for (std::size_t i = 0; i < r.n(); ++i) {
      (*f)->update(r.gyr_rad_s[i], r.acc_m_s2[i], 1.0 / r.rate_hz);
      ASSERT_EQ((*f)->q_ES().coeffs(), (*batch)[i].coeffs()) << name << " sample " << i;
    }
  }
}

TEST(Registry, ParamsReachTheFilter) {
  const Recording r = simRecording();
  auto a = runFilter("madgwick", {{"beta", 0.01}}, r, InitMode::First);
  auto b = runFilter("madgwick", {{"beta", 0.5}}, r, InitMode::First);
  ASSERT_TRUE(a && b);
  EXPECT_NE(a->back().coeffs(), b->back().coeffs());
  auto c = runFilter("vqf", {{"motion_bias_est", 0}, {"rest_bias_est", 0}}, r, InitMode::First);
  auto d = runFilter("vqf_basic", {}, r, InitMode::First);
  ASSERT_TRUE(c && d);
  EXPECT_EQ(c->back().coeffs(), d->back().coeffs());
}

TEST(Registry, RunFilterChecksRecording) {
  Recording r = simRecording(50);
  r.units.acc = "a.u.";
  auto a = runFilter("madgwick", {}, r, InitMode::First);
  ASSERT_FALSE(a);
  EXPECT_NE(a.error().message.find("SI units"), std::string::npos);
  Recording e;
  EXPECT_FALSE(runFilter("madgwick", {}, e, InitMode::First));
  // Without a rate the sample time comes from t_s.
  Recording n = simRecording(200);
  n.rate_hz = 0;
  auto b = runFilter("madgwick", {}, n, InitMode::First);
  Recording m = simRecording(200);
  auto c = runFilter("madgwick", {}, m, InitMode::First);
  ASSERT_TRUE(b && c);
  EXPECT_LT(math::geodesicAngle(b->back(), c->back()), 1e-9);
}

TEST(Registry, RunFilterTracksTruth) {
  const Recording r = simRecording();
  auto q = runFilter("gyro", {}, r, InitMode::First);
  ASSERT_TRUE(q);
  // Initialised from gravity of sample 0: heading differs, inclination must be exact.
  EXPECT_LT(gimballab::test::inclinationDiffDeg(q->back(), r.true_q_ES.back()), 1e-6);
  EXPECT_GT(gimballab::test::inclinationDiffDeg(q->back(), r.true_q_ES.front()), 10.0);
}

// ---- BROAD metric ------------------------------------------------------------------------------

TEST(BroadMetric, KnownInclinationError) {
  const Quat ref = math::fromEulerZyxDeg({10, -20, 70});
  // An error of 5 deg about the earth X axis is pure inclination.
  const Quat est = math::rotX(5 * math::kRadPerDeg) * ref;
  EXPECT_NEAR(broadInclinationError(est, ref) * math::kDegPerRad, 5.0, 1e-9);
  const std::vector<Quat> e{est, est}, r{ref, ref};
  const std::vector<std::uint8_t> mv{1, 1};
  auto res = broadErrors(e, r, mv);
  ASSERT_TRUE(res);
  EXPECT_NEAR(res->inclination_rmse_deg, 5.0, 1e-9);
  EXPECT_NEAR(res->heading_rmse_deg, 0.0, 1e-9);
  EXPECT_NEAR(res->total_rmse_deg, 5.0, 1e-9);
  // Pure heading error: no inclination.
  const Quat h = math::rotZ(0.7) * ref;
  EXPECT_NEAR(broadInclinationError(h, ref), 0.0, 1e-7);
}

TEST(BroadMetric, InvariantToEarthHeadingOffsetOnly) {
  std::mt19937 rng(3);
  std::normal_distribution<double> nd;
  std::vector<Quat> est, est_offset, ref;
  for (int i = 0; i < 200; ++i) {
    const Quat r = Quat(nd(rng), nd(rng), nd(rng), nd(rng)).normalized();
    const Quat err = math::quatExp(Vec3(nd(rng), nd(rng), nd(rng)) * 0.05);
    ref.push_back(r);
    est.push_back(err * r);
    est_offset.push_back(math::rotZ(1.3) * err * r);  // 6D filter: arbitrary heading of E
  }
  const std::vector<std::uint8_t> mv(200, 1);
  const double a = broadErrors(est, ref, mv)->inclination_rmse_deg;
  const double b = broadErrors(est_offset, ref, mv)->inclination_rmse_deg;
  EXPECT_GT(a, 1.0);
  EXPECT_NEAR(a, b, 1e-9);
  // The sensor-frame error conj(ref) * est would not be invariant: guard the convention.
  double s1 = 0, s2 = 0;
  for (int i = 0; i < 200; ++i) {
    const Quat e1 = ref[i].conjugate() * est[i], e2 = ref[i].conjugate() * est_offset[i];
    s1 += math::inclinationHeading(e1).inclination_rad;
    s2 += math::inclinationHeading(e2).inclination_rad;
  }
  EXPECT_GT(std::abs(s1 - s2), 1.0);
}

TEST(BroadMetric, SkipsMissingReferenceAndStaticSamples) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const Quat ref = Quat::Identity();
  const std::vector<Quat> est{math::rotX(0.1), math::rotX(0.2), math::rotX(0.3), math::rotX(0.4)};
  const std::vector<Quat> r{ref, Quat(nan, nan, nan, nan), ref, ref};
  const std::vector<std::uint8_t> mv{1, 1, 0, 1};
  auto res = broadErrors(est, r, mv);
  ASSERT_TRUE(res);
  EXPECT_EQ(res->n_movement, 3u);
  EXPECT_EQ(res->n_scored, 2u);
  EXPECT_NEAR(res->inclination_rmse_deg, std::sqrt((0.01 + 0.16) / 2) * math::kDegPerRad, 1e-9);
  EXPECT_FALSE(broadErrors(est, r, std::vector<std::uint8_t>{1, 1}));
  EXPECT_FALSE(broadErrors(est, r, std::vector<std::uint8_t>{0, 0, 0, 0}));
  Recording rec;
  EXPECT_FALSE(broadErrors(est, rec));
}

TEST(FilterSpeed, ReportsEveryStreamingFilter) {
  const auto j = measureFilterSpeed("", 2000);
  for (const char* n : {"gyro", "madgwick", "mahony", "vqf"}) {
    ASSERT_TRUE(j.contains(n)) << n;
    EXPECT_GT(j[n]["ns_per_update"].get<double>(), 0.0);
  }
  const auto one = measureFilterSpeed("mahony", 1000);
  EXPECT_EQ(one.size(), 1u);
  EXPECT_TRUE(measureFilterSpeed("nope", 1000).contains("error"));
  EXPECT_TRUE(measureFilterSpeed("vqf_offline", 1000).contains("error"));
}
