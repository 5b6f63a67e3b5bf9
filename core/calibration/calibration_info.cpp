#include "core/calibration/calibration_info.hpp"

#include "core/io/file_util.hpp"

#include "core/atomic_file.hpp"
#include "core/json_text.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>

#include "core/math/rotation.hpp"

namespace gimballab::core::calibration {

namespace {

std::string lower(std::string_view s) {
  std::string out(s);
  std::transform(out.begin(), out.end(), out.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return out;
}

Result<double> numberAt(const nlohmann::json& v, const std::string& where) {
  if (!v.is_number())
    return fail(where + ": expected a number, found " + std::string(v.type_name()));
  const double d = v.get<double>();
  if (!std::isfinite(d)) return fail(where + ": number is not finite");
  return d;
}

Result<Eigen::Matrix3d> readMatrix(const nlohmann::json& j, const char* key,
                                   const std::string& where) {
  const std::string field = where + ": field '" + key + "'";
  if (!j.contains(key)) return fail(field + " is missing");
  const auto& m = j.at(key);
  if (!m.is_array() || m.size() != 3) return fail(field + ": expected a 3x3 nested list");
  Eigen::Matrix3d out;
  for (int r = 0; r < 3; ++r) {
    const auto& row = m.at(static_cast<std::size_t>(r));
    if (!row.is_array() || row.size() != 3)
      return fail(field + ": row " + std::to_string(r) + " is not a list of 3 numbers");
    for (int c = 0; c < 3; ++c) {
      auto v = numberAt(row.at(static_cast<std::size_t>(c)),
                        field + "[" + std::to_string(r) + "][" + std::to_string(c) + "]");
      if (!v) return std::unexpected(v.error());
      out(r, c) = *v;
    }
  }
  return out;
}

Result<Eigen::Vector3d> readVector(const nlohmann::json& j, const char* key,
                                   const std::string& where) {
  const std::string field = where + ": field '" + key + "'";
  if (!j.contains(key)) return fail(field + " is missing");
  const auto& v = j.at(key);
  if (!v.is_array() || v.size() != 3) return fail(field + ": expected a list of 3 numbers");
  Eigen::Vector3d out;
  for (int i = 0; i < 3; ++i) {
    auto x = numberAt(v.at(static_cast<std::size_t>(i)), field + "[" + std::to_string(i) + "]");
    if (!x) return std::unexpected(x.error());
    out(i) = *x;
  }
  return out;
}

/// Optional string field: absent or null -> nullopt; other non-strings are an error.
Result<std::optional<std::string>> readOptString(const nlohmann::json& j, const char* key,
                                                 const std::string& where) {
  if (!j.contains(key) || j.at(key).is_null()) return std::optional<std::string>{};
  if (!j.at(key).is_string()) return fail(where + ": field '" + key + "' must be a string or null");
  return std::optional<std::string>{j.at(key).get<std::string>()};
}

/// Major version of "2", "2.0", "2.0.0", ...; error for anything else.
Result<int> majorOf(const std::string& version, const std::string& where) {
  int major = 0;
  const char* begin = version.data();
  const char* end = begin + version.size();
  const auto [ptr, ec] = std::from_chars(begin, end, major);
  if (ec != std::errc() || ptr == begin || (ptr != end && *ptr != '.'))
    return fail(where + ": _format_version '" + version + "' is not a version number");
  return major;
}

nlohmann::ordered_json matrixJson(const Eigen::Matrix3d& m) {
  nlohmann::ordered_json out = nlohmann::ordered_json::array();
  for (int r = 0; r < 3; ++r) out.push_back({m(r, 0), m(r, 1), m(r, 2)});
  return out;
}

nlohmann::ordered_json vectorJson(const Eigen::Vector3d& v) { return {v(0), v(1), v(2)}; }

nlohmann::ordered_json optString(const std::optional<std::string>& s) {
  return s ? nlohmann::ordered_json(*s) : nlohmann::ordered_json(nullptr);
}

}  // namespace

std::string_view calTypeName(CalType type) {
  return type == CalType::Turntable ? "Turntable" : "Ferraris";
}

Result<CalType> calTypeFromName(std::string_view name) {
  const std::string l = lower(name);
  if (l == "ferraris") return CalType::Ferraris;
  if (l == "turntable") return CalType::Turntable;
  return fail("unknown calibration type '" + std::string(name) +
              "' (expected Ferraris or Turntable)");
}

std::vector<std::string> CalibrationInfo::validate() const {
  std::vector<std::string> problems;
  const auto check = [&](const auto& m, const char* name) {
    if (!m.allFinite()) problems.push_back(std::string(name) + " has non-finite entries");
  };
  check(K_a, "K_a");
  check(R_a, "R_a");
  check(b_a, "b_a");
  check(K_g, "K_g");
  check(R_g, "R_g");
  check(K_ga, "K_ga");
  check(b_g, "b_g");
  const auto singular = [&](const Eigen::Matrix3d& m, const char* name) {
    if (m.allFinite() && !(std::abs(m.determinant()) > 1e-300))
      problems.push_back(std::string(name) + " is singular");
  };
  singular(K_a, "K_a");
  singular(R_a, "R_a");
  singular(K_g, "K_g");
  singular(R_g, "R_g");
  return problems;
}

Eigen::Vector3d CalibrationInfo::calibrateAcc(const Eigen::Vector3d& acc_raw) const {
  return (R_a.inverse() * K_a.inverse()) * (acc_raw - b_a);
}

Eigen::Vector3d CalibrationInfo::calibrateGyr(const Eigen::Vector3d& gyr_raw,
                                              const Eigen::Vector3d& acc_cal) const {
  return (R_g.inverse() * K_g.inverse()) * (gyr_raw - K_ga * acc_cal - b_g);
}

Result<CalibrationRead> calibrationFromJson(const nlohmann::json& j, const std::string& where) {
  if (!j.is_object()) return fail(where + ": calibration JSON must be an object");
  CalibrationRead out;
  CalibrationInfo& info = out.info;

  if (j.contains("_format_version") && !j.at("_format_version").is_null()) {
    if (!j.at("_format_version").is_string())
      return fail(where + ": _format_version must be a string");
    out.format_version = j.at("_format_version").get<std::string>();
    auto major = majorOf(out.format_version, where);
    if (!major) return std::unexpected(major.error());
    if (*major > 2)
      return fail(where + ": calibration format " + out.format_version +
                  " is newer than the supported " + std::string(kCalFormatVersion) +
                  "; update GimbalLab to read it");
    if (*major < 1)
      return fail(where + ": calibration format " + out.format_version + " is not supported");
    out.format_major = *major;
    if (*major == 2 && out.format_version != "2" && out.format_version != "2.0" &&
        out.format_version != "2.0.0")
      out.notices.push_back(where + ": calibration format " + out.format_version +
                            " is newer than " + std::string(kCalFormatVersion) +
                            "; unknown fields are ignored");
  } else {
    out.format_major = 1;
  }

  if (!j.contains("cal_type") || !j.at("cal_type").is_string())
    return fail(where + ": field 'cal_type' is missing or not a string");
  auto type = calTypeFromName(j.at("cal_type").get<std::string>());
  if (!type) return fail(where + ": field 'cal_type': " + type.error().message);
  info.cal_type = *type;

  const char* gyr_key = out.format_major == 1 ? "gyro_unit" : "gyr_unit";
  if (out.format_major == 1 && !j.contains("gyro_unit") && j.contains("gyr_unit"))
    gyr_key = "gyr_unit";
  auto acc_unit = readOptString(j, "acc_unit", where);
  auto gyr_unit = readOptString(j, gyr_key, where);
  if (!acc_unit) return std::unexpected(acc_unit.error());
  if (!gyr_unit) return std::unexpected(gyr_unit.error());
  info.acc_unit = acc_unit->value_or("m/s^2");
  info.gyr_unit = gyr_unit->value_or("deg/s");

  auto from_acc = readOptString(j, "from_acc_unit", where);
  auto from_gyr = readOptString(j, "from_gyr_unit", where);
  auto comment = readOptString(j, "comment", where);
  if (!from_acc) return std::unexpected(from_acc.error());
  if (!from_gyr) return std::unexpected(from_gyr.error());
  if (!comment) return std::unexpected(comment.error());
  info.from_acc_unit = *from_acc;
  info.from_gyr_unit = *from_gyr;
  info.comment = *comment;

  struct M {
    const char* key;
    Eigen::Matrix3d* m;
  };
  for (const M& m : {M{"K_a", &info.K_a}, M{"R_a", &info.R_a}, M{"K_g", &info.K_g},
                     M{"R_g", &info.R_g}, M{"K_ga", &info.K_ga}}) {
    auto v = readMatrix(j, m.key, where);
    if (!v) return std::unexpected(v.error());
    *m.m = *v;
  }
  auto b_a = readVector(j, "b_a", where);
  if (!b_a) return std::unexpected(b_a.error());
  auto b_g = readVector(j, "b_g", where);
  if (!b_g) return std::unexpected(b_g.error());
  info.b_a = *b_a;
  info.b_g = *b_g;

  if (out.format_major == 1)
    out.notices.push_back(
        where + ": calibration format 1 (no _format_version, 'gyro_unit') converted to format " +
        std::string(kCalFormatVersion) +
        "; it does not say which units it applies to (from_acc_unit / from_gyr_unit unknown): "
        "check them and save the calibration again");

  const auto problems = info.validate();
  if (!problems.empty()) return fail(where + ": " + problems.front());
  return out;
}

Result<CalibrationRead> readCalibrationFile(const std::string& path) {
  auto j = io::readJsonFile(path, std::uint64_t{16} << 20, "a calibration file");
  if (!j) return std::unexpected(j.error());
  auto r = calibrationFromJson(*j, path);
  if (!r) return std::unexpected(io::contentErrorOf(r.error(), path));
  return r;
}

nlohmann::ordered_json calibrationToJson(const CalibrationInfo& info) {
  nlohmann::ordered_json j;
  j["acc_unit"] = info.acc_unit;
  j["gyr_unit"] = info.gyr_unit;
  j["from_acc_unit"] = optString(info.from_acc_unit);
  j["from_gyr_unit"] = optString(info.from_gyr_unit);
  j["comment"] = optString(info.comment);
  j["K_a"] = matrixJson(info.K_a);
  j["R_a"] = matrixJson(info.R_a);
  j["b_a"] = vectorJson(info.b_a);
  j["K_g"] = matrixJson(info.K_g);
  j["R_g"] = matrixJson(info.R_g);
  j["K_ga"] = matrixJson(info.K_ga);
  j["b_g"] = vectorJson(info.b_g);
  j["cal_type"] = std::string(calTypeName(info.cal_type));
  j["_format_version"] = std::string(kCalFormatVersion);
  return j;
}

Result<std::string> calibrationToJsonString(const CalibrationInfo& info) {
  for (const auto& p : info.validate())
    if (p.find("non-finite") != std::string::npos)
      return fail("calibration cannot be written: " + p);
  // nlohmann writes doubles as the shortest string that reads back to the same value, like
  // Python's json module, so the file round-trips bit for bit.
  return jsonText(calibrationToJson(info), 4);
}

Result<void> writeCalibrationFile(const CalibrationInfo& info, const std::string& path) {
  auto text = calibrationToJsonString(info);
  if (!text) return fail(path + ": " + text.error().message);
  return writeFileAtomic(path, *text);  // the old file or the whole new one, never a part
}

Result<double> gyrFactorToCalUnit(const std::string& recording_unit, const std::string& cal_unit) {
  if (recording_unit == cal_unit) return 1.0;
  if (recording_unit == "rad/s" && cal_unit == "deg/s") return math::kDegPerRad;
  if (recording_unit == "deg/s" && cal_unit == "rad/s") return math::kRadPerDeg;
  return fail("the calibration applies to gyr in '" + cal_unit +
              "' (from_gyr_unit) but the recording's gyr is in '" + recording_unit + "'");
}

Result<Recording> applyCalibration(const Recording& rec, const CalibrationInfo& cal,
                                   const ApplyOptions& options) {
  if (const auto problems = cal.validate(); !problems.empty())
    return fail("calibration: " + problems.front());
  if (const auto bad = rec.checkConsistent(); !bad.empty()) return fail("recording: " + bad);
  if (cal.acc_unit != "m/s^2" || cal.gyr_unit != "deg/s")
    return fail("calibration outputs acc in '" + cal.acc_unit + "' and gyr in '" + cal.gyr_unit +
                "'; only m/s^2 and deg/s are supported");
  double gyr_factor = 1.0;
  if (!cal.from_acc_unit || !cal.from_gyr_unit) {
    if (!options.allow_unknown_from_units)
      return fail(
          "calibration does not state which units it applies to (from_acc_unit / from_gyr_unit are "
          "null, "
          "format-1 file); the recording is in acc '" +
          rec.units.acc + "', gyr '" + rec.units.gyr +
          "'; set the from-units in the calibration file");
  } else {
    if (rec.units.acc != *cal.from_acc_unit)
      return fail("the calibration applies to acc in '" + *cal.from_acc_unit +
                  "' (from_acc_unit) but the recording's acc is in '" + rec.units.acc + "'");
    auto f = gyrFactorToCalUnit(rec.units.gyr, *cal.from_gyr_unit);
    if (!f) return std::unexpected(f.error());
    gyr_factor = *f;
  }

  Recording out = rec;
  const Eigen::Matrix3d acc_mat = cal.R_a.inverse() * cal.K_a.inverse();
  const Eigen::Matrix3d gyr_mat = cal.R_g.inverse() * cal.K_g.inverse();
  for (std::size_t i = 0; i < rec.n(); ++i) {
    const Eigen::Vector3d acc = acc_mat * (rec.acc_m_s2[i] - cal.b_a);
    const Eigen::Vector3d gyr_dps =
        gyr_mat * (rec.gyr_rad_s[i] * gyr_factor - cal.K_ga * acc - cal.b_g);
    out.acc_m_s2[i] = acc;
    out.gyr_rad_s[i] = gyr_dps * math::kRadPerDeg;
  }
  out.units = SampleUnits{};
  out.metadata["calibration"] =
      std::string(calTypeName(cal.cal_type)) + " calibration applied (from acc '" +
      cal.from_acc_unit.value_or("?") + "', gyr '" + cal.from_gyr_unit.value_or("?") + "')";
  return out;
}

}  // namespace gimballab::core::calibration
