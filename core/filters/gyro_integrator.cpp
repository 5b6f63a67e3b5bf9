#include "core/filters/gyro_integrator.hpp"

namespace gimballab::core::filters {

GyroIntegrator::GyroIntegrator(const GyroIntegratorParams& params, const Quat& q0_ES) : m_params(params) {
  reset(q0_ES);
}

void GyroIntegrator::reset(const Quat& q0_ES) {
  m_state = GyroIntegratorState{};
  m_state.q_ES = detail::normalisedOr(q0_ES, Quat::Identity());
}

FilterDiagnostics GyroIntegrator::diagnostics() const {
  FilterDiagnostics d;
  d.n_invalid_samples = m_state.n_invalid_samples;
  return d;
}

std::vector<Quat> gyroIntegratorBatch(const GyroIntegratorParams& params, const BatchInput& in,
                                      const Quat& q0_ES, const ProgressFn& progress) {
  GyroIntegrator f(params, q0_ES);
  std::vector<Quat> out;
  if (!runBatchLoop(f, in, out, progress)) out.clear();
  return out;
}

}  // namespace gimballab::core::filters
