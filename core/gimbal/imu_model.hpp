#pragma once
/// \file imu_model.hpp
/// Error model of a MEMS IMU (BMI160-like, as in the NilsPod), in the imucal / Ferraris form:
///   acc_meas = K_a R_a acc_true + b_a + acc_bias_walk + noise
///   gyr_meas = K_g R_g gyr_true + K_ga acc_true + b_g + bias_walk + noise
/// then quantised to 16 bit and saturated at the ranges. acc in m/s^2, gyr in deg/s in the
/// parameters (as imucal writes them); K diagonal scale, R misalignment with unit-norm rows.
#include <Eigen/Core>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <random>
#include <vector>

#include "core/result.hpp"

namespace gimballab::core::gimbal {

/// All error parameters of the simulated IMU. Defaults: an ideal sensor.
struct ImuErrors {
  Eigen::Matrix3d K_a = Eigen::Matrix3d::Identity();  ///< acc scale (diagonal), 1
  Eigen::Matrix3d R_a = Eigen::Matrix3d::Identity();  ///< acc misalignment, unit-norm rows
  Eigen::Vector3d b_a = Eigen::Vector3d::Zero();      ///< acc bias, m/s^2
  Eigen::Matrix3d K_g = Eigen::Matrix3d::Identity();  ///< gyro scale (diagonal), 1
  Eigen::Matrix3d R_g = Eigen::Matrix3d::Identity();  ///< gyro misalignment, unit-norm rows
  Eigen::Matrix3d K_ga = Eigen::Matrix3d::Zero();     ///< gyro g-sensitivity, (deg/s)/(m/s^2)
  Eigen::Vector3d b_g = Eigen::Vector3d::Zero();      ///< gyro bias at t = 0, deg/s
  double acc_noise_ug_rtHz = 0.0;    ///< acc white noise density, ug/sqrt(Hz). BMI160: 180
  double gyr_noise_dps_rtHz = 0.0;   ///< gyro white noise density, (deg/s)/sqrt(Hz). BMI160: 0.007
  double gyr_bias_walk_dps_rts = 0.0;  ///< gyro bias random walk, (deg/s)/sqrt(s)
  /// acc bias random walk, (m/s^2)/sqrt(s): each sample adds a N(0, walk^2 / rate_hz) step to
  /// the acc bias. Default 0 (also in typical()).
  double acc_bias_walk_m_s2_rts = 0.0;
  bool quantise = false;             ///< round to 16-bit LSB and saturate at the ranges
  double acc_range_g = 16.0;         ///< +- range, g (LSB = range * 9.81 / 32768 m/s^2)
  double gyr_range_dps = 2000.0;     ///< +- range, deg/s (LSB = range / 32768 deg/s)

  /// Problems: non-finite entries, K not positive diagonal, R rows not unit norm, negative noise.
  std::vector<std::string> validate() const;
  /// An ideal IMU: no errors, no noise, no quantisation.
  static ImuErrors none() { return {}; }
  /// Errors of the size seen in real NilsPod calibrations (docs/DOMAIN.md, "Typical sensor
  /// errors"), BMI160 datasheet noise and 16-bit quantisation; drawn from `seed`.
  static ImuErrors typical(uint64_t seed);
  /// imucal-like JSON (K_a, R_a, b_a, K_g, R_g, K_ga, b_g as nested lists) plus noise fields.
  nlohmann::json toJson() const;
  static Result<ImuErrors> fromJson(const nlohmann::json& j, const std::string& where);
};

/// Applies ImuErrors to true specific force / angular rate, sample by sample, deterministically
/// for a given seed.
class ImuSensorModel {
 public:
  ImuSensorModel(const ImuErrors& errors, double rate_hz, uint64_t seed);
  /// One sample: true acc (m/s^2) and gyro (rad/s) in the sensor frame -> measured acc (m/s^2)
  /// and gyro (rad/s), factory-scaled units.
  void measure(const Eigen::Vector3d& acc_true_m_s2, const Eigen::Vector3d& gyr_true_rad_s,
               Eigen::Vector3d& acc_m_s2, Eigen::Vector3d& gyr_rad_s);

 private:
  ImuErrors m_e;
  Eigen::Matrix3d m_accMatrix, m_gyrMatrix;
  double m_accSigma = 0.0, m_gyrSigma = 0.0, m_walkSigma = 0.0, m_accWalkSigma = 0.0;
  Eigen::Vector3d m_biasWalk = Eigen::Vector3d::Zero();
  Eigen::Vector3d m_accBiasWalk = Eigen::Vector3d::Zero();
  std::mt19937_64 m_rng;
  std::normal_distribution<double> m_normal{0.0, 1.0};
};

}  // namespace gimballab::core::gimbal
