#pragma once
/// \file session_scan.hpp
/// Finding sessions that were not closed (crash, power loss, killed app), so that the app can
/// offer to recover them at start-up and knows where to resume.
#include "core/result.hpp"
#include "core/session/session_types.hpp"

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

namespace gimballab::core::session {

/// What a session file holds, enough to offer recovery.
struct SessionSummary {
  std::string path;                             ///< the session file
  SessionMeta meta;                             ///< its metadata
  SessionStatus status = SessionStatus::kOpen;  ///< kOpen = not closed
  std::size_t n_samples = 0;                    ///< committed samples (the resume index)
  std::optional<double> last_t_s;               ///< time of the last committed sample, s
  std::optional<StepRecord> last_step;          ///< last step-log entry: where to resume
};

/// Result of scanning a directory.
struct SessionScan {
  /// Sessions with status "open", newest first (by created_utc, then path).
  std::vector<SessionSummary> incomplete;
  /// Files named *.gimbal that could not be read, one message each (file and reason).
  std::vector<std::string> warnings;
};

/// Reads the summary of one session file.
Result<SessionSummary> summarizeSession(const std::string& path);

/// Scans `dir` (not recursively) for `*.gimbal` files that are not closed. Fails only when
/// `dir` cannot be listed. Note: a session that another running GimbalLab is writing also
/// shows as open; call this at start-up, before opening sessions.
Result<SessionScan> findIncompleteSessions(const std::string& dir);

/// The newest incomplete session in `dir`, if any (see findIncompleteSessions()).
Result<std::optional<SessionSummary>> findLastIncompleteSession(const std::string& dir);

}  // namespace gimballab::core::session
