#pragma once
/// \file protocol_simulator.hpp
/// Runs a protocol on the simulated gimbal with operator-like timing: holds a little longer
/// than the minimum, moves of about 2 s (small) or 4 s (large) with jitter, a settling pause
/// before and after each recorded rotation, and the frame's swing after every move.
#include <map>
#include <nlohmann/json.hpp>

#include "core/gimbal/imu_simulator.hpp"
#include "core/protocols/protocol.hpp"

namespace gimballab::core::protocols {

/// How the simulated operator works. Durations in s.
struct OperatorTiming {
  double hold_extra_min_s = 0.5;   ///< least extra time beyond a step's minimum hold. Default 0.5
  double hold_extra_max_s = 2.0;   ///< most extra time beyond the minimum hold. Default 2.0
  double small_move_s = 2.0;       ///< a move of at most one detent (18 deg). Default 2.0
  double large_move_s = 4.0;       ///< a larger move. Default 4.0
  double move_jitter = 0.15;       ///< relative jitter of move durations (uniform +-). Default 0.15
  double settle_min_s = 1.0;       ///< pause before / after a rotation, least. Default 1.0
  double settle_max_s = 2.5;       ///< pause before / after a rotation, most. Default 2.5
  bool jitter = true;              ///< false: exact minimum times, no randomness in timing
  gimbal::OscillationParams swing; ///< frame swing after each move
};

/// Where one protocol step lies in the simulated recording.
struct StepSpan {
  std::size_t step = 0;        ///< index into Protocol::steps
  std::string id;              ///< step id
  StepKind kind = StepKind::Static;
  std::string section;         ///< imucal label, if any
  std::size_t start = 0;       ///< first sample
  std::size_t end = 0;         ///< one past the last sample
  double t0_s = 0.0, t1_s = 0.0;
};

/// A simulated session and its ground truth.
struct ProtocolSimulation {
  Recording recording;             ///< samples with true_q_ES
  std::vector<StepSpan> spans;     ///< one per protocol step, in order
  gimbal::SimulationParams params; ///< what was simulated (true errors included)
  /// imucal section list {label: {start, end}} from the true spans; static sections skip the
  /// first `settle_s` of each hold (the swing after the move).
  nlohmann::json imucalSections(double settle_s = 1.0) const;
  /// JSON of the truth: imu and gimbal errors, rate, seed, spans.
  nlohmann::json truthJson() const;
};

/// The dial motion of a protocol as the simulated operator performs it. `step_t` receives the
/// start and end time of each step's main segment (hold, rotation or move).
gimbal::MotionTimeline buildTimeline(const Protocol& p, const OperatorTiming& timing, uint64_t seed,
                                     std::vector<std::pair<double, double>>* step_t = nullptr);

/// The step spans of one run of `p` whose timeline gave `step_t` (buildTimeline), sampled at
/// rate_hz into n samples that start at sample `first` of a longer stream (times shifted
/// likewise). Motion spans include the first sample at or after their end.
std::vector<StepSpan> stepSpans(const Protocol& p, const std::vector<std::pair<double, double>>& step_t,
                                double rate_hz, std::size_t n, std::size_t first = 0);

/// Simulates a protocol: timeline, gimbal model and IMU model. Deterministic for a seed.
ProtocolSimulation simulateProtocol(const Protocol& p, const gimbal::SimulationParams& params,
                                    const OperatorTiming& timing = {});

}  // namespace gimballab::core::protocols
