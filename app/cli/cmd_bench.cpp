// `bench [--filter NAME] [--samples N] [--json]`: in-process throughput of the filters
// (ns per update) and of the parsers (MB/s).
#include <iomanip>

#include "cli/command.hpp"
#include "core/filters/filter_registry.hpp"
#include "core/filters/filter_speed.hpp"
#include "core/io/io_bench.hpp"

namespace gimballab::cli {

namespace {

struct BenchOptions {
  std::string filter;
  std::size_t samples = 200000;
  bool json = false;
};

int runBench(const BenchOptions& o) {
  if (!o.filter.empty()) {
    const auto* info = core::filters::findFilter(o.filter);
    if (!info) return reportUsage("--filter '" + o.filter + "': unknown filter");
    if (!info->streaming) return reportUsage("--filter '" + o.filter + "': batch-only filter, no per-update speed");
  }
  if (o.samples < 1000) return reportUsage("--samples must be at least 1000");
  const nlohmann::json filters = core::filters::measureFilterSpeed(o.filter, o.samples);
  if (filters.contains("error")) return reportError(filters["error"].get<std::string>());
  const nlohmann::json parsers = core::io::measureParserSpeed();
  if (o.json) {
    printJson({{"filters", filters}, {"parsers", parsers}});
    return kExitOk;
  }
  std::cout << "filters (ns per update, one thread):\n";
  for (const auto& [name, v] : filters.items())
    std::cout << "  " << std::left << std::setw(10) << name << std::right << std::fixed << std::setprecision(1)
              << std::setw(8) << v["ns_per_update"].get<double>() << "\n";
  std::cout << "parsers (MB/s):\n";
  for (const auto& [name, v] : parsers.items())
    if (v.is_object() && v.contains("mb_per_s"))
      std::cout << "  " << std::left << std::setw(10) << name << std::right << std::fixed << std::setprecision(1)
                << std::setw(8) << v["mb_per_s"].get<double>() << "\n";
  return kExitOk;
}

}  // namespace

void addBench(CLI::App& app) {
  auto o = std::make_shared<BenchOptions>();
  auto* sub = app.add_subcommand("bench", "Throughput of filters and parsers, measured in-process");
  sub->add_option("--filter", o->filter, "Only this filter");
  sub->add_option("--samples", o->samples, "Synthetic samples per filter run (default 200000)");
  sub->add_flag("--json", o->json, "Print one JSON object");
  sub->callback([o] { exitCode() = runBench(*o); });
}

}  // namespace gimballab::cli
