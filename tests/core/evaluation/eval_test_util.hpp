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
  sp.imu = typical ? gm::ImuErrors::typical(sensor_seed ? sensor_seed : seed) : gm::ImuErrors::none();
  sp.gimbal = gm::GimbalErrors::none();
  return pr::simulateProtocol(p, sp);
}

/// Sample ranges of the static steps of a simulation, in order.
inline std::vector<ev::SampleRange> trueStaticSpans(const pr::ProtocolSimulation& sim) {
  std::vector<ev::SampleRange> out;
  for (const auto& s : sim.spans)
    if (s.kind == pr::StepKind::Static) out.push_back({s.start, s.end});
  return out;
}

}  // namespace gimballab::test
