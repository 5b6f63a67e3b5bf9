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

#include "cli_run.hpp"
#include "test_paths.hpp"

namespace {
using AppRun = gimballab::test::CliRun;

std::string app() {
  const char* p = std::getenv("GIMBALLAB_GUI_APP");
  return p ? p : "gimballab";
}

/// Runs the GUI with `env_prefix` (e.g. "DISPLAY=:9") in an environment without a display.
AppRun run(const std::string& args, const std::string& env_prefix = {}) {
  return gimballab::test::runShell("env -u DISPLAY -u WAYLAND_DISPLAY -u QT_QPA_PLATFORM " + env_prefix + " '" +
                                   app() + "' " + args + " </dev/null");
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
