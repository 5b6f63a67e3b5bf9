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
    const double an2 = acc.squaredNorm();
    if (detail::usableAccNorm2(an2)) {
      const Vec3 a = acc * (1.0 / std::sqrt(an2));
      m_state.last_acc_unit = a;
      // Predicted up direction in S (third row of R(q)), with the unit-norm form of R33.
      const Vec3 v(2.0 * (x * z - w * y), 2.0 * (w * x + y * z), 2.0 * (w * w + z * z) - 1.0);
      const Vec3 e = a.cross(v);
      if (m_params.ki > 0.0) {
        m_state.integral_rad_s += (m_params.ki * dt) * e;
        g += m_state.integral_rad_s;
      } else {
        m_state.integral_rad_s.setZero();
      }
      g += m_params.kp * e;
    } else {
      invalid = true;
    }
    if (invalid) ++m_state.n_invalid_samples;
    const double h = 0.5 * dt;
    const double gx = g.x() * h, gy = g.y() * h, gz = g.z() * h;
    const Quat qn(w - x * gx - y * gy - z * gz, x + w * gx + y * gz - z * gy, y + w * gy - x * gz + z * gx,
                  z + w * gz + x * gy - y * gx);
    m_state.q_ES = detail::normalisedOr(qn, q);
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
