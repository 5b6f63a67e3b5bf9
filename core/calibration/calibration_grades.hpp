#pragma once
/// \file calibration_grades.hpp
/// Pass / warn / fail judgement of the quality figures of a Ferraris calibration, as shown in
/// the calibration workspace. The limits follow docs/ALGORITHMS.md ("Calibration grades") and the
/// magnitudes of docs/DOMAIN.md (BMI160 rest noise, misalignment up to about 1 deg): "warn" means
/// worth a look, "fail" means the section or the result should not be used as it is.
#include <string>
#include <vector>

#include "core/calibration/ferraris_calibration.hpp"

namespace gimballab::core::calibration {

/// Verdict of one figure; ordered so that std::max gives the worse one.
enum class Grade { Pass = 0, Warn = 1, Fail = 2 };

/// "pass", "warn" or "fail".
const char* gradeName(Grade g);

/// Limits of the grades. A figure at or below `*_warn` passes, above `*_fail` fails.
struct GradeLimits {
  double acc_std_rel_warn = 0.005;   ///< STD of |acc| / mean |acc| in a static section. Default 0.5 %
  double acc_std_rel_fail = 0.02;    ///< same, fail (the calibration's motion limit). Default 2 %
  double gyr_std_dps_warn = 0.5;     ///< gyro STD at rest, deg/s. Default 0.5 (5x BMI160 noise)
  double gyr_std_dps_fail = 1.0;     ///< same, fail (the calibration's motion limit). Default 1.0
  double tilt_deg_warn = 5.0;        ///< static position off its labelled axis, deg. Default 5
  double tilt_deg_fail = 20.0;       ///< same, fail (label probably wrong). Default 20
  double acc_cal_error_warn = 0.02;  ///< | |acc_cal| - g | at rest, m/s^2. Default 0.02
  double acc_cal_error_fail = 0.1;   ///< same, fail. Default 0.1
  /// Raw turn angle off |expected|, relative (includes the gyro's own scale error, up to about
  /// 3 % on a BMI160). Default 4 %.
  double angle_rel_warn = 0.04;
  double angle_rel_fail = 0.10;      ///< same, fail (wrong rate gives 50 % or 100 %). Default 10 %
  double axis_offset_deg_warn = 3.0; ///< turn axis off the labelled axis, deg. Default 3
  double axis_offset_deg_fail = 10.0;///< same, fail. Default 10
  double non_orth_deg_warn = 1.0;    ///< R_a / R_g column non-orthogonality, deg. Default 1
  double non_orth_deg_fail = 3.0;    ///< same, fail. Default 3
};

/// Grade of one value against a warn and a fail limit (|value| is compared).
Grade gradeValue(double value, double warn, double fail);

/// The graded figures of one section or of the whole result: a grade and one line of text per
/// figure that is not a pass (why), for tool tips and the results panel.
struct GradedItem {
  Grade grade = Grade::Pass;        ///< worst grade of its figures
  std::vector<std::string> reasons; ///< "gyro STD 1.4 deg/s > 1.0 deg/s (moving?)", ...
};

/// Grade of a static section.
GradedItem gradeStatic(const StaticSectionQuality& q, const GradeLimits& l = {});
/// Grade of a rotation section; `expected_angle_deg` is the angle the calibration assumed.
GradedItem gradeRotation(const RotationSectionQuality& q, double expected_angle_deg,
                         const GradeLimits& l = {});
/// Grade of the whole result: its sections, the non-orthogonality of R_a and R_g, a reversed
/// rotation sense (fail) and the calibration's own warnings (warn).
GradedItem gradeResult(const FerrarisResult& r, const GradeLimits& l = {});

}  // namespace gimballab::core::calibration
