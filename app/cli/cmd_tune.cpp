// `tune FILE... --filter NAME --param NAME=LO:HI:N [--param NAME2=LO:HI:N] [--log]
// [--metric broad|thesis] [--protocol NAME] [--json]`: a grid over one or two parameters of a
// filter, scored on every recording (core/evaluation/tuning.hpp). A `--param NAME=V` with a
// single value fixes that parameter for the whole grid.
#include <iomanip>

#include "cli/command.hpp"
#include "core/evaluation/tuning.hpp"
#include "core/io/recording_loader.hpp"

namespace gimballab::cli {

namespace {

namespace ev = core::evaluation;

struct TuneOptions {
  std::vector<std::string> files;
  std::string filter;
  std::vector<std::string> params;
  bool log = false;
  std::string metric;
  std::string protocol;
  bool json = false;
};

/// A number of `what`, or an error message.
std::string parseNumber(const std::string& text, const std::string& what, double& out) {
  try {
    std::size_t used = 0;
    out = std::stod(text, &used);
    if (used == text.size() && std::isfinite(out)) return {};
  } catch (const std::exception&) {
  }
  return what + ": '" + text + "' is not a finite number";
}

/// `NAME=LO:HI:N` into an axis, `NAME=V` into a fixed parameter; an error message otherwise.
std::string parseTuneParam(const std::string& item, bool log, std::vector<ev::TuneAxis>& axes,
                           std::map<std::string, double>& fixed) {
  const std::string what = "--param '" + item + "'";
  const auto eq = item.find('=');
  if (eq == std::string::npos || eq == 0) return what + ": expected NAME=LO:HI:N";
  const std::string name = item.substr(0, eq), spec = item.substr(eq + 1);
  std::vector<std::string> parts;
  for (std::size_t a = 0;;) {
    const std::size_t b = spec.find(':', a);
    parts.push_back(spec.substr(a, b == std::string::npos ? std::string::npos : b - a));
    if (b == std::string::npos) break;
    a = b + 1;
  }
  if (parts.size() == 1) {
    double v = 0.0;
    if (std::string e = parseNumber(parts[0], what, v); !e.empty()) return e;
    fixed[name] = v;
    return {};
  }
  if (parts.size() != 3) return what + ": expected NAME=LO:HI:N (N values from LO to HI)";
  ev::TuneAxis axis;
  axis.param = name;
  axis.log = log;
  if (std::string e = parseNumber(parts[0], what + " LO", axis.lo); !e.empty()) return e;
  if (std::string e = parseNumber(parts[1], what + " HI", axis.hi); !e.empty()) return e;
  const std::string& n = parts[2];
  if (n.empty() || n.size() > 6 || n.find_first_not_of("0123456789") != std::string::npos ||
      std::stoi(n) < 1)
    return what + ": N must be a whole number >= 1, got '" + n + "'";
  axis.n = std::stoi(n);
  axes.push_back(axis);
  return {};
}

std::string num(double v, int prec) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(prec) << v;
  return s.str();
}

std::string paramText(const std::map<std::string, double>& p) {
  std::string s;
  for (const auto& [k, v] : p) {
    std::ostringstream o;
    o << v;
    s += (s.empty() ? "" : " ") + k + "=" + o.str();
  }
  return s;
}

int runTune(const TuneOptions& o) {
  ev::TuneRequest q;
  q.filter = o.filter;
  for (const auto& item : o.params)
    if (std::string e = parseTuneParam(item, o.log, q.axes, q.base_params); !e.empty())
      return reportUsage(e);
  if (q.axes.empty()) return reportUsage("--param: give one or two grids NAME=LO:HI:N");
  if (q.axes.size() > 2)
    return reportUsage("--param: at most two grids, got " + std::to_string(q.axes.size()));
  if (!o.metric.empty() && o.metric != "broad" && o.metric != "thesis")
    return reportUsage("--metric '" + o.metric + "': expected broad or thesis");
  q.protocol = o.protocol;
  // Check the grid before loading anything (the metric is only known after loading).
  {
    ev::TuneRequest check = q;
    check.metric = o.metric.empty() ? (o.protocol.empty() ? "broad" : "thesis") : o.metric;
    if (auto c = ev::checkTuneRequest(check); !c) return reportUsage(c.error().message);
  }

  std::vector<core::Recording> inputs;
  bool all_broad = true;
  for (const auto& file : o.files) {
    auto rec = core::io::loadRecording(file);
    if (!rec) return reportError(rec.error().message);
    if (rec->source_path.empty()) rec->source_path = file;
    all_broad = all_broad && !rec->ref_q_ES.empty() && !rec->movement.empty();
    inputs.push_back(std::move(*rec));
  }
  q.metric = !o.metric.empty() ? o.metric : (all_broad ? "broad" : "thesis");
  if (q.metric == "thesis" && q.protocol.empty())
    return reportUsage(
        "--metric thesis needs --protocol NAME (the evaluation protocol of the recordings)");
  // BROAD's own initialisation for its metric (as `broad --init first`), the evaluation's
  // default (median of the first 100 samples) for the thesis metric.
  q.init = q.metric == "broad" ? core::filters::InitMode::BroadFirst
                               : core::filters::InitMode::Median100;

  auto r = ev::tuneFilter(q, inputs);
  if (!r) {
    if (r.error().kind == core::ErrorKind::Usage) return reportUsage(r.error().message);
    return reportError(r.error().message);
  }
  const ev::TunePoint& best = r->grid[r->best];
  if (o.json) {
    nlohmann::json grid = nlohmann::json::array();
    for (const auto& p : r->grid)
      grid.push_back(
          {{"params", p.params}, {"mean_rmse_deg", p.mean_rmse_deg}, {"rmse_deg", p.rmse_deg}});
    printJson({{"filter", r->filter},
               {"metric", r->metric},
               {"files", o.files},
               {"fixed_params", q.base_params},
               {"grid", grid},
               {"best", {{"params", best.params}, {"mean_rmse_deg", best.mean_rmse_deg}}}});
    return kExitOk;
  }
  std::cout << "Tuning " << r->filter << " on " << inputs.size() << " recording(s), metric "
            << r->metric
            << (r->metric == "broad"
                    ? " (mean BROAD inclination RMSE; BROAD: Laidig et al. 2021, CC BY 4.0)"
                    : " (mean RMSE over the steps of " + q.protocol + ")");
  if (!q.base_params.empty()) std::cout << ", fixed " << paramText(q.base_params);
  std::cout << "\n";
  const auto& a0 = r->axes[0];
  const auto v0 = a0.values();
  if (r->axes.size() == 1) {
    std::cout << std::setw(12) << a0.param << "  mean RMSE deg\n";
    for (std::size_t i = 0; i < r->grid.size(); ++i)
      std::cout << std::setw(12) << num(v0[i], 6) << "  " << std::setw(13)
                << num(r->grid[i].mean_rmse_deg, 3) << (i == r->best ? "  <- best" : "") << "\n";
  } else {
    const auto& a1 = r->axes[1];
    const auto v1 = a1.values();
    std::cout << "mean RMSE deg, rows " << a0.param << ", columns " << a1.param << "\n";
    std::cout << std::setw(12) << (a0.param + "\\" + a1.param);
    for (double v : v1) std::cout << std::setw(10) << num(v, 4);
    std::cout << "\n";
    for (std::size_t i = 0; i < v0.size(); ++i) {
      std::cout << std::setw(12) << num(v0[i], 6);
      for (std::size_t j = 0; j < v1.size(); ++j) {
        const std::size_t k = i * v1.size() + j;
        std::cout << std::setw(9) << num(r->grid[k].mean_rmse_deg, 3) << (k == r->best ? "*" : " ");
      }
      std::cout << "\n";
    }
  }
  std::cout << "best: " << paramText(best.params) << ", mean RMSE " << num(best.mean_rmse_deg, 3)
            << " deg\n";
  return kExitOk;
}

}  // namespace

void addTune(CLI::App& app) {
  auto o = std::make_shared<TuneOptions>();
  auto* sub =
      app.add_subcommand("tune", "Grid search over one or two filter parameters on recordings");
  sub->add_option("files", o->files,
                  "Recordings (BROAD trials, or evaluation sessions with --protocol)")
      ->required();
  sub->add_option("--filter", o->filter, "Filter name (see `filters`)")->required();
  sub->add_option("--param", o->params,
                  "Grid NAME=LO:HI:N (N values, LO to HI inclusive; once or twice), "
                  "or NAME=V to fix a parameter")
      ->required()
      ->allow_extra_args(false);  // one value per --param, so that the files may follow it
  sub->add_flag("--log", o->log, "Space the grid values logarithmically");
  sub->add_option("--metric", o->metric, "broad (default for BROAD trials) or thesis");
  sub->add_option("--protocol", o->protocol,
                  "Evaluation protocol of the recordings (thesis metric)");
  sub->add_flag("--json", o->json, "Print one JSON object");
  sub->callback([o] { exitCode() = runTune(*o); });
}

}  // namespace gimballab::cli
