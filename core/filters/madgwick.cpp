#include "core/filters/madgwick.hpp"

namespace gimballab::core::filters {

std::vector<std::string> MadgwickParams::validate() const {
  std::vector<std::string> p;
  detail::requireNonNegative(p, beta, "beta", "rad/s");
  return p;
}

Madgwick::Madgwick(const MadgwickParams& params, const Quat& q0_ES) : m_params(params) { reset(q0_ES); }

void Madgwick::reset(const Quat& q0_ES) {
  m_state = MadgwickState{};
  m_state.q_ES = detail::normalisedOr(q0_ES, Quat::Identity());
}

FilterDiagnostics Madgwick::diagnostics() const {
  FilterDiagnostics d;
  if (m_state.last_acc_unit.squaredNorm() > 0.0) d.acc_error_rad = detail::accErrorAngle(m_state.last_acc_unit, m_state.q_ES);
  d.n_invalid_samples = m_state.n_invalid_samples;
  return d;
}

std::vector<Quat> madgwickBatch(const MadgwickParams& params, const BatchInput& in, const Quat& q0_ES,
                                const ProgressFn& progress) {
  Madgwick f(params, q0_ES);
  std::vector<Quat> out;
  if (!runBatchLoop(f, in, out, progress)) out.clear();
  return out;
}

}  // namespace gimballab::core::filters
