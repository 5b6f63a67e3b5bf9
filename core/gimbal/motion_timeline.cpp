#include "core/gimbal/motion_timeline.hpp"

#include <algorithm>
#include <cmath>

namespace gimballab::core::gimbal {

MotionTimeline::MotionTimeline(DialAngles start, OscillationParams osc)
    : m_start(start), m_current(start), m_osc(osc) {}

void MotionTimeline::hold(double duration_s, int step) {
  if (!(duration_s > 0.0)) return;
  m_segments.push_back({MotionSegment::Kind::Hold, m_end_s, m_end_s + duration_s, m_current, m_current, step});
  m_end_s += duration_s;
}

void MotionTimeline::move(const DialAngles& to, double duration_s, int step) {
  if (!(duration_s > 0.0)) duration_s = 1e-3;
  m_segments.push_back({MotionSegment::Kind::Move, m_end_s, m_end_s + duration_s, m_current, to, step});
  m_end_s += duration_s;
  m_current = to;
}

void MotionTimeline::rotate(Joint joint, double angle_deg, double duration_s, int step) {
  DialAngles to = m_current;
  dial(to, joint) += angle_deg;
  move(to, duration_s, step);
}

DialAngles MotionTimeline::at(double t) const {
  if (m_segments.empty()) return m_start;
  t = std::clamp(t, 0.0, m_end_s);
  // Binary search for the segment containing t.
  auto it = std::upper_bound(m_segments.begin(), m_segments.end(), t,
                             [](double v, const MotionSegment& s) { return v < s.t1_s; });
  if (it == m_segments.end()) --it;
  const MotionSegment& seg = *it;
  DialAngles d = seg.from;
  if (seg.kind == MotionSegment::Kind::Move) {
    const double u = std::clamp((t - seg.t0_s) / (seg.t1_s - seg.t0_s), 0.0, 1.0);
    const double s = u - std::sin(2.0 * math::kPi * u) / (2.0 * math::kPi);
    d.bearing_deg = seg.from.bearing_deg + s * (seg.to.bearing_deg - seg.from.bearing_deg);
    d.outer_deg = seg.from.outer_deg + s * (seg.to.outer_deg - seg.from.outer_deg);
    d.inner_deg = seg.from.inner_deg + s * (seg.to.inner_deg - seg.from.inner_deg);
    return d;
  }
  // Swing after the most recent move that ended at or before this hold began.
  if (m_osc.amplitude_deg != 0.0) {
    for (auto prev = std::make_reverse_iterator(it); prev != m_segments.rend(); ++prev) {
      if (prev->kind != MotionSegment::Kind::Move) continue;
      const double tau = t - prev->t1_s;
      const double a = m_osc.amplitude_deg * std::exp(-tau / m_osc.decay_s) *
                       std::sin(2.0 * math::kPi * m_osc.frequency_hz * tau);
      for (Joint j : {Joint::Bearing, Joint::Outer, Joint::Inner}) {
        const double moved = dial(prev->to, j) - dial(prev->from, j);
        if (moved != 0.0) dial(d, j) += std::copysign(a, moved);
      }
      break;
    }
  }
  return d;
}

}  // namespace gimballab::core::gimbal
