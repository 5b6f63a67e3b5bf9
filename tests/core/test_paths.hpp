#pragma once
// Where tests find the shared real data and the bundled resources (set by ctest).
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>

namespace gimballab::test {
inline std::string sharedData(const std::string& rel) {
  const char* d = std::getenv("GIMBALLAB_SHARED_DATA");
  return std::string(d ? d : "../shared/data") + "/" + rel;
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
