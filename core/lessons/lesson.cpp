#include "core/lessons/lesson.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "core/io/file_util.hpp"
#include "core/resource_paths.hpp"

namespace gimballab::core::lessons {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::unexpected<Error> bad(const std::string& file, const std::string& field, const std::string& what) {
  return fail(ErrorKind::Format, file + ": " + field + ": " + what, Where{file, std::nullopt, field});
}

Result<std::string> text(const json& j, const char* key, const std::string& file, const std::string& path,
                         bool required) {
  const std::string field = path.empty() ? key : path + "." + key;
  if (!j.contains(key)) {
    if (required) return bad(file, field, "missing");
    return std::string();
  }
  if (!j.at(key).is_string()) return bad(file, field, "must be text");
  std::string s = j.at(key).get<std::string>();
  if (required && s.find_first_not_of(" \t\n") == std::string::npos) return bad(file, field, "is empty");
  return s;
}

Result<void> onlyKeys(const json& j, std::initializer_list<const char*> keys, const std::string& file,
                      const std::string& path) {
  for (auto it = j.begin(); it != j.end(); ++it)
    if (std::none_of(keys.begin(), keys.end(), [&](const char* k) { return it.key() == k; }))
      return bad(file, path.empty() ? it.key() : path + "." + it.key(), "unknown key");
  return {};
}

}  // namespace

const char* experimentName(ExperimentKind k) {
  switch (k) {
    case ExperimentKind::Representations: return "representations";
    case ExperimentKind::GimbalLock: return "gimbal_lock";
    case ExperimentKind::SensorView: return "sensor_view";
    case ExperimentKind::Drift: return "drift";
    case ExperimentKind::Ferraris: return "ferraris";
    case ExperimentKind::Steps: return "steps";
  }
  return "?";
}

std::optional<ExperimentKind> experimentFromName(const std::string& name) {
  for (auto k : {ExperimentKind::Representations, ExperimentKind::GimbalLock, ExperimentKind::SensorView,
                 ExperimentKind::Drift, ExperimentKind::Ferraris, ExperimentKind::Steps})
    if (name == experimentName(k)) return k;
  return std::nullopt;
}

const std::vector<ExperimentParam>& experimentParams(ExperimentKind k) {
  static const std::vector<ExperimentParam> none;
  static const std::vector<ExperimentParam> drift = {
      {"bias_dps", "deg/s", "gyro bias", 0.5, 0.0, 5.0},
      {"noise", "x BMI160", "sensor noise", 1.0, 0.0, 20.0},
      {"duration_s", "s", "duration", 60.0, 10.0, 300.0},
      {"swing_deg", "deg", "turns of the gimbal", 40.0, 0.0, 90.0},
  };
  static const std::vector<ExperimentParam> ferraris = {
      {"scale_pct", "%", "scale error", 2.0, 0.0, 10.0},
      {"misalignment_deg", "deg", "misalignment", 1.0, 0.0, 5.0},
      {"acc_bias_m_s2", "m/s^2", "acc bias", 0.1, 0.0, 1.0},
      {"gyr_bias_dps", "deg/s", "gyro bias", 0.5, 0.0, 5.0},
  };
  static const std::vector<ExperimentParam> steps = {
      {"gimbal_error", "x typical", "gimbal construction errors", 1.0, 0.0, 5.0},
      {"repetitions", "", "repetitions", 2.0, 1.0, 5.0},
  };
  switch (k) {
    case ExperimentKind::Drift: return drift;
    case ExperimentKind::Ferraris: return ferraris;
    case ExperimentKind::Steps: return steps;
    default: return none;
  }
}

Result<Lesson> lessonFromJson(const json& j, const std::string& file) {
  if (!j.is_object()) return bad(file, "(top level)", "a lesson is a JSON object");
  if (auto k = onlyKeys(j, {"id", "title", "summary", "order", "slides"}, file, ""); !k) return std::unexpected(k.error());
  Lesson l;
  l.file = file;
  auto id = text(j, "id", file, "", true);
  if (!id) return std::unexpected(id.error());
  if (id->find_first_not_of("abcdefghijklmnopqrstuvwxyz0123456789-_") != std::string::npos)
    return bad(file, "id", "'" + *id + "': use lower-case letters, digits, '-' and '_'");
  l.id = *id;
  auto title = text(j, "title", file, "", true);
  if (!title) return std::unexpected(title.error());
  l.title = *title;
  auto summary = text(j, "summary", file, "", false);
  if (!summary) return std::unexpected(summary.error());
  l.summary = *summary;
  if (j.contains("order")) {
    if (!j.at("order").is_number_integer()) return bad(file, "order", "must be a whole number");
    l.order = j.at("order").get<int>();
  }
  if (!j.contains("slides")) return bad(file, "slides", "missing");
  if (!j.at("slides").is_array() || j.at("slides").empty()) return bad(file, "slides", "must be a list of at least one slide");
  for (std::size_t i = 0; i < j.at("slides").size(); ++i) {
    const json& s = j.at("slides")[i];
    const std::string path = "slides[" + std::to_string(i) + "]";
    if (!s.is_object()) return bad(file, path, "a slide is a JSON object");
    if (auto k = onlyKeys(s, {"title", "text", "gimbal", "experiment"}, file, path); !k) return std::unexpected(k.error());
    Slide slide;
    auto st = text(s, "title", file, path, true);
    if (!st) return std::unexpected(st.error());
    slide.title = *st;
    auto tx = text(s, "text", file, path, true);
    if (!tx) return std::unexpected(tx.error());
    slide.text = *tx;
    if (s.contains("gimbal")) {
      const json& g = s.at("gimbal");
      const std::string gp = path + ".gimbal";
      if (!g.is_object()) return bad(file, gp, "must be an object with bearing_deg, outer_deg, inner_deg");
      if (auto k = onlyKeys(g, {"bearing_deg", "outer_deg", "inner_deg"}, file, gp); !k) return std::unexpected(k.error());
      gimbal::DialAngles d;
      for (auto [key, target] : {std::pair{"bearing_deg", &d.bearing_deg}, std::pair{"outer_deg", &d.outer_deg},
                                 std::pair{"inner_deg", &d.inner_deg}}) {
        if (!g.contains(key)) continue;
        if (!g.at(key).is_number() || !std::isfinite(g.at(key).get<double>()))
          return bad(file, gp + "." + key, "must be a number of degrees");
        *target = g.at(key).get<double>();
        if (std::abs(*target) > 360.0) return bad(file, gp + "." + key, "must be within -360..360 deg");
      }
      slide.gimbal = d;
    }
    if (s.contains("experiment")) {
      const json& e = s.at("experiment");
      const std::string ep = path + ".experiment";
      if (!e.is_object()) return bad(file, ep, "must be an object with kind and params");
      if (auto k = onlyKeys(e, {"kind", "params"}, file, ep); !k) return std::unexpected(k.error());
      auto kind = text(e, "kind", file, ep, true);
      if (!kind) return std::unexpected(kind.error());
      const auto k = experimentFromName(*kind);
      if (!k)
        return bad(file, ep + ".kind",
                   "'" + *kind + "' is no experiment (representations, gimbal_lock, sensor_view, drift, ferraris, steps)");
      Experiment x;
      x.kind = *k;
      for (const auto& p : experimentParams(*k)) x.params[p.name] = p.def;
      if (e.contains("params")) {
        const json& ps = e.at("params");
        if (!ps.is_object()) return bad(file, ep + ".params", "must be an object of numbers");
        for (auto it = ps.begin(); it != ps.end(); ++it) {
          const std::string pp = ep + ".params." + it.key();
          const auto& specs = experimentParams(*k);
          const auto spec = std::find_if(specs.begin(), specs.end(), [&](const auto& sp) { return sp.name == it.key(); });
          if (spec == specs.end()) return bad(file, pp, "not a parameter of the " + *kind + " experiment");
          if (!it.value().is_number()) return bad(file, pp, "must be a number");
          const double v = it.value().get<double>();
          if (!std::isfinite(v) || v < spec->min || v > spec->max) {
            std::ostringstream os;
            os << "must be within " << spec->min << ".." << spec->max << (spec->unit.empty() ? "" : " ") << spec->unit;
            return bad(file, pp, os.str());
          }
          x.params[it.key()] = v;
        }
      }
      slide.experiment = std::move(x);
    }
    l.slides.push_back(std::move(slide));
  }
  return l;
}

Result<Lesson> loadLesson(const std::string& path) {
  auto j = io::readJsonFile(path, std::uint64_t{16} << 20, "a lesson file");
  if (!j) return std::unexpected(j.error());
  return lessonFromJson(*j, path);
}

namespace {
void addFolder(const std::string& dir, LessonSet& set, std::set<std::string>& ids) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return;
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.is_regular_file() && e.path().extension() == ".json") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  for (const auto& f : files) {
    auto l = loadLesson(f.string());
    if (!l) {
      set.errors.push_back(l.error());
      continue;
    }
    if (ids.insert(l->id).second) set.lessons.push_back(std::move(*l));
  }
}
void sortCourse(LessonSet& set) {
  std::stable_sort(set.lessons.begin(), set.lessons.end(), [](const Lesson& a, const Lesson& b) {
    return a.order != b.order ? a.order < b.order : a.id < b.id;
  });
}
}  // namespace

LessonSet loadLessons(const std::string& dir) {
  LessonSet set;
  std::set<std::string> ids;
  addFolder(dir, set, ids);
  sortCourse(set);
  return set;
}

LessonSet loadCourse() {
  LessonSet set;
  std::set<std::string> ids;
  for (const auto& dir : dataSearchPath("lessons")) addFolder(dir, set, ids);
  sortCourse(set);
  return set;
}

}  // namespace gimballab::core::lessons
