#pragma once
/// \file atomic_file.hpp
/// Every file GimbalLab writes as a whole (calibration JSON, CSV tables and recordings, PDF
/// reports, exported plots and tables, the calibration store, the CLI's --out files) is written
/// through this one helper, so that an error, a full disk or a kill at any moment leaves the old
/// file or nothing at the target path, never a partial file:
///   1. the bytes go to a temporary file in the target's folder (".NAME.tmp-PID-N", hidden, on
///      the same file system so that step 3 is a rename, not a copy);
///   2. the temporary file is flushed to the disk (fsync) and closed;
///   3. it is renamed over the target (atomic on POSIX: readers see the old or the new file) and
///      the folder is synced so that the new name survives a power loss.
/// On any error the temporary file is removed and the target is untouched; the Error
/// (ErrorKind::Io, where.file = the target) names the target, the failing step and the system's
/// reason. A process killed between 1 and 3 leaves its hidden temporary file behind; the next
/// write of the same target removes the ones whose process is gone.
/// An existing target keeps its permission bits; a symbolic link at the target is followed (the
/// file it points to is replaced, the link stays).
#include <functional>
#include <string>
#include <string_view>

#include "core/result.hpp"

namespace gimballab::core {

/// A file being written under a temporary name; commit() puts it in place. Move-only. Destroying
/// an uncommitted AtomicFile removes the temporary file (the target stays as it was).
class AtomicFile {
 public:
  /// Starts writing `path`: creates the temporary file in its folder. Error when the folder is
  /// missing or not writable (naming the target and the folder).
  static Result<AtomicFile> create(const std::string& path);

  AtomicFile(AtomicFile&& other) noexcept;
  AtomicFile& operator=(AtomicFile&& other) noexcept;
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  ~AtomicFile();

  /// Appends bytes to the temporary file. After an error the file is abandoned.
  Result<void> write(std::string_view bytes);
  /// Flushes, closes and renames the temporary file over the target. After an error the
  /// temporary file is removed and the target is unchanged.
  Result<void> commit();
  /// Removes the temporary file without touching the target (also done by the destructor).
  void abandon();

  /// The target path.
  const std::string& path() const { return m_path; }
  /// The temporary file's path (for writers that open a file by name themselves).
  const std::string& tempPath() const { return m_temp; }

 private:
  friend Result<void> writeFileAtomicVia(
      const std::string& path, const std::function<Result<void>(const std::string&)>& produce);
  AtomicFile() = default;
  std::string m_path;      ///< the target as given (messages)
  std::string m_resolved;  ///< the target with a symbolic link followed (rename)
  std::string m_temp;
  int m_fd = -1;
  bool m_done = false;
};

/// Writes `bytes` to `path` atomically (see the file comment).
Result<void> writeFileAtomic(const std::string& path, std::string_view bytes);

/// For writers that write a file by name (QPdfWriter, QImage::save, QSvgGenerator, a library):
/// calls `produce` with the temporary path, which it must fill completely and close before it
/// returns; then flushes and renames it over `path`. When `produce` fails, or leaves the
/// temporary file missing, the temporary file is removed and `path` is unchanged.
Result<void> writeFileAtomicVia(const std::string& path,
                                const std::function<Result<void>(const std::string& temp_path)>& produce);

/// Removes the temporary files of `path` left by processes that no longer run (a kill during
/// a write); returns how many were removed. Called by every write of `path`.
std::size_t removeStaleTempFiles(const std::string& path);

}  // namespace gimballab::core
