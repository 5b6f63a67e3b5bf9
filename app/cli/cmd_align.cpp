// `align SESSION.gimbal RECORDING [--json] [--sections-out F] [--search-s S] [--from-units ACC,GYR]`:
// "sensor records internally" in batch: places the step times logged by a guided session
// without live data on the sensor's own recording (core/protocols/step_log_alignment.hpp) and
// prints where each step lies; for a calibration protocol --sections-out writes the imucal
// section list that `calibrate --sections` takes.
#include <cstdlib>
#include <fstream>
#include <iomanip>

#include "cli/command.hpp"
#include "core/atomic_file.hpp"
#include "core/protocols/step_log_alignment.hpp"
#include "core/session/session_reader.hpp"

namespace gimballab::cli {

namespace {
struct AlignOptions {
  std::string session;
  std::string recording;
  std::string sections_out;
  std::string from_units;
  double rate_hz = 0.0;
  double search_s = 60.0;
  bool json = false;
};

namespace proto = core::protocols;

int runAlign(const AlignOptions& o) {
  auto reader = core::session::SessionReader::open(o.session);
  if (!reader) return reportError(reader.error().message);
  const auto& meta = reader->meta();
  const auto value = [&](const char* k) {
    const auto it = meta.values.find(k);
    return it == meta.values.end() ? std::string() : it->second;
  };
  if (value("source_kind") != "internal")
    return reportError(o.session + ": not a session of a sensor that records internally (it has " +
                       (value("source").empty() ? std::string("live data") : value("source")) +
                       "); its samples are already in the session");
  auto protocol = proto::findProtocol(meta.protocol);
  if (!protocol) return reportError(o.session + ": " + protocol.error().message);
  const int reps = std::max(1, std::atoi(value("repetitions").c_str()));
  const double started = std::atof(value("log_started_unix_s").c_str());
  const auto log = proto::rebuildTimedStepLog(*protocol, reps, started, reader->steps());
  if (log.steps().empty()) return reportError(o.session + ": the step log has no completed step");

  int failed = kExitOk;
  auto rec = loadInput(o.recording, o.from_units, o.rate_hz, failed);
  if (!rec) return failed;
  proto::StepAlignParams params;
  params.search_s = o.search_s;
  if (const auto bad = params.validate(); !bad.empty()) return reportUsage("--search-s: " + bad.front());
  auto a = proto::alignStepLog(*protocol, log.steps(), *rec, std::nullopt, params);
  if (!a) return reportError(a.error().message);

  std::optional<nlohmann::json> sections;
  std::string sectionsProblem;
  if (protocol->purpose == "calibration") {
    const auto settle = static_cast<std::size_t>(std::lround(proto::EngineParams{}.section_settle_s * rec->rate_hz));
    if (auto s = proto::imucalSectionsFromMarkers(*protocol, a->markers, 0, settle))
      sections = *s;
    else
      sectionsProblem = s.error().message;
  }
  if (!o.sections_out.empty()) {
    if (!sections)
      return reportError(sectionsProblem.empty() ? "--sections-out: protocol '" + protocol->name +
                                                       "' is not a calibration protocol"
                                                 : sectionsProblem);
    if (auto w = core::writeFileAtomic(o.sections_out, sections->dump(4) + "\n"); !w)
      return reportError(w.error().message);
  }

  if (o.json) {
    nlohmann::json steps = nlohmann::json::array();
    for (const auto& m : a->markers) {
      nlohmann::json s = {{"step", m.step},
                          {"id", m.step_id},
                          {"repetition", m.repetition + 1},
                          {"kind", std::string(proto::stepKindName(m.kind))},
                          {"status", std::string(proto::toString(m.status))},
                          {"note", m.note}};
      if (m.start && m.end) {
        s["start"] = *m.start;
        s["end"] = *m.end;
        s["t0_s"] = m.t0_s;
        s["t1_s"] = m.t1_s;
      }
      if (m.kind == proto::StepKind::Rotation) s["angle_deg"] = m.angle_deg;
      if (!m.section.empty()) s["section"] = m.section;
      steps.push_back(s);
    }
    nlohmann::json j = {{"session", o.session},
                        {"recording", o.recording},
                        {"protocol", protocol->name},
                        {"from_timestamps", a->from_timestamps},
                        {"clock_to_recording_s", a->clock_to_recording_s},
                        {"correction_s", a->correction_s},
                        {"score", a->score},
                        {"refined", a->refined},
                        {"unrefined", a->unrefined},
                        {"steps", steps},
                        {"warnings", a->warnings}};
    if (sections) j["imucal_sections"] = *sections;
    printJson(j);
    return kExitOk;
  }
  std::cout << "Step log of " << o.session << " (" << protocol->name << ") on " << o.recording << ": "
            << a->refined << " of " << a->refined + a->unrefined << " steps placed on matching data, agreement "
            << std::fixed << std::setprecision(0) << 100.0 * a->score << " %, ";
  if (a->from_timestamps)
    std::cout << "sensor clock " << std::setprecision(2) << a->correction_s << " s off the computer's\n";
  else
    std::cout << "no time stamps in the recording (found by searching it)\n";
  std::cout << "rep  step  id          kind      status   start_s    end_s  note\n";
  for (const auto& m : a->markers) {
    std::cout << std::setw(3) << m.repetition + 1 << "  " << std::setw(4) << m.step + 1 << "  " << std::left
              << std::setw(10) << m.step_id << "  " << std::setw(8) << proto::stepKindName(m.kind) << "  "
              << std::setw(7) << proto::toString(m.status) << std::right;
    if (m.start && m.end)
      std::cout << std::setprecision(2) << std::setw(9) << m.t0_s << std::setw(9) << m.t1_s;
    else
      std::cout << std::setw(18) << "-";
    std::cout << "  " << m.note << "\n";
  }
  for (const auto& w : a->warnings) std::cerr << "warning: " << w << "\n";
  if (!o.sections_out.empty()) std::cout << "imucal sections: " << o.sections_out << "\n";
  return kExitOk;
}
}  // namespace

void addAlign(CLI::App& app) {
  auto o = std::make_shared<AlignOptions>();
  auto* sub = app.add_subcommand(
      "align", "Place the step times of a session without live data on the sensor's own recording");
  sub->add_option("session", o->session, "Session file of the guided session (source: sensor records internally)")
      ->required();
  sub->add_option("recording", o->recording, "The sensor's recording (NilsPod .bin, CSV, ...)")->required();
  sub->add_option("--sections-out", o->sections_out,
                  "Calibration protocols: write the imucal section list (for calibrate --sections)");
  sub->add_option("--search-s", o->search_s, "Clock error searched around the time stamps, +-s")
      ->capture_default_str();
  sub->add_option("--from-units", o->from_units, "Units of CSV columns without units, ACC,GYR");
  sub->add_option("--rate-hz", o->rate_hz, "Sampling rate for CSVs without a time column, Hz");
  sub->add_flag("--json", o->json, "Print one JSON object");
  sub->callback([o] { exitCode() = runAlign(*o); });
}

}  // namespace gimballab::cli
