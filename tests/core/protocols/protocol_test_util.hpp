#pragma once
// Helpers shared by the protocol tests: a bundled protocol by name and a realistic simulated
// sensor and gimbal.
#include <gtest/gtest.h>

#include <random>

#include "core/gimbal/imu_simulator.hpp"
#include "core/protocols/protocol.hpp"
#include "core/protocols/protocol_simulator.hpp"
#include "core/protocols/step_log_alignment.hpp"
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

/// What an operator without live data logs for a simulated session, on a computer clock
/// whose time of the first sample is `clock0`: the step appears when the previous one is
/// done; a hold is marked 0.2-0.8 s after the gimbal came to rest and its countdown of
/// hold_s runs from there; a turn is confirmed 0.3-1.2 s after it ended.
inline std::vector<core::protocols::TimedStep> operatorLog(const core::protocols::Protocol& p,
                                                           const core::protocols::ProtocolSimulation& sim,
                                                           double clock0, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> react(0.2, 0.8), confirm(0.3, 1.2);
  std::vector<core::protocols::TimedStep> log;
  double shown = clock0 + 0.5;
  for (const auto& span : sim.spans) {
    const auto& ps = p.steps[span.step];
    core::protocols::TimedStep t;
    t.step = span.step;
    t.step_id = ps.id;
    t.kind = ps.kind;
    t.shown_s = shown;
    if (ps.kind == core::protocols::StepKind::Static) {
      t.mark_s = clock0 + span.t0_s + react(rng);
      t.done_s = t.mark_s + ps.hold_s;
    } else {
      t.mark_s = shown;
      t.done_s = clock0 + span.t1_s + confirm(rng);
    }
    shown = t.done_s;
    log.push_back(t);
  }
  return log;
}

}  // namespace gimballab::test
