#pragma once
/// \file calibration_info.hpp
/// The calibration of one IMU in the imucal calibration-info form (Ferraris, Grimaldi, Parvis
/// 1995; imucal 2.x "FerrarisCalibrationInfo"), its JSON file format and its application to a
/// Recording. Sensor model, per triad (x true, raw measured, both in the sensor frame S):
///   acc_raw = K_a R_a acc + b_a
///   gyr_raw = K_g R_g gyr + K_ga acc + b_g
/// K diagonal scale (from-unit per output unit), R misalignment with unit-norm rows, b bias in
/// the from-units, K_ga g-sensitivity (from-unit of gyr per m/s^2 of calibrated acc).
/// Outputs are in m/s^2 and deg/s, as imucal writes them.
#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/recording.hpp"
#include "core/result.hpp"

namespace gimballab::core::calibration {

/// How the calibration was obtained; written as imucal's `cal_type`.
enum class CalType {
  Ferraris,   ///< six static positions and three rotations by hand, gimbal or cube
  Turntable,  ///< same maths, rotations on a turntable (imucal's TurntableCalibrationInfo)
};

/// "Ferraris" or "Turntable" (imucal's CAL_TYPE strings).
std::string_view calTypeName(CalType type);
/// Inverse of calTypeName (case-insensitive); error names the unknown value.
Result<CalType> calTypeFromName(std::string_view name);

/// The calibration-info format version this code writes. imucal >= 2.1 writes "2.0.0"
/// (packaging.Version); imucal 2.0.x wrote "2.0" (distutils StrictVersion drops a zero patch
/// level). Both are read.
inline constexpr std::string_view kCalFormatVersion = "2.0.0";

/// One IMU calibration, imucal calibration-info fields (docs/FORMATS.md, "Calibration info JSON").
struct CalibrationInfo {
  std::string acc_unit = "m/s^2";            ///< unit of calibrated acc. Default "m/s^2".
  std::string gyr_unit = "deg/s";            ///< unit of calibrated gyr. Default "deg/s".
  std::optional<std::string> from_acc_unit;  ///< unit of the raw acc it applies to, e.g. "a.u."
  std::optional<std::string> from_gyr_unit;  ///< unit of the raw gyr it applies to, e.g. "deg/s"
  std::optional<std::string> comment;        ///< free text, null when absent
  Eigen::Matrix3d K_a = Eigen::Matrix3d::Identity();  ///< acc scale, diagonal, from-unit per m/s^2
  Eigen::Matrix3d R_a = Eigen::Matrix3d::Identity();  ///< acc misalignment, unit-norm rows
  Eigen::Vector3d b_a = Eigen::Vector3d::Zero();      ///< acc bias, from-unit
  Eigen::Matrix3d K_g = Eigen::Matrix3d::Identity();  ///< gyr scale, diagonal, from-unit per deg/s
  Eigen::Matrix3d R_g = Eigen::Matrix3d::Identity();  ///< gyr misalignment, unit-norm rows
  Eigen::Matrix3d K_ga = Eigen::Matrix3d::Zero();     ///< g-sensitivity, gyr from-unit per m/s^2
  Eigen::Vector3d b_g = Eigen::Vector3d::Zero();      ///< gyr bias, from-unit
  CalType cal_type = CalType::Ferraris;               ///< imucal cal_type. Default Ferraris.

  /// Problems that make the calibration unusable: non-finite entries, singular K or R.
  /// Empty when fine.
  std::vector<std::string> validate() const;
  /// acc = R_a^-1 K_a^-1 (acc_raw - b_a), output in m/s^2 (acc_raw in from_acc_unit).
  Eigen::Vector3d calibrateAcc(const Eigen::Vector3d& acc_raw) const;
  /// gyr = R_g^-1 K_g^-1 (gyr_raw - K_ga acc_cal - b_g), output in deg/s; acc_cal is the
  /// CALIBRATED acc of the same sample (m/s^2), gyr_raw in from_gyr_unit.
  Eigen::Vector3d calibrateGyr(const Eigen::Vector3d& gyr_raw,
                               const Eigen::Vector3d& acc_cal) const;
};

/// A calibration read from JSON, with what the reader had to do to get it.
struct CalibrationRead {
  CalibrationInfo info;
  std::string format_version;        ///< as found in the file ("" for format 1)
  int format_major = 2;              ///< 1 or 2
  std::vector<std::string> notices;  ///< conversions done (format 1), ignored keys, ...
};

/// Parses an imucal calibration-info JSON object. Format 2 ("_format_version" "2.0" or
/// "2.0.0") is read as is; format 1 (no version key, `gyro_unit`, no from-units) is converted
/// with a notice (from-units stay unknown); a higher major version is rejected. `where` names
/// the source in error messages (file name).
Result<CalibrationRead> calibrationFromJson(const nlohmann::json& j, const std::string& where);
/// Reads and parses a calibration JSON file.
Result<CalibrationRead> readCalibrationFile(const std::string& path);

/// The calibration as imucal writes it: keys acc_unit, gyr_unit, from_acc_unit, from_gyr_unit,
/// comment, K_a, R_a, b_a, K_g, R_g, K_ga, b_g, cal_type, _format_version (kCalFormatVersion);
/// matrices as nested row-major lists.
nlohmann::ordered_json calibrationToJson(const CalibrationInfo& info);
/// Text of calibrationToJson with imucal's layout (indent 4, shortest round-trip numbers, no
/// trailing newline). Error when an entry is not finite (JSON cannot hold it).
Result<std::string> calibrationToJsonString(const CalibrationInfo& info);
/// Writes calibrationToJsonString to `path`.
Result<void> writeCalibrationFile(const CalibrationInfo& info, const std::string& path);

/// Options of applyCalibration.
struct ApplyOptions {
  /// Apply even when the calibration does not state its from-units (format-1 files); the data
  /// are then assumed to be in the units the calibration was made for. Default false: refuse.
  bool allow_unknown_from_units = false;
};

/// Calibrated copy of `rec`: acc = R_a^-1 K_a^-1 (acc_raw - b_a) in m/s^2,
/// gyr = R_g^-1 K_g^-1 (gyr_raw - K_ga acc - b_g) in deg/s (imucal's output units), stored in
/// the Recording as rad/s (the Recording keeps gyr in rad/s: the conversion happens here, and
/// a recording in rad/s is converted to deg/s first when the calibration's from_gyr_unit is
/// "deg/s"). Refuses data whose Recording::units differ from the calibration's from-units, with a
/// message naming both. The result has units m/s^2, rad/s and a metadata entry "calibration".
Result<Recording> applyCalibration(const Recording& rec, const CalibrationInfo& cal,
                                   const ApplyOptions& options = {});

/// Factor that converts gyr values of a Recording in `recording_unit` into the calibration's
/// from-unit `cal_unit` (1 when equal, degrees per radian for "rad/s" -> "deg/s"); error names
/// both units when no conversion exists.
Result<double> gyrFactorToCalUnit(const std::string& recording_unit, const std::string& cal_unit);

}  // namespace gimballab::core::calibration
