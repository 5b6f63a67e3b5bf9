#include "core/evaluation/step_errors.hpp"

#include <algorithm>
#include <cmath>

namespace gimballab::core::evaluation {

using math::Quat;

StepErrorDeg errorOfRotation(const Quat& q_err) {
  const Quat q = math::positiveW(q_err.normalized());
  const math::EulerZyxDeg e = math::toEulerZyxDeg(q);
  StepErrorDeg s;
  s.roll_err_deg = e.roll_deg;
  s.pitch_err_deg = e.pitch_deg;
  s.yaw_err_deg = e.yaw_deg;
  s.angle_err_deg = math::geodesicAngle(q, Quat::Identity()) * math::kDegPerRad;
  return s;
}

Quat headingPart(const Quat& q) {
  const double n = std::hypot(q.w(), q.z());
  if (!(n > 1e-12)) return Quat::Identity();
  return Quat(q.w() / n, 0.0, 0.0, q.z() / n);
}

Quat headingAlignment(const Quat& q_exp_ES, const Quat& q_est_ES) {
  return headingPart(q_exp_ES * q_est_ES.conjugate());
}

std::vector<StepErrorDeg> steps18Errors(std::span<const Quat> means,
                                        std::span<const Quat> expected) {
  std::vector<StepErrorDeg> out;
  const std::size_t n = std::min(means.size(), expected.size());
  for (std::size_t i = 1; i < n; ++i) {
    const Quat rel_est = means[i - 1].conjugate() * means[i];
    const Quat rel_exp = expected[i - 1].conjugate() * expected[i];
    StepErrorDeg s = errorOfRotation(rel_exp.conjugate() * rel_est);
    s.expected_deg = math::geodesicAngle(rel_exp, Quat::Identity()) * math::kDegPerRad;
    out.push_back(s);
  }
  return out;
}

std::vector<StepErrorDeg> definedStepsErrors(std::span<const Quat> means,
                                             std::span<const Quat> expected,
                                             std::span<const double> dial_deg) {
  std::vector<StepErrorDeg> out;
  const std::size_t n = std::min(means.size(), expected.size());
  if (n == 0) return out;
  const Quat align = headingAlignment(expected[0], means[0]);
  for (std::size_t i = 1; i < n; ++i) {
    const Quat est = align * means[i];
    StepErrorDeg s = errorOfRotation(expected[i].conjugate() * est);
    s.expected_deg = i < dial_deg.size() ? dial_deg[i] : 0.0;
    out.push_back(s);
  }
  return out;
}

}  // namespace gimballab::core::evaluation
