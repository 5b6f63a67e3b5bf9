#pragma once
// Where tests find the shared real data and the bundled resources (set by ctest).
#include <cstdlib>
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
}  // namespace gimballab::test
