// Session store crash safety: a writer process is killed with SIGKILL while it records; the
// file must open, hold every committed sample bit for bit, show the session as recoverable,
// and accept further samples after resume. Repeated over several kill / resume rounds.
#include "core/session/session_reader.hpp"
#include "core/session/session_scan.hpp"
#include "core/session/session_writer.hpp"
#include "session_test_util.hpp"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <thread>

namespace gimballab::core::session {
namespace {

using test::firstMismatch;
using test::knownChunk;
using test::ScratchDir;

constexpr double kRate_hz = 1000.0;
constexpr std::size_t kChunk = 25;  // samples per append, 25 ms of sample time

/// Body of the writer process: records the known sequence until it is killed. Never returns.
/// After every append it writes appendedSamples() to `report_fd`. Exit codes tell the parent
/// what went wrong if it stops by itself.
[[noreturn]] void recordUntilKilled(const std::string& path, bool resume, int report_fd) {
  SessionWriterParams params;  // default durability and block length, as the app uses them
  auto writer = resume ? SessionWriter::openForResume(path, params) : [&] {
    SessionMeta meta;
    meta.sensor_id = "crash";
    meta.protocol = "ferraris";
    meta.rate_hz = kRate_hz;
    return SessionWriter::create(path, meta, params);
  }();
  if (!writer) _exit(10);
  std::size_t next = writer->appendedSamples();
  const StepRecord step{static_cast<int>(next / 1000), "step", 0, next, {}, {}, {},
                        StepStatus::kActive,           "",     ""};
  if (!writer->logStep(step)) _exit(11);
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (std::chrono::steady_clock::now() < give_up) {
    if (!writer->appendSamples(knownChunk(next, kChunk, kRate_hz))) _exit(12);
    next += kChunk;
    const std::uint64_t appended = writer->appendedSamples();
    if (::write(report_fd, &appended, sizeof appended) != sizeof appended) _exit(14);
    // About 10x real time: a block (200 samples) is committed every ~20 ms of wall time.
    std::this_thread::sleep_for(std::chrono::microseconds(2500));
  }
  _exit(13);  // never killed
}

/// Polls the file with a reader until it holds at least `target` samples; returns the last
/// count seen (0 on timeout).
std::size_t waitForSamples(const std::string& path, std::size_t target, pid_t child) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  std::size_t seen = 0;
  while (std::chrono::steady_clock::now() < deadline) {
    int status = 0;
    if (waitpid(child, &status, WNOHANG) == child) {
      ADD_FAILURE() << "writer process ended by itself, exit code "
                    << (WIFEXITED(status) ? WEXITSTATUS(status) : -1);
      return 0;
    }
    if (auto reader = SessionReader::open(path)) {
      if (auto n = reader->sampleCount()) seen = std::max(seen, *n);
    }
    if (seen >= target) return seen;
    std::this_thread::sleep_for(std::chrono::milliseconds(3));
  }
  ADD_FAILURE() << "writer process committed only " << seen << " samples in time";
  return 0;
}

TEST(SessionCrash, KilledWriterLosesNoCommittedSampleAndResumes) {
  ScratchDir dir;
  const std::string path = dir.file("crash.gimbal");
  std::size_t total = 0;
  constexpr int kRounds = 3;
  for (int round = 0; round < kRounds; ++round) {
    int report[2];
    ASSERT_EQ(::pipe(report), 0);
    // No connection is open in this process while forking.
    const pid_t child = fork();
    ASSERT_GE(child, 0) << "fork failed";
    if (child == 0) {
      ::close(report[0]);
      recordUntilKilled(path, round > 0, report[1]);
    }
    ::close(report[1]);

    // Wait for at least ~1000 new samples (five blocks) from this round, then kill at once.
    const std::size_t observed = waitForSamples(path, total + 1000, child);
    // The poll sees data right after a commit; wait a little so that the kill lands at
    // different points of the ~20 ms block cycle (mid-block, mid-commit, ...).
    constexpr int kDelay_ms[kRounds] = {7, 16, 33};
    std::this_thread::sleep_for(std::chrono::milliseconds(kDelay_ms[round]));
    ASSERT_EQ(kill(child, SIGKILL), 0);
    int status = 0;
    ASSERT_EQ(waitpid(child, &status, 0), child);
    ASSERT_GT(observed, 0u);
    ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL) << "round " << round;
    // The last count the writer reported before it died (the pipe keeps what was written).
    std::uint64_t reported = 0, value = 0;
    while (::read(report[0], &value, sizeof value) == sizeof value) reported = value;
    ::close(report[0]);
    ASSERT_GT(reported, 0u);

    auto reader = SessionReader::open(path);
    ASSERT_TRUE(reader) << "round " << round << ": " << reader.error().message;
    EXPECT_EQ(reader->status(), SessionStatus::kOpen) << "round " << round;
    auto rec = reader->recording();
    ASSERT_TRUE(rec) << rec.error().message;
    const std::size_t n = rec->n();
    EXPECT_GE(n, observed) << "round " << round << ": committed samples were lost";
    EXPECT_GE(n, total + 1000);
    // Only the open block was lost: a block holds at most 200 samples (0.2 s at 1 kHz), and
    // at most one more chunk can have been appended (and committed) after the last report.
    EXPECT_LE(reported, n + 200) << "round " << round << ": more than one block lost";
    EXPECT_LE(n, reported + kChunk) << "round " << round;
    ASSERT_EQ(rec->counter.size(), n);
    ASSERT_EQ(rec->true_q_ES.size(), n);
    EXPECT_EQ(firstMismatch(*rec, 0, n, kRate_hz), n) << "round " << round;
    ASSERT_TRUE(reader->lastStep());
    EXPECT_EQ(reader->lastStep()->start_sample, std::optional<std::size_t>(total));
    EXPECT_EQ(reader->lastStep()->status, StepStatus::kActive);

    auto last = findLastIncompleteSession(dir.dir());
    ASSERT_TRUE(last) << last.error().message;
    ASSERT_TRUE(*last) << "the interrupted session is not offered for recovery";
    EXPECT_EQ((*last)->path, path);
    EXPECT_EQ((*last)->n_samples, n);
    total = n;
  }

  // Resume in this process, continue the sequence, close.
  {
    auto writer = SessionWriter::openForResume(path);
    ASSERT_TRUE(writer) << writer.error().message;
    ASSERT_EQ(writer->committedSamples(), total);
    ASSERT_TRUE(writer->lastTime_s());
    EXPECT_TRUE(test::sameBits(*writer->lastTime_s(), static_cast<double>(total - 1) / kRate_hz));
    ASSERT_TRUE(writer->appendSamples(knownChunk(total, 777, kRate_hz)));
    ASSERT_TRUE(writer->close());
  }
  auto reader = SessionReader::open(path);
  ASSERT_TRUE(reader);
  EXPECT_EQ(reader->status(), SessionStatus::kClosed);
  auto rec = reader->recording();
  ASSERT_TRUE(rec);
  ASSERT_EQ(rec->n(), total + 777);
  EXPECT_EQ(firstMismatch(*rec, 0, rec->n(), kRate_hz), rec->n());
  EXPECT_EQ(reader->steps().size(), static_cast<std::size_t>(kRounds));
  auto scan = findIncompleteSessions(dir.dir());
  ASSERT_TRUE(scan);
  EXPECT_TRUE(scan->incomplete.empty());
}

}  // namespace
}  // namespace gimballab::core::session
