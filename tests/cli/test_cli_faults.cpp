// Faults of a live session at the command line: `session run --source udp:PORT` fed by a
// sender on 127.0.0.1 and killed with SIGKILL at 20 random moments, each time continued with
// `session resume`: no committed sample is lost and PRAGMA integrity_check says ok every time;
// the disk full during a session (a file-size limit, SIGXFSZ ignored) stops it with a clear
// message and a session file that still opens and resumes; a read-only session folder is
// refused before the session starts.
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <signal.h>
#include <sqlite3.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "core/session/session_reader.hpp"
#include "test_paths.hpp"

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

std::string cli() {
  const char* p = std::getenv("GIMBALLAB_CLI");
  return p ? p : "gimballab-cli";
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

struct Dir {
  fs::path path;
  explicit Dir(const std::string& name) : path(gimballab::test::tempPath("cli_faults", name)) {
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~Dir() {
    std::error_code ec;
    fs::permissions(path, fs::perms::owner_all, fs::perm_options::add, ec);
    for (auto it = fs::recursive_directory_iterator(path, ec); !ec && it != fs::recursive_directory_iterator();
         it.increment(ec))
      fs::permissions(it->path(), fs::perms::owner_all, fs::perm_options::add, ec);
    fs::remove_all(path, ec);
  }
};

int freeUdpPort() {
  const int s = socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  bind(s, reinterpret_cast<sockaddr*>(&a), sizeof a);
  socklen_t len = sizeof a;
  getsockname(s, reinterpret_cast<sockaddr*>(&a), &len);
  close(s);
  return ntohs(a.sin_port);
}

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

/// Starts the CLI with `args` (stdout and stderr into files of `logs`), optionally under a
/// file-size limit with SIGXFSZ ignored (writes past it fail with EFBIG, as on a full disk).
pid_t spawn(const std::vector<std::string>& args, const fs::path& logs, std::size_t fsize_limit = 0) {
  const pid_t pid = fork();
  if (pid != 0) return pid;
  const int out = open((logs.string() + ".out").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  const int err = open((logs.string() + ".err").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  dup2(out, 1);
  dup2(err, 2);
  if (fsize_limit > 0) {
    signal(SIGXFSZ, SIG_IGN);
    const rlimit lim{fsize_limit, fsize_limit};
    setrlimit(RLIMIT_FSIZE, &lim);
  }
  std::vector<char*> argv;
  std::string exe = cli();
  argv.push_back(exe.data());
  std::vector<std::string> copy = args;
  for (auto& a : copy) argv.push_back(a.data());
  argv.push_back(nullptr);
  execv(exe.c_str(), argv.data());
  _exit(127);
}

/// Exit code of `pid` (128 + signal when killed), waiting at most `limit`; -1 on time-out.
int waitFor(pid_t pid, std::chrono::milliseconds limit) {
  const auto end = Clock::now() + limit;
  int status = 0;
  while (Clock::now() < end) {
    if (waitpid(pid, &status, WNOHANG) == pid)
      return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  kill(pid, SIGKILL);
  waitpid(pid, &status, 0);
  return -1;
}

std::string integrityCheck(const std::string& path) {
  sqlite3* db = nullptr;
  std::string result = "cannot open";
  if (sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr) == SQLITE_OK) {
    sqlite3_stmt* st = nullptr;
    if (sqlite3_prepare_v2(db, "PRAGMA integrity_check", -1, &st, nullptr) == SQLITE_OK) {
      result.clear();
      while (sqlite3_step(st) == SQLITE_ROW)
        result += (result.empty() ? "" : "; ") + std::string(reinterpret_cast<const char*>(sqlite3_column_text(st, 0)));
    }
    sqlite3_finalize(st);
  }
  sqlite3_close_v2(db);
  return result;
}

/// FNV-1a over the bits of the first n samples (time, acc, gyr).
std::uint64_t samplesHash(const gimballab::core::Recording& r, std::size_t n) {
  std::uint64_t h = 1469598103934665603ull;
  const auto mixIn = [&h](double v) {
    std::uint64_t bits = 0;
    std::memcpy(&bits, &v, sizeof bits);
    for (int b = 0; b < 8; ++b) {
      h ^= (bits >> (8 * b)) & 0xff;
      h *= 1099511628211ull;
    }
  };
  for (std::size_t i = 0; i < n && i < r.n(); ++i) {
    mixIn(r.t_s[i]);
    for (int k = 0; k < 3; ++k) {
      mixIn(r.acc_m_s2[i][k]);
      mixIn(r.gyr_rad_s[i][k]);
    }
  }
  return h;
}

std::size_t storedSamples(const std::string& path) {
  auto reader = gimballab::core::session::SessionReader::open(path);
  if (!reader) return 0;
  auto n = reader->sampleCount();
  return n ? *n : 0;
}

std::string sessionFileIn(const fs::path& dir) {
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.path().extension() == ".gimbal") return e.path().string();
  return {};
}

}  // namespace

TEST(CliFaults, TwentyKillsOfALiveUdpSessionLoseNoCommittedSample) {
  Dir d("kills");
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
  Dir d("full");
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
  Dir d("readonly");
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
