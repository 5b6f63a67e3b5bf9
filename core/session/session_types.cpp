#include "core/session/session_types.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>

namespace gimballab::core::session {

std::string_view toString(SessionStatus status) {
  return status == SessionStatus::kClosed ? "closed" : "open";
}

std::string_view toString(StepStatus status) {
  switch (status) {
    case StepStatus::kPending:
      return "pending";
    case StepStatus::kActive:
      return "active";
    case StepStatus::kDone:
      return "done";
    case StepStatus::kSkipped:
      return "skipped";
    case StepStatus::kRedo:
      return "redo";
  }
  return "pending";
}

std::optional<StepStatus> parseStepStatus(std::string_view text) {
  for (StepStatus s : {StepStatus::kPending, StepStatus::kActive, StepStatus::kDone,
                       StepStatus::kSkipped, StepStatus::kRedo})
    if (toString(s) == text) return s;
  return std::nullopt;
}

std::string_view toString(NoteKind kind) {
  switch (kind) {
    case NoteKind::kNote:
      return "note";
    case NoteKind::kEvent:
      return "event";
    case NoteKind::kHold:
      return "hold";
    case NoteKind::kGap:
      return "gap";
    case NoteKind::kWarning:
      return "warning";
    case NoteKind::kMarker:
      return "marker";
  }
  return "note";
}

std::optional<NoteKind> parseNoteKind(std::string_view text) {
  for (NoteKind k : {NoteKind::kNote, NoteKind::kEvent, NoteKind::kHold, NoteKind::kGap,
                     NoteKind::kWarning, NoteKind::kMarker})
    if (toString(k) == text) return k;
  return std::nullopt;
}

std::string StepRecord::check() const {
  const std::string who = "step " + std::to_string(step_index) + " ('" + step_id + "')";
  if (step_index < 0) return who + ": step_index is negative";
  if (step_id.empty()) return who + ": step_id is empty";
  if (repetition < 0) return who + ": repetition " + std::to_string(repetition) + " is negative";
  if (start_sample && end_sample && *end_sample < *start_sample)
    return who + ": end_sample " + std::to_string(*end_sample) + " is before start_sample " +
           std::to_string(*start_sample);
  if (start_t_s && !std::isfinite(*start_t_s)) return who + ": start_t_s is not finite";
  if (end_t_s && !std::isfinite(*end_t_s)) return who + ": end_t_s is not finite";
  if (start_t_s && end_t_s && *end_t_s < *start_t_s) return who + ": end_t_s is before start_t_s";
  return {};
}

std::string utcNowIso() {
  using namespace std::chrono;
  const auto now = system_clock::now();
  const std::time_t secs = system_clock::to_time_t(now);
  const auto ms = duration_cast<milliseconds>(now.time_since_epoch()).count() % 1000;
  std::tm tm{};
  gmtime_r(&secs, &tm);
  char buf[96];
  std::snprintf(buf, sizeof buf, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", tm.tm_year + 1900,
                tm.tm_mon + 1, tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec,
                static_cast<int>(ms < 0 ? ms + 1000 : ms));
  return buf;
}

}  // namespace gimballab::core::session
