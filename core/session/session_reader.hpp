#pragma once
/// \file session_reader.hpp
/// Reading a session file (`*.gimbal`, layout in session_writer.hpp), also while a writer is
/// appending to it or after the writer crashed. The reader opens the file read-only and never
/// changes it.
#include "core/recording.hpp"
#include "core/result.hpp"
#include "core/session/session_types.hpp"

#include <cstddef>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace gimballab::core::session {

/// Read access to one session file. Move-only. Metadata, step log, results and notes are
/// read when the file is opened; samples are read on request.
class SessionReader {
 public:
  /// Opens `path`. Refuses, with a message naming the file: a missing or empty file, a file
  /// that is not SQLite, an SQLite file that is not a session, a truncated file, and a file
  /// whose schema version is newer than this build reads.
  static Result<SessionReader> open(const std::string& path);

  SessionReader(SessionReader&&) noexcept;
  SessionReader& operator=(SessionReader&&) noexcept;
  SessionReader(const SessionReader&) = delete;
  SessionReader& operator=(const SessionReader&) = delete;
  ~SessionReader();

  /// The session file.
  const std::string& path() const;
  /// Session metadata.
  const SessionMeta& meta() const;
  /// kOpen for a session being written or interrupted (recoverable), kClosed when finished.
  SessionStatus status() const;
  /// When the session was closed, UTC ISO 8601; empty while open.
  const std::string& closedUtc() const;
  /// Step log in log order.
  const std::vector<StepRecord>& steps() const;
  /// Last step-log entry (where an interrupted session stands), if any.
  std::optional<StepRecord> lastStep() const;
  /// Results in the order they were added.
  const std::vector<ResultRecord>& results() const;
  /// Notes in the order they were added.
  const std::vector<NoteRecord>& notes() const;

  /// Number of samples committed to the file now (queries the file again, so it grows while a
  /// writer appends).
  Result<std::size_t> sampleCount() const;
  /// All samples committed now, checked block by block, as a Recording with format
  /// "session", source_path, sensor_id, rate_hz, units and metadata (the SessionMeta fields,
  /// the free key/values and "status") filled in. An open (not closed) session gets a warning.
  Result<Recording> recording() const;

 private:
  struct Impl;
  explicit SessionReader(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> m_impl;
};

/// Loads the samples of the session file `path` (SessionReader::open + recording()); used by
/// the generic recording loader for session files.
Result<Recording> loadSessionRecording(const std::string& path);

}  // namespace gimballab::core::session
