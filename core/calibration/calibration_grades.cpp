#include "core/calibration/calibration_grades.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace gimballab::core::calibration {

namespace {

std::string fmt(const char* f, double a, double b) {
  char buf[160];
  std::snprintf(buf, sizeof buf, f, a, b);
  return buf;
}

void add(GradedItem& item, Grade g, std::string why) {
  if (g == Grade::Pass) return;
  item.grade = std::max(item.grade, g);
  item.reasons.push_back(std::move(why));
}

}  // namespace

const char* gradeName(Grade g) {
  switch (g) {
    case Grade::Pass: return "pass";
    case Grade::Warn: return "warn";
    case Grade::Fail: return "fail";
  }
  return "?";
}

Grade gradeValue(double value, double warn, double fail) {
  const double a = std::abs(value);
  if (!std::isfinite(a) || a > fail) return Grade::Fail;
  return a > warn ? Grade::Warn : Grade::Pass;
}

GradedItem gradeStatic(const StaticSectionQuality& q, const GradeLimits& l) {
  GradedItem item;
  const double acc_pct = q.acc_norm_std_rel * 100.0;
  Grade g = gradeValue(q.acc_norm_std_rel, l.acc_std_rel_warn, l.acc_std_rel_fail);
  add(item, g, fmt("|acc| varies by %.2f %% of g (limit %.1f %%): movement in the section?", acc_pct,
                   (g == Grade::Fail ? l.acc_std_rel_fail : l.acc_std_rel_warn) * 100.0));
  if (q.gyr_std_dps) {
    g = gradeValue(*q.gyr_std_dps, l.gyr_std_dps_warn, l.gyr_std_dps_fail);
    add(item, g, fmt("gyro STD %.2f deg/s (limit %.1f deg/s): the sensor was moving", *q.gyr_std_dps,
                     g == Grade::Fail ? l.gyr_std_dps_fail : l.gyr_std_dps_warn));
  }
  if (q.motion) add(item, Grade::Fail, "flagged as moving by the calibration (gyro or acc STD above its limits)");
  g = gradeValue(q.position_tilt_deg, l.tilt_deg_warn, l.tilt_deg_fail);
  add(item, g, fmt("gravity is %.1f deg off the labelled axis (limit %.0f deg)", q.position_tilt_deg,
                   g == Grade::Fail ? l.tilt_deg_fail : l.tilt_deg_warn));
  g = gradeValue(q.acc_cal_error_m_s2, l.acc_cal_error_warn, l.acc_cal_error_fail);
  add(item, g, fmt("calibrated |acc| is %+.3f m/s^2 off g (limit %.2f m/s^2)", q.acc_cal_error_m_s2,
                   g == Grade::Fail ? l.acc_cal_error_fail : l.acc_cal_error_warn));
  return item;
}

GradedItem gradeRotation(const RotationSectionQuality& q, double expected_angle_deg,
                         const GradeLimits& l) {
  GradedItem item;
  if (q.angle_raw_deg && expected_angle_deg != 0.0) {
    const double rel = std::abs(*q.angle_raw_deg) / std::abs(expected_angle_deg) - 1.0;
    const Grade g = gradeValue(rel, l.angle_rel_warn, l.angle_rel_fail);
    add(item, g, fmt("turned %.1f deg, expected %.0f deg: wrong sampling rate or an incomplete turn?",
                     std::abs(*q.angle_raw_deg), std::abs(expected_angle_deg)));
  }
  const Grade g = gradeValue(q.axis_offset_deg, l.axis_offset_deg_warn, l.axis_offset_deg_fail);
  add(item, g, fmt("turn axis %.1f deg off the labelled axis (limit %.0f deg)", q.axis_offset_deg,
                   g == Grade::Fail ? l.axis_offset_deg_fail : l.axis_offset_deg_warn));
  if (!q.sense_matches)
    add(item, Grade::Fail, fmt("turned in the opposite sense to the expected angle (%+.0f deg)", expected_angle_deg, 0.0));
  return item;
}

GradedItem gradeResult(const FerrarisResult& r, const GradeLimits& l) {
  GradedItem item;
  for (const auto& s : r.quality.statics) {
    const GradedItem gi = gradeStatic(s, l);
    for (const auto& why : gi.reasons) add(item, gi.grade, s.label + ": " + why);
  }
  for (const auto& s : r.quality.rotations) {
    auto q = s;
    // A reversed set of turns is reported once, below, rather than once per turn.
    if (r.quality.reversed_rotation) q.sense_matches = true;
    const GradedItem gi = gradeRotation(q, r.expected_angle_deg, l);
    for (const auto& why : gi.reasons) add(item, gi.grade, s.label + ": " + why);
  }
  auto orth = [&](const char* name, const core::calibration::ColumnAnglesDeg& a) {
    const double worst = std::max({std::abs(a.xy), std::abs(a.xz), std::abs(a.yz)});
    const Grade g = gradeValue(worst, l.non_orth_deg_warn, l.non_orth_deg_fail);
    add(item, g, std::string(name) + fmt(" columns are up to %.2f deg from orthogonal (limit %.0f deg)", worst,
                                         g == Grade::Fail ? l.non_orth_deg_fail : l.non_orth_deg_warn));
  };
  orth("R_a", r.quality.R_a_non_orthogonality_deg);
  orth("R_g", r.quality.R_g_non_orthogonality_deg);
  if (r.quality.reversed_rotation)
    add(item, Grade::Fail,
        "R_g has a negative diagonal: the rotations went the other way round. Set the expected angle to " +
            fmt("%+.0f deg and compute again", -r.expected_angle_deg, 0.0));
  for (const auto& w : r.warnings) add(item, Grade::Warn, w);
  return item;
}

}  // namespace gimballab::core::calibration
