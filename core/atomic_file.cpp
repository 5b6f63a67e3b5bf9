#include "core/atomic_file.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <charconv>
#include <cstring>
#include <filesystem>
#include <system_error>

namespace gimballab::core {

namespace fs = std::filesystem;

namespace {

std::unexpected<Error> ioError(const std::string& path, const std::string& what, int err) {
  return fail(ErrorKind::Io,
              path + ": cannot write (" + what + ": " + std::strerror(err) +
                  "); an existing file there is unchanged",
              {path});
}

fs::path folderOf(const fs::path& p) { return p.has_parent_path() ? p.parent_path() : fs::path("."); }

std::string tempPrefix(const fs::path& target) { return "." + target.filename().string() + ".tmp-"; }

/// The target with a symbolic link at it followed (the link is kept, its file replaced).
std::string resolveTarget(const std::string& path) {
  std::error_code ec;
  if (!fs::is_symlink(path, ec)) return path;
  const fs::path real = fs::weakly_canonical(path, ec);
  return ec ? path : real.string();
}

/// Syncs a folder so that a rename in it survives a power loss. File systems that cannot sync a
/// folder are accepted; failing here never undoes the rename, so the result is not reported.
void syncFolder(const fs::path& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return;
  (void)::fsync(fd);
  ::close(fd);
}

int fsyncRetry(int fd) {
  int rc = 0;
  do {
    rc = ::fsync(fd);
  } while (rc != 0 && errno == EINTR);
  return rc != 0 && errno == EINVAL ? 0 : rc;  // EINVAL: the file system does not sync (pipes...)
}

}  // namespace

std::size_t removeStaleTempFiles(const std::string& path) {
  const fs::path target(resolveTarget(path));
  const std::string prefix = tempPrefix(target);
  std::size_t removed = 0;
  std::error_code ec;
  for (auto it = fs::directory_iterator(folderOf(target), ec); !ec && it != fs::directory_iterator();
       it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.size() <= prefix.size() || name.compare(0, prefix.size(), prefix) != 0) continue;
    // ".NAME.tmp-PID-N": the writer's process id, then a counter.
    long pid = 0;
    const char* first = name.data() + prefix.size();
    const char* last = name.data() + name.size();
    const auto [end, err] = std::from_chars(first, last, pid);
    if (err != std::errc() || end == first || end == last || *end != '-' || pid <= 0) continue;
    if (pid == ::getpid()) continue;  // another write of this process may be under way
    if (::kill(static_cast<pid_t>(pid), 0) == 0 || errno != ESRCH) continue;
    std::error_code rm;
    if (fs::remove(it->path(), rm)) ++removed;
  }
  return removed;
}

Result<AtomicFile> AtomicFile::create(const std::string& path) {
  if (path.empty()) return fail(ErrorKind::Usage, "cannot write a file: the path is empty", {});
  AtomicFile f;
  f.m_path = path;
  f.m_resolved = resolveTarget(path);
  const fs::path target(f.m_resolved);
  const fs::path dir = folderOf(target);
  std::error_code ec;
  if (fs::is_directory(target, ec))
    return fail(ErrorKind::Io, path + ": cannot write: it is a folder, not a file", {path});
  const auto dir_status = fs::status(dir, ec);
  if (ec || !fs::exists(dir_status))
    return fail(ErrorKind::Io, path + ": cannot write: the folder " + dir.string() + " does not exist",
                {path});
  if (!fs::is_directory(dir_status))
    return fail(ErrorKind::Io, path + ": cannot write: " + dir.string() + " is not a folder", {path});
  (void)removeStaleTempFiles(f.m_resolved);

  static std::atomic<unsigned> counter{0};
  const std::string prefix = tempPrefix(target) + std::to_string(::getpid()) + "-";
  for (int attempt = 0; attempt < 100 && f.m_fd < 0; ++attempt) {
    f.m_temp = (dir / (prefix + std::to_string(counter++))).string();
    f.m_fd = ::open(f.m_temp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (f.m_fd < 0 && errno != EEXIST) break;
  }
  if (f.m_fd < 0) {
    const int err = errno;
    f.m_temp.clear();
    return ioError(path, "cannot create a file in the folder " + dir.string(), err);
  }
  // A replaced file keeps its permission bits (a calibration made read-only for others stays so).
  struct stat st{};
  if (::stat(f.m_resolved.c_str(), &st) == 0 && S_ISREG(st.st_mode))
    (void)::fchmod(f.m_fd, st.st_mode & 07777);
  return f;
}

AtomicFile::AtomicFile(AtomicFile&& other) noexcept
    : m_path(std::move(other.m_path)),
      m_resolved(std::move(other.m_resolved)),
      m_temp(std::move(other.m_temp)),
      m_fd(other.m_fd),
      m_done(other.m_done) {
  other.m_fd = -1;
  other.m_temp.clear();
  other.m_done = true;
}

AtomicFile& AtomicFile::operator=(AtomicFile&& other) noexcept {
  if (this != &other) {
    abandon();
    m_path = std::move(other.m_path);
    m_resolved = std::move(other.m_resolved);
    m_temp = std::move(other.m_temp);
    m_fd = other.m_fd;
    m_done = other.m_done;
    other.m_fd = -1;
    other.m_temp.clear();
    other.m_done = true;
  }
  return *this;
}

AtomicFile::~AtomicFile() { abandon(); }

void AtomicFile::abandon() {
  if (m_fd >= 0) ::close(m_fd);
  m_fd = -1;
  if (!m_done && !m_temp.empty()) ::unlink(m_temp.c_str());
  m_temp.clear();
  m_done = true;
}

Result<void> AtomicFile::write(std::string_view bytes) {
  if (m_done || m_fd < 0)
    return fail(ErrorKind::State, m_path + ": cannot write: the file was already closed", {m_path});
  const char* p = bytes.data();
  std::size_t left = bytes.size();
  while (left > 0) {
    const ssize_t n = ::write(m_fd, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      abandon();
      return ioError(m_path, "write", err);
    }
    p += n;
    left -= static_cast<std::size_t>(n);
  }
  return {};
}

Result<void> AtomicFile::commit() {
  if (m_done || m_temp.empty())
    return fail(ErrorKind::State, m_path + ": cannot write: the file was already closed", {m_path});
  if (m_fd < 0) {  // filled by name (writeFileAtomicVia): open it again to sync it
    m_fd = ::open(m_temp.c_str(), O_RDONLY | O_CLOEXEC);
    if (m_fd < 0) {
      const int err = errno;
      abandon();
      return ioError(m_path, "the written file vanished before it was put in place", err);
    }
  }
  if (fsyncRetry(m_fd) != 0) {
    const int err = errno;
    abandon();
    return ioError(m_path, "flush to disk", err);
  }
  const int closed = ::close(m_fd);
  m_fd = -1;
  if (closed != 0) {
    const int err = errno;
    abandon();
    return ioError(m_path, "close", err);
  }
  if (::rename(m_temp.c_str(), m_resolved.c_str()) != 0) {
    const int err = errno;
    abandon();
    return ioError(m_path, "rename into place", err);
  }
  m_done = true;
  m_temp.clear();
  syncFolder(folderOf(fs::path(m_resolved)));
  return {};
}

Result<void> writeFileAtomic(const std::string& path, std::string_view bytes) {
  auto f = AtomicFile::create(path);
  if (!f) return std::unexpected(f.error());
  if (auto w = f->write(bytes); !w) return w;
  return f->commit();
}

Result<void> writeFileAtomicVia(const std::string& path,
                                const std::function<Result<void>(const std::string& temp_path)>& produce) {
  auto f = AtomicFile::create(path);
  if (!f) return std::unexpected(f.error());
  // The producer opens the temporary file by name; it keeps the permission bits set above.
  // Closed first: commit() opens it again, so a producer that replaces the file is synced too.
  ::close(f->m_fd);
  f->m_fd = -1;
  if (auto r = produce(f->tempPath()); !r) return r;  // ~AtomicFile removes the temporary file
  return f->commit();
}

}  // namespace gimballab::core
