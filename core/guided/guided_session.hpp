#pragma once
/// \file guided_session.hpp
/// A guided session without a window (docs/ARCHITECTURE.md, "Guided sessions"): the session
/// file, the step engine on the live data, the step log and the results. The wizard
/// (ui/session_wizard) and `gimballab-cli session run|resume` are views and drivers of this
/// one class, so a session behaves the same with or without the GUI.
///
/// Life cycle: create() (or resume() of an interrupted file) -> push() every chunk a source
/// delivers (the file stores it as it came; the engine sees it with the chosen calibration
/// applied) and the operator's next() / redo() / skip() / togglePause() -> finish() once
/// readyToFinish(): computes the calibration (with grades, stored in the session and in the
/// calibration store) or the evaluation (stored in the session), and closes the file.
/// "Sensor records internally" (SourceKind::Internal) has no live data: next() confirms a
/// step on the caller's clock (`now_s`, Unix time), tick() runs the hold countdown, and at
/// the end importRecording() places the logged steps on the sensor's file. With a Bluetooth
/// address (source "internal:ble:ADDRESS") create() starts the NilsPod's recording (no session
/// file when it cannot), tick() watches the link, and the recording is stopped when the last
/// step is logged or on cancel(); abandon() and the destructor leave it running (a resumed
/// session finds it still recording).
///
/// Not thread-safe; all calls from one thread. Moving is allowed, copying is not.
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/calibration/calibration_report.hpp"
#include "core/calibration/calibration_info.hpp"
#include "core/calibration/ferraris_calibration.hpp"
#include "core/calibration/section_source.hpp"
#include "core/evaluation/evaluation.hpp"
#include "core/guided/guided_setup.hpp"
#include "core/guided/sensor_logging.hpp"
#include "core/io/stream_statistics.hpp"
#include "core/protocols/protocol.hpp"
#include "core/protocols/session_engine.hpp"
#include "core/protocols/step_log_alignment.hpp"
#include "core/recording.hpp"
#include "core/result.hpp"
#include "core/result_table.hpp"

namespace gimballab::core::guided {

/// A message for the operator (engine events, storage problems, step confirmations).
struct OperatorMessage {
  std::string text;
  bool alarm = false;  ///< something is wrong (red), else information
};

/// The calibration a Ferraris session produced.
struct GuidedCalibration {
  calibration::CalibrationOutcome outcome;  ///< result, grades, origin of the sections
  calibration::SectionChoice sections;      ///< the sections used
  /// The calibration file: in the calibration store, or (no sensor id or store) next to the
  /// session file as <session>_calibration.json; empty when it could not be written.
  std::string saved_path;
};

/// What finish() computed.
struct GuidedResult {
  bool ok = false;                      ///< results computed and stored, session file closed
  std::string summary;                  ///< plain text for the result page / the terminal
  std::vector<std::string> problems;    ///< what failed (each names the cause)
  std::optional<GuidedCalibration> calibration;
  std::optional<evaluation::EvaluationResult> evaluation;
  /// The figures of the other protocols (static-hold: the noise figures; gimbal-identify: the
  /// gimbal model), also stored in the session as a result of kind "noise" / "gimbal".
  std::optional<ResultTable> table;
  double measured_rate_hz = 0.0;        ///< from the session's time stamps
  double nominal_rate_hz = 0.0;         ///< the source's (device profile's) rate, 0 if unknown
  std::int64_t dropped_samples = 0;     ///< by time-stamp gaps and the device's counter
  /// Timing warnings (Timing: measured and nominal rate differ by more than 0.5 %;
  /// SamplesLost: drops), also stored in the session (values rate_warning, drop_warning).
  std::vector<Warning> warnings;
};

class GuidedSession {
 public:
  /// Creates the session file in setup.session_dir and the engine (or the step log of an
  /// internal recording, started at `now_s`). Errors: Usage (invalid setup, naming the field),
  /// Protocol, Io (folder or file), Format (calibration file).
  static Result<GuidedSession> create(GuidedSessionSetup setup, double now_s);
  /// Reopens the interrupted session `path`: its setup from the file's metadata (a source
  /// given in `source` replaces the stored one, e.g. another UDP port), the engine brought to
  /// where it stopped by replaying the stored samples (the step log is not written twice).
  /// An internal recording's log is rebuilt from its step records; its interrupted step
  /// starts over at `now_s`.
  static Result<GuidedSession> resume(const std::string& path, double now_s,
                                      const std::optional<SourceSettings>& source = std::nullopt);

  GuidedSession(GuidedSession&&) noexcept;
  GuidedSession& operator=(GuidedSession&&) noexcept;
  GuidedSession(const GuidedSession&) = delete;
  GuidedSession& operator=(const GuidedSession&) = delete;
  /// Commits what is buffered; leaves a session that was not finished open (resumable).
  ~GuidedSession();

  const GuidedSessionSetup& setup() const;
  const protocols::Protocol& protocol() const;
  /// The session file.
  const std::string& path() const;
  /// Sensor records internally (no live data).
  bool internal() const;
  /// Samples stored before this run (0 for a new session): a resumed simulator continues
  /// after them.
  std::size_t resumedSamples() const;

  /// Feeds the samples of a source (time from the source's first sample; a source restarted
  /// after a resume is shifted behind the stored samples). Stores them, runs the engine on the
  /// calibrated data. Errors: Io when the session file cannot store them (disk full, I/O error:
  /// the samples stay buffered and the driver should stop; the engine still sees them), Format
  /// when the session file refuses the chunk (e.g. time going backwards; later chunks are taken),
  /// State when the session does not take live data.
  Result<void> push(const Recording& chunk);
  /// The calibrated form of a chunk, as the engine sees it (for plots and live estimates).
  Recording calibrated(const Recording& chunk) const;
  /// Timing of the samples pushed so far on the source's clock (rate, jitter, drops), against
  /// the nominal rate of the first chunk (a device profile's rate_hz).
  const io::StreamStatistics& timing() const;
  /// The source's own count of samples its counter showed missing (total so far).
  void setCounterDrops(std::int64_t total);
  /// A live source has been silent for `silent_s`: pauses the engine when longer than a gap.
  void dataTimeout(double silent_s);
  /// The live source `source` (its name) is lost (core/guided/source_link.hpp: silent too
  /// long, or gone): `message` names it and says how long it has been silent. The first call of a loss pauses
  /// the steps (as dataTimeout), commits every sample received, notes the loss in the file (a
  /// note of kind warning at the last sample's time) and tells the operator (an alarm); later
  /// calls of the same loss keep the steps paused.
  void sourceLost(const std::string& source, const std::string& message, double silent_s);
  /// The lost source delivers again after `silent_s` of wall time without data. The next
  /// push() places its first sample `silent_s` after the last stored one when the source's own
  /// clock restarted, stood still or jumped implausibly during the loss (its time stamps are
  /// kept when they ran on with the wall clock), so that the session's time shows the gap and
  /// never goes back; the gap is stored as a note of kind gap with its span. The steps go on
  /// as after any data gap: a hold continues in the same pose, an interrupted turn is redone.
  void sourceReturned(double silent_s);
  /// What the live source noticed (core/guided/source_link.hpp, a Notice: a second UDP sender
  /// ignored): noted in the file (kind warning) and told to the operator.
  void sourceNotice(const std::string& message);
  /// A gap left by a lost source in this run.
  struct SourceGap {
    double from_s = 0.0;  ///< time of the last sample before it (session time)
    double to_s = 0.0;    ///< time of the first sample after it
    double silent_s = 0.0;       ///< wall time without data
    bool clock_restarted = false;  ///< placed by the wall clock (the device's clock restarted)
  };
  /// The gaps of lost sources so far (this run).
  const std::vector<SourceGap>& sourceGaps() const;
  /// Operator actions; `now_s` is the caller's clock (used by internal recordings only).
  Result<void> next(double now_s);
  void redo(double now_s);
  Result<void> skip(const std::string& reason, double now_s);
  void togglePause(double now_s);
  bool paused() const;
  /// Internal recordings: advances a running hold countdown and watches the sensor's recording
  /// over Bluetooth (a lost link or a sensor that stopped is an alarm message). Returns true
  /// when the step changed.
  bool tick(double now_s);

  /// Internal recordings, after the last step: places the logged steps on the sensor's
  /// recording `rec` (loaded from `path`), stores its samples and the aligned steps.
  /// Errors: State (not all steps logged), Units (raw data), Sections (cannot be aligned).
  Result<void> importRecording(const Recording& rec, const std::string& path);

  /// All steps are through (and, for internal recordings, the recording was imported).
  bool readyToFinish() const;
  /// Computes and stores the results and closes the session file. Callable once; the result
  /// also says what failed (ok = false) when only part could be done.
  GuidedResult finish();
  /// finish() ran.
  bool finished() const;
  /// Drops the file without closing it (as a crash would): the session stays resumable.
  void abandon();
  /// The operator ends the session without results: stops the sensor's recording (internal
  /// with Bluetooth), notes `reason` in the file and leaves it resumable.
  void cancel(const std::string& reason);
  /// The sensor's recording started over Bluetooth (internal:ble:ADDRESS), or nullptr.
  const SensorLogging* sensorLogging() const;

  /// Messages since the last call.
  std::vector<OperatorMessage> takeMessages();
  /// True once after the step list (statuses, attempts) changed.
  bool takeStepsChanged();

  /// The engine (nullptr for internal recordings).
  const protocols::SessionEngine* engine() const;
  /// The step log of an internal recording (nullptr otherwise).
  const protocols::TimedStepLog* timedLog() const;
  /// Where each step lies in recording(): the engine's markers, or the aligned log's.
  const std::vector<protocols::StepMarker>& markers() const;
  /// Every sample of the session as stored (uncalibrated). A live session keeps its samples in
  /// the session file only (memory does not grow with the session's length): the first call
  /// after new samples commits what is buffered and reads them all back from the file, and
  /// the copy is held until the next push(). A file that cannot be read gives no samples and
  /// an alarm message naming it.
  const Recording& recording() const;
  /// Samples stored so far (including those of earlier runs).
  std::size_t samplesWritten() const;
  /// The calibration applied to the live data, if any.
  const std::optional<calibration::CalibrationInfo>& appliedCalibration() const;
  /// The alignment of an imported recording.
  const std::optional<protocols::StepAlignment>& alignment() const;
  /// What the alignment found, one line per fact (for the result page).
  const std::string& alignmentText() const;

 private:
  struct Impl;
  explicit GuidedSession(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> m;
};

/// Sampling rate from time stamps: the mean of the regular intervals (those within a factor
/// 1.5 of the median one; robust to dropped samples and gaps, and exact for a 102.4 Hz device
/// with integer-millisecond stamps, whose median step is 10 ms); `fallback` when there are
/// fewer than two increasing time stamps.
double measuredRate_hz(const Recording& rec, double fallback = 0.0);

}  // namespace gimballab::core::guided
