#pragma once
/// \file imu_simulator.hpp
/// Samples a motion timeline through the gimbal model and the IMU error model into a Recording
/// with ground truth. The sensor sits at the centre of rotation, so it feels gravity only:
/// acc_true_S = q_ES* (0, 0, g) q_ES. The true rate of sample k is the mean rate over the
/// preceding sample interval, gyr_k = log(q_{k-1}* q_k) * fs, so integrating the ideal gyro with
/// q_k = q_{k-1} exp(gyr_k / fs) reproduces the true orientation exactly.
#include <cstdint>

#include "core/gimbal/gimbal_model.hpp"
#include "core/gimbal/imu_model.hpp"
#include "core/gimbal/motion_timeline.hpp"
#include "core/recording.hpp"

namespace gimballab::core::gimbal {

/// Settings of one simulated recording.
struct SimulationParams {
  double rate_hz = 204.8;                      ///< sampling rate, Hz. Default 204.8 (NilsPod).
  double gravity_m_s2 = math::kGravity_m_s2;   ///< local gravity, m/s^2. Default 9.81.
  uint64_t seed = 1;                           ///< noise seed. Default 1.
  ImuErrors imu;                               ///< sensor errors. Default ideal.
  GimbalErrors gimbal;                         ///< construction errors. Default ideal.
  std::string sensor_id = "sim0";              ///< sensor id written into the recording
};

/// Samples `timeline` at params.rate_hz from t = 0 to its end (inclusive of the last full
/// sample). Result: format "simulated", acc m/s^2, gyr rad/s, true_q_ES per sample.
Recording simulateRecording(const MotionTimeline& timeline, const SimulationParams& params);

/// Sample index of time t at rate fs (rounded up: the first sample at or after t).
std::size_t sampleAtOrAfter(double t_s, double rate_hz);

}  // namespace gimballab::core::gimbal
