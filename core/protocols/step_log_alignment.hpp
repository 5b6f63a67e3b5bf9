#pragma once
/// \file step_log_alignment.hpp
/// "Sensor records internally" (how NilsPods are used): the sensor logs to its own flash while
/// the operator walks through the protocol with no live data. The app only logs, on the
/// computer's clock, when each step was shown, when the operator said the gimbal was in place
/// (the hold countdown began) and when the step was done (TimedStepLog). Afterwards the
/// sensor's recording is imported and the logged steps are placed on it (alignStepLog):
///
/// 1. Coarse: the recording's absolute start time (Recording::first_sample_unix_s, set by
///    the NilsPod reader) maps the computer clock onto recording time. Without it the
///    whole recording is searched.
/// 2. Clock correction: a search over offsets (default +-60 s around the time stamps) for the
///    one that puts every logged hold on rest samples in the expected pose and every logged
///    turn around the expected angle about the expected axis; the middle of the best plateau
///    is taken. This absorbs a sensor clock that is set a few seconds off.
/// 3. Refinement per step by automatic section matching: a static step takes the rest segment
///    (calibration/auto_sections.hpp) that overlaps its logged hold most, clipped to the time
///    around the step; a rotation step takes the motion segments inside its logged span, with
///    a margin of rest on both sides, and its angle is measured. Steps that cannot be refined
///    keep their logged span and are named in the warnings.
///
/// The result is a list of StepMarkers in sample indices of the recording, the same form the
/// live SessionEngine produces, so calibration and evaluation take it unchanged.
#include <nlohmann/json.hpp>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "core/protocols/protocol.hpp"
#include "core/protocols/session_engine.hpp"
#include "core/recording.hpp"
#include "core/result.hpp"
#include "core/session/session_types.hpp"

namespace gimballab::core::protocols {

/// One attempt of a step as the operator performed it, on the computer's clock (s, any origin
/// shared by all entries; the wizard uses Unix time).
struct TimedStep {
  std::size_t step = 0;  ///< index into Protocol::steps
  std::string step_id;
  int repetition = 0;    ///< 0-based
  StepKind kind = StepKind::Static;
  double shown_s = 0.0;  ///< the step was shown to the operator
  double mark_s = 0.0;   ///< static: "in place, holding" (countdown began); else == shown_s
  double done_s = 0.0;   ///< static: countdown over; rotation / move: operator said done
  bool skipped = false;  ///< skipped with a reason (note)
  std::string note;
};

/// The operator's side of a session without live data: walks through the steps of all
/// repetitions driven by the operator and a clock. Static step: mark() starts the hold
/// countdown (hold_s), tick() completes it. Rotation and move steps: mark() says done.
/// Not thread-safe; times must not decrease.
class TimedStepLog {
 public:
  TimedStepLog(Protocol protocol, int repetitions);

  /// Shows the first step at `now_s`.
  void begin(double now_s);
  /// Operator: static step: starts the hold countdown (again, when already running: restarts
  /// it, e.g. after the operator bumped the gimbal); rotation / move step: done, next step.
  Result<void> mark(double now_s);
  /// Advances the countdown; completes a static step whose hold has run out.
  void tick(double now_s);
  /// Operator: the current attempt is discarded; the step is shown again at `now_s`.
  void redo(double now_s);
  /// Operator: skips the current step with a reason (required).
  Result<void> skip(const std::string& reason, double now_s);

  std::size_t step() const { return m_step; }
  int repetition() const { return m_rep; }
  int repetitions() const { return m_reps; }
  bool finished() const { return m_finished; }
  /// Static step with the countdown running.
  bool holding() const { return m_holding; }
  /// Seconds left of the countdown (hold_s before it starts).
  double holdRemaining_s(double now_s) const;
  /// Completed attempts (done or skipped), in the order they happened.
  const std::vector<TimedStep>& steps() const { return m_done; }
  /// Attempts completed since the last call (for the session's step log).
  std::vector<TimedStep> takeCompleted();
  const Protocol& protocol() const { return m_protocol; }

 private:
  void complete(double now_s, bool skipped, const std::string& note);

  Protocol m_protocol;
  int m_reps = 1;
  std::size_t m_step = 0;
  int m_rep = 0;
  bool m_started = false, m_finished = false, m_holding = false;
  double m_shown_s = 0.0, m_mark_s = 0.0;
  std::vector<TimedStep> m_done;
  std::size_t m_taken = 0;
};

/// The session step-log entry of a logged attempt (session without live data): status done or
/// skipped, start_t_s = mark_s and end_t_s = done_s on the computer clock, no samples, the
/// shown time or the skip reason in the note.
session::StepRecord toStepRecord(const TimedStep& t);

/// Rebuilds the operator's log of a session without live data from its step records, as
/// toStepRecord wrote them (in order; entries with samples, such as those of an aligned import,
/// are ignored). `started_s` is when the first step was shown (session value
/// "log_started_unix_s"). The log continues where the records stop.
TimedStepLog rebuildTimedStepLog(const Protocol& protocol, int repetitions, double started_s,
                                 std::span<const session::StepRecord> records);

/// Settings of alignStepLog.
struct StepAlignParams {
  /// Clock correction searched around the time-stamp mapping: +-search_s. Default 60 s.
  double search_s = 60.0;
  /// Grid of the coarse search, s. Default 0.1 s (refined to a tenth of it).
  double search_step_s = 0.1;
  /// Width of the pose match: a hold whose gravity direction is this far from the expected
  /// one scores exp(-1). Default 10 deg.
  double pose_width_deg = 10.0;
  /// A static section may extend this far past the logged end of its hold (the operator
  /// reads the next step before moving). Default 2 s.
  double after_done_s = 2.0;
  /// Logged spans are widened by this much when looking for their data. Default 1 s.
  double slack_s = 1.0;
  /// Rest kept on both sides of a rotation section. Default 1 s (imucal-like).
  double rotation_margin_s = 1.0;
  /// Accepted relative deviation of a measured turn from the protocol's angle. Default 0.10.
  double turn_tolerance = 0.10;
  /// Problems with the settings.
  std::vector<std::string> validate() const;
};

/// Result of alignStepLog.
struct StepAlignment {
  /// recording time = computer clock + clock_to_recording_s.
  double clock_to_recording_s = 0.0;
  /// Whether the recording's absolute start time was used for the coarse mapping.
  bool from_timestamps = false;
  /// The search's correction to the time-stamp mapping, s (the sensor clock's offset).
  double correction_s = 0.0;
  /// Mean agreement of the logged steps with the data at the chosen offset, 0..1.
  double score = 0.0;
  /// One marker per logged attempt (done or skipped), sample indices of the recording.
  std::vector<StepMarker> markers;
  std::size_t refined = 0;    ///< steps placed on matching data
  std::size_t unrefined = 0;  ///< steps that kept their logged span (named in warnings)
  std::vector<std::string> warnings;
};

/// Places the logged steps of `protocol` on `rec` (SI units). `rec_start_clock_s` is the
/// computer-clock time of the recording's first sample; when absent it is read from
/// rec.first_sample_unix_s, and without that the whole recording is searched.
/// Fails with a message naming the problem (no steps, recording too short for the log,
/// nothing of the log found in the data).
Result<StepAlignment> alignStepLog(const Protocol& protocol, const std::vector<TimedStep>& log,
                                   const Recording& rec, std::optional<double> rec_start_clock_s = std::nullopt,
                                   const StepAlignParams& params = {});

/// The latest attempt of (step, repetition) in `markers`, or nullptr.
const StepMarker* findMarker(const std::vector<StepMarker>& markers, std::size_t step, int repetition);

/// imucal section list {label: {start, end}} of a calibration protocol from `markers` of one
/// repetition; static sections start `settle_samples` after their first sample. Fails naming
/// the label of a section whose step is missing, skipped or not done.
Result<nlohmann::json> imucalSectionsFromMarkers(const Protocol& protocol, const std::vector<StepMarker>& markers,
                                                 int repetition, std::size_t settle_samples);

/// First and one-past-last sample of all spans of `repetition` (redo attempts ignored), or
/// nullopt when it has none.
std::optional<std::pair<std::size_t, std::size_t>> repetitionRange(const std::vector<StepMarker>& markers,
                                                                   int repetition);

}  // namespace gimballab::core::protocols
