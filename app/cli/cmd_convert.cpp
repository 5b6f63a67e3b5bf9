// `convert FILE --out OUT.csv [--from-units ACC,GYR] [--rate-hz HZ] [--all-channels]`: any
// recording to the recording CSV (factory scaling applied for NilsPod: m/s^2 and deg/s).
#include <cmath>

#include "cli/command.hpp"
#include "core/io/recording_csv.hpp"
#include "core/io/recording_loader.hpp"

namespace gimballab::cli {

namespace {
struct ConvertOptions {
  std::string file;
  std::string out;
  std::string from_units;
  double rate_hz = 0.0;
  bool json = false;
  bool no_truth = false;
  bool all_channels = false;
};

int runConvert(const ConvertOptions& o) {
  int failed = kExitOk;
  auto rec = loadInput(o.file, o.from_units, o.rate_hz, failed);
  if (!rec) return failed;
  core::io::CsvWriteOptions wo;
  wo.truth = !o.no_truth;
  wo.all_channels = o.all_channels;
  if (auto w = core::io::writeRecordingCsv(*rec, o.out, wo); !w)
    return reportError(w.error().message);
  if (o.json) {
    printJson({{"file", o.file},
               {"out", o.out},
               {"format", rec->format},
               {"n_samples", rec->n()},
               {"sampling_rate_hz", rec->rate_hz},
               {"units",
                {{"acc", rec->units.acc}, {"gyr", rec->units.isSi() ? "deg/s" : rec->units.gyr}}},
               {"warnings", core::warningTexts(*rec)}});
  } else {
    std::cout << o.out << ": " << rec->n() << " samples at " << rec->rate_hz << " Hz from "
              << rec->format << " file " << o.file << " (metadata in " << o.out << ".json)\n";
    for (const auto& w : rec->warnings) std::cerr << "warning: " << w.message << "\n";
  }
  return kExitOk;
}
}  // namespace

void addConvert(CLI::App& app) {
  auto o = std::make_shared<ConvertOptions>();
  auto* sub = app.add_subcommand("convert",
                                 "Any recording to the recording CSV (t_s, acc m/s^2, gyr deg/s)");
  sub->add_option("file", o->file, "Recording (NilsPod .bin, CSV, BROAD .hdf5, session)")
      ->required();
  sub->add_option("--out", o->out, "Output recording CSV (metadata goes to OUT.json)")->required();
  sub->add_option("--from-units", o->from_units,
                  "Units of CSV columns without units, ACC,GYR (e.g. a.u.,a.u.)");
  sub->add_option("--rate-hz", o->rate_hz, "Sampling rate for CSVs without a time column, Hz");
  sub->add_flag("--no-truth", o->no_truth, "Leave out the ground-truth quaternion columns");
  sub->add_flag("--all-channels", o->all_channels,
                "Also write the optional tracks present: mag_x_uT.. (mag_x_au.. for raw NilsPod "
                "counts), ref_q_w..ref_q_z, movement (BROAD), baro, temp, analog_0.., ...");
  sub->add_flag("--json", o->json, "Print one JSON object");
  sub->callback([o] { exitCode() = runConvert(*o); });
}

}  // namespace gimballab::cli
