#include "core/protocols/protocol_simulator.hpp"

#include <algorithm>
#include <cmath>
#include <random>

namespace gimballab::core::protocols {

using gimbal::MotionTimeline;

namespace {
double maxTravel(const DialAngles& a, const DialAngles& b) {
  return std::max({std::abs(a.bearing_deg - b.bearing_deg), std::abs(a.outer_deg - b.outer_deg),
                   std::abs(a.inner_deg - b.inner_deg)});
}
}  // namespace

MotionTimeline buildTimeline(const Protocol& p, const OperatorTiming& timing, uint64_t seed,
                             std::vector<std::pair<double, double>>* step_t) {
  std::mt19937_64 rng(seed * 0x9E3779B97F4A7C15ULL + 7);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  auto between = [&](double lo, double hi) { return timing.jitter ? lo + (hi - lo) * unit(rng) : lo; };
  auto jittered = [&](double d) {
    return timing.jitter ? d * (1.0 + timing.move_jitter * (2.0 * unit(rng) - 1.0)) : d;
  };
  auto moveTime = [&](double travel_deg) {
    return jittered(travel_deg <= gimbal::kDetent_deg + 1e-9 ? timing.small_move_s : timing.large_move_s);
  };

  MotionTimeline tl(p.steps.empty() ? DialAngles{} : p.steps.front().dials, timing.swing);
  if (step_t) step_t->assign(p.steps.size(), {0.0, 0.0});
  bool lastWasRotation = false;
  for (std::size_t i = 0; i < p.steps.size(); ++i) {
    const ProtocolStep& s = p.steps[i];
    const int idx = static_cast<int>(i);
    DialAngles target = s.dials;
    // A dial that reads the target modulo 360 deg is already there when the device has just
    // made full turns (a rotation step, e.g. the inner device at 1080 deg after three turns,
    // or the bearing at 360) or when a rotation starts: the operator does not turn it back.
    // Between static settings the travel is what the protocol asks (defined steps of 270 and
    // 360 deg are turns, not no-ops).
    if (s.kind == StepKind::Rotation || lastWasRotation) {
      for (Joint j : {Joint::Bearing, Joint::Outer, Joint::Inner}) {
        const double diff = gimbal::dial(tl.current(), j) - gimbal::dial(target, j);
        if (std::abs(diff - 360.0 * std::round(diff / 360.0)) < 1e-9) gimbal::dial(target, j) = gimbal::dial(tl.current(), j);
      }
    }
    const double travel = maxTravel(tl.current(), target);
    if (s.kind == StepKind::Move) {
      const double t0 = tl.duration_s();
      tl.move(target, s.duration_s > 0 ? jittered(s.duration_s) : moveTime(travel), idx);
      if (step_t) (*step_t)[i] = {t0, tl.duration_s()};
      lastWasRotation = false;
      continue;
    }
    if (travel > 1e-9) {
      if (lastWasRotation) tl.hold(between(timing.settle_min_s, timing.settle_max_s));
      tl.move(target, s.kind == StepKind::Static && s.duration_s > 0 ? jittered(s.duration_s) : moveTime(travel));
      lastWasRotation = false;
    }
    if (s.kind == StepKind::Static) {
      const double t0 = tl.duration_s();
      tl.hold(s.hold_s + between(timing.hold_extra_min_s, timing.hold_extra_max_s), idx);
      if (step_t) (*step_t)[i] = {t0, tl.duration_s()};
      lastWasRotation = false;
    } else {
      // Settle before a recorded rotation unless the operator was already holding still.
      const bool resting = i > 0 && p.steps[i - 1].kind == StepKind::Static && travel <= 1e-9;
      if (!resting) tl.hold(between(timing.settle_min_s, timing.settle_max_s));
      const double t0 = tl.duration_s();
      tl.rotate(*s.joint, s.angle_deg, jittered(s.duration_s), idx);
      if (step_t) (*step_t)[i] = {t0, tl.duration_s()};
      lastWasRotation = true;
    }
  }
  if (lastWasRotation) tl.hold(between(timing.settle_min_s, timing.settle_max_s));
  return tl;
}

std::vector<StepSpan> stepSpans(const Protocol& p, const std::vector<std::pair<double, double>>& step_t,
                                double rate_hz, std::size_t n, std::size_t first) {
  std::vector<StepSpan> spans;
  const double t_first = static_cast<double>(first) / rate_hz;
  for (std::size_t i = 0; i < p.steps.size() && i < step_t.size(); ++i) {
    StepSpan span;
    span.step = i;
    span.id = p.steps[i].id;
    span.kind = p.steps[i].kind;
    span.section = p.steps[i].section;
    span.t0_s = step_t[i].first + t_first;
    span.t1_s = step_t[i].second + t_first;
    span.start = first + std::min(gimbal::sampleAtOrAfter(step_t[i].first, rate_hz), n);
    // Sample k carries the mean rate over (t_{k-1}, t_k]: a motion ending at t1 is complete
    // only with the first sample at or after t1, so motion spans include it.
    const std::size_t after = span.kind == StepKind::Static ? 0 : 1;
    span.end = first + std::min(gimbal::sampleAtOrAfter(step_t[i].second, rate_hz) + after, n);
    spans.push_back(span);
  }
  return spans;
}

ProtocolSimulation simulateProtocol(const Protocol& p, const gimbal::SimulationParams& params,
                                    const OperatorTiming& timing) {
  ProtocolSimulation sim;
  sim.params = params;
  std::vector<std::pair<double, double>> step_t;
  const MotionTimeline tl = buildTimeline(p, timing, params.seed, &step_t);
  sim.recording = gimbal::simulateRecording(tl, params);
  sim.recording.metadata["protocol"] = p.name;
  sim.spans = stepSpans(p, step_t, params.rate_hz, sim.recording.n());
  return sim;
}

nlohmann::json ProtocolSimulation::imucalSections(double settle_s) const {
  nlohmann::json out = nlohmann::json::object();
  const std::size_t settle = static_cast<std::size_t>(std::round(settle_s * params.rate_hz));
  for (const auto& s : spans) {
    if (s.section.empty()) continue;
    std::size_t start = s.start;
    if (s.kind == StepKind::Static) start = std::min(s.end, s.start + settle);
    out[s.section] = {{"start", start}, {"end", s.end}};
  }
  return out;
}

nlohmann::json ProtocolSimulation::truthJson() const {
  nlohmann::json spansJson = nlohmann::json::array();
  for (const auto& s : spans)
    spansJson.push_back({{"step", s.step}, {"id", s.id}, {"kind", stepKindName(s.kind)},
                         {"section", s.section}, {"start", s.start}, {"end", s.end},
                         {"t0_s", s.t0_s}, {"t1_s", s.t1_s}});
  return {{"rate_hz", params.rate_hz},
          {"seed", params.seed},
          {"gravity_m_s2", params.gravity_m_s2},
          {"sensor_id", params.sensor_id},
          {"n_samples", recording.n()},
          {"duration_s", recording.duration_s()},
          {"imu_errors", params.imu.toJson()},
          {"gimbal_errors", params.gimbal.toJson()},
          {"steps", spansJson},
          {"sections", imucalSections()}};
}

}  // namespace gimballab::core::protocols
