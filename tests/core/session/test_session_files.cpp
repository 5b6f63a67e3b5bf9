// Session store: files that are not (or no longer) good sessions are refused with a message
// naming the file; schema versions and migrations.
#include "core/session/session_db.hpp"
#include "core/session/session_reader.hpp"
#include "core/session/session_writer.hpp"
#include "session_test_util.hpp"

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

namespace gimballab::core::session {
namespace {

using test::knownChunk;
using test::ScratchDir;

constexpr double kRate_hz = 1000.0;

void writeBytes(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out << bytes;
}

/// Runs SQL on a file with plain SQLite (outside the session API).
void rawSql(const std::string& path, const char* sql) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  char* err = nullptr;
  const int rc = sqlite3_exec(db, sql, nullptr, nullptr, &err);
  EXPECT_EQ(rc, SQLITE_OK) << (err ? err : "");
  sqlite3_free(err);
  sqlite3_close(db);
}

std::string makeClosedSession(const ScratchDir& dir, const std::string& name, std::size_t n) {
  const std::string path = dir.file(name);
  SessionMeta m;
  m.rate_hz = kRate_hz;
  auto w = SessionWriter::create(path, m);
  EXPECT_TRUE(w) << w.error().message;
  if (!w) return path;
  EXPECT_TRUE(w->appendSamples(knownChunk(0, n, kRate_hz)));
  EXPECT_TRUE(w->logStep({0, "zero", 0, 0, n, 0.0, {}, StepStatus::kDone, "", ""}));
  EXPECT_TRUE(w->close());
  return path;
}

/// Expects that the reader, the loader and the resuming writer all refuse `path` with a
/// message containing the path and each of `words`.
void expectRefused(const std::string& path, std::initializer_list<std::string> words) {
  auto reader = SessionReader::open(path);
  ASSERT_FALSE(reader);
  auto loaded = loadSessionRecording(path);
  ASSERT_FALSE(loaded);
  auto writer = SessionWriter::openForResume(path);
  ASSERT_FALSE(writer);
  for (const auto* msg :
       {&reader.error().message, &loaded.error().message, &writer.error().message}) {
    EXPECT_NE(msg->find(path), std::string::npos) << *msg;
    for (const auto& w : words) EXPECT_NE(msg->find(w), std::string::npos) << *msg;
  }
}

TEST(SessionFiles, MissingEmptyAndNonSqliteFilesAreRefused) {
  ScratchDir dir;
  expectRefused(dir.file("missing.gimbal"), {"no such file"});
  writeBytes(dir.file("empty.gimbal"), "");
  expectRefused(dir.file("empty.gimbal"), {"empty"});
  writeBytes(dir.file("text.gimbal"), "t_s,acc_x_m_s2\n0.0,9.81\n");
  expectRefused(dir.file("text.gimbal"), {"not an SQLite database"});
  std::filesystem::create_directory(dir.file("folder.gimbal"));
  expectRefused(dir.file("folder.gimbal"), {"not a regular file"});
}

TEST(SessionFiles, ForeignSqliteDatabaseIsRefused) {
  ScratchDir dir;
  const std::string path = dir.file("foreign.gimbal");
  rawSql(path, "CREATE TABLE songs (title TEXT); INSERT INTO songs VALUES ('x');");
  expectRefused(path, {"not a GimbalLab session", "application_id 0x00000000"});
  // Even a foreign file with our table names is refused: the application id decides.
  const std::string lookalike = dir.file("lookalike.gimbal");
  rawSql(lookalike, "CREATE TABLE session (id INTEGER); PRAGMA application_id = 1234;");
  expectRefused(lookalike, {"not a GimbalLab session", "0x000004d2"});
}

TEST(SessionFiles, IncompletelyCreatedSessionIsRefused) {
  ScratchDir dir;
  const std::string path = dir.file("half.gimbal");
  rawSql(path, ("PRAGMA application_id = " + std::to_string(detail::kApplicationId)).c_str());
  expectRefused(path, {"schema version 0", "never completely created"});
}

TEST(SessionFiles, NewerSchemaIsRefusedNamingBothVersions) {
  ScratchDir dir;
  const std::string path = makeClosedSession(dir, "newer.gimbal", 300);
  const std::string newer = std::to_string(detail::kSchemaVersion + 1);
  rawSql(path, ("PRAGMA user_version = " + newer).c_str());
  expectRefused(path, {"schema version " + newer,
                       "newer than version " + std::to_string(detail::kSchemaVersion)});
  // The refusal did not change the file.
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  sqlite3_stmt* st = nullptr;
  ASSERT_EQ(sqlite3_prepare_v2(db, "SELECT status FROM session", -1, &st, nullptr), SQLITE_OK);
  ASSERT_EQ(sqlite3_step(st), SQLITE_ROW);
  EXPECT_STREQ(reinterpret_cast<const char*>(sqlite3_column_text(st, 0)), "closed");
  sqlite3_finalize(st);
  sqlite3_close(db);
}

TEST(SessionFiles, TruncatedFileIsRefused) {
  ScratchDir dir;
  const std::string path = makeClosedSession(dir, "cut.gimbal", 20000);
  const auto size = std::filesystem::file_size(path);
  ASSERT_GT(size, 100000u);
  std::filesystem::resize_file(path, size / 2);
  expectRefused(path, {"truncated", std::to_string(size / 2) + " bytes"});

  std::filesystem::resize_file(path, 60);
  expectRefused(path, {"truncated", "100-byte"});
}

// When the header's page count cannot be trusted (its version-valid-for number differs from
// the change counter, as in files of old SQLite writers), SQLite itself finds the damage when
// it reads the missing pages: the error names the file and says so.
TEST(SessionFiles, TruncatedFileWithoutTrustedSizeIsReportedWhenRead) {
  ScratchDir dir;
  const std::string path = makeClosedSession(dir, "cut.gimbal", 20000);
  const auto size = std::filesystem::file_size(path);
  std::filesystem::resize_file(path, size / 2);
  {
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(92);
    const char zero[4] = {0, 0, 0, 0};
    f.write(zero, 4);
  }
  std::string message;
  auto reader = SessionReader::open(path);
  if (!reader) {
    message = reader.error().message;
  } else {
    auto rec = reader->recording();
    ASSERT_FALSE(rec) << "a recording of " << rec->n() << " samples was returned";
    message = rec.error().message;
  }
  EXPECT_NE(message.find(path), std::string::npos) << message;
  EXPECT_NE(message.find("damaged or truncated"), std::string::npos) << message;
}

TEST(SessionFiles, DamagedBlocksAreReportedNotReturned) {
  ScratchDir dir;
  {
    const std::string path = makeClosedSession(dir, "gap.gimbal", 1000);
    rawSql(path, "DELETE FROM sample_block WHERE first_index = 200");
    auto reader = SessionReader::open(path);
    ASSERT_TRUE(reader) << reader.error().message;
    auto rec = reader->recording();
    ASSERT_FALSE(rec);
    EXPECT_NE(rec.error().message.find("block at sample 400 does not follow"), std::string::npos)
        << rec.error().message;
  }
  {
    const std::string path = makeClosedSession(dir, "size.gimbal", 1000);
    rawSql(path, "UPDATE sample_block SET gyr = substr(gyr, 1, 100) WHERE first_index = 600");
    auto rec = loadSessionRecording(path);
    ASSERT_FALSE(rec);
    EXPECT_NE(rec.error().message.find("track 'gyr' has 100 bytes"), std::string::npos)
        << rec.error().message;
    EXPECT_NE(rec.error().message.find("block at sample 600"), std::string::npos);
  }
  {
    const std::string path = makeClosedSession(dir, "track.gimbal", 1000);
    rawSql(path, "UPDATE sample_block SET counter = NULL WHERE first_index = 800");
    auto rec = loadSessionRecording(path);
    ASSERT_FALSE(rec);
    EXPECT_NE(rec.error().message.find("track 'counter' is missing"), std::string::npos)
        << rec.error().message;
  }
  {
    const std::string path = makeClosedSession(dir, "status.gimbal", 10);
    rawSql(path, "PRAGMA ignore_check_constraints = ON; UPDATE step_log SET status = 'maybe'");
    auto reader = SessionReader::open(path);
    ASSERT_FALSE(reader);
    EXPECT_NE(reader.error().message.find("unknown status 'maybe'"), std::string::npos)
        << reader.error().message;
  }
}

// The migration runner applies the steps after the file's version in order, inside the
// caller's transaction; a failing step leaves the file as it was.
TEST(SessionSchema, MigrationsRunInOrderAndFailuresRollBack) {
  ScratchDir dir;
  const auto builtin = detail::migrations();
  ASSERT_EQ(builtin.size(), static_cast<std::size_t>(detail::kSchemaVersion));
  for (std::size_t i = 0; i < builtin.size(); ++i)
    EXPECT_EQ(builtin[i].to_version, static_cast<int>(i) + 1);

  const std::string path = makeClosedSession(dir, "migrate.gimbal", 10);
  const int v = detail::kSchemaVersion;
  std::vector<detail::Migration> list(builtin.begin(), builtin.end());
  list.push_back({v + 1, "add author to notes", "ALTER TABLE note ADD COLUMN author TEXT;"});
  list.push_back({v + 2, "copy authors",
                  "UPDATE note SET author = 'lab';"
                  "CREATE TABLE author_log (name TEXT);"});
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  auto version = [&] { return *detail::queryInt(db, path, "test", "PRAGMA user_version"); };

  // A failing later step rolls back the earlier ones too.
  std::vector<detail::Migration> failing = list;
  failing.push_back({v + 3, "broken", "ALTER TABLE missing_table ADD COLUMN x;"});
  ASSERT_TRUE(detail::exec(db, path, "test", "BEGIN IMMEDIATE"));
  auto bad = detail::applyMigrations(db, path, v, failing);
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("migration to version " + std::to_string(v + 3)),
            std::string::npos)
      << bad.error().message;
  ASSERT_TRUE(detail::exec(db, path, "test", "ROLLBACK"));
  EXPECT_EQ(version(), v);
  EXPECT_FALSE(detail::exec(db, path, "test", "SELECT author FROM note"));

  // A gap in the list is refused before anything runs.
  std::vector<detail::Migration> gap = {list[0], list.back()};
  auto gapped = detail::applyMigrations(db, path, v, gap);
  ASSERT_FALSE(gapped);
  EXPECT_NE(gapped.error().message.find("no migration from version " + std::to_string(v)),
            std::string::npos)
      << gapped.error().message;

  ASSERT_TRUE(detail::exec(db, path, "test", "BEGIN IMMEDIATE"));
  ASSERT_TRUE(detail::applyMigrations(db, path, v, list));
  ASSERT_TRUE(detail::exec(db, path, "test", "COMMIT"));
  EXPECT_EQ(version(), v + 2);
  EXPECT_TRUE(detail::exec(db, path, "test", "SELECT author FROM note"));
  EXPECT_TRUE(detail::exec(db, path, "test", "SELECT name FROM author_log"));
  // Nothing to do when the file is current.
  ASSERT_TRUE(detail::applyMigrations(db, path, v + 2, list));
  EXPECT_EQ(version(), v + 2);
  sqlite3_close(db);

  // This build does not know version v + 2 and refuses the file.
  expectRefused(path, {"newer"});
}

TEST(SessionSchema, CreatedFilesCarryIdAndVersion) {
  ScratchDir dir;
  const std::string path = makeClosedSession(dir, "ids.gimbal", 1000);
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  EXPECT_EQ(*detail::queryInt(db, path, "test", "PRAGMA application_id"), detail::kApplicationId);
  EXPECT_EQ(*detail::queryInt(db, path, "test", "PRAGMA user_version"), detail::kSchemaVersion);
  // 1000 samples at 1 kHz: five blocks of 0.2 s = 200 samples each.
  EXPECT_EQ(*detail::queryInt(db, path, "test", "SELECT count(*) FROM sample_block"), 5);
  EXPECT_EQ(*detail::queryInt(db, path, "test",
                              "SELECT count(*) FROM sample_block WHERE n = 200 "
                              "AND first_index % 200 = 0 AND length(t_s) = 1600"),
            5);
  sqlite3_close(db);
}

// Notes carry their kind; a file of version 1 (no kind column) still reads, its notes as
// generic notes, and resuming it upgrades it so that new notes keep their kinds.
TEST(SessionSchema, NoteKindsAndVersionOneFiles) {
  ScratchDir dir;
  const std::string path = dir.file("kinds.gimbal");
  SessionMeta m;
  m.rate_hz = kRate_hz;
  {
    auto w = SessionWriter::create(path, m);
    ASSERT_TRUE(w) << w.error().message;
    ASSERT_TRUE(w->appendSamples(knownChunk(0, 100, kRate_hz)));
    ASSERT_TRUE(w->addNote("free text"));
    ASSERT_TRUE(w->addNote("frame swung", 0.05, NoteKind::kHold));
    ASSERT_TRUE(w->addNote("tap", 0.06, NoteKind::kMarker));
    ASSERT_TRUE(w->close());
  }
  {
    auto r = SessionReader::open(path);
    ASSERT_TRUE(r) << r.error().message;
    ASSERT_EQ(r->notes().size(), 3u);
    EXPECT_EQ(r->notes()[0].kind, NoteKind::kNote);
    EXPECT_EQ(r->notes()[1].kind, NoteKind::kHold);
    EXPECT_EQ(r->notes()[2].kind, NoteKind::kMarker);
  }
  for (NoteKind k : {NoteKind::kNote, NoteKind::kEvent, NoteKind::kHold, NoteKind::kGap,
                     NoteKind::kWarning, NoteKind::kMarker})
    EXPECT_EQ(parseNoteKind(toString(k)), k);
  EXPECT_FALSE(parseNoteKind("gossip"));
  // A kind a newer writer might store reads as a generic note.
  rawSql(path, "UPDATE note SET kind = 'gossip' WHERE text = 'tap';");
  {
    auto r = SessionReader::open(path);
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_EQ(r->notes()[2].kind, NoteKind::kNote);
  }
  // The file as version 1 wrote it.
  rawSql(path, "ALTER TABLE note DROP COLUMN kind; PRAGMA user_version = 1;");
  {
    auto r = SessionReader::open(path);
    ASSERT_TRUE(r) << r.error().message;
    ASSERT_EQ(r->notes().size(), 3u);
    EXPECT_EQ(r->notes()[1].text, "frame swung");
    EXPECT_EQ(r->notes()[1].t_s, std::optional<double>(0.05));
    for (const auto& n : r->notes()) EXPECT_EQ(n.kind, NoteKind::kNote) << n.text;
    EXPECT_EQ(r->recording()->n(), 100u);
  }
  {
    auto w = SessionWriter::openForResume(path);
    ASSERT_TRUE(w) << w.error().message;
    ASSERT_TRUE(w->addNote("resumed", 0.099, NoteKind::kEvent));
    ASSERT_TRUE(w->close());
  }
  auto r = SessionReader::open(path);
  ASSERT_TRUE(r) << r.error().message;
  ASSERT_EQ(r->notes().size(), 4u);
  EXPECT_EQ(r->notes()[0].kind, NoteKind::kNote);
  EXPECT_EQ(r->notes()[3].kind, NoteKind::kEvent);
}

}  // namespace
}  // namespace gimballab::core::session
