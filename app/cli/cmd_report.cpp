// `report SESSION_OR_DIR --out REPORT.pdf [--csv DIR] [--json]`: the PDF report of a session or
// a folder of results (calibration JSON, evaluation summary.json).
#include <QApplication>
#include <cstdlib>

#include "cli/command.hpp"
#include "ui/report_writer.hpp"

namespace gimballab::cli {

/// The report's charts are QCustomPlot widgets, so `report` and `demo` start a QApplication on
/// the offscreen platform (no display); the other commands never start Qt.
void ensureReportApplication() {
  if (QApplication::instance()) return;
  if (!std::getenv("QT_QPA_PLATFORM")) setenv("QT_QPA_PLATFORM", "offscreen", 1);
  static int argc = 1;
  static char name[] = "gimballab-cli";
  static char* argv[] = {name, nullptr};
  new QApplication(argc, argv);
}

int writeReport(const std::string& source, const std::string& pdf, const std::string& csv_dir, std::ostream& log,
                nlohmann::json* json) {
  ensureReportApplication();
  auto inputs = ui::collectReportInputs(source);
  if (!inputs) return reportError(inputs.error().message);
  ui::ReportOutput written;
  if (!pdf.empty()) {
    auto r = ui::writeReportPdf(*inputs, pdf);
    if (!r) return reportError(r.error().message);
    written = *r;
  }
  if (!csv_dir.empty())
    if (auto r = ui::writeReportCsv(*inputs, csv_dir); !r) return reportError(r.error().message);
  if (json) {
    nlohmann::json items = nlohmann::json::array();
    for (const auto& i : written.items) items.push_back({{"kind", i.kind}, {"source", i.source}});
    *json = {{"pdf", pdf.empty() ? nlohmann::json() : nlohmann::json(pdf)}, {"pages", written.pages}, {"items", items}};
    return kExitOk;
  }
  log << "report of " << source << ": " << inputs->calibrations.size() << " calibration(s), "
      << inputs->evaluations.size() << " evaluation(s)";
  if (!pdf.empty()) log << " -> " << pdf << " (" << written.pages << " pages)";
  if (!csv_dir.empty()) log << " (CSV tables in " << csv_dir << ")";
  log << "\n";
  return kExitOk;
}

namespace {
struct ReportOptions {
  std::string source, out, csv;
  bool json = false;
};
}  // namespace

void addReport(CLI::App& app) {
  auto o = std::make_shared<ReportOptions>();
  auto* sub = app.add_subcommand("report", "PDF report (and CSV tables) of a session file or a folder of results");
  sub->add_option("SESSION_OR_DIR", o->source, "Session file (*.gimbal) or folder with calibration / summary.json files")->required();
  sub->add_option("--out", o->out, "PDF to write");
  sub->add_option("--csv", o->csv, "Also write the tables as CSV into this folder");
  sub->add_flag("--json", o->json, "Print the PDF, its page count and its items as JSON");
  sub->callback([o] {
    if (o->out.empty() && o->csv.empty()) {
      exitCode() = reportUsage("report: give --out REPORT.pdf and/or --csv DIR");
      return;
    }
    nlohmann::json j;
    exitCode() = writeReport(o->source, o->out, o->csv, std::cout, o->json ? &j : nullptr);
    if (o->json && exitCode() == kExitOk) printJson(j);
  });
}

}  // namespace gimballab::cli
