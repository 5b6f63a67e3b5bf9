#pragma once
/// \file filter_common.hpp
/// Types shared by all 6D orientation filters (docs/ALGORITHMS.md, "Orientation filters"):
/// the initialisation mode, the diagnostics struct and small inline helpers of the hot loops.
///
/// Conventions of every filter in this module: gyroscope in rad/s in the sensor frame S,
/// accelerometer in any unit (only its direction is used), sample time dt in s, output q_ES
/// (maps sensor-frame vectors into an earth frame E whose Z axis points up; the heading of E is
/// arbitrary because 6D filters cannot observe it).
#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/math/rotation.hpp"

namespace gimballab::core::filters {

using math::Quat;
using math::Vec3;

/// How a batch run chooses its initial orientation.
enum class InitMode {
  /// Median gravity direction of the first 100 samples (thesis 3.4.2; the sensor rests there).
  Median100,
  /// Gravity direction of the first sample.
  First,
  /// BROAD's own initialisation (its example_code/process_data.py; the `broad` command's
  /// `--init first`): the orientation that BROAD's quatFromAccMag builds from the first
  /// accelerometer and magnetometer sample, turned into ENU, for 6D filters and gyro
  /// integration as well. See broadInitialOrientation.
  BroadFirst,
};

/// "median100" / "first" / "broad-first".
const char* initModeName(InitMode m);

/// BROAD's initial orientation from one accelerometer sample `acc` and one magnetometer sample
/// `mag` (any units; BROAD: broad_utils.py quatFromAccMag, then rotated by +90 deg about the
/// vertical as process_data.py does "to make sure the earth frame is ENU"). Construction:
/// z = acc, x = (z x -mag) x z, y = z x x, R = [x/|x| y/|y| z/|z|] (columns), q0 = the
/// quaternion of R, result Rz(90 deg) * q0. The columns of R are the earth axes (south, east,
/// up) expressed in S, so q0 maps the earth frame into S rather than S into it: for a sensor
/// whose true orientation is q_ES (ENU) the result is Rz(90 deg) * conj(q_ES) * Rz(-90 deg),
/// its tilt and heading mirrored (an inclination error of up to twice the tilt at the start,
/// depending on the heading; 0.8 to 1.9 deg on the bundled trials). That is what BROAD ran and what its published errors contain; the filters pull
/// the estimate to gravity within seconds.
/// Returns nullopt when acc or mag is unusable (zero, non-finite) or they are parallel.
std::optional<Quat> broadInitialOrientation(const Vec3& acc, const Vec3& mag);

/// Initial q_ES from the accelerometer samples: math::orientationFromGravity of the first
/// sample (InitMode::First) or of math::medianVector of the first 100 samples
/// (InitMode::Median100; fewer if the recording is shorter). Non-finite or zero samples are
/// skipped (the next usable ones take their place); with none at all the result is identity.
Quat initialOrientation(std::span<const Vec3> acc, InitMode mode);

/// Same with a magnetometer track (empty if the recording has none). InitMode::BroadFirst:
/// broadInitialOrientation of the first sample whose acc and mag are both usable (sample 0 on
/// BROAD trials); without a usable magnetometer sample it falls back to InitMode::First. The
/// other modes ignore `mag`.
Quat initialOrientation(std::span<const Vec3> acc, std::span<const Vec3> mag, InitMode mode);

/// What a filter can tell about its internals after an update (for plots and troubleshooting).
/// Fields a filter does not estimate keep their defaults (see has_bias / has_rest).
struct FilterDiagnostics {
  /// Angle between the measured gravity direction of the last valid accelerometer sample and
  /// the one predicted by the current estimate, rad (0 before the first valid sample).
  double acc_error_rad = 0.0;
  /// True when the filter estimates a gyroscope bias (Mahony: integral term, VQF: Kalman).
  bool has_bias = false;
  /// Gyroscope bias estimate in S, rad/s (Mahony: minus the integral feedback).
  Vec3 bias_rad_s = Vec3::Zero();
  /// Standard deviation of the bias estimate, rad/s (VQF only; 0 otherwise).
  double bias_sigma_rad_s = 0.0;
  /// True when the filter has a rest detector (VQF).
  bool has_rest = false;
  /// Rest detected at the last sample (VQF).
  bool rest_detected = false;
  /// Number of samples whose gyroscope or accelerometer was unusable (NaN / Inf / zero acc) and
  /// was therefore skipped for that part of the update.
  std::size_t n_invalid_samples = 0;
};

namespace detail {

/// True when all three components are finite (one test on the sum: a NaN or Inf component
/// makes it non-finite; so does an overflowing sum of absurdly large values, which is wanted).
inline bool allFinite(const Vec3& v) { return std::isfinite(v.x() + v.y() + v.z()); }

/// True when the squared norm of an accelerometer sample makes it usable as a gravity
/// direction: > 0 and finite (a NaN or Inf component makes the squared norm NaN or Inf).
inline bool usableAccNorm2(double n2) { return n2 > 0.0 && n2 < std::numeric_limits<double>::infinity(); }

/// True when the accelerometer sample can be used as a gravity direction.
inline bool usableAcc(const Vec3& a) { return usableAccNorm2(a.squaredNorm()); }

/// sin(x) and cos(x). For |x| < 0.1 a Taylor polynomial whose truncation error is below
/// 1e-19 relative (far below double rounding), else std::sin / std::cos. Exact to machine
/// precision and several times faster than the library calls for the per-sample rotation
/// angles of IMU data.
inline void sinCos(double x, double& s, double& c) {
  if (std::abs(x) < 0.1) {
    const double x2 = x * x;
    // sin: x (1 - x^2/3! + x^4/5! - x^6/7! + x^8/9!); cos: 1 - x^2/2! + ... + x^10/10!
    s = x * (1.0 + x2 * (-1.0 / 6.0 + x2 * (1.0 / 120.0 + x2 * (-1.0 / 5040.0 + x2 * (1.0 / 362880.0)))));
    c = 1.0 + x2 * (-0.5 + x2 * (1.0 / 24.0 + x2 * (-1.0 / 720.0 + x2 * (1.0 / 40320.0 +
                                                                        x2 * (-1.0 / 3628800.0)))));
    return;
  }
  s = std::sin(x);
  c = std::cos(x);
}

/// Exact exponential map: the unit quaternion of the rotation by rotation vector
/// omega * dt (rad), i.e. exp(0.5 * omega * dt). Zero rotation gives the identity.
inline Quat gyroStep(const Vec3& omega_rad_s, double dt_s) {
  const double n = omega_rad_s.norm();
  const double half = 0.5 * n * dt_s;
  if (!(n > 0.0)) return Quat::Identity();
  double s = 0.0, c = 1.0;
  sinCos(half, s, c);
  const double k = s / n;
  return Quat(c, k * omega_rad_s.x(), k * omega_rad_s.y(), k * omega_rad_s.z());
}

/// Gravity ("up") direction in S predicted by q_ES: the third row of R(q_ES), i.e.
/// q_ES* (0,0,1) q_ES.
inline Vec3 upInSensor(const Quat& q) {
  const double w = q.w(), x = q.x(), y = q.y(), z = q.z();
  return Vec3(2.0 * (x * z - w * y), 2.0 * (w * x + y * z), w * w - x * x - y * y + z * z);
}

/// Angle between a unit vector a and the up direction predicted by q, rad.
inline double accErrorAngle(const Vec3& a_unit, const Quat& q) {
  const Vec3 v = upInSensor(q);
  return std::atan2(a_unit.cross(v).norm(), a_unit.dot(v));
}

/// Valid time step: finite and > 0, else 0 (no integration).
inline double sanitiseDt(double dt_s) { return (std::isfinite(dt_s) && dt_s > 0.0) ? dt_s : 0.0; }

/// 1 / sqrt(n2), exact to about one ulp like 1 / std::sqrt, or NaN when n2 is not finite and
/// > 0. Filters renormalise every sample, so n2 = 1 + e with tiny e; there the Taylor series of
/// (1 + e)^(-1/2) is used (degree 3 for |e| < 1e-4, degree 6 in Estrin form for |e| < 4e-3;
/// truncation errors below 3e-17 and 4e-18), which keeps a square root and a division off
/// the filters' loop-carried dependency chain; otherwise 1 / std::sqrt(n2).
inline double invSqrtGeneral(double n2) {
  if (n2 > 0.0 && n2 < std::numeric_limits<double>::infinity()) return 1.0 / std::sqrt(n2);
  return std::numeric_limits<double>::quiet_NaN();
}
inline double invSqrt(double n2) {
  const double e = n2 - 1.0;
  const double ae = std::abs(e);
  if (ae < 1e-4) return 1.0 + e * (-0.5 + e * (0.375 + e * -0.3125));
  if (ae < 4e-3) {
    const double e2 = e * e;
    const double e4 = e2 * e2;
    return (1.0 - 0.5 * e) + e2 * (0.375 - 0.3125 * e) + e4 * ((0.2734375 - 0.24609375 * e) + e2 * 0.2255859375);
  }
  return invSqrtGeneral(n2);
}
/// invSqrt without the degree-3 tier, for callers whose |n2 - 1| straddles 1e-4 from sample to
/// sample (a data-dependent branch there would be mispredicted half of the time).
inline double invSqrtMid(double n2) {
  const double e = n2 - 1.0;
  if (std::abs(e) < 4e-3) {
    const double e2 = e * e;
    const double e4 = e2 * e2;
    return (1.0 - 0.5 * e) + e2 * (0.375 - 0.3125 * e) + e4 * ((0.2734375 - 0.24609375 * e) + e2 * 0.2255859375);
  }
  return invSqrtGeneral(n2);
}

/// (w, x, y, z) * inv as a quaternion, or `fallback` when inv is NaN.
inline Quat scaledOr(double w, double x, double y, double z, double inv, const Quat& fallback) {
  if (std::isnan(inv)) return fallback;
  return Quat(w * inv, x * inv, y * inv, z * inv);
}

/// (w, x, y, z) normalised; a non-finite or zero-norm value gives `fallback`. Scalar arithmetic
/// on purpose: packed Eigen access to a quaternion just built from scalars stalls on store
/// forwarding, which costs more than the whole normalisation.
inline Quat normalisedOr(double w, double x, double y, double z, const Quat& fallback) {
  return scaledOr(w, x, y, z, invSqrt(w * w + x * x + y * y + z * z), fallback);
}

/// q normalised; a non-finite or zero-norm q is replaced by `fallback`.
inline Quat normalisedOr(const Quat& q, const Quat& fallback) { return normalisedOr(q.w(), q.x(), q.y(), q.z(), fallback); }

/// Checks of a parameter for a filter's validate(): each appends "<name> must be finite and > 0
/// (<unit>), got <v>" (or ">= 0") to `problems` when `v` is not. An empty unit is left out.
void requirePositive(std::vector<std::string>& problems, double v, const char* name, const char* unit);
void requireNonNegative(std::vector<std::string>& problems, double v, const char* name, const char* unit);

}  // namespace detail

/// Input arrays of a batch run (gyr and acc of equal length). The sample time is dt_const_s
/// for every sample unless dt_s holds one entry per sample (the time since the previous
/// sample, from the time stamps: core/sample_timing.hpp, sampleSteps); dt_const_s is then the
/// nominal sample time (VQF's coefficients), and when it is 0 the first positive dt_s is.
struct BatchInput {
  std::span<const Vec3> gyr_rad_s;    ///< angular rate in S, rad/s
  std::span<const Vec3> acc;          ///< specific force in S, any unit (VQF: m/s^2)
  double dt_const_s = 0.0;            ///< constant (or nominal) sample time, s
  std::span<const double> dt_s = {};  ///< optional per-sample sample times, s
  /// dt of sample i.
  double dt(std::size_t i) const { return dt_s.empty() ? dt_const_s : dt_s[i]; }
  /// The nominal sample time (0.01 s when nothing gives one).
  double nominalDt() const {
    if (dt_const_s > 0.0 && std::isfinite(dt_const_s)) return dt_const_s;
    for (const double d : dt_s)
      if (d > 0.0 && std::isfinite(d)) return d;
    return 0.01;
  }
};

/// Per-sample cancel / progress callback of long batch runs: called with (samples done,
/// total) every few thousand samples; returning false cancels the run.
using ProgressFn = std::function<bool(std::size_t done, std::size_t total)>;

/// How often (in samples) batch runs call their ProgressFn.
constexpr std::size_t kProgressEvery = 4096;

/// Runs `filter.update` over all samples and stores q_ES after each one. Templated on the
/// filter type so the per-sample call is direct (inlined), never virtual. Returns false when
/// `progress` cancelled the run (then `out` holds the samples done so far).
template <class Filter>
bool runBatchLoop(Filter& filter, const BatchInput& in, std::vector<Quat>& out,
                  const ProgressFn& progress = {}) {
  const std::size_t n = std::min(in.gyr_rad_s.size(), in.acc.size());
  out.clear();
  out.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    filter.update(in.gyr_rad_s[i], in.acc[i], in.dt(i));
    out.push_back(filter.q_ES());
    if (progress && (i + 1) % kProgressEvery == 0 && !progress(i + 1, n)) return false;
  }
  if (progress) progress(n, n);
  return true;
}

}  // namespace gimballab::core::filters
