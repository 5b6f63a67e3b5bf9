// Allan deviation and the noise figures (core/evaluation/allan.hpp): known answers of the
// estimator, and the figures of a simulated static hold against the simulator's true noise.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "core/evaluation/allan.hpp"
#include "core/math/rotation.hpp"
#include "core/protocols/protocol.hpp"
#include "core/protocols/protocol_simulator.hpp"

namespace ev = gimballab::core::evaluation;
namespace pr = gimballab::core::protocols;
namespace gm = gimballab::core::gimbal;
using gimballab::core::ErrorKind;
using gimballab::core::Recording;

namespace {

/// A static hold of the bundled static-hold protocol, `hold_s` long, on the simulator.
Recording simulateHold(double hold_s, double rate_hz, const gm::ImuErrors& imu, uint64_t seed) {
  auto p = pr::findProtocol("static-hold");
  EXPECT_TRUE(p.has_value()) << (p ? "" : p.error().message);
  if (!p) return {};
  for (const std::size_t i : p->staticSteps()) p->steps[i].hold_s = hold_s;
  gm::SimulationParams sp;
  sp.rate_hz = rate_hz;
  sp.seed = seed;
  sp.imu = imu;
  return pr::simulateProtocol(*p, sp).recording;
}

/// Noise of the simulator with no other error: white noise and bias walks, no quantisation.
gm::ImuErrors noiseOnly() {
  gm::ImuErrors e;
  e.acc_noise_ug_rtHz = 180.0;   // BMI160 datasheet
  e.gyr_noise_dps_rtHz = 0.007;  // BMI160 datasheet
  e.gyr_bias_walk_dps_rts = 1e-3;
  e.acc_bias_walk_m_s2_rts = 5e-4;
  e.quantise = false;
  return e;
}

}  // namespace

TEST(Allan, AlternatingSequenceHasKnownDeviation) {
  // 0, 1, 0, 1, ...: one-sample means differ by 1 (sigma^2 = 1/2), two-sample means are equal.
  std::vector<double> y(64);
  for (std::size_t i = 0; i < y.size(); ++i) y[i] = static_cast<double>(i % 2);
  const auto a = ev::overlappingAllanDeviation(y, {1, 2, 4});
  ASSERT_EQ(a.size(), 3u);
  EXPECT_NEAR(a[0], std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(a[1], 0.0, 1e-12);
  EXPECT_NEAR(a[2], 0.0, 1e-12);
  // Cluster sizes that do not fit give NaN.
  const auto b = ev::overlappingAllanDeviation(y, {0, 32});
  EXPECT_TRUE(std::isnan(b[0]));
  EXPECT_TRUE(std::isnan(b[1]));
}

TEST(Allan, ConstantSignalHasZeroDeviation) {
  const std::vector<double> y(1000, 9.81);
  for (const double a : ev::overlappingAllanDeviation(y, ev::octaveClusterSizes(y.size(), 8.0)))
    EXPECT_EQ(a, 0.0);
}

TEST(Allan, OctaveSizesKeepEnoughWindows) {
  const auto m = ev::octaveClusterSizes(1000, 8.0);
  ASSERT_FALSE(m.empty());
  EXPECT_EQ(m.front(), 1u);
  EXPECT_EQ(m.back(), 64u);  // 1000 / 128 < 8
  for (std::size_t i = 1; i < m.size(); ++i) EXPECT_EQ(m[i], 2 * m[i - 1]);
}

TEST(Allan, WhiteNoiseAndRandomWalkFiguresFromTheirSlopes) {
  // y = white noise of coefficient N plus a random walk of coefficient K, at 100 Hz:
  // sigma(tau)^2 = N^2 / tau + K^2 tau / 3.
  const double rate = 100.0, N = 0.01, K = 2e-3;
  std::mt19937_64 rng(7);
  std::normal_distribution<double> z(0.0, 1.0);
  std::vector<double> y(400000);
  double walk = 0.0;
  for (auto& v : y) {
    walk += K * std::sqrt(1.0 / rate) * z(rng);
    v = walk + N * std::sqrt(rate) * z(rng);
  }
  const auto m = ev::octaveClusterSizes(y.size(), 8.0);
  std::vector<double> taus;
  for (const auto k : m) taus.push_back(static_cast<double>(k) / rate);
  const ev::AllanChannel ch =
      ev::allanFigures("gyr_x_deg_s", "deg/s", taus, ev::overlappingAllanDeviation(y, m), 0.1);
  EXPECT_TRUE(ch.white_on_line);
  EXPECT_NEAR(ch.white / N, 1.0, 0.02);
  EXPECT_LT(ch.white_tau_lo_s, 0.05);
  ASSERT_TRUE(std::isfinite(ch.rate_random_walk));
  EXPECT_NEAR(ch.rate_random_walk / K, 1.0, 0.25);
  EXPECT_GT(ch.rrw_tau_lo_s, ch.bias_instability_tau_s - 1e-9);
  // The minimum lies near the crossing tau = sqrt(3) N / K of the two lines.
  EXPECT_GT(ch.bias_instability_tau_s, 2.0);
  EXPECT_LT(ch.bias_instability_tau_s, 40.0);
  EXPECT_NEAR(ch.bias_instability * ev::kBiasInstabilityFactor,
              *std::min_element(ch.adev.begin(), ch.adev.end()), 1e-15);
}

TEST(Allan, SimulatedStaticHoldGivesTheTrueRandomWalks) {
  // 1 h at 100 Hz. The simulator draws white noise of a one-sided density d over the Nyquist
  // band (sample sigma = d sqrt(fs / 2)); the Allan deviation of that is d / sqrt(2) / sqrt(tau),
  // so the true random-walk coefficients are N = d / sqrt(2): ARW 0.007 / sqrt(2) * 60
  // = 0.2970 deg/sqrt(h), VRW 180e-6 * 9.81 / sqrt(2) * 60 = 0.07492 m/s/sqrt(h).
  const gm::ImuErrors imu = noiseOnly();
  const Recording rec = simulateHold(3600.0, 100.0, imu, 11);
  ASSERT_GT(rec.n(), 360000u);
  const auto r = ev::allanAnalysis(rec);
  ASSERT_TRUE(r.has_value()) << r.error().message;
  EXPECT_TRUE(r->warnings.empty()) << r->warnings.front().message;
  EXPECT_NEAR(r->taus_s.front(), 1.0 / 100.0, 1e-12);
  const nlohmann::json j = ev::allanJson(*r);
  const double arw_true = imu.gyr_noise_dps_rtHz / std::sqrt(2.0) * 60.0;
  const double vrw_true =
      imu.acc_noise_ug_rtHz * 1e-6 * gimballab::core::math::kGravity_m_s2 / std::sqrt(2.0) * 60.0;
  for (int k = 0; k < 3; ++k) {
    const double arw = j["gyr_arw_deg_rt_h"][k].get<double>();
    const double vrw = j["acc_vrw_m_s_rt_h"][k].get<double>();
    std::printf("axis %d: ARW %.4f (true %.4f) deg/sqrt(h), VRW %.5f (true %.5f) m/s/sqrt(h), "
                "gyr RRW %.1f (true %.1f) deg/h/sqrt(h), acc RRW %.5f (true %.5f) m/s^2/sqrt(h)\n",
                k, arw, arw_true, vrw, vrw_true,
                j["gyr_rrw_deg_h_rt_h"][k].is_number() ? j["gyr_rrw_deg_h_rt_h"][k].get<double>() : 0.0,
                imu.gyr_bias_walk_dps_rts * 3600.0 * 60.0,
                j["acc_rrw_m_s2_rt_h"][k].is_number() ? j["acc_rrw_m_s2_rt_h"][k].get<double>() : 0.0,
                imu.acc_bias_walk_m_s2_rts * 60.0);
    EXPECT_NEAR(arw / arw_true, 1.0, 0.05) << "gyr axis " << k << ": " << arw;
    EXPECT_NEAR(vrw / vrw_true, 1.0, 0.05) << "acc axis " << k << ": " << vrw;
    // The bias walks show as +1/2 lines: K within the scatter of the few long taus (measured
    // 3 to 8 % off on these seeds).
    const double gyr_rrw = j["gyr_rrw_deg_h_rt_h"][k].is_number()
                               ? j["gyr_rrw_deg_h_rt_h"][k].get<double>() / (3600.0 * 60.0)
                               : 0.0;
    const double acc_rrw = j["acc_rrw_m_s2_rt_h"][k].is_number()
                               ? j["acc_rrw_m_s2_rt_h"][k].get<double>() / 60.0
                               : 0.0;
    EXPECT_NEAR(gyr_rrw / imu.gyr_bias_walk_dps_rts, 1.0, 0.2) << "gyr axis " << k;
    EXPECT_NEAR(acc_rrw / imu.acc_bias_walk_m_s2_rts, 1.0, 0.2) << "acc axis " << k;
  }
  // Contract keys and shapes.
  for (const char* key : {"acc_x_m_s2", "acc_y_m_s2", "acc_z_m_s2", "gyr_x_deg_s", "gyr_y_deg_s",
                          "gyr_z_deg_s"})
    EXPECT_EQ(j["adev"][key].size(), j["taus_s"].size()) << key;
  EXPECT_EQ(j["gyr_bias_instability_deg_h"].size(), 3u);
  EXPECT_EQ(j["acc_bias_instability_m_s2"].size(), 3u);
  EXPECT_EQ(ev::allanTable(*r).rows.size(), 6u);
}

TEST(Allan, SpanLimitsAreChecked) {
  const Recording rec = simulateHold(30.0, 100.0, noiseOnly(), 3);
  const double end = rec.t_s.back() + 0.01;
  auto bad = ev::allanAnalysis(rec, {}, 10.0, 5.0);
  ASSERT_FALSE(bad.has_value());
  EXPECT_EQ(bad.error().kind, ErrorKind::Usage);
  EXPECT_EQ(bad.error().where.field, "from_s");
  bad = ev::allanAnalysis(rec, {}, -5.0, std::nullopt);
  ASSERT_FALSE(bad.has_value());
  EXPECT_EQ(bad.error().where.field, "from_s");
  bad = ev::allanAnalysis(rec, {}, std::nullopt, end + 100.0);
  ASSERT_FALSE(bad.has_value());
  EXPECT_EQ(bad.error().where.field, "to_s");
  bad = ev::allanAnalysis(rec, {}, 0.0, 4.0);  // too short
  ASSERT_FALSE(bad.has_value());
  EXPECT_EQ(bad.error().where.field, "duration");
  EXPECT_NE(bad.error().message.find("too short"), std::string::npos);
  const auto ok = ev::allanAnalysis(rec, {}, 5.0, 25.0);
  ASSERT_TRUE(ok.has_value()) << ok.error().message;
  EXPECT_NEAR(ok->from_s, 5.0, 1e-12);
  EXPECT_NEAR(static_cast<double>(ok->n_samples), 2000.0, 1.0);
}

TEST(Allan, RawUnitsAreRefused) {
  Recording rec = simulateHold(20.0, 100.0, noiseOnly(), 3);
  rec.units.acc = "a.u.";
  const auto r = ev::allanAnalysis(rec);
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().kind, ErrorKind::Units);
}

TEST(Allan, AMovingChannelIsNamedInAWarning) {
  Recording rec = simulateHold(40.0, 100.0, noiseOnly(), 5);
  // A 5 s turn of 20 deg/s about Y_S half-way.
  for (std::size_t i = 2000; i < 2500; ++i) rec.gyr_rad_s[i](1) += 20.0 * M_PI / 180.0;
  const auto r = ev::allanAnalysis(rec);
  ASSERT_TRUE(r.has_value()) << r.error().message;
  bool named = false;
  for (const auto& w : r->warnings)
    if (w.where.field == "gyr_y_deg_s" && w.message.find("not static") != std::string::npos)
      named = true;
  EXPECT_TRUE(named);
  for (const auto& w : r->warnings) {
    if (w.where.field == "gyr_x_deg_s") {
      EXPECT_EQ(w.message.find("not static"), std::string::npos) << w.message;
    }
  }
}
