// `broad TRIAL.hdf5... --filter NAME [--param k=v ...] [--init first|median100] [--json]`: the
// BROAD benchmark metric per trial and the mean (BROAD: Laidig, Caruso, Cereatti, Seel, Data
// 6(7):72, 2021, CC BY 4.0).
#include <cmath>
#include <iomanip>

#include "cli/command.hpp"
#include "core/filters/broad_metric.hpp"
#include "core/filters/filter_registry.hpp"
#include "core/io/recording_loader.hpp"

namespace gimballab::cli {

namespace {

namespace flt = core::filters;

struct BroadOptions {
  std::vector<std::string> files;
  std::string filter;
  std::vector<std::string> params;
  std::string init = "first";
  bool json = false;
};

int runBroad(const BroadOptions& o) {
  std::map<std::string, double> params;
  if (const std::string e = parseParams(o.params, params); !e.empty()) return reportUsage(e);
  if (auto c = flt::checkFilterParams(o.filter, params); !c) return reportUsage(c.error().message);
  flt::InitMode init;
  if (o.init == "first") init = flt::InitMode::BroadFirst;  // BROAD's own: first acc and mag sample
  else if (o.init == "median100") init = flt::InitMode::Median100;
  else return reportUsage("--init '" + o.init + "': expected first or median100");

  nlohmann::json trials = nlohmann::json::array();
  double sum = 0.0;
  for (const std::string& file : o.files) {
    auto rec = core::io::loadRecording(file);
    if (!rec) return reportError(rec.error().message);
    if (rec->ref_q_ES.empty() || rec->movement.empty())
      return reportError(file + ": not a BROAD trial (no opt_quat reference or movement mask)");
    auto q = flt::runFilter(o.filter, params, *rec, init);
    if (!q) return reportError(file + ": " + q.error().message);
    auto e = flt::broadErrors(*q, *rec);
    if (!e) return reportError(e.error().message);
    sum += e->inclination_rmse_deg;
    trials.push_back({{"file", file},
                      {"n_samples", rec->n()},
                      {"inclination_rmse_deg", e->inclination_rmse_deg},
                      {"heading_rmse_deg", e->heading_rmse_deg},
                      {"total_rmse_deg", e->total_rmse_deg},
                      {"n_movement", e->n_movement},
                      {"n_scored", e->n_scored}});
  }
  const double mean = sum / static_cast<double>(o.files.size());
  if (o.json) {
    nlohmann::json pj = nlohmann::json::object();
    for (const auto& [k, v] : params) pj[k] = v;
    printJson({{"trials", trials},
               {"mean_inclination_rmse_deg", mean},
               {"filter", o.filter},
               {"params", pj},
               {"init", o.init},
               {"note", "6D filter: heading and total errors include the arbitrary heading of the filter's "
                        "earth frame; only inclination is scored"}});
    return kExitOk;
  }
  std::cout << "BROAD inclination RMSE, filter " << o.filter << ", init " << o.init
            << " (BROAD: Laidig et al. 2021, CC BY 4.0)\n";
  for (const auto& t : trials)
    std::cout << std::fixed << std::setprecision(3) << std::setw(8) << t["inclination_rmse_deg"].get<double>()
              << " deg  " << t["file"].get<std::string>() << " (" << t["n_scored"].get<std::size_t>()
              << " scored samples)\n";
  std::cout << std::fixed << std::setprecision(3) << std::setw(8) << mean << " deg  mean over " << o.files.size()
            << " trial(s)\n";
  return kExitOk;
}

}  // namespace

void addBroad(CLI::App& app) {
  auto o = std::make_shared<BroadOptions>();
  auto* sub = app.add_subcommand("broad", "BROAD benchmark metric (inclination RMSE) of a filter on trials");
  sub->add_option("trials", o->files, "BROAD trial files (.hdf5)")->required();
  sub->add_option("--filter", o->filter, "Filter name (gyro, madgwick, mahony, vqf, vqf_basic, vqf_offline)")
      ->required();
  // One value per --param (repeat the flag), so that trial files may follow it.
  sub->add_option("--param", o->params, "Filter parameter k=v (repeatable), e.g. beta=0.03")->allow_extra_args(false);
  sub->add_option("--init", o->init, "Initial orientation: first (BROAD's protocol, default) or median100");
  sub->add_flag("--json", o->json, "Print one JSON object");
  sub->callback([o] { exitCode() = runBroad(*o); });
}

}  // namespace gimballab::cli
