#pragma once
/// \file vqf.hpp
/// VQF-class 6D orientation filter, implemented from D. Laidig and T. Seel, "VQF: Highly
/// accurate IMU orientation estimation with bias estimation and magnetic disturbance
/// rejection", Information Fusion 91 (2023) 187-204, arXiv:2203.17024 (magnetometer part
/// omitted: 6D only).
///
/// Structure (paper Sec. 3, Fig. 3):
/// - gyroscope strapdown integration of the bias-corrected rate into q_gyr, which maps S into
///   an "almost inertial" frame I (eq. 4);
/// - the accelerometer is rotated into I and low-pass filtered there with a second-order
///   Butterworth filter of time constant tau_acc (eqs. 5-7), so that the filtered specific force
///   is the direction of gravity in I even during motion; the first samples (up to tau_acc)
///   are averaged to initialise the filter;
/// - the filtered direction, brought into the earth frame by the inclination correction q_acc,
///   yields a correction about a horizontal axis that makes it vertical (eqs. 8-10);
///   q_ES = q_acc * q_gyr;
/// - rest detection (Sec. 3.3): gyro and acc low-pass filtered with rest_filter_tau, rest when
///   the deviations of the raw samples from them stay below rest_th_gyr / rest_th_acc (and the
///   filtered rate below bias_clip) for rest_min_t;
/// - gyroscope bias estimation by a Kalman filter on the bias (Sec. 3.4): at rest the filtered
///   rate is measured directly; in motion the horizontal inclination-correction rate in the
///   earth frame is the measurement (vertical bias is only forgotten slowly). Covariances are
///   kept in (0.01 deg/s)^2 units.
#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "core/filters/filter_common.hpp"

namespace gimballab::core::filters {

/// Tuning of the VQF filter. Defaults are the published defaults of the paper (Table 1 and the
/// reference implementation).
struct VqfParams {
  /// Accelerometer low-pass time constant tau_acc, s (trust in acc vs gyro). Default: 3.
  double tau_acc_s = 3.0;
  /// Bias estimation from the motion inclination correction. Default: on.
  bool motion_bias_est = true;
  /// Bias estimation during detected rest. Default: on.
  bool rest_bias_est = true;
  /// Standard deviation of the initial bias estimate, deg/s. Default: 0.5.
  double bias_sigma_init_deg_s = 0.5;
  /// Time in which the bias variance grows from 0 to (0.1 deg/s)^2, s. Default: 100.
  double bias_forgetting_time_s = 100.0;
  /// Largest bias magnitude per axis, deg/s (also clips each Kalman innovation). Default: 2.
  double bias_clip_deg_s = 2.0;
  /// Measurement standard deviation of the motion bias update, deg/s. Default: 0.1.
  double bias_sigma_motion_deg_s = 0.1;
  /// Forgetting factor of the vertical bias component in motion (relative to horizontal,
  /// unitless). Default: 0.0001.
  double bias_vertical_forgetting_factor = 0.0001;
  /// Measurement standard deviation of the rest bias update, deg/s. Default: 0.03.
  double bias_sigma_rest_deg_s = 0.03;
  /// Minimum duration of rest before it is detected, s. Default: 1.5.
  double rest_min_t_s = 1.5;
  /// Time constant of the rest-detection low-pass filters, s. Default: 0.5.
  double rest_filter_tau_s = 0.5;
  /// Rest threshold of the gyro deviation from its low-pass, deg/s. Default: 2.
  double rest_th_gyr_deg_s = 2.0;
  /// Rest threshold of the acc deviation from its low-pass, m/s^2 (this one threshold needs
  /// acc in m/s^2). Default: 0.5.
  double rest_th_acc_m_s2 = 0.5;
  /// Problems of the parameters (empty when valid).
  std::vector<std::string> validate() const;
};

/// Coefficients derived from the params and the filter's nominal sample time (fixed for the
/// filter's life, as in the original VQF).
struct VqfCoefficients {
  double ts_s = 0.0;                   ///< sample time the coefficients are for, s
  std::array<double, 3> acc_lp_b{};    ///< Butterworth b0..b2 for tau_acc
  std::array<double, 2> acc_lp_a{};    ///< Butterworth a1, a2 for tau_acc (a0 = 1)
  std::array<double, 3> rest_lp_b{};   ///< Butterworth b for rest_filter_tau
  std::array<double, 2> rest_lp_a{};   ///< Butterworth a for rest_filter_tau
  double bias_p0 = 0.0;                ///< initial / largest bias variance, (0.01 deg/s)^2
  double bias_v = 0.0;                 ///< bias process noise per sample, (0.01 deg/s)^2
  double bias_motion_w = 0.0;          ///< motion measurement variance (horizontal)
  double bias_vertical_w = 0.0;        ///< motion measurement variance (vertical)
  double bias_rest_w = 0.0;            ///< rest measurement variance
  /// Coefficients of `p` at sample time ts_s (> 0).
  static VqfCoefficients compute(const VqfParams& p, double ts_s);
};

/// State of one mean-initialised second-order low-pass over N channels: during the first
/// tau seconds it outputs the running mean, then it switches to the Butterworth recursion
/// (direct form II transposed) started in steady state at that mean.
template <int N>
struct VqfLowPassState {
  std::array<double, 2 * N> z{};  ///< filter delay states, two per channel
  std::array<double, N> sum{};    ///< running sum during initialisation
  double count = 0.0;             ///< samples seen during initialisation
  bool running = false;           ///< initialisation finished
};

/// Complete state of a VQF filter (copyable; setState() resumes with identical output).
struct VqfState {
  Quat gyr_quat = Quat::Identity();  ///< q_IS: strapdown integration, S -> almost inertial I
  Quat acc_quat = Quat::Identity();  ///< q_EI: inclination correction, I -> E
  Vec3 bias_rad_s = Vec3::Zero();    ///< gyroscope bias estimate in S, rad/s
  Eigen::Matrix3d bias_p = Eigen::Matrix3d::Zero();  ///< bias covariance, (0.01 deg/s)^2
  Vec3 last_acc_lp = Vec3::Zero();   ///< low-passed acc in I
  VqfLowPassState<3> acc_lp;         ///< acc low-pass in I
  VqfLowPassState<9> motion_r_lp;    ///< low-pass of R(q_ES) for the motion bias update
  VqfLowPassState<2> motion_bias_lp; ///< low-pass of (R b)_xy for the motion bias update
  bool rest_detected = false;        ///< rest detected
  double rest_t_s = 0.0;             ///< time the rest conditions have held, s
  Vec3 rest_last_gyr_lp = Vec3::Zero();  ///< low-passed gyro for rest detection, rad/s
  VqfLowPassState<3> rest_gyr_lp;
  Vec3 rest_last_acc_lp = Vec3::Zero();  ///< low-passed acc for rest detection
  VqfLowPassState<3> rest_acc_lp;
  double rest_gyr_sq_dev = 0.0;      ///< last squared gyro deviation, (rad/s)^2
  double rest_acc_sq_dev = 0.0;      ///< last squared acc deviation, (m/s^2)^2
  double last_acc_earth_z = 1.0;     ///< z of the normalised filtered acc in E before correction
  Vec3 last_acc_raw = Vec3::Zero();  ///< last usable accelerometer sample in S (diagnostics)
  std::size_t n_invalid_samples = 0; ///< samples with unusable gyr, acc or dt
};

/// Streaming VQF (6D).
class Vqf {
 public:
  /// Filter for sample time ts_s (> 0; a non-positive value is replaced by 0.01 s and should
  /// be caught by the caller) starting at q0_ES (all of q0 goes into the inclination part).
  explicit Vqf(const VqfParams& params = {}, double ts_s = 0.01, const Quat& q0_ES = Quat::Identity());

  /// One sample: gyr rad/s (S), acc m/s^2 (S), dt s (the time since the previous sample).
  /// The coefficients stay those of the nominal sample time; a dt that differs (a jittery
  /// clock, a gap) integrates the gyro over dt (the sample scaled by dt / Ts, as the VQF
  /// authors recommend for a varying interval) and adds dt to the rest timer, while the
  /// low-pass and bias filters take one nominal step (docs/ALGORITHMS.md, "Time stamps").
  /// Non-finite gyr skips the gyro part, unusable acc (zero, NaN, Inf) the acc part, an
  /// invalid dt the whole sample; the estimate never becomes NaN.
  void update(const Vec3& gyr_rad_s, const Vec3& acc_m_s2, double dt_s);

  /// Current estimate q_ES = q_acc * q_gyr.
  Quat q_ES() const { return m_state.acc_quat * m_state.gyr_quat; }
  /// Restarts from q0_ES (bias and rest detection reset).
  void reset(const Quat& q0_ES);
  /// acc error, bias estimate and its sigma, rest flag, invalid-sample count.
  FilterDiagnostics diagnostics() const;
  /// Inclination-correction rate of the last acc update, rad/s (paper: "correction rate").
  double lastAccCorrectionRate_rad_s() const;
  const VqfState& state() const { return m_state; }
  void setState(const VqfState& s) { m_state = s; }
  const VqfParams& params() const { return m_params; }
  const VqfCoefficients& coefficients() const { return m_coeffs; }

 private:
  void updateGyr(const Vec3& gyr, double dt_s);
  void updateAcc(const Vec3& acc, double dt_s);
  void updateBias(const Vec3& acc_earth_unit);

  VqfParams m_params;
  VqfCoefficients m_coeffs;
  VqfState m_state;
};

/// Batch run (coefficients for in.nominalDt()); identical to Vqf::update on each sample.
/// Empty when cancelled.
std::vector<Quat> vqfBatch(const VqfParams& params, const BatchInput& in, const Quat& q0_ES,
                           const ProgressFn& progress = {});

/// Offline VQF, as the VQF authors' offlineVQF computes it (6D): the online filter runs forward
/// and, from its initial state, over the time-reversed recording (rate negated); per sample
/// the two bias estimates are fused by their inverse covariances; the orientation is then the
/// strapdown integration of the rate minus that bias, with the specific force in that almost
/// inertial frame low-passed forward and backward (zero phase, tau_acc) and turned vertical at
/// every sample by the smallest rotation. Uses the whole recording; not streamable. The heading
/// starts at q0_ES's (the inclination does not depend on q0_ES).
std::vector<Quat> vqfOfflineBatch(const VqfParams& params, const BatchInput& in, const Quat& q0_ES,
                                  const ProgressFn& progress = {});

}  // namespace gimballab::core::filters
