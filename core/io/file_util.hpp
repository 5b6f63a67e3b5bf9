#pragma once
/// \file file_util.hpp
/// Small file helpers shared by the readers and writers of core/io.
#include <cstdint>
#include <string>
#include <vector>

#include "core/result.hpp"

namespace gimballab::core::io {

/// Whole file as bytes; the error names the file and the failing step.
Result<std::string> readFileText(const std::string& path);
/// The first `max_bytes` bytes of a file (fewer if the file is shorter).
Result<std::string> readFilePrefix(const std::string& path, std::size_t max_bytes);
/// File size in bytes.
Result<std::uint64_t> fileSize(const std::string& path);
/// Writes text to a file (replacing it); the error names the file.
Result<void> writeFileText(const std::string& path, const std::string& text);
/// True if a regular file exists at path.
bool fileExists(const std::string& path);

}  // namespace gimballab::core::io
