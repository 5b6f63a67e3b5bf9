#pragma once
/// \file report_writer.hpp
/// The PDF report (and its CSV tables) of a session file or of a folder of results: the
/// calibrations (imucal JSON, graded when their quality figures are there) and the evaluation
/// summaries (summary.json of `evaluate`), as paged HTML tables with per-step error charts,
/// written with QPdfWriter. The tables are core's result tables (calibrationTable,
/// sectionQualityTable, evaluationTable, summaryTable) and the CSV files go through core's
/// writer. Needs QtGui only, so the command line can use it with the offscreen platform.
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/calibration/calibration_info.hpp"
#include "core/result.hpp"

namespace gimballab::ui {

/// What goes into a report.
struct ReportInputs {
  std::string title = "GimbalLab report";  ///< first line of the report
  std::string source;                      ///< session file or folder it was collected from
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

/// Collects calibrations and evaluation summaries from a session file (*.gimbal: its stored
/// results and notes) or from a folder (searched recursively for calibration JSON,
/// `summary.json` files and `*.quality.json` next to calibrations, the form of
/// core/calibration/calibration_report.hpp qualityToJson). A summary that does not read back
/// (core::evaluation::resultFromJson) is left out with a note naming it. Errors: nothing
/// readable found, or an unreadable session (named).
core::Result<ReportInputs> collectReportInputs(const std::string& session_or_dir);

/// Writes the PDF (A4, vector text, charts as images). Needs a QGuiApplication.
core::Result<void> writeReportPdf(const ReportInputs& inputs, const std::string& pdf_path);

/// Writes the report's tables as CSV into `dir`: calibrations.csv (one row per matrix entry)
/// and one `<protocol>_summary.csv` per evaluation (summary.csv's columns; a second summary of
/// the same protocol gets `<protocol>_2_summary.csv`). Fields are quoted as RFC 4180 asks,
/// numbers at full precision, each file written atomically.
core::Result<void> writeReportCsv(const ReportInputs& inputs, const std::string& dir);

}  // namespace gimballab::ui
