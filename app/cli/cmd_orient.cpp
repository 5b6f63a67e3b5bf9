// `orient FILE --filter NAME [--param k=v ...] [--cal CAL.json] [--init median100|first]
// --out OUT.csv`: the orientation series of a recording (CLI contract: orientation CSV
// t_s,q_w,q_x,q_y,q_z,roll_deg,pitch_deg,yaw_deg; q_ES scalar first, Euler ZYX in degrees).
#include <charconv>
#include <cmath>
#include <fstream>

#include "cli/command.hpp"
#include "core/atomic_file.hpp"
#include "core/calibration/calibration_info.hpp"
#include "core/filters/filter_registry.hpp"
#include "core/io/recording_loader.hpp"

namespace gimballab::cli {

namespace {

namespace flt = core::filters;

struct OrientOptions {
  std::string file;
  std::string filter;
  std::vector<std::string> params;
  std::string cal;
  std::string out;
  std::string init = "median100";
  std::string from_units;
  double rate_hz = 0.0;
  bool json = false;
};

/// Shortest round-trip text of a double with '.' as decimal separator (locale independent).
void putNumber(std::string& line, double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof(buf), v);
  line.append(buf, r.ptr);
}

int runOrient(const OrientOptions& o) {
  std::map<std::string, double> params;
  if (const std::string e = parseParams(o.params, params); !e.empty()) return reportUsage(e);
  if (auto c = flt::checkFilterParams(o.filter, params); !c) return reportUsage(c.error().message);
  flt::InitMode init;
  if (o.init == "median100") init = flt::InitMode::Median100;
  else if (o.init == "first") init = flt::InitMode::First;
  else return reportUsage("--init '" + o.init + "': expected median100 or first");
  if (o.rate_hz < 0.0 || !std::isfinite(o.rate_hz)) return reportUsage("--rate-hz must be a positive number");

  int failed = kExitOk;
  auto rec = loadInput(o.file, o.from_units, o.rate_hz, failed);
  if (!rec) return failed;
  core::Recording data = std::move(*rec);
  if (!o.cal.empty()) {
    auto c = core::calibration::readCalibrationFile(o.cal);
    if (!c) return reportError(c.error().message);
    auto applied = core::calibration::applyCalibration(data, c->info);
    if (!applied) return reportError(o.file + " with " + o.cal + ": " + applied.error().message);
    data = std::move(*applied);
  }
  auto q = flt::runFilter(o.filter, params, data, init);
  if (!q) return reportError(q.error().message);

  auto f = core::AtomicFile::create(o.out);  // the old file or the whole new one, never a part
  if (!f) return reportError(f.error().message);
  std::string text = "t_s,q_w,q_x,q_y,q_z,roll_deg,pitch_deg,yaw_deg\n";
  std::string line;
  for (std::size_t i = 0; i < q->size(); ++i) {
    const core::math::Quat p = core::math::positiveW((*q)[i]);
    const core::math::EulerZyxDeg e = core::math::toEulerZyxDeg(p);
    line.clear();
    for (double v : {data.t_s[i], p.w(), p.x(), p.y(), p.z(), e.roll_deg, e.pitch_deg, e.yaw_deg}) {
      if (!line.empty()) line += ',';
      putNumber(line, v);
    }
    line += '\n';
    text += line;
    if (text.size() >= (1u << 20) || i + 1 == q->size()) {
      if (auto w = f->write(text); !w) return reportError(w.error().message);
      text.clear();
    }
  }
  if (auto w = f->write(text); !w) return reportError(w.error().message);
  if (auto w = f->commit(); !w) return reportError(w.error().message);
  if (o.json) {
    nlohmann::json pj = nlohmann::json::object();
    for (const auto& [k, v] : params) pj[k] = v;
    printJson({{"file", o.file},
               {"out", o.out},
               {"filter", o.filter},
               {"params", pj},
               {"init", o.init},
               {"cal", o.cal},
               {"n_samples", q->size()},
               {"sampling_rate_hz", data.rate_hz},
               {"warnings", core::warningTexts(data)}});
  } else {
    std::cout << o.out << ": " << q->size() << " orientations (" << o.filter << ", init " << o.init << ") from "
              << o.file << "\n";
  }
  // On stderr with --json as well: a script reading the JSON still shows them to its user.
  for (const auto& w : data.warnings) std::cerr << "warning: " << w.message << "\n";
  return kExitOk;
}

std::string filterHelp() {
  std::string s = "Filter:";
  for (const auto& f : flt::listFilters()) {
    s += " " + f.name;
    if (!f.params.empty()) {
      s += " (";
      for (std::size_t i = 0; i < f.params.size() && i < 3; ++i) s += (i ? ", " : "") + f.params[i].name;
      s += f.params.size() > 3 ? ", ...)" : ")";
    }
  }
  return s;
}

}  // namespace

void addOrient(CLI::App& app) {
  auto o = std::make_shared<OrientOptions>();
  auto* sub = app.add_subcommand("orient", "Orientation series of a recording (orientation CSV)");
  sub->add_option("file", o->file, "Recording (NilsPod .bin, CSV, BROAD .hdf5, ...)")->required();
  sub->add_option("--filter", o->filter, filterHelp())->required();
  sub->add_option("--param", o->params, "Filter parameter k=v (repeatable), e.g. beta=0.1");
  sub->add_option("--cal", o->cal, "imucal calibration JSON applied before filtering");
  sub->add_option("--out", o->out, "Output orientation CSV")->required();
  sub->add_option("--init", o->init, "Initial orientation: median100 (thesis, default) or first");
  sub->add_option("--from-units", o->from_units, "Units of raw CSV columns, ACC,GYR (e.g. a.u.,a.u.)");
  sub->add_option("--rate-hz", o->rate_hz, "Sampling rate for CSVs without a time column, Hz");
  sub->add_flag("--json", o->json, "Print one JSON object");
  sub->callback([o] { exitCode() = runOrient(*o); });
}

}  // namespace gimballab::cli
