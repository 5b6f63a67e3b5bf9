#include "core/session/session_db.hpp"

#include <sys/resource.h>
#include <sys/statvfs.h>

#include <array>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <system_error>

namespace gimballab::core::session::detail {

namespace {

// Version 1: the layout documented in session_writer.hpp.
constexpr std::string_view kSchemaV1 = R"sql(
CREATE TABLE session (
  id          INTEGER PRIMARY KEY CHECK (id = 1),
  sensor_id   TEXT NOT NULL,
  operator    TEXT NOT NULL,
  protocol    TEXT NOT NULL,
  app_version TEXT NOT NULL,
  created_utc TEXT NOT NULL,
  rate_hz     REAL NOT NULL,
  acc_unit    TEXT NOT NULL,
  gyr_unit    TEXT NOT NULL,
  status      TEXT NOT NULL CHECK (status IN ('open', 'closed')),
  closed_utc  TEXT
);
CREATE TABLE meta (
  key   TEXT PRIMARY KEY NOT NULL,
  value TEXT NOT NULL
) WITHOUT ROWID;
CREATE TABLE sample_block (
  first_index INTEGER PRIMARY KEY,
  n           INTEGER NOT NULL CHECK (n > 0),
  t_first_s   REAL NOT NULL,
  t_last_s    REAL NOT NULL,
  t_s         BLOB NOT NULL,
  acc         BLOB NOT NULL,
  gyr         BLOB NOT NULL,
  counter     BLOB,
  true_q      BLOB,
  mag         BLOB
);
CREATE TABLE step_log (
  id           INTEGER PRIMARY KEY AUTOINCREMENT,
  step_index   INTEGER NOT NULL,
  step_id      TEXT NOT NULL,
  repetition   INTEGER NOT NULL,
  start_sample INTEGER,
  end_sample   INTEGER,
  start_t_s    REAL,
  end_t_s      REAL,
  status       TEXT NOT NULL
               CHECK (status IN ('pending', 'active', 'done', 'skipped', 'redo')),
  note         TEXT NOT NULL,
  logged_utc   TEXT NOT NULL
);
CREATE TABLE result (
  id          INTEGER PRIMARY KEY AUTOINCREMENT,
  kind        TEXT NOT NULL,
  name        TEXT NOT NULL,
  json        TEXT NOT NULL,
  created_utc TEXT NOT NULL
);
CREATE TABLE note (
  id          INTEGER PRIMARY KEY AUTOINCREMENT,
  text        TEXT NOT NULL,
  t_s         REAL,
  created_utc TEXT NOT NULL
);
)sql";

// Version 2: each note has a kind (notes of version 1 files are generic notes).
constexpr std::string_view kNoteKindV2 =
    "ALTER TABLE note ADD COLUMN kind TEXT NOT NULL DEFAULT 'note';";

constexpr std::array kMigrations = {
    Migration{1, "create the session schema", kSchemaV1},
    Migration{2, "add the kind of each note", kNoteKindV2},
};

/// What a failed SQLite call means for the user: the kind of error and a hint. Storage faults
/// (disk full, a file-size limit, an I/O error, a folder or file that may not be written) are
/// ErrorKind::Io; damage is ErrorKind::Format.
struct Failure {
  ErrorKind kind = ErrorKind::Other;
  std::string hint;
};

/// Why the files of the session at `path` may not grow, found by looking: the process's file
/// size limit (RLIMIT_FSIZE) reached by the file or its -wal, or the disk (nearly) full. Empty
/// when neither. SQLite's own error code does not tell these apart from other I/O errors.
std::string noRoomReason(const std::string& path) {
  if (path.empty()) return {};
  std::error_code ec;
  rlimit lim{};
  if (::getrlimit(RLIMIT_FSIZE, &lim) == 0 && lim.rlim_cur != RLIM_INFINITY) {
    for (const char* suffix : {"", "-wal", "-journal"}) {
      const auto size = std::filesystem::file_size(path + suffix, ec);
      if (!ec && size + 65536 >= lim.rlim_cur)
        return "the file size limit of " + std::to_string(lim.rlim_cur) + " bytes is reached";
    }
  }
  std::filesystem::path dir = std::filesystem::path(path).parent_path();
  if (dir.empty()) dir = ".";
  struct statvfs vfs{};
  if (::statvfs(dir.c_str(), &vfs) == 0) {
    const auto free_bytes = static_cast<std::uint64_t>(vfs.f_bavail) * vfs.f_frsize;
    if (free_bytes < (std::uint64_t{1} << 20))
      return "the disk is full: " + std::to_string(free_bytes) + " bytes free in " + dir.string();
  }
  return {};
}

Failure classify(sqlite3* db, int rc, const std::string& path = {}) {
  const int err = db ? sqlite3_system_errno(db) : 0;
  const std::string reason = err != 0 ? std::string(" (") + std::strerror(err) + ")" : std::string();
  const bool no_room = err == ENOSPC || err == EFBIG || err == EDQUOT;
  switch (rc & 0xff) {
    case SQLITE_FULL:
    case SQLITE_IOERR: {
      if (const std::string why = noRoomReason(path); !why.empty())
        return {ErrorKind::Io, " (" + why + ")"};
      if ((rc & 0xff) == SQLITE_IOERR && !no_room) return {ErrorKind::Io, reason};
      return {ErrorKind::Io, " (the disk is full or the file size limit is reached" +
                                 (no_room ? std::string(": ") + std::strerror(err) : std::string()) +
                                 ")"};
    }
    case SQLITE_CANTOPEN:
    case SQLITE_READONLY:
    case SQLITE_PERM:
      return {ErrorKind::Io, reason.empty() ? " (the file or its folder may not be written)" : reason};
    case SQLITE_BUSY: return {ErrorKind::State, " (the file is in use by another writer)"};
    case SQLITE_CORRUPT:
    case SQLITE_NOTADB: return {ErrorKind::Format, " (the file is damaged or truncated)"};
    default: return {};
  }
}

std::uint32_t bigEndian32(const unsigned char* p) {
  return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) |
         std::uint32_t{p[3]};
}

}  // namespace

// --- Statement -------------------------------------------------------------------------------

Result<Statement> Statement::prepare(sqlite3* db, const std::string& path, std::string_view op,
                                     std::string_view sql) {
  sqlite3_stmt* raw = nullptr;
  const int rc = sqlite3_prepare_v3(db, sql.data(), static_cast<int>(sql.size()),
                                    SQLITE_PREPARE_PERSISTENT, &raw, nullptr);
  if (rc != SQLITE_OK) {
    sqlite3_finalize(raw);
    return std::unexpected(dbFailure(db, path, op));
  }
  Statement s;
  s.m_stmt.reset(raw);
  s.m_db = db;
  s.m_context = path + ": " + std::string(op);
  return s;
}

void Statement::bind(int index, std::int64_t value) {
  const int rc = sqlite3_bind_int64(m_stmt.get(), index, value);
  if (m_bind_rc == SQLITE_OK) m_bind_rc = rc;
}
void Statement::bind(int index, double value) {
  const int rc = sqlite3_bind_double(m_stmt.get(), index, value);
  if (m_bind_rc == SQLITE_OK) m_bind_rc = rc;
}
void Statement::bind(int index, std::string_view text) {
  const int rc = sqlite3_bind_text64(m_stmt.get(), index, text.data(), text.size(),
                                     SQLITE_TRANSIENT, SQLITE_UTF8);
  if (m_bind_rc == SQLITE_OK) m_bind_rc = rc;
}
void Statement::bindBlob(int index, std::span<const unsigned char> bytes) {
  // A zero-length blob must stay a blob, not NULL: give SQLite a valid pointer.
  static const unsigned char kEmpty = 0;
  const int rc = sqlite3_bind_blob64(m_stmt.get(), index, bytes.empty() ? &kEmpty : bytes.data(),
                                     bytes.size(), SQLITE_STATIC);
  if (m_bind_rc == SQLITE_OK) m_bind_rc = rc;
}
void Statement::bindNull(int index) {
  const int rc = sqlite3_bind_null(m_stmt.get(), index);
  if (m_bind_rc == SQLITE_OK) m_bind_rc = rc;
}

Result<bool> Statement::step() {
  if (m_bind_rc != SQLITE_OK) {
    const int rc = m_bind_rc;
    reset();
    return fail(m_context + ": cannot bind a value: " + sqlite3_errstr(rc));
  }
  const int rc = sqlite3_step(m_stmt.get());
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  const std::string file = m_context.substr(0, m_context.find(": "));
  const Failure why = classify(m_db, rc, file);
  std::string msg = m_context + ": " + sqlite3_errmsg(m_db) + why.hint;
  sqlite3_reset(m_stmt.get());
  return fail(why.kind, std::move(msg), {file});
}

Result<void> Statement::run() {
  for (;;) {
    auto r = step();
    if (!r) return std::unexpected(r.error());
    if (!*r) break;
  }
  reset();
  return {};
}

void Statement::reset() {
  sqlite3_reset(m_stmt.get());
  sqlite3_clear_bindings(m_stmt.get());
  m_bind_rc = SQLITE_OK;
}

bool Statement::isNull(int col) const {
  return sqlite3_column_type(m_stmt.get(), col) == SQLITE_NULL;
}
std::int64_t Statement::int64(int col) const { return sqlite3_column_int64(m_stmt.get(), col); }
double Statement::real(int col) const { return sqlite3_column_double(m_stmt.get(), col); }
std::string Statement::text(int col) const {
  const auto* p = sqlite3_column_text(m_stmt.get(), col);
  const int n = sqlite3_column_bytes(m_stmt.get(), col);
  return p ? std::string(reinterpret_cast<const char*>(p), static_cast<std::size_t>(n))
           : std::string();
}
std::span<const unsigned char> Statement::blob(int col) const {
  const auto* p = static_cast<const unsigned char*>(sqlite3_column_blob(m_stmt.get(), col));
  const int n = sqlite3_column_bytes(m_stmt.get(), col);
  return p ? std::span<const unsigned char>(p, static_cast<std::size_t>(n))
           : std::span<const unsigned char>();
}

// --- helpers ---------------------------------------------------------------------------------

std::string dbError(sqlite3* db, const std::string& path, std::string_view op) {
  std::string msg = path + ": " + std::string(op) + ": " +
                    (db ? sqlite3_errmsg(db) : "out of memory opening the database");
  if (db) msg += classify(db, sqlite3_extended_errcode(db), path).hint;
  return msg;
}

Error dbFailure(sqlite3* db, const std::string& path, std::string_view op) {
  return Error{dbError(db, path, op),
               db ? classify(db, sqlite3_extended_errcode(db), path).kind : ErrorKind::Other, {path}};
}

Result<void> exec(sqlite3* db, const std::string& path, std::string_view op, const char* sql) {
  char* err = nullptr;
  if (sqlite3_exec(db, sql, nullptr, nullptr, &err) != SQLITE_OK) {
    sqlite3_free(err);
    return std::unexpected(dbFailure(db, path, op));
  }
  return {};
}

Result<std::int64_t> queryInt(sqlite3* db, const std::string& path, std::string_view op,
                              std::string_view sql) {
  auto st = Statement::prepare(db, path, op, sql);
  if (!st) return std::unexpected(st.error());
  auto row = st->step();
  if (!row) return std::unexpected(row.error());
  if (!*row) return fail(path + ": " + std::string(op) + ": no result");
  return st->int64(0);
}

Result<void> checkFileHeader(const std::string& path, std::string_view op) {
  const std::string where = path + ": " + std::string(op) + ": ";
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(status)) return fail(where + "no such file");
  if (!std::filesystem::is_regular_file(status)) return fail(where + "not a regular file");
  const auto size = std::filesystem::file_size(path, ec);
  if (ec) return fail(where + "cannot read the file size: " + ec.message());

  std::array<unsigned char, 100> header{};
  std::ifstream in(path, std::ios::binary);
  if (!in) return fail(where + "cannot open the file for reading");
  in.read(reinterpret_cast<char*>(header.data()), static_cast<std::streamsize>(header.size()));
  const auto got = static_cast<std::size_t>(in.gcount());
  if (size == 0) return fail(where + "the file is empty, not a GimbalLab session");
  static constexpr std::string_view kMagic{"SQLite format 3\0", 16};
  if (got < kMagic.size() ||
      std::string_view(reinterpret_cast<const char*>(header.data()), kMagic.size()) != kMagic)
    return fail(where + "not a GimbalLab session file (not an SQLite database)");
  if (got < header.size())
    return fail(where + "the file is truncated (" + std::to_string(size) +
                " bytes, shorter than the 100-byte SQLite header)");

  // The page count at offset 28 is valid when the change counter (24) equals the
  // version-valid-for number (92). With a non-empty write-ahead log the main file may
  // legitimately lag behind; SQLite itself then reports damage when it reads.
  std::uint32_t page_size = (std::uint32_t{header[16]} << 8) | header[17];
  if (page_size == 1) page_size = 65536;
  const std::uint32_t page_count = bigEndian32(&header[28]);
  const bool count_valid = page_count != 0 && bigEndian32(&header[24]) == bigEndian32(&header[92]);
  const auto wal_size = std::filesystem::file_size(path + "-wal", ec);
  const bool wal_empty = ec || wal_size == 0;
  if (count_valid && wal_empty) {
    const std::uintmax_t expected = std::uintmax_t{page_size} * page_count;
    if (size < expected)
      return fail(where + "the file is truncated (" + std::to_string(size) +
                  " bytes, its header says " + std::to_string(expected) + ")");
  }
  return {};
}

Result<OpenedDb> openSessionDb(const std::string& path, bool read_only, int busy_timeout_ms,
                               std::string_view op) {
  if (auto ok = checkFileHeader(path, op); !ok) return std::unexpected(ok.error());
  sqlite3* raw = nullptr;
  const int flags = read_only ? SQLITE_OPEN_READONLY : SQLITE_OPEN_READWRITE;
  const int rc = sqlite3_open_v2(path.c_str(), &raw, flags, nullptr);
  DbPtr db(raw);
  if (rc != SQLITE_OK) return std::unexpected(dbFailure(raw, path, op));
  sqlite3_extended_result_codes(raw, 1);
  sqlite3_busy_timeout(raw, busy_timeout_ms);

  auto app_id = queryInt(raw, path, op, "PRAGMA application_id");
  if (!app_id) return std::unexpected(app_id.error());
  if (*app_id != kApplicationId) {
    char hex[16];
    std::snprintf(hex, sizeof hex, "0x%08x", static_cast<unsigned>(*app_id));
    return fail(path + ": " + std::string(op) +
                ": an SQLite database but not a GimbalLab session (application_id " + hex +
                ", expected 0x474d424c)");
  }
  auto version = queryInt(raw, path, op, "PRAGMA user_version");
  if (!version) return std::unexpected(version.error());
  if (*version > kSchemaVersion)
    return fail(path + ": " + std::string(op) + ": session schema version " +
                std::to_string(*version) + " is newer than version " +
                std::to_string(kSchemaVersion) +
                " supported by this GimbalLab; open it with a newer GimbalLab");
  if (*version < 1)
    return fail(path + ": " + std::string(op) + ": session schema version " +
                std::to_string(*version) + " is invalid (the file was never completely created)");
  return OpenedDb{std::move(db), static_cast<int>(*version)};
}

std::span<const Migration> migrations() { return kMigrations; }

Result<void> applyMigrations(sqlite3* db, const std::string& path, int from_version,
                             std::span<const Migration> list) {
  int version = from_version;
  for (const Migration& m : list) {
    if (m.to_version <= version) continue;
    if (m.to_version != version + 1)
      return fail(path + ": schema migration: no migration from version " +
                  std::to_string(version) + " to " + std::to_string(version + 1));
    const std::string sql(m.sql);
    const std::string op = "schema migration to version " + std::to_string(m.to_version) + " (" +
                           std::string(m.what) + ")";
    if (auto ok = exec(db, path, op, sql.c_str()); !ok) return ok;
    version = m.to_version;
  }
  if (version == from_version) return {};
  const std::string pragma = "PRAGMA user_version = " + std::to_string(version);
  return exec(db, path, "set schema version", pragma.c_str());
}

}  // namespace gimballab::core::session::detail
