#pragma once
/// \file calibrate_recording.hpp
/// The one path from a recording to a calibration (docs/ARCHITECTURE.md, "Calibration flow"),
/// taken by `gimballab-cli calibrate`, the Calibration page, the guided session, `demo` and the
/// lessons: the section policy (section_source.hpp), the time stamps (gaps are integrated over,
/// core/sample_timing.hpp), the units (a raw gyro's rest noise is judged in deg/s through the
/// K_g just computed), the Ferraris computation, the grades and the outcome. No front end adds
/// a rule of its own, so that one file gives the same calibration, figures and grades in each.
#include <string>

#include "core/calibration/calibration_report.hpp"
#include "core/calibration/section_source.hpp"
#include "core/recording.hpp"
#include "core/result.hpp"
#include "core/sample_timing.hpp"

namespace gimballab::core::calibration {

/// What to calibrate with.
struct CalibrationRequest {
  SectionRequest sections;  ///< where the sections come from (given, file, annotated, auto)
  FerrarisParams params;    ///< rate (0: the recording's), gravity, expected angle, type, comment
  GradeLimits limits = {};  ///< grade limits
  /// The recording's name in the messages of a failed computation (e.g. its path); empty:
  /// the messages are computeFerraris's own.
  std::string name;
};

/// A calibration and how it was made.
struct CalibrationRun {
  SectionChoice sections;      ///< the sections used and where they came from
  CalibrationOutcome outcome;  ///< the calibration, its figures and grades
  SampleTiming timing;         ///< what the recording's time stamps show, at the rate used
};

/// Chooses the sections, computes and grades. Errors: chooseSections' (Sections, Io, Format)
/// and computeFerraris' (prefixed by request.name).
Result<CalibrationRun> calibrateRecording(const Recording& rec, const CalibrationRequest& request);

}  // namespace gimballab::core::calibration
