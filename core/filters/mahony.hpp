#pragma once
/// \file mahony.hpp
/// Mahony's explicit complementary filter, IMU (6D) variant (R. Mahony, T. Hamel, J.-M. Pflimlin,
/// "Nonlinear complementary filters on the special orthogonal group", IEEE TAC 53(5), 2008,
/// eq. 32 "explicit complementary filter" with a single vector measurement).
///
/// Per sample, with a usable accelerometer sample a (normalised): v = up direction predicted in
/// S, e = a x v; if Ki > 0: integral += Ki e dt and omega += integral (else the integral is
/// reset to zero); omega += Kp e. Then q += 0.5 q (0, omega) dt and q is normalised.
#include <string>
#include <vector>

#include "core/filters/filter_common.hpp"

namespace gimballab::core::filters {

/// Tuning of the Mahony filter.
struct MahonyParams {
  /// Proportional gain Kp, 1/s. Default: 0.28 (thesis; BROAD's best 6D value is 0.18).
  double kp = 0.28;
  /// Integral gain Ki, 1/s^2. 0 disables the integral (bias) term and resets it.
  /// Default: 0.02 (thesis; BROAD's best 6D value is 0.002).
  double ki = 0.02;
  /// Problems of the parameters (empty when valid): both finite and >= 0.
  std::vector<std::string> validate() const;
};

/// Complete state of a Mahony filter.
struct MahonyState {
  Quat q_ES = Quat::Identity();       ///< current estimate (unit)
  Vec3 integral_rad_s = Vec3::Zero(); ///< integral feedback added to the gyro rate, rad/s
  Vec3 last_acc_unit = Vec3::Zero();  ///< last usable accelerometer direction (diagnostics)
  std::size_t n_invalid_samples = 0;  ///< samples with unusable gyr and/or acc
};

/// Streaming Mahony IMU filter.
class Mahony {
 public:
  explicit Mahony(const MahonyParams& params = {}, const Quat& q0_ES = Quat::Identity());

  /// One sample: gyr rad/s (S), acc any unit (S), dt s. A non-finite gyr counts as zero rate;
  /// an unusable acc (zero, NaN, Inf) skips the feedback for that sample.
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
    const double h = 0.5 * dt;
    // G = (omega + integral + Kp e) dt / 2, the half rotation vector of this sample.
    double gx = g.x() * h, gy = g.y() * h, gz = g.z() * h;
    const double an2 = acc.squaredNorm();
    if (detail::usableAccNorm2(an2)) {
      const Vec3 a = acc * (1.0 / std::sqrt(an2));
      m_state.last_acc_unit = a;
      // Predicted up direction in S (third row of R(q)), with the unit-norm form of R33.
      const Vec3 v(2.0 * (x * z - w * y), 2.0 * (w * x + y * z), 2.0 * (w * w + z * z) - 1.0);
      const Vec3 e = a.cross(v);
      double c = m_params.kp;
      if (m_params.ki > 0.0) {
        // omega + (integral + Ki e dt) + Kp e, grouped so that e enters through one product.
        const double ki_dt = m_params.ki * dt;
        const Vec3& in = m_state.integral_rad_s;
        gx += in.x() * h;
        gy += in.y() * h;
        gz += in.z() * h;
        m_state.integral_rad_s += ki_dt * e;
        c += ki_dt;
      } else {
        m_state.integral_rad_s.setZero();
      }
      const double ch = c * h;
      gx += ch * e.x();
      gy += ch * e.y();
      gz += ch * e.z();
    } else {
      invalid = true;
    }
    if (invalid) ++m_state.n_invalid_samples;
    // q + q (x) (0, G) has squared norm |q|^2 (1 + |G|^2) (the product is orthogonal to q), so
    // the normaliser is a short series in u = |G|^2 times 1/|q| (known before this sample).
    const double q2 = w * w + x * x + y * y + z * z;
    const double u = gx * gx + gy * gy + gz * gz;
    const double inv = u < 1e-4 ? detail::invSqrt(q2) * ((1.0 - 0.5 * u) + (u * u) * (0.375 - 0.3125 * u))
                                : detail::invSqrt(q2 * (1.0 + u));
    m_state.q_ES = detail::scaledOr(w - x * gx - y * gy - z * gz, x + w * gx + y * gz - z * gy,
                                    y + w * gy - x * gz + z * gx, z + w * gz + x * gy - y * gx, inv, q);
  }

  /// Current estimate q_ES.
  const Quat& q_ES() const { return m_state.q_ES; }
  /// Restarts from q0_ES (integral reset).
  void reset(const Quat& q0_ES);
  /// acc error, bias estimate (= -integral term), invalid-sample count.
  FilterDiagnostics diagnostics() const;
  const MahonyState& state() const { return m_state; }
  void setState(const MahonyState& s) { m_state = s; }
  const MahonyParams& params() const { return m_params; }

 private:
  MahonyParams m_params;
  MahonyState m_state;
};

/// Batch run; identical to Mahony::update on each sample. Empty when cancelled.
std::vector<Quat> mahonyBatch(const MahonyParams& params, const BatchInput& in, const Quat& q0_ES,
                              const ProgressFn& progress = {});

}  // namespace gimballab::core::filters
