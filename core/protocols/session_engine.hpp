#pragma once
/// \file session_engine.hpp
/// The session engine (docs/ARCHITECTURE.md, "Session engine"): an explicit state machine that
/// walks through the steps of a protocol on a stream of timestamped samples. It sees only
/// samples (t_s, acc_m_s2, gyr_rad_s), so it runs identically on live data, on the simulator
/// and on a file replayed at any speed.
///
/// Per step it knows the status
///   pending -> active (red) -> settling (yellow) -> done (green)
/// or skipped (with a reason) / redo (the step is repeated, a later attempt follows).
/// - Static step: active until the sensor is still in the expected pose; settling while the
///   hold countdown runs (movement restarts it); done when hold_s has been held. The recorded
///   span keeps growing while the sensor stays still and ends where the next motion began
///   (traced back from the first clearly moving sample to the gyro noise floor).
///   A wrong pose is reported with the sensor axis that is up now and the dial that is
///   probably set wrong.
/// - Rotation step: active until the rotation about rotation_axis_S starts and while it runs
///   (gyro integrated about the axis, progress = integrated / rotation_angle_deg); settling
///   once the angle is within tolerance of the target; done when the sensor is still again.
///   A rotation that stops short is reported as incomplete (the angle keeps accumulating when
///   the turn continues), one in the wrong sense or about the wrong axis is reported and the
///   step starts over.
///   A rotation whose start dials differ from where the last step left them first waits for
///   the start pose. Its span begins rotation_pad_s before the traced-back motion onset and
///   ends rotation_pad_s after the motion settled; the angle is integrated from the onset
///   with the gyro bias of the rest just before it.
/// - Move step: active until the end pose (end_dials) is reached and the sensor is still;
///   the operator may also confirm it with next().
///
/// Accuracy on the simulated operator (tests/core/protocols/test_session_engine.cpp, all
/// bundled protocols, BMI160-like uncalibrated sensor): static span ends within 0.52 s of the
/// true hold (0.17 s for Ferraris and 18 deg steps) with no more than 0.29 deg of true motion
/// inside (the frame's swing); rotation spans cover the true turn except 0.22 s at most.
///
/// "Still" is judged on a short sliding window: mean gyro norm below still_gyr_rad_s and the
/// accelerometer standard deviation (root of the summed per-axis variances) below
/// still_acc_std_m_s2. The pose check compares the measured gravity direction (mean acc of the
/// window) with the step's expected up direction expected_q_ES* Z_E.
///
/// A data gap (a timestamp jump larger than gap_s, or dataTimeout() from a live source that
/// has been silent) pauses the engine; it resumes with the next sample after the gap. What was
/// recorded is kept: a hold in progress continues when the sensor is found still in the same
/// pose, a rotation in progress cannot be verified across a gap and is marked redo.
/// Every transition is an EngineEvent (step, repetition, sample index, time, status, message).
#include <Eigen/Core>
#include <cstddef>
#include <deque>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/protocols/protocol.hpp"
#include "core/recording.hpp"
#include "core/result.hpp"

namespace gimballab::core::protocols {

/// Thresholds and behaviour of the session engine. All defaults suit a BMI160-class IMU
/// (NilsPod) on the manual gimbal at 50-1000 Hz.
struct EngineParams {
  /// Length of the sliding stillness window, s. Default: 0.5.
  double still_window_s = 0.5;
  /// Still if the mean gyro norm over the window is below this, rad/s. Default: 0.05
  /// (2.9 deg/s: well above BMI160 noise and bias, below the swing right after a move).
  double still_gyr_rad_s = 0.05;
  /// Still if the accelerometer standard deviation over the window (sqrt of the sum of the
  /// per-axis variances) is below this, m/s^2. Default: 0.15 (above BMI160 noise, about
  /// 0.035 m/s^2 summed over the axes; looser than the evaluation's rest sections, 0.1, because
  /// the engine must accept a hold live and its spans are shortened by section_settle_s later).
  /// The window measures are core/math/stillness.hpp's, shared with the rest detection of the
  /// evaluation and of the automatic calibration sections.
  double still_acc_std_m_s2 = 0.15;
  /// A sample is "moving" when its own gyro norm exceeds this, rad/s; the first moving sample
  /// of a run marks where a motion began. Default: 0.05.
  double motion_gyr_rad_s = 0.05;
  /// Below this gyro norm (bias removed) a sample is at the noise floor, rad/s: a motion's
  /// onset is traced back, and its end forward, to the first such sample. Default: 0.006
  /// (0.34 deg/s; BMI160 noise is about 0.1 deg/s per sample at 200 Hz).
  double onset_gyr_rad_s = 0.006;
  /// Largest angle between the measured and the expected up direction for a correct pose,
  /// deg; the measured up must moreover be nearer to the expected direction than to that of
  /// any other step of the protocol (so neighbouring 18 deg steps are told apart).
  /// An uncalibrated sensor reads gravity several degrees off (acc bias 0.6 m/s^2 alone is
  /// 3.5 deg), hence the margin. Default: 12.
  double pose_tolerance_deg = 12.0;
  /// After a pause or a gap a hold continues only if the up direction moved less than this,
  /// deg. Default: 2.
  double same_pose_deg = 2.0;
  /// A rotation has started when the integrated angle about the step axis leaves the rest
  /// value by more than this, deg. Default: 3.
  double rotation_start_deg = 3.0;
  /// A rotation is complete when the integrated angle is within this of rotation_angle_deg,
  /// deg (the manual turn is read by eye on the dial marks). Default: 9 (half a detent).
  double rotation_tolerance_deg = 9.0;
  /// ... or within this fraction of |rotation_angle_deg|, whichever is larger: an uncalibrated
  /// gyro has scale errors up to about 3 %, i.e. 11 deg on a full turn. Default: 0.05.
  double rotation_tolerance_fraction = 0.05;
  /// Integrated angle against the expected sense beyond which the rotation is reported as
  /// turned the wrong way, deg. Default: 20.
  double wrong_sense_deg = 20.0;
  /// Rotation about an axis other than rotation_axis_S beyond which the rotation is reported
  /// as about the wrong axis (and larger than the part about the right axis), deg. Default: 30.
  double wrong_axis_deg = 30.0;
  /// Samples of still data added before and after a rotation's motion in its span, s (imucal
  /// integrates the bias-corrected gyro over the section, so a little rest at the ends costs
  /// nothing and guarantees the whole turn is inside). Default: 0.25.
  double rotation_pad_s = 0.25;
  /// A timestamp step larger than this is a data gap, s. Default: 0.25.
  double gap_s = 0.25;
  /// Static imucal sections start this long after the hold start (the frame's swing after
  /// the move), s; the same rule as ProtocolSimulation::imucalSections. Default: 1.0.
  double section_settle_s = 1.0;
  /// Advance to the next step as soon as a step is done. false: wait for next(). Default: true.
  bool auto_advance = true;
  /// Repetitions of the whole protocol; 0 = the protocol's own `repetitions`. Default: 0.
  int repetitions = 0;

  /// Problems with the values (non-finite, non-positive, inconsistent), empty if valid.
  std::vector<std::string> validate() const;
};

/// Status of one step as the UI shows it.
enum class EngineStepStatus {
  Pending,   ///< not reached yet
  Active,    ///< current step, requirement not met (red)
  Settling,  ///< current step, nearly met: hold countdown running / angle reached (yellow)
  Done,      ///< requirement met (green)
  Skipped,   ///< skipped by the operator, with a reason
  Redo       ///< this attempt was discarded; the step is repeated
};
/// "pending", "active", "settling", "done", "skipped", "redo".
std::string_view toString(EngineStepStatus s);

/// What an event reports.
enum class EngineEventKind {
  StepStatus,        ///< the step's status changed (see EngineEvent::status)
  HoldRestarted,     ///< movement during a hold: the countdown starts again
  WrongPose,         ///< the sensor is still in a pose other than the step's
  RotationStarted,   ///< the rotation of a rotation step began
  RotationIncomplete,///< the sensor came to rest before the rotation angle was reached
  WrongSense,        ///< the rotation goes the other way; the step starts over
  WrongAxis,         ///< the rotation is about another axis; the step starts over
  SpanFinal,         ///< a done step's recorded span was closed (the sensor moved on)
  Paused,            ///< paused by the operator or by a data gap
  Resumed,           ///< running again
  RepetitionStarted, ///< "repetition r of n" begins
  Finished           ///< all steps of all repetitions are through
};
/// "step_status", "hold_restarted", "wrong_pose", ... (snake_case of the enumerator).
std::string_view toString(EngineEventKind k);

/// The span of a data gap, carried by the Paused and Resumed events it caused.
struct EngineGap {
  double from_s = 0.0;         ///< time of the last sample before the gap, s
  std::optional<double> to_s;  ///< time of the first sample after it; nullopt while it lasts
};

/// One transition, for the UI and the step log.
struct EngineEvent {
  EngineEventKind kind = EngineEventKind::StepStatus;
  std::size_t step = 0;        ///< index into Protocol::steps
  std::string step_id;         ///< step id
  int repetition = 0;          ///< 0-based repetition
  std::size_t sample = 0;      ///< index of the sample that caused it (samples seen so far - 1)
  double t_s = 0.0;            ///< time of that sample, s
  EngineStepStatus status = EngineStepStatus::Pending;  ///< status of the step after the event
  std::string message;         ///< human-readable text naming the step and what happened
  /// Set when a data gap caused the event: the Paused event of a gap (a timestamp jump, with
  /// its end; a silent live source, without) and the Resumed event that ends a gap whose
  /// Paused event could not know its end.
  std::optional<EngineGap> gap = std::nullopt;
};

/// Where one attempt of a step lies in the sample stream (sample indices count every sample
/// pushed, including those of pauses).
struct StepMarker {
  std::size_t step = 0;        ///< index into Protocol::steps
  std::string step_id;
  int repetition = 0;          ///< 0-based repetition
  StepKind kind = StepKind::Static;
  std::string section;         ///< imucal label, if any
  EngineStepStatus status = EngineStepStatus::Pending;
  std::optional<std::size_t> start;  ///< first sample of the data span
  std::optional<std::size_t> end;    ///< one past the last sample
  double t0_s = 0.0, t1_s = 0.0;     ///< times of start and of the last sample of the span
  double angle_deg = 0.0;      ///< rotation steps: integrated right-handed angle about the axis
  std::string note;            ///< skip reason or the last problem reported
  bool span_final = false;     ///< true once the span can no longer grow
};

/// Live view of the current step for the UI.
struct EngineProgress {
  std::size_t step = 0;         ///< current step index (== steps.size() when finished)
  int repetition = 0;           ///< 0-based
  int repetitions = 1;          ///< total
  EngineStepStatus status = EngineStepStatus::Pending;
  bool still = false;           ///< the stillness window says still
  bool paused = false;
  bool finished = false;
  double held_s = 0.0;          ///< static: time held so far in the current countdown, s
  double hold_remaining_s = 0.0;///< static: countdown, s
  double angle_deg = 0.0;       ///< rotation: integrated right-handed angle about the axis
  double target_deg = 0.0;      ///< rotation: rotation_angle_deg
  double fraction = 0.0;        ///< 0..1 progress of the current step
  std::string up_axis_now;      ///< sensor axis up now ("+X" ...), empty before a window
  std::string text;             ///< "repetition 3 of 5, step 4 of 41: ..." for a status bar
};

/// The state machine. Copyable (a copy continues independently). Not thread-safe.
class SessionEngine {
 public:
  /// `params` must be valid (EngineParams::validate()); invalid values are replaced by the
  /// defaults and reported in warnings().
  explicit SessionEngine(Protocol protocol, EngineParams params = {});

  /// Feeds one sample: time (s, any origin, non-decreasing), acc (m/s^2), gyro (rad/s).
  /// Non-finite values are refused with a message naming the sample; the sample still counts.
  Result<void> push(double t_s, const Eigen::Vector3d& acc_m_s2, const Eigen::Vector3d& gyr_rad_s);
  /// Feeds all samples of a chunk (SI units required; a raw chunk is refused whole).
  Result<void> push(const Recording& chunk);
  /// A live source has been silent for `silent_s` seconds: pauses when silent_s > gap_s.
  void dataTimeout(double silent_s);

  /// Operator: go to the next step. Allowed when the current step is done (auto_advance off)
  /// or a move step (the operator confirms the move). Otherwise an error says why not.
  Result<void> next();
  /// Operator: discard the current attempt of the current step and start it again.
  void redo();
  /// Operator: go back to step `index` of the current repetition; it and all later steps
  /// start over. Fails for an index out of range.
  Result<void> redo(std::size_t index);
  /// Operator: skip the current step with a reason (required, non-empty).
  Result<void> skip(const std::string& reason);
  /// The source has ended (recording stopped, file replay at its end): closes the span of a
  /// done static step that was still growing.
  void endOfData();
  /// Operator pause / resume. Samples pushed while paused are counted but not evaluated.
  void pause();
  void resume();

  /// New events since the last call.
  std::vector<EngineEvent> takeEvents();
  /// Every event so far.
  const std::vector<EngineEvent>& events() const { return m_events; }
  /// Final attempt of each (repetition, step), in protocol order per repetition, plus the
  /// discarded attempts (status Redo) in the order they happened.
  const std::vector<StepMarker>& markers() const { return m_markers; }
  /// The latest attempt of a step in a repetition, or nullptr.
  const StepMarker* marker(std::size_t step, int repetition = 0) const;
  /// Live state of the current step.
  EngineProgress progress() const;
  /// All steps of all repetitions are through.
  bool finished() const { return m_finished; }
  /// Samples seen so far.
  std::size_t samplesSeen() const { return m_n; }
  const Protocol& protocol() const { return m_protocol; }
  const EngineParams& params() const { return m_params; }
  /// Parameter problems found at construction.
  const std::vector<std::string>& warnings() const { return m_warnings; }

  /// imucal section list {label: {start, end}} of a calibration protocol from the markers of
  /// `repetition`: static sections start section_settle_s after the hold start. Fails naming
  /// the label when a section's step is not done (skipped, missing, still open).
  Result<nlohmann::json> imucalSections(int repetition = 0, double rate_hz = 0.0) const;

 private:
  struct WindowStats {
    bool full = false, still = false;
    Eigen::Vector3d acc_mean = Eigen::Vector3d::Zero();
    Eigen::Vector3d gyr_mean_vec = Eigen::Vector3d::Zero();
    double gyr_mean = 0.0, acc_std = 0.0, gyr_trend = 0.0;
  };
  enum class Phase { Waiting, Holding };  // static steps: before / during the countdown

  void evaluate(std::size_t k, double t, const Eigen::Vector3d& acc, const Eigen::Vector3d& gyr, double dt);
  void stepStatic(std::size_t k, double t);
  void stepRotation(std::size_t k, double t, const Eigen::Vector3d& gyr, double dt);
  void stepMove(std::size_t k, double t);
  void trailing(std::size_t k, double t);
  void activate(std::size_t step, std::size_t k, double t);
  void complete(std::size_t k, double t);
  void advance(std::size_t k, double t);
  void setStatus(EngineStepStatus s, std::size_t k, double t, const std::string& msg);
  void emitEvent(EngineEventKind kind, std::size_t k, double t, const std::string& msg, const StepMarker* about = nullptr,
                 std::optional<EngineGap> gap = std::nullopt);
  void enterPause(std::size_t k, double t, const std::string& why, std::optional<EngineGap> gap = std::nullopt);
  void leavePause(std::size_t k, double t, std::optional<EngineGap> gap = std::nullopt);
  void restartRotation();
  struct HistorySample {
    std::size_t index = 0;
    double dt = 0.0;
    Eigen::Vector3d gyr = Eigen::Vector3d::Zero();
  };
  const HistorySample* history(std::size_t index) const;
  bool quiet(const HistorySample& h) const;
  std::size_t motionOnsetAfter(std::size_t from) const;
  std::size_t settledAfter(std::size_t lastMoving) const;
  void reintegrateFrom(std::size_t onset, const Vec3& axis);
  double rotationTolerance_deg(double target_deg) const;
  bool poseMatches(const Vec3& up_expected_S, std::size_t k, double t, bool report = true);
  std::string poseDiagnosis(const Vec3& up_now_S, const DialAngles& expected, std::string* key) const;
  StepMarker& current();
  std::string stepLabel() const;

  Protocol m_protocol;
  EngineParams m_params;
  std::vector<std::string> m_warnings;
  int m_repetitions = 1;

  // Sliding window of recent samples.
  std::deque<Eigen::Vector3d> m_winAcc;
  std::deque<Eigen::Vector3d> m_winGyr;
  std::deque<double> m_winT;
  std::deque<HistorySample> m_history;  // raw gyro of the last 8 windows
  std::size_t m_windowN = 1;
  WindowStats m_win;

  std::size_t m_n = 0;           // samples seen
  std::optional<double> m_lastT; // time of the previous sample
  double m_dtNominal = 0.0;
  std::size_t m_motionRunStart = 0;  // first sample of the current run of moving samples
  bool m_inMotionRun = false;
  std::size_t m_lastMoving = 0;      // last sample whose gyro norm exceeded motion_gyr_rad_s
  std::size_t m_floorStart = 0;      // no span of the current step starts before this sample
  bool m_requireMotion = false;      // the current step's setting differs from the last one
  bool m_movedSinceActivation = false;
  bool m_anyMoving = false;          // a moving sample has been seen
  bool m_needStartPose = false;      // rotation: the start dials are not set yet

  std::size_t m_step = 0;
  int m_rep = 0;
  bool m_finished = false;
  bool m_paused = false, m_userPaused = false, m_gapPaused = false;
  double m_gapFrom_s = 0.0;  // last sample time before the gap that pauses (m_gapPaused)
  std::size_t m_markerIndex = 0;   // index into m_markers of the current attempt
  std::optional<std::size_t> m_trailingMarker;  // done static step whose span still grows
  Phase m_phase = Phase::Waiting;

  // Static hold.
  double m_holdStartT = 0.0;
  double m_heldBefore_s = 0.0;     // held before a pause / gap (kept)
  std::optional<Vec3> m_holdUp_S;  // up direction during the hold
  std::string m_lastWrongAxis;     // last wrong-pose report (to report changes only)

  // Rotation.
  double m_angle_rad = 0.0;        // integrated about the axis since the rest reference
  Eigen::Vector3d m_rotvec = Eigen::Vector3d::Zero();
  double m_restAngle_rad = 0.0;
  Eigen::Vector3d m_bias = Eigen::Vector3d::Zero();  // gyro mean at the last rest, rad/s
  std::size_t m_restIndex = 0;
  bool m_rotStarted = false;
  bool m_waitRest = false;  // a rejected turn: wait for rest before watching again
  bool m_incompleteReported = false;

  std::vector<EngineEvent> m_events;
  std::size_t m_eventsTaken = 0;
  std::vector<StepMarker> m_markers;

  // Up direction in S for every outer x inner detent (bearing does not change gravity).
  struct DetentPose {
    double outer_deg, inner_deg;
    Vec3 up_S;
  };
  std::vector<DetentPose> m_detentPoses;
  std::vector<Vec3> m_stepUps;  // expected up in S at the start and end of every step
};

}  // namespace gimballab::core::protocols
