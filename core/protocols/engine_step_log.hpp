#pragma once
/// \file engine_step_log.hpp
/// Writes the events of a SessionEngine into a session file's append-only step log
/// (session_writer.hpp): status changes and closed spans become StepRecords, everything else
/// (wrong pose, restarted holds, gaps, ...) becomes a note tied to the sample time.
#include <optional>
#include <span>

#include "core/protocols/session_engine.hpp"
#include "core/result.hpp"
#include "core/session/session_types.hpp"
#include "core/session/session_writer.hpp"

namespace gimballab::core::protocols {

/// The step-log status of an engine status: pending -> pending, active and settling ->
/// active, done -> done, skipped -> skipped, redo -> redo.
session::StepStatus toSessionStatus(EngineStepStatus s);

/// The StepRecord for a StepStatus or SpanFinal event, nullopt for other kinds. `marker` (the
/// engine's marker of that step and repetition, may be null) supplies the sample span for done
/// entries; the event message becomes the note.
std::optional<session::StepRecord> toStepRecord(const EngineEvent& e, const StepMarker* marker);

/// Writes `events` of `engine` in order: StepRecords through SessionWriter::logStep, other
/// events through addNote(message, t_s). Stops at the first write error and returns it (the
/// message names the step).
Result<void> logEngineEvents(session::SessionWriter& writer, const SessionEngine& engine,
                             std::span<const EngineEvent> events);

}  // namespace gimballab::core::protocols
