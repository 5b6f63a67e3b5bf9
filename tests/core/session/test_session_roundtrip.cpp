// Session store: everything written comes back unchanged; the commit policy, refusals,
// resume and the search for interrupted sessions.
#include "core/session/session_reader.hpp"
#include "core/session/session_scan.hpp"
#include "core/session/session_writer.hpp"
#include "session_test_util.hpp"

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <cmath>
#include <filesystem>
#include <limits>

namespace gimballab::core::session {
namespace {

using test::firstMismatch;
using test::knownChunk;
using test::knownSample;
using test::ScratchDir;

constexpr double kRate_hz = 1000.0;

SessionMeta exampleMeta() {
  SessionMeta m;
  m.sensor_id = "6f13";
  m.operator_name = "A. Operator";
  m.protocol = "ferraris";
  m.created_utc = "2026-12-12T07:08:03.250Z";
  m.rate_hz = kRate_hz;
  m.values = {{"device", "NilsPod 0.14.1"}, {"acc_range_g", "16"}, {"unicode", "Grüße, 18°"}};
  return m;
}

Recording readAll(const std::string& path) {
  auto reader = SessionReader::open(path);
  EXPECT_TRUE(reader) << reader.error().message;
  if (!reader) return {};
  auto rec = reader->recording();
  EXPECT_TRUE(rec) << rec.error().message;
  return rec ? *rec : Recording{};
}

TEST(SessionRoundTrip, EverythingWrittenIsReadBackUnchanged) {
  ScratchDir dir;
  const std::string path = dir.file("full.gimbal");
  auto w = SessionWriter::create(path, exampleMeta());
  ASSERT_TRUE(w) << w.error().message;

  const std::size_t n = 2537;  // not a multiple of the chunk or block size
  for (std::size_t first = 0; first < n; first += 37)
    ASSERT_TRUE(
        w->appendSamples(knownChunk(first, std::min<std::size_t>(37, n - first), kRate_hz)));

  StepRecord active{3, "x_p", 1, 100, std::nullopt, 0.1, std::nullopt, StepStatus::kActive, "", ""};
  StepRecord done{
      3, "x_p", 1, 100, 1100, 0.1, 1.1, StepStatus::kDone, "held 1 s", "2026-12-12T07:09:00.000Z"};
  StepRecord skipped{4, "x_a", 1, {}, {}, {}, {}, StepStatus::kSkipped, "sensor cable", ""};
  ASSERT_TRUE(w->logStep(active));
  ASSERT_TRUE(w->logStep(done));
  ASSERT_TRUE(w->logStep(skipped));
  const std::string cal = R"({"cal_type": "Ferraris", "K_a": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]})";
  ASSERT_TRUE(w->addResult({"calibration", "ferraris", cal, ""}));
  ASSERT_TRUE(w->addResult({"evaluation", "madgwick", "[1.5, 2.25]", "2026-12-12T08:00:00.000Z"}));
  ASSERT_TRUE(w->addNote("bubble level checked"));
  ASSERT_TRUE(w->addNote("bump at 1.2 s", 1.2));
  ASSERT_TRUE(w->setValue("temperature_degC", "22.5"));
  ASSERT_TRUE(w->setValue("device", "NilsPod 0.14.2"));  // replaces
  EXPECT_EQ(w->appendedSamples(), n);
  ASSERT_TRUE(w->close());
  // A closed session is one self-contained file.
  EXPECT_FALSE(std::filesystem::exists(path + "-wal"));

  auto reader = SessionReader::open(path);
  ASSERT_TRUE(reader) << reader.error().message;
  const SessionMeta& m = reader->meta();
  const SessionMeta expected = exampleMeta();
  EXPECT_EQ(m.sensor_id, expected.sensor_id);
  EXPECT_EQ(m.operator_name, expected.operator_name);
  EXPECT_EQ(m.protocol, expected.protocol);
  EXPECT_EQ(m.app_version, GIMBALLAB_VERSION);
  EXPECT_EQ(m.created_utc, expected.created_utc);
  EXPECT_EQ(m.rate_hz, kRate_hz);
  EXPECT_EQ(m.units.acc, "m/s^2");
  EXPECT_EQ(m.units.gyr, "rad/s");
  EXPECT_EQ(m.values.at("device"), "NilsPod 0.14.2");
  EXPECT_EQ(m.values.at("acc_range_g"), "16");
  EXPECT_EQ(m.values.at("unicode"), "Grüße, 18°");
  EXPECT_EQ(m.values.at("temperature_degC"), "22.5");
  EXPECT_EQ(m.values.size(), 4u);
  EXPECT_EQ(reader->status(), SessionStatus::kClosed);
  EXPECT_FALSE(reader->closedUtc().empty());

  ASSERT_EQ(reader->steps().size(), 3u);
  const StepRecord& s0 = reader->steps()[0];
  EXPECT_EQ(s0.step_index, 3);
  EXPECT_EQ(s0.step_id, "x_p");
  EXPECT_EQ(s0.repetition, 1);
  EXPECT_EQ(s0.start_sample, std::optional<std::size_t>(100));
  EXPECT_FALSE(s0.end_sample);
  EXPECT_EQ(s0.start_t_s, std::optional<double>(0.1));
  EXPECT_FALSE(s0.end_t_s);
  EXPECT_EQ(s0.status, StepStatus::kActive);
  EXPECT_FALSE(s0.logged_utc.empty());
  const StepRecord& s1 = reader->steps()[1];
  EXPECT_EQ(s1.end_sample, std::optional<std::size_t>(1100));
  EXPECT_EQ(s1.end_t_s, std::optional<double>(1.1));
  EXPECT_EQ(s1.status, StepStatus::kDone);
  EXPECT_EQ(s1.note, "held 1 s");
  EXPECT_EQ(s1.logged_utc, "2026-12-12T07:09:00.000Z");
  const StepRecord& s2 = reader->steps()[2];
  EXPECT_EQ(s2.step_id, "x_a");
  EXPECT_FALSE(s2.start_sample);
  EXPECT_EQ(s2.status, StepStatus::kSkipped);
  ASSERT_TRUE(reader->lastStep());
  EXPECT_EQ(reader->lastStep()->step_id, "x_a");

  ASSERT_EQ(reader->results().size(), 2u);
  EXPECT_EQ(reader->results()[0].kind, "calibration");
  EXPECT_EQ(reader->results()[0].name, "ferraris");
  EXPECT_EQ(reader->results()[0].json, cal);
  EXPECT_FALSE(reader->results()[0].created_utc.empty());
  EXPECT_EQ(reader->results()[1].json, "[1.5, 2.25]");
  EXPECT_EQ(reader->results()[1].created_utc, "2026-12-12T08:00:00.000Z");

  ASSERT_EQ(reader->notes().size(), 2u);
  EXPECT_EQ(reader->notes()[0].text, "bubble level checked");
  EXPECT_FALSE(reader->notes()[0].t_s);
  EXPECT_EQ(reader->notes()[1].t_s, std::optional<double>(1.2));
  EXPECT_FALSE(reader->notes()[1].created_utc.empty());

  auto count = reader->sampleCount();
  ASSERT_TRUE(count);
  EXPECT_EQ(*count, n);
  auto rec = reader->recording();
  ASSERT_TRUE(rec) << rec.error().message;
  ASSERT_EQ(rec->n(), n);
  EXPECT_EQ(rec->checkConsistent(), "");
  EXPECT_EQ(firstMismatch(*rec, 0, n, kRate_hz), n);
  EXPECT_EQ(rec->format, "session");
  EXPECT_EQ(rec->source_path, path);
  EXPECT_EQ(rec->sensor_id, "6f13");
  EXPECT_EQ(rec->rate_hz, kRate_hz);
  EXPECT_TRUE(rec->units.isSi());
  EXPECT_EQ(rec->metadata.at("protocol"), "ferraris");
  EXPECT_EQ(rec->metadata.at("operator"), "A. Operator");
  EXPECT_EQ(rec->metadata.at("status"), "closed");
  EXPECT_EQ(rec->metadata.at("device"), "NilsPod 0.14.2");
  EXPECT_TRUE(rec->warnings.empty());

  auto loaded = loadSessionRecording(path);
  ASSERT_TRUE(loaded) << loaded.error().message;
  EXPECT_EQ(loaded->n(), n);
  EXPECT_EQ(firstMismatch(*loaded, 0, n, kRate_hz), n);
}

TEST(SessionRoundTrip, SpecialValuesAreStoredBitExactly) {
  ScratchDir dir;
  const std::string path = dir.file("special.gimbal");
  auto w = SessionWriter::create(path, exampleMeta());
  ASSERT_TRUE(w);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const double tiny = std::numeric_limits<double>::denorm_min();
  std::vector<Sample> samples(3);
  samples[0].t_s = -0.0;
  samples[0].acc_m_s2 = {nan, -inf, tiny};
  samples[1].t_s = 0.0;
  samples[1].gyr_rad_s = {-0.0, 1e308, -1e-308};
  samples[2].t_s = 1e-9;
  samples[2].acc_m_s2 = {0.1, 0.2, 0.3};
  ASSERT_TRUE(w->appendSamples(samples));
  ASSERT_TRUE(w->close());
  const Recording rec = readAll(path);
  ASSERT_EQ(rec.n(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_TRUE(test::sameBits(rec.t_s[i], samples[i].t_s)) << i;
    EXPECT_TRUE(test::sameBits(rec.acc_m_s2[i], samples[i].acc_m_s2)) << i;
    EXPECT_TRUE(test::sameBits(rec.gyr_rad_s[i], samples[i].gyr_rad_s)) << i;
  }
  // Tracks that were never given stay absent.
  EXPECT_TRUE(rec.counter.empty());
  EXPECT_TRUE(rec.true_q_ES.empty());
  EXPECT_TRUE(rec.mag_uT.empty());
}

TEST(SessionRoundTrip, SampleSpanAndRecordingChunksGiveTheSameFile) {
  ScratchDir dir;
  const std::size_t n = 1000;
  auto a = SessionWriter::create(dir.file("a.gimbal"), exampleMeta());
  auto b = SessionWriter::create(dir.file("b.gimbal"), exampleMeta());
  ASSERT_TRUE(a && b);
  std::vector<Sample> samples;
  for (std::size_t i = 0; i < n; ++i) samples.push_back(knownSample(i, kRate_hz));
  ASSERT_TRUE(a->appendSamples(samples));
  ASSERT_TRUE(b->appendSamples(knownChunk(0, n, kRate_hz)));
  ASSERT_TRUE(a->close());
  ASSERT_TRUE(b->close());
  const Recording ra = readAll(dir.file("a.gimbal"));
  const Recording rb = readAll(dir.file("b.gimbal"));
  ASSERT_EQ(ra.n(), n);
  ASSERT_EQ(rb.n(), n);
  EXPECT_EQ(firstMismatch(ra, 0, n, kRate_hz), n);
  EXPECT_EQ(firstMismatch(rb, 0, n, kRate_hz), n);
}

// At 1 kHz a block holds the samples of [t0, t0 + 0.2 s): 200 samples. After 500 samples
// (t = 0 ... 0.499 s) two blocks are committed and 100 samples wait in memory.
TEST(SessionCommitPolicy, CommitsEveryBlockOfSampleTime) {
  ScratchDir dir;
  const std::string path = dir.file("policy.gimbal");
  auto w = SessionWriter::create(path, exampleMeta());
  ASSERT_TRUE(w);
  for (std::size_t first = 0; first < 500; first += 10)
    ASSERT_TRUE(w->appendSamples(knownChunk(first, 10, kRate_hz)));
  EXPECT_EQ(w->committedSamples(), 400u);
  EXPECT_EQ(w->appendedSamples(), 500u);
  ASSERT_TRUE(w->lastTime_s());
  EXPECT_EQ(*w->lastTime_s(), 499.0 / kRate_hz);

  auto reader = SessionReader::open(path);  // a second connection, like another process
  ASSERT_TRUE(reader) << reader.error().message;
  EXPECT_EQ(*reader->sampleCount(), 400u);
  EXPECT_EQ(reader->status(), SessionStatus::kOpen);

  ASSERT_TRUE(w->flush());
  EXPECT_EQ(*reader->sampleCount(), 500u);
  EXPECT_EQ(w->committedSamples(), 500u);

  // A step entry commits the buffered samples with it.
  ASSERT_TRUE(w->appendSamples(knownChunk(500, 50, kRate_hz)));
  EXPECT_EQ(*reader->sampleCount(), 500u);
  ASSERT_TRUE(w->logStep({0, "zero", 0, 0, 550, 0.0, 0.55, StepStatus::kDone, "", ""}));
  EXPECT_EQ(*reader->sampleCount(), 550u);
  auto rec = reader->recording();
  ASSERT_TRUE(rec);
  ASSERT_EQ(rec->n(), 550u);
  EXPECT_EQ(firstMismatch(*rec, 0, 550, kRate_hz), 550u);
  ASSERT_EQ(rec->warnings.size(), 1u);  // still open: the samples end where writing stopped
  EXPECT_EQ(rec->warnings[0].kind, WarningKind::Truncated);
  EXPECT_EQ(rec->warnings[0].where.file, reader->path());
}

TEST(SessionCommitPolicy, SampleCountLimitAlsoEndsABlock) {
  ScratchDir dir;
  SessionWriterParams params;
  params.max_block_samples = 64;
  params.durability = Durability::kNormal;
  auto w = SessionWriter::create(dir.file("count.gimbal"), exampleMeta(), params);
  ASSERT_TRUE(w);
  ASSERT_TRUE(w->appendSamples(knownChunk(0, 500, kRate_hz)));
  EXPECT_EQ(w->committedSamples(), 448u);  // 7 full blocks of 64
  ASSERT_TRUE(w->close());
  const Recording rec = readAll(dir.file("count.gimbal"));
  ASSERT_EQ(rec.n(), 500u);
  EXPECT_EQ(firstMismatch(rec, 0, 500, kRate_hz), 500u);
}

TEST(SessionWriterParams, ValidateListsEveryProblem) {
  SessionWriterParams p;
  EXPECT_TRUE(p.validate().empty());
  p.max_block_s = 0.0;
  p.max_block_samples = 0;
  p.busy_timeout_ms = -1;
  EXPECT_EQ(p.validate().size(), 3u);
  p.max_block_s = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(p.validate().size(), 3u);
  ScratchDir dir;
  auto w = SessionWriter::create(dir.file("bad.gimbal"), exampleMeta(), p);
  ASSERT_FALSE(w);
  EXPECT_NE(w.error().message.find("max_block_s"), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(dir.file("bad.gimbal")));
}

TEST(SessionWriterRefuses, BadChunksAsAWholeAndKeepsState) {
  ScratchDir dir;
  const std::string path = dir.file("refuse.gimbal");
  auto w = SessionWriter::create(path, exampleMeta());
  ASSERT_TRUE(w);
  ASSERT_TRUE(w->appendSamples(knownChunk(0, 100, kRate_hz)));

  auto expectRefused = [&](const Recording& chunk, const std::string& words) {
    auto r = w->appendSamples(chunk);
    ASSERT_FALSE(r) << words;
    EXPECT_NE(r.error().message.find(path), std::string::npos) << r.error().message;
    EXPECT_NE(r.error().message.find(words), std::string::npos) << r.error().message;
    EXPECT_EQ(w->appendedSamples(), 100u);
  };
  Recording units = knownChunk(100, 10, kRate_hz);
  units.units.acc = "a.u.";
  expectRefused(units, "units");
  Recording backwards = knownChunk(100, 10, kRate_hz);
  backwards.t_s[5] = 0.01;
  expectRefused(backwards, "chunk sample 5 (session sample 105)");
  Recording before_last = knownChunk(100, 10, kRate_hz);
  before_last.t_s[0] = 0.0;
  expectRefused(before_last, "before the previous sample");
  Recording nan_time = knownChunk(100, 10, kRate_hz);
  nan_time.t_s[9] = std::nan("");
  expectRefused(nan_time, "not finite");
  expectRefused(knownChunk(100, 10, kRate_hz, false), "but the session stores counter");
  Recording extra = knownChunk(100, 10, kRate_hz);
  extra.extra["baro_mbar"] = std::vector<double>(10, 1013.0);
  expectRefused(extra, "baro_mbar");
  Recording ref = knownChunk(100, 10, kRate_hz);
  ref.ref_q_ES.assign(10, Eigen::Quaterniond::Identity());
  expectRefused(ref, "ref_q_ES");
  Recording short_acc = knownChunk(100, 10, kRate_hz);
  short_acc.acc_m_s2.pop_back();
  expectRefused(short_acc, "inconsistent chunk");

  std::vector<Sample> mixed = {knownSample(100, kRate_hz), knownSample(101, kRate_hz)};
  mixed[1].mag_uT.reset();
  auto r = w->appendSamples(mixed);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("sample 1"), std::string::npos) << r.error().message;

  auto bad_step = w->logStep({-1, "x", 0, {}, {}, {}, {}, StepStatus::kDone, "", ""});
  ASSERT_FALSE(bad_step);
  EXPECT_NE(bad_step.error().message.find("step_index"), std::string::npos);
  auto reversed = w->logStep({2, "x", 0, 50, 10, {}, {}, StepStatus::kDone, "", ""});
  ASSERT_FALSE(reversed);
  EXPECT_NE(reversed.error().message.find("end_sample 10"), std::string::npos);
  auto bad_json = w->addResult({"calibration", "ferraris", "{\"K_a\": [1, 2", ""});
  ASSERT_FALSE(bad_json);
  EXPECT_NE(bad_json.error().message.find("calibration/ferraris"), std::string::npos);
  EXPECT_FALSE(w->addResult({"", "x", "{}", ""}));
  EXPECT_FALSE(w->addNote("t", std::numeric_limits<double>::infinity()));
  EXPECT_FALSE(w->setValue("", "v"));

  // Nothing refused reached the file; the good samples are intact.
  ASSERT_TRUE(w->close());
  auto reader = SessionReader::open(path);
  ASSERT_TRUE(reader);
  EXPECT_TRUE(reader->steps().empty());
  EXPECT_TRUE(reader->results().empty());
  EXPECT_TRUE(reader->notes().empty());
  auto rec = reader->recording();
  ASSERT_TRUE(rec);
  ASSERT_EQ(rec->n(), 100u);
  EXPECT_EQ(firstMismatch(*rec, 0, 100, kRate_hz), 100u);

  // After close every call fails.
  auto late = w->appendSamples(knownChunk(100, 1, kRate_hz));
  ASSERT_FALSE(late);
  EXPECT_NE(late.error().message.find("closed"), std::string::npos);
  EXPECT_FALSE(w->flush());
  EXPECT_FALSE(w->addNote("late"));
  EXPECT_FALSE(w->close());
}

TEST(SessionWriterRefuses, OverwritingAnExistingFile) {
  ScratchDir dir;
  const std::string path = dir.file("exists.gimbal");
  {
    auto w = SessionWriter::create(path, exampleMeta());
    ASSERT_TRUE(w);
    ASSERT_TRUE(w->appendSamples(knownChunk(0, 10, kRate_hz)));
    ASSERT_TRUE(w->close());
  }
  auto again = SessionWriter::create(path, exampleMeta());
  ASSERT_FALSE(again);
  EXPECT_NE(again.error().message.find("already exists"), std::string::npos);
  EXPECT_EQ(readAll(path).n(), 10u);  // untouched

  auto no_dir = SessionWriter::create(dir.file("missing/dir/x.gimbal"), exampleMeta());
  ASSERT_FALSE(no_dir);
  EXPECT_NE(no_dir.error().message.find("cannot create"), std::string::npos);

  SessionMeta bad = exampleMeta();
  bad.rate_hz = -1.0;
  auto bad_meta = SessionWriter::create(dir.file("meta.gimbal"), bad);
  ASSERT_FALSE(bad_meta);
  EXPECT_NE(bad_meta.error().message.find("rate_hz"), std::string::npos);
}

TEST(SessionResume, DestroyedWriterKeepsDataAndStaysRecoverable) {
  ScratchDir dir;
  const std::string path = dir.file("resume.gimbal");
  {
    auto w = SessionWriter::create(path, exampleMeta());
    ASSERT_TRUE(w);
    ASSERT_TRUE(w->appendSamples(knownChunk(0, 350, kRate_hz)));
    ASSERT_TRUE(w->logStep({1, "x_p", 0, 0, {}, 0.0, {}, StepStatus::kActive, "", ""}));
    ASSERT_TRUE(w->appendSamples(knownChunk(350, 120, kRate_hz)));
    EXPECT_EQ(w->committedSamples(), 350u);
    // Not closed: the destructor commits the buffered samples but leaves the session open.
  }
  auto reader = SessionReader::open(path);
  ASSERT_TRUE(reader);
  EXPECT_EQ(reader->status(), SessionStatus::kOpen);
  EXPECT_EQ(*reader->sampleCount(), 470u);

  auto w = SessionWriter::openForResume(path);
  ASSERT_TRUE(w) << w.error().message;
  EXPECT_EQ(w->committedSamples(), 470u);
  EXPECT_EQ(w->appendedSamples(), 470u);
  EXPECT_EQ(w->lastTime_s(), std::optional<double>(469.0 / kRate_hz));
  ASSERT_TRUE(w->lastStep());
  EXPECT_EQ(w->lastStep()->step_id, "x_p");
  EXPECT_EQ(w->lastStep()->status, StepStatus::kActive);
  EXPECT_EQ(w->meta().protocol, "ferraris");
  // The resumed writer keeps the session's tracks and time order.
  EXPECT_FALSE(w->appendSamples(knownChunk(470, 10, kRate_hz, false)));
  EXPECT_FALSE(w->appendSamples(knownChunk(400, 10, kRate_hz)));
  ASSERT_TRUE(w->appendSamples(knownChunk(470, 530, kRate_hz)));
  ASSERT_TRUE(w->close());

  auto closed = SessionReader::open(path);
  ASSERT_TRUE(closed);
  EXPECT_EQ(closed->status(), SessionStatus::kClosed);
  auto rec = closed->recording();
  ASSERT_TRUE(rec);
  ASSERT_EQ(rec->n(), 1000u);
  EXPECT_EQ(firstMismatch(*rec, 0, 1000, kRate_hz), 1000u);

  // A closed session can be reopened to add more; it is open again until closed.
  auto more = SessionWriter::openForResume(path);
  ASSERT_TRUE(more);
  ASSERT_TRUE(more->addResult({"evaluation", "vqf", "{}", ""}));
  auto reopened = SessionReader::open(path);
  ASSERT_TRUE(reopened);
  EXPECT_EQ(reopened->status(), SessionStatus::kOpen);
  EXPECT_TRUE(reopened->closedUtc().empty());
  ASSERT_TRUE(more->close());
}

TEST(SessionResume, SecondWriterOnTheSameFileIsDetected) {
  ScratchDir dir;
  const std::string path = dir.file("two.gimbal");
  auto a = SessionWriter::create(path, exampleMeta());
  ASSERT_TRUE(a);
  ASSERT_TRUE(a->appendSamples(knownChunk(0, 100, kRate_hz)));
  ASSERT_TRUE(a->flush());
  auto b = SessionWriter::openForResume(path);
  ASSERT_TRUE(b);
  ASSERT_TRUE(b->appendSamples(knownChunk(100, 50, kRate_hz)));
  ASSERT_TRUE(b->flush());
  ASSERT_TRUE(a->appendSamples(knownChunk(100, 50, kRate_hz)));
  auto clash = a->flush();
  ASSERT_FALSE(clash);
  EXPECT_NE(clash.error().message.find("another writer"), std::string::npos)
      << clash.error().message;
  ASSERT_TRUE(b->close());
  const Recording rec = readAll(path);
  ASSERT_EQ(rec.n(), 150u);
  EXPECT_EQ(firstMismatch(rec, 0, 150, kRate_hz), 150u);
}

// Another connection holds the write lock: commits fail after the busy timeout with a clear
// message, the samples stay buffered, and the next flush after the lock is gone stores them.
TEST(SessionBusy, LockedFileDelaysCommitsWithoutLosingSamples) {
  ScratchDir dir;
  const std::string path = dir.file("busy.gimbal");
  SessionWriterParams params;
  params.busy_timeout_ms = 20;
  auto w = SessionWriter::create(path, exampleMeta(), params);
  ASSERT_TRUE(w);
  ASSERT_TRUE(w->appendSamples(knownChunk(0, 100, kRate_hz)));

  sqlite3* other = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &other), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(other, "BEGIN EXCLUSIVE", nullptr, nullptr, nullptr), SQLITE_OK);
  // 100 + 500 samples: the blocks completed at 200 and 400 cannot be committed.
  auto blocked = w->appendSamples(knownChunk(100, 500, kRate_hz));
  ASSERT_FALSE(blocked);
  EXPECT_NE(blocked.error().message.find(path), std::string::npos) << blocked.error().message;
  EXPECT_NE(blocked.error().message.find("in use by another writer"), std::string::npos)
      << blocked.error().message;
  EXPECT_EQ(w->committedSamples(), 0u);
  EXPECT_EQ(w->appendedSamples(), 600u);
  EXPECT_FALSE(w->flush());
  ASSERT_EQ(sqlite3_exec(other, "COMMIT", nullptr, nullptr, nullptr), SQLITE_OK);
  sqlite3_close(other);

  ASSERT_TRUE(w->flush());
  EXPECT_EQ(w->committedSamples(), 600u);
  ASSERT_TRUE(w->close());
  const Recording rec = readAll(path);
  ASSERT_EQ(rec.n(), 600u);
  EXPECT_EQ(firstMismatch(rec, 0, 600, kRate_hz), 600u);
}

TEST(SessionScan, FindsUnclosedSessionsNewestFirst) {
  ScratchDir dir;
  auto make = [&](const std::string& name, const std::string& created, std::size_t n, bool close) {
    SessionMeta m = exampleMeta();
    m.created_utc = created;
    auto w = SessionWriter::create(dir.file(name), m);
    ASSERT_TRUE(w);
    ASSERT_TRUE(w->appendSamples(knownChunk(0, n, kRate_hz)));
    ASSERT_TRUE(w->logStep({2, "y_p", 0, 0, {}, 0.0, {}, StepStatus::kActive, "", ""}));
    if (close) {
      ASSERT_TRUE(w->close());
    }
  };
  make("closed.gimbal", "2026-12-12T09:00:00.000Z", 100, true);
  make("older.gimbal", "2026-12-11T10:00:00.000Z", 200, false);
  make("newer.gimbal", "2026-12-12T08:00:00.000Z", 300, false);
  {
    std::FILE* f = std::fopen(dir.file("broken.gimbal").c_str(), "wb");
    std::fputs("not a database", f);
    std::fclose(f);
    std::FILE* g = std::fopen(dir.file("notes.txt").c_str(), "wb");
    std::fclose(g);
  }
  auto scan = findIncompleteSessions(dir.dir());
  ASSERT_TRUE(scan) << scan.error().message;
  ASSERT_EQ(scan->incomplete.size(), 2u);
  EXPECT_EQ(scan->incomplete[0].path, dir.file("newer.gimbal"));
  EXPECT_EQ(scan->incomplete[0].n_samples, 300u);
  EXPECT_EQ(scan->incomplete[0].last_t_s, std::optional<double>(299.0 / kRate_hz));
  ASSERT_TRUE(scan->incomplete[0].last_step);
  EXPECT_EQ(scan->incomplete[0].last_step->step_id, "y_p");
  EXPECT_EQ(scan->incomplete[1].path, dir.file("older.gimbal"));
  ASSERT_EQ(scan->warnings.size(), 1u);
  EXPECT_NE(scan->warnings[0].find("broken.gimbal"), std::string::npos);

  auto last = findLastIncompleteSession(dir.dir());
  ASSERT_TRUE(last);
  ASSERT_TRUE(*last);
  EXPECT_EQ((*last)->path, dir.file("newer.gimbal"));

  auto missing = findIncompleteSessions(dir.file("nope"));
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().message.find("nope"), std::string::npos);
}

TEST(SessionTypes, StepStatusTextRoundTrip) {
  for (StepStatus s : {StepStatus::kPending, StepStatus::kActive, StepStatus::kDone,
                       StepStatus::kSkipped, StepStatus::kRedo})
    EXPECT_EQ(parseStepStatus(toString(s)), std::optional<StepStatus>(s));
  EXPECT_FALSE(parseStepStatus("finished"));
  EXPECT_EQ(toString(SessionStatus::kOpen), "open");
  EXPECT_EQ(toString(SessionStatus::kClosed), "closed");
  const std::string now = utcNowIso();
  ASSERT_EQ(now.size(), 24u) << now;
  EXPECT_EQ(now[10], 'T');
  EXPECT_EQ(now.back(), 'Z');
}

}  // namespace
}  // namespace gimballab::core::session
