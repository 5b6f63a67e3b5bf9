#pragma once
/// \file engine_step_log.hpp
/// Writes the events of a SessionEngine into a session file's append-only step log
/// (session_writer.hpp): status changes and closed spans become StepRecords, everything else
/// (wrong pose, restarted holds, gaps, ...) becomes a note tied to the sample time.
#include <optional>
#include <span>
#include <string>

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

/// "samples missing between t = 1.250 s and t = 3.250 s", or "no samples after t = 1.250 s
/// yet" for a gap whose end is not known.
std::string gapSpanText(const EngineGap& gap);

/// Writes `events` of `engine` in order: StepRecords through SessionWriter::logStep, other
/// events through addNote(message, t_s) as notes of kind 'event', a restarted hold 'hold', and
/// an event of a data gap 'gap' at the gap's start with its span (gapSpanText) after the
/// message. Stops at the first write error and returns it (the message names the step).
Result<void> logEngineEvents(session::SessionWriter& writer, const SessionEngine& engine,
                             std::span<const EngineEvent> events);

}  // namespace gimballab::core::protocols
