#pragma once
/// \file calibration_report.hpp
/// The result of a Ferraris calibration as every front end shows and stores it: the figures
/// of computeFerraris with their pass / warn / fail grades (calibration_grades.hpp) and where
/// the sections came from (section_source.hpp); one quality JSON (calibrate --json "quality",
/// the demo's *.quality.json, read back by the report), one table and one text summary.
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/calibration/calibration_grades.hpp"
#include "core/calibration/ferraris_calibration.hpp"
#include "core/calibration/section_source.hpp"
#include "core/result_table.hpp"
#include "core/result.hpp"

namespace gimballab::core::calibration {

/// The grades of a calibration: the whole result and each section.
struct CalibrationGrades {
  GradedItem overall;                 ///< gradeResult
  std::vector<GradedItem> statics;    ///< gradeStatic, one per FerrarisQuality::statics
  std::vector<GradedItem> rotations;  ///< gradeRotation, one per FerrarisQuality::rotations
};

/// Grades every section and the whole result against `limits`.
CalibrationGrades gradeCalibration(const FerrarisResult& r, const GradeLimits& limits = {});

/// A calibration with its grades and the origin of its sections.
struct CalibrationOutcome {
  FerrarisResult result;
  CalibrationGrades grades;
  SectionOrigin origin = SectionOrigin::Automatic;  ///< where the sections came from
  std::string origin_description;  ///< "sections from the guided steps", "sections from x.json"
  /// False when only the calibration is known (a calibration file without its quality
  /// figures): the table and the text then leave out confidence and grades.
  bool graded = true;
};

/// The outcome of `r` graded against `limits`.
CalibrationOutcome makeCalibrationOutcome(FerrarisResult r, SectionOrigin origin,
                                          std::string description, const GradeLimits& limits = {});

/// The outcome of a calibration known without its figures (a calibration file alone): the
/// non-orthogonality is computed from R_a and R_g, nothing is graded.
CalibrationOutcome ungradedOutcome(const CalibrationInfo& info);

/// The quality figures as JSON: "static" (label, start, end, n_samples, acc_mean,
/// acc_norm_mean, acc_norm_std_rel, gyr_mean, gyr_std, gyr_std_dps, position_tilt_deg,
/// acc_cal_norm_m_s2, acc_cal_error_m_s2, motion, confidence, grade, grade_reasons),
/// "rotations" (label, start, end, n_samples, integral_raw, angle_raw_deg, axis,
/// axis_dominance, axis_offset_deg, integral_cal_deg, angle_cal_deg, sense_matches,
/// confidence, grade, grade_reasons), "R_a_non_orthogonality_deg" / "R_g_..." ({xy, xz, yz}),
/// "reversed_rotation", "confidence", "warnings", "expected_angle_deg", "rate_hz",
/// "gravity_m_s2", "grade" ("pass" | "warn" | "fail") and "grade_reasons".
nlohmann::json qualityToJson(const FerrarisResult& r, const CalibrationGrades& grades);

/// Reads qualityToJson's form back into `r` (quality, warnings, expected angle, rate,
/// gravity, the sections' ranges); `r.info` is left as it is. Also reads the older form with
/// "statics" and fewer fields. Errors: ErrorKind::Format naming `where` and the key.
Result<void> qualityFromJson(const nlohmann::json& j, const std::string& where, FerrarisResult& r);

/// The calibration as a table: b_a, diag(K_a), b_g, diag(K_g) (x, y, z, in the from-units),
/// the non-orthogonality of R_a and R_g (deg, column pairs xy, xz, yz), the confidence and
/// the grades (overall and per section), with notes: what the numbers are and why a grade is
/// not a pass.
ResultTable calibrationTable(const CalibrationOutcome& c);

/// One row per section: its figures (|acc| after calibration, gyro STD, tilt, turn angle,
/// axis offset), its confidence and its grade.
ResultTable sectionQualityTable(const CalibrationOutcome& c);

/// The lines the guided session shows for a calibration: where the sections came from,
/// b_a, diag(K_a), b_g, diag(K_g), the non-orthogonality (largest column-pair angle of R_a
/// and R_g, deg), the confidence, the grade with its reasons and the warnings; each line ends
/// with '\n'.
std::string calibrationSummaryText(const CalibrationOutcome& c);

}  // namespace gimballab::core::calibration
