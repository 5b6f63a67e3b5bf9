// The gimballab GUI on a machine without a display: --help and --version are answered, and a
// start without a display says on stderr how to run without one (exit 1), never an abort.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include "test_paths.hpp"

namespace {
struct AppRun {
  int code = -1;
  bool signalled = false;
  std::string out, err;
};

std::string app() {
  const char* p = std::getenv("GIMBALLAB_GUI_APP");
  return p ? p : "gimballab";
}

/// Runs the GUI with `env_prefix` (e.g. "DISPLAY=:9") in an environment without a display.
AppRun run(const std::string& args, const std::string& env_prefix = {}) {
  AppRun r;
  const std::string err_path = gimballab::test::tempPath("gui_headless", "stderr");
  const std::string cmd = "env -u DISPLAY -u WAYLAND_DISPLAY -u QT_QPA_PLATFORM " + env_prefix +
                          " '" + app() + "' " + args + " 2>'" + err_path + "' </dev/null";
  FILE* f = popen(cmd.c_str(), "r");
  if (!f) return r;
  std::array<char, 4096> buf{};
  std::size_t n = 0;
  while ((n = fread(buf.data(), 1, buf.size(), f)) > 0) r.out.append(buf.data(), n);
  const int status = pclose(f);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  // A shell reports a child killed by a signal as 128 + signal.
  r.signalled = !WIFEXITED(status) || r.code > 128;
  std::ifstream e(err_path);
  std::stringstream s;
  s << e.rdbuf();
  r.err = s.str();
  std::remove(err_path.c_str());
  return r;
}

std::size_t lines(const std::string& s) {
  std::size_t n = 0;
  for (char c : s) n += c == '\n';
  return n;
}
}  // namespace

TEST(GuiWithoutDisplay, HelpIsPrinted) {
  for (const char* flag : {"--help", "-h"}) {
    const AppRun r = run(flag);
    EXPECT_EQ(r.code, 0) << flag << "\n" << r.err;
    EXPECT_FALSE(r.signalled);
    EXPECT_NE(r.out.find("Usage:"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("Lab assistant for IMU sessions on a 3-axis gimbal"), std::string::npos)
        << r.out;
    for (const char* opt :
         {"--mode <mode>", "--protocol <name>", "--screenshot <out.png>", "--quit-when-done",
          "--sensor <id>", "--seed <n>", "--version", "[FILE]"})
      EXPECT_NE(r.out.find(opt), std::string::npos) << opt << " missing from\n" << r.out;
    EXPECT_EQ(r.err.find("platform plugin"), std::string::npos) << r.err;
  }
}

TEST(GuiWithoutDisplay, VersionIsPrinted) {
  const AppRun r = run("--version");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.out, std::string("GimbalLab ") + GIMBALLAB_VERSION + "\n");
}

TEST(GuiWithoutDisplay, StartingSaysHowToRunWithoutADisplay) {
  for (const char* args : {"", "--mode guided --protocol ferraris-gimbal"}) {
    const AppRun r = run(args);
    EXPECT_EQ(r.code, 1) << args << "\n" << r.err;
    EXPECT_FALSE(r.signalled) << r.err;
    EXPECT_EQ(lines(r.err), 1u) << r.err;
    EXPECT_EQ(r.err.rfind("error: no display found", 0), 0u) << r.err;
    EXPECT_NE(r.err.find("QT_QPA_PLATFORM=offscreen"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("xvfb-run"), std::string::npos) << r.err;
    EXPECT_TRUE(r.out.empty()) << r.out;
  }
}

// DISPLAY names an X server that does not exist: Qt's platform plugin fails; the app says why
// and how to run without a display, with exit status 1 (no abort, no core dump).
TEST(GuiWithoutDisplay, AnUnreachableDisplayIsAnErrorNotAnAbort) {
  const AppRun r = run("", "DISPLAY=:93517");
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_FALSE(r.signalled) << r.err;
  EXPECT_NE(r.err.find("error: the GUI could not start"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("QT_QPA_PLATFORM=offscreen"), std::string::npos) << r.err;
}

// Qt's offscreen platform has no OpenGL: a guided session there would crash when Qt composes
// the 3D view; the app refuses with a message instead (a screenshot is still allowed).
TEST(GuiWithoutDisplay, OffscreenRefusesAnythingButAScreenshot) {
  const AppRun r = run("--mode guided --protocol ferraris-gimbal --start --quit-when-done", "QT_QPA_PLATFORM=offscreen");
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_FALSE(r.signalled) << r.err;
  EXPECT_NE(r.err.find("error: the offscreen platform cannot show the 3D views"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("xvfb-run"), std::string::npos) << r.err;
}
