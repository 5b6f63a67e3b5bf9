#pragma once
/// \file session_writer.hpp
/// Writing a session file (`*.gimbal`): the crash-safe session store (docs/ARCHITECTURE.md,
/// "Session store"; the schema in docs/FORMATS.md, "Session file").
///
/// File: one SQLite database per session, PRAGMA application_id 0x474D424C ("GMBL"), schema
/// version in PRAGMA user_version (see session_db.hpp; openForResume() migrates older files
/// in order, SessionReader asks for that; newer versions are refused by both). Tables:
///   session       one row: sensor_id, operator, protocol, app_version, created_utc, rate_hz,
///                 acc_unit, gyr_unit, status ('open' | 'closed'), closed_utc
///   meta          free key/value pairs (SessionMeta::values, setValue())
///   sample_block  one row per commit: first_index (session sample index of its first
///                 sample), n, t_first_s, t_last_s and one little-endian BLOB per track
///                 (sample_block.hpp). Blocks are contiguous: first_index of a block is the
///                 sum of n of all earlier blocks.
///   step_log      append-only step log (StepRecord)
///   result        results as JSON text (ResultRecord)
///   note          notes of the operator and the session, each with its kind (NoteRecord)
///
/// Commit policy: samples are buffered in memory and committed in one transaction per block.
/// A block never spans SessionWriterParams::max_block_s of sample time (0.2 s by default,
/// compared with 1 ns of slack for rounding, so at 1 kHz every block has 200 samples) nor
/// more than max_block_samples samples: the sample that would exceed it commits the block
/// before it and starts the next one. flush(), logStep(), addResult(), addNote(), setValue()
/// and close() commit whatever is buffered first, in the same transaction as their own record,
/// so a stored step, result or note never refers to samples that are not in the file. Sample
/// time drives the policy, not the wall clock: a source that pauses should call flush().
///
/// Durability (WAL journal, one file plus "-wal" and "-shm" companions while a writer is open;
/// close() checkpoints and returns the file to a single self-contained database):
/// - Process crash (exception, abort, SIGKILL, the app is killed): every committed
///   transaction survives, with either durability setting, because a commit has been
///   written to the -wal file (the kernel holds it) before commit returns. The loss is the
///   samples still buffered: less than max_block_s of sample time (plus blocks whose commit
///   failed, which the append or flush that failed has reported).
/// - Power loss or operating-system crash, Durability::kFull (default): the -wal file is
///   fsync()ed at every commit, so every committed transaction survives; the loss is the
///   buffered samples (< max_block_s) and at most the one transaction being committed.
/// - Power loss or OS crash, Durability::kNormal: the -wal is synced only at checkpoints, so
///   the transactions committed since the last checkpoint (at most about 4 MB of log, seconds
///   to minutes of data) may be rolled back. The file is never corrupted.
/// In every case the file opens afterwards and shows SessionStatus::kOpen, so the app can
/// offer recovery (session_scan.hpp) and resume with openForResume().
/// Keep the -wal file next to the session file of an interrupted session: it holds the last
/// commits until a writer or a checkpoint folds them into the main file.
///
/// Concurrency: one writer per file. Readers (SessionReader, also in other processes) may
/// open the file while it is written and see all committed blocks. A second writer on the
/// same file is detected at its next commit (the stored sample count no longer matches) and
/// gets an error instead of interleaving samples. Busy locks are waited for up to
/// busy_timeout_ms. A writer object is used from one thread at a time.
/// No function throws (short of std::bad_alloc); failures return an Error naming the file and
/// the operation.
#include "core/recording.hpp"
#include "core/result.hpp"
#include "core/session/session_types.hpp"

#include <cstddef>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace gimballab::core::session {

/// How hard a commit pushes data to the disk (see the file comment for what each survives).
enum class Durability {
  kNormal,  ///< PRAGMA synchronous=NORMAL: survives process crashes; power loss may roll back
            ///< the commits since the last checkpoint (never corrupts)
  kFull,    ///< PRAGMA synchronous=FULL: every commit is fsync()ed; survives power loss
};

/// Settings of a SessionWriter.
struct SessionWriterParams {
  /// Longest sample-time span of one committed block, s. Default: 0.2 (at most 0.2 s of
  /// samples are at risk in memory). Must be > 0.
  double max_block_s = 0.2;
  /// Most samples in one committed block. Default: 4096 (bounds memory and the size of one
  /// row for very high rates). Must be >= 1.
  std::size_t max_block_samples = 4096;
  /// Disk synchronisation of commits. Default: Durability::kFull (one fsync per block, about
  /// five per second at the default block length; measured on the development VM: ~6 ms per
  /// commit, i.e. ~33 000 samples/s sustained, versus ~280 000 samples/s with kNormal; see
  /// tests/bench/bench_session.cpp). Live recording keeps kFull; a bulk import of an existing
  /// file, which can be repeated after a power loss, may use kNormal.
  Durability durability = Durability::kFull;
  /// How long to wait for a lock held by another connection, ms. Default: 5000. Must be >= 0.
  int busy_timeout_ms = 5000;

  /// Problems with the parameters, empty if valid.
  std::vector<std::string> validate() const;
};

/// Appends to one session file. Move-only; see the file comment for policy and guarantees.
class SessionWriter {
 public:
  /// Creates a new session file at `path` (refused if the file exists) with status "open".
  /// `meta.created_utc` is set to now when empty.
  static Result<SessionWriter> create(const std::string& path, SessionMeta meta,
                                      const SessionWriterParams& params = {});
  /// Opens an existing session (typically an interrupted one, status "open") to append more:
  /// migrates an older schema, sets the status to "open" and continues after the last
  /// committed sample. Samples that were buffered but not committed before a crash are lost;
  /// the next sample gets index committedSamples(), and its time must not be before
  /// lastTime_s() (a restarted source offsets its clock).
  static Result<SessionWriter> openForResume(const std::string& path,
                                             const SessionWriterParams& params = {});

  SessionWriter(SessionWriter&&) noexcept;
  SessionWriter& operator=(SessionWriter&&) noexcept;
  SessionWriter(const SessionWriter&) = delete;
  SessionWriter& operator=(const SessionWriter&) = delete;
  /// Commits buffered samples (errors cannot be reported here) and closes the connection
  /// WITHOUT marking the session closed: a writer that was not close()d stays recoverable.
  ~SessionWriter();

  /// Appends the samples of `chunk` (t_s, acc_m_s2, gyr_rad_s and, if present, counter,
  /// true_q_ES, mag_uT). The chunk is checked first and refused as a whole if it is
  /// inconsistent, its units differ from the session's, it has tracks a session cannot store
  /// (ref_q_ES, movement, extra channels), its optional tracks differ from those of the
  /// earlier samples, or a time is not finite or goes backwards. Commits blocks as they fill.
  /// If a commit fails, the samples stay buffered (nothing is dropped), the error is
  /// returned and the commit is retried by the next append or flush.
  Result<void> appendSamples(const Recording& chunk);
  /// Same for single samples; all samples must carry the same optional tracks.
  Result<void> appendSamples(std::span<const Sample> samples);
  /// Commits all buffered samples now.
  Result<void> flush();

  /// Appends a step-log entry (after committing buffered samples). `logged_utc` is set to now
  /// when empty. Refused if the record is invalid (StepRecord::check()).
  Result<void> logStep(StepRecord step);
  /// Stores a result; `json` must be valid JSON. `created_utc` is set to now when empty.
  Result<void> addResult(ResultRecord result);
  /// Stores a note of a kind, optionally tied to recording time t_s (s, finite).
  Result<void> addNote(const std::string& text, std::optional<double> t_s = std::nullopt,
                       NoteKind kind = NoteKind::kNote);
  /// Sets (inserts or replaces) a free key/value of the session metadata.
  Result<void> setValue(const std::string& key, const std::string& value);

  /// Commits everything, marks the session "closed", checkpoints the log into the main file
  /// and closes the connection. Afterwards every function returns an error.
  Result<void> close();

  /// The session file.
  const std::string& path() const;
  /// Metadata of the session (as stored).
  const SessionMeta& meta() const;
  /// Samples in the file (committed).
  std::size_t committedSamples() const;
  /// Samples appended in total: committed plus buffered. The next sample gets this index.
  std::size_t appendedSamples() const;
  /// Time of the last appended sample, s; nullopt when the session has no samples yet.
  std::optional<double> lastTime_s() const;
  /// Last step-log entry in the file (after openForResume: where to resume), if any.
  std::optional<StepRecord> lastStep() const;

 private:
  struct Impl;
  explicit SessionWriter(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> m_impl;
};

}  // namespace gimballab::core::session
