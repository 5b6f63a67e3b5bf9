// The bad-input matrix: every reader is fed its real sample files (tests/data, resources) and
// small generated ones, cut at every byte of the header and at 200 points of the body, with
// 1000 seeded single-bit flips, NaN / Inf / huge values in each channel, zero or negative
// sampling rates, time going backwards, duplicate time stamps, an empty file, a directory, a
// file without read permission and a 2 GB sparse file. Every case checks the error or warning
// KIND it must give, that the message names the file (and where.file is the file), that the
// reader returns within a bounded time and that it allocates no more than a bound that grows
// with the file's real content (a counting operator new). The counts per reader are printed at
// the end ("bad-input matrix: ...").
//
// Reduced strides, to keep the program within seconds: the real BROAD trials (4 MB each) get
// every 4th byte of their first 512 bytes, 50 body cuts and 100 flips; the full matrix runs on
// a small generated BROAD file. Text formats count their first line (CSV) or the whole file
// (JSON, up to 4 KiB) as the header.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <malloc.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <new>
#include <optional>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "core/calibration/calibration_info.hpp"
#include "core/calibration/ferraris_sections.hpp"
#include "core/io/device_lines.hpp"
#include "core/io/nilspod_ble_codec.hpp"
#include "core/io/nilspod_reader.hpp"
#include "core/io/recording_csv.hpp"
#include "core/io/recording_loader.hpp"
#include "core/lessons/lesson.hpp"
#include "core/protocols/protocol.hpp"
#include "core/session/session_reader.hpp"
#include "core/session/session_writer.hpp"
#include "test_paths.hpp"

// ---- allocation accounting: every operator new of the process, live and peak bytes ----------
namespace {
std::atomic<std::size_t> g_live{0}, g_peak{0};
void noteAlloc(void* p) {
  const std::size_t n = malloc_usable_size(p);
  const std::size_t now = g_live.fetch_add(n, std::memory_order_relaxed) + n;
  std::size_t peak = g_peak.load(std::memory_order_relaxed);
  while (now > peak && !g_peak.compare_exchange_weak(peak, now, std::memory_order_relaxed)) {
  }
}
void noteFree(void* p) {
  if (p != nullptr) g_live.fetch_sub(malloc_usable_size(p), std::memory_order_relaxed);
}
void* countedAlloc(std::size_t n) {
  void* p = std::malloc(n == 0 ? 1 : n);
  if (p == nullptr) throw std::bad_alloc();
  noteAlloc(p);
  return p;
}
void* countedAlignedAlloc(std::size_t n, std::size_t align) {
  void* p = nullptr;
  if (::posix_memalign(&p, std::max(align, sizeof(void*)), n == 0 ? 1 : n) != 0) throw std::bad_alloc();
  noteAlloc(p);
  return p;
}
void countedFree(void* p) {
  noteFree(p);
  std::free(p);
}
}  // namespace

void* operator new(std::size_t n) { return countedAlloc(n); }
void* operator new[](std::size_t n) { return countedAlloc(n); }
void* operator new(std::size_t n, std::align_val_t a) { return countedAlignedAlloc(n, static_cast<std::size_t>(a)); }
void* operator new[](std::size_t n, std::align_val_t a) { return countedAlignedAlloc(n, static_cast<std::size_t>(a)); }
// The nothrow forms too (std::get_temporary_buffer, used by std::stable_sort, takes one): every
// allocation that the replaced deletes free must come from the counting allocator.
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  try {
    return countedAlloc(n);
  } catch (...) {
    return nullptr;
  }
}
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept {
  try {
    return countedAlloc(n);
  } catch (...) {
    return nullptr;
  }
}
void* operator new(std::size_t n, std::align_val_t a, const std::nothrow_t&) noexcept {
  try {
    return countedAlignedAlloc(n, static_cast<std::size_t>(a));
  } catch (...) {
    return nullptr;
  }
}
void* operator new[](std::size_t n, std::align_val_t a, const std::nothrow_t&) noexcept {
  try {
    return countedAlignedAlloc(n, static_cast<std::size_t>(a));
  } catch (...) {
    return nullptr;
  }
}
void operator delete(void* p, const std::nothrow_t&) noexcept { countedFree(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { countedFree(p); }
void operator delete(void* p, std::align_val_t, const std::nothrow_t&) noexcept { countedFree(p); }
void operator delete[](void* p, std::align_val_t, const std::nothrow_t&) noexcept { countedFree(p); }
void operator delete(void* p) noexcept { countedFree(p); }
void operator delete[](void* p) noexcept { countedFree(p); }
void operator delete(void* p, std::size_t) noexcept { countedFree(p); }
void operator delete[](void* p, std::size_t) noexcept { countedFree(p); }
void operator delete(void* p, std::align_val_t) noexcept { countedFree(p); }
void operator delete[](void* p, std::align_val_t) noexcept { countedFree(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { countedFree(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { countedFree(p); }

using namespace gimballab::core;
namespace io = gimballab::core::io;
namespace cal = gimballab::core::calibration;
namespace session = gimballab::core::session;
using gimballab::test::testData;

namespace {

constexpr double kCaseSeconds = 3.0;                       ///< one case longer than this is a hang
constexpr std::size_t kBaseAllocBytes = std::size_t{64} << 20;  ///< allowed beyond the content
constexpr std::size_t kBodyCuts = 200;
constexpr std::size_t kFlips = 1000;
constexpr std::uint64_t kSparseBytes = std::uint64_t{2} << 30;

using Bytes = std::string;

Bytes readAll(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}
void writeAll(const std::string& path, const Bytes& b) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f.write(b.data(), static_cast<std::streamsize>(b.size()));
}

/// The scratch folder of this process (removed at exit).
const std::filesystem::path& scratch() {
  static const std::filesystem::path dir = [] {
    std::filesystem::path d = gimballab::test::tempPath("badinput", "dir");
    std::filesystem::remove_all(d);
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

/// What one read gave.
struct Outcome {
  bool ok = false;
  Error error;
  std::vector<Warning> warnings;
  std::string inconsistency;  ///< Recording::checkConsistent() of a loaded recording
  double seconds = 0;
  std::size_t peak_bytes = 0;  ///< allocated above the level at the start of the read
};

using ReadFn = std::function<Outcome(const std::string& path)>;

Outcome measure(const std::function<void(Outcome&)>& body) {
  Outcome o;
  const std::size_t base = g_live.load();
  g_peak.store(base);
  const auto t0 = std::chrono::steady_clock::now();
  body(o);
  o.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  o.peak_bytes = g_peak.load() > base ? g_peak.load() - base : 0;
  return o;
}

template <class T>
void take(Outcome& o, const Result<T>& r) {
  o.ok = r.has_value();
  if (!r) o.error = r.error();
}

Outcome fromRecording(const Result<Recording>& r, Outcome o) {
  take(o, r);
  if (r) {
    o.warnings = r->warnings;
    o.inconsistency = r->checkConsistent();
  }
  return o;
}

/// Per-reader tally for the summary table.
struct Tally {
  std::size_t cases = 0, errors = 0, loaded = 0, warned = 0, hangs = 0, over_alloc = 0;
  double slowest_s = 0;
  std::size_t peak_bytes = 0;
  std::set<std::string> skipped;
};
std::map<std::string, Tally>& tallies() {
  static std::map<std::string, Tally> t;
  return t;
}

/// What a case must give. An error must be of one of `errors`; loading must be allowed by
/// `may_load`; a loaded result must carry a warning of kind `warning` (when set), on
/// `warning_field` (when set).
struct Expect {
  Expect(std::set<ErrorKind> errors_ = {}, bool may_load_ = false,
         std::optional<WarningKind> warning_ = std::nullopt, std::string warning_field_ = {})
      : errors(std::move(errors_)),
        may_load(may_load_),
        warning(warning_),
        warning_field(std::move(warning_field_)) {}
  std::set<ErrorKind> errors;
  bool may_load = false;
  std::optional<WarningKind> warning;
  std::string warning_field;
  bool names_file = true;  ///< the error message and where.file name the file
};

std::string kindsText(const std::set<ErrorKind>& ks) {
  std::string s;
  for (ErrorKind k : ks) s += (s.empty() ? "" : "|") + std::string(toString(k));
  return s.empty() ? "none" : s;
}

/// Checks one outcome against its expectation and the bounds, and counts it.
void check(const std::string& reader, const std::string& what, const std::string& path,
           const Outcome& o, const Expect& e, std::size_t content_bytes) {
  Tally& t = tallies()[reader];
  ++t.cases;
  t.slowest_s = std::max(t.slowest_s, o.seconds);
  t.peak_bytes = std::max(t.peak_bytes, o.peak_bytes);
  const std::string ctx = reader + " / " + what + " (" + path + ")";
  if (o.seconds > kCaseSeconds) {
    ++t.hangs;
    ADD_FAILURE() << ctx << ": took " << o.seconds << " s (bound " << kCaseSeconds << " s)";
  }
  const std::size_t alloc_bound = kBaseAllocBytes + 64 * content_bytes;
  if (o.peak_bytes > alloc_bound) {
    ++t.over_alloc;
    ADD_FAILURE() << ctx << ": allocated " << o.peak_bytes << " bytes (bound " << alloc_bound
                  << ")";
  }
  if (!o.ok) {
    ++t.errors;
    EXPECT_TRUE(e.errors.count(o.error.kind) == 1)
        << ctx << ": error kind " << toString(o.error.kind) << ", expected " << kindsText(e.errors)
        << (e.may_load ? " or a load" : "") << ": " << o.error.message;
    if (e.names_file) {
      EXPECT_NE(o.error.message.find(path), std::string::npos)
          << ctx << ": the message does not name the file: " << o.error.message;
      EXPECT_EQ(o.error.where.file, path) << ctx << ": where.file; message: " << o.error.message;
    }
    return;
  }
  ++t.loaded;
  EXPECT_TRUE(e.may_load) << ctx << ": loaded, expected an error of kind " << kindsText(e.errors);
  EXPECT_EQ(o.inconsistency, "") << ctx << ": loaded an inconsistent recording";
  if (!o.warnings.empty()) ++t.warned;
  for (const Warning& w : o.warnings) {
    // Warnings about a sidecar name the sidecar; every other one names the file itself.
    if (w.where.file.rfind(path, 0) != 0) {
      ADD_FAILURE() << ctx << ": warning names '" << w.where.file << "': " << w.message;
      break;
    }
  }
  if (e.warning) {
    const bool found = std::any_of(o.warnings.begin(), o.warnings.end(), [&](const Warning& w) {
      return w.kind == *e.warning && (e.warning_field.empty() || w.where.field == e.warning_field);
    });
    std::string all;
    for (const Warning& w : o.warnings) all += "\n  [" + std::string(toString(w.kind)) + "] " + w.message;
    EXPECT_TRUE(found) << ctx << ": no '" << toString(*e.warning) << "' warning"
                       << (e.warning_field.empty() ? "" : " on " + e.warning_field)
                       << "; warnings:" << (all.empty() ? " none" : all);
  }
}

/// Runs `read` on `bytes` written to a scratch file and checks it.
void runCase(const std::string& reader, const std::string& what, const std::string& name,
             const Bytes& bytes, const ReadFn& read, const Expect& e) {
  const std::string path = (scratch() / name).string();
  writeAll(path, bytes);
  const Outcome o = read(path);
  check(reader, what, path, o, e, bytes.size());
  std::error_code ec;
  std::filesystem::remove(path, ec);
  std::filesystem::remove(path + "-wal", ec);
  std::filesystem::remove(path + "-shm", ec);
}

/// 200 cut points spread over (from, to), each once.
std::vector<std::size_t> bodyCuts(std::size_t from, std::size_t to, std::size_t count = kBodyCuts) {
  std::vector<std::size_t> out;
  if (to <= from + 1) return out;
  const std::size_t span = to - from - 1;
  for (std::size_t i = 0; i < count; ++i) {
    const std::size_t at = from + 1 + span * i / count;
    if (out.empty() || out.back() != at) out.push_back(at);
  }
  return out;
}

/// The same file, one bit flipped, for `count` seeded positions (seed from the reader's name).
template <class F>
void forEachFlip(const Bytes& good, std::size_t count, const std::string& seed, F&& f) {
  std::mt19937_64 rng(std::hash<std::string>{}(seed));
  std::uniform_int_distribution<std::size_t> pos(0, good.size() - 1);
  std::uniform_int_distribution<int> bit(0, 7);
  for (std::size_t i = 0; i < count; ++i) {
    Bytes b = good;
    const std::size_t at = pos(rng);
    const int k = bit(rng);
    b[at] = static_cast<char>(static_cast<unsigned char>(b[at]) ^ (1u << k));
    f(b, "flip byte " + std::to_string(at) + " bit " + std::to_string(k));
  }
}

/// The cases every file reader gets whatever its format: an empty file, a directory, a file
/// without read permission (not when run as root, who reads it anyway), a missing file and
/// `good`'s first `keep` bytes followed by holes up to 2 GB (sparse; must fail or load fast,
/// without allocating for the holes).
void commonFileCases(const std::string& reader, const std::string& ext, const Bytes& good,
                     std::size_t keep, const ReadFn& read, const Expect& sparse_expect) {
  runCase(reader, "empty file", reader + "_empty" + ext, "", read, {{ErrorKind::Format}});
  {
    const std::string dir = (scratch() / (reader + "_dir" + ext)).string();
    std::filesystem::create_directories(dir);
    check(reader, "directory", dir, read(dir), {{ErrorKind::Io}}, 0);
    std::filesystem::remove_all(dir);
  }
  {
    const std::string missing = (scratch() / (reader + "_missing" + ext)).string();
    check(reader, "missing file", missing, read(missing), {{ErrorKind::Io}}, 0);
  }
  if (::geteuid() == 0) {
    tallies()[reader].skipped.insert("no read permission (running as root)");
  } else {
    const std::string path = (scratch() / (reader + "_noperm" + ext)).string();
    writeAll(path, good);
    ::chmod(path.c_str(), 0);
    check(reader, "no read permission", path, read(path), {{ErrorKind::Io}}, good.size());
    ::chmod(path.c_str(), 0600);
    std::filesystem::remove(path);
  }
  {
    const std::string path = (scratch() / (reader + "_sparse" + ext)).string();
    writeAll(path, good.substr(0, keep));
    std::filesystem::resize_file(path, kSparseBytes);
    check(reader, "2 GB sparse file", path, read(path), sparse_expect, keep);
    std::filesystem::remove(path);
  }
}

/// Header cuts (every byte below `header`), body cuts (200 points) and 1000 flips.
void cutAndFlip(const std::string& reader, const std::string& ext, const Bytes& good,
                std::size_t header, const ReadFn& read, const Expect& header_cut,
                const std::function<Expect(std::size_t cut)>& body_cut, const Expect& flip,
                std::size_t header_stride = 1, std::size_t body_cuts = kBodyCuts,
                std::size_t flips = kFlips) {
  header = std::min(header, good.size());
  for (std::size_t at = 0; at < header; at += header_stride)
    runCase(reader, "header cut at " + std::to_string(at), reader + "_cut" + ext,
            good.substr(0, at), read, header_cut);
  for (std::size_t at : bodyCuts(header, good.size(), body_cuts))
    runCase(reader, "body cut at " + std::to_string(at), reader + "_cut" + ext,
            good.substr(0, at), read, body_cut(at));
  forEachFlip(good, flips, reader + ext, [&](const Bytes& b, const std::string& what) {
    runCase(reader, what, reader + "_flip" + ext, b, read, flip);
  });
}

// ---- readers -------------------------------------------------------------------------------

ReadFn loader(io::LoadOptions options = {}) {
  return [options](const std::string& path) {
    return measure([&](Outcome& o) { o = fromRecording(io::loadRecording(path, options), o); });
  };
}

void registerSessionLoader() { io::setSessionRecordingLoader(session::loadSessionRecording); }

// ---- generated files ---------------------------------------------------------------------

Recording steadyRecording(std::size_t n, double rate) {
  Recording r;
  r.rate_hz = rate;
  for (std::size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) / rate;
    r.t_s.push_back(t);
    r.acc_m_s2.emplace_back(0.1 * std::sin(t), -0.2, 9.81);
    r.gyr_rad_s.emplace_back(0.01, 0.02 * std::cos(t), -0.03);
  }
  return r;
}

/// The channels a recording CSV / loader reports non-finite values on, by CSV column.
const std::vector<std::string> kChannels = {"acc_x", "acc_y", "acc_z", "gyr_x", "gyr_y", "gyr_z"};

/// Splits text into lines (without the line ends, the last one kept if not ended).
std::vector<std::string> splitLines(const Bytes& text) {
  std::vector<std::string> out;
  std::size_t at = 0;
  while (at < text.size()) {
    const std::size_t nl = text.find('\n', at);
    if (nl == std::string::npos) {
      out.push_back(text.substr(at));
      break;
    }
    out.push_back(text.substr(at, nl - at));
    at = nl + 1;
  }
  return out;
}
std::vector<std::string> splitFields(const std::string& line, char sep) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : line) {
    if (c == sep) {
      out.push_back(cur);
      cur.clear();
    } else if (c != '\r') {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}
std::string joinFields(const std::vector<std::string>& f, char sep) {
  std::string s;
  for (std::size_t i = 0; i < f.size(); ++i) s += (i ? std::string(1, sep) : "") + f[i];
  return s;
}
/// `text` with field `col` of data line `row` (0 = first line after the header) replaced.
Bytes withField(const Bytes& text, std::size_t row, std::size_t col, const std::string& value,
                char sep = ',') {
  auto lines = splitLines(text);
  auto f = splitFields(lines.at(row + 1), sep);
  f.at(col) = value;
  lines[row + 1] = joinFields(f, sep);
  std::string out;
  for (const auto& l : lines) out += l + "\n";
  return out;
}
std::size_t columnOf(const Bytes& text, const std::string& prefix, char sep = ',') {
  const auto head = splitFields(splitLines(text).at(0), sep);
  for (std::size_t i = 0; i < head.size(); ++i)
    if (head[i].rfind(prefix, 0) == 0) return i;
  ADD_FAILURE() << "no column " << prefix;
  return 0;
}

/// A small BROAD trial (the datasets and attributes readBroadHdf5 needs), `n` samples.
void writeBroad(const std::string& path, std::size_t n, double rate,
                const std::function<void(std::vector<double>& acc, std::vector<double>& gyr,
                                         std::vector<double>& mag)>& edit = {}) {
  std::vector<double> acc(3 * n), gyr(3 * n), mag(3 * n), quat(4 * n), pos(3 * n);
  std::vector<std::uint8_t> mov(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) / rate;
    acc[3 * i + 2] = 9.81;
    acc[3 * i] = 0.1 * std::sin(t);
    gyr[3 * i + 1] = 0.2 * std::cos(t);
    mag[3 * i] = 20;
    mag[3 * i + 2] = -40;
    quat[4 * i] = 1;
    pos[3 * i] = 0.01 * t;
    mov[i] = i % 50 < 25 ? 1 : 0;
  }
  if (edit) edit(acc, gyr, mag);
  const hid_t f = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  auto matrix = [&](const char* name, const std::vector<double>& v, hsize_t cols) {
    const hsize_t dims[2] = {static_cast<hsize_t>(n), cols};
    const hid_t s = H5Screate_simple(2, dims, nullptr);
    const hid_t d = H5Dcreate2(f, name, H5T_IEEE_F64LE, s, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
    H5Dclose(d);
    H5Sclose(s);
  };
  matrix("imu_acc", acc, 3);
  matrix("imu_gyr", gyr, 3);
  matrix("imu_mag", mag, 3);
  matrix("opt_quat", quat, 4);
  matrix("opt_pos", pos, 3);
  {
    const hsize_t dims[1] = {static_cast<hsize_t>(n)};
    const hid_t s = H5Screate_simple(1, dims, nullptr);
    const hid_t d = H5Dcreate2(f, "movement", H5T_STD_U8LE, s, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    H5Dwrite(d, H5T_NATIVE_UINT8, H5S_ALL, H5S_ALL, H5P_DEFAULT, mov.data());
    H5Dclose(d);
    H5Sclose(s);
  }
  {
    const hid_t s = H5Screate(H5S_SCALAR);
    const hid_t a = H5Acreate2(f, "sampling_rate", H5T_IEEE_F64LE, s, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(a, H5T_NATIVE_DOUBLE, &rate);
    H5Aclose(a);
    H5Sclose(s);
  }
  H5Fclose(f);
}

/// A small closed session file: `n` samples at 100 Hz; `edit` may change them before writing.
Result<void> writeSession(const std::string& path, std::size_t n, double meta_rate,
                          const std::function<void(Recording&)>& edit = {}) {
  std::error_code ec;
  std::filesystem::remove(path, ec);
  session::SessionMeta meta;
  meta.sensor_id = "matrix";
  meta.protocol = "ferraris";
  meta.rate_hz = meta_rate;
  session::SessionWriterParams params;
  params.durability = session::Durability::kNormal;
  params.max_block_s = 0.5;
  auto w = session::SessionWriter::create(path, meta, params);
  if (!w) return std::unexpected(w.error());
  Recording chunk = steadyRecording(n, 100.0);
  if (edit) edit(chunk);
  if (auto ok = w->appendSamples(chunk); !ok) return ok;
  return w->close();
}

/// Number tokens of a JSON text: (offset, length).
std::vector<std::pair<std::size_t, std::size_t>> jsonNumbers(const Bytes& text) {
  std::vector<std::pair<std::size_t, std::size_t>> out;
  bool in_string = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (c == '\\') ++i;
      else if (c == '"') in_string = false;
      continue;
    }
    if (c == '"') {
      in_string = true;
    } else if (c == '-' || (c >= '0' && c <= '9')) {
      std::size_t j = i + 1;
      while (j < text.size() && std::string_view("0123456789.eE+-").find(text[j]) != std::string_view::npos) ++j;
      out.emplace_back(i, j - i);
      i = j - 1;
    }
  }
  return out;
}

/// The JSON cases of one file: cuts at every byte of the first 4 KiB and 200 points after,
/// 1000 flips, and every number replaced by NaN (not JSON), 1e999 (out of double range) and
/// -1e308 (huge): the first two must be a Format error (or `number_kinds`), the third may load.
void jsonMatrix(const std::string& reader, const std::string& ext, const Bytes& good,
                const ReadFn& read, std::set<ErrorKind> kinds, std::size_t max_numbers = 64) {
  const auto numbers = jsonNumbers(good);
  std::set<ErrorKind> with_format = kinds;
  with_format.insert(ErrorKind::Format);
  // A cut that removes only trailing white space leaves the whole document.
  const std::size_t last = good.find_last_not_of(" \t\r\n") + 1;
  auto cutExpect = [&](std::size_t at) {
    return at >= last ? Expect{with_format, true} : Expect{with_format};
  };
  const std::size_t header = std::min<std::size_t>(good.size(), 4096);
  for (std::size_t at = 0; at < header; ++at)
    runCase(reader, "cut at " + std::to_string(at), reader + "_cut" + ext, good.substr(0, at), read,
            cutExpect(at));
  for (std::size_t at : bodyCuts(header, good.size()))
    runCase(reader, "cut at " + std::to_string(at), reader + "_cut" + ext, good.substr(0, at), read,
            cutExpect(at));
  forEachFlip(good, kFlips, reader + ext, [&](const Bytes& b, const std::string& what) {
    runCase(reader, what, reader + "_flip" + ext, b, read, {with_format, true});
  });
  const std::size_t step = std::max<std::size_t>(1, numbers.size() / max_numbers);
  for (std::size_t k = 0; k < numbers.size(); k += step) {
    const auto [at, len] = numbers[k];
    for (const char* v : {"NaN", "1e999", "-1e308"}) {
      Bytes b = good;
      b.replace(at, len, v);
      const bool huge_finite = std::string(v) == "-1e308";
      runCase(reader, std::string("number at ") + std::to_string(at) + " -> " + v,
              reader + "_num" + ext, b, read, {with_format, huge_finite});
    }
  }
  commonFileCases(reader, ext, good, good.size(), read, {{ErrorKind::Format}});
}

// ---- the summary ---------------------------------------------------------------------------

class Summary : public ::testing::Environment {
 public:
  void TearDown() override {
    std::size_t total = 0;
    std::cout << "bad-input matrix: reader, cases, errors, loaded (with warnings), crashes, "
                 "hangs, over-allocation, slowest case, peak allocation\n";
    for (const auto& [name, t] : tallies()) {
      total += t.cases;
      std::printf("  %-20s %6zu cases  %6zu errors  %6zu loaded (%zu warned)  crashes 0  hangs %zu"
                  "  over-alloc %zu  slowest %.3f s  peak %.1f MiB\n",
                  name.c_str(), t.cases, t.errors, t.loaded, t.warned, t.hangs, t.over_alloc,
                  t.slowest_s, static_cast<double>(t.peak_bytes) / (1 << 20));
      for (const auto& s : t.skipped) std::printf("  %-20s skipped: %s\n", name.c_str(), s.c_str());
    }
    std::printf("bad-input matrix: %zu cases in total\n", total);
    std::error_code ec;
    std::filesystem::remove_all(scratch(), ec);
  }
};
[[maybe_unused]] ::testing::Environment* const g_summary =
    ::testing::AddGlobalTestEnvironment(new Summary);

const Expect kCut{{ErrorKind::Format}};

// ---- NilsPod .bin --------------------------------------------------------------------------

const std::vector<std::string> kNilsPodFiles = {
    "nilspod/11_2_legacy_sample/NilsPodX-8433_20190412_172203.bin",
    "nilspod/12_0_legacy_sample/NilsPodX-7FAD_20190430_0933.bin",
    "nilspod/14_1_legacy_sample/NilsPodX-4BFA_20190611_1348.bin",
    "nilspod/18_0_sample/NilsPodX-6F13_20210109_162824.bin"};

}  // namespace

TEST(BadInputMatrix, NilsPodEveryFirmwareLayout) {
  for (const auto& rel : kNilsPodFiles) {
    GIMBALLAB_SKIP_WITHOUT_TEST_DATA(rel);
    const Bytes good = readAll(testData(rel));
    const auto* u = reinterpret_cast<const std::uint8_t*>(good.data());
    auto h = io::readNilsPodHeader({u, good.size()}, rel);
    ASSERT_TRUE(h.has_value()) << h.error().message;
    const std::size_t hs = h->header_size, ss = h->sample_size;
    const std::string reader = "nilspod " + h->version_firmware;
    const ReadFn read = loader();
    // A cut in the data: the header's sample count is not reached (or a partial sample).
    auto body = [&](std::size_t) {
      return Expect{{ErrorKind::Format}, true, WarningKind::Truncated};
    };
    cutAndFlip(reader, ".bin", good, hs, read, kCut, body,
               {{ErrorKind::Format}, true});
    // Full-scale raw values in each of the six channels: finite, no NaN warning.
    for (int ch = 0; ch < 6; ++ch) {
      const int block = ch < 3 ? h->offsets[0] : h->offsets[1];
      if (block < 0) continue;
      for (std::uint16_t raw : {std::uint16_t{0x7fff}, std::uint16_t{0x8000}}) {
        Bytes b = good;
        for (std::size_t s = hs; s + ss <= b.size(); s += ss) {
          const std::size_t at = s + static_cast<std::size_t>(block) + 2 * static_cast<std::size_t>(ch % 3);
          b[at] = static_cast<char>(raw & 0xff);
          b[at + 1] = static_cast<char>(raw >> 8);
        }
        const std::string path = (scratch() / "nilspod_full_scale.bin").string();
        writeAll(path, b);
        const Outcome o = read(path);
        check(reader, "full-scale channel " + std::to_string(ch), path, o, {{}, true}, b.size());
        for (const Warning& w : o.warnings) EXPECT_NE(w.kind, WarningKind::NonFinite) << w.message;
      }
    }
    // Counter going backwards and a duplicated counter value (the time comes from it).
    const int co = h->offsets[8];
    ASSERT_GE(co, 0);
    const std::size_t n = (good.size() - hs) / ss;
    ASSERT_GT(n, 40u);
    for (const char* what : {"counter backwards", "duplicate counter"}) {
      Bytes b = good;
      const std::size_t k = n / 2;
      const std::size_t from = hs + (k - (std::string(what) == "counter backwards" ? 5 : 1)) * ss + static_cast<std::size_t>(co);
      const std::size_t to = hs + k * ss + static_cast<std::size_t>(co);
      const std::size_t bytes = ss - static_cast<std::size_t>(co);  // the counter ends the sample
      for (std::size_t i = 0; i < bytes; ++i) b[to + i] = b[from + i];
      runCase(reader, what, "nilspod_time.bin", b, read,
              {{}, true, WarningKind::SamplesLost});
    }
    // A 2 GB file with this header and holes after a few samples: refused at once.
    commonFileCases(reader, ".bin", good, hs + 20 * ss, read, {{ErrorKind::Format}, true, WarningKind::Metadata});
  }
  // Zero sampling-rate code (the header byte that decodes as the rate code); a negative rate
  // cannot be stored (uint8).
  const Bytes good = readAll(testData(kNilsPodFiles[3]));
  const auto* u = reinterpret_cast<const std::uint8_t*>(good.data());
  const auto h = io::readNilsPodHeader({u, good.size()}, "x");
  ASSERT_TRUE(h.has_value());
  bool found = false;
  for (std::size_t at = 1; at < 12 && !found; ++at) {
    Bytes b = good;
    b[at] = static_cast<char>(static_cast<unsigned char>(b[at]) ^ 0x5a);
    const auto* v = reinterpret_cast<const std::uint8_t*>(b.data());
    const auto changed = io::readNilsPodHeader({v, b.size()}, "x");
    if (!changed || changed->rate_code == h->rate_code) continue;
    found = true;
    b[at] = static_cast<char>(static_cast<unsigned char>(good[at]) & ~h->rate_code);
    runCase("nilspod 0.18.0", "rate code 0", "nilspod_rate0.bin", b, loader(), kCut);
  }
  EXPECT_TRUE(found) << "no header byte holds the rate code";
  tallies()["nilspod 0.18.0"].skipped.insert("NaN / Inf: raw int16 samples cannot hold them; negative rate: uint8 code");
}

TEST(BadInputMatrix, NilsPodCorruptedDataset) {
  GIMBALLAB_SKIP_WITHOUT_TEST_DATA("nilspod/corrupted/test_dataset_corrupted.bin");
  const Bytes good = readAll(testData("nilspod/corrupted/test_dataset_corrupted.bin"));
  forEachFlip(good, kFlips / 4, "corrupted", [&](const Bytes& b, const std::string& what) {
    runCase("nilspod corrupted", what, "corrupted_flip.bin", b, loader(), {{ErrorKind::Format}, true});
  });
}

// ---- CSV flavours ----------------------------------------------------------------------------

namespace {

struct CsvFlavour {
  std::string name;
  Bytes text;
  io::LoadOptions options;
  bool has_time = true;  ///< a time column the reader checks
  std::size_t time_col = 0;
};

void csvMatrix(const CsvFlavour& f) {
  const ReadFn read = loader(f.options);
  const std::size_t header = f.text.find('\n') + 1;
  const std::size_t cols = splitFields(f.text.substr(0, header - 1), ',').size();
  // A cut inside the header row leaves no known dialect; a cut in the body either ends on a
  // line end (loads), inside the last number (may load: a shorter number) or leaves a last
  // line with fewer fields, which is a Format error naming the line or a Truncated warning.
  auto body = [&](std::size_t at) {
    const std::size_t line_start = f.text.rfind('\n', at - 1) + 1;
    if (line_start == at) return Expect{{ErrorKind::Format}, true};
    const std::string last = f.text.substr(line_start, at - line_start);
    if (splitFields(last, ',').size() < cols)
      return Expect{{ErrorKind::Format}, true, WarningKind::Truncated};
    return Expect{{ErrorKind::Format}, true};
  };
  std::set<ErrorKind> flip_kinds{ErrorKind::Format, ErrorKind::Units, ErrorKind::Rate};
  cutAndFlip(f.name, ".csv", f.text, header, read, {{ErrorKind::Format, ErrorKind::Units, ErrorKind::Rate}},
             body, {flip_kinds, true});
  // NaN, Inf, -Inf and a number beyond double range in each channel: a non_finite warning on
  // that channel; a huge finite number loads.
  for (const std::string& ch : kChannels) {
    const std::size_t col = columnOf(f.text, ch);
    for (const char* v : {"nan", "inf", "-inf", "1e999"})
      runCase(f.name, ch + " = " + v, f.name + "_nonfinite.csv", withField(f.text, 10, col, v),
              read, {{ErrorKind::Format}, true, WarningKind::NonFinite, ch});
    runCase(f.name, ch + " = 1e300", f.name + "_huge.csv", withField(f.text, 10, col, "1e300"), read,
            {{}, true});
  }
  if (f.has_time) {
    const auto lines = splitLines(f.text);
    const std::string t_earlier = splitFields(lines.at(18), ',').at(f.time_col);
    const std::string t_same = splitFields(lines.at(20), ',').at(f.time_col);
    runCase(f.name, "time backwards", f.name + "_back.csv", withField(f.text, 20, f.time_col, t_earlier),
            read, {{ErrorKind::Format}, true, WarningKind::Timing});
    runCase(f.name, "duplicate time", f.name + "_dup.csv", withField(f.text, 20, f.time_col, t_same),
            read, {{ErrorKind::Format}, true, WarningKind::Timing});
    runCase(f.name, "time NaN", f.name + "_tnan.csv", withField(f.text, 20, f.time_col, "nan"), read,
            {{ErrorKind::Format}, true, WarningKind::Timing});
  } else {
    for (double rate : {0.0, -100.0}) {
      io::LoadOptions o = f.options;
      o.rate_hz = rate;
      runCase(f.name, "rate " + std::to_string(rate), f.name + "_rate.csv", f.text, loader(o),
              {{ErrorKind::Rate, ErrorKind::Usage}});
    }
  }
  commonFileCases(f.name, ".csv", f.text, f.text.size(), read, {{ErrorKind::Format}});
}

}  // namespace

TEST(BadInputMatrix, RecordingCsv) {
  const std::string path = (scratch() / "recording_src.csv").string();
  io::CsvWriteOptions w;
  w.sidecar = false;
  ASSERT_TRUE(io::writeRecordingCsv(steadyRecording(400, 100.0), path, w).has_value());
  csvMatrix({"csv recording", readAll(path), {}, true, 0});
}

TEST(BadInputMatrix, NilsPodLibCsv) {
  GIMBALLAB_SKIP_WITHOUT_TEST_DATA("nilspod/18_0_sample/NilsPodX-6F13_20210109_162824_data.csv");
  csvMatrix({"csv nilspodlib", readAll(testData("nilspod/18_0_sample/NilsPodX-6F13_20210109_162824_data.csv")),
             {}, true, 0});
}

TEST(BadInputMatrix, NilsPodLibCsvWithSampleNumbers) {
  GIMBALLAB_SKIP_WITHOUT_TEST_DATA("imucal/ferraris_example.csv");
  io::LoadOptions o;
  o.rate_hz = 102.4;
  csvMatrix({"csv n_samples", readAll(testData("imucal/ferraris_example.csv")), o, false, 0});
}

TEST(BadInputMatrix, ImucalAnnotatedCsv) {
  GIMBALLAB_SKIP_WITHOUT_TEST_DATA("imucal/annotated_session.csv");
  io::LoadOptions o = *io::parseFromUnits("a.u.,a.u.");
  o.rate_hz = 204.8;
  // The first 600 lines: the whole session's 400 KB take long in 1500 reads.
  const Bytes all = readAll(testData("imucal/annotated_session.csv"));
  std::size_t at = 0;
  for (int i = 0; i < 600; ++i) at = all.find('\n', at) + 1;
  csvMatrix({"csv imucal", all.substr(0, at), o, false, 0});
}

// ---- BROAD HDF5 ------------------------------------------------------------------------------

TEST(BadInputMatrix, BroadGeneratedTrial) {
  const std::string src = (scratch() / "broad_src.hdf5").string();
  writeBroad(src, 300, 286.0);
  const Bytes good = readAll(src);
  const ReadFn read = loader();
  cutAndFlip("broad hdf5", ".hdf5", good, 96, read, kCut,
             [](std::size_t) { return Expect{{ErrorKind::Format}}; }, {{ErrorKind::Format}, true});
  const char* names[3] = {"acc", "gyr", "mag"};
  for (int s = 0; s < 3; ++s)
    for (int axis = 0; axis < 3; ++axis)
      for (double v : {std::nan(""), HUGE_VAL, -HUGE_VAL, 1e300}) {
        const std::string path = (scratch() / "broad_value.hdf5").string();
        writeBroad(path, 300, 286.0, [&](auto& acc, auto& gyr, auto& mag) {
          std::vector<double>* m[3] = {&acc, &gyr, &mag};
          (*m[s])[3 * 17 + static_cast<std::size_t>(axis)] = v;
        });
        const std::string field = std::string(names[s]) + "_" + "xyz"[axis];
        const bool finite = std::isfinite(v);
        check("broad hdf5", field + " = " + std::to_string(v), path, read(path),
              finite ? Expect{{}, true} : Expect{{}, true, WarningKind::NonFinite, field},
              good.size());
      }
  for (double rate : {0.0, -286.0, std::nan("")}) {
    const std::string path = (scratch() / "broad_rate.hdf5").string();
    writeBroad(path, 300, rate);
    check("broad hdf5", "sampling_rate " + std::to_string(rate), path, read(path), Expect{{ErrorKind::Rate}},
          good.size());
  }
  tallies()["broad hdf5"].skipped.insert("time backwards / duplicate: BROAD has no time stamps (t = i / rate)");
  commonFileCases("broad hdf5", ".hdf5", good, 4096, read, kCut);
}

TEST(BadInputMatrix, BroadRealTrialsReducedStride) {
  GIMBALLAB_SKIP_WITHOUT_TEST_DATA("broad/25_disturbed_tapping_B.hdf5");
  const Bytes good = readAll(testData("broad/25_disturbed_tapping_B.hdf5"));
  cutAndFlip("broad hdf5 real", ".hdf5", good, 512, loader(), kCut,
             [](std::size_t) { return Expect{{ErrorKind::Format}}; }, {{ErrorKind::Format}, true}, 4, 50,
             100);
}

// ---- session files ---------------------------------------------------------------------------

TEST(BadInputMatrix, SessionFiles) {
  registerSessionLoader();
  const std::string src = (scratch() / "session_src.gimbal").string();
  ASSERT_TRUE(writeSession(src, 600, 100.0).has_value());
  const Bytes good = readAll(src);
  const ReadFn read = loader();
  // SQLite's header is 100 bytes; a cut anywhere leaves a truncated database.
  cutAndFlip("session", ".gimbal", good, 100, read, kCut,
             [](std::size_t) { return Expect{{ErrorKind::Format}, true, WarningKind::Truncated}; },
             {{ErrorKind::Format}, true});
  for (std::size_t c = 0; c < kChannels.size(); ++c)
    for (double v : {std::nan(""), HUGE_VAL, -HUGE_VAL}) {
      const std::string path = (scratch() / "session_value.gimbal").string();
      auto ok = writeSession(path, 600, 100.0, [&](Recording& r) {
        Eigen::Vector3d& x = c < 3 ? r.acc_m_s2[33] : r.gyr_rad_s[33];
        x[static_cast<Eigen::Index>(c % 3)] = v;
      });
      if (!ok) {  // refused by the writer: no such file can exist
        tallies()["session"].cases++;
        continue;
      }
      check("session", kChannels[c] + " = " + std::to_string(v), path, read(path),
            {{}, true, WarningKind::NonFinite, kChannels[c]}, good.size());
    }
  for (double rate : {0.0, -100.0}) {
    const std::string path = (scratch() / "session_rate.gimbal").string();
    auto ok = writeSession(path, 600, rate);
    if (!ok) {  // refused by the writer (a negative rate): no such file can exist
      EXPECT_NE(ok.error().message.find("rate_hz"), std::string::npos) << ok.error().message;
      EXPECT_EQ(ok.error().kind, ErrorKind::Usage) << ok.error().message;
      EXPECT_EQ(ok.error().where.field, "rate_hz");
      EXPECT_EQ(ok.error().where.file, path);
      tallies()["session"].cases++;
      continue;
    }
    // The rate comes from the time stamps; a stored rate that is none is a metadata problem.
    check("session", "rate " + std::to_string(rate), path, read(path), {{}, true}, good.size());
  }
  {
    const std::string path = (scratch() / "session_dup.gimbal").string();
    auto ok = writeSession(path, 600, 100.0, [](Recording& r) { r.t_s[300] = r.t_s[299]; });
    ASSERT_TRUE(ok.has_value()) << ok.error().message;
    check("session", "duplicate time", path, read(path), {{}, true, WarningKind::Timing}, good.size());
  }
  {
    // The writer refuses time going backwards, so no session file can hold it.
    const std::string path = (scratch() / "session_back.gimbal").string();
    auto ok = writeSession(path, 600, 100.0, [](Recording& r) { r.t_s[300] = r.t_s[290]; });
    ASSERT_FALSE(ok.has_value());
    tallies()["session"].cases++;
  }
  commonFileCases("session", ".gimbal", good, 8192, read, kCut);
}

// ---- JSON formats ----------------------------------------------------------------------------

namespace {
ReadFn calibrationReader() {
  return [](const std::string& path) {
    return measure([&](Outcome& o) { take(o, cal::readCalibrationFile(path)); });
  };
}
}  // namespace

TEST(BadInputMatrix, CalibrationJsonFormat2) {
  GIMBALLAB_SKIP_WITHOUT_TEST_DATA("imucal/example_cal.json");
  jsonMatrix("calibration v2", ".json", readAll(testData("imucal/example_cal.json")), calibrationReader(),
             {ErrorKind::Format});
}

TEST(BadInputMatrix, CalibrationJsonFormat1) {
  GIMBALLAB_SKIP_WITHOUT_TEST_DATA("imucal/example_cal.json");
  auto j = nlohmann::json::parse(readAll(testData("imucal/example_cal.json")));
  j.erase("_format_version");
  j.erase("from_acc_unit");
  j.erase("from_gyr_unit");
  j["gyro_unit"] = j["gyr_unit"];
  j.erase("gyr_unit");
  const Bytes v1 = j.dump(4);
  {
    const std::string path = (scratch() / "cal_v1.json").string();
    writeAll(path, v1);
    auto r = cal::readCalibrationFile(path);
    ASSERT_TRUE(r.has_value()) << r.error().message;
    ASSERT_EQ(r->format_major, 1);
  }
  jsonMatrix("calibration v1", ".json", v1, calibrationReader(), {ErrorKind::Format});
}

TEST(BadInputMatrix, ProtocolJson) {
  const std::string file = gimballab::test::resources("protocols/ferraris-gimbal.json");
  ASSERT_TRUE(std::filesystem::exists(file)) << file;
  jsonMatrix("protocol", ".json", readAll(file),
             [](const std::string& path) {
               return measure([&](Outcome& o) { take(o, protocols::loadProtocolFile(path)); });
             },
             {ErrorKind::Protocol});
}

TEST(BadInputMatrix, DeviceProfiles) {
  const ReadFn read = [](const std::string& path) {
    return measure([&](Outcome& o) { take(o, io::loadDeviceProfile(path)); });
  };
  for (const char* name : {"generic-si.json", "bmi160-raw.json"}) {
    const std::string file = gimballab::test::resources(std::string("devices/") + name);
    ASSERT_TRUE(std::filesystem::exists(file)) << file;
    jsonMatrix("device profile", ".json", readAll(file), read, {});
  }
  // Zero and negative rates and scales.
  auto j = nlohmann::json::parse(readAll(gimballab::test::resources("devices/generic-si.json")));
  for (const char* key : {"rate_hz"})
    for (double v : {0.0, -100.0}) {
      auto k = j;
      k[key] = v;
      runCase("device profile", std::string(key) + " = " + std::to_string(v), "profile_rate.json", k.dump(),
              read, kCut);
    }
}

TEST(BadInputMatrix, ImucalSectionLists) {
  nlohmann::ordered_json plain, pandas;
  for (std::size_t i = 0; i < cal::kFerrarisLabels.size(); ++i) {
    const std::string label(cal::kFerrarisLabels[i]);
    plain[label] = {{"start", 1000 * i + 10}, {"end", 1000 * i + 700}};
    pandas["start"][label] = 1000 * i + 10;
    pandas["end"][label] = 1000 * i + 700;
  }
  const ReadFn read = [](const std::string& path) {
    return measure([&](Outcome& o) { take(o, cal::readSectionsFile(path)); });
  };
  jsonMatrix("section list", ".json", plain.dump(2), read, {ErrorKind::Sections});
  jsonMatrix("section list", "_pandas.json", pandas.dump(), read, {ErrorKind::Sections});
}

TEST(BadInputMatrix, LessonJson) {
  const std::string file = gimballab::test::resources("lessons/01-frames.json");
  ASSERT_TRUE(std::filesystem::exists(file)) << file;
  jsonMatrix("lesson", ".json", readAll(file),
             [](const std::string& path) {
               return measure([&](Outcome& o) { take(o, lessons::loadLesson(path)); });
             },
             {});
}

// ---- the live decoders (bytes, not files) ----------------------------------------------------

TEST(BadInputMatrix, DeviceLines) {
  io::DeviceProfile profile;  // g, deg/s, 100 Hz
  std::string text = "# banner\n";
  const std::size_t n = 300;
  for (std::size_t i = 0; i < n; ++i) {
    char line[160];
    std::snprintf(line, sizeof line, "%zu,0.01,-0.02,1.0,0.5,-0.25,%.3f\n", 10 * i, 0.001 * static_cast<double>(i));
    text += line;
  }
  Tally& t = tallies()["device lines"];
  auto decode = [&](const std::string& bytes, const std::string& what, std::int64_t want_samples,
                    std::int64_t want_malformed, int want_restarts = -1) {
    io::DeviceLineDecoder d(profile);
    std::int64_t samples = 0;
    const Outcome o = measure([&](Outcome&) {
      samples += static_cast<std::int64_t>(d.feed(bytes).n());
      samples += static_cast<std::int64_t>(d.flushPartial().n());
    });
    ++t.cases;
    t.slowest_s = std::max(t.slowest_s, o.seconds);
    EXPECT_LT(o.seconds, kCaseSeconds) << what;
    EXPECT_LT(o.peak_bytes, kBaseAllocBytes) << what;
    EXPECT_EQ(samples, d.sampleCount()) << what;
    if (want_samples >= 0) { EXPECT_EQ(samples, want_samples) << what; }
    if (want_malformed >= 0) { EXPECT_EQ(d.malformedCount(), want_malformed) << what; }
    if (want_restarts >= 0) { EXPECT_EQ(d.restarts(), want_restarts) << what; }
    const auto bad = d.takeMalformed();
    EXPECT_EQ(static_cast<std::int64_t>(bad.size()), d.malformedCount()) << what;
    for (const auto& m : bad) EXPECT_GT(m.line_no, 0) << what;
    if (d.malformedCount() > 0) ++t.errors; else ++t.loaded;
  };
  decode(text, "whole", static_cast<std::int64_t>(n), 0, 0);
  // Cuts: every byte of the banner and first line, 200 points after; the lines before the cut
  // are samples and the cut line is a sample (a shorter number) or one malformed line.
  const std::size_t first_end = text.find('\n', text.find('\n') + 1) + 1;
  auto cutCase = [&](std::size_t at) {
    const std::string part = text.substr(0, at);
    const std::int64_t complete = static_cast<std::int64_t>(std::count(part.begin(), part.end(), '\n')) - 1;
    io::DeviceLineDecoder d(profile);
    const auto got = static_cast<std::int64_t>(d.feed(part).n() + d.flushPartial().n());
    ++t.cases;
    EXPECT_GE(got, std::max<std::int64_t>(complete, 0)) << "cut at " << at;
    EXPECT_LE(got + d.malformedCount(), std::max<std::int64_t>(complete, 0) + 1) << "cut at " << at;
  };
  for (std::size_t at = 0; at < first_end; ++at) cutCase(at);
  for (std::size_t at : bodyCuts(first_end, text.size())) cutCase(at);
  forEachFlip(text, kFlips, "device lines", [&](const std::string& b, const std::string& what) {
    decode(b, what, -1, -1);
  });
  // NaN, Inf and huge numbers in each field: that line is malformed, the others are samples.
  for (std::size_t col = 1; col <= 6; ++col)
    for (const char* v : {"nan", "inf", "-inf", "1e999", "1e308"}) {
      // 1e308 g is beyond double range in m/s^2; 1e308 deg/s is not in rad/s.
      const bool bad = std::string(v) != "1e308" || col <= 3;
      auto lines = splitLines(text);
      auto f = splitFields(lines[50], ',');
      f[col] = v;
      lines[50] = joinFields(f, ',');
      std::string b;
      for (const auto& l : lines) b += l + "\n";
      decode(b, "field " + std::to_string(col) + " = " + v, static_cast<std::int64_t>(n) - (bad ? 1 : 0),
             bad ? 1 : 0);
    }
  // Time going backwards is a device restart; a duplicate time stamp is a sample.
  {
    auto lines = splitLines(text);
    auto f = splitFields(lines[150], ',');
    f[0] = "5";
    lines[150] = joinFields(f, ',');
    std::string b;
    for (const auto& l : lines) b += l + "\n";
    decode(b, "time backwards", static_cast<std::int64_t>(n), 0, 1);
    f[0] = splitFields(lines[149], ',')[0];
    lines[150] = joinFields(f, ',');
    b.clear();
    for (const auto& l : lines) b += l + "\n";
    decode(b, "duplicate time", static_cast<std::int64_t>(n), 0, 0);
  }
  // Zero and negative nominal rates are refused by the profile.
  for (double rate : {0.0, -100.0}) {
    io::DeviceProfile p;
    p.rate_hz = rate;
    ++t.cases;
    EXPECT_FALSE(p.validate().empty()) << rate;
  }
  decode("", "empty", 0, 0);
}

TEST(BadInputMatrix, NilsPodBleCodec) {
  namespace ble = io::nilspod_ble;
  Tally& t = tallies()["nilspod ble codec"];
  ble::SensorConfig cfg;
  auto cfg_bytes = ble::encodeSensorConfig(cfg);
  ASSERT_TRUE(cfg_bytes.has_value());
  auto rate_bytes = ble::encodeSamplingRate(102.4);
  ASSERT_TRUE(rate_bytes.has_value());
  const ble::Bytes state = ble::encodeSystemState({});
  auto run = [&](const std::string& what, const std::function<bool()>& f) {
    bool ok = false;
    const Outcome o = measure([&](Outcome&) { ok = f(); });
    ++t.cases;
    t.slowest_s = std::max(t.slowest_s, o.seconds);
    EXPECT_LT(o.seconds, kCaseSeconds) << what;
    EXPECT_LT(o.peak_bytes, kBaseAllocBytes) << what;
    if (ok) ++t.loaded; else ++t.errors;
  };
  auto parseAll = [&](const ble::Bytes& c, const ble::Bytes& r, const ble::Bytes& s) {
    ble::SensorConfig into;
    auto a = ble::parseSensorConfig(c, into);
    auto b = ble::parseSamplingRate(r);
    auto d = ble::parseSystemState(s);
    for (const Error* e : {a ? nullptr : &a.error(), b ? nullptr : &b.error(), d ? nullptr : &d.error()})
      if (e != nullptr) { EXPECT_EQ(e->kind, ErrorKind::Protocol) << e->message; }
    if (a) { EXPECT_GE(into.sample_size, ble::minimumSampleSize(into.sensors)); }
    return a && b && d;
  };
  for (std::size_t at = 0; at <= cfg_bytes->size(); ++at)
    run("config cut", [&] { return parseAll(ble::Bytes(cfg_bytes->begin(), cfg_bytes->begin() + static_cast<std::ptrdiff_t>(at)), *rate_bytes, state); });
  for (std::size_t at = 0; at <= state.size(); ++at)
    run("state cut", [&] { return parseAll(*cfg_bytes, *rate_bytes, ble::Bytes(state.begin(), state.begin() + static_cast<std::ptrdiff_t>(at))); });
  run("rate empty", [&] { return parseAll(*cfg_bytes, {}, state); });
  // Samples: a notification of 10 samples, cut at every byte and flipped.
  ble::Bytes note;
  for (std::uint16_t i = 0; i < 10; ++i) {
    const std::int16_t g[3] = {1, -2, 3}, a[3] = {0, 0, 2048};
    const auto s = ble::encodeSample(cfg, g, a, i);
    note.insert(note.end(), s.begin(), s.end());
  }
  for (std::size_t at = 0; at <= note.size(); ++at)
    run("notification cut at " + std::to_string(at), [&] {
      ble::PacketDecoder d(cfg);
      const auto rec = d.decode(std::span(note.data(), at));
      const bool whole = at > 0 && at % static_cast<std::size_t>(cfg.sample_size) == 0;
      EXPECT_EQ(rec.n(), whole ? at / static_cast<std::size_t>(cfg.sample_size) : 0u) << at;
      EXPECT_EQ(d.malformed(), whole ? 0 : 1) << at;
      EXPECT_TRUE(rec.checkConsistent().empty());
      return whole;
    });
  std::string all(note.begin(), note.end());
  all.append(cfg_bytes->begin(), cfg_bytes->end());
  all.append(state.begin(), state.end());
  forEachFlip(all, kFlips, "ble", [&](const std::string& b, const std::string& what) {
    const ble::Bytes u(b.begin(), b.end());
    run(what, [&] {
      const ble::Bytes c(u.begin() + static_cast<std::ptrdiff_t>(note.size()),
                         u.begin() + static_cast<std::ptrdiff_t>(note.size() + cfg_bytes->size()));
      const ble::Bytes s(u.end() - static_cast<std::ptrdiff_t>(state.size()), u.end());
      ble::SensorConfig into = cfg;
      if (parseSensorConfig(c, into)) {
        ble::PacketDecoder d(into);
        const auto rec = d.decode(std::span(u.data(), note.size()));
        EXPECT_TRUE(rec.checkConsistent().empty()) << what;
        for (std::size_t i = 0; i < rec.n(); ++i)
          EXPECT_TRUE(rec.acc_m_s2[i].allFinite() && rec.gyr_rad_s[i].allFinite()) << what;
      }
      return parseAll(c, *rate_bytes, s);
    });
  });
}
