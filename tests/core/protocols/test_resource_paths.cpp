// The data search path (core/resource_paths.hpp): user folder, GIMBALLAB_RESOURCES, the
// installed share/gimballab next to the executable, XDG_DATA_DIRS, and the source tree only for
// a build-tree binary. The installed case runs a copy of this test program from a temporary
// prefix (<tmp>/usr/bin with <tmp>/usr/share/gimballab beside it).
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "core/protocols/protocol.hpp"
#include "core/resource_paths.hpp"
#include "test_paths.hpp"

namespace fs = std::filesystem;
using gimballab::core::dataSearchPath;

namespace {

/// Sets an environment variable for one test and puts the old value back afterwards.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const std::string& value) : m_name(name) {
    if (const char* old = std::getenv(name)) m_old = old, m_had = true;
    ::setenv(name, value.c_str(), 1);
  }
  ~ScopedEnv() {
    if (m_had)
      ::setenv(m_name, m_old.c_str(), 1);
    else
      ::unsetenv(m_name);
  }

 private:
  const char* m_name;
  std::string m_old;
  bool m_had = false;
};

std::ptrdiff_t indexOf(const std::vector<std::string>& v, const std::string& s) {
  const auto it = std::find(v.begin(), v.end(), s);
  return it == v.end() ? -1 : it - v.begin();
}

const fs::path kSourceProtocols =
    fs::path(__FILE__).parent_path().parent_path().parent_path().parent_path() / "resources" /
    "protocols";

}  // namespace

TEST(ResourcePaths, OrderUserThenResourcesThenXdgDataDirsThenSourceTree) {
  ScopedEnv home("XDG_DATA_HOME", "/tmp/xdg-home");
  ScopedEnv res("GIMBALLAB_RESOURCES", "/tmp/res");
  ScopedEnv dirs("XDG_DATA_DIRS", "/opt/a/share::/opt/b/share");
  const auto path = dataSearchPath("protocols");
  ASSERT_GE(path.size(), 4u);
  EXPECT_EQ(path[0], "/tmp/xdg-home/gimballab/protocols");
  EXPECT_EQ(path[1], "/tmp/res/protocols");
  const auto a = indexOf(path, "/opt/a/share/gimballab/protocols");
  const auto b = indexOf(path, "/opt/b/share/gimballab/protocols");
  ASSERT_GE(a, 2);
  EXPECT_EQ(b, a + 1);  // the empty entry between them is skipped
  // This test program runs from the build tree, which has no share/gimballab: the source tree
  // comes last.
  EXPECT_FALSE(gimballab::core::installedDataDir().has_value());
  EXPECT_TRUE(gimballab::core::runFromBuildTree());
  EXPECT_EQ(fs::path(path.back()), kSourceProtocols);
}

TEST(ResourcePaths, UserFolderFromHomeAndDefaultDataDirs) {
  ::unsetenv("XDG_DATA_HOME");
  ScopedEnv home("HOME", "/tmp/someone");
  ScopedEnv dirs("XDG_DATA_DIRS", "");
  EXPECT_EQ(gimballab::core::userDataDir("devices"), "/tmp/someone/.local/share/gimballab/devices");
  const auto path = dataSearchPath("devices");
  EXPECT_EQ(path.front(), "/tmp/someone/.local/share/gimballab/devices");
  EXPECT_GE(indexOf(path, "/usr/local/share/gimballab/devices"), 1);
  EXPECT_GT(indexOf(path, "/usr/share/gimballab/devices"),
            indexOf(path, "/usr/local/share/gimballab/devices"));
}

TEST(ResourcePaths, UserProtocolReplacesBundledOneOfTheSameName) {
  const fs::path home = gimballab::test::tempPath("respaths", "xdg");
  fs::create_directories(home / "gimballab" / "protocols");
  std::ifstream in(kSourceProtocols / "ferraris-gimbal.json");
  ASSERT_TRUE(in) << "bundled protocol missing";
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string from = "\"title\": \"";
  const auto at = text.find(from);
  ASSERT_NE(at, std::string::npos);
  text.insert(at + from.size(), "Lab copy: ");
  std::ofstream(home / "gimballab" / "protocols" / "ferraris-gimbal.json") << text;
  ScopedEnv xdg("XDG_DATA_HOME", home.string());
  auto p = gimballab::core::protocols::findProtocol("ferraris-gimbal");
  ASSERT_TRUE(p.has_value()) << p.error().message;
  EXPECT_EQ(p->title.rfind("Lab copy: ", 0), 0u) << p->title;
  EXPECT_EQ(fs::path(p->source_path).parent_path(), home / "gimballab" / "protocols");
  fs::remove_all(home);
}

// Not a test of its own: run by the next test in a copy of this program (hence disabled), it
// writes the search path to the file named by GIMBALLAB_PATHS_OUT.
TEST(ResourcePaths, DISABLED_WritePathForParent) {
  const char* out = std::getenv("GIMBALLAB_PATHS_OUT");
  ASSERT_NE(out, nullptr) << "GIMBALLAB_PATHS_OUT not set";
  std::ofstream f(out);
  f << "installed=" << gimballab::core::installedDataDir().value_or("") << "\n";
  f << "build_tree=" << gimballab::core::runFromBuildTree() << "\n";
  for (const auto& d : dataSearchPath("protocols")) f << d << "\n";
}

TEST(ResourcePaths, InstalledCopyUsesItsPrefixAndNeverTheSourceTree) {
  const fs::path root = gimballab::test::tempPath("respaths", "root");
  fs::create_directories(root / "usr" / "bin");
  fs::create_directories(root / "usr" / "share" / "gimballab" / "protocols");
  const fs::path exe = root / "usr" / "bin" / "copy_of_test";
  fs::copy_file(gimballab::core::executablePath(), exe);
  const fs::path out = root / "paths.txt";
  const std::string cmd = "env -u GIMBALLAB_RESOURCES GIMBALLAB_PATHS_OUT='" + out.string() +
                          "' '" + exe.string() +
                          "' --gtest_also_run_disabled_tests "
                          "--gtest_filter=ResourcePaths.DISABLED_WritePathForParent > /dev/null";
  const int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << cmd;
  std::ifstream in(out);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  ASSERT_GE(lines.size(), 3u);
  const fs::path share = fs::weakly_canonical(root / "usr" / "share" / "gimballab");
  EXPECT_EQ(fs::path(lines[0].substr(10)), share);
  EXPECT_EQ(lines[1], "build_tree=0");
  EXPECT_GE(indexOf(lines, (share / "protocols").string()), 2);
  for (const auto& l : lines) EXPECT_EQ(l.find(kSourceProtocols.string()), std::string::npos) << l;
  fs::remove_all(root);
}
