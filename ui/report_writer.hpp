#pragma once
/// \file report_writer.hpp
/// The PDF report (and its CSV tables) of a session file or of a folder of results: the
/// session's metadata, step log and device gaps, the raw data with its sections or steps, the
/// calibrations (imucal JSON, graded when their quality figures are there, with a chart of
/// their checks against the limits) and the evaluation summaries (summary.json of `evaluate`,
/// with the per-step error chart). The tables are core's result tables (calibrationTable,
/// sectionQualityTable, evaluationTable, summaryTable) laid out by ReportDocument; the charts
/// are the app's QCustomPlot charts (report_charts.hpp) drawn as vectors; the calibration JSON
/// is printed in an appendix and attached to the PDF. The CSV files go through core's writer.
/// Needs a QApplication (QCustomPlot is a widget); the offscreen platform is enough.
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/calibration/calibration_info.hpp"
#include "core/recording.hpp"
#include "core/result.hpp"
#include "core/result_table.hpp"
#include "core/session/session_types.hpp"
#include "ui/report_charts.hpp"

namespace gimballab::ui {

/// What goes into a report.
struct ReportInputs {
  std::string title = "GimbalLab report";  ///< first line of the report
  std::string source;                      ///< session file or folder it was collected from
  /// The session a report was made of (session files only).
  struct Session {
    std::string file;
    core::session::SessionMeta meta;
    std::string status;      ///< "open" (interrupted) or "closed"
    std::string closed_utc;  ///< empty while open
    std::vector<core::session::StepRecord> steps;
    std::vector<core::session::NoteRecord> notes;
  };
  std::optional<Session> session;
  /// A recording drawn with its sections (a session's samples with its steps, or the recording
  /// a calibration was computed from with the calibration's sections).
  struct RawData {
    std::string name;
    core::Recording recording;
    std::vector<TimeBand> bands;
  };
  std::vector<RawData> raw;
  struct Calibration {
    std::string name;                       ///< file name or session result name
    core::calibration::CalibrationInfo info;
    nlohmann::json quality;                 ///< optional quality figures (calibrate --json)
  };
  std::vector<Calibration> calibrations;
  struct Evaluation {
    std::string name;                       ///< file or result name
    nlohmann::json summary;                 ///< summary.json of an evaluation
  };
  std::vector<Evaluation> evaluations;
  std::vector<std::string> notes;           ///< operator notes and collection remarks
};

/// Collects calibrations and evaluation summaries from a session file (*.gimbal: its
/// metadata, step log, samples, stored results and notes) or from a folder (searched
/// recursively for calibration JSON, `summary.json` files and `*.quality.json` next to
/// calibrations, the form of core/calibration/calibration_report.hpp qualityToJson; a
/// recording next to a graded calibration is drawn with its sections). A summary that does
/// not read back (core::evaluation::resultFromJson) is left out with a note naming it.
/// Errors: nothing readable found, or an unreadable session (named).
core::Result<ReportInputs> collectReportInputs(const std::string& session_or_dir);

/// One item of a written report: "session", "recording", "calibration" or "evaluation", and
/// what it came from (file, or session result name).
struct ReportItem {
  std::string kind;
  std::string source;
};
/// What writeReportPdf wrote.
struct ReportOutput {
  int pages = 0;
  std::vector<ReportItem> items;
};

/// Every table the PDF shows, in report order (for tests and for the CSV export of a table).
std::vector<core::ResultTable> reportTables(const ReportInputs& inputs);

/// The gaps in a recording's sample times (longer than 1.5 sample periods): start, length and
/// samples missing; the session report's "device gaps".
core::ResultTable deviceGapTable(const core::Recording& rec);

/// Writes the PDF (A4, vector text and charts, page numbers "k / N"). Needs a QApplication.
core::Result<ReportOutput> writeReportPdf(const ReportInputs& inputs, const std::string& pdf_path);

/// Writes the report's tables as CSV into `dir`: calibrations.csv (one row per matrix entry)
/// and one `<protocol>_summary.csv` per evaluation (summary.csv's columns; a second summary of
/// the same protocol gets `<protocol>_2_summary.csv`). Fields are quoted as RFC 4180 asks,
/// numbers at full precision, each file written atomically.
core::Result<void> writeReportCsv(const ReportInputs& inputs, const std::string& dir);

}  // namespace gimballab::ui
