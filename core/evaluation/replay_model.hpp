#pragma once
/// \file replay_model.hpp
/// The state of the replay workspace without any widget: the time cursor and its play clock
/// (speed, frame steps, a looped range), the places to jump to (steps, sections), the step list
/// and step log of a session file, the orientation of each compared filter with its error
/// against whatever reference the recording has, and the export of a selected range.
///
/// References, in the order they are used:
/// - BROAD's optical reference (Recording::ref_q_ES, scored where movement == 1): the error is
///   BROAD's inclination error (filters/broad_metric.hpp), its RMSE is `broad`'s;
/// - the simulator's truth (Recording::true_q_ES): the inclination error against the truth,
///   likewise in the earth frame (heading of a 6D filter is arbitrary);
/// - a session of a gimbal protocol: during each static step, the geodesic angle between the
///   estimate and the step's expected orientation after aligning the heading once on the first
///   static step (step_errors.hpp, defined steps). The expected orientation is the step's dial
///   setting through the gimbal's kinematic chain (evaluation::referenceQ_ES: the ideal chain,
///   or a calibrated gimbal model when one is given). The thesis errors of the protocol's method
///   (18 deg method or defined steps) are computed from the step means as the evaluation does.
///
/// A session with truth columns (a simulated session) has both: the error against the truth
/// is the track's error, the error against the expected pose its pose error beside it.
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "core/filters/filter_common.hpp"
#include "core/gimbal/gimbal_model.hpp"
#include "core/math/rotation.hpp"
#include "core/protocols/protocol.hpp"
#include "core/recording.hpp"
#include "core/result.hpp"
#include "core/session/session_types.hpp"

namespace gimballab::core::replay {

using math::Quat;

/// Index of the sample nearest to time t in sorted times (clamped to the ends; 0 when empty).
std::size_t nearestSample(std::span<const double> t_s, double t);

/// The time cursor and the play clock of a recording's time line.
class ReplayClock {
 public:
  static constexpr double kMinSpeed = 0.1;   ///< slowest play speed (x real time)
  static constexpr double kMaxSpeed = 10.0;  ///< fastest play speed

  ReplayClock() = default;
  /// The sample times the cursor moves over (not owned; must outlive the clock). Puts the
  /// cursor on the first sample, paused, without a loop.
  explicit ReplayClock(std::span<const double> t_s);

  double cursor() const { return m_cursor; }
  /// Sample nearest to the cursor.
  std::size_t sample() const { return m_sample; }
  double begin() const { return m_t.empty() ? 0.0 : m_t.front(); }
  double end() const { return m_t.empty() ? 0.0 : m_t.back(); }

  /// Moves the cursor to t (clamped to the time line; NaN is ignored).
  void seek(double t);
  /// Moves the cursor to a sample (clamped).
  void seekSample(std::size_t i);
  /// Moves by k samples (negative: back), from the sample nearest to the cursor.
  void stepFrames(long k);

  bool playing() const { return m_playing; }
  void play();
  void pause() { m_playing = false; }
  void togglePlay() { m_playing ? pause() : play(); }
  double speed() const { return m_speed; }
  /// Clamped to [kMinSpeed, kMaxSpeed].
  void setSpeed(double x);
  /// Next / previous speed of 0.1, 0.25, 0.5, 1, 2, 4, 10.
  void faster();
  void slower();

  /// Loops [t0, t1] while playing (swapped if reversed, clamped); nullopt: no loop.
  void setLoop(std::optional<std::pair<double, double>> range);
  const std::optional<std::pair<double, double>>& loop() const { return m_loop; }

  /// Advances a playing clock by wall_dt_s of real time times the speed: inside a loop the
  /// cursor wraps to its start, otherwise it stops (paused) at the end. Returns the cursor.
  double advance(double wall_dt_s);

  /// The first mark after the cursor (by more than half a sample) and moves there; false when
  /// there is none. `marks` must be sorted.
  bool jumpNext(std::span<const double> marks);
  /// The last mark before the cursor (by more than half a sample) and moves there.
  bool jumpPrevious(std::span<const double> marks);

 private:
  double halfSample() const;
  std::span<const double> m_t;
  double m_cursor = 0.0;
  std::size_t m_sample = 0;
  bool m_playing = false;
  double m_speed = 1.0;
  std::optional<std::pair<double, double>> m_loop;
};

/// One attempt of a protocol step in a session, as its step log records it.
struct StepRow {
  std::size_t step = 0;                                        ///< index into Protocol::steps
  std::string id;                                              ///< step id
  int repetition = 0;                                          ///< 0-based
  session::StepStatus status = session::StepStatus::kPending;  ///< last status of the attempt
  std::optional<std::size_t> start, end;  ///< samples [start, end), when the log has them
  double t0_s = std::numeric_limits<double>::quiet_NaN();  ///< start time (recording time)
  double t1_s = std::numeric_limits<double>::quiet_NaN();  ///< end time
  std::string note;  ///< last note of the attempt (the reason of a redo or skip)
  bool hasSpan() const { return start.has_value() && end.has_value() && *end > *start; }
};

/// What a step-log entry tells.
enum class LogKind {
  Step,     ///< a step became active or was done
  Redo,     ///< the operator repeated a step (note: the reason)
  Skip,     ///< the operator skipped a step (note: the reason)
  Event,    ///< an event of the session (wrong pose, turn started, session resumed, ...)
  Hold,     ///< a hold was restarted or broken (the sensor moved during a static step)
  Gap,      ///< samples are missing (the recording's warning or a device gap note)
  Warning,  ///< any other warning of the recording or the session
  Marker,   ///< a marker set while recording
  Note,     ///< a note of the operator, or a note of a file without note kinds
};
/// Every kind, in the order the log's filter offers them.
inline constexpr LogKind kLogKinds[] = {LogKind::Step,  LogKind::Redo,    LogKind::Skip,
                                        LogKind::Event, LogKind::Hold,    LogKind::Gap,
                                        LogKind::Warning, LogKind::Marker, LogKind::Note};
/// "step", "redo", "skip", "event", "hold", "gap", "warning", "marker", "note".
const char* logKindName(LogKind k);
/// The log kind of a stored session note.
LogKind logKindOf(session::NoteKind k);

/// One line of the step log, in time order.
struct LogEntry {
  double t_s = std::numeric_limits<double>::quiet_NaN();  ///< recording time, NaN if unknown
  LogKind kind = LogKind::Event;
  std::string text;
  std::optional<std::size_t> row;  ///< the StepRow it belongs to
};

/// The steps and log of a session file placed on its recording.
struct SessionTimeline {
  std::string protocol_name;
  std::optional<protocols::Protocol> protocol;  ///< the protocol, when it is known here
  std::vector<StepRow> rows;                    ///< attempts in the order they began
  std::vector<LogEntry> log;          ///< step records, notes and warnings, sorted by time
  std::vector<std::string> problems;  ///< e.g. protocol not found (the steps are still listed)
  /// The gimbal's construction errors (a calibrated model, GIMBAL.json): the expected poses
  /// are then those of this gimbal; nullopt: the ideal chain.
  std::optional<gimbal::GimbalErrors> gimbal;
  /// Start times of the rows, sorted, those less than 10 ms apart merged (the places "next /
  /// previous step" goes to).
  std::vector<double> marks() const;
  /// The row whose span holds t (the latest attempt when several do), or nullopt.
  std::optional<std::size_t> rowAt(double t) const;
  /// The dial setting of the gimbal at time t: the step's dials, moving linearly towards its
  /// end dials through a rotation step; nullopt without a protocol or outside every step.
  std::optional<gimbal::DialAngles> dialsAt(double t) const;
};

/// Builds the timeline from a session's step records and notes, placed on `rec` (the
/// session's own recording: sample indices and times are those of the log). `protocol` is
/// the session's protocol when it could be found.
SessionTimeline buildSessionTimeline(std::span<const session::StepRecord> steps,
                                     std::span<const session::NoteRecord> notes,
                                     const Recording& rec,
                                     std::optional<protocols::Protocol> protocol,
                                     std::string protocol_name);

/// Opens a session file and builds its timeline (the protocol is looked up by its name on the
/// protocol search path; when it is missing the timeline says so in `problems`).
Result<SessionTimeline> readSessionTimeline(const std::string& path, const Recording& rec);

/// Sections annotated in a recording (imucal's part column) as rows of a timeline, for
/// "next / previous section" on recordings that are no session.
std::vector<double> sectionMarks(const Recording& rec);

/// A filter to compare and its parameters (unset ones keep the registry's defaults).
struct FilterChoice {
  std::string name;
  std::map<std::string, double> params;
  bool operator==(const FilterChoice&) const = default;
};

/// The filters of the registry in the order the workspace offers them: batch-only (offline
/// smoothers) first, then the rest in registry order.
std::vector<std::string> offeredFilters();

/// What the error of a filter is measured against.
enum class ReferenceKind { None, Broad, Truth, ExpectedPose };

/// True when the session has static steps with samples and a known protocol: errors against
/// their expected poses can be computed.
bool hasExpectedPoses(const SessionTimeline* session);
/// The expected orientation of a protocol step: its dials through the session's gimbal model
/// (the ideal chain without one).
Quat expectedPose(const SessionTimeline& session, std::size_t step);
/// The label of the error plot's axis and of the figure beside it.
const char* referenceLabel(ReferenceKind k);

/// The reference a recording offers (see the file comment for the order).
ReferenceKind referenceOf(const Recording& rec, const SessionTimeline* session);

/// One filter's output over the whole recording with its errors.
struct FilterTrack {
  FilterChoice choice;
  std::vector<Quat> q_ES;         ///< one per sample
  std::vector<double> error_deg;  ///< per-sample error against the reference, NaN = not scored
  double rmse_deg = std::numeric_limits<double>::quiet_NaN();  ///< RMSE of error_deg
  std::size_t n_scored = 0;                                    ///< samples in the RMSE
  /// Heading alignment of the estimate to the reference (identity when there is none or the
  /// reference is BROAD / the truth, which are compared in the earth frame).
  Quat heading_align = Quat::Identity();
  /// Error against the expected pose of the static steps (NaN outside them) when the session
  /// has expected poses and the track's error is measured against another reference (truth or
  /// BROAD); empty otherwise (with ReferenceKind::ExpectedPose it is error_deg itself).
  std::vector<double> pose_error_deg;
  double pose_rmse_deg = std::numeric_limits<double>::quiet_NaN();  ///< RMSE of pose_error_deg
  std::size_t pose_n_scored = 0;
  /// Thesis errors of a gimbal-protocol session: RMSE over steps of the error angle, deg.
  std::optional<double> thesis_rmse_deg;
  std::string thesis_method;  ///< "steps18" or "defined-steps"
};

/// The per-sample error of q_ES against the recording's reference and its RMSE (fills
/// error_deg, rmse_deg, n_scored, heading_align and the thesis errors of `track`).
void computeErrors(FilterTrack& track, const Recording& rec, const SessionTimeline* session);

/// RMSE and count of the finite values of errors[first, last) (NaN, 0 when none).
std::pair<double, std::size_t> rmseOver(std::span<const double> errors, std::size_t first,
                                        std::size_t last);

/// Runs one filter over `rec` (SI units) and computes its errors. `cancel` (may be null) stops
/// the run: the error then has kind Cancelled.
Result<FilterTrack> runTrack(const FilterChoice& choice, const Recording& rec,
                             const SessionTimeline* session, filters::InitMode init,
                             const std::atomic<bool>* cancel = nullptr);

/// Background recomputation: submit() starts the runs of a set of filters on a worker thread
/// and cancels every run submitted before it; only the newest submission delivers its result
/// (`done` is called on the worker thread; stale runs call nothing). The destructor cancels and
/// waits.
class BackgroundRuns {
 public:
  using Done =
      std::function<void(std::uint64_t generation, Result<std::vector<FilterTrack>> tracks)>;
  BackgroundRuns();
  BackgroundRuns(const BackgroundRuns&) = delete;
  BackgroundRuns& operator=(const BackgroundRuns&) = delete;
  ~BackgroundRuns();

  /// Starts the runs; returns the submission's generation (1, 2, ...).
  std::uint64_t submit(std::shared_ptr<const Recording> rec,
                       std::shared_ptr<const SessionTimeline> session,
                       std::vector<FilterChoice> filters, filters::InitMode init, Done done);
  /// Cancels every run (none delivers).
  void cancelAll();
  /// Waits until every worker has ended.
  void wait();
  std::uint64_t generation() const { return m_generation.load(); }
  /// Runs that were stopped because a newer one came (for tests and the status line).
  std::size_t cancelledRuns() const { return m_cancelled.load(); }

 private:
  struct Worker;
  void reap(bool all);
  std::atomic<std::uint64_t> m_generation{0};
  std::atomic<std::size_t> m_cancelled{0};
  std::vector<std::unique_ptr<Worker>> m_workers;
};

/// Column prefix of a filter's orientation in an exported CSV: the filter's name, with "_2",
/// "_3" ... for the second and later tracks of the same filter.
std::vector<std::string> trackColumnPrefixes(std::span<const FilterTrack> tracks);

/// Samples [begin, end) of `rec` with each track's orientation as extra channels
/// PREFIX_q_w, PREFIX_q_x, PREFIX_q_y, PREFIX_q_z (trackColumnPrefixes), ready for
/// io::writeRecordingCsv with all_channels.
Recording exportRange(const Recording& rec, std::size_t begin, std::size_t end,
                      std::span<const FilterTrack> tracks);

/// Envelope of one channel for drawing at a zoom level: for every bucket of samples the
/// smallest and the largest value, in the order they occur, so that a line through the points
/// covers every sample's value (the picture of the raw data at that resolution). Levels of 32,
/// 512 and 8192 samples per bucket are precomputed (finer buckets are built from the samples
/// in view, which costs less than holding them); any other bucket size is built from the next
/// finer level. NaN samples are skipped (a bucket of NaN only gives one NaN point: a gap).
class Envelope {
 public:
  /// A channel: value i is data[i * stride] * scale (e.g. one axis of a Vector3d array).
  struct Channel {
    const double* data = nullptr;
    std::size_t stride = 1;
    double scale = 1.0;
    double at(std::size_t i) const { return data[i * stride] * scale; }
  };
  Envelope() = default;
  /// The channel's data must outlive the envelope (keep_alive may hold it).
  Envelope(std::span<const double> t_s, Channel channel,
           std::shared_ptr<const void> keep_alive = {});
  std::size_t size() const { return m_t.size(); }
  /// The sample times.
  std::span<const double> times() const { return m_t; }
  /// Points of samples [first, last) at `bucket` samples per bucket (1: the samples as they
  /// are), appended to keys / values.
  void points(std::size_t first, std::size_t last, std::size_t bucket, std::vector<double>& keys,
              std::vector<double>& values) const;
  /// Bytes held by the precomputed levels.
  std::size_t levelBytes() const;

 private:
  /// 2 points per bucket: its min and max in time order, as sample index and value (the
  /// bucket's first sample and NaN twice when none is finite). 12 bytes a point: the times
  /// are those of the samples.
  struct Level {
    std::size_t bucket = 0;
    std::vector<std::uint32_t> i;
    std::vector<double> v;
  };
  std::span<const double> m_t;
  Channel m_ch;
  std::shared_ptr<const void> m_keep;
  std::vector<Level> m_levels;
};

/// Bucket size for showing `visible_samples` samples with about `max_points` points: 1 when
/// they fit, else a power of two.
std::size_t envelopeBucket(std::size_t visible_samples, std::size_t max_points);

}  // namespace gimballab::core::replay
