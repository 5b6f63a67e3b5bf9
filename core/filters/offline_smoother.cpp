#include "core/filters/offline_smoother.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>

namespace gimballab::core::filters {

namespace {

constexpr int kN = 7;  ///< error state: tilt (2), bias (3), horizontal velocity (2)
using MatN = Eigen::Matrix<double, kN, kN>;
using VecN = Eigen::Matrix<double, kN, 1>;
using Mat23 = Eigen::Matrix<double, 2, 3>;

constexpr double kRestWindowS = 0.5;        ///< centred window of the rest detector, s
constexpr double kRestMeanRateDegS = 2.0;   ///< largest mean rate at rest, deg/s
constexpr double kTiltSigmaInitRad = 0.1;   ///< initial inclination uncertainty, rad
constexpr double kVelSigmaInit = 1.0;       ///< initial velocity uncertainty, m/s
constexpr std::size_t kBlock = 4096;        ///< samples per recomputed block of the backward pass

/// Upper triangle of a symmetric kN x kN, row by row.
using Packed = std::array<double, kN * (kN + 1) / 2>;

inline void pack(const MatN& m, Packed& p) {
  int k = 0;
  for (int i = 0; i < kN; ++i)
    for (int j = i; j < kN; ++j) p[k++] = m(i, j);
}
inline MatN unpack(const Packed& p) {
  MatN m;
  int k = 0;
  for (int i = 0; i < kN; ++i)
    for (int j = i; j < kN; ++j) {
      m(i, j) = p[k];
      m(j, i) = p[k];
      ++k;
    }
  return m;
}

/// First two rows of R(q) (S -> E): the horizontal components of a rotated vector.
inline Mat23 horizontalRows(const Quat& q) {
  const double w = q.w(), x = q.x(), y = q.y(), z = q.z();
  Mat23 r;
  r << 1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),  //
      2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x);
  return r;
}

/// Process noise densities (squared, SI).
struct ProcessNoise {
  double gyr2 = 0.0;   ///< (rad/s)^2/Hz
  double bias2 = 0.0;  ///< (rad/s)^2/s
  double acc2 = 0.0;   ///< (m/s^2)^2/Hz
  double inv_dist2 = 0.0;  ///< 1 / acc_disturbance^2
};

/// Nominal state.
struct Nominal {
  Quat q = Quat::Identity();
  Vec3 b = Vec3::Zero();
  Eigen::Vector2d v = Eigen::Vector2d::Zero();
};

/// Prediction over one sample: nominal state and P- = F P F^T + Q with the error-state
/// transition F = [I2 A 0; 0 I3 0; G 0 I2]: A = -dt R_xy (bias into tilt), G = dt a_z J (tilt
/// into velocity, J = [0 1; -1 0], a_z the vertical specific force).
struct Prediction {
  Nominal x;
  MatN p;
  MatN f = MatN::Identity();
};

inline Prediction predict(const Nominal& x, const MatN& p, const Vec3& gyr, const Vec3& acc, double dt,
                          const ProcessNoise& pn) {
  Prediction r;
  r.x = x;
  r.p = p;
  if (!(dt > 0.0)) return r;
  if (detail::allFinite(gyr)) r.x.q = detail::normalisedOr(x.q * detail::gyroStep(gyr - x.b, dt), x.q);
  r.f.block<2, 3>(0, 2) = -dt * horizontalRows(r.x.q);
  double acc_var = pn.acc2 * dt;
  if (detail::usableAcc(acc)) {
    const Vec3 a_e = r.x.q * acc;
    r.x.v += dt * a_e.head<2>();
    r.f(5, 1) = dt * a_e.z();
    r.f(6, 0) = -dt * a_e.z();
    const double dn = acc.norm() - math::kGravity_m_s2;
    acc_var *= 1.0 + dn * dn * pn.inv_dist2;
  } else {
    acc_var += pn.acc2 * dt * 1e4;  // no specific force: the velocity is unknown meanwhile
  }
  // F P F^T with F = I + E written out for the sparse E (a general product costs several times
  // more): first the rows (F P), then the columns ((F P) F^T); the velocity rows and columns
  // read the tilt rows and columns before those are changed.
  const Mat23 a = r.f.block<2, 3>(0, 2);
  const double g51 = r.f(5, 1), g60 = r.f(6, 0);
  MatN& fp = r.p;
  fp = p;
  fp.row(5) += g51 * p.row(1);
  fp.row(6) += g60 * p.row(0);
  fp.topRows<2>() += a * p.middleRows<3>(2);
  const Eigen::Matrix<double, kN, 2> tilt_cols = fp.leftCols<2>();
  fp.col(5) += g51 * tilt_cols.col(1);
  fp.col(6) += g60 * tilt_cols.col(0);
  fp.leftCols<2>() += fp.middleCols<3>(2) * a.transpose();
  r.p(0, 0) += pn.gyr2 * dt;
  r.p(1, 1) += pn.gyr2 * dt;
  for (int i = 2; i < 5; ++i) r.p(i, i) += pn.bias2 * dt;
  r.p(5, 5) += acc_var;
  r.p(6, 6) += acc_var;
  return r;
}

/// exp(v) for a horizontal rotation vector (v_x, v_y, 0) applied from the left.
inline Quat leftTilt(double vx, double vy, const Quat& q) {
  return detail::normalisedOr(detail::gyroStep(Vec3(vx, vy, 0.0), 1.0) * q, q);
}

/// Applies an error-state correction to the nominal state.
inline void inject(Nominal& x, const VecN& d) {
  x.q = leftTilt(d(0), d(1), x.q);
  x.b += d.segment<3>(2);
  x.v += d.tail<2>();
}

/// Kalman update with a measurement of M consecutive error-state components starting at I:
/// z = x[I..I+M) + noise of variance r each.
template <int I, int M>
inline void updateBlock(Nominal& x, MatN& p, const Eigen::Matrix<double, M, 1>& z, double r) {
  Eigen::Matrix<double, M, M> s = p.block<M, M>(I, I);
  s.diagonal().array() += r;
  const Eigen::Matrix<double, kN, M> k = p.middleCols<M>(I) * s.inverse();
  const VecN d = k * z;
  p -= k * p.middleRows<M>(I);
  inject(x, d);
}

/// q0 with its inclination replaced by that of the first usable accelerometer sample (the
/// smallest rotation about a horizontal axis, so q0's heading stays). The error state is
/// linearised and tilt reaches the state only through the integrated velocity, so a start
/// that is degrees off (e.g. BROAD's initialisation, whose tilt is mirrored) would take long to
/// pull in; the heading of q0 is kept because 6D estimates have no heading of their own.
inline Quat levelledStart(const Quat& q0, const BatchInput& in) {
  const std::size_t n = std::min(in.gyr_rad_s.size(), in.acc.size());
  for (std::size_t i = 0; i < n; ++i) {
    if (!detail::usableAcc(in.acc[i])) continue;
    const Vec3 u = (q0 * in.acc[i]).normalized();
    const double qw = std::sqrt(std::max(0.0, (u.z() + 1.0) * 0.5));
    if (!(qw > 1e-6)) return detail::normalisedOr(Quat(0.0, 1.0, 0.0, 0.0) * q0, q0);
    const double h = 0.5 / qw;
    return detail::normalisedOr(Quat(qw, h * u.y(), -h * u.x(), 0.0) * q0, q0);
  }
  return q0;
}

}  // namespace

std::vector<std::string> SmootherParams::validate() const {
  std::vector<std::string> p;
  detail::requirePositive(p, gyr_noise_deg_s_rhz, "gyr_noise", "deg/s/sqrt(Hz)");
  detail::requirePositive(p, acc_noise_m_s2_rhz, "acc_noise", "m/s^2/sqrt(Hz)");
  detail::requirePositive(p, vel_noise_m_s_rhz, "vel_noise", "m/s/sqrt(Hz)");
  detail::requirePositive(p, rest_vel_noise_m_s, "rest_vel_noise", "m/s");
  detail::requirePositive(p, acc_disturbance_m_s2, "acc_disturbance", "m/s^2");
  detail::requirePositive(p, bias_sigma_init_deg_s, "bias_sigma_init", "deg/s");
  detail::requirePositive(p, rest_gyr_noise_deg_s, "rest_gyr_noise", "deg/s");
  detail::requirePositive(p, rest_th_gyr_deg_s, "rest_th_gyr", "deg/s");
  detail::requirePositive(p, rest_th_acc_m_s2, "rest_th_acc", "m/s^2");
  detail::requireNonNegative(p, bias_walk_deg_s_rs, "bias_walk", "deg/s/sqrt(s)");
  detail::requireNonNegative(p, rest_min_t_s, "rest_min_t", "s");
  return p;
}

std::vector<unsigned char> smootherRestFlags(const SmootherParams& p, const BatchInput& in) {
  const std::size_t n = std::min(in.gyr_rad_s.size(), in.acc.size());
  std::vector<unsigned char> rest(n, 0);
  if (n == 0) return rest;
  const double th_g = p.rest_th_gyr_deg_s * math::kRadPerDeg;
  const double th_a = p.rest_th_acc_m_s2;
  const double max_rate = kRestMeanRateDegS * math::kRadPerDeg;
  const double half = 0.5 * kRestWindowS;
  auto ok = [&](std::size_t i) { return detail::allFinite(in.gyr_rad_s[i]) && detail::allFinite(in.acc[i]); };
  auto dt = [&](std::size_t i) { return detail::sanitiseDt(in.dt(i)); };
  // Sliding sums of the usable samples in the window [lo, hi) of samples within half a window
  // of sample i in time (unusable samples count as not quiet). t_x is the time of sample x.
  Vec3 sum_g = Vec3::Zero(), sum_a = Vec3::Zero();
  double count = 0.0;
  std::size_t lo = 0, hi = 0;
  double t_i = 0.0, t_lo = dt(0), t_hi = dt(0);
  // rest[] first holds the quiet flags.
  for (std::size_t i = 0; i < n; ++i) {
    t_i += dt(i);
    while (t_i - t_lo > half) {
      if (ok(lo)) {
        sum_g -= in.gyr_rad_s[lo];
        sum_a -= in.acc[lo];
        count -= 1.0;
      }
      ++lo;
      t_lo += dt(lo);
    }
    while (hi < n && t_hi - t_i <= half) {
      if (ok(hi)) {
        sum_g += in.gyr_rad_s[hi];
        sum_a += in.acc[hi];
        count += 1.0;
      }
      ++hi;
      if (hi < n) t_hi += dt(hi);
    }
    if (!ok(i) || count < 1.0) continue;
    const Vec3 mg = sum_g / count;
    const Vec3 ma = sum_a / count;
    rest[i] = (in.gyr_rad_s[i] - mg).squaredNorm() < th_g * th_g && (in.acc[i] - ma).squaredNorm() < th_a * th_a &&
              mg.cwiseAbs().maxCoeff() < max_rate;
  }
  // Runs of quiet samples lasting at least rest_min_t are rest; shorter runs are cleared.
  for (std::size_t i = 0; i < n;) {
    if (!rest[i]) {
      ++i;
      continue;
    }
    std::size_t j = i;
    double duration = 0.0;
    while (j < n && rest[j]) duration += dt(j++);
    if (duration < p.rest_min_t_s)
      std::fill(rest.begin() + static_cast<std::ptrdiff_t>(i), rest.begin() + static_cast<std::ptrdiff_t>(j), 0);
    i = j;
  }
  return rest;
}

std::vector<Quat> smootherBatch(const SmootherParams& params, const BatchInput& in, const Quat& q0_ES,
                                const ProgressFn& progress, std::vector<Vec3>* bias_out) {
  const std::size_t n = std::min(in.gyr_rad_s.size(), in.acc.size());
  std::vector<Quat> out;
  if (n == 0) return out;
  const double d2r = math::kRadPerDeg;
  ProcessNoise pn;
  pn.gyr2 = std::pow(params.gyr_noise_deg_s_rhz * d2r, 2);
  pn.bias2 = std::pow(params.bias_walk_deg_s_rs * d2r, 2);
  pn.acc2 = std::pow(params.acc_noise_m_s2_rhz, 2);
  pn.inv_dist2 = 1.0 / (params.acc_disturbance_m_s2 * params.acc_disturbance_m_s2);
  const double vel2 = std::pow(params.vel_noise_m_s_rhz, 2);
  const double rest_vel2 = std::pow(params.rest_vel_noise_m_s, 2);
  const double rest_gyr2 = std::pow(params.rest_gyr_noise_deg_s * d2r, 2);
  const std::vector<unsigned char> rest = smootherRestFlags(params, in);
  auto report = [&](std::size_t done) { return !progress || progress(done, 3 * n); };

  // One forward step: prediction with sample k, then the rest or motion measurements.
  auto forward = [&](Nominal& x, MatN& p, std::size_t k) {
    const double dt = detail::sanitiseDt(in.dt(k));
    const Vec3& gyr = in.gyr_rad_s[k];
    Prediction pr = predict(x, p, gyr, in.acc[k], dt, pn);
    x = pr.x;
    p = pr.p;
    if (!(dt > 0.0)) return;
    if (rest[k]) {
      // At rest the gyro sample measures the bias (z = w - b) and the velocity is zero.
      if (detail::allFinite(gyr)) updateBlock<2, 3>(x, p, Vec3(gyr - x.b), rest_gyr2);
      updateBlock<5, 2>(x, p, Eigen::Vector2d(-x.v), rest_vel2);
    } else {
      // In motion the velocity stays bounded: a weak zero-velocity pseudo-measurement.
      updateBlock<5, 2>(x, p, Eigen::Vector2d(-x.v), vel2 / dt);
    }
    p = 0.5 * (p + p.transpose()).eval();
  };

  Nominal x;
  x.q = levelledStart(detail::normalisedOr(q0_ES, Quat::Identity()), in);
  MatN p = MatN::Zero();
  p(0, 0) = p(1, 1) = kTiltSigmaInitRad * kTiltSigmaInitRad;
  for (int i = 2; i < 5; ++i) p(i, i) = std::pow(params.bias_sigma_init_deg_s * d2r, 2);
  p(5, 5) = p(6, 6) = kVelSigmaInit * kVelSigmaInit;

  // Forward pass storing only the state entering each block of kBlock samples: the backward
  // pass recomputes one block at a time into a small buffer. Storing every sample's covariance
  // instead would touch some 220 MB for an hour at 204.8 Hz, and first-touching fresh memory
  // costs more than running the filter twice.
  const std::size_t n_blocks = (n + kBlock - 1) / kBlock;
  std::vector<Nominal> block_x(n_blocks);
  std::vector<Packed> block_p(n_blocks);
  for (std::size_t k = 0; k < n; ++k) {
    if (k % kBlock == 0) {
      block_x[k / kBlock] = x;
      pack(p, block_p[k / kBlock]);
    }
    forward(x, p, k);
    if ((k + 1) % kProgressEvery == 0 && !report(k + 1)) return {};
  }

  // Backward Rauch-Tung-Striebel pass: x_s(k) = x(k) + P(k) F^T P-(k+1)^-1 (x_s(k+1) - x-(k+1)),
  // in error coordinates about the filtered state.
  out.resize(n);
  if (bias_out) bias_out->resize(n);
  std::vector<Nominal> xf(std::min(n, kBlock));
  std::vector<Packed> pf(std::min(n, kBlock));
  Nominal xs;
  std::size_t done = n;
  for (std::size_t c = n_blocks; c-- > 0;) {
    const std::size_t k0 = c * kBlock, k1 = std::min(n, k0 + kBlock);
    x = block_x[c];
    p = unpack(block_p[c]);
    for (std::size_t k = k0; k < k1; ++k) {
      forward(x, p, k);
      xf[k - k0] = x;
      pack(p, pf[k - k0]);
    }
    for (std::size_t kk = k1; kk-- > k0;) {
      const Nominal& xk = xf[kk - k0];
      if (kk == n - 1) {
        xs = xk;
      } else {
        const MatN pk = unpack(pf[kk - k0]);
        const double dt = detail::sanitiseDt(in.dt(kk + 1));
        const Prediction pr = predict(xk, pk, in.gyr_rad_s[kk + 1], in.acc[kk + 1], dt, pn);
        Quat dq = xs.q * pr.x.q.conjugate();
        if (dq.w() < 0.0) dq.coeffs() = -dq.coeffs();
        VecN d;
        d << 2.0 * dq.x(), 2.0 * dq.y(), xs.b - pr.x.b, xs.v - pr.x.v;
        const VecN corr = pk * (pr.f.transpose() * pr.p.llt().solve(d));
        xs = xk;
        inject(xs, corr);
      }
      out[kk] = xs.q;
      if (bias_out) (*bias_out)[kk] = xs.b;
      if (++done % kProgressEvery == 0 && !report(done)) return {};
    }
    done += k1 - k0;  // the recomputed forward samples of the block
  }
  if (progress) progress(3 * n, 3 * n);
  return out;
}

}  // namespace gimballab::core::filters
