#include "core/calibration/calibration_quality.hpp"

#include <algorithm>
#include <cmath>

#include "core/math/rotation.hpp"

namespace gimballab::core::calibration {

namespace {

bool sameFromUnits(const CalibrationInfo& a, const CalibrationInfo& b) {
  return a.from_acc_unit == b.from_acc_unit && a.from_gyr_unit == b.from_gyr_unit;
}

std::string unitsText(const CalibrationInfo& c) {
  return "acc '" + c.from_acc_unit.value_or("null") + "', gyr '" +
         c.from_gyr_unit.value_or("null") + "'";
}

}  // namespace

ColumnAnglesDeg columnNonOrthogonalityDeg(const Eigen::Matrix3d& m) {
  const auto f = [&](int i, int j) {
    if (m.col(i).norm() == 0.0 || m.col(j).norm() == 0.0) return 0.0;
    return 90.0 - math::angleBetween_deg(m.col(i), m.col(j));
  };
  return {f(0, 1), f(0, 2), f(1, 2)};
}

Eigen::Vector3d columnAnglesDeg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return {math::angleBetween_deg(a.col(0), b.col(0)), math::angleBetween_deg(a.col(1), b.col(1)),
          math::angleBetween_deg(a.col(2), b.col(2))};
}

Result<CalibrationChange> compareCalibrations(const CalibrationInfo& now,
                                              const CalibrationInfo& before) {
  if (!sameFromUnits(now, before))
    return fail("cannot compare calibrations made for different units: " + unitsText(now) + " vs " +
                unitsText(before));
  CalibrationChange c;
  c.R_a_column_angle_deg = columnAnglesDeg(now.R_a, before.R_a);
  c.R_g_column_angle_deg = columnAnglesDeg(now.R_g, before.R_g);
  c.K_a_relative =
      now.K_a.diagonal().cwiseQuotient(before.K_a.diagonal()) - Eigen::Vector3d::Ones();
  c.K_g_relative =
      now.K_g.diagonal().cwiseQuotient(before.K_g.diagonal()) - Eigen::Vector3d::Ones();
  c.b_a_change = now.b_a - before.b_a;
  c.b_g_change = now.b_g - before.b_g;
  return c;
}

Result<CalibrationRepeatability> calibrationRepeatability(std::span<const CalibrationInfo> cals) {
  if (cals.size() < 2)
    return fail("repeatability needs at least 2 calibrations, got " + std::to_string(cals.size()));
  for (std::size_t i = 1; i < cals.size(); ++i)
    if (!sameFromUnits(cals[i], cals[0]))
      return fail("calibration " + std::to_string(i + 1) + " is for " + unitsText(cals[i]) +
                  ", calibration 1 for " + unitsText(cals[0]));
  CalibrationRepeatability r;
  r.n = cals.size();
  r.mean = cals[0];
  const double n = static_cast<double>(cals.size());
  const auto stats = [&](auto member, auto& mean, auto& stdev) {
    using M = std::remove_cvref_t<decltype(cals[0].*member)>;
    M sum = M::Zero();
    for (const auto& c : cals) sum += c.*member;
    mean = sum / n;
    M var = M::Zero();
    for (const auto& c : cals) var += (c.*member - mean).cwiseAbs2();
    stdev = (var / (n - 1.0)).cwiseSqrt();
  };
  stats(&CalibrationInfo::K_a, r.mean.K_a, r.K_a_std);
  stats(&CalibrationInfo::R_a, r.mean.R_a, r.R_a_std);
  stats(&CalibrationInfo::b_a, r.mean.b_a, r.b_a_std);
  stats(&CalibrationInfo::K_g, r.mean.K_g, r.K_g_std);
  stats(&CalibrationInfo::R_g, r.mean.R_g, r.R_g_std);
  stats(&CalibrationInfo::K_ga, r.mean.K_ga, r.K_ga_std);
  stats(&CalibrationInfo::b_g, r.mean.b_g, r.b_g_std);
  return r;
}

Result<ColumnAngleMae> columnAngleMae(std::span<const CalibrationInfo> cals,
                                      const CalibrationInfo& reference) {
  if (cals.empty()) return fail("column-angle MAE needs at least one calibration");
  ColumnAngleMae m;
  for (const auto& c : cals) {
    m.R_a_deg += columnAnglesDeg(c.R_a, reference.R_a);
    m.R_g_deg += columnAnglesDeg(c.R_g, reference.R_g);
  }
  m.R_a_deg /= static_cast<double>(cals.size());
  m.R_g_deg /= static_cast<double>(cals.size());
  return m;
}

}  // namespace gimballab::core::calibration
