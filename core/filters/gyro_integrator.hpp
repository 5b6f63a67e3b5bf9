#pragma once
/// \file gyro_integrator.hpp
/// Strapdown gyroscope integration, the drifting baseline of docs/ALGORITHMS.md:
/// q_ES[k] = q_ES[k-1] * exp(0.5 * omega[k] * dt) with the exact exponential map.
#include <string>
#include <vector>

#include "core/filters/filter_common.hpp"

namespace gimballab::core::filters {

/// Parameters of the gyroscope integration (it has none to tune).
struct GyroIntegratorParams {
  /// Problems of the parameters (always empty: there are none).
  std::vector<std::string> validate() const { return {}; }
};

/// Complete state: the orientation estimate and the count of skipped samples.
struct GyroIntegratorState {
  Quat q_ES = Quat::Identity();       ///< current estimate (unit)
  std::size_t n_invalid_samples = 0;  ///< samples with a non-finite gyroscope (skipped)
};

/// Streaming gyroscope integration. The accelerometer is ignored (it is taken only so all
/// filters share one update signature).
class GyroIntegrator {
 public:
  /// Starts at `q0_ES` (normalised; a degenerate q0 gives identity).
  explicit GyroIntegrator(const GyroIntegratorParams& params = {}, const Quat& q0_ES = Quat::Identity());

  /// One sample: gyr in rad/s (S), acc unused, dt in s. Non-finite gyr or dt <= 0 leaves the
  /// estimate unchanged.
  void update(const Vec3& gyr_rad_s, const Vec3& acc, double dt_s) {
    (void)acc;
    const double dt = detail::sanitiseDt(dt_s);
    if (!detail::allFinite(gyr_rad_s)) {
      ++m_state.n_invalid_samples;
      return;
    }
    const Quat step = detail::gyroStep(gyr_rad_s, dt);
    const Quat& q = m_state.q_ES;
    // |q * step| = |q| |step|: the normaliser is known before the product (off the chain).
    const double n2 = (q.w() * q.w() + q.x() * q.x() + q.y() * q.y() + q.z() * q.z()) *
                      (step.w() * step.w() + step.x() * step.x() + step.y() * step.y() + step.z() * step.z());
    const double w = q.w() * step.w() - q.x() * step.x() - q.y() * step.y() - q.z() * step.z();
    const double x = q.w() * step.x() + q.x() * step.w() + q.y() * step.z() - q.z() * step.y();
    const double y = q.w() * step.y() - q.x() * step.z() + q.y() * step.w() + q.z() * step.x();
    const double z = q.w() * step.z() + q.x() * step.y() - q.y() * step.x() + q.z() * step.w();
    m_state.q_ES = detail::scaledOr(w, x, y, z, detail::invSqrt(n2), m_state.q_ES);
  }

  /// Current estimate q_ES.
  const Quat& q_ES() const { return m_state.q_ES; }
  /// Restarts from q0_ES (state reset).
  void reset(const Quat& q0_ES);
  /// Diagnostics (only n_invalid_samples is meaningful).
  FilterDiagnostics diagnostics() const;
  /// Full state, for splitting and resuming a run with identical output.
  const GyroIntegratorState& state() const { return m_state; }
  void setState(const GyroIntegratorState& s) { m_state = s; }
  const GyroIntegratorParams& params() const { return m_params; }

 private:
  GyroIntegratorParams m_params;
  GyroIntegratorState m_state;
};

/// Batch run; identical to calling GyroIntegrator::update on each sample in turn.
/// Returns q_ES after each sample (empty vector when cancelled through `progress`).
std::vector<Quat> gyroIntegratorBatch(const GyroIntegratorParams& params, const BatchInput& in,
                                      const Quat& q0_ES, const ProgressFn& progress = {});

}  // namespace gimballab::core::filters
