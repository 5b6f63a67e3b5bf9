// `calibrate FILE --out CAL.json [--sections SECTIONS.json | --auto] [--protocol NAME]
// [--rate-hz HZ] [--from-units ACC,GYR] [--expected-angle DEG] [--gravity M_S2]
// [--type ferraris|turntable] [--json]`: Ferraris calibration into imucal's calibration JSON.
// Sections (core/calibration/section_source.hpp): --sections file, else the annotated sections
// of an imucal CSV, else automatic.
#include <cmath>
#include "core/json_text.hpp"

#include "cli/command.hpp"
#include "core/calibration/calibrate_recording.hpp"
#include "core/calibration/calibration_quality.hpp"
#include "core/calibration/calibration_report.hpp"
#include "core/calibration/ferraris_calibration.hpp"
#include "core/calibration/section_source.hpp"
#include "core/io/recording_loader.hpp"
#include "core/protocols/protocol.hpp"

namespace gimballab::cli {

namespace {

namespace cal = core::calibration;

struct CalibrateOptions {
  std::string file;
  std::string out;
  std::string sections;
  bool auto_sections = false;
  std::string protocol;
  double rate_hz = 0.0;
  std::string from_units;
  std::optional<double> expected_angle_deg;
  double gravity_m_s2 = 9.81;
  std::string type;
  std::string comment;
  std::string previous;
  bool json = false;
};

nlohmann::json vec(const Eigen::Vector3d& v) { return {v(0), v(1), v(2)}; }

int runCalibrate(const CalibrateOptions& o) {
  if (o.rate_hz < 0.0 || !std::isfinite(o.rate_hz))
    return reportUsage("--rate-hz must be a positive number");
  if (!(o.gravity_m_s2 > 0.0) || !std::isfinite(o.gravity_m_s2))
    return reportUsage("--gravity must be a positive number of m/s^2");
  if (o.expected_angle_deg &&
      (*o.expected_angle_deg == 0.0 || !std::isfinite(*o.expected_angle_deg)))
    return reportUsage("--expected-angle must be a non-zero number of degrees");

  cal::FerrarisParams params;
  params.gravity_m_s2 = o.gravity_m_s2;
  params.rate_hz = o.rate_hz;
  if (!o.comment.empty()) params.comment = o.comment;
  if (!o.protocol.empty()) {
    auto p = core::protocols::findProtocol(o.protocol);
    if (!p) return reportUsage("--protocol: " + p.error().message);
    if (p->purpose != "calibration" || p->method != "ferraris")
      return reportUsage("--protocol " + o.protocol + " is not a Ferraris calibration protocol");
    params.cal_type = p->device == "turntable" ? cal::CalType::Turntable : cal::CalType::Ferraris;
    params.expected_angle_deg = p->expected_angle_deg;
  }
  if (!o.type.empty()) {
    auto t = cal::calTypeFromName(o.type);
    if (!t) return reportUsage("--type: " + t.error().message);
    params.cal_type = *t;
    if (o.protocol.empty()) params.expected_angle_deg.reset();
  }
  if (o.expected_angle_deg) params.expected_angle_deg = o.expected_angle_deg;

  int failed = kExitOk;
  auto rec = loadInput(o.file, o.from_units, o.rate_hz, failed);
  if (!rec) return failed;
  if (o.rate_hz > 0.0) rec->rate_hz = o.rate_hz;

  cal::CalibrationRequest request;
  request.sections.file = o.sections;
  request.sections.use_annotated = !o.auto_sections;
  request.sections.expected_turn_deg = std::abs(params.expectedAngleDeg());
  request.params = params;
  request.name = o.file;

  std::optional<cal::CalibrationInfo> previous;
  if (!o.previous.empty()) {
    auto p = cal::readCalibrationFile(o.previous);
    if (!p) return reportError(p.error().message);
    previous = p->info;
  }
  auto run = cal::calibrateRecording(*rec, request);
  if (!run) return reportError(run.error().message);
  const cal::FerrarisSections& sections = run->sections.sections;
  const std::string source = cal::toString(run->sections.origin);
  const std::vector<std::string>& notes = run->sections.notes;
  const cal::CalibrationOutcome& outcome = run->outcome;
  const cal::FerrarisResult* r = &outcome.result;
  nlohmann::json change = nullptr;
  if (previous) {
    auto c = cal::compareCalibrations(r->info, *previous);
    if (!c) return reportError(o.previous + ": " + c.error().message);
    change = {{"previous", o.previous},
              {"R_a_column_angle_deg", vec(c->R_a_column_angle_deg)},
              {"R_g_column_angle_deg", vec(c->R_g_column_angle_deg)},
              {"K_a_relative", vec(c->K_a_relative)},
              {"K_g_relative", vec(c->K_g_relative)},
              {"b_a_change", vec(c->b_a_change)},
              {"b_g_change", vec(c->b_g_change)}};
  }
  if (auto w = cal::writeCalibrationFile(r->info, o.out); !w) return reportError(w.error().message);

  if (o.json) {
    nlohmann::json j = {
        {"file", o.file},
        {"out", o.out},
        {"sections_source", source},
        {"sections", nlohmann::json::parse(core::jsonText(cal::sectionsToJson(sections)))},
        {"n_samples", rec->n()},
        {"rate_hz", r->rate_hz},
        {"expected_angle_deg", r->expected_angle_deg},
        {"gravity_m_s2", r->gravity_m_s2},
        {"cal_type", std::string(cal::calTypeName(r->info.cal_type))},
        {"from_acc_unit", r->info.from_acc_unit.value_or("")},
        {"from_gyr_unit", r->info.from_gyr_unit.value_or("")},
        {"quality", cal::qualityToJson(*r, outcome.grades)},
        {"warnings", r->warnings},
        {"notes", notes},
        {"load_warnings", core::warningTexts(*rec)},
        {"timing",
         {{"gaps", run->timing.gaps},
          {"missing_samples", run->timing.missing_samples},
          {"longest_gap_s", run->timing.longest_gap_s},
          {"uniform", run->timing.uniform}}},
        {"change_vs_previous", change},
        {"calibration", nlohmann::json::parse(core::jsonText(cal::calibrationToJson(r->info)))}};
    printJson(j);
  } else {
    std::cout << o.out << ": " << cal::calTypeName(r->info.cal_type) << " calibration of " << o.file
              << " (" << rec->n() << " samples at " << r->rate_hz << " Hz, sections " << source
              << ", from-units acc '" << r->info.from_acc_unit.value_or("") << "', gyr '"
              << r->info.from_gyr_unit.value_or("") << "')\n";
    for (const auto& s : r->quality.statics)
      std::cout << "  " << s.label << " [" << s.range.start << ", " << s.range.end
                << ")  |acc_cal| " << s.acc_cal_norm_m_s2 << " m/s^2, gyr STD " << s.gyr_std
                << (s.gyr_std_dps ? " deg/s" : " " + rec->units.gyr) << ", tilt "
                << s.position_tilt_deg << " deg" << (s.motion ? "  MOTION" : "") << "\n";
    for (const auto& q : r->quality.rotations)
      std::cout << "  " << q.label << " [" << q.range.start << ", " << q.range.end
                << ")  calibrated angle " << q.angle_cal_deg << " deg, axis off by "
                << q.axis_offset_deg << " deg" << (q.sense_matches ? "" : "  REVERSED") << "\n";
    std::cout << "  confidence " << r->quality.confidence << ", grade "
              << cal::gradeName(outcome.grades.overall.grade) << "\n";
    for (const auto& why : outcome.grades.overall.reasons) std::cout << "    " << why << "\n";
    if (!change.is_null())
      std::cout << "  change vs " << o.previous << ": R_a column angles "
                << core::jsonText(change["R_a_column_angle_deg"]) << " deg, R_g column angles "
                << core::jsonText(change["R_g_column_angle_deg"]) << " deg\n";
    for (const auto& n : notes) std::cerr << "note: " << n << "\n";
    for (const auto& w : r->warnings) std::cerr << "warning: " << w << "\n";
  }
  return kExitOk;
}

}  // namespace

void addCalibrate(CLI::App& app) {
  auto o = std::make_shared<CalibrateOptions>();
  auto* sub = app.add_subcommand(
      "calibrate", "Ferraris calibration of a recording into imucal's calibration JSON");
  sub->add_option("file", o->file,
                  "Calibration session recording (NilsPod .bin, CSV, imucal annotated CSV, ...)")
      ->required();
  sub->add_option("--out", o->out, "Output calibration JSON (imucal format 2.0.0)")->required();
  auto* sec = sub->add_option("--sections", o->sections,
                              "imucal section list JSON {label: {start, end}}, end exclusive");
  auto* aut = sub->add_flag("--auto", o->auto_sections,
                            "Find the sections automatically (default when the file has none)");
  sec->excludes(aut);
  aut->excludes(sec);
  sub->add_option("--protocol", o->protocol,
                  "Calibration protocol (ferraris-gimbal, ferraris-cube, ferraris-turntable)");
  sub->add_option("--rate-hz", o->rate_hz, "Sampling rate, Hz (default: from the file)");
  sub->add_option("--from-units", o->from_units,
                  "Units of raw CSV columns, ACC,GYR (e.g. a.u.,a.u.)");
  sub->add_option("--expected-angle", o->expected_angle_deg,
                  "Angle of each rotation, deg; negative = clockwise about the axis pointing up "
                  "(default -360, turntable -720)");
  sub->add_option("--gravity", o->gravity_m_s2, "Local gravity, m/s^2 (default 9.81)");
  sub->add_option("--type", o->type, "Calibration type: ferraris or turntable")
      ->check(CLI::IsMember({"ferraris", "turntable", "Ferraris", "Turntable"}));
  sub->add_option("--comment", o->comment, "Comment written into the calibration");
  sub->add_option("--previous", o->previous,
                  "Earlier calibration of the same sensor: report the change (angles between R_a / "
                  "R_g columns, deg)");
  sub->add_flag("--json", o->json, "Print sections and quality figures as one JSON object");
  sub->callback([o] { exitCode() = runCalibrate(*o); });
}

}  // namespace gimballab::cli
