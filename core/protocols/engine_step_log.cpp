#include "core/protocols/engine_step_log.hpp"

#include <cstdio>
#include <string>

namespace gimballab::core::protocols {

namespace {
std::string seconds3(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3f", v);
  return buf;
}
}  // namespace

std::string gapSpanText(const EngineGap& gap) {
  if (!gap.to_s) return "no samples after t = " + seconds3(gap.from_s) + " s yet";
  return "samples missing between t = " + seconds3(gap.from_s) + " s and t = " + seconds3(*gap.to_s) + " s";
}

session::StepStatus toSessionStatus(EngineStepStatus s) {
  switch (s) {
    case EngineStepStatus::Pending: return session::StepStatus::kPending;
    case EngineStepStatus::Active:
    case EngineStepStatus::Settling: return session::StepStatus::kActive;
    case EngineStepStatus::Done: return session::StepStatus::kDone;
    case EngineStepStatus::Skipped: return session::StepStatus::kSkipped;
    case EngineStepStatus::Redo: return session::StepStatus::kRedo;
  }
  return session::StepStatus::kPending;
}

std::optional<session::StepRecord> toStepRecord(const EngineEvent& e, const StepMarker* marker) {
  if (e.kind != EngineEventKind::StepStatus && e.kind != EngineEventKind::SpanFinal) return std::nullopt;
  session::StepRecord r;
  r.step_index = static_cast<int>(e.step);
  r.step_id = e.step_id;
  r.repetition = e.repetition;
  r.status = e.kind == EngineEventKind::SpanFinal ? session::StepStatus::kDone : toSessionStatus(e.status);
  r.note = e.message;
  if (marker && (r.status == session::StepStatus::kDone) && marker->start && marker->end) {
    r.start_sample = *marker->start;
    r.end_sample = *marker->end;
    r.start_t_s = marker->t0_s;
    r.end_t_s = marker->t1_s;
  } else if (r.status == session::StepStatus::kActive) {
    r.start_t_s = e.t_s;
  }
  return r;
}

Result<void> logEngineEvents(session::SessionWriter& writer, const SessionEngine& engine,
                             std::span<const EngineEvent> events) {
  for (const auto& e : events) {
    const StepMarker* m = engine.marker(e.step, e.repetition);
    if (auto rec = toStepRecord(e, m)) {
      if (auto ok = writer.logStep(*rec); !ok)
        return fail("step log, step '" + e.step_id + "': " + ok.error().message);
      continue;
    }
    std::string text = "[" + std::string(toString(e.kind)) + "] " + e.message;
    auto kind = e.kind == EngineEventKind::HoldRestarted ? session::NoteKind::kHold : session::NoteKind::kEvent;
    double t_s = e.t_s;
    if (e.gap) {
      kind = session::NoteKind::kGap;
      text += " (" + gapSpanText(*e.gap) + ")";
      t_s = e.gap->from_s;
    }
    if (auto ok = writer.addNote(text, t_s, kind); !ok)
      return fail("step log, step '" + e.step_id + "': " + ok.error().message);
  }
  return {};
}

}  // namespace gimballab::core::protocols
