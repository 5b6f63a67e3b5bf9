#pragma once
/// \file ferraris_calibration.hpp
/// Ferraris calibration (F. Ferraris, U. Grimaldi, M. Parvis, "Procedure for effortless in-field
/// calibration of three-axis rate gyros and accelerometers", Sensors and Materials 7(5), 1995),
/// computed exactly as imucal 2.x FerrarisCalibration.compute does (docs/ALGORITHMS.md):
///   U_p, U_n  = acc means of x_p,y_p,z_p / x_a,y_a,z_a as columns
///   b_a  = diag((U_p + U_n) / 2)                        (paper eq. 19-20)
///   K_a  = diag(row norms of (U_p - U_n)) / (2 g)       (eq. 23)
///   R_a  = K_a^-1 (U_p - U_n) / (2 g)                   (eq. 22)
///   b_g  = mean of the gyro over all samples of the six static sections (length-weighted)
///   K_ga = (G_p - G_n) / (2 g), G = gyro means of the static sections as columns (eq. 9)
///   W[:, j] = sum over rotation j of (gyr - K_ga acc_cal - b_g) / fs  (rectangle rule, eq. 13-14)
///   M = W / expected_angle; K_g = diag(row norms of M); R_g = K_g^-1 M  (eq. 12, 15)
/// plus per-section quality figures and warnings for the usual mistakes.
#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "core/calibration/calibration_info.hpp"
#include "core/calibration/calibration_quality.hpp"
#include "core/calibration/ferraris_sections.hpp"
#include "core/recording.hpp"
#include "core/result.hpp"

namespace gimballab::core::calibration {

/// Settings of a Ferraris calibration.
struct FerrarisParams {
  /// Gimbal / cube (Ferraris) or turntable. Default Ferraris. Only changes the default expected
  /// angle and the cal_type written.
  CalType cal_type = CalType::Ferraris;
  /// Local gravity, m/s^2. Default 9.81 (imucal's default).
  double gravity_m_s2 = 9.81;
  /// Angle of each rotation section, deg; negative = clockwise seen from the tip of the axis that
  /// points up. Default (nullopt): -360 for Ferraris, -720 (two turns) for Turntable, as imucal.
  std::optional<double> expected_angle_deg;
  /// Sampling rate, Hz. Default 0: use Recording::rate_hz.
  double rate_hz = 0.0;
  /// Comment written into the calibration. Default none (null).
  std::optional<std::string> comment;
  /// Relative deviation of an integrated rotation angle from |expected| that triggers the
  /// "wrong sampling rate?" warning (only when the gyro unit is known). Default 0.05 (5 %).
  double angle_tolerance = 0.05;
  /// Gyro STD in a static section above which it is flagged as moving, deg/s (when the gyro
  /// unit is known). Default 1.0 deg/s (BMI160 rest noise is about 0.1 deg/s).
  double static_gyro_std_limit_dps = 1.0;
  /// Same in raw units: flagged when above this multiple of the median STD of the six static
  /// sections. Default 3.
  double static_gyro_std_ratio = 3.0;
  /// STD of |acc| in a static section, relative to its mean, above which it is flagged as
  /// moving. Default 0.02 (2 % of g).
  double static_acc_std_limit = 0.02;
  /// Angle between a static section's mean acc and the axis its label names above which the
  /// label is questioned, deg. Default 20.
  double max_position_tilt_deg = 20.0;

  /// The expected angle actually used, deg.
  double expectedAngleDeg() const;
  /// Problems with the settings (non-positive gravity or rate, zero expected angle, ...).
  std::vector<std::string> validate() const;
};

/// Quality figures of one static section (raw figures in the recording's units).
struct StaticSectionQuality {
  std::string label;                                   ///< x_p ... z_a
  SampleRange range;                                   ///< samples used
  Eigen::Vector3d acc_mean = Eigen::Vector3d::Zero();  ///< mean raw acc, from-unit
  double acc_norm_mean = 0.0;                          ///< mean |acc_raw|, from-unit
  double acc_norm_std_rel = 0.0;  ///< STD of |acc_raw| / mean |acc_raw| (0.01 = 1 % of g)
  Eigen::Vector3d gyr_mean = Eigen::Vector3d::Zero();  ///< mean raw gyr, from-unit
  double gyr_std = 0.0;               ///< sqrt of the summed per-axis gyr variances, from-unit
  /// The same in deg/s: the STD itself for a known unit, else through the calibration's own
  /// mean |K_g| diagonal (raw units); unset when K_g is unusable.
  std::optional<double> gyr_std_dps;
  double position_tilt_deg = 0.0;     ///< angle between acc_mean and the labelled axis, deg
  double acc_cal_norm_m_s2 = 0.0;     ///< mean |acc| after calibration, m/s^2 (target g)
  double acc_cal_error_m_s2 = 0.0;    ///< acc_cal_norm_m_s2 - g, m/s^2
  bool motion = false;                ///< gyr or acc STD above the limits
  double confidence = 0.0;            ///< 0..1, 1 = quiet and along its axis
};

/// Quality figures of one rotation section.
struct RotationSectionQuality {
  std::string label;  ///< x_rot, y_rot, z_rot
  SampleRange range;  ///< samples used
  /// sum(gyr - K_ga acc_cal - b_g) / fs: the column of W, from-unit * s (deg for deg/s data);
  /// over the time stamps (each sample weighted by its half steps) when the turn has gaps.
  Eigen::Vector3d integral_raw = Eigen::Vector3d::Zero();
  std::optional<double> angle_raw_deg;  ///< signed component of integral_raw along the axis, deg,
                                        ///< when the unit is known
  Eigen::Vector3d axis = Eigen::Vector3d::Zero();  ///< integral_raw / |integral_raw|
  double axis_dominance = 0.0;  ///< |axis component of the labelled axis| (1 = pure turn)
  double axis_offset_deg =
      0.0;  ///< angle between axis and the labelled axis (or its negative), deg
  Eigen::Vector3d integral_cal_deg =
      Eigen::Vector3d::Zero();  ///< integral of the calibrated gyr, deg
  double angle_cal_deg = 0.0;   ///< signed component of integral_cal_deg along the axis, deg
  bool sense_matches = true;    ///< turned in the sense of the expected angle
  double confidence = 0.0;      ///< 0..1
  std::size_t gaps = 0;         ///< gaps in the time stamps inside the turn (lost samples)
  double gap_time_s = 0.0;      ///< time those gaps leave without samples, s
  double longest_gap_s = 0.0;   ///< longest step between two samples of the turn that is a gap, s
};

/// All quality figures of a Ferraris calibration.
struct FerrarisQuality {
  std::vector<StaticSectionQuality> statics;      ///< x_p, x_a, y_p, y_a, z_p, z_a
  std::vector<RotationSectionQuality> rotations;  ///< x_rot, y_rot, z_rot
  ColumnAnglesDeg R_a_non_orthogonality_deg;      ///< 90 deg - angle between R_a columns
  ColumnAnglesDeg R_g_non_orthogonality_deg;      ///< 90 deg - angle between R_g columns
  bool reversed_rotation = false;  ///< R_g has a negative diagonal entry or det(R_g) < 0
  double confidence = 0.0;         ///< minimum over the sections
};

/// Result of computeFerraris.
struct FerrarisResult {
  CalibrationInfo info;               ///< the calibration (imucal fields)
  FerrarisSections sections;          ///< sections used
  FerrarisQuality quality;            ///< per-section and overall figures
  std::vector<std::string> warnings;  ///< problems worth a look, each naming the section
  double rate_hz = 0.0;               ///< sampling rate used, Hz
  double expected_angle_deg = 0.0;    ///< expected angle used, deg
  double gravity_m_s2 = 0.0;          ///< gravity used, m/s^2
  double gyr_factor = 1.0;  ///< factor applied to the recording's gyr to get from_gyr_unit
};

/// A turn whose longest gap in the time stamps exceeds this is warned about (the rate during a
/// longer gap is not measured); shorter gaps are integrated over the time stamps silently.
inline constexpr double kRotationGapWarn_s = 0.1;

/// Ferraris calibration of `rec` from its nine sections. The from-units are the recording's
/// units, except that gyr in rad/s (the Recording's SI unit) is converted to deg/s first and
/// from_gyr_unit is then "deg/s" (imucal's convention for factory-scaled data). Errors: missing
/// or out-of-range sections (named), bad params, singular results.
Result<FerrarisResult> computeFerraris(const Recording& rec, const FerrarisSections& sections,
                                       const FerrarisParams& params = {});

}  // namespace gimballab::core::calibration
