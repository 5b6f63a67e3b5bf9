#pragma once
/// \file session_types.hpp
/// Plain records stored in a session file (`*.gimbal`, see session_writer.hpp for the file
/// layout and the durability guarantees): session metadata, single samples, step-log entries,
/// results and notes.
#include "core/recording.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace gimballab::core::session {

/// Descriptive data of a session, written once by SessionWriter::create().
struct SessionMeta {
  std::string sensor_id;      ///< sensor the session records, e.g. "6f13"; may be empty
  std::string operator_name;  ///< who ran the session; may be empty
  std::string protocol;       ///< protocol name from resources/protocols, e.g. "ferraris"
  /// GimbalLab version that created the file. Default: the version of this build.
  std::string app_version = GIMBALLAB_VERSION;
  /// Creation time, UTC, ISO 8601 ("2026-12-12T07:08:03.250Z"). Filled in by create() when
  /// empty.
  std::string created_utc;
  double rate_hz = 0.0;  ///< nominal sampling rate, Hz (0 = unknown). Default: 0
  SampleUnits units;     ///< units of the stored acc / gyr samples. Default: SI
  /// Free key/values (settings, device info, ...). Keys must be non-empty.
  std::map<std::string, std::string> values;
};

/// Whether a session was closed properly. A session that is still "open" when no writer runs
/// was interrupted (crash, power loss, killed process) and can be resumed.
enum class SessionStatus { kOpen, kClosed };

/// "open" or "closed".
std::string_view toString(SessionStatus status);

/// One IMU sample, for appending samples one by one or from a live source.
struct Sample {
  double t_s = 0.0;                                     ///< sample time, s (finite, non-decreasing)
  Eigen::Vector3d acc_m_s2 = Eigen::Vector3d::Zero();   ///< specific force in S (session units)
  Eigen::Vector3d gyr_rad_s = Eigen::Vector3d::Zero();  ///< angular rate in S (session units)
  std::optional<std::uint32_t> counter;         ///< device sample counter, if the source has one
  std::optional<Eigen::Quaterniond> true_q_ES;  ///< ground truth q_ES (simulator), if known
  std::optional<Eigen::Vector3d> mag_uT;        ///< magnetometer, if the source has one
};

/// State of a protocol step in the step log.
enum class StepStatus {
  kPending,  ///< announced, not started
  kActive,   ///< the operator is performing it
  kDone,     ///< completed
  kSkipped,  ///< skipped by the operator
  kRedo,     ///< marked for repetition (a later entry repeats the step)
};

/// "pending", "active", "done", "skipped" or "redo".
std::string_view toString(StepStatus status);
/// Inverse of toString(StepStatus); nullopt for any other text.
std::optional<StepStatus> parseStepStatus(std::string_view text);

/// One entry of the step log. The log is append-only: every status change of a step is a new
/// entry, so the last entry tells where an interrupted session stands.
struct StepRecord {
  int step_index = 0;   ///< 0-based position of the step in the protocol (>= 0)
  std::string step_id;  ///< step identifier from the protocol definition (non-empty)
  int repetition = 0;   ///< 0-based repetition of the protocol (>= 0)
  std::optional<std::size_t> start_sample;   ///< first sample of the step, if known
  std::optional<std::size_t> end_sample;     ///< one past the last sample (exclusive), if known
  std::optional<double> start_t_s;           ///< time of start_sample, s, if known
  std::optional<double> end_t_s;             ///< time of the end of the step, s, if known
  StepStatus status = StepStatus::kPending;  ///< state this entry records
  std::string note;                          ///< free text, may be empty
  /// Wall-clock time of the entry, UTC, ISO 8601. Filled in by logStep() when empty.
  std::string logged_utc;

  /// Empty if valid, else a message naming the offending field.
  std::string check() const;
};

/// A stored result (calibration, evaluation table, ...), as JSON text.
struct ResultRecord {
  std::string kind;         ///< e.g. "calibration", "evaluation" (non-empty)
  std::string name;         ///< e.g. "ferraris" or a filter name (non-empty)
  std::string json;         ///< valid JSON text
  std::string created_utc;  ///< UTC, ISO 8601; filled in by addResult() when empty
};

/// What a note tells (stored with it; files written before note kinds read as kNote).
enum class NoteKind {
  kNote,     ///< free text of the operator (the default)
  kEvent,    ///< an event of the session (wrong pose, turn started, session resumed, ...)
  kHold,     ///< a hold was restarted or broken (the sensor moved during a static step)
  kGap,      ///< samples are missing (a gap of the device's data)
  kWarning,  ///< a warning of the session (rate, drops, ...)
  kMarker,   ///< a marker set while recording
};

/// "note", "event", "hold", "gap", "warning" or "marker".
std::string_view toString(NoteKind kind);
/// Inverse of toString(NoteKind); nullopt for any other text.
std::optional<NoteKind> parseNoteKind(std::string_view text);

/// A note of the operator or of the session.
struct NoteRecord {
  std::string text;           ///< the note
  std::optional<double> t_s;  ///< recording time the note refers to, s, if any
  std::string created_utc;    ///< UTC, ISO 8601; filled in by addNote() when empty
  NoteKind kind = NoteKind::kNote;  ///< what it tells
};

/// Current time as UTC ISO 8601 with milliseconds, e.g. "2026-12-12T07:08:03.250Z".
std::string utcNowIso();

}  // namespace gimballab::core::session
