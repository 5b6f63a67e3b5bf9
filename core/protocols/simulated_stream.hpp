#pragma once
/// \file simulated_stream.hpp
/// The simulator as a live source: produces the samples of a simulated session chunk by
/// chunk, so a GUI or the session engine can consume them as they "arrive".
///
/// Two modes:
/// - Auto-operator: a protocol performed by the simulated operator (protocol_simulator.hpp,
///   buildTimeline), `repetitions` times in a row. With repetitions = 1 the concatenated
///   chunks are sample for sample identical to simulateProtocol() with the same parameters.
/// - Manual: the dials are set from outside (the interactive gimbal dials); the stream turns
///   each dial towards its target at a hand-like rate and samples the gimbal and IMU models
///   at the current dials, forever.
/// Time is sample time: advance(wall_dt_s) produces the samples of wall_dt_s * speed seconds.
/// Sample times start at 0 and continue across chunks and repetitions.
#include <cstddef>
#include <optional>
#include <vector>

#include "core/gimbal/imu_simulator.hpp"
#include "core/protocols/protocol_simulator.hpp"
#include "core/recording.hpp"
#include "core/result.hpp"

namespace gimballab::core::protocols {

/// Settings of the manual (dial-driven) mode.
struct ManualStreamParams {
  /// Fastest a dial turns towards its target, deg/s (a hand turning a knob). Default: 90.
  double max_dial_rate_deg_s = 90.0;
  /// Dials at the start. Default: zero position.
  DialAngles start;
  /// Problems with the values, empty if valid.
  std::vector<std::string> validate() const;
};

/// Incremental simulated source. Copyable (a copy continues independently).
class SimulatedStream {
 public:
  /// Auto-operator: `protocol` performed `repetitions` times (>= 1) with `timing`; repetition r
  /// uses seed params.seed + r for the operator's timing jitter. Fails on invalid parameters.
  static Result<SimulatedStream> autoOperator(const Protocol& protocol, const gimbal::SimulationParams& params,
                                              const OperatorTiming& timing = {}, int repetitions = 1);
  /// Manual mode driven by setTargetDials().
  static Result<SimulatedStream> manual(const gimbal::SimulationParams& params, const ManualStreamParams& manual = {});

  /// Samples of the next wall_dt_s * speed() seconds of sample time (possibly none; at most
  /// what is left in auto mode). Format "simulated", SI units, true_q_ES filled.
  Recording advance(double wall_dt_s);
  /// At most `n` next samples.
  Recording nextSamples(std::size_t n);

  /// Replay speed factor (1 = real time). Default 1. Values <= 0 or non-finite are ignored.
  void setSpeed(double factor);
  double speed() const { return m_speed; }
  /// Manual mode: the dials to turn to, deg. Ignored in auto mode (returns false).
  bool setTargetDials(const DialAngles& d);
  /// Manual mode: the dials at the last produced sample; auto mode: the timeline's dials there.
  DialAngles currentDials() const;

  /// Auto mode: all samples produced. Manual mode: never.
  bool finished() const;
  /// Samples produced so far.
  std::size_t produced() const { return m_k; }
  /// Auto mode: total samples of all repetitions; manual: 0.
  std::size_t totalSamples() const;
  /// Sample time of the next sample, s.
  double nextTime_s() const { return static_cast<double>(m_k) / m_params.rate_hz; }
  /// Auto mode: true spans of every step, per repetition, in whole-stream sample indices.
  const std::vector<std::vector<StepSpan>>& spans() const { return m_spans; }
  /// Sampling parameters.
  const gimbal::SimulationParams& params() const { return m_params; }
  bool isManual() const { return m_manual; }

 private:
  SimulatedStream(const gimbal::SimulationParams& params);
  void produceOne(Recording& out);

  gimbal::SimulationParams m_params;
  gimbal::GimbalModel m_model;
  gimbal::ImuSensorModel m_sensor;
  bool m_manual = false;
  double m_speed = 1.0;
  double m_owed_s = 0.0;  // sample time requested but not yet produced (fractional sample)
  std::size_t m_k = 0;    // next sample index
  std::optional<Quat> m_prev;

  // Auto mode.
  std::vector<gimbal::MotionTimeline> m_runs;
  std::vector<std::size_t> m_runStart;  // first sample of each run; back() = total
  std::vector<std::vector<StepSpan>> m_spans;

  // Manual mode.
  ManualStreamParams m_manualParams;
  DialAngles m_dials, m_target;
};

}  // namespace gimballab::core::protocols
