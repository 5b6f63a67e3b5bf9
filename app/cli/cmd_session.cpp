// `session run` and `session resume`: a guided session with no window (docs/CLI.md). The
// steps advance from the data exactly as in the app's wizard: both drive core/guided's
// GuidedSession, with the source made by core/guided/source_factory.
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <filesystem>

#include "cli/command.hpp"
#include "core/evaluation/evaluation.hpp"
#include "core/guided/guided_session.hpp"
#include "core/guided/source_factory.hpp"
#include "core/guided/source_link.hpp"
#include "core/json_text.hpp"
#include "core/session/session_reader.hpp"

namespace gimballab::cli {

namespace {

namespace gd = core::guided;
namespace proto = core::protocols;

volatile std::sig_atomic_t g_stop = 0;
extern "C" void onSignal(int) { g_stop = 1; }

struct SessionOptions {
  // run
  std::string protocol, source = "simulator", device_profile, sensor, operator_name, cal, session_dir, store;
  int repetitions = 0, baud = 0;
  double speed = 1.0, timeout_s = 0.0, stall_s = 1.0;
  std::string sim_imu = "none", sim_gimbal = "none";
  std::uint64_t seed = 1;
  bool json = false, quiet = false;
  // resume
  std::string path;
  bool source_given = false;
};

std::string homeFolder(const char* sub) {
  const char* home = std::getenv("HOME");
  return (std::filesystem::path(home && *home ? home : ".") / "GimbalLab" / sub).string();
}

nlohmann::json stepsJson(const gd::GuidedSession& s) {
  nlohmann::json steps = nlohmann::json::array();
  for (const auto& m : s.markers()) {
    nlohmann::json j = {{"id", m.step_id},
                        {"repetition", m.repetition + 1},
                        {"status", std::string(proto::toString(m.status))},
                        {"start_s", nullptr},
                        {"end_s", nullptr}};
    if (m.start && m.end) {
      j["start_s"] = m.t0_s;
      j["end_s"] = m.t1_s;
    }
    if (!m.note.empty()) j["note"] = m.note;
    steps.push_back(std::move(j));
  }
  return steps;
}

/// Runs `session` on `source` until its steps are through, the time limit or a signal.
int drive(gd::GuidedSession& session, const SessionOptions& o) {
  const bool internal = session.internal();
  if (internal)
    return reportUsage(session.path() +
                       ": the sensor records internally; such a session needs an operator at the app (gimballab "
                       "--mode guided --resume)");
  auto src = gd::makeSource(session.setup(), session.protocol(), session.resumedSamples());
  if (!src) return reportError(src.error().message);
  // A device that goes silent or away is waited for (a serial port reopened) and the gap
  // recorded; the steps pause meanwhile (core/guided/source_link.hpp).
  gd::LinkParams lp;
  lp.lost_after_s = o.stall_s;
  gd::SourceLink source(std::move(*src), gd::reopenFor(session.setup(), session.protocol()), lp);
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  const auto wall = [&t0] { return std::chrono::duration<double>(Clock::now() - t0).count(); };
  bool rateWarned = false;
  std::string state = "finished", why;
  const auto report = [&] {
    for (const auto& m : session.takeMessages())
      if (!o.quiet && (m.alarm || !o.json)) std::cerr << (m.alarm ? "warning: " : "") << m.text << "\n";
  };
  report();
  while (!session.readyToFinish()) {
    if (g_stop) {
      state = "interrupted";
      why = "stopped by a signal";
      break;
    }
    const double elapsed = std::chrono::duration<double>(Clock::now() - t0).count();
    if (o.timeout_s > 0 && elapsed > o.timeout_s) {
      state = "interrupted";
      why = "time limit of " + core::guided::numberText(o.timeout_s) + " s reached";
      break;
    }
    auto chunk = source.poll(wall(), 0.05);
    if (!chunk) {
      state = "interrupted";
      why = chunk.error().message;
      break;
    }
    for (const auto& bad : source.takeMalformed())
      if (!o.quiet)
        std::cerr << "warning: " << source.name() << ": line " << bad.line_no << " malformed (" << bad.reason
                  << "): " << bad.text << "\n";
    for (const auto& e : source.takeEvents()) {
      switch (e.kind) {
        case gd::LinkEventKind::Lost: session.sourceLost(source.name(), e.message, e.silent_s); break;
        case gd::LinkEventKind::StillLost:
          if (!o.quiet) std::cerr << "warning: " << e.message << "\n";
          break;
        case gd::LinkEventKind::Reopened:
          if (!o.quiet) std::cerr << e.message << "\n";
          break;
        case gd::LinkEventKind::Returned:
          if (!o.quiet) std::cerr << e.message << "\n";
          session.sourceReturned(e.silent_s);
          break;
        case gd::LinkEventKind::Notice:
          std::cerr << "warning: " << e.message << "\n";
          session.sourceNotice(e.message);
          break;
      }
    }
    if (chunk->n() > 0) {
      if (auto r = session.push(*chunk); !r) {
        // The file cannot take samples (disk full, I/O error): stop now with what is stored,
        // rather than go on recording into memory only.
        if (r.error().kind == core::ErrorKind::Io) {
          state = "interrupted";
          why = r.error().message;
          break;
        }
        if (!o.quiet) std::cerr << "warning: " << r.error().message << "\n";
      }
      session.setCounterDrops(source.counterDrops());
      // The rate warning as soon as the device clock shows it (once).
      if (!rateWarned && static_cast<double>(session.timing().samples()) > 5.0 * std::max(1.0, session.timing().nominalRate_hz()))
        if (auto w = session.timing().rateWarning(source.name())) {
          rateWarned = true;
          if (!o.quiet) std::cerr << "warning: " << w->message << "\n";
        }
    } else {
      if (source.lost()) session.dataTimeout(source.silentFor(wall()));
      if (source.finished() && !session.readyToFinish()) {
        state = "interrupted";
        why = source.name() + " has delivered all its samples but the session is not done: " +
              (session.engine() ? session.engine()->progress().text : std::string());
        break;
      }
    }
    report();
  }
  nlohmann::json ignored = nlohmann::json::array();
  for (const auto& s : source.ignoredSenders())
    ignored.push_back({{"address", s.address}, {"port", s.port}, {"datagrams", s.datagrams}});
  source.close();
  nlohmann::json out = {{"session", session.path()},
                        {"state", state},
                        {"calibration", nullptr},
                        {"evaluation", nullptr},
                        {"measured_rate_hz", gd::measuredRate_hz(session.recording(), 0.0)},
                        {"nominal_rate_hz", session.timing().nominalRate_hz()},
                        {"dropped_samples", session.timing().droppedSamples()},
                        {"timing_jitter_s", session.timing().jitter_s()},
                        {"malformed_lines", source.malformedCount()},
                        {"ignored_senders", ignored}};
  if (session.setup().source.simulated()) {
    out["simulated_imu"] = session.setup().simulation.imu.toJson();
    out["simulated_gimbal"] = session.setup().simulation.gimbal.toJson();
  }
  int code = kExitOk;
  if (state == "finished") {
    const gd::GuidedResult r = session.finish();
    report();
    out["measured_rate_hz"] = r.measured_rate_hz;
    out["dropped_samples"] = r.dropped_samples;
    nlohmann::json warnings = nlohmann::json::array();
    for (const auto& w : r.warnings)
      warnings.push_back({{"kind", std::string(core::toString(w.kind))}, {"message", w.message}});
    out["warnings"] = warnings;
    if (r.calibration) {
      out["calibration"] = r.calibration->saved_path.empty() ? nlohmann::json(nullptr) : nlohmann::json(r.calibration->saved_path);
      out["calibration_grade"] = core::calibration::gradeName(r.calibration->outcome.grades.overall.grade);
      out["calibration_grade_reasons"] = r.calibration->outcome.grades.overall.reasons;
      out["sections"] = core::calibration::toString(r.calibration->sections.origin);
    }
    if (r.evaluation) out["evaluation"] = core::evaluation::resultToJson(*r.evaluation);
    if (!r.ok) {
      out["state"] = "failed";
      out["problems"] = r.problems;
      code = reportError(session.path() + ": " + (r.problems.empty() ? r.summary : r.problems.front()));
    }
    if (!o.json && !o.quiet) std::cout << r.summary;
  } else {
    out["problems"] = {why};
    // Errors of the session file already start with its path.
    const std::string said = why.starts_with(session.path()) ? why : session.path() + ": " + why;
    code = reportError(said + "; the session stays open: continue it with `gimballab-cli session resume " +
                       session.path() + "`");
  }
  out["steps"] = stepsJson(session);
  if (o.json) printJson(out);
  else if (!o.quiet) std::cout << "Session file: " << session.path() << "\n";
  return code;
}

int runSession(const SessionOptions& o) {
  const double now = std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
  gd::GuidedSessionSetup setup;
  setup.protocol = o.protocol;
  setup.sensor_id = o.sensor;
  setup.operator_name = o.operator_name;
  setup.repetitions = o.repetitions;
  setup.calibration_path = o.cal;
  setup.session_dir = o.session_dir.empty() ? homeFolder("sessions") : o.session_dir;
  setup.store_root = o.store.empty() ? homeFolder("calibrations") : o.store;
  auto src = gd::SourceSettings::fromSpec(o.source);
  if (!src) return reportUsage(src.error().message);
  setup.source = *src;
  setup.source.speed = o.speed;
  setup.source.device_profile = o.device_profile;
  setup.source.baud = o.baud;
  auto sim = gd::simulationFromSpecs(o.sim_imu, o.sim_gimbal, o.seed);
  if (!sim) return sim.error().kind == core::ErrorKind::Usage ? reportUsage(sim.error().message) : reportError(sim.error().message);
  setup.simulation = *sim;
  if (const auto problems = setup.validate(); !problems.empty()) return reportUsage(problems.front());
  if (setup.source.kind == gd::SourceKind::Internal)
    return reportUsage("--source internal needs an operator confirming each step: use the app (gimballab --mode guided "
                       "--source internal)");
  auto session = gd::GuidedSession::create(setup, now);
  if (!session) {
    const auto& e = session.error();
    return e.kind == core::ErrorKind::Usage || e.kind == core::ErrorKind::Protocol ? reportUsage(e.message)
                                                                                    : reportError(e.message);
  }
  return drive(*session, o);
}

int resumeSession(const SessionOptions& o) {
  const double now = std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
  std::optional<gd::SourceSettings> source;
  if (o.source_given) {
    auto src = gd::SourceSettings::fromSpec(o.source);
    if (!src) return reportUsage(src.error().message);
    src->speed = o.speed;
    src->device_profile = o.device_profile;
    src->baud = o.baud;
    source = *src;
  }
  if (!source && o.speed != 1.0) {
    // Only the pace changes: the stored source at another speed.
    auto reader = core::session::SessionReader::open(o.path);
    if (!reader) return reportError(reader.error().message);
    auto stored = gd::GuidedSessionSetup::fromMetadata(reader->meta(), o.path);
    if (!stored) return reportError(stored.error().message);
    source = stored->source;
    source->speed = o.speed;
  }
  auto session = gd::GuidedSession::resume(o.path, now, source);
  if (!session) return reportError(session.error().message);
  return drive(*session, o);
}

void addSourceFlags(CLI::App* sub, SessionOptions* o) {
  sub->add_option("--device-profile", o->device_profile, "Device profile JSON (units, scale, rate) for serial / udp");
  sub->add_option("--baud", o->baud, "Serial baud rate (default: the device profile's)");
  sub->add_option("--speed", o->speed, "Speed of the simulator or of a replayed recording (1 = real time)")->check(CLI::PositiveNumber);
  sub->add_option("--timeout-s", o->timeout_s, "Give up after S seconds of wall time (session stays resumable)");
  sub->add_option("--stall-s", o->stall_s, "Silence after which the steps pause, s")->capture_default_str();
  sub->add_flag("--json", o->json, "Print one JSON object (contract keys) on stdout");
  sub->add_flag("--quiet", o->quiet, "No progress messages on stderr");
}

}  // namespace

void addSession(CLI::App& app) {
  auto* cmd = app.add_subcommand("session", "Guided sessions without a window: run a protocol, resume one");
  cmd->require_subcommand(1);
  auto o = std::make_shared<SessionOptions>();

  auto* run = cmd->add_subcommand("run", "Run a guided session; steps advance from the data as in the app");
  run->add_option("--protocol", o->protocol, "Protocol name (see `protocols`)")->required();
  run->add_option("--source", o->source, "simulator | simulator-manual | serial:DEVICE | udp:PORT | replay:FILE")->capture_default_str();
  run->add_option("--sensor", o->sensor, "Sensor id, e.g. NilsPodX-6F13 (names its calibration store folder)");
  run->add_option("--operator", o->operator_name, "Who runs the session");
  run->add_option("--repetitions", o->repetitions, "Repetitions of the protocol (default: the protocol's)")
      ->check(CLI::PositiveNumber);
  run->add_option("--cal", o->cal, "Calibration JSON applied to the live data");
  run->add_option("--session-dir", o->session_dir, "Folder of the session file (default ~/GimbalLab/sessions)");
  run->add_option("--store", o->store, "Calibration store root (default ~/GimbalLab/calibrations)");
  run->add_option("--sim-imu", o->sim_imu, "Simulated sensor errors: none, typical or F.json")->capture_default_str();
  run->add_option("--sim-gimbal", o->sim_gimbal, "Simulated gimbal errors: none, typical or F.json")->capture_default_str();
  run->add_option("--seed", o->seed, "Seed of the simulated errors and noise")->capture_default_str();
  addSourceFlags(run, o.get());
  run->callback([o] { exitCode() = runSession(*o); });

  auto* res = cmd->add_subcommand("resume", "Continue an interrupted guided session");
  res->add_option("SESSION", o->path, "The session file (*.gimbal)")->required();
  res->add_option("--source", o->source, "Another source than the stored one: serial:DEVICE | udp:PORT | replay:FILE | simulator")
      ->each([o](const std::string&) { o->source_given = true; });
  addSourceFlags(res, o.get());
  res->callback([o] { exitCode() = resumeSession(*o); });
}

}  // namespace gimballab::cli
