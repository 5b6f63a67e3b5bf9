#pragma once
/// \file report_charts.hpp
/// The charts of a result, drawn into a QCustomPlot: the same functions fill the plots on
/// screen and the plots of the PDF report (renderPlot draws them there as vectors).
/// - plotStepErrors: RMSE per step of an evaluation, one line per sensor x filter;
/// - plotGrades: every graded check of a calibration as its value over its fail limit, bars
///   coloured pass / warn / fail, with the warn and fail limits as lines;
/// - plotRawData: acc and gyr of a recording, one above the other, with its sections or steps
///   as labelled bands.
#include <QColor>
#include <QRectF>
#include <QSizeF>
#include <string>
#include <vector>

#include "core/calibration/calibration_report.hpp"
#include "core/evaluation/evaluation.hpp"
#include "core/recording.hpp"

class QCustomPlot;
class QCPPainter;

namespace gimballab::ui {

/// How a chart is drawn: on screen (the widget's fonts) or on paper (fonts in plot pixels,
/// which renderPlot maps to points).
struct ChartStyle {
  bool paper = false;
  double font_px = 8.0;  ///< text size on paper, plot pixels (1 px = 1 pt in the report)
};

/// One graded check of a calibration: a figure of a section (or of the whole result) with
/// the limits it was graded against.
struct GradeCheck {
  std::string section;  ///< "x_p", "z_rot", "R_a", ...
  std::string figure;   ///< "gyro STD", "tilt", ...
  std::string unit;     ///< "deg/s", "%", "deg", "m/s^2"
  double value = 0.0;   ///< |figure| in `unit`
  double warn = 0.0;    ///< above: warn
  double fail = 0.0;    ///< above: fail
  core::calibration::Grade grade = core::calibration::Grade::Pass;
};

/// The checks behind a calibration's grades (calibration_grades.hpp), section by section:
/// static sections (|acc| STD relative, gyro STD, tilt, | |acc_cal| - g |), rotations (turn
/// angle off the expected, axis offset) and the non-orthogonality of R_a and R_g. Empty for an
/// ungraded outcome.
std::vector<GradeCheck> gradeChecks(const core::calibration::CalibrationOutcome& c,
                                    const core::calibration::GradeLimits& limits = {});

/// The worst check of each section (largest value over its fail limit), in section order: the
/// short form for a chart on screen.
std::vector<GradeCheck> worstCheckPerSection(const std::vector<GradeCheck>& checks);

/// A labelled time band on a raw-data plot.
struct TimeBand {
  enum class Kind { Static, Rotation, Step, Skipped, Redo };
  double t0_s = 0.0;
  double t1_s = 0.0;
  std::string label;
  Kind kind = Kind::Step;
};

/// Colour of a grade on plots (green, amber, red).
QColor gradeColour(core::calibration::Grade g);

/// Which error a step chart shows: the protocol's axis (r.axis; the report's chart), or roll or
/// pitch (the evaluation page shows both).
enum class StepAxis { Protocol, Roll, Pitch };

void plotStepErrors(QCustomPlot* plot, const core::evaluation::EvaluationResult& r,
                    const ChartStyle& style = {}, StepAxis axis = StepAxis::Protocol);
void plotGrades(QCustomPlot* plot, const std::vector<GradeCheck>& checks, const ChartStyle& style = {});
/// Long recordings are thinned to at most `max_points` per channel, keeping each bucket's
/// smallest and largest value (the envelope stays as it is).
void plotRawData(QCustomPlot* plot, const core::Recording& rec, const std::vector<TimeBand>& bands,
                 const ChartStyle& style = {}, std::size_t max_points = 3000);

/// Draws `plot`, laid out at `logical` size (plot pixels), into `target` (painter
/// coordinates) as vectors.
void renderPlot(QCustomPlot* plot, QCPPainter* painter, const QRectF& target, const QSizeF& logical);

}  // namespace gimballab::ui
