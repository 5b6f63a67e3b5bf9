#include "core/guided/guided_session.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <filesystem>

#include "core/calibration/calibrate_recording.hpp"
#include "core/calibration/calibration_store.hpp"
#include "core/calibration/ferraris_sections.hpp"
#include "core/evaluation/allan.hpp"
#include "core/evaluation/gimbal_calibration.hpp"
#include "core/json_text.hpp"
#include "core/protocols/engine_step_log.hpp"
#include "core/session/session_reader.hpp"
#include "core/session/session_writer.hpp"

namespace gimballab::core::guided {

namespace proto = core::protocols;
namespace cal = core::calibration;
namespace ev = core::evaluation;
namespace ses = core::session;
namespace fs = std::filesystem;

namespace {

/// The part of a chunk a session file stores (no reference / movement / extra tracks).
Recording storable(const Recording& chunk) {
  Recording r = chunk;
  r.ref_q_ES.clear();
  r.movement.clear();
  r.extra.clear();
  return r;
}

/// UTC time stamp for file names: 20261216-084012-345.
std::string fileStamp() {
  const auto now = std::chrono::system_clock::now();
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() % 1000;
  const std::time_t t = std::chrono::system_clock::to_time_t(now);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[96];
  std::snprintf(buf, sizeof buf, "%04d%02d%02d-%02d%02d%02d-%03d", tm.tm_year + 1900, tm.tm_mon + 1, tm.tm_mday,
                tm.tm_hour, tm.tm_min, tm.tm_sec, static_cast<int>(ms));
  return buf;
}

/// Keeps only the last sample of every track of `r` (its units, rate and metadata stay): what a
/// live run needs of the samples it has stored (the time of the last one). A track that held
/// many samples (those of a resumed session, a copy read back) gives its memory back.
void keepLastSample(Recording& r) {
  const auto last = [](auto& v) {
    if (v.size() <= 1) return;
    v.erase(v.begin(), v.end() - 1);
    if (v.capacity() > 4096) v.shrink_to_fit();
  };
  last(r.t_s);
  last(r.acc_m_s2);
  last(r.gyr_rad_s);
  last(r.mag_uT);
  last(r.counter);
  last(r.true_q_ES);
  last(r.ref_q_ES);
  last(r.movement);
  for (auto& e : r.extra) last(e.second);
  r.sections.clear();
}

std::string fixed(double v, int prec) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", prec, v);
  return buf;
}

}  // namespace

double measuredRate_hz(const Recording& rec, double fallback) {
  return rateFromTimeStamps(rec.t_s, io::StreamStatistics::kGapIntervals, fallback);
}

struct GuidedSession::Impl {
  GuidedSessionSetup setup;
  proto::Protocol protocol;
  std::string path;
  std::optional<ses::SessionWriter> writer;
  std::unique_ptr<proto::SessionEngine> engine;
  std::unique_ptr<proto::TimedStepLog> timed;
  bool timedPaused = false;
  std::optional<cal::CalibrationInfo> applyCal;
  bool calWarned = false;
  // The samples in memory. A live run keeps none: the session file holds them, and
  // loadSamples() reads them back (finish(), recording()); between its chunks `rec` has the
  // first chunk's units, rate and metadata and the last sample stored. Holds every sample as
  // stored after a resume (until the first chunk), an import and loadSamples().
  Recording rec;
  bool allHeld = true;           // rec holds every sample of the session
  std::size_t liveCount = 0;     // samples of the session (stored before and pushed since)
  std::string loadError;         // why loadSamples() failed, empty if it did not
  double timeOffset_s = 0.0;     // added to a restarted source's times
  std::size_t resumed = 0;
  bool imported = false, done = false;
  std::optional<proto::StepAlignment> alignment;
  std::string alignmentText;
  std::vector<OperatorMessage> messages;
  bool stepsChanged = true;
  std::optional<io::StreamStatistics> timing;  // from the first chunk of this run
  std::int64_t counterDrops = 0;
  std::optional<SensorLogging> logging;  // internal:ble:ADDRESS, the sensor's own recording
  // A lost live source (sourceLost / sourceReturned).
  bool liveSeen = false;                  // push() had samples in this run
  bool sourceIsLost = false;
  std::string lostSource;                 // its name
  std::optional<double> returnedAfter_s;  // wall time without data, applied by the next push
  double timingShift_s = 0.0;             // session time minus the time the statistics see
  std::vector<GuidedSession::SourceGap> gaps;

  void say(std::string text, bool alarm) { messages.push_back({std::move(text), alarm}); }
  int repetitions() const {
    return setup.repetitions > 0 ? setup.repetitions : std::max(1, protocol.repetitions);
  }
  void handleEvents();
  void logTimedSteps();
  void afterTimed(const Result<void>& r);
  bool computeCalibration(GuidedResult& out);
  bool computeEvaluation(GuidedResult& out);
  bool computeNoise(GuidedResult& out);
  bool computeGimbal(GuidedResult& out);
  /// The session's recording in SI units with the applied calibration (noise, gimbal model).
  Result<Recording> calibratedRecording() const;
  /// Makes `rec` hold every sample of a live session: commits what the writer buffers and
  /// reads the samples back from the file (stored bit-exactly, so the same values the source
  /// delivered). On failure `rec` has no samples and loadError says why.
  void loadSamples();
  bool storeResult(const std::string& kind, const nlohmann::json& j, std::string& summary);
  /// Notes the state of the sensor's recording in the session (value sensor_logging).
  void noteLogging(const std::string& state, const std::string& text);
  void pollLogging();
  /// Stops the sensor's recording; false (with an alarm) when it could not be stopped.
  bool stopLogging(const std::string& why);
};

void GuidedSession::Impl::noteLogging(const std::string& state, const std::string& text) {
  if (!writer) return;
  if (auto r = writer->setValue("sensor_logging", state); !r) say("Session value not stored: " + r.error().message, true);
  // Started and stopped as planned are events; a lost link, a refusal or a failed stop warn.
  const bool planned = state == "started" || state == "stopped" || state == "cancelled";
  (void)writer->addNote(text, std::nullopt, planned ? ses::NoteKind::kEvent : ses::NoteKind::kWarning);
}

void GuidedSession::Impl::pollLogging() {
  if (!logging) return;
  if (auto r = logging->poll(); !r) {
    say(r.error().message, true);
    noteLogging(logging->state() == SensorLogging::State::Lost ? "lost" : "failed", r.error().message);
  }
}

bool GuidedSession::Impl::stopLogging(const std::string& why) {
  if (!logging || logging->state() == SensorLogging::State::Stopped) return true;
  const bool failedBefore = logging->state() == SensorLogging::State::Failed;
  if (auto r = logging->stop(); !r) {
    say(r.error().message, true);
    noteLogging("stop_failed", r.error().message);
    return false;
  }
  if (failedBefore) return true;
  const std::string text = "The sensor's recording was stopped over Bluetooth (" + why + ").";
  say(text, false);
  noteLogging(why == "session cancelled" ? "cancelled" : "stopped", text);
  return true;
}

void GuidedSession::Impl::handleEvents() {
  if (!engine) return;
  const auto events = engine->takeEvents();
  if (events.empty()) return;
  if (writer)
    if (auto r = proto::logEngineEvents(*writer, *engine, events); !r)
      say("Step log not stored: " + r.error().message, true);
  for (const auto& e : events) {
    using K = proto::EngineEventKind;
    switch (e.kind) {
      case K::HoldRestarted:
      case K::WrongPose:
      case K::RotationIncomplete:
      case K::WrongSense:
      case K::WrongAxis:
      case K::Paused: say(e.message, true); break;
      case K::StepStatus:
        stepsChanged = true;
        if (e.status == proto::EngineStepStatus::Done || e.status == proto::EngineStepStatus::Skipped)
          say(e.message, false);
        break;
      case K::RepetitionStarted:
      case K::Resumed:
      case K::RotationStarted:
        say(e.message, false);
        stepsChanged = true;
        break;
      case K::SpanFinal:
      case K::Finished: break;
    }
  }
}

void GuidedSession::Impl::logTimedSteps() {
  for (const auto& t : timed->takeCompleted()) {
    if (t.skipped)
      say("Step " + t.step_id + " skipped: " + t.note, false);
    else
      say("Step " + t.step_id + " done (" + fixed(t.done_s - t.mark_s, 1) + " s). Next: " +
              (timed->finished() ? std::string("import the recording") : protocol.steps[timed->step()].id),
          false);
    // No samples yet: the times are the computer clock's (session value step_clock).
    if (writer)
      if (auto w = writer->logStep(proto::toStepRecord(t)); !w) say("Step log not stored: " + w.error().message, true);
  }
}

void GuidedSession::Impl::afterTimed(const Result<void>& r) {
  if (!r) say(r.error().message, true);
  logTimedSteps();
  stepsChanged = true;
  if (!timed->finished()) return;
  if (logging && stopLogging("all steps logged"))
    say("All steps are logged. Copy the sensor's file to this computer and import it: the steps are found in it by "
        "their times and by what the data shows.",
        false);
  else
    say("All steps are logged. Stop the sensor's recording, copy its file to this computer and import it: the "
        "steps are found in it by their times and by what the data shows.",
        false);
}

GuidedSession::GuidedSession(std::unique_ptr<Impl> impl) : m(std::move(impl)) {}
GuidedSession::GuidedSession(GuidedSession&&) noexcept = default;
GuidedSession& GuidedSession::operator=(GuidedSession&&) noexcept = default;
GuidedSession::~GuidedSession() = default;

Result<GuidedSession> GuidedSession::create(GuidedSessionSetup setup, double now_s) {
  if (const auto problems = setup.validate(); !problems.empty())
    return fail(ErrorKind::Usage, "guided session: " + problems.front(), {{}, {}, "setup", {}});
  auto p = proto::findProtocol(setup.protocol);
  if (!p) return fail(ErrorKind::Protocol, p.error().message, p.error().where);
  auto impl = std::make_unique<Impl>();
  impl->protocol = *p;
  if (!setup.calibration_path.empty()) {
    auto c = cal::readCalibrationFile(setup.calibration_path);
    if (!c) return std::unexpected(c.error());
    impl->applyCal = c->info;
  }
  std::error_code ec;
  fs::create_directories(setup.session_dir, ec);
  if (ec)
    return fail(ErrorKind::Io, "cannot create the session folder " + setup.session_dir + ": " + ec.message(),
                {setup.session_dir, {}, {}, {}});
  const std::string stem = (setup.sensor_id.empty() ? std::string("sensor") : setup.sensor_id) + "_" + p->name + "_" + fileStamp();
  impl->path = (fs::path(setup.session_dir) / (stem + ".gimbal")).string();
  ses::SessionMeta meta = setup.toMetadata();
  const bool internal = setup.source.kind == SourceKind::Internal;
  if (internal) {
    meta.values["step_clock"] = "Unix time of the computer, s";
    meta.values["log_started_unix_s"] = numberText(now_s);
    if (!setup.source.ble_address.empty()) {
      // The sensor's recording starts with the session; no session file when it cannot.
      auto lg = SensorLogging::start(setup.source.ble_address);
      if (!lg) return std::unexpected(lg.error());
      impl->logging.emplace(std::move(*lg));
      meta.values["sensor_logging"] = "started";
    }
  }
  ses::SessionWriterParams wp;
  // A simulated session can be produced again; live data gets one fsync per block.
  if (setup.source.simulated()) wp.durability = ses::Durability::kNormal;
  auto w = ses::SessionWriter::create(impl->path, meta, wp);
  if (!w) {
    if (impl->logging) (void)impl->logging->stop();  // no session, no recording
    return std::unexpected(w.error());
  }
  impl->writer.emplace(std::move(*w));
  impl->setup = std::move(setup);
  if (internal) {
    impl->timed = std::make_unique<proto::TimedStepLog>(impl->protocol, impl->repetitions());
    impl->timed->begin(now_s);
    if (impl->logging)
      impl->say(impl->logging->describe() + (impl->logging->wasLoggingAlready() ? " (it was recording already)" : "") +
                    ". No live data: confirm each step with Space.",
                false);
    else
      impl->say("Start the sensor's own recording now. No live data: confirm each step with Space.", false);
  } else {
    proto::EngineParams ep;
    ep.repetitions = impl->setup.repetitions;
    impl->engine = std::make_unique<proto::SessionEngine>(impl->protocol, ep);
    impl->handleEvents();
  }
  return GuidedSession(std::move(impl));
}

Result<GuidedSession> GuidedSession::resume(const std::string& path, double now_s,
                                            const std::optional<SourceSettings>& source) {
  Recording stored;
  ses::SessionMeta meta;
  std::vector<ses::StepRecord> logged;
  {
    auto reader = ses::SessionReader::open(path);
    if (!reader) return std::unexpected(reader.error());
    if (reader->status() == ses::SessionStatus::kClosed)
      return fail(ErrorKind::State, path + ": the session was finished; there is nothing to resume", {path, {}, {}, {}});
    meta = reader->meta();
    logged = reader->steps();
    auto rec = reader->recording();
    if (!rec) return std::unexpected(rec.error());
    stored = std::move(*rec);
  }
  auto setup = GuidedSessionSetup::fromMetadata(meta, path);
  if (!setup) return std::unexpected(setup.error());
  if (source) {
    if (source->kind == SourceKind::Internal || setup->source.kind == SourceKind::Internal)
      if (source->kind != setup->source.kind)
        return fail(ErrorKind::Usage,
                    path + ": the session was recorded with source '" + setup->source.spec() +
                        "'; it cannot continue with '" + source->spec() + "'",
                    {path, {}, "source", {}});
    setup->source = *source;
  }
  auto p = proto::findProtocol(setup->protocol);
  if (!p) return fail(ErrorKind::Protocol, path + ": " + p.error().message, {path, {}, "protocol", {}});
  auto impl = std::make_unique<Impl>();
  impl->protocol = *p;
  impl->setup = *setup;
  impl->path = path;
  if (!setup->calibration_path.empty()) {
    auto c = cal::readCalibrationFile(setup->calibration_path);
    if (!c)
      impl->say("The calibration applied when the session started cannot be read (" + c.error().message +
                    "); the live data is shown uncalibrated.",
                true);
    else
      impl->applyCal = c->info;
  }
  ses::SessionWriterParams wp;
  if (setup->source.simulated()) wp.durability = ses::Durability::kNormal;
  auto w = ses::SessionWriter::openForResume(path, wp);
  if (!w) return std::unexpected(w.error());
  impl->writer.emplace(std::move(*w));

  if (setup->source.kind == SourceKind::Internal) {
    // Step times only: the log is rebuilt from the step records written as the steps were done.
    const auto started = parseNumber(meta.values.count("log_started_unix_s") ? meta.values.at("log_started_unix_s") : "");
    if (!started)
      return fail(ErrorKind::Format, path + ": session value log_started_unix_s is missing or not a number",
                  {path, {}, "log_started_unix_s", {}});
    impl->timed = std::make_unique<proto::TimedStepLog>(
        proto::rebuildTimedStepLog(*p, impl->repetitions(), *started, logged));
    if (!impl->timed->finished()) impl->timed->redo(now_s);  // the interrupted step starts over
    (void)impl->writer->addNote("session resumed", std::nullopt, ses::NoteKind::kEvent);
    if (!impl->timed->finished() && !setup->source.ble_address.empty()) {
      // The sensor may still record (the app was closed or crashed): keep its recording, or
      // start a new one. A sensor out of reach does not stop the resume.
      auto lg = SensorLogging::start(setup->source.ble_address);
      if (!lg) {
        impl->say(lg.error().message + ". Make sure the sensor records (start it by hand).", true);
        impl->noteLogging("failed", lg.error().message);
      } else {
        impl->logging.emplace(std::move(*lg));
        if (impl->logging->wasLoggingAlready()) {
          impl->say(impl->logging->describe() + ": it kept recording, carry on.", false);
        } else {
          impl->say(impl->logging->describe() +
                        ": its recording had stopped, a new one was started (the steps before are in its earlier file).",
                    true);
          impl->noteLogging("started", "The sensor's recording was started again on resume.");
        }
      }
    }
    impl->say(impl->timed->finished() ? "Session resumed: all steps are logged, import the sensor's recording."
                                      : "Session resumed at step " + std::to_string(impl->timed->step() + 1) + ".",
              false);
    return GuidedSession(std::move(impl));
  }
  proto::EngineParams ep;
  ep.repetitions = setup->repetitions;
  impl->engine = std::make_unique<proto::SessionEngine>(*p, ep);
  // Replaying the stored samples brings the engine to where it stood; its events are already
  // in the step log.
  Recording replay = storable(stored);
  replay.metadata.clear();
  replay.warnings.clear();
  replay.sections.clear();
  GuidedSession s(std::move(impl));
  if (replay.n() > 0) (void)s.m->engine->push(s.calibrated(replay));
  (void)s.m->engine->takeEvents();
  s.m->rec = std::move(replay);
  if (s.m->rec.rate_hz <= 0.0) s.m->rec.rate_hz = meta.rate_hz;
  s.m->resumed = s.m->rec.n();
  s.m->liveCount = s.m->rec.n();
  (void)s.m->writer->addNote("session resumed",
                             s.m->rec.n() > 0 ? std::optional<double>(s.m->rec.t_s.back()) : std::nullopt,
                             ses::NoteKind::kEvent);
  s.m->say("Session resumed at " + s.m->engine->progress().text, false);
  return s;
}

const GuidedSessionSetup& GuidedSession::setup() const { return m->setup; }
const proto::Protocol& GuidedSession::protocol() const { return m->protocol; }
const std::string& GuidedSession::path() const { return m->path; }
bool GuidedSession::internal() const { return m->timed != nullptr; }
std::size_t GuidedSession::resumedSamples() const { return m->resumed; }
const proto::SessionEngine* GuidedSession::engine() const { return m->engine.get(); }
const proto::TimedStepLog* GuidedSession::timedLog() const { return m->timed.get(); }
const Recording& GuidedSession::recording() const {
  if (!m->allHeld) m->loadSamples();
  return m->rec;
}
std::size_t GuidedSession::samplesWritten() const {
  return m->writer ? m->writer->appendedSamples() : m->allHeld ? m->rec.n() : m->liveCount;
}
const std::optional<cal::CalibrationInfo>& GuidedSession::appliedCalibration() const { return m->applyCal; }
const io::StreamStatistics& GuidedSession::timing() const {
  static const io::StreamStatistics none;
  return m->timing ? *m->timing : none;
}
void GuidedSession::setCounterDrops(std::int64_t total) {
  if (!m->timing || total <= m->counterDrops) return;
  m->timing->addCounterDrops(total - m->counterDrops);
  m->counterDrops = total;
}
const std::optional<proto::StepAlignment>& GuidedSession::alignment() const { return m->alignment; }
const std::string& GuidedSession::alignmentText() const { return m->alignmentText; }
bool GuidedSession::finished() const { return m->done; }

const std::vector<proto::StepMarker>& GuidedSession::markers() const {
  static const std::vector<proto::StepMarker> none;
  if (m->timed) return m->alignment ? m->alignment->markers : none;
  return m->engine ? m->engine->markers() : none;
}

std::vector<OperatorMessage> GuidedSession::takeMessages() { return std::exchange(m->messages, {}); }
bool GuidedSession::takeStepsChanged() { return std::exchange(m->stepsChanged, false); }

Recording GuidedSession::calibrated(const Recording& chunk) const {
  if (!m->applyCal) return chunk;
  auto c = cal::applyCalibration(chunk, *m->applyCal);
  if (c) return std::move(*c);
  if (!m->calWarned) {
    m->calWarned = true;
    m->say("The chosen calibration cannot be applied to the live data (" + c.error().message +
               "); using it uncalibrated.",
           true);
  }
  return chunk;
}

Result<void> GuidedSession::push(const Recording& chunkIn) {
  if (m->done || !m->engine)
    return fail(ErrorKind::State, m->path + ": this session takes no live data now", {m->path, {}, {}, {}});
  if (chunkIn.n() == 0) return {};
  m->liveSeen = true;
  Recording chunk = storable(chunkIn);
  const double rate = m->rec.rate_hz > 0.0 ? m->rec.rate_hz : chunk.rate_hz;
  const double dt = m->timing && m->timing->interval_s() > 0.0 ? m->timing->interval_s() : rate > 0.0 ? 1.0 / rate : 0.01;
  std::optional<SourceGap> gap;
  if (m->returnedAfter_s && m->rec.n() > 0) {
    // The first samples after a lost source: the device's clock is kept when it ran on with
    // the wall clock during the loss; a clock that restarted (a line decoder continues it one
    // interval on, a reopened port starts it at zero), stood still or jumped far is replaced
    // by the wall clock, so the gap shows in the session's time and time never goes back.
    const double last = m->rec.t_s.back(), silent = *m->returnedAfter_s;
    const double first = chunk.t_s.front() + m->timeOffset_s;
    const double jump = first - last;
    const bool ranOn = jump >= 0.5 * silent && jump <= 2.0 * silent + 1.0;
    SourceGap g{last, first, silent, !ranOn};
    if (!ranOn) {
      const double placed = std::max(silent, dt);
      m->timeOffset_s += last + placed - first;
      // The timing statistics see the device's samples continue: no drops for the loss.
      m->timingShift_s += placed - dt;
      g.to_s = last + placed;
    }
    gap = g;
  } else if (m->rec.n() > 0 && chunk.t_s.front() + m->timeOffset_s <= m->rec.t_s.back()) {
    // A restarted source (after a resume) counts its time from zero again: shift it after the
    // samples already stored.
    m->timeOffset_s = m->rec.t_s.back() + dt - chunk.t_s.front();
  }
  m->returnedAfter_s.reset();
  if (m->timeOffset_s != 0.0)
    for (double& t : chunk.t_s) t += m->timeOffset_s;
  if (gap) {
    m->gaps.push_back(*gap);
    const std::string text =
        "gap of " + fixed(gap->to_s - gap->from_s, 3) + " s: no data from " + m->lostSource + " for " +
        fixed(gap->silent_s, 2) + " s, samples missing between t = " + fixed(gap->from_s, 3) + " s and t = " +
        fixed(gap->to_s, 3) + " s (" +
        (gap->clock_restarted ? "the device's clock started again: the samples after the gap are placed by the computer's clock"
                              : "the device's time stamps kept") +
        ")";
    if (m->writer)
      if (auto r = m->writer->addNote(text, gap->from_s, ses::NoteKind::kGap); !r)
        m->say("Gap not noted in the session: " + r.error().message, true);
    m->say(m->lostSource + ": data again after " + fixed(gap->silent_s, 1) + " s; the gap from t = " +
               fixed(gap->from_s, 2) + " s to " + fixed(gap->to_s, 2) + " s is recorded in the session.",
           false);
  }
  Result<void> stored;
  if (m->writer)
    if (auto r = m->writer->appendSamples(chunk); !r) {
      m->say("Samples not stored: " + r.error().message, true);
      // The writer refuses a bad chunk with a plain error (Other); the file failing to take it
      // (disk full, I/O error, another writer, damage) has a kind of its own.
      stored = fail(r.error().kind == ErrorKind::Other ? ErrorKind::Format : ErrorKind::Io, r.error().message,
                    {m->path, {}, {}, {}});
    }
  if (!m->timing) {
    // The nominal rate is the source's (a device profile's rate_hz, the simulator's rate);
    // samples stored before a resume count too.
    m->timing.emplace(chunkIn.rate_hz > 0.0 ? chunkIn.rate_hz : m->rec.rate_hz);
    m->timing->add(m->rec);
  }
  if (m->timingShift_s != 0.0)
    for (double t : chunk.t_s) m->timing->add(t - m->timingShift_s);
  else
    m->timing->add(chunk);
  // The file keeps the samples; memory keeps the first chunk's header and the last sample.
  m->rec.append(chunk);
  keepLastSample(m->rec);
  m->allHeld = false;
  m->liveCount += chunk.n();
  // The file stores the data as it came; the engine sees it calibrated.
  if (auto r = m->engine->push(calibrated(chunk)); !r) m->say(r.error().message, true);
  m->handleEvents();
  return stored;
}

void GuidedSession::dataTimeout(double silent_s) {
  if (!m->engine || m->done) return;
  m->engine->dataTimeout(silent_s);
  if (m->writer) (void)m->writer->flush();
  m->handleEvents();
}

void GuidedSession::sourceLost(const std::string& source, const std::string& message, double silent_s) {
  if (!m->engine || m->done) return;
  // The steps pause once the silence is longer than a data gap (at once, or by the driver's
  // dataTimeout() calls while the source stays lost).
  m->engine->dataTimeout(silent_s);
  if (!m->sourceIsLost) {
    m->sourceIsLost = true;
    m->lostSource = source;
    if (!m->liveSeen) {
      // Nothing came in this run yet: nothing to keep, and no gap (a resumed session places
      // the first new samples after the stored ones).
      m->say(message + ".", true);
    } else {
      if (m->writer) {
        if (auto r = m->writer->flush(); !r) m->say("Samples not stored: " + r.error().message, true);
        (void)m->writer->addNote("source lost: " + message, m->rec.t_s.back(), ses::NoteKind::kWarning);
      }
      m->say(message + ". The " + std::to_string(samplesWritten()) +
                 " samples received are stored; the steps wait until the device delivers again.",
             true);
    }
  }
  m->handleEvents();
}

void GuidedSession::sourceNotice(const std::string& message) {
  if (m->writer) (void)m->writer->addNote(message, m->rec.t_s.empty() ? 0.0 : m->rec.t_s.back(), ses::NoteKind::kWarning);
  m->say(message + ".", false);
}

void GuidedSession::sourceReturned(double silent_s) {
  if (m->done || !m->sourceIsLost) return;
  m->sourceIsLost = false;
  if (!m->liveSeen) return;
  m->returnedAfter_s = std::isfinite(silent_s) ? std::max(silent_s, 0.0) : 0.0;
}

const std::vector<GuidedSession::SourceGap>& GuidedSession::sourceGaps() const { return m->gaps; }

Result<void> GuidedSession::next(double now_s) {
  if (m->done) return fail(ErrorKind::State, "the session has ended");
  if (m->timed) {
    if (m->timed->finished())
      return fail(ErrorKind::State, "All steps are logged: import the sensor's recording.");
    if (m->timedPaused) return fail(ErrorKind::State, "The session is paused: resume it first (Esc).");
    auto r = m->timed->mark(now_s);
    m->afterTimed(r);
    return r;
  }
  auto r = m->engine->next();
  if (!r) m->say(r.error().message, false);
  m->handleEvents();
  return r;
}

void GuidedSession::redo(double now_s) {
  if (m->done) return;
  if (m->timed) {
    if (m->timed->finished()) return;
    m->timed->redo(now_s);
    m->say("Step " + std::to_string(m->timed->step() + 1) + " starts again.", false);
    m->afterTimed({});
    return;
  }
  m->engine->redo();
  m->stepsChanged = true;
  m->handleEvents();
}

Result<void> GuidedSession::skip(const std::string& reason, double now_s) {
  if (m->done) return fail(ErrorKind::State, "the session has ended");
  if (m->timed) {
    auto r = m->timed->skip(reason, now_s);
    m->afterTimed(r);
    return r;
  }
  auto r = m->engine->skip(reason);
  if (!r) m->say(r.error().message, true);
  m->stepsChanged = true;
  m->handleEvents();
  return r;
}

bool GuidedSession::paused() const {
  if (m->timed) return m->timedPaused;
  return m->engine && m->engine->progress().paused;
}

void GuidedSession::togglePause(double now_s) {
  if (m->done) return;
  if (m->timed) {
    // Without live data a pause interrupts the current attempt; it starts over on resume.
    if (m->timed->finished()) return;
    m->timed->redo(now_s);
    m->timedPaused = !m->timedPaused;
    if (m->timedPaused)
      m->say("Paused. The current step starts over when you resume.", false);
    else
      m->afterTimed({});
    return;
  }
  if (m->engine->progress().paused)
    m->engine->resume();
  else
    m->engine->pause();
  if (m->writer) (void)m->writer->flush();
  m->handleEvents();
}

bool GuidedSession::tick(double now_s) {
  if (m->done) return false;
  m->pollLogging();
  if (!m->timed || m->timedPaused || m->timed->finished()) return false;
  const std::size_t step = m->timed->step();
  const int rep = m->timed->repetition();
  m->timed->tick(now_s);
  if (m->timed->step() == step && m->timed->repetition() == rep) return false;
  m->afterTimed({});
  return true;
}

Result<void> GuidedSession::importRecording(const Recording& rec, const std::string& path) {
  if (!m->timed || m->done)
    return fail(ErrorKind::State, "Import: this session does not record internally, or it has ended.");
  if (!m->timed->finished())
    return fail(ErrorKind::State, "Import: step " + std::to_string(m->timed->step() + 1) + " of " +
                                      std::to_string(m->protocol.steps.size()) + " is not done yet.");
  auto a = proto::alignStepLog(m->protocol, m->timed->steps(), rec);
  if (!a) {
    Error e = a.error();
    e.message = "Import: " + e.message;
    if (e.kind == ErrorKind::Other) e.kind = ErrorKind::Sections;
    if (e.where.file.empty()) e.where.file = path;
    return std::unexpected(std::move(e));
  }
  Recording samples = storable(rec);
  if (m->writer) {
    if (auto r = m->writer->setValue("imported_recording", path); !r) m->say(r.error().message, true);
    if (auto r = m->writer->appendSamples(samples); !r)
      return fail(ErrorKind::Io, "Import: storing the samples in the session: " + r.error().message, {m->path, {}, {}, {}});
  }
  m->rec = std::move(samples);
  m->alignment = std::move(*a);
  const auto& al = *m->alignment;
  m->alignmentText = "Step log aligned to " + fs::path(path).filename().string() + ": " + std::to_string(al.refined) +
                     " of " + std::to_string(al.refined + al.unrefined) + " steps placed on matching data, agreement " +
                     fixed(100.0 * al.score, 0) + " %, " +
                     (al.from_timestamps ? "sensor clock " + fixed(al.correction_s, 2) + " s off the computer's"
                                         : std::string("no time stamps in the file, found by searching it")) +
                     ".\n";
  for (const auto& w : al.warnings) m->alignmentText += "Warning: " + w + "\n";
  if (m->writer) {
    for (const auto& mk : al.markers) {
      ses::StepRecord r;
      r.step_index = static_cast<int>(mk.step);
      r.step_id = mk.step_id;
      r.repetition = mk.repetition;
      r.status = mk.status == proto::EngineStepStatus::Skipped ? ses::StepStatus::kSkipped : ses::StepStatus::kDone;
      if (mk.start && mk.end) {
        r.start_sample = *mk.start;
        r.end_sample = *mk.end;
        r.start_t_s = mk.t0_s;
        r.end_t_s = mk.t1_s;
      }
      r.note = "aligned to the imported recording" + (mk.note.empty() ? std::string() : ": " + mk.note);
      if (auto w = m->writer->logStep(r); !w) m->say(w.error().message, true);
    }
    (void)m->writer->addNote(m->alignmentText, std::nullopt, ses::NoteKind::kEvent);
  }
  m->imported = true;
  m->stepsChanged = true;
  return {};
}

bool GuidedSession::readyToFinish() const {
  if (m->done) return false;
  if (m->timed) return m->imported;
  return m->engine && m->engine->finished();
}

void GuidedSession::abandon() {
  m->writer.reset();  // commits what is buffered, leaves the session open
  m->logging.reset();  // as a crash would: the sensor keeps recording
  m->done = true;
}

void GuidedSession::cancel(const std::string& reason) {
  if (m->done) return;
  m->stopLogging("session cancelled");
  if (m->writer) {
    (void)m->writer->addNote("session cancelled" + (reason.empty() ? std::string() : ": " + reason), std::nullopt,
                             ses::NoteKind::kEvent);
    m->writer.reset();
  }
  m->say("Session cancelled; it can be resumed from its file.", false);
  m->done = true;
}

const SensorLogging* GuidedSession::sensorLogging() const { return m->logging ? &*m->logging : nullptr; }

bool GuidedSession::Impl::computeCalibration(GuidedResult& out) {
  const double rate = out.measured_rate_hz;
  auto j = timed ? proto::imucalSectionsFromMarkers(
                       protocol, alignment ? alignment->markers : std::vector<proto::StepMarker>{}, 0,
                       static_cast<std::size_t>(std::lround(proto::EngineParams{}.section_settle_s * rate)))
                 : engine->imucalSections(0, rate);
  cal::SectionRequest req;
  req.use_annotated = false;
  req.expected_turn_deg = protocol.expected_angle_deg;
  req.given_description = timed ? "sections of the logged steps aligned to the recording" : "sections from the guided steps";
  if (j) {
    auto s = cal::sectionsFromJson(*j, "session engine");
    if (s) req.given = *s;
    else out.problems.push_back(s.error().message);
  } else {
    out.problems.push_back(j.error().message);
  }
  cal::CalibrationRequest request;
  request.sections = req;
  request.params.expected_angle_deg = protocol.expected_angle_deg;
  request.params.rate_hz = rate;
  request.params.comment = "guided session " + fs::path(path).filename().string();
  // Samples lost in gaps are integrated over the time stamps (core/sample_timing.hpp), so that
  // 1 % random drops do not take 1 % off the gyro scales.
  auto run = cal::calibrateRecording(rec, request);
  if (!run) {
    out.summary = (run.error().kind == ErrorKind::Sections || run.error().kind == ErrorKind::Io ||
                           run.error().kind == ErrorKind::Format
                       ? "No calibration: "
                       : "Calibration failed: ") +
                  run.error().message;
    return false;
  }
  GuidedCalibration gc;
  gc.outcome = std::move(run->outcome);
  gc.sections = std::move(run->sections);
  const cal::SectionChoice* choice = &gc.sections;
  const cal::FerrarisResult* r = &gc.outcome.result;
  const auto& c = r->info;
  std::string s = cal::calibrationSummaryText(gc.outcome);
  if (choice->origin == cal::SectionOrigin::Automatic && !out.problems.empty())
    s += "(The guided steps gave no sections: " + out.problems.back() + ")\n";
  bool ok = true;
  // Stored with its quality figures and grades, as the report reads them.
  const auto json = cal::calibrationToJsonString(c);
  if (!json) {
    s += "Not stored in the session: " + json.error().message + "\n";
    ok = false;
  } else if (writer) {
    nlohmann::ordered_json stored;
    stored["calibration"] = nlohmann::ordered_json::parse(*json);
    stored["quality"] = cal::qualityToJson(*r, gc.outcome.grades);
    stored["sections"] = cal::sectionsToJson(choice->sections);
    stored["sections_origin"] = cal::toString(choice->origin);
    if (auto a = writer->addResult({"calibration", "ferraris", jsonText(stored), {}}); !a) {
      s += "Not stored in the session: " + a.error().message + "\n";
      ok = false;
    }
  }
  if (!setup.sensor_id.empty() && !setup.store_root.empty()) {
    const cal::CalibrationStore store(setup.store_root);
    const auto now = std::chrono::time_point_cast<std::chrono::seconds>(std::chrono::system_clock::now());
    auto saved = store.save(c, setup.sensor_id, now);
    if (saved) {
      gc.saved_path = *saved;
      s += "Saved to the calibration store: " + *saved + "\n";
      // Its figures and grades beside it (the start page shows the grade).
      if (auto q = cal::saveQualityBeside(*saved, jsonText(cal::qualityToJson(*r, gc.outcome.grades), 2) + "\n"); !q)
        s += "Its quality figures were not saved: " + q.error().message + "\n";
    } else {
      s += "Not saved to the store: " + saved.error().message + "\n";
      out.problems.push_back(saved.error().message);
      ok = false;
    }
  } else {
    // Without a sensor id (or a store) the calibration is kept next to the session file.
    const std::string file = (fs::path(path).parent_path() / (fs::path(path).stem().string() + "_calibration.json")).string();
    if (auto w = cal::writeCalibrationFile(c, file); w) {
      gc.saved_path = file;
      s += std::string(setup.sensor_id.empty() ? "No sensor id" : "No calibration store") +
           ": not saved to a store; written to " + file + "\n";
    } else {
      s += "Not written: " + w.error().message + "\n";
      out.problems.push_back(w.error().message);
      ok = false;
    }
  }
  out.summary = s;
  out.calibration = std::move(gc);
  return ok;
}

bool GuidedSession::Impl::computeEvaluation(GuidedResult& out) {
  const int reps = timed ? timed->repetitions() : engine->progress().repetitions;
  const auto& mk = timed ? (alignment ? alignment->markers : std::vector<proto::StepMarker>{}) : engine->markers();
  std::vector<ev::EvaluationInput> inputs;
  for (int r = 0; r < reps; ++r) {
    const auto range = proto::repetitionRange(mk, r);
    if (!range || range->second > rec.n()) continue;
    ev::EvaluationInput in;
    in.recording = rec.slice(range->first, range->second);
    in.recording.rate_hz = out.measured_rate_hz;
    in.sensor = setup.sensor_id.empty() ? std::string("sensor") : setup.sensor_id;
    in.repetition = r + 1;
    inputs.push_back(std::move(in));
  }
  if (inputs.empty()) {
    out.summary = "No complete repetition to evaluate.";
    return false;
  }
  ev::EvaluationOptions o;
  o.calibration = applyCal;
  auto res = ev::evaluate(inputs, protocol, o);
  if (!res) {
    out.summary = "Evaluation failed: " + res.error().message;
    return false;
  }
  std::string s = std::to_string(inputs.size()) + " repetition(s) evaluated.\n";
  for (const auto& d : res->diagnostics) s += d + "\n";
  bool ok = true;
  if (writer)
    if (auto a = writer->addResult({"evaluation", protocol.name, jsonText(ev::resultToJson(*res)), {}}); !a) {
      s += "Not stored in the session: " + a.error().message + "\n";
      ok = false;
    }
  out.summary = s;
  out.evaluation = std::move(*res);
  return ok;
}

Result<Recording> GuidedSession::Impl::calibratedRecording() const {
  if (!applyCal) return rec;
  return cal::applyCalibration(rec, *applyCal);
}

void GuidedSession::Impl::loadSamples() {
  auto loaded = [this]() -> Result<Recording> {
    if (writer)
      if (auto f = writer->flush(); !f) return std::unexpected(f.error());
    return ses::loadSessionRecording(path);
  }();
  // Only the sample tracks come from the file; the header stays the one the source gave.
  Recording& r = rec;
  if (!loaded) {
    loadError = "The session's samples cannot be read back from " + path + ": " + loaded.error().message;
    say(loadError, true);
    r.t_s.clear();
    r.acc_m_s2.clear();
    r.gyr_rad_s.clear();
    r.mag_uT.clear();
    r.counter.clear();
    r.true_q_ES.clear();
  } else {
    loadError.clear();
    Recording& f = *loaded;
    r.t_s = std::move(f.t_s);
    r.acc_m_s2 = std::move(f.acc_m_s2);
    r.gyr_rad_s = std::move(f.gyr_rad_s);
    r.mag_uT = std::move(f.mag_uT);
    r.counter = std::move(f.counter);
    r.true_q_ES = std::move(f.true_q_ES);
  }
  r.ref_q_ES.clear();  // a session file stores neither reference, movement nor extra tracks
  r.movement.clear();
  r.extra.clear();
  r.sections.clear();
  allHeld = true;
}

bool GuidedSession::Impl::storeResult(const std::string& kind, const nlohmann::json& j, std::string& summary) {
  if (!writer) return true;
  if (auto a = writer->addResult({kind, protocol.name, jsonText(j), {}}); !a) {
    summary += "Not stored in the session: " + a.error().message + "\n";
    return false;
  }
  return true;
}

bool GuidedSession::Impl::computeNoise(GuidedResult& out) {
  auto r = calibratedRecording();
  if (!r) {
    out.summary = "Noise analysis failed: " + r.error().message;
    return false;
  }
  r->rate_hz = out.measured_rate_hz;
  auto a = ev::allanAnalysis(*r);
  if (!a) {
    out.summary = "Noise analysis failed: " + a.error().message;
    return false;
  }
  std::string s = "Noise analysis of " + std::to_string(a->n_samples) + " samples (" +
                  formatFixed(a->to_s - a->from_s, 1) + " s).\n";
  for (const auto& w : a->warnings) s += w.message + "\n";
  const bool ok = storeResult("noise", ev::allanJson(*a), s);
  out.summary = s;
  out.table = ev::allanTable(*a);
  return ok;
}

bool GuidedSession::Impl::computeGimbal(GuidedResult& out) {
  auto r = calibratedRecording();
  if (!r) {
    out.summary = "Gimbal model failed: " + r.error().message;
    return false;
  }
  r->rate_hz = out.measured_rate_hz;
  if (r->source_path.empty()) r->source_path = path;
  auto id = ev::identifyGimbalFromRecordings({*r}, protocol);
  if (!id) {
    out.summary = "Gimbal model failed: " + id.error().message;
    return false;
  }
  std::string s = "Gimbal model from " + std::to_string(id->n_gravity) + " holds and " + std::to_string(id->n_axes) +
                  " single-joint turns.\n";
  if (!applyCal) s += "No sensor calibration was applied: the accelerometer's errors enter the gravity directions.\n";
  const bool ok = storeResult("gimbal", id->toJson(), s);
  out.summary = s;
  out.table = ev::gimbalIdentificationTable(*id);
  return ok;
}

GuidedResult GuidedSession::finish() {
  GuidedResult out;
  if (m->done) {
    out.summary = "The session has already ended.";
    out.problems.push_back(out.summary);
    return out;
  }
  if (m->engine) {
    m->engine->endOfData();
    m->handleEvents();
  }
  // The results are computed on the samples as the file holds them.
  if (!m->allHeld) m->loadSamples();
  if (!m->loadError.empty()) out.problems.push_back(m->loadError);
  out.measured_rate_hz = measuredRate_hz(m->rec, m->rec.rate_hz);
  m->rec.rate_hz = out.measured_rate_hz;
  if (m->writer && out.measured_rate_hz > 0.0)
    (void)m->writer->setValue("measured_rate_hz", numberText(out.measured_rate_hz));
  if (m->timing) {
    // The device clock is the truth: its rate, the drops it shows and the warning when the
    // nominal rate is not the real one are stored with the session.
    const auto& t = *m->timing;
    out.nominal_rate_hz = t.nominalRate_hz();
    out.dropped_samples = t.droppedSamples();
    if (auto w = t.rateWarning(m->path)) out.warnings.push_back(std::move(*w));
    if (auto w = t.dropWarning(m->path)) out.warnings.push_back(std::move(*w));
    if (m->writer) {
      if (out.nominal_rate_hz > 0.0) (void)m->writer->setValue("nominal_rate_hz", numberText(out.nominal_rate_hz));
      (void)m->writer->setValue("dropped_samples", std::to_string(out.dropped_samples));
      (void)m->writer->setValue("timing_jitter_s", numberText(t.jitter_s()));
      for (const auto& w : out.warnings) {
        (void)m->writer->setValue(w.kind == WarningKind::Timing ? "rate_warning" : "drop_warning", w.message);
        // The rate and the lost samples of the whole session: warnings, not a single gap.
        (void)m->writer->addNote("warning (" + std::string(toString(w.kind)) + "): " + w.message, std::nullopt,
                                 ses::NoteKind::kWarning);
      }
    }
    for (const auto& w : out.warnings) m->say(w.message, true);
  }
  const auto& p = m->protocol;
  bool ok = true;
  if (p.method == "ferraris")
    ok = m->computeCalibration(out);
  else if (p.purpose == "evaluation" || p.method.rfind("construction", 0) == 0)
    ok = m->computeEvaluation(out);
  else if (p.method == "noise")
    ok = m->computeNoise(out);
  else if (p.method == "gimbal-identify")
    ok = m->computeGimbal(out);
  else
    out.summary = "Session recorded.\n";
  if (m->writer) {
    if (auto r = m->writer->close(); !r) {
      ok = false;
      out.summary += "Session file: " + r.error().message + "\n";
      out.problems.push_back(r.error().message);
    }
    m->writer.reset();
  }
  out.summary = m->alignmentText + out.summary;
  if (!ok && out.problems.empty()) out.problems.push_back(out.summary);
  out.ok = ok;
  m->done = true;
  m->stepsChanged = true;
  return out;
}

}  // namespace gimballab::core::guided
