#include "core/resource_paths.hpp"

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <system_error>

// The build tree's folders, set by CMake for this file only (core/CMakeLists.txt). They are
// read only by a program that runFromBuildTree() finds inside the build folder.
#ifndef GIMBALLAB_BUILD_DIR
#define GIMBALLAB_BUILD_DIR ""
#endif
#ifndef GIMBALLAB_SOURCE_DIR
#define GIMBALLAB_SOURCE_DIR ""
#endif

namespace gimballab::core {

namespace fs = std::filesystem;

namespace {

constexpr const char* kAppFolder = "gimballab";

std::string env(const char* name) {
  const char* v = std::getenv(name);
  return v ? std::string(v) : std::string();
}

/// The non-empty parts of a colon-separated list.
std::vector<std::string> splitColons(const std::string& s) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (start <= s.size()) {
    const std::size_t colon = s.find(':', start);
    std::string part =
        s.substr(start, colon == std::string::npos ? std::string::npos : colon - start);
    if (!part.empty()) out.push_back(std::move(part));
    if (colon == std::string::npos) break;
    start = colon + 1;
  }
  return out;
}

/// True when `path` lies inside the folder `dir` (both made absolute and normal first).
bool isInside(const fs::path& path, const fs::path& dir) {
  std::error_code ec;
  const fs::path p = fs::weakly_canonical(path, ec);
  if (ec) return false;
  const fs::path d = fs::weakly_canonical(dir, ec);
  if (ec || d.empty()) return false;
  auto pi = p.begin();
  for (auto di = d.begin(); di != d.end(); ++di, ++pi) {
    if (di->empty()) continue;  // a trailing separator
    if (pi == p.end() || *pi != *di) return false;
  }
  return true;
}

/// <prefix> of the running executable: the folder above the one holding it.
std::optional<fs::path> executablePrefix() {
  const std::string exe = executablePath();
  if (exe.empty()) return std::nullopt;
  return fs::path(exe).parent_path().parent_path();
}

void addUnique(std::vector<std::string>& dirs, std::string dir) {
  if (dir.empty()) return;
  if (std::find(dirs.begin(), dirs.end(), dir) == dirs.end()) dirs.push_back(std::move(dir));
}

}  // namespace

std::string executablePath() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string() : exe.string();
}

std::optional<std::string> installedDataDir() {
  const auto prefix = executablePrefix();
  if (!prefix) return std::nullopt;
  const fs::path dir = *prefix / "share" / kAppFolder;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return std::nullopt;
  return dir.string();
}

bool runFromBuildTree() {
  const std::string build = GIMBALLAB_BUILD_DIR;
  if (build.empty() || installedDataDir()) return false;
  const std::string exe = executablePath();
  return !exe.empty() && isInside(exe, build);
}

std::string userDataDir(std::string_view kind) {
  fs::path base;
  if (const std::string xdg = env("XDG_DATA_HOME"); !xdg.empty())
    base = xdg;
  else if (const std::string home = env("HOME"); !home.empty())
    base = fs::path(home) / ".local" / "share";
  else
    return {};
  return (base / kAppFolder / std::string(kind)).string();
}

std::vector<std::string> dataSearchPath(std::string_view kind) {
  const std::string k(kind);
  std::vector<std::string> dirs;
  addUnique(dirs, userDataDir(kind));
  if (const std::string res = env("GIMBALLAB_RESOURCES"); !res.empty())
    addUnique(dirs, (fs::path(res) / k).string());
  if (const auto installed = installedDataDir())
    addUnique(dirs, (fs::path(*installed) / k).string());
  std::string xdgDirs = env("XDG_DATA_DIRS");
  if (xdgDirs.empty()) xdgDirs = "/usr/local/share:/usr/share";
  for (const std::string& d : splitColons(xdgDirs))
    addUnique(dirs, (fs::path(d) / kAppFolder / k).string());
  if (runFromBuildTree() && *GIMBALLAB_SOURCE_DIR)
    addUnique(dirs, (fs::path(GIMBALLAB_SOURCE_DIR) / "resources" / k).string());
  return dirs;
}

std::optional<std::string> docsDir() {
  std::error_code ec;
  if (const auto prefix = executablePrefix()) {
    const fs::path dir = *prefix / "share" / "doc" / kAppFolder;
    if (fs::is_directory(dir, ec)) return dir.string();
  }
  if (runFromBuildTree() && *GIMBALLAB_SOURCE_DIR) {
    const fs::path dir = fs::path(GIMBALLAB_SOURCE_DIR) / "docs";
    if (fs::is_directory(dir, ec)) return dir.string();
  }
  return std::nullopt;
}

}  // namespace gimballab::core
