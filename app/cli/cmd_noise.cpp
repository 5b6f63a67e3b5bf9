// `noise FILE [--from-s S] [--to-s S] [--json]`: the overlapping Allan deviation of each channel
// of a static recording and the noise figures read off its slopes (docs/CLI.md,
// core/evaluation/allan.hpp). `simulate --protocol static-hold --hold-s S` makes such a recording.
#include <iomanip>
#include <memory>
#include <optional>
#include <sstream>

#include "cli/command.hpp"
#include "core/evaluation/allan.hpp"

namespace gimballab::cli {

namespace {

namespace ev = core::evaluation;

struct NoiseOptions {
  std::string file;
  std::optional<double> from_s, to_s;
  double rate_hz = 0.0;
  bool json = false;
};

int runNoise(const NoiseOptions& o) {
  int failed = kExitFailure;
  auto rec = loadInput(o.file, "", o.rate_hz, failed);
  if (!rec) return failed;
  if (rec->source_path.empty()) rec->source_path = o.file;
  auto r = ev::allanAnalysis(*rec, {}, o.from_s, o.to_s);
  if (!r) {
    const core::Error& e = r.error();
    if (e.kind == core::ErrorKind::Usage && e.where.field == "from_s")
      return reportUsage("--from-s: " + e.message);
    if (e.kind == core::ErrorKind::Usage && e.where.field == "to_s")
      return reportUsage("--to-s: " + e.message);
    return reportError(e.message + cliHint(e));
  }
  if (o.json) {
    printJson(ev::allanJson(*r));
    return kExitOk;
  }
  std::cout << o.file << ": " << r->n_samples << " samples at " << core::formatFixed(r->rate_hz, 2)
            << " Hz, " << core::formatFixed(r->to_s - r->from_s, 1) << " s\n\n";
  // The Allan curves: one column per channel.
  std::cout << std::setw(10) << "tau (s)";
  for (const auto& ch : r->channels) std::cout << std::setw(14) << ch.key;
  std::cout << "\n";
  for (std::size_t i = 0; i < r->taus_s.size(); ++i) {
    std::cout << std::setw(10) << core::formatFixed(r->taus_s[i], 3);
    for (const auto& ch : r->channels) {
      std::ostringstream v;
      v << std::scientific << std::setprecision(4) << ch.adev[i];
      std::cout << std::setw(14) << v.str();
    }
    std::cout << "\n";
  }
  std::cout << "\n" << core::plainText(ev::allanTable(*r));
  for (const auto& w : r->warnings) std::cerr << "warning: " << w.message << "\n";
  return kExitOk;
}

}  // namespace

void addNoise(CLI::App& app) {
  auto o = std::make_shared<NoiseOptions>();
  auto* sub = app.add_subcommand(
      "noise", "Allan deviation of a static recording: random walk, bias instability, rate random walk");
  sub->add_option("file", o->file, "Static recording (NilsPod .bin, CSV, session; acc m/s^2, gyr deg/s)")
      ->required();
  sub->add_option("--from-s", o->from_s, "Start of the analysed span, s (recording time). Default: the start");
  sub->add_option("--to-s", o->to_s, "End of the analysed span, s. Default: the end");
  sub->add_option("--rate-hz", o->rate_hz, "Sampling rate for CSVs without a time column, Hz");
  sub->add_flag("--json", o->json, "Print one JSON object (taus_s, adev, the figures)");
  sub->callback([o] { exitCode() = runNoise(*o); });
}

}  // namespace gimballab::cli
