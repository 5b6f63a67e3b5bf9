#pragma once
// Helpers shared by the protocol tests: a bundled protocol by name and a realistic simulated
// sensor and gimbal.
#include <gtest/gtest.h>

#include "core/gimbal/imu_simulator.hpp"
#include "core/protocols/protocol.hpp"
#include "test_paths.hpp"

namespace gimballab::test {

inline core::protocols::Protocol loadBundledProtocol(const std::string& name) {
  auto p = core::protocols::loadProtocolFile(resources("protocols/" + name + ".json"));
  EXPECT_TRUE(p.has_value()) << (p ? "" : p.error().message);
  return p ? *p : core::protocols::Protocol{};
}

/// Realistic sensor and build: BMI160-like errors and noise, thesis-size construction errors.
inline core::gimbal::SimulationParams realisticSimulation(uint64_t seed) {
  core::gimbal::SimulationParams sp;
  sp.seed = seed;
  sp.imu = core::gimbal::ImuErrors::typical(seed);
  sp.gimbal = core::gimbal::GimbalErrors::typical(seed + 100);
  return sp;
}

}  // namespace gimballab::test
