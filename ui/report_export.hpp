#pragma once
/// \file report_export.hpp
/// "Export report..." for any page of the app, in one call: asks where to save the PDF, writes
/// the report (report_writer.hpp) and says how it went. The guided session's result page, the
/// calibration page and the evaluation page use it; so can any other workspace, e.g.
///   connect(button, &QPushButton::clicked, this, [this] {
///     ui::exportReportDialog(this, ui::evaluationReportInputs(result, "replay of x.bin"));
///   });
#include <QString>
#include <string>

#include "core/calibration/calibration_report.hpp"
#include "core/evaluation/evaluation.hpp"
#include "core/recording.hpp"
#include "ui/report_writer.hpp"

class QAbstractItemModel;
class QApplication;
class QCustomPlot;
class QWidget;

namespace gimballab::ui {

/// Asks for the PDF file (starting at `suggested`, else "report.pdf" in the user's documents),
/// writes the report of `inputs` there and tells the outcome (the pages written, or the error)
/// in a message box. Returns the file written; empty when cancelled or failed.
QString exportReportDialog(QWidget* parent, const ReportInputs& inputs, const QString& suggested = {});
/// The same for a session file or a folder of results (collectReportInputs); an unreadable
/// source is named in the message box.
QString exportReportDialog(QWidget* parent, const std::string& session_or_dir, const QString& suggested = {});

/// The report of one calibration as a page holds it: its figures and grades, and the recording
/// it was computed from (may be null) drawn with the calibration's sections.
ReportInputs calibrationReportInputs(const core::calibration::CalibrationOutcome& c, const std::string& name,
                                     const core::Recording* recording = nullptr);
/// The report of one evaluation result.
ReportInputs evaluationReportInputs(const core::evaluation::EvaluationResult& r, const std::string& name);

/// Saves a plot as it is on screen: PNG (at twice its size), SVG or PDF (vectors), chosen by the
/// file's suffix. Errors (ErrorKind::Io / Usage) name the file.
core::Result<void> savePlot(QCustomPlot* plot, const QString& file);
/// A table view's contents as a result table: the header texts and each cell's display text
/// (cells that read as numbers keep their value), for "Copy table" and "Save as CSV".
core::ResultTable tableFromModel(const QAbstractItemModel* model);
/// Right-click menus for every plot and every table of the application: "Save plot as PNG /
/// SVG / PDF…" on any QCustomPlot (TimeSeriesPlot included) and "Copy table" / "Save table as
/// CSV…" on any table view, unless the widget has a context menu of its own. Install once.
void installExportMenus(QApplication* app);

}  // namespace gimballab::ui
