#include "core/filters/mahony.hpp"

namespace gimballab::core::filters {

std::vector<std::string> MahonyParams::validate() const {
  std::vector<std::string> p;
  detail::requireNonNegative(p, kp, "kp", "1/s");
  detail::requireNonNegative(p, ki, "ki", "1/s^2");
  return p;
}

Mahony::Mahony(const MahonyParams& params, const Quat& q0_ES) : m_params(params) { reset(q0_ES); }

void Mahony::reset(const Quat& q0_ES) {
  m_state = MahonyState{};
  m_state.q_ES = detail::normalisedOr(q0_ES, Quat::Identity());
}

FilterDiagnostics Mahony::diagnostics() const {
  FilterDiagnostics d;
  if (m_state.last_acc_unit.squaredNorm() > 0.0) d.acc_error_rad = detail::accErrorAngle(m_state.last_acc_unit, m_state.q_ES);
  d.has_bias = m_params.ki > 0.0;
  d.bias_rad_s = -m_state.integral_rad_s;
  d.n_invalid_samples = m_state.n_invalid_samples;
  return d;
}

std::vector<Quat> mahonyBatch(const MahonyParams& params, const BatchInput& in, const Quat& q0_ES,
                              const ProgressFn& progress) {
  Mahony f(params, q0_ES);
  std::vector<Quat> out;
  if (!runBatchLoop(f, in, out, progress)) out.clear();
  return out;
}

}  // namespace gimballab::core::filters
