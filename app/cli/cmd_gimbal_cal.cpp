// `gimbal-cal FILE... [--protocol gimbal-identify] [--cal CAL.json] [--out GIMBAL.json] [--json]`:
// gimbal self-calibration from recordings of the gimbal-identify protocol (CLI contract). Writes
// {"gimbal_errors", "gimbal_errors_std", "not_identifiable"} (degrees) to --out and, with --json,
// to stdout; otherwise prints the table of the parameters.
#include <cmath>
#include <fstream>
#include <iomanip>
#include <memory>
#include <sstream>

#include "cli/command.hpp"
#include "core/atomic_file.hpp"
#include "core/calibration/calibration_info.hpp"
#include "core/evaluation/gimbal_calibration.hpp"
#include "core/io/recording_loader.hpp"
#include "core/json_text.hpp"

namespace gimballab::cli {

namespace {

namespace ev = core::evaluation;
namespace gm = core::gimbal;

struct GimbalCalOptions {
  std::vector<std::string> files;
  std::string protocol = "gimbal-identify";
  std::string cal;
  std::string out;
  bool json = false;
};

int runGimbalCal(const GimbalCalOptions& o) {
  auto protocol = core::protocols::findProtocol(o.protocol);
  if (!protocol) return reportUsage("--protocol: " + protocol.error().message);
  std::optional<core::calibration::CalibrationInfo> cal;
  if (!o.cal.empty()) {
    auto c = core::calibration::readCalibrationFile(o.cal);
    if (!c) return reportError(c.error().message);
    cal = c->info;
  }
  std::vector<core::Recording> recs;
  for (const auto& file : o.files) {
    auto rec = core::io::loadRecording(file);
    if (!rec) return reportError(rec.error().message);
    if (cal) {
      auto c = core::calibration::applyCalibration(*rec, *cal);
      if (!c) return reportError(file + ": calibration: " + c.error().message);
      rec = std::move(*c);
    }
    rec->source_path = file;
    recs.push_back(std::move(*rec));
  }
  auto r = ev::identifyGimbalFromRecordings(recs, *protocol);
  if (!r)
    return reportError(r.error().message +
                       (r.error().kind == core::ErrorKind::Units ? " (pass --cal CAL.json)" : ""));
  const nlohmann::json j = r->toJson();
  if (!o.out.empty()) {
    if (auto w = core::writeFileAtomic(o.out, core::jsonText(j, 2) + "\n"); !w)
      return reportError(w.error().message);
  }
  if (o.json) {
    printJson(j);
    return kExitOk;
  }
  std::cout << protocol->name << ": " << recs.size() << " recording(s), " << r->n_gravity << " holds, "
            << r->n_axes << " turns; fit residual " << std::fixed << std::setprecision(4)
            << r->rms_gravity_deg << " deg (gravity), " << r->rms_axes_deg << " deg (axes)\n";
  std::cout << std::left << std::setw(28) << "parameter" << std::right << std::setw(12) << "value_deg"
            << "  std_deg\n";
  for (const std::string& key : gm::gimbalErrorKeys()) {
    const double v = r->errors.toJson().at(key).get<double>();
    const auto it = r->std_deg.find(key);
    std::ostringstream sd;
    if (it != r->std_deg.end() && std::isfinite(it->second))
      sd << std::fixed << std::setprecision(4) << it->second;
    else
      sd << "not identifiable";
    std::cout << std::left << std::setw(28) << key << std::right << std::setw(12) << std::fixed
              << std::setprecision(4) << v << "  " << sd.str() << "\n";
  }
  if (!o.out.empty()) std::cout << "wrote " << o.out << "\n";
  return kExitOk;
}

}  // namespace

void addGimbalCal(CLI::App& app) {
  auto o = std::make_shared<GimbalCalOptions>();
  auto* sub = app.add_subcommand("gimbal-cal",
                                 "Gimbal self-calibration from recordings of the gimbal-identify protocol");
  sub->add_option("files", o->files, "Recordings of the protocol (calibrated, or give --cal)")->required();
  sub->add_option("--protocol", o->protocol, "Protocol the recordings follow")->capture_default_str();
  sub->add_option("--cal", o->cal, "imucal calibration JSON applied to every recording first");
  sub->add_option("--out", o->out, "Gimbal model JSON to write (GIMBAL.json)");
  sub->add_flag("--json", o->json, "Print the gimbal model as JSON");
  sub->callback([o] { exitCode() = runGimbalCal(*o); });
}

}  // namespace gimballab::cli
