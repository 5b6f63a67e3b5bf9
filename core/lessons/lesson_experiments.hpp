#pragma once
/// \file lesson_experiments.hpp
/// The computations behind the lessons' live experiments (lesson.hpp), Qt-free so that they
/// run headless and in tests: the readouts of a gimbal pose, a drift run of the filters on a
/// simulated sensor with a gyro bias and noise, a Ferraris calibration of a sensor with
/// injected errors, and the 18 deg method against defined steps on a gimbal with construction
/// errors. Each uses the simulator (core/gimbal, core/protocols) and the filter registry.
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/gimbal/gimbal_model.hpp"
#include "core/lessons/lesson.hpp"
#include "core/math/rotation.hpp"
#include "core/result.hpp"
#include "core/result_table.hpp"

namespace gimballab::core::lessons {

/// Everything the representation, gimbal-lock and sensor-view slides show for a set of dials.
struct PoseReadout {
  math::Quat q_ES;          ///< orientation of the sensor in the earth frame
  Eigen::Matrix3d R_ES;     ///< the same as a rotation matrix (columns: sensor axes in E)
  math::EulerZyxDeg euler;  ///< ZYX Euler angles (yaw, pitch, roll), deg
  double lock_margin_deg =
      90.0;  ///< angle between the inner and the bearing axes (0 = gimbal lock)
  double euler_margin_deg = 90.0;  ///< 90 deg - |pitch| (0 = the Euler singularity)
  Eigen::Vector3d acc_m_s2;        ///< what an ideal accelerometer reads at rest (gravity in S)
  double tilt_deg = 0.0;           ///< inclination of Z_S from the vertical, what the acc can tell
  std::string up;                  ///< sensor axis pointing up ("+Z", ...)
};
PoseReadout poseReadout(const gimbal::DialAngles& d, const gimbal::GimbalErrors& errors = {});
/// What an ideal gyroscope reads while one joint turns at `rate_dps` from the dials `d`: the
/// joint's axis in the sensor frame times the rate, deg/s.
Eigen::Vector3d gyroReading(const gimbal::DialAngles& d, gimbal::Joint joint, double rate_dps);

/// The drift experiment: the gimbal turns by hand (outer, inner and bearing turns with holds)
/// for `duration_s` while a simulated sensor with a gyro bias and white noise records it; each
/// filter estimates the orientation and its inclination error against the truth is tracked.
struct DriftRun {
  std::vector<double> t_s;                               ///< times of the error samples (10 Hz)
  std::vector<std::string> filters;                      ///< in order
  std::map<std::string, std::vector<double>> error_deg;  ///< inclination error per filter
  std::map<std::string, double> final_deg;               ///< mean error over the last 10 %
  /// The hand motion at the error samples' times: the dials, the true orientation and each
  /// filter's estimate (what a player draws as the gimbal and the filters' ghosts).
  std::vector<gimbal::DialAngles> dials;
  std::vector<math::Quat> true_q_ES;
  std::map<std::string, std::vector<math::Quat>> q_ES;
};
/// `params`: experimentParams(Drift) names; `filters` default gyro, madgwick, mahony, vqf.
Result<DriftRun> runDrift(const std::map<std::string, double>& params, uint64_t seed = 1,
                          const std::vector<std::string>& filters = {"gyro", "madgwick", "mahony",
                                                                     "vqf"});

/// Where the gimbal is for one step of a protocol: its dials and, for a turn, the joint and its
/// dial travel.
struct StepPose {
  gimbal::DialAngles dials;
  std::optional<gimbal::Joint> joint;
  double angle_deg = 0.0;
};

/// The Ferraris experiment: a simulated ferraris-gimbal session (poses and turns) of a sensor
/// with the injected errors, beside the same session of an ideal sensor, and its calibration.
struct FerrarisRun {
  ResultTable readings;         ///< per step: what an ideal and the erroneous sensor read
  std::vector<StepPose> poses;  ///< the gimbal at each row of `readings`
  ResultTable recovered;        ///< injected against calibrated errors
  double session_s = 0.0;       ///< length of the simulated session, s
  std::string grade;            ///< grade of the calibration
};
Result<FerrarisRun> runFerraris(const std::map<std::string, double>& params, uint64_t seed = 1);

/// `errors` with every angle (tilts, zero offsets, wobble amplitude, mounting) times `factor`;
/// the wobble's phase stays.
gimbal::GimbalErrors scaledErrors(gimbal::GimbalErrors errors, double factor);

/// The steps experiment: steps18-pitch and defined-steps-pitch on an ideal gimbal and on one
/// with `gimbal_error` x typical construction errors, evaluated with madgwick: the RMSE each
/// method reports, and how much of it the gimbal made.
struct StepsRun {
  ResultTable table;            ///< protocol, gimbal, RMSE pitch, worst error
  gimbal::GimbalErrors gimbal;  ///< the construction errors of the gimbal "with errors"
  std::map<std::string, double> rmse_ideal_deg, rmse_errors_deg;  ///< by protocol
};
Result<StepsRun> runSteps(const std::map<std::string, double>& params, uint64_t seed = 1);

}  // namespace gimballab::core::lessons
