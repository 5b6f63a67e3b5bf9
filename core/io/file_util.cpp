#include "core/io/file_util.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>

#include <sys/stat.h>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace gimballab::core::io {

namespace {
struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};
using FilePtr = std::unique_ptr<std::FILE, FileCloser>;

std::string sysError() { return std::strerror(errno); }
}  // namespace

Result<std::string> readFilePrefix(const std::string& path, std::size_t max_bytes) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    return fail(ErrorKind::Io, path + ": is a directory, not a file", {path});
  FilePtr f(std::fopen(path.c_str(), "rb"));
  if (!f) return fail(ErrorKind::Io, path + ": cannot open (" + sysError() + ")", {path});
  std::string out;
  std::size_t chunk = 1 << 20;
  while (out.size() < max_bytes) {
    const std::size_t want = std::min(chunk, max_bytes - out.size());
    const std::size_t old = out.size();
    out.resize(old + want);
    const std::size_t got = std::fread(out.data() + old, 1, want, f.get());
    out.resize(old + got);
    if (got < want) {
      if (std::ferror(f.get()))
        return fail(ErrorKind::Io, path + ": read error (" + sysError() + ")", {path});
      break;
    }
  }
  return out;
}

Result<std::string> readFileText(const std::string& path) {
  auto size = fileSize(path);
  if (!size) return std::unexpected(size.error());
  if (auto dense = checkNotSparse(path, *size); !dense) return std::unexpected(dense.error());
  // Reserve the known size, then read until EOF (the file may grow or shrink meanwhile).
  return readFilePrefix(path, static_cast<std::size_t>(-1));
}

Result<std::uint64_t> fileSize(const std::string& path) {
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(status))
    return fail(ErrorKind::Io, path + ": file not found", {path});
  if (std::filesystem::is_directory(status))
    return fail(ErrorKind::Io, path + ": is a directory, not a file", {path});
  const auto size = std::filesystem::file_size(path, ec);
  if (ec)
    return fail(ErrorKind::Io, path + ": cannot get the file size (" + ec.message() + ")", {path});
  return static_cast<std::uint64_t>(size);
}

Result<void> checkNotSparse(const std::string& path, std::uint64_t size) {
  constexpr std::uint64_t kSmall = std::uint64_t{64} << 20;
  if (size < kSmall) return {};
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return {};
  const auto stored = static_cast<std::uint64_t>(st.st_blocks) * 512;
  if (stored >= size / 8) return {};
  return fail(ErrorKind::Format,
              path + ": " + std::to_string(size) + " bytes of which only " +
                  std::to_string(stored) +
                  " are stored on disk (a sparse file whose holes read as zero bytes); not a "
                  "recording or data file",
              {path});
}

Result<std::string> readSmallFile(const std::string& path, std::uint64_t max_bytes,
                                  std::string_view what) {
  auto size = fileSize(path);
  if (!size) return std::unexpected(size.error());
  if (*size > max_bytes)
    return fail(ErrorKind::Format,
                path + ": " + std::to_string(*size) + " bytes, too large for " + std::string(what) +
                    " (at most " + std::to_string(max_bytes) + ")",
                {path});
  return readFilePrefix(path, static_cast<std::size_t>(max_bytes));
}

Result<nlohmann::json> readJsonFile(const std::string& path, std::uint64_t max_bytes, std::string_view what) {
  auto text = readSmallFile(path, max_bytes, what);
  if (!text) return std::unexpected(text.error());
  try {
    return nlohmann::json::parse(*text);
  } catch (const nlohmann::json::exception& e) {  // syntax, and numbers beyond double range
    return fail(ErrorKind::Format, path + ": not valid JSON (" + e.what() + ")", {path});
  }
}

Error contentErrorOf(Error e, const std::string& path) {
  if (e.kind == ErrorKind::Other) e.kind = ErrorKind::Format;
  if (e.where.file.empty()) e.where.file = path;
  return e;
}

Result<void> writeFileText(const std::string& path, const std::string& text) {
  return writeFileAtomic(path, text);
}

void adviseHugePages(void* data, std::size_t bytes) {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  constexpr std::uintptr_t kHuge = std::uintptr_t{2} << 20;
  if (data == nullptr || bytes < 2 * kHuge) return;
  const auto b = reinterpret_cast<std::uintptr_t>(data);
  const std::uintptr_t first = (b + kHuge - 1) & ~(kHuge - 1), last = (b + bytes) & ~(kHuge - 1);
  if (last > first) ::madvise(reinterpret_cast<void*>(first), last - first, MADV_HUGEPAGE);
#else
  (void)data;
  (void)bytes;
#endif
}

bool fileExists(const std::string& path) {
  std::error_code ec;
  return std::filesystem::is_regular_file(path, ec);
}

}  // namespace gimballab::core::io
