#pragma once
/// \file cli_run.hpp
/// Running a program of the project as a script would: through the shell, standard output
/// captured, standard error kept apart, the exit code (or the signal) reported. One runner for
/// every end-to-end test of the command-line contract and of the GUI binary.
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace gimballab::test {

/// What a run left behind.
struct CliRun {
  int code = -1;           ///< exit code; -1 when the program did not exit normally
  bool signalled = false;  ///< killed by a signal (directly, or as the shell's 128 + signal)
  std::string out;         ///< standard output
  std::string err;         ///< standard error
};

/// The command-line tool under test: $GIMBALLAB_CLI, else gimballab-cli from PATH.
inline std::string cliPath() {
  const char* p = std::getenv("GIMBALLAB_CLI");
  return p ? p : "gimballab-cli";
}

/// `p` single-quoted for the shell.
inline std::string shellQuoted(const std::filesystem::path& p) { return "'" + p.string() + "'"; }

/// Standard error of the last run of runShell() / runCli() in this process.
inline std::string& lastStderr() {
  static std::string err;
  return err;
}

/// Runs `command` through /bin/sh (`command` must not redirect standard error itself).
inline CliRun runShell(const std::string& command) {
  static std::atomic<int> counter{0};
  const std::filesystem::path errPath =
      std::filesystem::temp_directory_path() /
      ("gimballab_run_" + std::to_string(::getpid()) + "_" + std::to_string(counter++) + ".err");
  CliRun r;
  FILE* f = popen((command + " 2>'" + errPath.string() + "'").c_str(), "r");
  if (!f) return r;
  std::array<char, 4096> buf{};
  std::size_t n = 0;
  while ((n = fread(buf.data(), 1, buf.size(), f)) > 0) r.out.append(buf.data(), n);
  const int status = pclose(f);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.signalled = !WIFEXITED(status) || r.code > 128;
  std::ifstream e(errPath);
  std::stringstream s;
  s << e.rdbuf();
  r.err = s.str();
  e.close();
  std::error_code ec;
  std::filesystem::remove(errPath, ec);
  lastStderr() = r.err;
  return r;
}

/// Runs the command-line tool with `args` (shell-quoted by the caller where needed), after an
/// optional `prefix` (e.g. "ulimit -f 10; " or "FOO=1 ").
inline CliRun runCli(const std::string& args, const std::string& prefix = {}) {
  return runShell(prefix + shellQuoted(cliPath()) + " " + args);
}

}  // namespace gimballab::test
