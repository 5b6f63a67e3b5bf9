#pragma once
// Where tests find their recordings (tests/data, part of the repository; see
// tests/data/README.md) and the bundled resources. ctest sets both folders; a test binary run by
// hand from the repository root finds them through the relative defaults.
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <initializer_list>
#include <string>

namespace gimballab::test {
/// The test-data file `rel` (a path inside tests/data, e.g. "imucal/example_cal.json").
/// The folder is GIMBALLAB_TEST_DATA when set (ctest sets it), else "tests/data".
inline std::string testData(const std::string& rel) {
  const char* d = std::getenv("GIMBALLAB_TEST_DATA");
  return std::string(d ? d : "tests/data") + "/" + rel;
}
/// The old name of testData(), still called by a few tests; remove it with its last caller.
inline std::string sharedData(const std::string& rel) { return testData(rel); }
/// Empty when every listed test-data file exists; otherwise a message naming the first one that
/// does not ("test data not found: <path>"), for the test to skip with instead of failing on
/// a reader error (see GIMBALLAB_SKIP_WITHOUT_TEST_DATA / GIMBALLAB_QSKIP_WITHOUT_TEST_DATA).
inline std::string missingTestData(std::initializer_list<std::string> rels) {
  for (const std::string& rel : rels) {
    const std::string path = testData(rel);
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec))
      return "test data not found: " + path + " (tests/data holds the recordings the tests need)";
  }
  return {};
}
inline std::string resources(const std::string& rel) {
  const char* d = std::getenv("GIMBALLAB_RESOURCES");
  return std::string(d ? d : "resources") + "/" + rel;
}
/// A path in the temporary folder unique to this test process: <tmp>/gimballab_<tag>_<pid>_<name>.
inline std::string tempPath(const std::string& tag, const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          ("gimballab_" + tag + "_" + std::to_string(::getpid()) + "_" + name))
      .string();
}
}  // namespace gimballab::test

/// In a GoogleTest body: skip the test, naming the path, unless all the listed test-data files
/// exist, e.g. GIMBALLAB_SKIP_WITHOUT_TEST_DATA("imucal/example_cal.json").
#define GIMBALLAB_SKIP_WITHOUT_TEST_DATA(...)                                                 \
  do {                                                                                        \
    const std::string gimballab_missing_ = ::gimballab::test::missingTestData({__VA_ARGS__}); \
    if (!gimballab_missing_.empty()) GTEST_SKIP() << gimballab_missing_;                      \
  } while (false)

/// The same in a QtTest slot (QSKIP with the path).
#define GIMBALLAB_QSKIP_WITHOUT_TEST_DATA(...)                                                \
  do {                                                                                        \
    const std::string gimballab_missing_ = ::gimballab::test::missingTestData({__VA_ARGS__}); \
    if (!gimballab_missing_.empty()) QSKIP(gimballab_missing_.c_str());                       \
  } while (false)
