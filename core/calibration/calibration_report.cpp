#include "core/calibration/calibration_report.hpp"

#include <algorithm>
#include <cmath>

namespace gimballab::core::calibration {

namespace {

using nlohmann::json;

constexpr int kBiasDecimals = 4;
constexpr int kScaleDecimals = 5;
constexpr int kDegDecimals = 3;
constexpr int kConfidenceDecimals = 2;

json vec(const Eigen::Vector3d& v) { return {v(0), v(1), v(2)}; }

json angles(const ColumnAnglesDeg& a) { return {{"xy", a.xy}, {"xz", a.xz}, {"yz", a.yz}}; }

double worst(const ColumnAnglesDeg& a) {
  return std::max({std::abs(a.xy), std::abs(a.xz), std::abs(a.yz)});
}

json optionalNumber(const std::optional<double>& v) { return v ? json(*v) : json(nullptr); }

void putGrade(json& j, const GradedItem& g) {
  j["grade"] = gradeName(g.grade);
  j["grade_reasons"] = g.reasons;
}

std::string accUnit(const CalibrationInfo& c) { return c.from_acc_unit.value_or(c.acc_unit); }
std::string gyrUnit(const CalibrationInfo& c) { return c.from_gyr_unit.value_or(c.gyr_unit); }

std::string triple(const Eigen::Vector3d& v, int decimals) {
  return "(" + formatFixed(v.x(), decimals) + ", " + formatFixed(v.y(), decimals) + ", " +
         formatFixed(v.z(), decimals) + ")";
}

/// Reads a JSON value with the type of `fallback`; a missing or null key gives `fallback`.
template <class T>
T get(const json& o, const char* key, const T& fallback, const std::string& where,
      std::optional<Error>& error) {
  if (!o.is_object() || !o.contains(key) || o.at(key).is_null()) return fallback;
  try {
    return o.at(key).get<T>();
  } catch (const json::exception&) {
    if (!error)
      error = Error{
          where + ": " + key + " has the wrong type", ErrorKind::Format, {where, {}, key, {}}};
    return fallback;
  }
}

Eigen::Vector3d getVec(const json& o, const char* key, const std::string& where,
                       std::optional<Error>& error) {
  const auto v = get<std::vector<double>>(o, key, {}, where, error);
  if (v.empty()) return Eigen::Vector3d::Zero();
  if (v.size() != 3) {
    if (!error)
      error = Error{
          where + ": " + key + " must have 3 entries", ErrorKind::Format, {where, {}, key, {}}};
    return Eigen::Vector3d::Zero();
  }
  return {v[0], v[1], v[2]};
}

ColumnAnglesDeg getAngles(const json& o, const char* key, const std::string& where,
                          std::optional<Error>& error) {
  ColumnAnglesDeg a;
  if (!o.contains(key)) return a;
  const json& j = o.at(key);
  a.xy = get(j, "xy", 0.0, where, error);
  a.xz = get(j, "xz", 0.0, where, error);
  a.yz = get(j, "yz", 0.0, where, error);
  return a;
}

SampleRange getRange(const json& o, const std::string& where, std::optional<Error>& error) {
  const auto start = get<std::size_t>(o, "start", 0, where, error);
  const auto end = get<std::size_t>(o, "end", start, where, error);
  return {start, std::max(start, end)};
}

}  // namespace

CalibrationGrades gradeCalibration(const FerrarisResult& r, const GradeLimits& limits) {
  CalibrationGrades g;
  g.overall = gradeResult(r, limits);
  for (const auto& s : r.quality.statics) g.statics.push_back(gradeStatic(s, limits));
  for (const auto& s : r.quality.rotations)
    g.rotations.push_back(gradeRotation(s, r.expected_angle_deg, limits));
  return g;
}

CalibrationOutcome makeCalibrationOutcome(FerrarisResult r, SectionOrigin origin,
                                          std::string description, const GradeLimits& limits) {
  CalibrationOutcome c;
  c.grades = gradeCalibration(r, limits);
  c.result = std::move(r);
  c.origin = origin;
  c.origin_description = std::move(description);
  return c;
}

CalibrationOutcome ungradedOutcome(const CalibrationInfo& info) {
  CalibrationOutcome c;
  c.result.info = info;
  c.result.quality.R_a_non_orthogonality_deg = columnNonOrthogonalityDeg(info.R_a);
  c.result.quality.R_g_non_orthogonality_deg = columnNonOrthogonalityDeg(info.R_g);
  c.graded = false;
  return c;
}

json qualityToJson(const FerrarisResult& r, const CalibrationGrades& grades) {
  json statics = json::array(), rotations = json::array();
  for (std::size_t k = 0; k < r.quality.statics.size(); ++k) {
    const auto& s = r.quality.statics[k];
    json e = {{"label", s.label},
              {"start", s.range.start},
              {"end", s.range.end},
              {"n_samples", s.range.size()},
              {"acc_mean", vec(s.acc_mean)},
              {"acc_norm_mean", s.acc_norm_mean},
              {"acc_norm_std_rel", s.acc_norm_std_rel},
              {"gyr_mean", vec(s.gyr_mean)},
              {"gyr_std", s.gyr_std},
              {"gyr_std_dps", optionalNumber(s.gyr_std_dps)},
              {"position_tilt_deg", s.position_tilt_deg},
              {"acc_cal_norm_m_s2", s.acc_cal_norm_m_s2},
              {"acc_cal_error_m_s2", s.acc_cal_error_m_s2},
              {"motion", s.motion},
              {"confidence", s.confidence}};
    putGrade(e, k < grades.statics.size() ? grades.statics[k] : GradedItem{});
    statics.push_back(std::move(e));
  }
  for (std::size_t k = 0; k < r.quality.rotations.size(); ++k) {
    const auto& q = r.quality.rotations[k];
    json e = {{"label", q.label},
              {"start", q.range.start},
              {"end", q.range.end},
              {"n_samples", q.range.size()},
              {"integral_raw", vec(q.integral_raw)},
              {"angle_raw_deg", optionalNumber(q.angle_raw_deg)},
              {"axis", vec(q.axis)},
              {"axis_dominance", q.axis_dominance},
              {"axis_offset_deg", q.axis_offset_deg},
              {"integral_cal_deg", vec(q.integral_cal_deg)},
              {"angle_cal_deg", q.angle_cal_deg},
              {"sense_matches", q.sense_matches},
              {"confidence", q.confidence},
              {"gaps", q.gaps},
              {"gap_time_s", q.gap_time_s},
              {"longest_gap_s", q.longest_gap_s}};
    putGrade(e, k < grades.rotations.size() ? grades.rotations[k] : GradedItem{});
    rotations.push_back(std::move(e));
  }
  json j = {{"static", statics},
            {"rotations", rotations},
            {"R_a_non_orthogonality_deg", angles(r.quality.R_a_non_orthogonality_deg)},
            {"R_g_non_orthogonality_deg", angles(r.quality.R_g_non_orthogonality_deg)},
            {"reversed_rotation", r.quality.reversed_rotation},
            {"confidence", r.quality.confidence},
            {"warnings", r.warnings},
            {"expected_angle_deg", r.expected_angle_deg},
            {"rate_hz", r.rate_hz},
            {"gravity_m_s2", r.gravity_m_s2}};
  putGrade(j, grades.overall);
  return j;
}

Result<void> qualityFromJson(const json& j, const std::string& where, FerrarisResult& r) {
  if (!j.is_object())
    return fail(ErrorKind::Format, where + ": the quality figures must be a JSON object", {where});
  std::optional<Error> error;
  const char* staticKey = j.contains("static") ? "static" : "statics";
  if (!j.contains(staticKey) && !j.contains("rotations"))
    return fail(ErrorKind::Format, where + ": no 'static' or 'rotations' figures",
                {where, {}, "static", {}});
  FerrarisQuality q;
  for (const auto& e : get<json>(j, staticKey, json::array(), where, error)) {
    StaticSectionQuality s;
    s.label = get<std::string>(e, "label", "", where, error);
    s.range = getRange(e, where, error);
    s.acc_mean = getVec(e, "acc_mean", where, error);
    s.acc_norm_mean = get(e, "acc_norm_mean", 0.0, where, error);
    s.acc_norm_std_rel = get(e, "acc_norm_std_rel", 0.0, where, error);
    s.gyr_mean = getVec(e, "gyr_mean", where, error);
    s.gyr_std = get(e, "gyr_std", 0.0, where, error);
    if (e.contains("gyr_std_dps") && e.at("gyr_std_dps").is_number())
      s.gyr_std_dps = e.at("gyr_std_dps").get<double>();
    s.position_tilt_deg = get(e, "position_tilt_deg", 0.0, where, error);
    s.acc_cal_norm_m_s2 = get(e, "acc_cal_norm_m_s2", 0.0, where, error);
    s.acc_cal_error_m_s2 = get(e, "acc_cal_error_m_s2", 0.0, where, error);
    s.motion = get(e, "motion", false, where, error);
    s.confidence = get(e, "confidence", 0.0, where, error);
    q.statics.push_back(std::move(s));
  }
  for (const auto& e : get<json>(j, "rotations", json::array(), where, error)) {
    RotationSectionQuality s;
    s.label = get<std::string>(e, "label", "", where, error);
    s.range = getRange(e, where, error);
    s.integral_raw = getVec(e, "integral_raw", where, error);
    if (e.contains("angle_raw_deg") && e.at("angle_raw_deg").is_number())
      s.angle_raw_deg = e.at("angle_raw_deg").get<double>();
    s.axis = getVec(e, "axis", where, error);
    s.axis_dominance = get(e, "axis_dominance", 0.0, where, error);
    s.axis_offset_deg = get(e, "axis_offset_deg", 0.0, where, error);
    s.integral_cal_deg = getVec(e, "integral_cal_deg", where, error);
    s.angle_cal_deg = get(e, "angle_cal_deg", 0.0, where, error);
    s.sense_matches = get(e, "sense_matches", true, where, error);
    s.gaps = get(e, "gaps", std::size_t{0}, where, error);
    s.gap_time_s = get(e, "gap_time_s", 0.0, where, error);
    s.longest_gap_s = get(e, "longest_gap_s", 0.0, where, error);
    s.confidence = get(e, "confidence", 0.0, where, error);
    q.rotations.push_back(std::move(s));
  }
  q.R_a_non_orthogonality_deg = getAngles(j, "R_a_non_orthogonality_deg", where, error);
  q.R_g_non_orthogonality_deg = getAngles(j, "R_g_non_orthogonality_deg", where, error);
  if (!j.contains("R_a_non_orthogonality_deg"))
    q.R_a_non_orthogonality_deg = columnNonOrthogonalityDeg(r.info.R_a);
  if (!j.contains("R_g_non_orthogonality_deg"))
    q.R_g_non_orthogonality_deg = columnNonOrthogonalityDeg(r.info.R_g);
  q.reversed_rotation = get(j, "reversed_rotation", false, where, error);
  double confidence = 1.0;
  for (const auto& s : q.statics) confidence = std::min(confidence, s.confidence);
  for (const auto& s : q.rotations) confidence = std::min(confidence, s.confidence);
  q.confidence = get(j, "confidence", confidence, where, error);
  const auto warnings = get<std::vector<std::string>>(j, "warnings", {}, where, error);
  const double expected = get(j, "expected_angle_deg", r.expected_angle_deg, where, error);
  const double rate = get(j, "rate_hz", r.rate_hz, where, error);
  const double gravity = get(j, "gravity_m_s2", r.gravity_m_s2, where, error);
  if (error) return std::unexpected(*error);
  for (const auto& s : q.statics) r.sections.set(s.label, s.range);
  for (const auto& s : q.rotations) r.sections.set(s.label, s.range);
  r.quality = std::move(q);
  r.warnings = warnings;
  r.expected_angle_deg = expected;
  r.rate_hz = rate;
  r.gravity_m_s2 = gravity;
  return {};
}

ResultTable calibrationTable(const CalibrationOutcome& c) {
  const auto& info = c.result.info;
  const auto& q = c.result.quality;
  const GradeLimits limits;
  ResultTable t;
  t.title = std::string(calTypeName(info.cal_type)) + " calibration" +
            (c.origin_description.empty() ? std::string() : ", " + c.origin_description);
  t.headers = {"Quantity", "x", "y", "z", "Unit", "Grade"};
  t.keys = {"quantity", "x", "y", "z", "unit", "grade"};
  const auto vecRow = [&](const char* name, const Eigen::Vector3d& v, int decimals,
                          const std::string& unit) {
    t.addRow({Cell::label(name), Cell::number(v.x(), decimals), Cell::number(v.y(), decimals),
              Cell::number(v.z(), decimals), Cell::label(unit), Cell::label("")});
  };
  vecRow("Accelerometer bias b_a", info.b_a, kBiasDecimals, accUnit(info));
  vecRow("Accelerometer scale diag(K_a)", info.K_a.diagonal(), kScaleDecimals, "");
  vecRow("Gyroscope bias b_g", info.b_g, kBiasDecimals, gyrUnit(info));
  vecRow("Gyroscope scale diag(K_g)", info.K_g.diagonal(), kScaleDecimals, "");
  for (const auto& [name, a] :
       {std::pair{"Non-orthogonality R_a (xy, xz, yz)", q.R_a_non_orthogonality_deg},
        std::pair{"Non-orthogonality R_g (xy, xz, yz)", q.R_g_non_orthogonality_deg}})
    t.addRow({Cell::label(name), Cell::number(a.xy, kDegDecimals), Cell::number(a.xz, kDegDecimals),
              Cell::number(a.yz, kDegDecimals), Cell::label("deg"),
              Cell::label(c.graded ? gradeName(gradeValue(worst(a), limits.non_orth_deg_warn,
                                                          limits.non_orth_deg_fail))
                                   : "")});
  if (c.graded) {
    t.addRow({Cell::label("Confidence"), Cell::number(q.confidence, kConfidenceDecimals)});
    for (std::size_t k = 0; k < q.statics.size() && k < c.grades.statics.size(); ++k)
      t.addRow({Cell::label("Section " + q.statics[k].label),
                {},
                {},
                {},
                {},
                Cell::label(gradeName(c.grades.statics[k].grade))});
    for (std::size_t k = 0; k < q.rotations.size() && k < c.grades.rotations.size(); ++k)
      t.addRow({Cell::label("Section " + q.rotations[k].label),
                {},
                {},
                {},
                {},
                Cell::label(gradeName(c.grades.rotations[k].grade))});
    t.addRow(
        {Cell::label("Overall"), {}, {}, {}, {}, Cell::label(gradeName(c.grades.overall.grade))});
  }
  t.notes.push_back(
      "Biases in the recording's units (the calibration's from-units); K_a, K_g dimensionless; "
      "non-orthogonality: 90 deg minus the angle between each pair of columns of R_a, R_g.");
  if (c.graded) {
    t.notes.push_back(
        "Grades: pass, warn (worth a look) or fail (do not use the result as it is).");
    for (const auto& why : c.grades.overall.reasons) t.notes.push_back(why);
  } else {
    t.notes.push_back("No quality figures were stored with this calibration: it is not graded.");
  }
  return t;
}

ResultTable sectionQualityTable(const CalibrationOutcome& c) {
  const auto& q = c.result.quality;
  ResultTable t;
  t.title = "Calibration sections";
  t.headers = {"Section",           "Samples",    "|acc| calibrated (m/s²)",
               "Gyro STD",          "Tilt (deg)", "Turn angle (deg)",
               "Axis offset (deg)", "Confidence", "Grade"};
  t.keys = {"section",       "n_samples",       "acc_cal_norm_m_s2", "gyr_std", "position_tilt_deg",
            "angle_cal_deg", "axis_offset_deg", "confidence",        "grade"};
  for (std::size_t k = 0; k < q.statics.size(); ++k) {
    const auto& s = q.statics[k];
    t.addRow(
        {Cell::label(s.label),
         Cell::integer(static_cast<long long>(s.range.size())),
         Cell::number(s.acc_cal_norm_m_s2, kBiasDecimals),
         Cell::number(s.gyr_std, kBiasDecimals),
         Cell::number(s.position_tilt_deg, kDegDecimals),
         {},
         {},
         Cell::number(s.confidence, kConfidenceDecimals),
         Cell::label(c.graded && k < c.grades.statics.size() ? gradeName(c.grades.statics[k].grade)
                                                             : "")});
  }
  for (std::size_t k = 0; k < q.rotations.size(); ++k) {
    const auto& s = q.rotations[k];
    t.addRow({Cell::label(s.label),
              Cell::integer(static_cast<long long>(s.range.size())),
              {},
              {},
              {},
              Cell::number(s.angle_cal_deg, kDegDecimals),
              Cell::number(s.axis_offset_deg, kDegDecimals),
              Cell::number(s.confidence, kConfidenceDecimals),
              Cell::label(c.graded && k < c.grades.rotations.size()
                              ? gradeName(c.grades.rotations[k].grade)
                              : "")});
  }
  t.notes.push_back("Gyro STD in the recording's gyro unit (" + gyrUnit(c.result.info) +
                    "); turn angle: the calibrated gyro integrated over the rotation.");
  if (c.graded) {
    for (std::size_t k = 0; k < q.statics.size() && k < c.grades.statics.size(); ++k)
      for (const auto& why : c.grades.statics[k].reasons)
        t.notes.push_back(q.statics[k].label + ": " + why);
    for (std::size_t k = 0; k < q.rotations.size() && k < c.grades.rotations.size(); ++k)
      for (const auto& why : c.grades.rotations[k].reasons)
        t.notes.push_back(q.rotations[k].label + ": " + why);
  }
  return t;
}

std::string calibrationSummaryText(const CalibrationOutcome& c) {
  const auto& info = c.result.info;
  const auto& q = c.result.quality;
  std::string s;
  s += "Computed from " +
       (c.origin_description.empty() ? std::string(toString(c.origin)) + " sections"
                                     : c.origin_description) +
       ".\n";
  s += "Accelerometer bias b_a: " + triple(info.b_a, kBiasDecimals) + " " + accUnit(info) + "\n";
  s += "Accelerometer scale diag(K_a): " + triple(info.K_a.diagonal(), kScaleDecimals) + "\n";
  s += "Gyroscope bias b_g: " + triple(info.b_g, kBiasDecimals) + " " + gyrUnit(info) + "\n";
  s += "Gyroscope scale diag(K_g): " + triple(info.K_g.diagonal(), kScaleDecimals) + "\n";
  s += "Non-orthogonality R_a: " + formatFixed(worst(q.R_a_non_orthogonality_deg), kDegDecimals) +
       " deg, R_g: " + formatFixed(worst(q.R_g_non_orthogonality_deg), kDegDecimals) + " deg\n";
  if (!c.graded) return s;
  s += "Confidence: " + formatFixed(q.confidence, kConfidenceDecimals) + "\n";
  s += std::string("Grade: ") + gradeName(c.grades.overall.grade) + "\n";
  for (const auto& why : c.grades.overall.reasons)
    if (std::find(c.result.warnings.begin(), c.result.warnings.end(), why) ==
        c.result.warnings.end())
      s += "  " + why + "\n";
  for (const auto& w : c.result.warnings) s += "Warning: " + w + "\n";
  return s;
}

}  // namespace gimballab::core::calibration
