#include "core/filters/vqf.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>

namespace gimballab::core::filters {

namespace {

constexpr double kEps = std::numeric_limits<double>::epsilon();

/// Second-order Butterworth low-pass for time constant tau at sample time ts: cutoff
/// fc = sqrt(2) / (2 pi tau), bilinear transform with prewarping (paper eq. 6).
void butterworth(double tau, double ts, std::array<double, 3>& b, std::array<double, 2>& a) {
  const double fc = (std::sqrt(2.0) / (2.0 * math::kPi)) / tau;
  const double c = std::tan(math::kPi * fc * ts);
  const double d = c * c + std::sqrt(2.0) * c + 1.0;
  const double b0 = c * c / d;
  b = {b0, 2.0 * b0, b0};
  a = {2.0 * (c * c - 1.0) / d, (1.0 - std::sqrt(2.0) * c + c * c) / d};
}

/// One step of the mean-initialised low-pass over N channels (see VqfLowPassState).
template <int N>
inline void lowPass(const double* x, double* out, VqfLowPassState<N>& st, const std::array<double, 3>& b,
                    const std::array<double, 2>& a, double tau, double ts) {
  if (!st.running) {
    st.count += 1.0;
    for (int i = 0; i < N; ++i) {
      st.sum[i] += x[i];
      out[i] = st.sum[i] / st.count;
    }
    if (st.count * ts >= tau) {
      // Steady state for a constant input equal to the mean (y = x = mean).
      for (int i = 0; i < N; ++i) {
        st.z[2 * i] = out[i] * (1.0 - b[0]);
        st.z[2 * i + 1] = out[i] * (b[2] - a[1]);
      }
      st.running = true;
    }
    return;
  }
  for (int i = 0; i < N; ++i) {
    const double xi = x[i];
    const double y = b[0] * xi + st.z[2 * i];
    st.z[2 * i] = b[1] * xi - a[0] * y + st.z[2 * i + 1];
    st.z[2 * i + 1] = b[2] * xi - a[1] * y;
    out[i] = y;
  }
}

inline double clampAbs(double v, double lim) { return std::clamp(v, -lim, lim); }

// Small fixed-size products written out: Eigen leaves these out of line at -O2, and the call
// overhead is a large share of the bias update.
inline Vec3 mulVec(const Eigen::Matrix3d& a, const Vec3& v) {
  return Vec3(a(0, 0) * v.x() + a(0, 1) * v.y() + a(0, 2) * v.z(), a(1, 0) * v.x() + a(1, 1) * v.y() + a(1, 2) * v.z(),
              a(2, 0) * v.x() + a(2, 1) * v.y() + a(2, 2) * v.z());
}
/// a * b^T.
inline Eigen::Matrix3d mulTransposed(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  Eigen::Matrix3d m;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) m(i, j) = a(i, 0) * b(j, 0) + a(i, 1) * b(j, 1) + a(i, 2) * b(j, 2);
  return m;
}
/// a * b.
inline Eigen::Matrix3d mul(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  Eigen::Matrix3d m;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) m(i, j) = a(i, 0) * b(0, j) + a(i, 1) * b(1, j) + a(i, 2) * b(2, j);
  return m;
}

/// Rotation matrix of a unit quaternion (maps S into E for q_ES).
inline Eigen::Matrix3d rotMat(const Quat& q) {
  const double w = q.w(), x = q.x(), y = q.y(), z = q.z();
  Eigen::Matrix3d r;
  r << 1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),  //
      2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),   //
      2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y);
  return r;
}

}  // namespace

std::vector<std::string> VqfParams::validate() const {
  std::vector<std::string> p;
  detail::requirePositive(p, tau_acc_s, "tau_acc", "s");
  detail::requirePositive(p, bias_sigma_init_deg_s, "bias_sigma_init", "deg/s");
  detail::requirePositive(p, bias_forgetting_time_s, "bias_forgetting_time", "s");
  detail::requirePositive(p, bias_clip_deg_s, "bias_clip", "deg/s");
  detail::requirePositive(p, bias_sigma_motion_deg_s, "bias_sigma_motion", "deg/s");
  detail::requirePositive(p, bias_sigma_rest_deg_s, "bias_sigma_rest", "deg/s");
  detail::requirePositive(p, rest_filter_tau_s, "rest_filter_tau", "s");
  detail::requirePositive(p, rest_th_gyr_deg_s, "rest_th_gyr", "deg/s");
  detail::requirePositive(p, rest_th_acc_m_s2, "rest_th_acc", "m/s^2");
  detail::requireNonNegative(p, bias_vertical_forgetting_factor, "bias_vertical_forgetting_factor", "");
  detail::requireNonNegative(p, rest_min_t_s, "rest_min_t", "s");
  return p;
}

VqfCoefficients VqfCoefficients::compute(const VqfParams& p, double ts_s) {
  VqfCoefficients c;
  c.ts_s = ts_s;
  butterworth(p.tau_acc_s, ts_s, c.acc_lp_b, c.acc_lp_a);
  butterworth(p.rest_filter_tau_s, ts_s, c.rest_lp_b, c.rest_lp_a);
  const double s_init = p.bias_sigma_init_deg_s * 100.0;
  c.bias_p0 = s_init * s_init;
  // Process noise: the variance grows from 0 to (0.1 deg/s)^2 in bias_forgetting_time.
  c.bias_v = (0.1 * 100.0) * (0.1 * 100.0) * ts_s / p.bias_forgetting_time_s;
  // Measurement variances chosen so that the steady-state variance equals sigma^2.
  const double p_motion = (p.bias_sigma_motion_deg_s * 100.0) * (p.bias_sigma_motion_deg_s * 100.0);
  c.bias_motion_w = p_motion * p_motion / c.bias_v + p_motion;
  c.bias_vertical_w = c.bias_motion_w / std::max(p.bias_vertical_forgetting_factor, 1e-10);
  const double p_rest = (p.bias_sigma_rest_deg_s * 100.0) * (p.bias_sigma_rest_deg_s * 100.0);
  c.bias_rest_w = p_rest * p_rest / c.bias_v + p_rest;
  return c;
}

Vqf::Vqf(const VqfParams& params, double ts_s, const Quat& q0_ES) : m_params(params) {
  m_coeffs = VqfCoefficients::compute(m_params, (std::isfinite(ts_s) && ts_s > 0.0) ? ts_s : 0.01);
  reset(q0_ES);
}

void Vqf::reset(const Quat& q0_ES) {
  m_state = VqfState{};
  m_state.acc_quat = detail::normalisedOr(q0_ES, Quat::Identity());
  m_state.bias_p = Eigen::Matrix3d::Identity() * m_coeffs.bias_p0;
}

void Vqf::update(const Vec3& gyr_rad_s, const Vec3& acc_m_s2, double dt_s) {
  if (!std::isfinite(dt_s) || !(dt_s > 0.0)) {
    ++m_state.n_invalid_samples;
    return;
  }
  bool invalid = false;
  if (detail::allFinite(gyr_rad_s)) {
    updateGyr(gyr_rad_s, dt_s);
  } else {
    invalid = true;
  }
  if (detail::usableAcc(acc_m_s2)) {
    updateAcc(acc_m_s2, dt_s);
  } else {
    invalid = true;
  }
  if (invalid) ++m_state.n_invalid_samples;
}

void Vqf::updateGyr(const Vec3& gyr, double dt_s) {
  VqfState& s = m_state;
  const double ts = m_coeffs.ts_s;
  if (m_params.rest_bias_est) {
    lowPass<3>(gyr.data(), s.rest_last_gyr_lp.data(), s.rest_gyr_lp, m_coeffs.rest_lp_b, m_coeffs.rest_lp_a,
               m_params.rest_filter_tau_s, ts);
    s.rest_gyr_sq_dev = (gyr - s.rest_last_gyr_lp).squaredNorm();
    const double clip = m_params.bias_clip_deg_s * math::kRadPerDeg;
    const double th = m_params.rest_th_gyr_deg_s * math::kRadPerDeg;
    if (s.rest_gyr_sq_dev >= th * th || s.rest_last_gyr_lp.cwiseAbs().maxCoeff() > clip) {
      s.rest_t_s = 0.0;
      s.rest_detected = false;
    }
  }
  // Strapdown integration of the bias-corrected rate (paper eq. 4).
  const Vec3 w = gyr - s.bias_rad_s;
  if (w.squaredNorm() > kEps * kEps) {
    const Quat q = s.gyr_quat * detail::gyroStep(w, dt_s);
    s.gyr_quat = detail::normalisedOr(q, s.gyr_quat);
  }
}

void Vqf::updateAcc(const Vec3& acc, double dt_s) {
  VqfState& s = m_state;
  const double ts = m_coeffs.ts_s;
  s.last_acc_raw = acc;
  if (m_params.rest_bias_est) {
    lowPass<3>(acc.data(), s.rest_last_acc_lp.data(), s.rest_acc_lp, m_coeffs.rest_lp_b, m_coeffs.rest_lp_a,
               m_params.rest_filter_tau_s, ts);
    s.rest_acc_sq_dev = (acc - s.rest_last_acc_lp).squaredNorm();
    if (s.rest_acc_sq_dev >= m_params.rest_th_acc_m_s2 * m_params.rest_th_acc_m_s2) {
      s.rest_t_s = 0.0;
      s.rest_detected = false;
    } else {
      s.rest_t_s += dt_s;
      if (s.rest_t_s >= m_params.rest_min_t_s) s.rest_detected = true;
    }
  }

  // Low-pass filter the specific force in the almost inertial frame I (eqs. 5-7).
  const Vec3 acc_i = s.gyr_quat * acc;
  lowPass<3>(acc_i.data(), s.last_acc_lp.data(), s.acc_lp, m_coeffs.acc_lp_b, m_coeffs.acc_lp_a,
             m_params.tau_acc_s, ts);

  // Into the 6D earth frame, normalised.
  Vec3 a_e = s.acc_quat * s.last_acc_lp;
  const double n = a_e.norm();
  if (n >= kEps) a_e *= 1.0 / n;

  // Inclination correction: the smallest rotation that makes a_e vertical (eqs. 8-10).
  Quat corr;
  const double qw = std::sqrt(std::max(0.0, (a_e.z() + 1.0) * 0.5));
  if (qw > 1e-6) {
    const double h = 0.5 / qw;
    corr = Quat(qw, h * a_e.y(), -h * a_e.x(), 0.0);
  } else {
    // a_e within ~1e-4 deg of -Z: a 180 deg turn about X (any horizontal axis would do).
    corr = Quat(0.0, 1.0, 0.0, 0.0);
  }
  s.acc_quat = detail::normalisedOr(corr * s.acc_quat, s.acc_quat);
  s.last_acc_earth_z = a_e.z();

  if (m_params.motion_bias_est || m_params.rest_bias_est) updateBias(a_e);
}

void Vqf::updateBias(const Vec3& a_e) {
  VqfState& s = m_state;
  const VqfCoefficients& c = m_coeffs;
  const double ts = c.ts_s;
  const double clip = m_params.bias_clip_deg_s * math::kRadPerDeg;

  // R = R(q_ES) and the xy part of R b, both low-passed like the acc (paper Sec. 3.4): the
  // motion measurement compares the correction rate with the low-passed bias in E.
  Eigen::Matrix3d r = rotMat(s.acc_quat * s.gyr_quat);
  const Vec3 rb = mulVec(r, s.bias_rad_s);
  double bias_lp[2] = {rb.x(), rb.y()};
  lowPass<9>(r.data(), r.data(), s.motion_r_lp, c.acc_lp_b, c.acc_lp_a, m_params.tau_acc_s, ts);
  lowPass<2>(bias_lp, bias_lp, s.motion_bias_lp, c.acc_lp_b, c.acc_lp_a, m_params.tau_acc_s, ts);

  Vec3 e;
  Vec3 w;
  bool do_update = true;
  if (s.rest_detected && m_params.rest_bias_est) {
    e = s.rest_last_gyr_lp - s.bias_rad_s;
    r.setIdentity();
    w.setConstant(c.bias_rest_w);
  } else if (m_params.motion_bias_est) {
    const Vec3 rb_lp = mulVec(r, s.bias_rad_s);
    e = Vec3(-a_e.y() / ts + bias_lp[0] - rb_lp.x(), a_e.x() / ts + bias_lp[1] - rb_lp.y(), -rb_lp.z());
    w = Vec3(c.bias_motion_w, c.bias_motion_w, c.bias_vertical_w);
  } else {
    do_update = false;
  }

  // Kalman prediction: P += V on the diagonal, bounded by P0 (also without a measurement).
  for (int i = 0; i < 3; ++i)
    if (s.bias_p(i, i) < c.bias_p0) s.bias_p(i, i) += c.bias_v;
  if (!do_update) return;

  for (int i = 0; i < 3; ++i) e(i) = clampAbs(e(i), clip);
  // K = P R^T (W + R P R^T)^-1; b += K e; P -= K R P. Written out with the symmetry of P and
  // of S = W + R P R^T (half the multiplications of general 3x3 products).
  Eigen::Matrix3d& p = s.bias_p;
  const Eigen::Matrix3d m = mulTransposed(p, r);  // M = P R^T
  const double s00 = r.row(0).dot(m.col(0)) + w(0), s01 = r.row(0).dot(m.col(1)), s02 = r.row(0).dot(m.col(2));
  const double s11 = r.row(1).dot(m.col(1)) + w(1), s12 = r.row(1).dot(m.col(2));
  const double s22 = r.row(2).dot(m.col(2)) + w(2);
  const double c00 = s11 * s22 - s12 * s12, c01 = s02 * s12 - s01 * s22, c02 = s01 * s12 - s02 * s11;
  const double c11 = s00 * s22 - s02 * s02, c12 = s01 * s02 - s00 * s12, c22 = s00 * s11 - s01 * s01;
  const double det = s00 * c00 + s01 * c01 + s02 * c02;
  if (!(std::abs(det) > kEps) || !std::isfinite(det)) return;
  const double id = 1.0 / det;
  Eigen::Matrix3d si;
  si << c00 * id, c01 * id, c02 * id, c01 * id, c11 * id, c12 * id, c02 * id, c12 * id, c22 * id;
  const Eigen::Matrix3d k = mul(m, si);
  s.bias_rad_s += mulVec(k, e);
  // P -= K M^T (= K R P, symmetric): six entries.
  const double d00 = k.row(0).dot(m.row(0)), d01 = k.row(0).dot(m.row(1)), d02 = k.row(0).dot(m.row(2));
  const double d11 = k.row(1).dot(m.row(1)), d12 = k.row(1).dot(m.row(2)), d22 = k.row(2).dot(m.row(2));
  p(0, 0) -= d00;
  p(1, 1) -= d11;
  p(2, 2) -= d22;
  p(0, 1) -= d01;
  p(1, 0) = p(0, 1);
  p(0, 2) -= d02;
  p(2, 0) = p(0, 2);
  p(1, 2) -= d12;
  p(2, 1) = p(1, 2);
  for (int i = 0; i < 3; ++i) s.bias_rad_s(i) = clampAbs(s.bias_rad_s(i), clip);
}

double Vqf::lastAccCorrectionRate_rad_s() const {
  return std::acos(std::clamp(m_state.last_acc_earth_z, -1.0, 1.0)) / m_coeffs.ts_s;
}

FilterDiagnostics Vqf::diagnostics() const {
  FilterDiagnostics d;
  if (m_state.last_acc_raw.squaredNorm() > 0.0)
    d.acc_error_rad = detail::accErrorAngle(m_state.last_acc_raw.normalized(), q_ES());
  d.has_bias = m_params.motion_bias_est || m_params.rest_bias_est;
  d.bias_rad_s = m_state.bias_rad_s;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(m_state.bias_p, Eigen::EigenvaluesOnly);
  const double lmax = std::max(0.0, es.eigenvalues().maxCoeff());
  d.bias_sigma_rad_s = std::sqrt(lmax) / 100.0 * math::kRadPerDeg;
  d.has_rest = m_params.rest_bias_est;
  d.rest_detected = m_state.rest_detected;
  d.n_invalid_samples = m_state.n_invalid_samples;
  return d;
}

std::vector<Quat> vqfBatch(const VqfParams& params, const BatchInput& in, const Quat& q0_ES,
                           const ProgressFn& progress) {
  Vqf f(params, in.nominalDt(), q0_ES);
  std::vector<Quat> out;
  if (!runBatchLoop(f, in, out, progress)) out.clear();
  return out;
}

std::vector<Quat> vqfOfflineBatch(const VqfParams& params, const BatchInput& in, const Quat& q0_ES,
                                  const ProgressFn& progress) {
  const std::size_t n = std::min(in.gyr_rad_s.size(), in.acc.size());
  const double ts = in.nominalDt();
  auto report = [&](std::size_t done) { return !progress || progress(done, 3 * n); };
  // Passes 1 and 2: the online filter forward, and again from its initial state over the
  // reversed recording with the rate negated (which estimates minus the bias). Each records
  // its bias estimate and the inverse of its covariance after every sample.
  std::vector<Vec3> bias_f(n), bias_b(n);
  std::vector<Eigen::Matrix3d> info_f(n), info_b(n);
  const auto inverse = [](const Eigen::Matrix3d& p) -> Eigen::Matrix3d {
    const double det = p.determinant();
    if (!(std::abs(det) > kEps) || !std::isfinite(det)) return Eigen::Matrix3d::Zero();
    return p.inverse();
  };
  {
    Vqf f(params, ts, Quat::Identity());
    for (std::size_t i = 0; i < n; ++i) {
      f.update(in.gyr_rad_s[i], in.acc[i], in.dt(i));
      bias_f[i] = f.state().bias_rad_s;
      info_f[i] = inverse(f.state().bias_p);
      if ((i + 1) % kProgressEvery == 0 && !report(i + 1)) return {};
    }
  }
  {
    Vqf b(params, ts, Quat::Identity());
    for (std::size_t k = 0; k < n; ++k) {
      const std::size_t i = n - 1 - k;
      // Read backwards, sample i comes dt(i + 1) after sample i + 1.
      b.update(-in.gyr_rad_s[i], in.acc[i], in.dt(i + 1 < n ? i + 1 : i));
      bias_b[i] = b.state().bias_rad_s;
      info_b[i] = inverse(b.state().bias_p);
      if ((n + k + 1) % kProgressEvery == 0 && !report(n + k + 1)) return {};
    }
  }
  // Pass 3: strapdown integration of the rate minus the fused bias, b = (W_f + W_b)^-1
  // (W_f b_f - W_b b_b) with W the inverse covariances; the specific force in that almost
  // inertial frame.
  std::vector<Quat> q_gyr(n);
  std::vector<Vec3> acc_i(n);
  std::vector<char> acc_ok(n);
  Quat q = detail::normalisedOr(q0_ES, Quat::Identity());
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Matrix3d w = info_f[i] + info_b[i];
    Vec3 bias = bias_f[i];
    if (const double det = w.determinant(); std::abs(det) > kEps && std::isfinite(det))
      bias = w.inverse() * (info_f[i] * bias_f[i] - info_b[i] * bias_b[i]);
    const Vec3 g = detail::allFinite(in.gyr_rad_s[i]) ? Vec3(in.gyr_rad_s[i] - bias) : Vec3::Zero();
    const double dt = detail::sanitiseDt(in.dt(i));
    if (g.squaredNorm() > kEps * kEps && dt > 0.0) q = detail::normalisedOr(q * detail::gyroStep(g, dt), q);
    q_gyr[i] = q;
    acc_ok[i] = detail::usableAcc(in.acc[i]) ? 1 : 0;
    acc_i[i] = acc_ok[i] ? Vec3(q * in.acc[i]) : Vec3::Zero();
    if ((2 * n + i + 1) % kProgressEvery == 0 && !report(2 * n + i + 1)) return {};
  }
  // Zero-phase low-pass of the specific force in I: the mean-initialised Butterworth forward,
  // then backward from the steady state of its last output. An unusable sample takes the
  // previous output and leaves the filter as it is.
  const VqfCoefficients c = VqfCoefficients::compute(params, ts);
  {
    VqfLowPassState<3> st;
    Vec3 last = Vec3::Zero();
    bool any = false;
    for (std::size_t i = 0; i < n; ++i) {
      if (!acc_ok[i]) {
        acc_i[i] = last;
        continue;
      }
      Vec3 y;
      lowPass<3>(acc_i[i].data(), y.data(), st, c.acc_lp_b, c.acc_lp_a, params.tau_acc_s, ts);
      acc_i[i] = last = y;
      any = true;
    }
    if (any && n > 0) {
      const auto& b = c.acc_lp_b;
      const auto& a = c.acc_lp_a;
      std::array<double, 3> z0{}, z1{};
      for (int k = 0; k < 3; ++k) {
        z0[k] = last(k) * (1.0 - b[0]);
        z1[k] = last(k) * (b[2] - a[1]);
      }
      for (std::size_t j = 0; j < n; ++j) {
        const std::size_t i = n - 1 - j;
        if (!acc_ok[i]) {
          acc_i[i] = last;
          continue;
        }
        for (int k = 0; k < 3; ++k) {
          const double x = acc_i[i](k);
          const double y = b[0] * x + z0[k];
          z0[k] = b[1] * x - a[0] * y + z1[k];
          z1[k] = b[2] * x - a[1] * y;
          acc_i[i](k) = y;
        }
        last = acc_i[i];
      }
    }
  }
  // Inclination: each sample's filtered specific force turned vertical by the smallest
  // rotation, applied on top of the previous ones (no gain: the zero-phase filter did the
  // smoothing).
  std::vector<Quat> out(n);
  Quat q_acc = Quat::Identity();
  for (std::size_t i = 0; i < n; ++i) {
    Vec3 e = q_acc * acc_i[i];
    const double nrm = e.norm();
    if (nrm > kEps && std::isfinite(nrm)) {
      e /= nrm;
      const double qw = std::sqrt(std::max(0.0, (e.z() + 1.0) * 0.5));
      Quat corr;
      if (qw > 1e-6) {
        const double h = 0.5 / qw;
        corr = Quat(qw, h * e.y(), -h * e.x(), 0.0);
      } else {
        corr = Quat(0.0, 1.0, 0.0, 0.0);
      }
      q_acc = detail::normalisedOr(corr * q_acc, q_acc);
    }
    out[i] = detail::normalisedOr(q_acc * q_gyr[i], q_gyr[i]);
  }
  if (progress) progress(3 * n, 3 * n);
  return out;
}

}  // namespace gimballab::core::filters
