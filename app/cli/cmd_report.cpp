// `report SESSION_OR_DIR --out REPORT.pdf [--csv DIR]`: the PDF report of a session or a folder
// of results (calibration JSON, evaluation summary.json).
#include <QGuiApplication>
#include <cstdlib>

#include "cli/command.hpp"
#include "ui/report_writer.hpp"

namespace gimballab::cli {

int writeReport(const std::string& source, const std::string& pdf, const std::string& csv_dir, std::ostream& log) {
  // The report draws text and charts with QtGui: no display is needed.
  if (!std::getenv("QT_QPA_PLATFORM")) setenv("QT_QPA_PLATFORM", "offscreen", 1);
  static int argc = 1;
  static char name[] = "gimballab-cli";
  static char* argv[] = {name, nullptr};
  if (!QGuiApplication::instance()) new QGuiApplication(argc, argv);
  auto inputs = ui::collectReportInputs(source);
  if (!inputs) return reportError(inputs.error().message);
  if (!pdf.empty())
    if (auto r = ui::writeReportPdf(*inputs, pdf); !r) return reportError(r.error().message);
  if (!csv_dir.empty())
    if (auto r = ui::writeReportCsv(*inputs, csv_dir); !r) return reportError(r.error().message);
  log << "report of " << source << ": " << inputs->calibrations.size() << " calibration(s), "
            << inputs->evaluations.size() << " evaluation(s)";
  if (!pdf.empty()) log << " -> " << pdf;
  if (!csv_dir.empty()) log << " (CSV tables in " << csv_dir << ")";
  log << "\n";
  return kExitOk;
}

namespace {
struct ReportOptions {
  std::string source, out, csv;
};
}  // namespace

void addReport(CLI::App& app) {
  auto o = std::make_shared<ReportOptions>();
  auto* sub = app.add_subcommand("report", "PDF report (and CSV tables) of a session file or a folder of results");
  sub->add_option("SESSION_OR_DIR", o->source, "Session file (*.gimbal) or folder with calibration / summary.json files")->required();
  sub->add_option("--out", o->out, "PDF to write");
  sub->add_option("--csv", o->csv, "Also write the tables as CSV into this folder");
  sub->callback([o] {
    if (o->out.empty() && o->csv.empty()) {
      exitCode() = reportUsage("report: give --out REPORT.pdf and/or --csv DIR");
      return;
    }
    exitCode() = writeReport(o->source, o->out, o->csv, std::cout);
  });
}

}  // namespace gimballab::cli
