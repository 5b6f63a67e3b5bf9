// `filters [--json]`: the filter registry, i.e. the names, titles and parameters (unit, default,
// range) of the orientation filters every command and the app offer.
#include <cmath>
#include <iomanip>

#include "cli/command.hpp"
#include "core/filters/filter_registry.hpp"

namespace gimballab::cli {

namespace {

namespace flt = core::filters;

struct FiltersOptions {
  bool json = false;
};

/// A range bound, null when unbounded.
nlohmann::json bound(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

std::string boundText(double v) {
  if (!std::isfinite(v)) return v < 0 ? "-inf" : "inf";
  std::ostringstream s;
  s << v;
  return s.str();
}

int runFilters(const FiltersOptions& o) {
  const auto& all = flt::listFilters();
  if (o.json) {
    nlohmann::json list = nlohmann::json::array();
    for (const auto& f : all) {
      nlohmann::json params = nlohmann::json::array();
      for (const auto& p : f.params)
        params.push_back({{"name", p.name},
                          {"unit", p.unit},
                          {"default", p.default_value},
                          {"min", bound(p.min_value)},
                          {"max", bound(p.max_value)}});
      list.push_back(
          {{"name", f.name}, {"title", f.title.empty() ? f.name : f.title}, {"params", params}});
    }
    printJson({{"filters", list}});
    return kExitOk;
  }
  for (const auto& f : all) {
    std::cout << f.name << "  -  " << (f.title.empty() ? f.name : f.title) << ": " << f.description
              << "\n";
    for (const auto& p : f.params)
      std::cout << "    " << std::left << std::setw(32) << p.name << std::right << std::setw(10)
                << p.default_value << " " << std::left << std::setw(15) << p.unit << std::right
                << " [" << boundText(p.min_value) << ", " << boundText(p.max_value) << "]  "
                << p.description << "\n";
  }
  return kExitOk;
}

}  // namespace

void addFilters(CLI::App& app) {
  auto o = std::make_shared<FiltersOptions>();
  auto* sub = app.add_subcommand("filters",
                                 "List the orientation filters with their parameters, units, "
                                 "defaults and ranges");
  sub->add_flag("--json", o->json, "Print one JSON object");
  sub->callback([o] { exitCode() = runFilters(*o); });
}

}  // namespace gimballab::cli
