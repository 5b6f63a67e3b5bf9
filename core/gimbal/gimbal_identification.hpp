#pragma once
/// \file gimbal_identification.hpp
/// Gimbal self-calibration (docs/ALGORITHMS.md, "Gimbal self-calibration"): the construction
/// errors of GimbalErrors estimated from what a sensor on the gimbal measures, by weighted
/// Levenberg-Marquardt over two kinds of observations:
/// - gravity: the direction of the mean accelerometer reading of a hold at known dials, i.e. the
///   up direction in the sensor frame, q_ES(dials)^-1 * Z_E;
/// - joint axes: the principal direction of the angular velocity while one joint turns alone,
///   i.e. that joint's axis in the sensor frame, q_ES(dials)^-1 * axis_E.
/// Both are unit vectors; each gives two residuals (the components of the predicted vector
/// across the measured one, radians) weighted by the standard error of the measurement.
///
/// Identifiability: the sensor-frame data do not change under a turn of the whole gimbal about
/// the vertical, and several GimbalErrors parameters are exact substitutes for others (a dial
/// zero offset is a rotation of the next stage, the bearing wobble is a tilt of the whole
/// chain). The Jacobian of all parameters at the ideal gimbal shows these as its null space;
/// the parameters that span it are held at 0 in a fixed order of preference (bearing zero,
/// wobble, inner zero, outer zero, outer tilt about Z, ...) and reported as not identifiable.
/// The others are estimated: they are the parameters of the gimbal that, with the
/// not-identifiable ones at 0, makes the same sensor orientations as the real one (up to a
/// turn about the vertical), so the reference orientations they give are the real ones.
#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/gimbal/gimbal_model.hpp"
#include "core/result.hpp"

namespace gimballab::core::gimbal {

/// The gravity direction measured during one hold.
struct GravityObservation {
  DialAngles dials;              ///< dial readings of the hold, deg
  Vec3 up_S = Vec3::UnitZ();     ///< measured up direction in the sensor frame (unit)
  double sigma_rad = 1e-4;       ///< standard error of each cross component, rad (>= 0; floored)
  std::string where;             ///< source, e.g. "file.csv step 'pose_03'"
};

/// The axis of one joint measured while it turned alone.
struct AxisObservation {
  Joint joint = Joint::Inner;    ///< the joint that turned
  DialAngles dials;              ///< dials at the start of the turn, deg
  /// Measured joint axis in the sensor frame (unit), oriented like the model's axis: a positive
  /// dial turn is a right-handed rotation about -axis_S.
  Vec3 axis_S = Vec3::UnitZ();
  double sigma_rad = 1e-4;       ///< standard error of each cross component, rad (>= 0; floored)
  std::string where;             ///< source
};

/// All observations of one identification (one or more recordings).
struct IdentificationData {
  std::vector<GravityObservation> gravity;
  std::vector<AxisObservation> axes;
};

/// The keys of GimbalErrors::toJson, in the order the estimator uses.
const std::vector<std::string>& gimbalErrorKeys();

/// Settings of identifyGimbal().
struct IdentificationOptions {
  int max_iterations = 50;          ///< Levenberg-Marquardt iterations. Default 50.
  double tolerance_deg = 1e-7;      ///< stop when no step component exceeds this, deg. Default 1e-7
  /// A singular value of the (column-scaled) Jacobian below this fraction of the largest marks a
  /// direction the data cannot determine. Default 1e-6.
  double null_tolerance = 1e-6;
  /// Least standard error used as weight, rad (measurement floor: quantisation, model). Default 2e-5.
  double min_sigma_rad = 2e-5;
  std::vector<std::string> validate() const;
};

/// The estimate.
struct GimbalIdentification {
  GimbalErrors errors;                      ///< estimate; not-identifiable parameters are 0
  std::vector<std::string> estimated;       ///< keys estimated, in gimbalErrorKeys() order
  std::map<std::string, double> std_deg;    ///< standard deviation of each estimated key, deg
  std::vector<std::string> not_identifiable;  ///< keys held at 0, in gimbalErrorKeys() order
  Eigen::MatrixXd covariance;               ///< of the estimated parameters (deg^2), internal order
  std::vector<std::string> covariance_keys;  ///< internal parameter names of the covariance rows
  std::vector<double> singular_values;      ///< of the scaled Jacobian of all parameters, largest first
  int null_dimension = 0;                   ///< directions the data cannot determine
  std::size_t n_gravity = 0, n_axes = 0;    ///< observations used
  double sigma0 = 0.0;                      ///< sqrt of the residual variance factor (1 = as the weights say)
  double rms_gravity_deg = 0.0;             ///< RMS angle between measured and fitted gravity, deg
  double rms_axes_deg = 0.0;                ///< RMS angle between measured and fitted axes, deg
  int iterations = 0;                       ///< Levenberg-Marquardt iterations used
  bool converged = false;                   ///< the step fell below the tolerance

  /// {"gimbal_errors": {KEY: deg}, "gimbal_errors_std": {KEY: deg or null}, "not_identifiable":
  /// [KEY...]} plus fit figures (observations, sigma0, rms_*_deg, iterations, converged).
  nlohmann::json toJson() const;
};

/// The model's predictions of the observations of `layout` (same dials and joints, sigma kept):
/// what an exact sensor on a gimbal with `errors` would measure.
IdentificationData predictObservations(const GimbalErrors& errors, const IdentificationData& layout);

/// Estimates the gimbal errors. Errors (ErrorKind::Other) when there are too few observations
/// to determine anything or the options are invalid.
Result<GimbalIdentification> identifyGimbal(const IdentificationData& data,
                                            const IdentificationOptions& options = {});

/// The gimbal errors stored in a GIMBAL.json of gimbal-cal ({"gimbal_errors": {...}, ...}) or
/// a bare gimbal-errors object (simulate's truth form). Errors name `where` and the field.
Result<GimbalErrors> gimbalErrorsFromFileJson(const nlohmann::json& j, const std::string& where);
/// Reads a GIMBAL.json file (gimbalErrorsFromFileJson).
Result<GimbalErrors> readGimbalFile(const std::string& path);

}  // namespace gimballab::core::gimbal
