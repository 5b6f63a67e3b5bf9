// `apply-cal FILE --cal CAL.json --out OUT.csv [--from-units ACC,GYR] [--rate-hz HZ] [--json]`:
// the calibrated recording (acc m/s^2, gyr deg/s in the CSV), refusing data in other units than
// the calibration's from-units.
#include <cmath>

#include "cli/command.hpp"
#include "core/calibration/calibration_info.hpp"
#include "core/io/recording_csv.hpp"
#include "core/io/recording_loader.hpp"

namespace gimballab::cli {

namespace {

namespace cal = core::calibration;

struct ApplyCalOptions {
  std::string file;
  std::string cal;
  std::string out;
  std::string from_units;
  double rate_hz = 0.0;
  bool allow_unknown_units = false;
  bool json = false;
};

int runApplyCal(const ApplyCalOptions& o) {
  if (o.rate_hz < 0.0 || !std::isfinite(o.rate_hz))
    return reportUsage("--rate-hz must be a positive number");
  auto c = cal::readCalibrationFile(o.cal);
  if (!c) return reportError(c.error().message);
  int failed = kExitOk;
  auto rec = loadInput(o.file, o.from_units, o.rate_hz, failed);
  if (!rec) return failed;
  cal::ApplyOptions ao;
  ao.allow_unknown_from_units = o.allow_unknown_units;
  auto out = cal::applyCalibration(*rec, c->info, ao);
  if (!out) return reportError(o.file + " with " + o.cal + ": " + out.error().message);
  out->metadata["calibration_file"] = o.cal;
  if (auto w = core::io::writeRecordingCsv(*out, o.out); !w) return reportError(w.error().message);
  if (o.json) {
    printJson({{"file", o.file},
               {"cal", o.cal},
               {"out", o.out},
               {"n_samples", out->n()},
               {"sampling_rate_hz", out->rate_hz},
               {"from_units", {{"acc", rec->units.acc}, {"gyr", rec->units.gyr}}},
               {"cal_type", std::string(cal::calTypeName(c->info.cal_type))},
               {"cal_format_version", c->format_version},
               {"notices", c->notices},
               {"warnings", core::warningTexts(*rec)}});
  } else {
    std::cout << o.out << ": " << out->n() << " calibrated samples (acc m/s^2, gyr deg/s) from "
              << o.file << " with " << o.cal << "\n";
    for (const auto& n : c->notices) std::cerr << "note: " << n << "\n";
    for (const auto& w : rec->warnings) std::cerr << "warning: " << w.message << "\n";
  }
  return kExitOk;
}

}  // namespace

void addApplyCal(CLI::App& app) {
  auto o = std::make_shared<ApplyCalOptions>();
  auto* sub = app.add_subcommand("apply-cal", "Apply an imucal calibration JSON to a recording");
  sub->add_option("file", o->file,
                  "Recording (NilsPod .bin, CSV, ...), in the calibration's from-units")
      ->required();
  sub->add_option("--cal", o->cal, "Calibration JSON (imucal format 2.0.0, 2.0 or 1)")->required();
  sub->add_option("--out", o->out, "Output recording CSV (metadata goes to OUT.json)")->required();
  sub->add_option("--from-units", o->from_units,
                  "Units of raw CSV columns, ACC,GYR (e.g. a.u.,a.u.)");
  sub->add_option("--rate-hz", o->rate_hz, "Sampling rate for CSVs without a time column, Hz");
  sub->add_flag("--allow-unknown-units", o->allow_unknown_units,
                "Apply a calibration that does not state its from-units (format 1) anyway");
  sub->add_flag("--json", o->json, "Print one JSON object");
  sub->callback([o] { exitCode() = runApplyCal(*o); });
}

}  // namespace gimballab::cli
