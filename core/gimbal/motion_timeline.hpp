#pragma once
/// \file motion_timeline.hpp
/// Dial angles over time for a simulated session: holds, smooth moves between settings, and the
/// decaying swing of the frame after each move (the real gimbal oscillates after it is turned).
#include <vector>

#include "core/gimbal/gimbal_model.hpp"

namespace gimballab::core::gimbal {

/// How the frame swings after a move: a damped sine on each joint that moved,
/// amplitude * exp(-t / decay) * sin(2 pi f t), t from the end of the move.
struct OscillationParams {
  double amplitude_deg = 0.25;  ///< initial amplitude, degrees. Default 0.25.
  double frequency_hz = 1.6;    ///< swing frequency, Hz. Default 1.6.
  double decay_s = 0.7;         ///< e-folding time of the amplitude, s. Default 0.7.
};

/// One piece of the timeline.
struct MotionSegment {
  enum class Kind { Hold, Move };
  Kind kind = Kind::Hold;
  double t0_s = 0.0, t1_s = 0.0;  ///< start and end time, s
  DialAngles from, to;            ///< dials at start and end (equal for holds)
  int step = -1;                  ///< protocol step index this segment belongs to (-1: none)
};

/// A piecewise motion of the three dials, evaluated at any time.
class MotionTimeline {
 public:
  explicit MotionTimeline(DialAngles start = {}, OscillationParams osc = {});
  /// Stay at the current dials for `duration_s`.
  void hold(double duration_s, int step = -1);
  /// Move all dials to `to` over `duration_s` with a cycloidal profile (zero velocity and
  /// acceleration at both ends), then swing on the joints that moved.
  void move(const DialAngles& to, double duration_s, int step = -1);
  /// Turn one joint by `angle_deg` (positive = clockwise from the axis tip) over `duration_s`.
  void rotate(Joint joint, double angle_deg, double duration_s, int step = -1);

  /// Dials at time t (clamped to the timeline), including the swing after moves.
  DialAngles at(double t_s) const;
  /// Total length, s.
  double duration_s() const { return m_end_s; }
  /// Dials at the end of the timeline (without swing).
  const DialAngles& current() const { return m_current; }
  const std::vector<MotionSegment>& segments() const { return m_segments; }

 private:
  DialAngles m_start, m_current;
  OscillationParams m_osc;
  double m_end_s = 0.0;
  std::vector<MotionSegment> m_segments;
};

}  // namespace gimballab::core::gimbal
