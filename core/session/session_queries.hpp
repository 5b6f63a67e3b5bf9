#pragma once
/// \file session_queries.hpp
/// Internal: reading the tables of a session file, shared by SessionWriter (resume) and
/// SessionReader. Every error names the file and the operation.
#include "core/recording.hpp"
#include "core/result.hpp"
#include "core/session/sample_block.hpp"
#include "core/session/session_types.hpp"

#include <sqlite3.h>

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

namespace gimballab::core::session::detail {

/// Session row and free key/values.
struct StoredSession {
  SessionMeta meta;
  SessionStatus status = SessionStatus::kOpen;
  std::string closed_utc;  ///< empty while open
};

/// Where the samples of a file end.
struct SampleExtent {
  std::size_t n = 0;                ///< committed samples
  std::size_t blocks = 0;           ///< committed blocks
  std::optional<double> t_first_s;  ///< time of the first sample
  std::optional<double> t_last_s;   ///< time of the last sample
  std::optional<TrackSet> tracks;   ///< optional tracks (from the first block)
};

Result<StoredSession> loadSession(sqlite3* db, const std::string& path);
Result<SampleExtent> loadSampleExtent(sqlite3* db, const std::string& path);
Result<std::vector<StepRecord>> loadSteps(sqlite3* db, const std::string& path);
Result<std::optional<StepRecord>> loadLastStep(sqlite3* db, const std::string& path);
Result<std::vector<ResultRecord>> loadResults(sqlite3* db, const std::string& path);
/// Notes of a file of schema `version` (before version 2 notes have no kind: kNote).
Result<std::vector<NoteRecord>> loadNotes(sqlite3* db, const std::string& path, int version);
/// All samples, checked block by block (contiguous indices, blob sizes, same tracks), read in
/// one read transaction so that a concurrent writer cannot tear the result.
Result<Recording> loadSamples(sqlite3* db, const std::string& path);

}  // namespace gimballab::core::session::detail
