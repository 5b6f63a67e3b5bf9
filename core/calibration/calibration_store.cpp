#include "core/calibration/calibration_store.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <cstring>
#include <system_error>
#include <thread>

#include "core/atomic_file.hpp"
#include "core/io/file_util.hpp"

namespace gimballab::core::calibration {

namespace fs = std::filesystem;

namespace {

std::string lowerId(const std::string& id) {
  std::string out = id;
  std::transform(out.begin(), out.end(), out.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return out;
}

}  // namespace

std::string sensorIdProblem(const std::string& id) {
  if (id.empty()) return "the sensor id is empty";
  if (id.size() > 64) return "sensor id '" + id + "' is longer than 64 characters";
  for (const unsigned char c : id)
    if (!(std::isalnum(c) != 0 || c == '-' || c == '_'))
      return "sensor id '" + id + "' may contain only letters, digits, '-' and '_' (it names the store's folder)";
  if (id.front() == '-') return "sensor id '" + id + "' must not start with '-'";
  return {};
}

namespace {

bool readInt(const std::string& s, std::size_t pos, std::size_t len, int& out) {
  if (pos + len > s.size()) return false;
  for (std::size_t i = pos; i < pos + len; ++i)
    if (!std::isdigit(static_cast<unsigned char>(s[i]))) return false;
  std::from_chars(s.data() + pos, s.data() + pos + len, out);
  return true;
}

std::string two(int v) { return (v < 10 ? "0" : "") + std::to_string(v); }

}  // namespace

std::string formatCalTime(CalTime t) {
  const auto day = std::chrono::floor<std::chrono::days>(t);
  const std::chrono::year_month_day ymd{day};
  const std::chrono::hh_mm_ss hms{t - day};
  return std::to_string(static_cast<int>(ymd.year())) + "-" +
         two(static_cast<int>(static_cast<unsigned>(ymd.month()))) + "-" +
         two(static_cast<int>(static_cast<unsigned>(ymd.day()))) + "_" +
         two(static_cast<int>(hms.hours().count())) + "-" +
         two(static_cast<int>(hms.minutes().count()));
}

Result<CalTime> parseCalTime(const std::string& text) {
  int y = 0, mo = 0, d = 0, h = 0, mi = 0, s = 0;
  const bool date = readInt(text, 0, 4, y) && text.size() > 10 && text[4] == '-' &&
                    readInt(text, 5, 2, mo) && text[7] == '-' && readInt(text, 8, 2, d);
  bool ok = false;
  if (date && text[10] == '_') {
    ok =
        text.size() == 16 && readInt(text, 11, 2, h) && text[13] == '-' && readInt(text, 14, 2, mi);
  } else if (date && (text[10] == 'T' || text[10] == ' ')) {
    ok =
        readInt(text, 11, 2, h) && text.size() >= 16 && text[13] == ':' && readInt(text, 14, 2, mi);
    if (ok && text.size() >= 19 && text[16] == ':') ok = readInt(text, 17, 2, s);
  }
  const std::chrono::year_month_day ymd{std::chrono::year{y},
                                        std::chrono::month{static_cast<unsigned>(mo)},
                                        std::chrono::day{static_cast<unsigned>(d)}};
  if (!ok || !ymd.ok() || h > 23 || mi > 59 || s > 60)
    return fail("'" + text + "' is not a time of the form YYYY-MM-DD_HH-MM or YYYY-MM-DDTHH:MM:SS");
  return CalTime{std::chrono::sys_days{ymd}} + std::chrono::hours{h} + std::chrono::minutes{mi} +
         std::chrono::seconds{s};
}

CalibrationStore::CalibrationStore(std::string root) : m_root(std::move(root)) {}

namespace {

/// An exclusive flock() on {root}/.lock, released when destroyed (also when the process dies).
class StoreLock {
 public:
  static Result<StoreLock> acquire(const fs::path& root, int timeout_ms) {
    const std::string file = (root / ".lock").string();
    StoreLock lock;
    lock.m_fd = ::open(file.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
    if (lock.m_fd < 0)
      return fail(ErrorKind::Io,
                  "calibration store: cannot open its lock file " + file + ": " +
                      std::strerror(errno),
                  {file});
    const auto deadline =
        std::chrono::steady_clock::now() + std::chrono::milliseconds(std::max(0, timeout_ms));
    while (::flock(lock.m_fd, LOCK_EX | LOCK_NB) != 0) {
      if (errno != EWOULDBLOCK && errno != EINTR)
        return fail(ErrorKind::Io,
                    "calibration store: cannot lock " + file + ": " + std::strerror(errno), {file});
      if (std::chrono::steady_clock::now() >= deadline)
        return fail(ErrorKind::State,
                    "calibration store " + root.string() + ": locked by another process for " +
                        std::to_string(timeout_ms) + " ms (" + file + "); try again",
                    {file});
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    return lock;
  }
  StoreLock(StoreLock&& o) noexcept : m_fd(o.m_fd) { o.m_fd = -1; }
  StoreLock& operator=(StoreLock&&) = delete;
  StoreLock(const StoreLock&) = delete;
  ~StoreLock() {
    if (m_fd >= 0) ::close(m_fd);  // closing the last descriptor releases the flock
  }

 private:
  StoreLock() = default;
  int m_fd = -1;
};

/// Sequence number of a stem "{id}_{time}" (1) or "{id}_{time}_{N}" (N >= 2); 0 if neither.
int stemSequence(const std::string& stem, const std::string& id, CalTime* time) {
  const std::size_t base = id.size() + 17;  // id, '_', "YYYY-MM-DD_HH-MM"
  if (stem.size() < base || lowerId(stem.substr(0, id.size())) != id || stem[id.size()] != '_')
    return 0;
  auto t = parseCalTime(stem.substr(id.size() + 1, 16));
  if (!t) return 0;
  int seq = 1;
  if (stem.size() > base) {
    if (stem[base] != '_' || stem.size() > base + 6) return 0;
    int n = 0;
    const char* first = stem.data() + base + 1;
    const char* last = stem.data() + stem.size();
    const auto [end, err] = std::from_chars(first, last, n);
    if (err != std::errc() || end != last || n < 2 || *first == '0') return 0;
    seq = n;
  }
  *time = *t;
  return seq;
}

}  // namespace

Result<std::string> CalibrationStore::save(const CalibrationInfo& info,
                                           const std::string& sensor_id, CalTime time) const {
  if (const auto why = sensorIdProblem(sensor_id); !why.empty())
    return fail(ErrorKind::Usage, "calibration store: " + why, {m_root, {}, "sensor_id", {}});
  const std::string id = lowerId(sensor_id);
  const fs::path dir = fs::path(m_root) / id / std::string(calTypeName(info.cal_type));
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec)
    return fail(ErrorKind::Io,
                "calibration store: cannot create the folder " + dir.string() + ": " + ec.message(),
                {dir.string()});
  auto lock = StoreLock::acquire(m_root, m_lock_timeout_ms);
  if (!lock) return std::unexpected(lock.error());
  // Under the lock no other process picks a name, so the first free one stays ours.
  const std::string stem = id + "_" + formatCalTime(std::chrono::floor<std::chrono::minutes>(time));
  fs::path file = dir / (stem + ".json");
  for (int n = 2; fs::exists(file, ec) || fs::is_symlink(file, ec); ++n) {
    if (n > 99999)
      return fail(ErrorKind::Io, "calibration store: too many calibrations named " + stem,
                  {dir.string()});
    file = dir / (stem + "_" + std::to_string(n) + ".json");
  }
  if (auto w = writeCalibrationFile(info, file.string()); !w) return std::unexpected(w.error());
  return file.string();
}

Result<std::vector<StoredCalibration>> CalibrationStore::list(
    const std::string& sensor_id, std::optional<CalType> type,
    std::vector<std::string>* skipped) const {
  if (const auto why = sensorIdProblem(sensor_id); !why.empty())
    return fail(ErrorKind::Usage, "calibration store: " + why, {m_root, {}, "sensor_id", {}});
  const std::string id = lowerId(sensor_id);
  std::vector<StoredCalibration> out;
  const fs::path base = fs::path(m_root) / id;
  std::error_code ec;
  if (!fs::is_directory(base, ec)) return out;
  for (auto it = fs::recursive_directory_iterator(base, ec);
       !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
    if (!it->is_regular_file(ec) || it->path().extension() != ".json") continue;
    CalTime t{};
    const int seq = stemSequence(it->path().stem().string(), id, &t);
    if (seq == 0) continue;
    auto cal = readCalibrationFile(it->path().string());
    if (!cal) {
      if (skipped) skipped->push_back(cal.error().message);
      continue;
    }
    if (type && cal->info.cal_type != *type) continue;
    out.push_back({it->path().string(), id, cal->info.cal_type, t, seq});
  }
  if (ec) return fail("calibration store: cannot read " + base.string() + ": " + ec.message());
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) {
    if (a.time != b.time) return a.time < b.time;
    return a.sequence != b.sequence ? a.sequence < b.sequence : a.path < b.path;
  });
  return out;
}

Result<StoredCalibration> CalibrationStore::closest(const std::string& sensor_id, CalTime time,
                                                    CalSearch search,
                                                    std::optional<CalType> type) const {
  auto all = list(sensor_id, type);
  if (!all) return std::unexpected(all.error());
  const StoredCalibration* best = nullptr;
  std::chrono::seconds best_d{};
  for (const auto& c : *all) {
    if (search == CalSearch::Before && c.time > time) continue;
    if (search == CalSearch::After && c.time < time) continue;
    const auto d = c.time > time ? c.time - time : time - c.time;
    // Oldest first, so on a tie the earlier calibration stays; of one minute, the last saved.
    if (!best || d < best_d || (d == best_d && c.time == best->time)) {
      best = &c;
      best_d = d;
    }
  }
  if (!best) {
    const char* side = search == CalSearch::Before  ? " before "
                       : search == CalSearch::After ? " after "
                                                    : " for ";
    return fail("calibration store " + m_root + ": no " +
                (type ? std::string(calTypeName(*type)) + " " : std::string()) +
                "calibration of sensor '" + lowerId(sensor_id) + "'" +
                (search == CalSearch::Closest ? "" : side + formatCalTime(time)));
  }
  return *best;
}

Result<StoredCalibration> CalibrationStore::closestForRecording(const Recording& rec,
                                                                CalSearch search,
                                                                std::optional<CalType> type) const {
  const std::string where = rec.source_path.empty() ? std::string("recording") : rec.source_path;
  if (rec.sensor_id.empty())
    return fail(where + ": the sensor id is unknown, cannot pick its calibration");
  if (rec.first_sample_unix_s && std::isfinite(*rec.first_sample_unix_s)) {
    const CalTime t{std::chrono::seconds{static_cast<long long>(std::floor(*rec.first_sample_unix_s))}};
    return closest(rec.sensor_id, t, search, type);
  }
  if (rec.start_time_utc.empty())
    return fail(where + ": the recording time is unknown, cannot pick the closest calibration");
  auto t = parseCalTime(rec.start_time_utc);
  if (!t) return fail(where + ": recording time " + t.error().message);
  return closest(rec.sensor_id, *t, search, type);
}

std::vector<std::string> CalibrationStore::sensors() const {
  std::vector<std::string> out;
  std::error_code ec;
  for (auto it = fs::directory_iterator(m_root, ec); !ec && it != fs::directory_iterator(); it.increment(ec)) {
    if (!it->is_directory(ec)) continue;
    const std::string id = it->path().filename().string();
    if (!sensorIdProblem(id).empty()) continue;
    if (auto l = list(id); l && !l->empty()) out.push_back(id);
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::string qualityPathOf(const std::string& calibration_path) {
  fs::path p(calibration_path);
  return (p.parent_path() / (p.stem().string() + ".quality.json")).string();
}

Result<void> saveQualityBeside(const std::string& calibration_path, const std::string& quality_json) {
  return writeFileAtomic(qualityPathOf(calibration_path), quality_json);
}

std::string storedGrade(const std::string& calibration_path) {
  auto j = io::readJsonFile(qualityPathOf(calibration_path), 16u << 20, "calibration quality");
  if (!j || !j->is_object()) return {};
  const auto it = j->find("grade");
  if (it == j->end() || !it->is_string()) return {};
  const std::string g = it->get<std::string>();
  return g == "pass" || g == "warn" || g == "fail" ? g : std::string();
}

}  // namespace gimballab::core::calibration
