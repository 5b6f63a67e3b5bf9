#pragma once
/// \file offline_smoother.hpp
/// Offline 6D orientation smoother ("smoother" in the registry; batch only): an error-state
/// Kalman filter on the inclination and the gyroscope bias runs forward over the whole
/// recording, then a Rauch-Tung-Striebel pass runs backward, so that every sample's estimate
/// uses the accelerometer, the rest phases and the bias information of the samples before and
/// after it (docs/ALGORITHMS.md, "Offline smoother").
///
/// Model (per sample k, sample time dt):
/// - nominal state: q_ES (orientation), b (gyro bias in S, rad/s) and v (horizontal velocity in
///   E, m/s); q_k = q_{k-1} exp(0.5 (w_k - b) dt), v_k = v_{k-1} + dt [R(q_k) a_k]_xy (the
///   specific force rotated into E; gravity is vertical and drops out);
/// - error state x = (th_x, th_y, db, dv): th is a rotation vector in the earth frame E,
///   q_true = exp(th) q (left error), horizontal only: the heading part is not measured and
///   does not feed back into the others; th_k = th_{k-1} - dt [R db]_xy + gyro noise, db a
///   random walk, dv_k = dv_{k-1} + dt a_z (th_y, -th_x) + acc noise (a tilt error leaks gravity
///   into the horizontal velocity);
/// - linear acceleration is not noise on a direction measurement but the derivative of a
///   velocity that stays bounded: in motion a weak zero-velocity pseudo-measurement (density
///   vel_noise); at rest (gyro and acc steady for rest_min_t, detected over the whole recording
///   with centred windows) a strong one, and the gyro sample measures the bias directly;
/// - disturbances: the acc noise density grows with | |a| - g | (doubled variance at
///   acc_disturbance), so shocks and vibration bursts count less.
#include <string>
#include <vector>

#include "core/filters/filter_common.hpp"

namespace gimballab::core::filters {

/// Tuning of the offline smoother. Noise densities are effective values: they include the
/// sensor noise and the model errors of hand-held motion (scale factors, misalignment).
struct SmootherParams {
  /// Gyroscope noise density driving the inclination error, deg/s/sqrt(Hz). Default 0.02.
  double gyr_noise_deg_s_rhz = 0.02;
  /// Accelerometer noise density driving the horizontal velocity, m/s^2/sqrt(Hz). Default 0.005.
  double acc_noise_m_s2_rhz = 0.005;
  /// Density of the zero-velocity pseudo-measurement in motion (how far the horizontal velocity
  /// strays from zero), m/s/sqrt(Hz). Default 0.02.
  double vel_noise_m_s_rhz = 0.02;
  /// Per-sample noise of the zero-velocity measurement at rest, m/s. Default 0.01.
  double rest_vel_noise_m_s = 0.01;
  /// | |a| - g | at which the accelerometer noise variance is doubled, m/s^2. Default 10.
  double acc_disturbance_m_s2 = 10.0;
  /// Gyroscope bias random walk, deg/s/sqrt(s). Default 0.0005.
  double bias_walk_deg_s_rs = 0.0005;
  /// Standard deviation of the initial bias, deg/s. Default 0.5.
  double bias_sigma_init_deg_s = 0.5;
  /// Per-sample noise of the gyro sample as a bias measurement at rest, deg/s. Default 0.2.
  double rest_gyr_noise_deg_s = 0.2;
  /// Minimum duration of rest, s. Default 1.5.
  double rest_min_t_s = 1.5;
  /// Rest threshold of the gyro deviation from its local mean, deg/s. Default 2.
  double rest_th_gyr_deg_s = 2.0;
  /// Rest threshold of the acc deviation from its local mean, m/s^2. Default 0.5.
  double rest_th_acc_m_s2 = 0.5;
  /// Problems of the parameters (empty when valid).
  std::vector<std::string> validate() const;
};

/// Rest flags of the whole recording: a sample is quiet when its gyro and acc deviate from
/// their centred 0.5 s means by less than the thresholds and the mean rate is below 2 deg/s;
/// runs of quiet samples lasting at least rest_min_t are rest.
std::vector<unsigned char> smootherRestFlags(const SmootherParams& p, const BatchInput& in);

/// Forward filter and backward RTS pass over the whole recording from q0_ES (its inclination is
/// replaced by the first usable acc sample's, its heading kept); one smoothed q_ES per sample.
/// The backward pass recomputes the forward filter block by block, so memory beyond the
/// output stays small. When `bias_out` is given it receives the smoothed bias per sample
/// (rad/s). `progress` counts 3 n steps. Empty when cancelled.
std::vector<Quat> smootherBatch(const SmootherParams& params, const BatchInput& in, const Quat& q0_ES,
                                const ProgressFn& progress = {}, std::vector<Vec3>* bias_out = nullptr);

}  // namespace gimballab::core::filters
