// Faults of a live session at the command line: `session run --source udp:PORT` fed by a
// sender on 127.0.0.1 and killed with SIGKILL at 20 random moments, each time continued with
// `session resume`: no committed sample is lost and PRAGMA integrity_check says ok every time;
// the disk full during a session (a file-size limit, SIGXFSZ ignored) stops it with a clear
// message and a session file that still opens and resumes; a read-only session folder is
// refused before the session starts.
#include <gtest/gtest.h>

#include <sys/socket.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "live_session_util.hpp"

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

using namespace gimballab::test::live;

/// The temporary folder of one test here.
struct FaultDir : Dir {
  explicit FaultDir(const std::string& name) : Dir("cli_faults", name) {}
};

/// A device on 127.0.0.1 sending device lines (t_ms, acc in g, gyr in deg/s) of a sensor held
/// still at 102.4 Hz, `per_datagram` lines every `period`, until stopped. Sample i is a fixed
/// function of i, so every stored sample is distinct; the first step of a protocol never ends.
class Sender {
 public:
  Sender(int port, int per_datagram, std::chrono::microseconds period)
      : m_thread([this, port, per_datagram, period] { run(port, per_datagram, period); }) {}
  ~Sender() {
    m_stop = true;
    m_thread.join();
  }
  std::size_t sent() const { return m_sent; }

 private:
  void run(int port, int per_datagram, std::chrono::microseconds period) {
    const int s = socket(AF_INET, SOCK_DGRAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    a.sin_port = htons(static_cast<std::uint16_t>(port));
    std::string lines;
    char buf[160];
    auto next = Clock::now();
    for (std::size_t i = 0; !m_stop;) {
      lines.clear();
      for (int k = 0; k < per_datagram; ++k, ++i) {
        const double w = static_cast<double>(i % 101) * 1e-4;
        std::snprintf(buf, sizeof buf, "%.3f,%.6f,%.6f,%.6f,%.5f,%.5f,%.5f\n", static_cast<double>(i) * 1000.0 / 102.4,
                      w, -w, 1.0 - w, 0.01 + w, 0.02 - w, -0.01 + w);
        lines += buf;
      }
      sendto(s, lines.data(), lines.size(), 0, reinterpret_cast<sockaddr*>(&a), sizeof a);
      m_sent = i;
      next += period;
      std::this_thread::sleep_until(next);
    }
    close(s);
  }
  std::atomic<bool> m_stop{false};
  std::atomic<std::size_t> m_sent{0};
  std::thread m_thread;
};

}  // namespace

TEST(CliFaults, TwentyKillsOfALiveUdpSessionLoseNoCommittedSample) {
  FaultDir d("kills");
  const int port = freeUdpPort();
  const fs::path sessions = d.path / "sessions";
  Sender sender(port, 10, std::chrono::microseconds(10000));  // 1000 samples/s, ~10x real time
  std::mt19937 rng(1512);
  std::uniform_int_distribution<int> when_ms(30, 1200);
  struct Checkpoint {
    std::size_t n;
    std::uint64_t hash;
  };
  std::vector<Checkpoint> checkpoints;
  std::string path;
  std::size_t lost = 0, integrity_failures = 0;
  const auto t0 = Clock::now();
  constexpr int kKills = 20;
  for (int round = 0; round < kKills; ++round) {
    const std::vector<std::string> args =
        round == 0 ? std::vector<std::string>{"session", "run", "--protocol", "ferraris-gimbal", "--source",
                                              "udp:" + std::to_string(port), "--quiet", "--session-dir",
                                              sessions.string(), "--store", (d.path / "store").string()}
                   : std::vector<std::string>{"session", "resume", path, "--source", "udp:" + std::to_string(port),
                                              "--quiet"};
    const pid_t pid = spawn(args, d.path / ("round" + std::to_string(round)));
    ASSERT_GT(pid, 0);
    if (round == 0) {  // the first kill comes after the file holds samples
      const auto end = Clock::now() + std::chrono::seconds(10);
      while (Clock::now() < end && (path.empty() || storedSamples(path) == 0)) {
        path = sessionFileIn(sessions);
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
      ASSERT_FALSE(path.empty()) << slurp(d.path / "round0.err");
    }
    // A random moment: also while the process starts, opens the file or commits a block.
    const auto kill_at = Clock::now() + std::chrono::milliseconds(when_ms(rng));
    std::size_t seen = 0;
    while (Clock::now() < kill_at) {
      seen = std::max(seen, storedSamples(path));
      std::this_thread::sleep_for(std::chrono::milliseconds(15));
    }
    kill(pid, SIGKILL);
    const int code = waitFor(pid, std::chrono::seconds(5));
    EXPECT_EQ(code, 128 + SIGKILL) << "round " << round << " ended by itself: "
                                   << slurp(d.path / ("round" + std::to_string(round) + ".err"));
    auto reader = gimballab::core::session::SessionReader::open(path);
    ASSERT_TRUE(reader.has_value()) << "round " << round << ": " << reader.error().message;
    EXPECT_EQ(reader->status(), gimballab::core::session::SessionStatus::kOpen);
    auto rec = reader->recording();
    ASSERT_TRUE(rec.has_value()) << rec.error().message;
    if (rec->n() < seen) lost += seen - rec->n();
    EXPECT_GE(rec->n(), seen) << "round " << round << ": committed samples lost";
    const std::string integrity = integrityCheck(path);
    if (integrity != "ok") ++integrity_failures;
    EXPECT_EQ(integrity, "ok") << "round " << round;
    checkpoints.push_back({rec->n(), samplesHash(*rec, rec->n())});
  }
  const double seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  // Every sample stored after any of the kills is still there, bit for bit, at the end.
  auto final_rec = gimballab::core::session::loadSessionRecording(path);
  ASSERT_TRUE(final_rec.has_value()) << final_rec.error().message;
  std::size_t changed = 0;
  for (const auto& c : checkpoints)
    if (final_rec->n() < c.n || samplesHash(*final_rec, c.n) != c.hash) ++changed;
  EXPECT_EQ(changed, 0u);
  EXPECT_GT(checkpoints.back().n, checkpoints.front().n) << "the resumed runs stored nothing";
  std::printf("[ measured ] %d SIGKILLs of a live UDP session (each resumed) in %.1f s: %zu samples stored "
              "of %zu sent, committed samples lost %zu, integrity_check failures %zu, checkpoints changed %zu\n",
              kKills, seconds, final_rec->n(), sender.sent(), lost, integrity_failures, changed);
}

TEST(CliFaults, FullDiskStopsTheSessionWithAClearMessageAndTheFileStillOpens) {
  FaultDir d("full");
  const int port = freeUdpPort();
  const fs::path sessions = d.path / "sessions";
  std::string err;
  {
    Sender sender(port, 20, std::chrono::microseconds(5000));  // 4000 samples/s
    const auto t0 = Clock::now();
    const pid_t pid = spawn({"session", "run", "--protocol", "ferraris-gimbal", "--source", "udp:" + std::to_string(port),
                             "--quiet", "--timeout-s", "60", "--session-dir", sessions.string(), "--store",
                             (d.path / "store").string()},
                            d.path / "full", 384u << 10);
    const int code = waitFor(pid, std::chrono::seconds(60));
    const double seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    err = slurp(d.path / "full.err");
    EXPECT_EQ(code, 1) << err;
    std::printf("[ measured ] file-size limit 384 KiB: the session stopped after %.1f s with: %s", seconds, err.c_str());
  }
  const std::string path = sessionFileIn(sessions);
  ASSERT_FALSE(path.empty());
  // One line on stderr naming the file, what happened and how to go on.
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
  EXPECT_EQ(err.rfind("error: " + path, 0), 0u) << err;
  EXPECT_NE(err.find("the file size limit of 393216 bytes is reached"), std::string::npos) << err;
  EXPECT_NE(err.find("session resume"), std::string::npos) << err;
  // The file opens, is intact, holds samples and is recoverable.
  auto reader = gimballab::core::session::SessionReader::open(path);
  ASSERT_TRUE(reader.has_value()) << reader.error().message;
  const std::size_t stored = storedSamples(path);
  EXPECT_GT(stored, 0u);
  EXPECT_EQ(integrityCheck(path), "ok");
  EXPECT_EQ(reader->status(), gimballab::core::session::SessionStatus::kOpen);
  // With room again, the session continues where it stopped.
  {
    Sender sender(port, 10, std::chrono::microseconds(10000));
    const pid_t pid =
        spawn({"session", "resume", path, "--source", "udp:" + std::to_string(port), "--quiet", "--timeout-s", "1.5"},
              d.path / "resume");
    EXPECT_EQ(waitFor(pid, std::chrono::seconds(20)), 1) << slurp(d.path / "resume.err");  // time limit
  }
  EXPECT_GT(storedSamples(path), stored);
  EXPECT_EQ(integrityCheck(path), "ok");
}

TEST(CliFaults, ReadOnlySessionFolderIsRefusedBeforeTheSessionStarts) {
  FaultDir d("readonly");
  const fs::path ro = d.path / "ro";
  fs::create_directories(ro);
  const auto rx = fs::perms::owner_read | fs::perms::owner_exec | fs::perms::group_read | fs::perms::group_exec |
                  fs::perms::others_read | fs::perms::others_exec;
  fs::permissions(d.path, rx | fs::perms::owner_write);
  fs::permissions(ro, rx);
  // Root may write anywhere: the CLI runs as an unprivileged user then (setpriv, util-linux).
  const std::string as_user = geteuid() == 0 ? "setpriv --reuid=65534 --regid=65534 --clear-groups " : "";
  const int port = freeUdpPort();
  for (const fs::path& folder : {ro, ro / "new"}) {
    const auto t0 = Clock::now();
    const std::string errFile = (d.path / "err.txt").string();
    const std::string cmd = as_user + "'" + cli() + "' session run --protocol ferraris-gimbal --source udp:" +
                            std::to_string(port) + " --quiet --timeout-s 20 --session-dir '" + folder.string() +
                            "' --store '" + (d.path / "store").string() + "' >/dev/null 2>'" + errFile + "'";
    const int status = std::system(cmd.c_str());
    const double seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    const std::string err = slurp(errFile);
    fs::remove(errFile);
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 1) << err;
    EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
    EXPECT_EQ(err.rfind("error: ", 0), 0u) << err;
    EXPECT_NE(err.find(folder.string()), std::string::npos) << err;
    EXPECT_NE(err.find("Permission denied"), std::string::npos) << err;
    // Before the session starts: no waiting for the device's data (none is sent here).
    EXPECT_LT(seconds, 5.0) << err;
    std::printf("[ measured ] read-only session folder refused in %.2f s: %s", seconds, err.c_str());
  }
  EXPECT_TRUE(fs::is_empty(ro));
}
