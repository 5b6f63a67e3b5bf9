#pragma once
// Simulated sessions for the evaluation tests.
#include <gtest/gtest.h>

#include "core/evaluation/evaluation.hpp"
#include "core/protocols/protocol_simulator.hpp"

namespace gimballab::test {

namespace ev = core::evaluation;
namespace pr = core::protocols;
namespace gm = core::gimbal;

inline pr::Protocol protocolNamed(const std::string& name) {
  auto p = pr::findProtocol(name);
  EXPECT_TRUE(p.has_value()) << (p ? "" : p.error().message);
  return p ? *p : pr::Protocol{};
}

/// A simulated session; typical sensor errors when `typical`, from `seed`.
inline pr::ProtocolSimulation simulate(const pr::Protocol& p, uint64_t seed, bool typical,
                                       uint64_t sensor_seed = 0) {
  gm::SimulationParams sp;
  sp.seed = seed;
  sp.imu =
      typical ? gm::ImuErrors::typical(sensor_seed ? sensor_seed : seed) : gm::ImuErrors::none();
  sp.gimbal = gm::GimbalErrors::none();
  return pr::simulateProtocol(p, sp);
}

/// The exact calibration of a simulated sensor (what a perfect turntable calibration would
/// give): noise, quantisation and the gyro bias random walk remain.
inline core::calibration::CalibrationInfo calibrationFromTruth(const gm::ImuErrors& e) {
  core::calibration::CalibrationInfo c;
  c.from_acc_unit = "m/s^2";
  c.from_gyr_unit = "deg/s";
  c.K_a = e.K_a;
  c.R_a = e.R_a;
  c.b_a = e.b_a;
  c.K_g = e.K_g;
  c.R_g = e.R_g;
  c.K_ga = e.K_ga;
  c.b_g = e.b_g;
  c.cal_type = core::calibration::CalType::Turntable;
  return c;
}

/// Sample ranges of the static steps of a simulation, in order.
inline std::vector<ev::SampleRange> trueStaticSpans(const pr::ProtocolSimulation& sim) {
  std::vector<ev::SampleRange> out;
  for (const auto& s : sim.spans)
    if (s.kind == pr::StepKind::Static) out.push_back({s.start, s.end});
  return out;
}

}  // namespace gimballab::test
