#pragma once
/// \file file_util.hpp
/// Small file helpers shared by the readers and writers of core/io.
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "core/atomic_file.hpp"
#include "core/result.hpp"

namespace gimballab::core::io {

/// Whole file as bytes; the error names the file and the failing step.
Result<std::string> readFileText(const std::string& path);
/// The first `max_bytes` bytes of a file (fewer if the file is shorter).
Result<std::string> readFilePrefix(const std::string& path, std::size_t max_bytes);
/// File size in bytes.
Result<std::uint64_t> fileSize(const std::string& path);
/// A Format error when the file is large (64 MiB or more) but mostly holes (fewer than an
/// eighth of its bytes stored): a sparse file reads as zero bytes, which no format holds; lets
/// readers refuse it at once instead of decoding gigabytes of zeros.
Result<void> checkNotSparse(const std::string& path, std::uint64_t size);
/// Whole file, refused (Format, naming the file and both sizes) when larger than `max_bytes`;
/// for small formats (JSON) whose readers hold the text in memory. `what` names the format in
/// the message ("a calibration file"). Io errors as readFilePrefix.
Result<std::string> readSmallFile(const std::string& path, std::uint64_t max_bytes,
                                  std::string_view what);
/// The JSON document of a small file (readSmallFile): a syntax error, or a number beyond
/// double range, is a Format error naming the file.
Result<nlohmann::json> readJsonFile(const std::string& path, std::uint64_t max_bytes, std::string_view what);
/// `e`, found in the content of the file `path`, as an error of that file: an untyped error
/// becomes a Format error, and an error without a file names `path`.
Error contentErrorOf(Error e, const std::string& path);
/// Writes text to a file (replacing it) atomically: writeFileAtomic (core/atomic_file.hpp), so an
/// error or a kill leaves the old file or nothing; the error names the file.
Result<void> writeFileText(const std::string& path, const std::string& text);
/// True if a regular file exists at path.
bool fileExists(const std::string& path);

/// Hint to the OS that a large, not yet touched buffer should be backed by huge pages (Linux
/// transparent huge pages; no-op elsewhere or below 4 MiB). Filling fresh memory page by page
/// costs more than decoding into it on virtual machines, so big readers call this.
void adviseHugePages(void* data, std::size_t bytes);

/// v.reserve(n) with adviseHugePages on the new storage (call on an empty vector before filling).
template <class T>
void reserveLarge(std::vector<T>& v, std::size_t n) {
  v.reserve(n);
  adviseHugePages(v.data(), v.capacity() * sizeof(T));
}

}  // namespace gimballab::core::io
