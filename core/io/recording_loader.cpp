#include "core/io/recording_loader.hpp"

#include "core/sample_timing.hpp"

#include <algorithm>
#include <cstring>
#include <mutex>

#include "core/io/broad_reader.hpp"
#include "core/io/file_util.hpp"
#include "core/io/nilspod_reader.hpp"
#include "core/io/recording_csv.hpp"

namespace gimballab::core::io {

namespace {

// HOOK(core/session): the session module registers gimballab::core::session's reader of
// session files through setSessionRecordingLoader(); io does not link against session.
std::mutex g_session_mutex;
SessionRecordingLoader& sessionLoader() {
  static SessionRecordingLoader loader;
  return loader;
}

constexpr std::size_t kProbeBytes = 4096;

bool hasSqliteSignature(const std::string& b) {
  static const char kSig[16] = {'S', 'Q', 'L', 'i', 't', 'e', ' ', 'f',
                                'o', 'r', 'm', 'a', 't', ' ', '3', '\0'};
  return b.size() >= 16 && std::memcmp(b.data(), kSig, 16) == 0;
}

std::string firstLine(const std::string& b) {
  std::string line = b.substr(0, b.find('\n'));
  if (!line.empty() && line.back() == '\r') line.pop_back();
  return line;
}

bool looksLikeText(const std::string& b) {
  if (b.empty()) return false;
  for (unsigned char c : b)
    if (c < 0x09 || (c > 0x0d && c < 0x20) || c == 0x7f) return false;
  return true;
}

std::string printable(const std::string& s, std::size_t max_n = 60) {
  std::string out;
  for (unsigned char c : s.substr(0, max_n))
    out.push_back(c >= 0x20 && c < 0x7f ? static_cast<char>(c) : '?');
  if (s.size() > max_n) out += "...";
  return out;
}

/// Format tag, or "unknown: <why>" (shared by detectFormat and loadRecording).
std::string classify(const std::string& path) {
  auto size = fileSize(path);
  if (!size) return "unknown: " + size.error().message;
  if (*size == 0) return "unknown: empty file (0 bytes)";
  auto probe = readFilePrefix(path, kProbeBytes);
  if (!probe) return "unknown: " + probe.error().message;
  const std::string& b = *probe;
  if (hasHdf5Signature(b)) return "hdf5-broad";
  if (hasSqliteSignature(b)) return "session";
  if (detectCsvDialect(b) != CsvDialect::kUnknown) return "csv";
  const auto* bytes = reinterpret_cast<const std::uint8_t*>(b.data());
  const std::string why_not_nilspod = nilsPodImplausibility({bytes, b.size()});
  if (why_not_nilspod.empty()) return "nilspod";
  if (looksLikeText(b.substr(0, 512)))
    return "unknown: a text file whose first line '" + printable(firstLine(b)) +
           "' is not the header row of a known recording CSV (t_s,acc_x_m_s2,...; NilsPodLib; "
           "imucal)";
  return "unknown: no HDF5 or SQLite signature, not a CSV, and not a NilsPod .bin (" +
         why_not_nilspod + ")";
}

}  // namespace

void setSessionRecordingLoader(SessionRecordingLoader loader) {
  std::lock_guard lock(g_session_mutex);
  sessionLoader() = std::move(loader);
}

std::string detectFormat(const std::string& path) { return classify(path); }

Result<LoadOptions> parseFromUnits(const std::string& value, LoadOptions base) {
  const auto comma = value.find(',');
  if (comma == std::string::npos || comma == 0 || comma + 1 >= value.size() ||
      value.find(',', comma + 1) != std::string::npos)
    return fail("--from-units '" + value + "': expected ACC,GYR (e.g. a.u.,a.u. or m/s^2,deg/s)");
  base.from_acc_unit = value.substr(0, comma);
  base.from_gyr_unit = value.substr(comma + 1);
  return base;
}

namespace {
Result<Recording> loadAny(const std::string& path, const LoadOptions& options);
}  // namespace

Result<Recording> loadRecording(const std::string& path, const LoadOptions& options) {
  auto rec = loadAny(path, options);
  if (!rec) {
    // Every reader's failure names the file; what is not an I/O, units, rate or cancel problem
    // is the content not being what its format requires.
    Error e = rec.error();
    if (e.kind == ErrorKind::Other) e.kind = ErrorKind::Format;
    if (e.where.file.empty()) e.where.file = path;
    return std::unexpected(std::move(e));
  }
  // One check for every reader: NaN / Inf samples are read, never silently.
  if (rec)
    for (auto& w : nonFiniteSampleWarnings(*rec)) rec->warnings.push_back(std::move(w));
  // And what the time stamps show (gaps, steps that do not increase, irregular steps), once
  // per recording, where the reader did not say so itself (core/sample_timing.hpp).
  if (rec) addTimingWarnings(*rec, path);
  return rec;
}

namespace {
Result<Recording> loadAny(const std::string& path, const LoadOptions& options) {
  auto size = fileSize(path);
  if (!size) return std::unexpected(size.error());
  if (auto dense = checkNotSparse(path, *size); !dense) return std::unexpected(dense.error());
  if (auto readable = readFilePrefix(path, 1); !readable) return std::unexpected(readable.error());
  const std::string format = classify(path);
  const ProgressFn& progress = options.progress;
  // Readers without their own reporting: a call at start and one at the end.
  auto whole = [&](auto&& read) -> Result<Recording> {
    if (progress && !progress(0.0)) return fail(ErrorKind::Cancelled, std::string(kCancelledMessage), {path});
    auto rec = read();
    if (rec && progress && !progress(1.0)) return fail(ErrorKind::Cancelled, std::string(kCancelledMessage), {path});
    return rec;
  };
  if (format == "hdf5-broad") return whole([&] { return readBroadHdf5(path); });
  if (format == "nilspod") return readNilsPod(path, progress);
  if (format == "csv") {
    CsvReadOptions csv;
    csv.from_acc_unit = options.from_acc_unit;
    csv.from_gyr_unit = options.from_gyr_unit;
    csv.rate_hz = options.rate_hz;
    csv.progress = progress;
    return readRecordingCsv(path, csv);
  }
  if (format == "session") {
    SessionRecordingLoader loader;
    {
      std::lock_guard lock(g_session_mutex);
      loader = sessionLoader();
    }
    if (loader) return whole([&] { return loader(path); });
    return fail(path +
                ": a GimbalLab session file (SQLite); session files are read through core/session");
  }
  const std::string why = format.rfind("unknown: ", 0) == 0 ? format.substr(9) : format;
  if (why.rfind(path, 0) == 0) return fail("not a recognised recording: " + why);
  return fail(path + ": not a recognised recording: " + why);
}
}  // namespace

}  // namespace gimballab::core::io
