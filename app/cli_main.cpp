// gimballab-cli: every computation of the GUI as a scriptable command (docs/CLI.md).
#include <CLI/CLI.hpp>
#include "core/json_text.hpp"
#include <cmath>

#include "cli/command.hpp"
#include "core/io/recording_loader.hpp"
#include "core/session/session_reader.hpp"

namespace gimballab::cli {

int& exitCode() {
  static int code = kExitOk;
  return code;
}

int reportError(const std::string& message) {
  std::cerr << "error: " << message << "\n";
  return kExitFailure;
}

int reportUsage(const std::string& message) {
  std::cerr << "error: " << message << "\n";
  return kExitUsage;
}

void printJson(const nlohmann::json& j) { std::cout << gimballab::core::jsonText(j, 2) << "\n"; }

std::string cliHint(const core::Error& e) {
  switch (e.kind) {
    case core::ErrorKind::Units: return " (pass --from-units ACC,GYR, e.g. --from-units a.u.,a.u.)";
    case core::ErrorKind::Rate: return " (pass --rate-hz HZ)";
    default: return {};
  }
}

std::optional<core::Recording> loadInput(const std::string& file, const std::string& from_units, double rate_hz,
                                         int& exit_code) {
  if (rate_hz < 0.0 || !std::isfinite(rate_hz)) {
    exit_code = reportUsage("--rate-hz must be a positive number");
    return std::nullopt;
  }
  core::io::LoadOptions lo;
  lo.rate_hz = rate_hz;
  if (!from_units.empty()) {
    auto u = core::io::parseFromUnits(from_units, lo);
    if (!u) {
      exit_code = reportUsage(u.error().message);
      return std::nullopt;
    }
    lo = *u;
  }
  auto rec = core::io::loadRecording(file, lo);
  if (!rec) {
    exit_code = reportError(rec.error().message + cliHint(rec.error()));
    return std::nullopt;
  }
  return std::move(*rec);
}

std::string parseParams(const std::vector<std::string>& items, std::map<std::string, double>& out) {
  for (const auto& item : items) {
    const auto eq = item.find('=');
    if (eq == std::string::npos || eq == 0) return "--param '" + item + "': expected k=v";
    const std::string key = item.substr(0, eq), value = item.substr(eq + 1);
    try {
      std::size_t used = 0;
      const double v = std::stod(value, &used);
      if (used != value.size()) throw std::invalid_argument(value);
      out[key] = v;
    } catch (const std::exception&) {
      return "--param '" + item + "': '" + value + "' is not a number";
    }
  }
  return {};
}

}  // namespace gimballab::cli

int main(int argc, char** argv) {
  using namespace gimballab::cli;
  // Session files (*.gimbal) load through the session store.
  gimballab::core::io::setSessionRecordingLoader(gimballab::core::session::loadSessionRecording);
  CLI::App app{"GimbalLab command line: IMU calibration and orientation evaluation on a 3-axis gimbal"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string(GIMBALLAB_VERSION));
  // commands: registered below in the order `--help` lists them
  addProtocols(app);
  addSimulate(app);
  addReport(app);
  addDemo(app);
  addInfo(app);
  addConvert(app);
  addOrient(app);
  addBroad(app);
  addFilters(app);
  addTune(app);
  addBench(app);
  addCalibrate(app);
  addApplyCal(app);
  addEvaluate(app);
  addAlign(app);
  addSession(app);
  addGimbalCal(app);
  addNoise(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kExitUsage;
  } catch (const std::exception& e) {
    return reportError(e.what());
  }
  return exitCode();
}
