#include "core/session/session_queries.hpp"

#include "core/session/session_db.hpp"

namespace gimballab::core::session::detail {

namespace {

std::optional<std::size_t> optIndex(const Statement& st, int col) {
  if (st.isNull(col)) return std::nullopt;
  return static_cast<std::size_t>(st.int64(col));
}
std::optional<double> optReal(const Statement& st, int col) {
  if (st.isNull(col)) return std::nullopt;
  return st.real(col);
}

constexpr const char* kStepColumns =
    "SELECT step_index, step_id, repetition, start_sample, end_sample, start_t_s, end_t_s, "
    "status, note, logged_utc FROM step_log ";

Result<StepRecord> stepFromRow(const Statement& st, const std::string& path) {
  StepRecord s;
  s.step_index = static_cast<int>(st.int64(0));
  s.step_id = st.text(1);
  s.repetition = static_cast<int>(st.int64(2));
  s.start_sample = optIndex(st, 3);
  s.end_sample = optIndex(st, 4);
  s.start_t_s = optReal(st, 5);
  s.end_t_s = optReal(st, 6);
  const std::string status = st.text(7);
  const auto parsed = parseStepStatus(status);
  if (!parsed)
    return fail(path + ": read step log: step " + std::to_string(s.step_index) +
                " has unknown status '" + status + "'");
  s.status = *parsed;
  s.note = st.text(8);
  s.logged_utc = st.text(9);
  return s;
}

/// Ends a read transaction when it goes out of scope.
struct ReadTransaction {
  sqlite3* db;
  ~ReadTransaction() { sqlite3_exec(db, "COMMIT", nullptr, nullptr, nullptr); }
};

}  // namespace

Result<StoredSession> loadSession(sqlite3* db, const std::string& path) {
  const std::string op = "read session metadata";
  auto st = Statement::prepare(db, path, op,
                               "SELECT sensor_id, operator, protocol, app_version, created_utc, "
                               "rate_hz, acc_unit, gyr_unit, status, closed_utc FROM session "
                               "WHERE id = 1");
  if (!st) return std::unexpected(st.error());
  auto row = st->step();
  if (!row) return std::unexpected(row.error());
  if (!*row) return fail(path + ": " + op + ": the session row is missing");
  StoredSession s;
  s.meta.sensor_id = st->text(0);
  s.meta.operator_name = st->text(1);
  s.meta.protocol = st->text(2);
  s.meta.app_version = st->text(3);
  s.meta.created_utc = st->text(4);
  s.meta.rate_hz = st->real(5);
  s.meta.units.acc = st->text(6);
  s.meta.units.gyr = st->text(7);
  s.status = st->text(8) == "closed" ? SessionStatus::kClosed : SessionStatus::kOpen;
  s.closed_utc = st->text(9);

  auto kv = Statement::prepare(db, path, op, "SELECT key, value FROM meta ORDER BY key");
  if (!kv) return std::unexpected(kv.error());
  for (;;) {
    auto r = kv->step();
    if (!r) return std::unexpected(r.error());
    if (!*r) break;
    s.meta.values[kv->text(0)] = kv->text(1);
  }
  return s;
}

Result<SampleExtent> loadSampleExtent(sqlite3* db, const std::string& path) {
  const std::string op = "read sample extent";
  SampleExtent e;
  auto last = Statement::prepare(
      db, path, op,
      "SELECT first_index + n, t_last_s FROM sample_block ORDER BY first_index DESC LIMIT 1");
  if (!last) return std::unexpected(last.error());
  auto row = last->step();
  if (!row) return std::unexpected(row.error());
  if (!*row) return e;
  e.n = static_cast<std::size_t>(last->int64(0));
  e.t_last_s = last->real(1);

  auto first = Statement::prepare(db, path, op,
                                  "SELECT t_first_s, counter IS NOT NULL, true_q IS NOT NULL, "
                                  "mag IS NOT NULL FROM sample_block ORDER BY first_index LIMIT 1");
  if (!first) return std::unexpected(first.error());
  row = first->step();
  if (!row) return std::unexpected(row.error());
  if (*row) {
    e.t_first_s = first->real(0);
    e.tracks = TrackSet{first->int64(1) != 0, first->int64(2) != 0, first->int64(3) != 0};
  }
  auto count = queryInt(db, path, op, "SELECT count(*) FROM sample_block");
  if (!count) return std::unexpected(count.error());
  e.blocks = static_cast<std::size_t>(*count);
  return e;
}

Result<std::vector<StepRecord>> loadSteps(sqlite3* db, const std::string& path) {
  auto st =
      Statement::prepare(db, path, "read step log", std::string(kStepColumns) + "ORDER BY id");
  if (!st) return std::unexpected(st.error());
  std::vector<StepRecord> out;
  for (;;) {
    auto r = st->step();
    if (!r) return std::unexpected(r.error());
    if (!*r) break;
    auto s = stepFromRow(*st, path);
    if (!s) return std::unexpected(s.error());
    out.push_back(std::move(*s));
  }
  return out;
}

Result<std::optional<StepRecord>> loadLastStep(sqlite3* db, const std::string& path) {
  auto st = Statement::prepare(db, path, "read step log",
                               std::string(kStepColumns) + "ORDER BY id DESC LIMIT 1");
  if (!st) return std::unexpected(st.error());
  auto r = st->step();
  if (!r) return std::unexpected(r.error());
  if (!*r) return std::optional<StepRecord>{};
  auto s = stepFromRow(*st, path);
  if (!s) return std::unexpected(s.error());
  return std::optional<StepRecord>{std::move(*s)};
}

Result<std::vector<ResultRecord>> loadResults(sqlite3* db, const std::string& path) {
  auto st = Statement::prepare(db, path, "read results",
                               "SELECT kind, name, json, created_utc FROM result ORDER BY id");
  if (!st) return std::unexpected(st.error());
  std::vector<ResultRecord> out;
  for (;;) {
    auto r = st->step();
    if (!r) return std::unexpected(r.error());
    if (!*r) break;
    out.push_back(ResultRecord{st->text(0), st->text(1), st->text(2), st->text(3)});
  }
  return out;
}

Result<std::vector<NoteRecord>> loadNotes(sqlite3* db, const std::string& path, int version) {
  const bool kinds = version >= 2;
  auto st = Statement::prepare(db, path, "read notes",
                               kinds ? "SELECT text, t_s, created_utc, kind FROM note ORDER BY id"
                                     : "SELECT text, t_s, created_utc FROM note ORDER BY id");
  if (!st) return std::unexpected(st.error());
  std::vector<NoteRecord> out;
  for (;;) {
    auto r = st->step();
    if (!r) return std::unexpected(r.error());
    if (!*r) break;
    NoteRecord n{st->text(0), optReal(*st, 1), st->text(2)};
    // A kind this build does not know (a newer writer's) reads as a generic note.
    if (kinds) n.kind = parseNoteKind(st->text(3)).value_or(NoteKind::kNote);
    out.push_back(std::move(n));
  }
  return out;
}

Result<Recording> loadSamples(sqlite3* db, const std::string& path) {
  const std::string op = "read samples";
  if (auto ok = exec(db, path, op, "BEGIN"); !ok) return std::unexpected(ok.error());
  ReadTransaction tx{db};

  auto extent = loadSampleExtent(db, path);
  if (!extent) return std::unexpected(extent.error());
  Recording rec;
  if (extent->n == 0) return rec;
  const TrackSet tracks = *extent->tracks;
  rec.t_s.reserve(extent->n);
  rec.acc_m_s2.reserve(extent->n);
  rec.gyr_rad_s.reserve(extent->n);
  if (tracks.counter) rec.counter.reserve(extent->n);
  if (tracks.true_q) rec.true_q_ES.reserve(extent->n);
  if (tracks.mag) rec.mag_uT.reserve(extent->n);

  auto st = Statement::prepare(db, path, op,
                               "SELECT first_index, n, t_s, acc, gyr, counter, true_q, mag "
                               "FROM sample_block ORDER BY first_index");
  if (!st) return std::unexpected(st.error());
  const std::string where = path + ": " + op;
  std::size_t expected_first = 0;
  for (;;) {
    auto r = st->step();
    if (!r) return std::unexpected(r.error());
    if (!*r) break;
    StoredBlock b;
    b.first_index = static_cast<std::size_t>(st->int64(0));
    const std::int64_t n = st->int64(1);
    if (b.first_index != expected_first)
      return fail(where + ": block at sample " + std::to_string(b.first_index) +
                  " does not follow the previous block (expected sample " +
                  std::to_string(expected_first) + ")");
    if (n <= 0)
      return fail(where + ": block at sample " + std::to_string(b.first_index) +
                  " has sample count " + std::to_string(n));
    b.n = static_cast<std::size_t>(n);
    b.t = st->blob(2);
    b.acc = st->blob(3);
    b.gyr = st->blob(4);
    b.has_counter = !st->isNull(5);
    b.has_true_q = !st->isNull(6);
    b.has_mag = !st->isNull(7);
    b.counter = st->blob(5);
    b.true_q = st->blob(6);
    b.mag = st->blob(7);
    if (auto ok = decodeBlock(b, tracks, rec, where); !ok) return std::unexpected(ok.error());
    expected_first += b.n;
  }
  return rec;
}

}  // namespace gimballab::core::session::detail
