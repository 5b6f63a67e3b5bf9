#include "core/calibration/calibration_store.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <system_error>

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

Result<std::string> CalibrationStore::save(const CalibrationInfo& info,
                                           const std::string& sensor_id, CalTime time) const {
  if (const auto why = sensorIdProblem(sensor_id); !why.empty())
    return fail(ErrorKind::Usage, "calibration store: " + why, {m_root, {}, "sensor_id", {}});
  const std::string id = lowerId(sensor_id);
  const fs::path dir = fs::path(m_root) / id / std::string(calTypeName(info.cal_type));
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) return fail("calibration store: cannot create " + dir.string() + ": " + ec.message());
  const fs::path file =
      dir / (id + "_" + formatCalTime(std::chrono::floor<std::chrono::minutes>(time)) + ".json");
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
    const std::string stem = it->path().stem().string();
    if (stem.size() != id.size() + 17 || lowerId(stem.substr(0, id.size())) != id ||
        stem[id.size()] != '_')
      continue;
    auto t = parseCalTime(stem.substr(id.size() + 1));
    if (!t) continue;
    auto cal = readCalibrationFile(it->path().string());
    if (!cal) {
      if (skipped) skipped->push_back(cal.error().message);
      continue;
    }
    if (type && cal->info.cal_type != *type) continue;
    out.push_back({it->path().string(), id, cal->info.cal_type, *t});
  }
  if (ec) return fail("calibration store: cannot read " + base.string() + ": " + ec.message());
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) {
    return a.time != b.time ? a.time < b.time : a.path < b.path;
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
    // Oldest first, so on a tie the earlier calibration stays.
    if (!best || d < best_d) {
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

}  // namespace gimballab::core::calibration
