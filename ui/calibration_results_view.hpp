#pragma once
/// \file calibration_results_view.hpp
/// The results panel of the calibration workspace: a computed Ferraris calibration
/// (core::calibration::FerrarisResult) with its grades (core::calibration::CalibrationGrades,
/// the grades of a CalibrationOutcome) as HTML: the matrices and biases, every quality figure
/// of the static positions, the turns and the non-orthogonality in the colour of its own grade,
/// the checks that are not a pass and the limits. Also the one-line verdict above it and the
/// quality cell of each section in the section list, so that all three say the same.
#include <QString>
#include <QTextBrowser>
#include <cstddef>

#include "core/calibration/calibration_report.hpp"

namespace gimballab::ui {

class CalibrationResultsView : public QTextBrowser {
 public:
  explicit CalibrationResultsView(QWidget* parent = nullptr);

  /// Shows `r` graded by `grades`; each figure is coloured by its grade against `limits`
  /// (the limits `grades` were made with).
  void showResult(const core::calibration::FerrarisResult& r,
                  const core::calibration::CalibrationGrades& grades,
                  const core::calibration::GradeLimits& limits = {});
  /// Shows a hint instead of a result (grey text; `html` may hold inline markup).
  void showHint(const QString& html);
};

/// The verdict line of a result: symbol and grade in capitals, then "every figure is within
/// its limits" or how many points are listed under Checks. Rich text.
QString calibrationVerdictHtml(const core::calibration::GradedItem& overall);

/// What the section list shows in its Quality column for one section.
struct SectionQualityCell {
  QString text;  ///< "✓ pass  ·  |a| σ 0.12 %  ·  gyr σ 0.08 °/s  ·  ..."
  core::calibration::Grade grade = core::calibration::Grade::Pass;
  QString toolTip;  ///< why it is not a pass, one line per reason
};

/// The quality cell of section `index` (kFerrarisLabels order: six static positions, then the
/// three turns) of `r`, graded by `grades`. `index` must be below 9.
SectionQualityCell sectionQualityCell(const core::calibration::FerrarisResult& r,
                                      const core::calibration::CalibrationGrades& grades,
                                      std::size_t index);

}  // namespace gimballab::ui
