// `evaluate FILE... --protocol NAME [--filters gyro,madgwick,mahony] [--cal CAL.json]
// [--sensor-label-from id|file] [--param filter.k=v ...] [--sections thesis|rest]
// [--aggregate steps|repetitions] [--ci 95 [--bootstrap N] [--seed S]] --out DIR [--json]`:
// the thesis-style evaluation of one or more
// repetitions (CLI contract). Files with the same sensor label are the repetitions of that sensor,
// in the order given. Writes DIR/steps.csv, DIR/summary.csv and DIR/summary.json.
#include <algorithm>
#include <filesystem>
#include <memory>
#include <optional>

#include "cli/command.hpp"
#include "core/calibration/calibration_info.hpp"
#include "core/evaluation/bootstrap.hpp"
#include "core/evaluation/evaluation.hpp"
#include "core/evaluation/evaluation_tables.hpp"
#include "core/filters/filter_registry.hpp"
#include "core/io/recording_loader.hpp"
#include "core/protocols/protocol.hpp"

namespace gimballab::cli {

namespace {

namespace ev = core::evaluation;
namespace fs = std::filesystem;

struct EvaluateOptions {
  std::vector<std::string> files;
  std::string protocol;
  std::string filters = "gyro,madgwick,mahony";
  std::string cal;
  std::string gimbal;  // --gimbal GIMBAL.json: reference from the calibrated gimbal model
  std::string label_from = "id";
  std::vector<std::string> params;
  std::string sections = "rest";
  std::string aggregate = "steps";
  std::string init = "median100";
  std::string out;
  unsigned threads = 0;
  double ci_pct = 0.0;  // --ci: bootstrap intervals at this level, %; 0 = none
  int bootstrap = 2000;
  uint64_t seed = 1;
  bool json = false;
};

std::vector<std::string> splitComma(const std::string& s) {
  std::vector<std::string> out;
  std::size_t a = 0;
  while (a <= s.size()) {
    const std::size_t b = std::min(s.find(',', a), s.size());
    if (b > a) out.push_back(s.substr(a, b - a));
    a = b + 1;
  }
  return out;
}

int runEvaluate(const EvaluateOptions& o) {
  ev::EvaluationOptions eo;
  eo.threads = o.threads;
  if (auto m = ev::sectionMethodFromName(o.sections); m)
    eo.sections = *m;
  else
    return reportUsage("--sections: " + m.error().message);
  if (auto a = ev::aggregationFromName(o.aggregate); a)
    eo.aggregation = *a;
  else
    return reportUsage("--aggregate: " + a.error().message);
  if (o.init == "median100")
    eo.init = core::filters::InitMode::Median100;
  else if (o.init == "first")
    eo.init = core::filters::InitMode::First;
  else
    return reportUsage("--init '" + o.init + "': expected median100 or first");
  ev::BootstrapParams bp;
  if (o.ci_pct != 0.0) {
    bp.level_pct = o.ci_pct;
    bp.n_resamples = o.bootstrap;
    bp.seed = o.seed;
    if (const auto p = bp.validate(); !p.empty())
      return reportUsage((o.ci_pct <= 0.0 || o.ci_pct >= 100.0 ? "--ci: " : "--bootstrap: ") +
                         p.front());
  }
  if (o.label_from != "id" && o.label_from != "file")
    return reportUsage("--sensor-label-from '" + o.label_from + "': expected id or file");

  eo.filters.clear();
  for (const auto& name : splitComma(o.filters)) eo.filters.push_back({name, {}});
  if (eo.filters.empty()) return reportUsage("--filters: no filter given");
  std::map<std::string, double> params;
  if (const std::string e = parseParams(o.params, params); !e.empty()) return reportUsage(e);
  for (const auto& [key, value] : params) {
    const auto dot = key.find('.');
    if (dot == std::string::npos || dot == 0 || dot + 1 == key.size())
      return reportUsage("--param '" + key + "': expected filter.k=v, e.g. madgwick.beta=0.1");
    const std::string filter = key.substr(0, dot);
    auto it = std::find_if(eo.filters.begin(), eo.filters.end(),
                           [&](const auto& f) { return f.name == filter; });
    if (it == eo.filters.end())
      return reportUsage("--param '" + key + "': filter '" + filter + "' is not in --filters " +
                         o.filters);
    it->params[key.substr(dot + 1)] = value;
  }
  for (const auto& f : eo.filters)
    if (auto c = core::filters::checkFilterParams(f.name, f.params); !c)
      return reportUsage(c.error().message);

  auto protocol = core::protocols::findProtocol(o.protocol);
  if (!protocol) return reportUsage("--protocol: " + protocol.error().message);

  if (!o.cal.empty()) {
    auto c = core::calibration::readCalibrationFile(o.cal);
    if (!c) return reportError(c.error().message);
    eo.calibration = c->info;
  }
  if (!o.gimbal.empty()) {
    auto g = core::gimbal::readGimbalFile(o.gimbal);
    if (!g) return reportError(g.error().message);
    eo.gimbal = *g;
  }

  std::vector<ev::EvaluationInput> inputs;
  std::map<std::string, int> reps;
  std::vector<std::string> warnings;
  for (const auto& file : o.files) {
    auto rec = core::io::loadRecording(file);
    if (!rec) return reportError(rec.error().message);
    ev::EvaluationInput in;
    in.recording = std::move(*rec);
    if (in.recording.source_path.empty()) in.recording.source_path = file;
    if (o.label_from == "file") {
      in.sensor = fs::path(file).stem().string();
    } else {
      in.sensor = in.recording.sensor_id;
      if (in.sensor.empty()) {
        in.sensor = fs::path(file).stem().string();
        warnings.push_back(file + ": no sensor id in the file, labelled by its name '" + in.sensor +
                           "'");
      }
    }
    in.repetition = ++reps[in.sensor];
    inputs.push_back(std::move(in));
  }

  auto r = ev::evaluate(inputs, *protocol, eo);
  if (!r) return reportError(r.error().message);
  for (const auto& w : warnings) r->diagnostics.push_back(w);

  const fs::path dir(o.out);
  std::vector<ev::InputLabel> labels = ev::inputLabels(inputs);
  for (std::size_t i = 0; i < labels.size() && i < o.files.size(); ++i) labels[i].file = o.files[i];
  std::optional<ev::EvaluationIntervals> ci;
  if (o.ci_pct != 0.0) {
    auto c = ev::bootstrapEvaluation(*r, bp);
    if (!c) return reportError(c.error().message);
    ci = std::move(*c);
  }
  if (auto w = ci ? ev::writeEvaluationFolder(o.out, *r, labels, *ci)
                  : ev::writeEvaluationFolder(o.out, *r, labels);
      !w)
    return reportError(w.error().message);

  if (o.json) {
    nlohmann::json j = ev::summaryJson(*r, labels);
    if (ci) ev::addIntervalsToSummary(j, *ci);
    j["out"] = o.out;
    printJson(j);
    return kExitOk;
  }
  std::cout << r->protocol << ": " << inputs.size() << " recording(s), " << r->sensors.size()
            << " sensor(s)\n"
            << core::plainText(ci ? ev::evaluationTable(*r, *protocol, *ci)
                                  : ev::evaluationTable(*r, *protocol));
  if (ci && !ci->comparisons.empty()) std::cout << "\n" << core::plainText(ev::comparisonTable(*ci));
  std::cout << "wrote " << (dir / "steps.csv").string() << ", " << (dir / "summary.csv").string()
            << ", " << (dir / "summary.json").string() << "\n";
  for (const auto& w : warnings) std::cerr << "warning: " << w << "\n";
  return kExitOk;
}

}  // namespace

void addEvaluate(CLI::App& app) {
  auto o = std::make_shared<EvaluateOptions>();
  auto* sub = app.add_subcommand(
      "evaluate", "Thesis-style evaluation of repetitions of an evaluation protocol");
  sub->add_option("files", o->files, "Recordings (repetitions; same sensor label = same sensor)")
      ->required();
  sub->add_option("--protocol", o->protocol,
                  "Protocol name, e.g. steps18-pitch, defined-steps-roll")
      ->required();
  sub->add_option("--filters", o->filters, "Comma-separated filters. Default gyro,madgwick,mahony");
  sub->add_option("--cal", o->cal, "imucal calibration JSON applied to every recording first");
  sub->add_option("--gimbal", o->gimbal,
                  "Gimbal model of gimbal-cal (GIMBAL.json): reference orientations from it");
  sub->add_option("--sensor-label-from", o->label_from,
                  "Sensor label from the file's sensor id (id, default) or the file name (file)");
  sub->add_option("--param", o->params,
                  "Filter parameter filter.k=v (repeatable), e.g. madgwick.beta=0.1");
  sub->add_option(
      "--sections", o->sections,
      "Static sections: rest (rest detector, default) or thesis (peaks of dw of each filter)");
  sub->add_option("--aggregate", o->aggregate,
                  "steps (RMSE over repetitions per step, default) or repetitions (RMSE over steps "
                  "per repetition)");
  sub->add_option("--init", o->init, "Initial orientation: median100 (thesis, default) or first");
  sub->add_option("--threads", o->threads,
                  "Worker threads for the filter runs (0 = all cores, default)");
  sub->add_option("--out", o->out, "Output directory")->required();
  sub->add_option("--ci", o->ci_pct,
                  "Bootstrap confidence intervals of every RMSE at this level, %, e.g. 95 "
                  "(bias-corrected expanded percentile, over repetitions; adds "
                  "rmse_*_ci_lo/hi_deg to summary.csv and paired filter comparisons to "
                  "summary.json)");
  sub->add_option("--bootstrap", o->bootstrap, "Bootstrap resamples with --ci. Default 2000");
  sub->add_option("--seed", o->seed, "Seed of the bootstrap resampling with --ci. Default 1");
  sub->add_flag("--json", o->json, "Print summary.json on stdout");
  sub->callback([o] { exitCode() = runEvaluate(*o); });
}

}  // namespace gimballab::cli
