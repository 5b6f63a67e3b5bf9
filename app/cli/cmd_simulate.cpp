// `simulate`: a synthetic session of a protocol on the simulated gimbal.
#include <fstream>
#include "core/json_text.hpp"

#include "cli/command.hpp"
#include "core/atomic_file.hpp"
#include "core/io/recording_csv.hpp"
#include "core/protocols/protocol_simulator.hpp"

namespace gimballab::cli {

namespace {
struct SimulateOptions {
  std::string protocol, out, imu = "typical", gimbal = "none", sections_out, truth_out, sensor_id;
  uint64_t seed = 1;
  double rate_hz = 204.8;
  double hold_s = 0.0;  // > 0: every static step holds this long (static-hold's duration)
  bool truth = false, json = false, exact_timing = false;
};

template <class Errors>
core::Result<Errors> errorsFrom(const std::string& spec, uint64_t seed, const char* what) {
  if (spec == "none") return Errors::none();
  if (spec == "typical") return Errors::typical(seed);
  std::ifstream in(spec);
  if (!in) return core::fail(std::string(what) + " '" + spec + "': not none, typical or a readable JSON file");
  nlohmann::json j;
  try {
    in >> j;
  } catch (const std::exception& e) {
    return core::fail(spec + ": not valid JSON (" + e.what() + ")");
  }
  return Errors::fromJson(j, spec);
}

bool writeJsonFile(const std::string& path, const nlohmann::json& j) {
  return core::writeFileAtomic(path, core::jsonText(j, 2) + "\n").has_value();
}

int runSimulate(const SimulateOptions& o) {
  using namespace core;
  auto protocol = protocols::findProtocol(o.protocol);
  if (!protocol) return reportError(protocol.error().message);
  if (!(o.rate_hz > 0.0) || o.rate_hz > 10000.0) return reportUsage("--rate-hz must be in (0, 10000]");
  if (o.hold_s != 0.0) {
    // Bounded so that a typo cannot fill the disk: a day at 204.8 Hz is 17.7 M samples.
    if (!(o.hold_s > 0.0) || o.hold_s > 86400.0) return reportUsage("--hold-s must be in (0, 86400] s");
    if (protocol->staticSteps().empty())
      return reportUsage("--hold-s: protocol '" + protocol->name + "' has no static step");
    for (const std::size_t i : protocol->staticSteps()) protocol->steps[i].hold_s = o.hold_s;
  }
  gimbal::SimulationParams params;
  params.rate_hz = o.rate_hz;
  params.seed = o.seed;
  auto imu = errorsFrom<gimbal::ImuErrors>(o.imu, o.seed, "--imu-errors");
  if (!imu) return reportError(imu.error().message);
  auto gim = errorsFrom<gimbal::GimbalErrors>(o.gimbal, o.seed, "--gimbal-errors");
  if (!gim) return reportError(gim.error().message);
  params.imu = *imu;
  params.gimbal = *gim;
  params.sensor_id = o.sensor_id.empty() ? "sim" + std::to_string(o.seed) : o.sensor_id;
  protocols::OperatorTiming timing;
  timing.jitter = !o.exact_timing;
  const protocols::ProtocolSimulation sim = protocols::simulateProtocol(*protocol, params, timing);
  Recording rec = sim.recording;
  rec.metadata["imu_errors"] = o.imu;
  rec.metadata["gimbal_errors"] = o.gimbal;
  io::CsvWriteOptions w;
  w.truth = o.truth;
  if (auto r = io::writeRecordingCsv(rec, o.out, w); !r) return reportError(r.error().message);
  if (!o.sections_out.empty() && !writeJsonFile(o.sections_out, sim.imucalSections()))
    return reportError(o.sections_out + ": cannot write the section list");
  const nlohmann::json truth = sim.truthJson();
  if (!o.truth_out.empty() && !writeJsonFile(o.truth_out, truth))
    return reportError(o.truth_out + ": cannot write the truth file");
  if (o.json) {
    nlohmann::json j = truth;
    j["protocol"] = protocol->name;
    j["out"] = o.out;
    printJson(j);
  } else {
    std::cout << "wrote " << o.out << ": " << protocol->name << ", " << rec.n() << " samples, "
              << rec.duration_s() << " s at " << o.rate_hz << " Hz (imu errors " << o.imu
              << ", gimbal errors " << o.gimbal << ", seed " << o.seed << ")\n";
  }
  return kExitOk;
}
}  // namespace

void addSimulate(CLI::App& app) {
  auto o = std::make_shared<SimulateOptions>();
  auto* sub = app.add_subcommand("simulate", "Simulate a session of a protocol on the gimbal (recording CSV)");
  sub->add_option("--protocol", o->protocol, "Protocol name (see `protocols`) or a protocol JSON file")->required();
  sub->add_option("--out", o->out, "Recording CSV to write")->required();
  sub->add_option("--seed", o->seed, "Seed of the noise, the error draw and the operator timing")->capture_default_str();
  sub->add_option("--imu-errors", o->imu, "IMU errors: none, typical or a JSON file")->capture_default_str();
  sub->add_option("--gimbal-errors", o->gimbal, "Gimbal construction errors: none, typical or a JSON file")->capture_default_str();
  sub->add_option("--rate-hz", o->rate_hz, "Sampling rate, Hz")->capture_default_str();
  sub->add_option("--hold-s", o->hold_s,
                  "Hold every static step this long, s (e.g. static-hold --hold-s 3600 for the noise analysis)");
  sub->add_option("--sensor-id", o->sensor_id, "Sensor id to record (default sim<seed>)");
  sub->add_flag("--truth", o->truth, "Add the ground-truth columns true_q_w,true_q_x,true_q_y,true_q_z");
  sub->add_option("--sections-out", o->sections_out, "Also write the true imucal section list (JSON)");
  sub->add_option("--truth-out", o->truth_out, "Also write the true error parameters and step spans (JSON)");
  sub->add_flag("--exact-timing", o->exact_timing, "Operator holds and moves take exactly their nominal time");
  sub->add_flag("--json", o->json, "Print the true error parameters used and the step spans as JSON");
  sub->callback([o] { exitCode() = runSimulate(*o); });
}

}  // namespace gimballab::cli
