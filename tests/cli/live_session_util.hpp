#pragma once
/// \file live_session_util.hpp
/// What the fault tests of live sessions share: the command-line tool started as a child
/// process (output into files, optionally under a file-size limit), waiting for it with a
/// time limit, a free UDP port, a temporary folder, and reading a session file back (samples
/// stored, their hash, PRAGMA integrity_check).
#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <signal.h>
#include <sqlite3.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "core/session/session_reader.hpp"
#include "test_paths.hpp"

namespace gimballab::test::live {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

inline std::string cli() {
  const char* p = std::getenv("GIMBALLAB_CLI");
  return p ? p : "gimballab-cli";
}

inline std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// A fresh folder under the tests' temporary root, removed (made writable first) at the end.
struct Dir {
  fs::path path;
  Dir(const std::string& group, const std::string& name) : path(gimballab::test::tempPath(group, name)) {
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

inline int freeUdpPort() {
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

/// Starts the CLI with `args` (stdout and stderr into files of `logs`), optionally under a
/// file-size limit with SIGXFSZ ignored (writes past it fail with EFBIG, as on a full disk).
inline pid_t spawn(const std::vector<std::string>& args, const fs::path& logs, std::size_t fsize_limit = 0) {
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
inline int waitFor(pid_t pid, std::chrono::milliseconds limit) {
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

inline std::string integrityCheck(const std::string& path) {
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
inline std::uint64_t samplesHash(const gimballab::core::Recording& r, std::size_t n) {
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

inline std::size_t storedSamples(const std::string& path) {
  auto reader = gimballab::core::session::SessionReader::open(path);
  if (!reader) return 0;
  auto n = reader->sampleCount();
  return n ? *n : 0;
}

inline std::string sessionFileIn(const fs::path& dir) {
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.path().extension() == ".gimbal") return e.path().string();
  return {};
}

}  // namespace gimballab::test::live
