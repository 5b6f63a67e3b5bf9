// Shared set-up of the fuzz targets whose reader opens files instead of buffers: a scratch
// file per process under $TMPDIR (or /tmp) that each input is written to, and the seed mode
// (GIMBALLAB_FUZZ_WRITE_SEED=<path>: write a valid seed to <path> and exit) that run_fuzz.sh
// uses to seed their corpora.
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <string>

namespace gimballab::fuzz {

/// When GIMBALLAB_FUZZ_WRITE_SEED is set, calls `write_seed(path)` and exits the process with
/// its return value (0 when the seed was written); otherwise returns.
template <typename WriteSeed>
void exitIfSeedRequested(WriteSeed write_seed) {
  if (const char* seed = std::getenv("GIMBALLAB_FUZZ_WRITE_SEED"))
    std::exit(write_seed(std::string(seed)));
}

/// The scratch file of this process: <TMPDIR>/gimballab_fuzz_<pid><suffix>.
class ScratchFile {
 public:
  ScratchFile() = default;
  explicit ScratchFile(const std::string& suffix) {
    const char* tmp = std::getenv("TMPDIR");
    path_ = std::string(tmp != nullptr && *tmp != '\0' ? tmp : "/tmp") + "/gimballab_fuzz_" +
            std::to_string(::getpid()) + suffix;
  }

  const std::string& path() const { return path_; }

  /// Replaces the file's content by the input bytes.
  void write(const std::uint8_t* data, std::size_t size) const {
    std::ofstream out(path_, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }

  /// Removes files the reader left next to the scratch file (path + each suffix).
  void removeSidecars(std::initializer_list<const char*> suffixes) const {
    std::error_code ec;
    for (const char* s : suffixes) std::filesystem::remove(path_ + s, ec);
  }

 private:
  std::string path_;
};

}  // namespace gimballab::fuzz
