// `demo --out DIR`: a whole lab day on the simulated gimbal, no hardware: a Ferraris
// calibration per sensor, then the 18 deg and defined-steps evaluations (repetitions x
// sensors), writing calibration JSON, CSV tables and the PDF report into DIR.
#include <filesystem>

#include "cli/command.hpp"
#include "core/calibration/calibrate_recording.hpp"
#include "core/calibration/calibration_report.hpp"
#include "core/calibration/ferraris_calibration.hpp"
#include "core/calibration/section_source.hpp"
#include "core/evaluation/evaluation.hpp"
#include "core/result_table.hpp"
#include "core/io/recording_csv.hpp"
#include "core/json_text.hpp"
#include "core/protocols/protocol_simulator.hpp"

namespace gimballab::cli {

#ifdef GIMBALLAB_HAVE_REPORT
int writeReport(const std::string& source, const std::string& pdf, const std::string& csv_dir, std::ostream& log,
                nlohmann::json* json = nullptr);
#endif

namespace {
namespace fs = std::filesystem;
namespace cal = core::calibration;
namespace ev = core::evaluation;

struct DemoOptions {
  std::string out;
  uint64_t seed = 1;
  int sensors = 2;
  int repetitions = 5;
  bool json = false;
};

/// Largest errors of a calibration against the simulator's truth.
nlohmann::json recoveryErrors(const cal::CalibrationInfo& c, const core::gimbal::ImuErrors& t) {
  double scale = 0, mis = 0, ba = 0, bg = 0;
  for (int i = 0; i < 3; ++i) {
    scale = std::max({scale, std::abs(c.K_a(i, i) / t.K_a(i, i) - 1.0), std::abs(c.K_g(i, i) / t.K_g(i, i) - 1.0)});
    ba = std::max(ba, std::abs(c.b_a(i) - t.b_a(i)));
    bg = std::max(bg, std::abs(c.b_g(i) - t.b_g(i)));
    for (int k = 0; k < 3; ++k)
      if (i != k)
        mis = std::max({mis, std::abs(std::asin(std::clamp(c.R_a(i, k), -1.0, 1.0)) - std::asin(std::clamp(t.R_a(i, k), -1.0, 1.0))),
                        std::abs(std::asin(std::clamp(c.R_g(i, k), -1.0, 1.0)) - std::asin(std::clamp(t.R_g(i, k), -1.0, 1.0)))});
  }
  return {{"max_scale_error_pct", 100 * scale}, {"max_misalignment_error_deg", mis * core::math::kDegPerRad},
          {"max_acc_bias_error_m_s2", ba}, {"max_gyr_bias_error_dps", bg}};
}

int runDemo(const DemoOptions& o) {
  using namespace core;
  if (o.sensors < 1 || o.repetitions < 1) return reportUsage("--sensors and --repetitions must be at least 1");
  std::error_code ec;
  fs::create_directories(o.out, ec);
  if (ec) return reportError(o.out + ": cannot create folder (" + ec.message() + ")");
  nlohmann::json summary = {{"out", o.out}, {"seed", o.seed}, {"sensors", nlohmann::json::array()}, {"evaluations", nlohmann::json::array()}};

  auto ferraris = protocols::findProtocol("ferraris-gimbal");
  if (!ferraris) return reportError(ferraris.error().message);
  std::vector<gimbal::ImuErrors> truth;
  std::map<std::string, cal::CalibrationInfo> cals;
  for (int s = 0; s < o.sensors; ++s) {
    const std::string label = "sensor" + std::to_string(s + 1);
    gimbal::SimulationParams p;
    p.imu = gimbal::ImuErrors::typical(o.seed * 100 + static_cast<uint64_t>(s));
    p.seed = o.seed * 1000 + static_cast<uint64_t>(s);
    p.sensor_id = label;
    truth.push_back(p.imu);
    const auto sim = protocols::simulateProtocol(*ferraris, p);
    const fs::path dir = fs::path(o.out) / label;
    fs::create_directories(dir, ec);
    if (auto w = io::writeRecordingCsv(sim.recording, (dir / "ferraris-gimbal.csv").string()); !w)
      return reportError(w.error().message);
    cal::CalibrationRequest request;
    request.sections.use_annotated = false;
    request.sections.expected_turn_deg = std::abs(ferraris->expected_angle_deg);
    request.params.comment = "GimbalLab demo, simulated " + label;
    request.name = label + " ferraris-gimbal";
    auto run = cal::calibrateRecording(sim.recording, request);
    if (!run) return reportError(run.error().kind == core::ErrorKind::Sections ? label + " ferraris-gimbal: " + run.error().message
                                                                             : run.error().message);
    const cal::CalibrationOutcome& outcome = run->outcome;
    const auto& info = outcome.result.info;
    if (auto w = cal::writeCalibrationFile(info, (dir / (label + "_ferraris.json")).string()); !w)
      return reportError(w.error().message);
    if (auto w = core::writeTextFileAtomic(
            (dir / (label + "_ferraris.quality.json")).string(),
            core::jsonText(cal::qualityToJson(outcome.result, outcome.grades), 2) + "\n");
        !w)
      return reportError(w.error().message);
    cals[label] = info;
    summary["sensors"].push_back({{"sensor", label},
                                  {"calibration", (dir / (label + "_ferraris.json")).string()},
                                  {"grade", cal::gradeName(outcome.grades.overall.grade)},
                                  {"recovery", recoveryErrors(info, p.imu)}});
  }

  for (const char* name : {"steps18-pitch", "steps18-roll", "defined-steps-pitch", "defined-steps-roll"}) {
    auto protocol = protocols::findProtocol(name);
    if (!protocol) return reportError(protocol.error().message);
    std::vector<ev::EvaluationInput> inputs;
    for (int s = 0; s < o.sensors; ++s)
      for (int r = 0; r < o.repetitions; ++r) {
        gimbal::SimulationParams p;
        p.imu = truth[static_cast<std::size_t>(s)];
        p.seed = o.seed * 100000 + static_cast<uint64_t>(1000 * s + r + 1);
        p.sensor_id = "sensor" + std::to_string(s + 1);
        auto sim = protocols::simulateProtocol(*protocol, p);
        sim.recording.source_path = std::string(name) + "/" + p.sensor_id + "_rep" + std::to_string(r + 1);
        inputs.push_back({std::move(sim.recording), p.sensor_id, r + 1});
      }
    ev::EvaluationOptions eo;
    eo.sensor_calibrations = cals;
    auto result = ev::evaluate(inputs, *protocol, eo);
    if (!result) return reportError(std::string(name) + ": " + result.error().message);
    const fs::path dir = fs::path(o.out) / name;
    if (auto w = ev::writeEvaluationFolder(dir.string(), *result, ev::inputLabels(inputs)); !w)
      return reportError(w.error().message);
    nlohmann::json rows = nlohmann::json::array();
    for (const auto& row : result->table)
      rows.push_back({{"sensor", row.sensor}, {"filter", row.filter}, {"rmse_roll_deg", row.roll.rmse_mean_deg},
                      {"rmse_pitch_deg", row.pitch.rmse_mean_deg}});
    summary["evaluations"].push_back({{"protocol", name}, {"dir", dir.string()}, {"tables", rows}});
  }

#ifdef GIMBALLAB_HAVE_REPORT
  const std::string pdf = (fs::path(o.out) / "report.pdf").string();
  // With --json, stdout carries one JSON object only.
  if (int rc = writeReport(o.out, pdf, (fs::path(o.out) / "tables").string(), o.json ? std::cerr : std::cout); rc != kExitOk)
    return rc;
  summary["report"] = pdf;
#else
  summary["report"] = nullptr;
  std::cerr << "note: this gimballab-cli was built without Qt, so no PDF report was written\n";
#endif
  if (auto w = core::writeTextFileAtomic((fs::path(o.out) / "demo.json").string(),
                                       core::jsonText(summary, 2) + "\n");
      !w)
    return reportError(w.error().message);
  if (o.json) printJson(summary);
  else std::cout << "demo written to " << o.out << "\n";
  return kExitOk;
}
}  // namespace

void addDemo(CLI::App& app) {
  auto o = std::make_shared<DemoOptions>();
  auto* sub = app.add_subcommand("demo", "A whole lab day on the simulated gimbal: calibration, evaluations, report");
  sub->add_option("--out", o->out, "Folder to write everything into")->required();
  sub->add_option("--seed", o->seed, "Seed of the simulated sensors and sessions")->capture_default_str();
  sub->add_option("--sensors", o->sensors, "Simulated sensors")->capture_default_str();
  sub->add_option("--repetitions", o->repetitions, "Repetitions of each evaluation protocol")->capture_default_str();
  sub->add_flag("--json", o->json, "Print what was written and the calibration recovery errors as JSON");
  sub->callback([o] { exitCode() = runDemo(*o); });
}

#ifndef GIMBALLAB_HAVE_REPORT
void addReport(CLI::App& app) {
  auto* sub = app.add_subcommand("report", "PDF report (needs a gimballab-cli built with Qt)");
  auto source = std::make_shared<std::string>();
  sub->add_option("SESSION_OR_DIR", *source, "Session file or folder of results");
  sub->allow_extras();
  sub->callback([] {
    exitCode() = reportError("this gimballab-cli was built without Qt (GIMBALLAB_GUI=OFF); the PDF report needs QtGui");
  });
}
#endif

}  // namespace gimballab::cli
