#include "core/session/session_writer.hpp"

#include "core/session/sample_block.hpp"
#include "core/session/session_db.hpp"
#include "core/session/session_queries.hpp"

#include <nlohmann/json.hpp>

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <functional>

namespace gimballab::core::session {

using detail::DbPtr;
using detail::SampleBlock;
using detail::Statement;
using detail::TrackSet;

std::vector<std::string> SessionWriterParams::validate() const {
  std::vector<std::string> problems;
  if (!(max_block_s > 0.0) || !std::isfinite(max_block_s))
    problems.push_back("max_block_s must be a positive number of seconds, got " +
                       std::to_string(max_block_s));
  if (max_block_samples < 1) problems.push_back("max_block_samples must be at least 1");
  if (busy_timeout_ms < 0)
    problems.push_back("busy_timeout_ms must not be negative, got " +
                       std::to_string(busy_timeout_ms));
  return problems;
}

namespace {

constexpr double kBlockSlack_s = 1e-9;

std::string joined(const std::vector<std::string>& items) {
  std::string s;
  for (const auto& i : items) s += (s.empty() ? "" : "; ") + i;
  return s;
}

/// Metadata a session file cannot hold: Usage errors (the caller's mistake) naming the field.
Result<void> checkMeta(const std::string& path, const SessionMeta& meta) {
  if (!std::isfinite(meta.rate_hz) || meta.rate_hz < 0.0)
    return fail(ErrorKind::Usage, "rate_hz must be finite and >= 0, got " + std::to_string(meta.rate_hz),
                {path, std::nullopt, "rate_hz"});
  if (meta.units.acc.empty() || meta.units.gyr.empty())
    return fail(ErrorKind::Usage, "units must not be empty", {path, std::nullopt, "units"});
  for (const auto& [key, value] : meta.values)
    if (key.empty()) return fail(ErrorKind::Usage, "a metadata key is empty", {path, std::nullopt, "values"});
  return {};
}

/// The optional tracks a single sample carries.
TrackSet tracksOf(const Sample& s) {
  return TrackSet{s.counter.has_value(), s.true_q_ES.has_value(), s.mag_uT.has_value()};
}

std::string describe(const TrackSet& t) {
  std::string s;
  if (t.counter) s += "counter ";
  if (t.true_q) s += "true_q_ES ";
  if (t.mag) s += "mag_uT ";
  if (s.empty()) return "no optional tracks";
  s.pop_back();
  return s;
}

}  // namespace

struct SessionWriter::Impl {
  std::string path;
  SessionWriterParams params;
  SessionMeta meta;
  DbPtr db;  // declared before the statements: destroyed after them
  Statement begin, commit, rollback, stored_count, insert_block, insert_step, insert_result,
      insert_note, set_value, set_status;

  std::size_t committed = 0;
  std::optional<double> last_t;
  std::optional<TrackSet> tracks;
  std::optional<StepRecord> last_step;
  std::vector<SampleBlock> pending;  // complete blocks waiting for their commit
  SampleBlock current;               // the block being filled
  std::size_t buffered = 0;          // samples in pending + current
  bool closed = false;

  std::string where(std::string_view op) const { return path + ": " + std::string(op); }

  Result<void> prepareAll() {
    struct Item {
      Statement* st;
      const char* op;
      const char* sql;
    };
    const Item items[] = {
        {&begin, "begin transaction", "BEGIN IMMEDIATE"},
        {&commit, "commit transaction", "COMMIT"},
        {&rollback, "roll back transaction", "ROLLBACK"},
        {&stored_count, "check the stored sample count",
         "SELECT first_index + n FROM sample_block ORDER BY first_index DESC LIMIT 1"},
        {&insert_block, "append samples",
         "INSERT INTO sample_block (first_index, n, t_first_s, t_last_s, t_s, acc, gyr, counter, "
         "true_q, mag) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10)"},
        {&insert_step, "log step",
         "INSERT INTO step_log (step_index, step_id, repetition, start_sample, end_sample, "
         "start_t_s, end_t_s, status, note, logged_utc) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, "
         "?9, ?10)"},
        {&insert_result, "add result",
         "INSERT INTO result (kind, name, json, created_utc) VALUES (?1, ?2, ?3, ?4)"},
        {&insert_note, "add note", "INSERT INTO note (text, t_s, created_utc, kind) VALUES (?1, ?2, ?3, ?4)"},
        {&set_value, "set metadata value",
         "INSERT INTO meta (key, value) VALUES (?1, ?2) "
         "ON CONFLICT (key) DO UPDATE SET value = excluded.value"},
        {&set_status, "set session status",
         "UPDATE session SET status = ?1, closed_utc = ?2 WHERE id = 1"},
    };
    for (const Item& item : items) {
      auto st = Statement::prepare(db.get(), path, item.op, item.sql);
      if (!st) return std::unexpected(st.error());
      *item.st = std::move(*st);
    }
    return {};
  }

  /// Moves the block being filled to the pending list.
  void sealCurrent() {
    if (current.empty()) return;
    pending.push_back(std::move(current));
    current = SampleBlock{};
  }

  /// Commits the pending blocks and, in the same transaction, `extra` (may be empty).
  Result<void> commitPending(std::string_view op, const std::function<Result<void>()>& extra) {
    if (closed || !db) return fail(where(op) + ": the session writer is closed");
    if (pending.empty() && !extra) return {};
    if (auto ok = begin.run(); !ok) return ok;
    auto result = [&]() -> Result<void> {
      if (!pending.empty()) {
        // A second writer on the same file would have moved the end of the samples.
        auto row = stored_count.step();
        if (!row) return std::unexpected(row.error());
        const std::size_t in_file = *row ? static_cast<std::size_t>(stored_count.int64(0)) : 0;
        stored_count.reset();
        if (in_file != committed)
          return fail(where(op) + ": the file holds " + std::to_string(in_file) +
                      " samples but this writer committed " + std::to_string(committed) +
                      " (is another writer appending to the same session?)");
        std::size_t index = committed;
        for (const SampleBlock& b : pending) {
          insert_block.bind(1, static_cast<std::int64_t>(index));
          insert_block.bind(2, static_cast<std::int64_t>(b.size()));
          insert_block.bind(3, b.tFirst_s());
          insert_block.bind(4, b.tLast_s());
          insert_block.bindBlob(5, b.t());
          insert_block.bindBlob(6, b.acc());
          insert_block.bindBlob(7, b.gyr());
          if (tracks && tracks->counter)
            insert_block.bindBlob(8, b.counter());
          else
            insert_block.bindNull(8);
          if (tracks && tracks->true_q)
            insert_block.bindBlob(9, b.trueQ());
          else
            insert_block.bindNull(9);
          if (tracks && tracks->mag)
            insert_block.bindBlob(10, b.mag());
          else
            insert_block.bindNull(10);
          if (auto ok = insert_block.run(); !ok) return ok;
          index += b.size();
        }
      }
      if (extra)
        if (auto ok = extra(); !ok) return ok;
      return commit.run();
    }();
    if (!result) {
      (void)rollback.run();
      return result;
    }
    for (const SampleBlock& b : pending) {
      committed += b.size();
      buffered -= b.size();
    }
    pending.clear();
    return {};
  }

  /// Adds one validated sample; commits when the block is full. Returns the commit error, if
  /// any (the sample is buffered in any case).
  Result<void> add(double t, const Eigen::Vector3d& acc, const Eigen::Vector3d& gyr,
                   std::uint32_t counter, const Eigen::Quaterniond* q, const Eigen::Vector3d* mag) {
    Result<void> status;
    // 1 ns of slack so that nominal sample times (i / rate) split into equal blocks despite
    // rounding: at 1 kHz, 0.6 - 0.4 is 0.19999999999999996.
    if (!current.empty() && (t - current.tFirst_s() + kBlockSlack_s >= params.max_block_s ||
                             current.size() >= params.max_block_samples)) {
      sealCurrent();
      status = commitPending("append samples", {});
    }
    current.append(t, acc, gyr, *tracks, counter, q, mag);
    ++buffered;
    last_t = t;
    return status;
  }

  /// Checks the track set and the time of sample `i` of a chunk (the message is built only
  /// on failure: this runs for every sample).
  Result<void> checkSample(std::size_t i, double t, std::optional<double>& prev_t,
                           const TrackSet& chunk_tracks) const {
    auto who = [&] {
      return where("append samples") + ": chunk sample " + std::to_string(i) + " (session sample " +
             std::to_string(committed + buffered + i) + ")";
    };
    if (tracks && !(*tracks == chunk_tracks))
      return fail(who() + " has " + describe(chunk_tracks) + " but the session stores " +
                  describe(*tracks));
    if (!std::isfinite(t)) return fail(who() + ": time is not finite");
    if (prev_t && t < *prev_t)
      return fail(who() + ": time " + std::to_string(t) + " s is before the previous sample's " +
                  std::to_string(*prev_t) + " s");
    prev_t = t;
    return {};
  }
};

SessionWriter::SessionWriter(std::unique_ptr<Impl> impl) : m_impl(std::move(impl)) {}
SessionWriter::SessionWriter(SessionWriter&&) noexcept = default;
SessionWriter& SessionWriter::operator=(SessionWriter&& other) noexcept {
  if (this != &other) {
    SessionWriter old(std::move(*this));  // the old session is flushed and closed by ~SessionWriter
    m_impl = std::move(other.m_impl);
  }
  return *this;
}

SessionWriter::~SessionWriter() {
  if (!m_impl || m_impl->closed || !m_impl->db) return;
  m_impl->sealCurrent();
  (void)m_impl->commitPending("close writer", {});
}

namespace {

Result<void> configureConnection(sqlite3* db, const std::string& path,
                                 const SessionWriterParams& params) {
  auto mode = Statement::prepare(db, path, "enable write-ahead logging", "PRAGMA journal_mode=WAL");
  if (!mode) return std::unexpected(mode.error());
  auto row = mode->step();
  if (!row) return std::unexpected(row.error());
  if (!*row || mode->text(0) != "wal")
    return fail(path +
                ": enable write-ahead logging: the file system does not support it "
                "(journal mode is '" +
                (*row ? mode->text(0) : std::string()) + "')");
  const char* sync = params.durability == Durability::kFull ? "PRAGMA synchronous=FULL"
                                                            : "PRAGMA synchronous=NORMAL";
  return detail::exec(db, path, "set durability", sync);
}

}  // namespace

namespace {

/// Makes the directory entry of a newly created file durable (SQLite syncs the directory only
/// for files it creates itself, such as the -wal file). File systems that cannot sync a
/// directory (EINVAL) are accepted.
Result<void> syncParentDirectory(const std::string& path) {
  std::filesystem::path dir = std::filesystem::path(path).parent_path();
  if (dir.empty()) dir = ".";
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0)
    return fail(path +
                ": create session: cannot open the directory to sync it: " + std::strerror(errno));
  const int rc = ::fsync(fd);
  const int err = errno;
  ::close(fd);
  if (rc != 0 && err != EINVAL)
    return fail(path + ": create session: cannot sync the directory: " + std::strerror(err));
  return {};
}

}  // namespace

Result<SessionWriter> SessionWriter::create(const std::string& path, SessionMeta meta,
                                            const SessionWriterParams& params) {
  const std::string op = path + ": create session";
  if (auto problems = params.validate(); !problems.empty())
    return fail(op + ": invalid writer parameters: " + joined(problems));
  if (auto ok = checkMeta(path, meta); !ok)
    return fail(ok.error().kind, op + ": " + ok.error().message, ok.error().where);
  if (meta.created_utc.empty()) meta.created_utc = utcNowIso();

  // Exclusive creation: never overwrite an existing session.
  std::FILE* f = std::fopen(path.c_str(), "wx");
  if (!f) {
    const int err = errno;
    std::error_code ec;
    if (std::filesystem::exists(path, ec))
      return fail(op + ": the file already exists (resume it with openForResume)");
    std::filesystem::path dir = std::filesystem::path(path).parent_path();
    if (dir.empty()) dir = ".";
    return fail(ErrorKind::Io,
                op + ": cannot create the session file in the folder " + dir.string() + ": " +
                    std::strerror(err) +
                    (err == EACCES || err == EROFS || err == EPERM
                         ? " (the session folder must be writable)"
                         : ""),
                {path});
  }
  std::fclose(f);

  auto impl = std::make_unique<Impl>();
  impl->path = path;
  impl->params = params;
  impl->meta = meta;
  auto result = [&]() -> Result<void> {
    sqlite3* raw = nullptr;
    const int rc = sqlite3_open_v2(path.c_str(), &raw, SQLITE_OPEN_READWRITE, nullptr);
    impl->db.reset(raw);
    if (rc != SQLITE_OK) return std::unexpected(detail::dbFailure(raw, path, "create session"));
    sqlite3_extended_result_codes(raw, 1);
    sqlite3_busy_timeout(raw, params.busy_timeout_ms);
    if (auto ok = configureConnection(raw, path, params); !ok) return ok;
    if (auto ok = detail::exec(raw, path, "create session", "BEGIN IMMEDIATE"); !ok) return ok;
    auto body = [&]() -> Result<void> {
      const std::string app_id =
          "PRAGMA application_id = " + std::to_string(detail::kApplicationId);
      if (auto ok = detail::exec(raw, path, "create session", app_id.c_str()); !ok) return ok;
      if (auto ok = detail::applyMigrations(raw, path, 0, detail::migrations()); !ok) return ok;
      auto ins = Statement::prepare(raw, path, "create session",
                                    "INSERT INTO session (id, sensor_id, operator, protocol, "
                                    "app_version, created_utc, rate_hz, acc_unit, gyr_unit, "
                                    "status) VALUES (1, ?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, 'open')");
      if (!ins) return std::unexpected(ins.error());
      ins->bind(1, meta.sensor_id);
      ins->bind(2, meta.operator_name);
      ins->bind(3, meta.protocol);
      ins->bind(4, meta.app_version);
      ins->bind(5, meta.created_utc);
      ins->bind(6, meta.rate_hz);
      ins->bind(7, meta.units.acc);
      ins->bind(8, meta.units.gyr);
      if (auto ok = ins->run(); !ok) return ok;
      auto kv = Statement::prepare(raw, path, "create session",
                                   "INSERT INTO meta (key, value) VALUES (?1, ?2)");
      if (!kv) return std::unexpected(kv.error());
      for (const auto& [key, value] : meta.values) {
        kv->bind(1, key);
        kv->bind(2, value);
        if (auto ok = kv->run(); !ok) return ok;
      }
      return detail::exec(raw, path, "create session", "COMMIT");
    }();
    if (!body) {
      (void)detail::exec(raw, path, "create session", "ROLLBACK");
      return body;
    }
    if (auto ok = syncParentDirectory(path); !ok) return ok;
    return impl->prepareAll();
  }();
  if (!result) {
    impl.reset();
    std::error_code ec;
    for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(path + suffix, ec);
    return std::unexpected(result.error());
  }
  return SessionWriter(std::move(impl));
}

Result<SessionWriter> SessionWriter::openForResume(const std::string& path,
                                                   const SessionWriterParams& params) {
  const std::string op = "resume session";
  if (auto problems = params.validate(); !problems.empty())
    return fail(path + ": " + op + ": invalid writer parameters: " + joined(problems));
  auto opened = detail::openSessionDb(path, false, params.busy_timeout_ms, op);
  if (!opened) return std::unexpected(opened.error());

  auto impl = std::make_unique<Impl>();
  impl->path = path;
  impl->params = params;
  impl->db = std::move(opened->db);
  sqlite3* db = impl->db.get();
  if (auto ok = configureConnection(db, path, params); !ok) return std::unexpected(ok.error());
  if (opened->schema_version < detail::kSchemaVersion) {
    if (auto ok = detail::exec(db, path, op, "BEGIN IMMEDIATE"); !ok)
      return std::unexpected(ok.error());
    if (auto ok = detail::applyMigrations(db, path, opened->schema_version, detail::migrations());
        !ok) {
      (void)detail::exec(db, path, op, "ROLLBACK");
      return std::unexpected(ok.error());
    }
    if (auto ok = detail::exec(db, path, op, "COMMIT"); !ok) return std::unexpected(ok.error());
  }
  auto stored = detail::loadSession(db, path);
  if (!stored) return std::unexpected(stored.error());
  impl->meta = std::move(stored->meta);
  auto extent = detail::loadSampleExtent(db, path);
  if (!extent) return std::unexpected(extent.error());
  impl->committed = extent->n;
  impl->last_t = extent->t_last_s;
  impl->tracks = extent->tracks;
  auto last_step = detail::loadLastStep(db, path);
  if (!last_step) return std::unexpected(last_step.error());
  impl->last_step = std::move(*last_step);
  if (auto ok = impl->prepareAll(); !ok) return std::unexpected(ok.error());

  Impl& w = *impl;
  auto reopened = w.commitPending(op, [&w]() -> Result<void> {
    w.set_status.bind(1, std::string_view("open"));
    w.set_status.bindNull(2);
    return w.set_status.run();
  });
  if (!reopened) return std::unexpected(reopened.error());
  return SessionWriter(std::move(impl));
}

Result<void> SessionWriter::appendSamples(const Recording& chunk) {
  if (!m_impl) return fail("session writer: used after it was moved from");
  Impl& w = *m_impl;
  const std::string op = "append samples";
  if (w.closed) return fail(w.where(op) + ": the session writer is closed");
  if (const std::string bad = chunk.checkConsistent(); !bad.empty())
    return fail(w.where(op) + ": inconsistent chunk: " + bad);
  if (chunk.n() == 0) return {};
  if (chunk.units.acc != w.meta.units.acc || chunk.units.gyr != w.meta.units.gyr)
    return fail(w.where(op) + ": chunk units (" + chunk.units.acc + ", " + chunk.units.gyr +
                ") differ from the session units (" + w.meta.units.acc + ", " + w.meta.units.gyr +
                ")");
  if (!chunk.ref_q_ES.empty()) return fail(w.where(op) + ": a session does not store ref_q_ES");
  if (!chunk.movement.empty()) return fail(w.where(op) + ": a session does not store movement");
  if (!chunk.extra.empty())
    return fail(w.where(op) + ": a session does not store extra channels (chunk has '" +
                chunk.extra.begin()->first + "')");
  const TrackSet chunk_tracks{!chunk.counter.empty(), !chunk.true_q_ES.empty(),
                              !chunk.mag_uT.empty()};
  std::optional<double> prev_t = w.last_t;
  for (std::size_t i = 0; i < chunk.n(); ++i)
    if (auto ok = w.checkSample(i, chunk.t_s[i], prev_t, chunk_tracks); !ok) return ok;

  if (!w.tracks) w.tracks = chunk_tracks;
  Result<void> status;
  for (std::size_t i = 0; i < chunk.n(); ++i) {
    auto ok = w.add(chunk.t_s[i], chunk.acc_m_s2[i], chunk.gyr_rad_s[i],
                    chunk_tracks.counter ? chunk.counter[i] : 0u,
                    chunk_tracks.true_q ? &chunk.true_q_ES[i] : nullptr,
                    chunk_tracks.mag ? &chunk.mag_uT[i] : nullptr);
    if (!ok && status) status = ok;
  }
  return status;
}

Result<void> SessionWriter::appendSamples(std::span<const Sample> samples) {
  if (!m_impl) return fail("session writer: used after it was moved from");
  Impl& w = *m_impl;
  const std::string op = "append samples";
  if (w.closed) return fail(w.where(op) + ": the session writer is closed");
  if (samples.empty()) return {};
  const TrackSet chunk_tracks = tracksOf(samples.front());
  std::optional<double> prev_t = w.last_t;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    if (!(tracksOf(samples[i]) == chunk_tracks))
      return fail(w.where(op) + ": sample " + std::to_string(i) + " has " +
                  describe(tracksOf(samples[i])) + " but sample 0 of the chunk has " +
                  describe(chunk_tracks));
    if (auto ok = w.checkSample(i, samples[i].t_s, prev_t, chunk_tracks); !ok) return ok;
  }
  if (!w.tracks) w.tracks = chunk_tracks;
  Result<void> status;
  for (const Sample& s : samples) {
    auto ok = w.add(s.t_s, s.acc_m_s2, s.gyr_rad_s, s.counter.value_or(0u),
                    s.true_q_ES ? &*s.true_q_ES : nullptr, s.mag_uT ? &*s.mag_uT : nullptr);
    if (!ok && status) status = ok;
  }
  return status;
}

Result<void> SessionWriter::flush() {
  if (!m_impl) return fail("session writer: used after it was moved from");
  m_impl->sealCurrent();
  return m_impl->commitPending("flush", {});
}

Result<void> SessionWriter::logStep(StepRecord step) {
  if (!m_impl) return fail("session writer: used after it was moved from");
  Impl& w = *m_impl;
  const std::string op = "log step";
  if (const std::string bad = step.check(); !bad.empty()) return fail(w.where(op) + ": " + bad);
  if (step.logged_utc.empty()) step.logged_utc = utcNowIso();
  w.sealCurrent();
  auto ok = w.commitPending(op, [&]() -> Result<void> {
    Statement& st = w.insert_step;
    st.bind(1, static_cast<std::int64_t>(step.step_index));
    st.bind(2, step.step_id);
    st.bind(3, static_cast<std::int64_t>(step.repetition));
    if (step.start_sample)
      st.bind(4, static_cast<std::int64_t>(*step.start_sample));
    else
      st.bindNull(4);
    if (step.end_sample)
      st.bind(5, static_cast<std::int64_t>(*step.end_sample));
    else
      st.bindNull(5);
    if (step.start_t_s)
      st.bind(6, *step.start_t_s);
    else
      st.bindNull(6);
    if (step.end_t_s)
      st.bind(7, *step.end_t_s);
    else
      st.bindNull(7);
    st.bind(8, toString(step.status));
    st.bind(9, step.note);
    st.bind(10, step.logged_utc);
    return st.run();
  });
  if (!ok) return ok;
  w.last_step = std::move(step);
  return {};
}

Result<void> SessionWriter::addResult(ResultRecord result) {
  if (!m_impl) return fail("session writer: used after it was moved from");
  Impl& w = *m_impl;
  const std::string op = "add result";
  if (result.kind.empty()) return fail(w.where(op) + ": the result kind is empty");
  if (result.name.empty())
    return fail(w.where(op) + ": result of kind '" + result.kind + "' has an empty name");
  if (!nlohmann::json::accept(result.json))
    return fail(w.where(op) + ": result '" + result.kind + "/" + result.name +
                "' is not valid JSON");
  if (result.created_utc.empty()) result.created_utc = utcNowIso();
  w.sealCurrent();
  return w.commitPending(op, [&]() -> Result<void> {
    w.insert_result.bind(1, result.kind);
    w.insert_result.bind(2, result.name);
    w.insert_result.bind(3, result.json);
    w.insert_result.bind(4, result.created_utc);
    return w.insert_result.run();
  });
}

Result<void> SessionWriter::addNote(const std::string& text, std::optional<double> t_s,
                                    NoteKind kind) {
  if (!m_impl) return fail("session writer: used after it was moved from");
  Impl& w = *m_impl;
  const std::string op = "add note";
  if (t_s && !std::isfinite(*t_s)) return fail(w.where(op) + ": the note time is not finite");
  const std::string created = utcNowIso();
  w.sealCurrent();
  return w.commitPending(op, [&]() -> Result<void> {
    w.insert_note.bind(1, text);
    if (t_s)
      w.insert_note.bind(2, *t_s);
    else
      w.insert_note.bindNull(2);
    w.insert_note.bind(3, created);
    w.insert_note.bind(4, toString(kind));
    return w.insert_note.run();
  });
}

Result<void> SessionWriter::setValue(const std::string& key, const std::string& value) {
  if (!m_impl) return fail("session writer: used after it was moved from");
  Impl& w = *m_impl;
  const std::string op = "set metadata value";
  if (key.empty()) return fail(w.where(op) + ": the key is empty");
  w.sealCurrent();
  auto ok = w.commitPending(op, [&]() -> Result<void> {
    w.set_value.bind(1, key);
    w.set_value.bind(2, value);
    return w.set_value.run();
  });
  if (!ok) return ok;
  w.meta.values[key] = value;
  return {};
}

Result<void> SessionWriter::close() {
  if (!m_impl) return fail("session writer: used after it was moved from");
  Impl& w = *m_impl;
  const std::string op = "close session";
  w.sealCurrent();
  const std::string closed_utc = utcNowIso();
  auto ok = w.commitPending(op, [&]() -> Result<void> {
    w.set_status.bind(1, std::string_view("closed"));
    w.set_status.bind(2, closed_utc);
    return w.set_status.run();
  });
  if (!ok) return ok;
  w.closed = true;
  // Fold the log into the main file so that a closed session is one self-contained file.
  // Both steps are best effort: a reader that still has the file open keeps the log alive,
  // which is harmless. Do not wait for such readers.
  sqlite3* db = w.db.get();
  sqlite3_busy_timeout(db, 0);
  sqlite3_exec(db, "PRAGMA wal_checkpoint(TRUNCATE)", nullptr, nullptr, nullptr);
  sqlite3_exec(db, "PRAGMA journal_mode=DELETE", nullptr, nullptr, nullptr);
  w.begin = Statement{};
  w.commit = Statement{};
  w.rollback = Statement{};
  w.stored_count = Statement{};
  w.insert_block = Statement{};
  w.insert_step = Statement{};
  w.insert_result = Statement{};
  w.insert_note = Statement{};
  w.set_value = Statement{};
  w.set_status = Statement{};
  if (sqlite3_close_v2(w.db.release()) != SQLITE_OK)
    return fail(w.where(op) + ": the database did not close cleanly");
  return {};
}

const std::string& SessionWriter::path() const { return m_impl->path; }
const SessionMeta& SessionWriter::meta() const { return m_impl->meta; }
std::size_t SessionWriter::committedSamples() const { return m_impl->committed; }
std::size_t SessionWriter::appendedSamples() const { return m_impl->committed + m_impl->buffered; }
std::optional<double> SessionWriter::lastTime_s() const { return m_impl->last_t; }
std::optional<StepRecord> SessionWriter::lastStep() const { return m_impl->last_step; }

}  // namespace gimballab::core::session
