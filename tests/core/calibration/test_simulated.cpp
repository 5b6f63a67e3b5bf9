// Known-answer tests on the simulated gimbal: a Ferraris session of an IMU with known errors
// (the simulator's "typical" preset: BMI160 noise, 16-bit quantisation, bias random walk) must
// give those errors back.
#include <gtest/gtest.h>

#include <cmath>

#include "core/calibration/auto_sections.hpp"
#include "core/calibration/ferraris_calibration.hpp"
#include "core/math/rotation.hpp"
#include "core/protocols/protocol_simulator.hpp"

using namespace gimballab::core;
using namespace gimballab::core::calibration;

namespace {

struct Errors {
  double scale_rel = 0.0;      ///< max |K_est / K_true - 1| over acc and gyr axes
  double misalign_deg = 0.0;   ///< max angle between estimated and true R rows (acc and gyr)
  double acc_bias_m_s2 = 0.0;  ///< max |b_a error|
  double gyr_bias_dps = 0.0;   ///< max |b_g error|
  double kga = 0.0;            ///< max |K_ga error|
};

double rowAngleDeg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  double m = 0.0;
  for (int r = 0; r < 3; ++r) {
    const Eigen::Vector3d x = a.row(r), y = b.row(r);
    m = std::max(m, std::atan2(x.cross(y).norm(), x.dot(y)) * math::kDegPerRad);
  }
  return m;
}

Errors compare(const CalibrationInfo& est, const gimbal::ImuErrors& truth) {
  Errors e;
  const Eigen::Vector3d ka =
      est.K_a.diagonal().cwiseQuotient(truth.K_a.diagonal()) - Eigen::Vector3d::Ones();
  const Eigen::Vector3d kg =
      est.K_g.diagonal().cwiseQuotient(truth.K_g.diagonal()) - Eigen::Vector3d::Ones();
  e.scale_rel = std::max(ka.cwiseAbs().maxCoeff(), kg.cwiseAbs().maxCoeff());
  e.misalign_deg = std::max(rowAngleDeg(est.R_a, truth.R_a), rowAngleDeg(est.R_g, truth.R_g));
  e.acc_bias_m_s2 = (est.b_a - truth.b_a).cwiseAbs().maxCoeff();
  e.gyr_bias_dps = (est.b_g - truth.b_g).cwiseAbs().maxCoeff();
  e.kga = (est.K_ga - truth.K_ga).cwiseAbs().maxCoeff();
  return e;
}

struct Case {
  const char* protocol;
  uint64_t seed;
};

class SimulatedFerraris : public ::testing::TestWithParam<Case> {};

}  // namespace

TEST_P(SimulatedFerraris, RecoversTypicalImuErrors) {
  const Case c = GetParam();
  const auto protocol = protocols::findProtocol(c.protocol);
  ASSERT_TRUE(protocol.has_value()) << protocol.error().message;
  gimbal::SimulationParams sp;
  sp.seed = c.seed;
  sp.imu = gimbal::ImuErrors::typical(c.seed);
  const auto sim = protocols::simulateProtocol(*protocol, sp);
  const Recording& rec = sim.recording;
  ASSERT_GT(rec.n(), 1000u);

  // 1. the true sections of the simulation
  auto sections = sectionsFromJson(sim.imucalSections(), "simulation");
  ASSERT_TRUE(sections.has_value()) << sections.error().message;
  FerrarisParams params;
  params.expected_angle_deg = protocol->expected_angle_deg;
  const auto r = computeFerraris(rec, *sections, params);
  ASSERT_TRUE(r.has_value()) << r.error().message;
  const Errors e = compare(r->info, sp.imu);
  std::cout << "[ sim " << c.protocol << " seed " << c.seed << " true sections ] scale "
            << e.scale_rel * 100 << " %, misalignment " << e.misalign_deg << " deg, acc bias "
            << e.acc_bias_m_s2 << " m/s^2, gyr bias " << e.gyr_bias_dps << " deg/s, K_ga " << e.kga
            << "\n";
  EXPECT_LT(e.scale_rel, 1e-3);
  EXPECT_LT(e.misalign_deg, 0.05);
  EXPECT_LT(e.acc_bias_m_s2, 0.01);
  EXPECT_LT(e.gyr_bias_dps, 0.05);
  EXPECT_FALSE(r->quality.reversed_rotation);

  // 2. automatic sections
  AutoSectionParams ap;
  ap.expected_turn_deg = std::abs(protocol->expected_angle_deg);
  const auto a = autoSections(rec, ap);
  ASSERT_TRUE(a.has_value()) << a.error().message;
  const auto ra = computeFerraris(rec, a->sections, params);
  ASSERT_TRUE(ra.has_value()) << ra.error().message;
  const Errors ea = compare(ra->info, sp.imu);
  std::cout << "[ sim " << c.protocol << " seed " << c.seed << " auto sections ] scale "
            << ea.scale_rel * 100 << " %, misalignment " << ea.misalign_deg << " deg, acc bias "
            << ea.acc_bias_m_s2 << " m/s^2, gyr bias " << ea.gyr_bias_dps << " deg/s, K_ga "
            << ea.kga << "\n";
  EXPECT_LT(ea.scale_rel, 1e-3);
  EXPECT_LT(ea.misalign_deg, 0.05);
  EXPECT_LT(ea.acc_bias_m_s2, 0.01);
  EXPECT_LT(ea.gyr_bias_dps, 0.05);
}

INSTANTIATE_TEST_SUITE_P(GimbalAndCube, SimulatedFerraris,
                         ::testing::Values(Case{"ferraris-gimbal", 1}, Case{"ferraris-gimbal", 2},
                                           Case{"ferraris-gimbal", 3}, Case{"ferraris-gimbal", 4},
                                           Case{"ferraris-gimbal", 5}, Case{"ferraris-cube", 1},
                                           Case{"ferraris-cube", 2}, Case{"ferraris-cube", 3},
                                           Case{"ferraris-cube", 4}, Case{"ferraris-cube", 5},
                                           Case{"ferraris-turntable", 1}),
                         [](const ::testing::TestParamInfo<Case>& p) {
                           std::string n =
                               std::string(p.param.protocol) + "_" + std::to_string(p.param.seed);
                           for (char& ch : n)
                             if (ch == '-') ch = '_';
                           return n;
                         });
