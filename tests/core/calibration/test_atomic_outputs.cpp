// Atomic outputs: every whole-file writer (core/atomic_file.hpp and the writers built on it)
// leaves the old file or the complete new one, never a part: a writer process killed with
// SIGKILL at random moments of a large write, a folder it may not write to, a file-size limit
// reached (the disk full), and two processes saving to one calibration store at once.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <grp.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <random>
#include <set>
#include <sstream>
#include <thread>

#include "core/atomic_file.hpp"
#include "core/calibration/calibration_info.hpp"
#include "core/calibration/calibration_store.hpp"
#include "core/io/file_util.hpp"
#include "core/io/recording_csv.hpp"
#include "core/result_table.hpp"

using namespace gimballab::core;
namespace fs = std::filesystem;

namespace {

struct TempDir {
  fs::path path;
  explicit TempDir(const std::string& name)
      : path(fs::temp_directory_path() /
             ("gimballab_atomic_" + std::to_string(::getpid()) + "_" + name)) {
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    fs::permissions(path, fs::perms::owner_all, fs::perm_options::add, ec);
    fs::remove_all(path, ec);
  }
};

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Names in `dir` that start with '.' and contain ".tmp-" (temporary files of a write).
std::vector<std::string> tempFiles(const fs::path& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string n = e.path().filename().string();
    if (!n.empty() && n[0] == '.' && n.find(".tmp-") != std::string::npos) out.push_back(n);
  }
  return out;
}

// --- generations: a file whose every byte says which write it came from ----------------------

constexpr std::size_t kBigBytes = 24u << 20;  // 24 MiB per generation

std::size_t generationSize(int g) { return kBigBytes + static_cast<std::size_t>(g) * 4099; }

char generationByte(int g, std::size_t i) {
  return static_cast<char>('A' + (i * 7 + static_cast<std::size_t>(g) * 13) % 26);
}

/// Writes generation g through AtomicFile in 256 KiB pieces (a large, streamed write).
Result<void> writeGeneration(const std::string& path, int g) {
  auto f = AtomicFile::create(path);
  if (!f) return std::unexpected(f.error());
  std::string piece;
  const std::size_t total = generationSize(g);
  for (std::size_t at = 0; at < total;) {
    const std::size_t n = std::min<std::size_t>(256u << 10, total - at);
    piece.resize(n);
    for (std::size_t k = 0; k < n; ++k) piece[k] = generationByte(g, at + k);
    if (auto w = f->write(piece); !w) return w;
    at += n;
  }
  return f->commit();
}

/// The generation a file holds completely, or -1 when it is partial or foreign.
int generationOf(const std::string& bytes) {
  for (int g = 0; g < 64; ++g) {
    if (bytes.size() != generationSize(g)) continue;
    for (std::size_t i = 0; i < bytes.size(); i += 4093)
      if (bytes[i] != generationByte(g, i)) return -1;
    return bytes.back() == generationByte(g, bytes.size() - 1) ? g : -1;
  }
  return -1;
}

/// Runs `body` in a child process that may not write to root-owned read-only folders: as root
/// it drops to the unprivileged user 65534 first (root bypasses permission bits). Returns what
/// the child reported as wrong (empty: all its checks held).
std::string inUnprivilegedChild(const std::function<std::string()>& body) {
  int fds[2];
  if (::pipe(fds) != 0) return "pipe failed";
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::close(fds[0]);
    std::string problems;
    if (::geteuid() == 0 &&
        (::setgroups(0, nullptr) != 0 || ::setresgid(65534, 65534, 65534) != 0 ||
         ::setresuid(65534, 65534, 65534) != 0))
      problems = "cannot drop root privileges";
    else
      problems = body();
    (void)!::write(fds[1], problems.data(), problems.size());
    ::close(fds[1]);
    ::_exit(0);
  }
  ::close(fds[1]);
  std::string report;
  char buf[4096];
  for (ssize_t n; (n = ::read(fds[0], buf, sizeof buf)) > 0;) report.append(buf, static_cast<std::size_t>(n));
  ::close(fds[0]);
  int status = 0;
  ::waitpid(pid, &status, 0);
  if (!WIFEXITED(status)) report += " (child did not exit normally)";
  return report;
}

calibration::CalibrationInfo someCalibration(double k) {
  calibration::CalibrationInfo c;
  c.from_acc_unit = "a.u.";
  c.from_gyr_unit = "a.u.";
  c.K_a = Eigen::Vector3d(k, 208.0, 214.0).asDiagonal();
  return c;
}

Recording someRecording() {
  Recording r;
  r.rate_hz = 100.0;
  for (int i = 0; i < 10; ++i) {
    r.t_s.push_back(i * 0.01);
    r.acc_m_s2.emplace_back(0.0, 0.0, 9.81);
    r.gyr_rad_s.emplace_back(0.01 * i, 0.0, 0.0);
  }
  return r;
}

}  // namespace

TEST(AtomicFile, ReplacesTheWholeFileKeepsItsModeAndLeavesNoTemporaryFile) {
  TempDir d("replace");
  const std::string path = (d.path / "out.json").string();
  ASSERT_TRUE(writeFileAtomic(path, "first\n").has_value());
  EXPECT_EQ(slurp(path), "first\n");
  fs::permissions(path, fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read);
  ASSERT_TRUE(writeFileAtomic(path, "second, longer\n").has_value());
  EXPECT_EQ(slurp(path), "second, longer\n");
  EXPECT_EQ(fs::status(path).permissions() & fs::perms::all,
            fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read);
  // A symbolic link stays a link; the file it points to is replaced.
  const std::string link = (d.path / "link.json").string();
  fs::create_symlink(path, link);
  ASSERT_TRUE(writeFileAtomic(link, "third\n").has_value());
  EXPECT_TRUE(fs::is_symlink(link));
  EXPECT_EQ(slurp(path), "third\n");
  // By name (QPdfWriter, QImage::save): a failing producer leaves the old file.
  auto refused = writeFileAtomicVia(path, [](const std::string& temp) -> Result<void> {
    std::ofstream(temp) << "half";
    return fail(ErrorKind::Io, "the producer failed");
  });
  ASSERT_FALSE(refused.has_value());
  EXPECT_EQ(slurp(path), "third\n");
  ASSERT_TRUE(writeFileAtomicVia(path, [](const std::string& temp) -> Result<void> {
                std::ofstream(temp) << "by name\n";
                return {};
              }).has_value());
  EXPECT_EQ(slurp(path), "by name\n");
  // Streamed and abandoned: nothing changes.
  {
    auto f = AtomicFile::create(path);
    ASSERT_TRUE(f.has_value());
    ASSERT_TRUE(f->write("never committed").has_value());
  }
  EXPECT_EQ(slurp(path), "by name\n");
  EXPECT_TRUE(tempFiles(d.path).empty());
}

TEST(AtomicFile, ErrorsNameTheFileAndTheReason) {
  TempDir d("errors");
  auto missing = writeFileAtomic((d.path / "no" / "such" / "x.csv").string(), "x");
  ASSERT_FALSE(missing.has_value());
  EXPECT_EQ(missing.error().kind, ErrorKind::Io);
  EXPECT_EQ(missing.error().where.file, (d.path / "no" / "such" / "x.csv").string());
  EXPECT_NE(missing.error().message.find("x.csv"), std::string::npos) << missing.error().message;
  EXPECT_NE(missing.error().message.find("does not exist"), std::string::npos) << missing.error().message;
  auto folder = writeFileAtomic(d.path.string(), "x");
  ASSERT_FALSE(folder.has_value());
  EXPECT_NE(folder.error().message.find("folder"), std::string::npos) << folder.error().message;
}

TEST(AtomicFile, KillDuringALargeWriteLeavesTheOldOrTheNewFileNeverAPart) {
  TempDir d("kill");
  const std::string path = (d.path / "big.csv").string();
  ASSERT_TRUE(writeGeneration(path, 0).has_value());
  // How long one whole write takes here (write + fsync + rename).
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_TRUE(writeGeneration(path, 1).has_value());
  const double full_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  std::mt19937 rng(20261216);
  std::uniform_real_distribution<double> when(0.0, 1.2 * full_ms);
  int expected = 1, kept_old = 0, got_new = 0, partial = 0;
  constexpr int kKills = 20;
  for (int round = 0; round < kKills; ++round) {
    const int g = 2 + round;
    const double delay_ms = when(rng);
    const pid_t pid = ::fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) ::_exit(writeGeneration(path, g) ? 0 : 1);
    std::this_thread::sleep_for(std::chrono::duration<double, std::milli>(delay_ms));
    ::kill(pid, SIGKILL);
    int status = 0;
    ::waitpid(pid, &status, 0);
    const int found = generationOf(slurp(path));
    if (found == expected) {
      ++kept_old;
    } else if (found == g) {
      ++got_new;
      expected = g;
    } else {
      ++partial;
      ADD_FAILURE() << "round " << round << " (kill after " << delay_ms << " ms): the file is neither generation "
                    << expected << " nor " << g << " complete";
    }
  }
  EXPECT_EQ(partial, 0);
  std::printf("[ measured ] %d kills during a %.0f MiB write (%.0f ms each): old file kept %d, new file complete %d, "
              "partial 0 of %d; %zu temporary files left by the killed writers\n",
              kKills, kBigBytes / 1048576.0, full_ms, kept_old, got_new, kKills, tempFiles(d.path).size());
  // The next write removes what the killed writers left.
  ASSERT_TRUE(writeFileAtomic(path, "done\n").has_value());
  EXPECT_TRUE(tempFiles(d.path).empty());
}

TEST(AtomicFile, FullDiskFailsTheWriteAndKeepsTheOldFile) {
  TempDir d("fsize");
  const std::string path = (d.path / "cal.json").string();
  ASSERT_TRUE(writeFileAtomic(path, "old\n").has_value());
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    ::close(fds[0]);
    ::signal(SIGXFSZ, SIG_IGN);
    const rlimit lim{1u << 20, 1u << 20};  // files may not grow past 1 MiB: the disk is "full"
    ::setrlimit(RLIMIT_FSIZE, &lim);
    auto w = writeFileAtomic(path, std::string(4u << 20, 'x'));
    const std::string msg = w ? std::string("written") : w.error().message;
    (void)!::write(fds[1], msg.data(), msg.size());
    ::_exit(0);
  }
  ::close(fds[1]);
  std::string msg;
  char buf[1024];
  for (ssize_t n; (n = ::read(fds[0], buf, sizeof buf)) > 0;) msg.append(buf, static_cast<std::size_t>(n));
  ::close(fds[0]);
  ::waitpid(pid, nullptr, 0);
  EXPECT_NE(msg.find(path), std::string::npos) << msg;
  EXPECT_NE(msg.find("File too large"), std::string::npos) << msg;
  EXPECT_EQ(slurp(path), "old\n");
  EXPECT_TRUE(tempFiles(d.path).empty());
}

TEST(AtomicFile, EveryWriterRefusesAFolderItMayNotWriteAndKeepsTheOldFile) {
  TempDir d("readonly");
  const fs::path ro = d.path / "ro";
  fs::create_directories(ro);
  const std::map<std::string, std::string> old = {{"cal.json", "old calibration\n"},
                                                   {"rec.csv", "old recording\n"},
                                                   {"table.csv", "old table\n"},
                                                   {"plain.txt", "old text\n"}};
  for (const auto& [name, text] : old) std::ofstream(ro / name) << text;
  // Readable and searchable for everyone, writable for nobody.
  fs::permissions(d.path, fs::perms::all & ~fs::perms::group_write & ~fs::perms::others_write);
  fs::permissions(ro, fs::perms::owner_read | fs::perms::owner_exec | fs::perms::group_read |
                          fs::perms::group_exec | fs::perms::others_read | fs::perms::others_exec);
  const std::string report = inUnprivilegedChild([&]() -> std::string {
    std::string problems;
    const auto expectRefused = [&](const char* what, const Result<void>& r, const std::string& file) {
      if (r) {
        problems += std::string(what) + " wrote into the read-only folder; ";
        return;
      }
      if (r.error().kind != ErrorKind::Io) problems += std::string(what) + ": kind is not io; ";
      if (r.error().message.find(file) == std::string::npos)
        problems += std::string(what) + ": message does not name " + file + ": " + r.error().message + "; ";
      if (r.error().message.find("Permission denied") == std::string::npos)
        problems += std::string(what) + ": message does not give the reason: " + r.error().message + "; ";
    };
    const std::string cal = (ro / "cal.json").string(), rec = (ro / "rec.csv").string(),
                      table = (ro / "table.csv").string(), plain = (ro / "plain.txt").string();
    expectRefused("writeCalibrationFile", calibration::writeCalibrationFile(someCalibration(200.0), cal), cal);
    expectRefused("writeRecordingCsv", io::writeRecordingCsv(someRecording(), rec), rec);
    ResultTable t;
    t.headers = {"a"};
    t.addRow({Cell::integer(1)});
    expectRefused("writeCsv", writeCsv(t, table), table);
    expectRefused("writeFileText", io::writeFileText(plain, "new"), plain);
    const calibration::CalibrationStore store((ro / "store").string());
    auto saved = store.save(someCalibration(1.0), "abc", calibration::CalTime{});
    if (saved) problems += "store.save wrote into the read-only folder; ";
    else if (saved.error().message.find((ro / "store").string()) == std::string::npos)
      problems += "store.save: message does not name the store: " + saved.error().message + "; ";
    return problems;
  });
  EXPECT_EQ(report, "");
  for (const auto& [name, text] : old) EXPECT_EQ(slurp(ro / name), text) << name;
  EXPECT_TRUE(tempFiles(ro).empty());
}

TEST(CalibrationStoreLocking, TwoProcessesSavingFiftyEachKeepAllHundred) {
  TempDir d("store");
  const std::string root = (d.path / "store").string();
  const calibration::CalTime minute =
      std::chrono::floor<std::chrono::minutes>(std::chrono::sys_seconds{std::chrono::seconds{1781000000}});
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<pid_t> children;
  for (int p = 0; p < 2; ++p) {
    const pid_t pid = ::fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      const calibration::CalibrationStore store(root);
      for (int i = 0; i < 50; ++i)  // all in the same minute: every save after the first collides
        if (!store.save(someCalibration(1000.0 * (p + 1) + i), "NilsPodX-6F13", minute)) ::_exit(1);
      ::_exit(0);
    }
    children.push_back(pid);
  }
  for (const pid_t pid : children) {
    int status = 0;
    ::waitpid(pid, &status, 0);
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "a saving process failed";
  }
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  const calibration::CalibrationStore store(root);
  std::vector<std::string> skipped;
  auto all = store.list("nilspodx-6f13", std::nullopt, &skipped);
  ASSERT_TRUE(all.has_value()) << all.error().message;
  EXPECT_TRUE(skipped.empty());
  ASSERT_EQ(all->size(), 100u);
  std::set<double> scales;
  std::set<int> sequences;
  for (const auto& c : *all) {
    auto read = calibration::readCalibrationFile(c.path);
    ASSERT_TRUE(read.has_value()) << read.error().message;
    scales.insert(read->info.K_a(0, 0));
    sequences.insert(c.sequence);
  }
  EXPECT_EQ(scales.size(), 100u) << "a save overwrote another";
  EXPECT_EQ(*sequences.begin(), 1);
  EXPECT_EQ(*sequences.rbegin(), 100);
  // The last one saved in that minute is the one picked.
  auto closest = store.closest("nilspodx-6f13", minute);
  ASSERT_TRUE(closest.has_value());
  EXPECT_EQ(closest->sequence, 100);
  std::printf("[ measured ] 2 processes x 50 saves into one store minute: %zu files, %zu distinct, %.0f ms\n",
              all->size(), scales.size(), ms);
  EXPECT_TRUE(tempFiles(fs::path(root) / "nilspodx-6f13" / "Ferraris").empty());
}

TEST(CalibrationStoreLocking, AStoreHeldByAnotherProcessGivesAClearErrorAfterItsTimeout) {
  TempDir d("held");
  const std::string root = (d.path / "store").string();
  fs::create_directories(root);
  const int fd = ::open((fs::path(root) / ".lock").c_str(), O_RDWR | O_CREAT, 0666);
  ASSERT_GE(fd, 0);
  int ready[2];
  ASSERT_EQ(::pipe(ready), 0);
  const pid_t holder = ::fork();
  ASSERT_GE(holder, 0);
  if (holder == 0) {
    ::flock(fd, LOCK_EX);
    (void)!::write(ready[1], "x", 1);
    ::pause();
    ::_exit(0);
  }
  char c = 0;
  ASSERT_EQ(::read(ready[0], &c, 1), 1);
  calibration::CalibrationStore store(root);
  store.setLockTimeout(150);
  auto saved = store.save(someCalibration(1.0), "abc", calibration::CalTime{});
  ::kill(holder, SIGKILL);
  ::waitpid(holder, nullptr, 0);
  ::close(fd);
  ::close(ready[0]);
  ::close(ready[1]);
  ASSERT_FALSE(saved.has_value());
  EXPECT_EQ(saved.error().kind, ErrorKind::State);
  EXPECT_NE(saved.error().message.find("locked by another process"), std::string::npos) << saved.error().message;
  EXPECT_NE(saved.error().message.find(root), std::string::npos) << saved.error().message;
  // The holder is gone (its lock died with it): the save goes through.
  EXPECT_TRUE(store.save(someCalibration(1.0), "abc", calibration::CalTime{}).has_value());
}
