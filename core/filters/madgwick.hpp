#pragma once
/// \file madgwick.hpp
/// Madgwick's gradient-descent orientation filter, IMU (6D) variant (S. Madgwick, "An efficient
/// orientation filter for inertial and inertial/magnetic sensor arrays", 2010, eqs. 25-33).
///
/// Per sample: qdot = 0.5 q (0, omega); with a usable accelerometer sample a (normalised),
/// f(q) = up direction predicted in S minus a, step s = J^T f / |J^T f|, qdot -= beta s;
/// q += qdot dt; q normalised (exact square root, not the fast inverse square root).
#include <string>
#include <vector>

#include "core/filters/filter_common.hpp"

namespace gimballab::core::filters {

/// Tuning of the Madgwick filter.
struct MadgwickParams {
  /// Gradient-descent gain beta, rad/s (the assumed gyroscope measurement error).
  /// Default: 0.18 (thesis; BROAD's best 6D value is 0.03).
  double beta = 0.18;
  /// Problems of the parameters (empty when valid): beta must be finite and >= 0.
  std::vector<std::string> validate() const;
};

/// Complete state of a Madgwick filter.
struct MadgwickState {
  Quat q_ES = Quat::Identity();       ///< current estimate (unit)
  Vec3 last_acc_unit = Vec3::Zero();  ///< last usable accelerometer direction (for diagnostics)
  std::size_t n_invalid_samples = 0;  ///< samples with unusable gyr and/or acc
};

/// Streaming Madgwick IMU filter.
class Madgwick {
 public:
  explicit Madgwick(const MadgwickParams& params = {}, const Quat& q0_ES = Quat::Identity());

  /// One sample: gyr rad/s (S), acc any unit (S), dt s. A non-finite gyr counts as zero rate;
  /// an unusable acc (zero, NaN, Inf) skips the correction; acc exactly opposite to the
  /// estimate (zero gradient) also skips it. The estimate never becomes NaN.
  void update(const Vec3& gyr_rad_s, const Vec3& acc, double dt_s) {
    const double dt = detail::sanitiseDt(dt_s);
    const Quat q = m_state.q_ES;
    const double w = q.w(), x = q.x(), y = q.y(), z = q.z();
    Vec3 g = gyr_rad_s;
    bool invalid = false;
    if (!detail::allFinite(g)) {
      g.setZero();
      invalid = true;
    }
    // qdot = 0.5 q (x) (0, g); a = q + qdot dt is the gyro-only prediction.
    const double h = 0.5 * dt;
    const double aw = w + h * (-x * g.x() - y * g.y() - z * g.z());
    const double ax = x + h * (w * g.x() + y * g.z() - z * g.y());
    const double ay = y + h * (w * g.y() - x * g.z() + z * g.x());
    const double az = z + h * (w * g.z() + x * g.y() - y * g.x());
    // |a|^2 = |q|^2 (1 + |g h|^2): q (x) (0, g) is orthogonal to q.
    const double a2 = (w * w + x * x + y * y + z * z) * (1.0 + h * h * g.squaredNorm());
    double nw = aw, nx = ax, ny = ay, nz = az, n2 = a2;
    const double an2 = acc.squaredNorm();
    if (detail::usableAccNorm2(an2)) {
      const Vec3 a = acc * (1.0 / std::sqrt(an2));
      m_state.last_acc_unit = a;
      // Objective: predicted up direction in S minus measured direction (Madgwick eq. 25).
      const double f1 = 2.0 * (x * z - w * y) - a.x();
      const double f2 = 2.0 * (w * x + y * z) - a.y();
      const double f3 = 1.0 - 2.0 * (x * x + y * y) - a.z();
      // Gradient J^T f (eq. 26 Jacobian).
      const double s0 = -2.0 * y * f1 + 2.0 * x * f2;
      const double s1 = 2.0 * z * f1 + 2.0 * w * f2 - 4.0 * x * f3;
      const double s2 = -2.0 * w * f1 + 2.0 * z * f2 - 4.0 * y * f3;
      const double s3 = 2.0 * x * f1 + 2.0 * y * f2;
      const double s_n2 = s0 * s0 + s1 * s1 + s2 * s2 + s3 * s3;
      if (s_n2 > 0.0) {
        // q_new = a - k s with k = beta dt / |s|; |q_new|^2 = |a|^2 - 2 k (a . s) + (beta dt)^2.
        const double bdt = m_params.beta * dt;
        const double k = bdt / std::sqrt(s_n2);
        const double as = aw * s0 + ax * s1 + ay * s2 + az * s3;
        nw = aw - k * s0;
        nx = ax - k * s1;
        ny = ay - k * s2;
        nz = az - k * s3;
        n2 = (a2 + bdt * bdt) - k * (2.0 * as);
      }
    } else {
      invalid = true;
    }
    if (invalid) ++m_state.n_invalid_samples;
    m_state.q_ES = detail::scaledOr(nw, nx, ny, nz, detail::invSqrtMid(n2), q);
  }

  /// Current estimate q_ES.
  const Quat& q_ES() const { return m_state.q_ES; }
  /// Restarts from q0_ES.
  void reset(const Quat& q0_ES);
  /// acc error and invalid-sample count.
  FilterDiagnostics diagnostics() const;
  const MadgwickState& state() const { return m_state; }
  void setState(const MadgwickState& s) { m_state = s; }
  const MadgwickParams& params() const { return m_params; }

 private:
  MadgwickParams m_params;
  MadgwickState m_state;
};

/// Batch run; identical to Madgwick::update on each sample. Empty when cancelled.
std::vector<Quat> madgwickBatch(const MadgwickParams& params, const BatchInput& in, const Quat& q0_ES,
                                const ProgressFn& progress = {});

}  // namespace gimballab::core::filters
