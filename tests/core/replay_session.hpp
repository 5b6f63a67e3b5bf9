#pragma once
// The replay tests' session fixture, shared by the replay model's tests (tests/core/evaluation)
// and the replay workspace's (tests/ui): a small session file of the defined-steps protocol on
// the ideal simulated gimbal, and the session opened again the way the replay opens it (the
// recording through the loader, the timeline through its step log and notes).
#include <cstddef>
#include <memory>
#include <string>
#include <tuple>
#include <utility>

#include "core/evaluation/replay_model.hpp"
#include "core/io/recording_loader.hpp"
#include "core/protocols/protocol.hpp"
#include "core/protocols/protocol_simulator.hpp"
#include "core/result.hpp"
#include "core/session/session_reader.hpp"
#include "core/session/session_writer.hpp"
#include "test_paths.hpp"

namespace gimballab::test {

/// What writeReplaySession() puts in the file besides the samples.
struct ReplaySessionContent {
  static constexpr const char* kProtocol = "defined-steps-pitch";
  static constexpr const char* kRedoReason = "turned past the detent";  ///< redo of step 1
  static constexpr const char* kSkipReason = "clamp loose";             ///< the last step
  static constexpr const char* kHoldNote = "hold restarted: the frame swung";
  static constexpr const char* kPlainNote = "bubble level checked";
  static constexpr const char* kMarkerNote = "tapped the frame";
  static constexpr const char* kGapNote = "0.3 s of samples missing";
};

/// Writes a session of the defined-steps protocol simulated on the ideal gimbal to `path`:
/// every step done, one redo (with its reason) before the first turn, the last step skipped,
/// a hold, a plain, a marker and a gap note. Without `truth` the simulator's truth is left out
/// (as a recorded session has none).
inline core::Result<void> writeReplaySession(const std::string& path, bool truth = true) {
  using C = ReplaySessionContent;
  auto protocol = core::protocols::loadProtocolFile(
      resources(std::string("protocols/") + C::kProtocol + ".json"));
  if (!protocol) return std::unexpected(protocol.error());
  core::protocols::OperatorTiming timing;
  timing.jitter = false;
  auto sim =
      core::protocols::simulateProtocol(*protocol, core::gimbal::SimulationParams{}, timing);
  if (!truth) sim.recording.true_q_ES.clear();
  core::session::SessionMeta meta;
  meta.sensor_id = "sim0";
  meta.protocol = protocol->name;
  meta.rate_hz = sim.recording.rate_hz;
  // A test file that can be written again: no fsync per block (see SessionWriterParams).
  core::session::SessionWriterParams params;
  params.durability = core::session::Durability::kNormal;
  auto w = core::session::SessionWriter::create(path, meta, params);
  if (!w) return std::unexpected(w.error());
  if (auto r = w->appendSamples(sim.recording); !r) return r;
  using core::session::StepStatus;
  for (std::size_t k = 0; k < sim.spans.size(); ++k) {
    const auto& s = sim.spans[k];
    core::session::StepRecord rec;
    rec.step_index = static_cast<int>(s.step);
    rec.step_id = s.id;
    if (k == 1) {
      rec.status = StepStatus::kRedo;
      rec.start_t_s = s.t0_s;
      rec.note = C::kRedoReason;
      if (auto r = w->logStep(rec); !r) return r;
    }
    rec.status = k + 1 == sim.spans.size() ? StepStatus::kSkipped : StepStatus::kDone;
    rec.note = rec.status == StepStatus::kSkipped ? C::kSkipReason : "";
    if (rec.status == StepStatus::kDone) {
      rec.start_sample = s.start;
      rec.end_sample = s.end;
      rec.start_t_s = s.t0_s;
      rec.end_t_s = s.t1_s;
    }
    if (auto r = w->logStep(rec); !r) return r;
  }
  using core::session::NoteKind;
  for (auto [text, t, kind] :
       {std::tuple{C::kHoldNote, sim.spans[2].t0_s + 1.0, NoteKind::kHold},
        std::tuple{C::kPlainNote, sim.spans[0].t0_s + 0.5, NoteKind::kNote},
        std::tuple{C::kMarkerNote, sim.spans[3].t0_s + 0.2, NoteKind::kMarker},
        std::tuple{C::kGapNote, sim.spans[4].t0_s + 0.1, NoteKind::kGap}})
    if (auto r = w->addNote(text, t, kind); !r) return r;
  return w->close();
}

/// A session file opened as the replay opens it.
struct OpenedSession {
  std::shared_ptr<const core::Recording> recording;
  core::replay::SessionTimeline timeline;
};

/// Opens the session file at `path`: its recording (the loader, with the session reader
/// registered as the app registers it) and its timeline.
inline core::Result<OpenedSession> openReplaySession(const std::string& path) {
  core::io::setSessionRecordingLoader(core::session::loadSessionRecording);
  auto rec = core::io::loadRecording(path);
  if (!rec) return std::unexpected(rec.error());
  OpenedSession out;
  out.recording = std::make_shared<const core::Recording>(std::move(*rec));
  auto tl = core::replay::readSessionTimeline(path, *out.recording);
  if (!tl) return std::unexpected(tl.error());
  out.timeline = std::move(*tl);
  return out;
}

}  // namespace gimballab::test
