#pragma once
/// \file session_db.hpp
/// Internal SQLite plumbing of the session store: RAII handles, statements with error
/// messages that name file and operation, the file checks done before SQLite sees a file, and
/// the schema with its ordered migrations. Not part of the public API (include
/// session_writer.hpp / session_reader.hpp instead).
#include "core/result.hpp"

#include <sqlite3.h>

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>

namespace gimballab::core::session::detail {

/// PRAGMA application_id of every session file: the ASCII bytes "GMBL".
inline constexpr std::int32_t kApplicationId = 0x474D424C;
/// Schema version (PRAGMA user_version) this build writes.
inline constexpr int kSchemaVersion = 2;

/// Closes a connection (sqlite3_close_v2).
struct DbCloser {
  void operator()(sqlite3* db) const { sqlite3_close_v2(db); }
};
/// An owned connection.
using DbPtr = std::unique_ptr<sqlite3, DbCloser>;

/// A prepared statement bound to one connection; errors name the file and the operation.
class Statement {
 public:
  Statement() = default;
  /// Prepares `sql` on `db`; `path` and `op` are used in error messages.
  static Result<Statement> prepare(sqlite3* db, const std::string& path, std::string_view op,
                                   std::string_view sql);

  /// Binds a value to parameter `index` (1-based). Bind errors are reported by step().
  void bind(int index, std::int64_t value);
  void bind(int index, double value);           ///< \copydoc bind(int, std::int64_t)
  void bind(int index, std::string_view text);  ///< \copydoc bind(int, std::int64_t)
  void bindBlob(int index,
                std::span<const unsigned char> bytes);  ///< \copydoc bind(int, std::int64_t)
  void bindNull(int index);                             ///< \copydoc bind(int, std::int64_t)

  /// Runs one step: true if a row is available, false when done, or an error.
  Result<bool> step();
  /// Runs to completion (for statements without result rows) and resets.
  Result<void> run();
  /// Resets the statement and clears its bindings for the next use.
  void reset();

  bool isNull(int col) const;         ///< column `col` (0-based) of the current row is NULL
  std::int64_t int64(int col) const;  ///< integer column
  double real(int col) const;         ///< real column
  std::string text(int col) const;    ///< text column ("" for NULL)
  std::span<const unsigned char> blob(int col) const;  ///< blob column (valid until next step)

 private:
  struct Finalizer {
    void operator()(sqlite3_stmt* s) const { sqlite3_finalize(s); }
  };
  std::unique_ptr<sqlite3_stmt, Finalizer> m_stmt;
  sqlite3* m_db = nullptr;
  std::string m_context;  ///< "path: op"
  int m_bind_rc = SQLITE_OK;
};

/// "path: op: <SQLite message>" for the last error of `db`, with a hint (disk full, the system's
/// reason of an I/O error, damage, another writer).
std::string dbError(sqlite3* db, const std::string& path, std::string_view op);
/// dbError() as an Error of the right kind: ErrorKind::Io for storage faults (disk full, file
/// size limit, I/O error, not writable), Format for damage, State for a busy file.
Error dbFailure(sqlite3* db, const std::string& path, std::string_view op);

/// Executes SQL without result rows (several statements allowed).
Result<void> exec(sqlite3* db, const std::string& path, std::string_view op, const char* sql);

/// Reads a single integer from a query such as "PRAGMA user_version".
Result<std::int64_t> queryInt(sqlite3* db, const std::string& path, std::string_view op,
                              std::string_view sql);

/// Checks, before SQLite opens it, that `path` is an existing regular file that starts with the
/// SQLite header and is not shorter than its header says (truncated). `op` names the caller.
Result<void> checkFileHeader(const std::string& path, std::string_view op);

/// Opens an existing session file read-only or read-write, with a busy timeout, and checks its
/// application id (a foreign SQLite file is refused) and schema version (a newer one is
/// refused). Returns the connection and the file's schema version.
struct OpenedDb {
  DbPtr db;
  int schema_version = 0;
};
Result<OpenedDb> openSessionDb(const std::string& path, bool read_only, int busy_timeout_ms,
                               std::string_view op);

/// One schema migration: SQL that turns a file of version to_version - 1 into to_version.
struct Migration {
  int to_version;         ///< version after this step
  std::string_view what;  ///< short description for error messages
  std::string_view sql;   ///< statements to execute
};

/// The migrations of this build, in order; the first one creates the schema in an empty file.
std::span<const Migration> migrations();

/// Applies, in order, every migration of `list` with to_version > from_version and sets
/// PRAGMA user_version. Must run inside a write transaction of the caller, so that a failure
/// leaves the file unchanged. `list` must be sorted with consecutive versions.
Result<void> applyMigrations(sqlite3* db, const std::string& path, int from_version,
                             std::span<const Migration> list);

}  // namespace gimballab::core::session::detail
