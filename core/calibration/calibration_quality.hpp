#pragma once
/// \file calibration_quality.hpp
/// Figures that judge a calibration on its own and against others: non-orthogonality of the
/// misalignment matrices, the change against a previous calibration (angles between
/// corresponding column vectors, thesis Tables 4.2 / 4.3) and repeatability over several
/// calibrations (STD of every matrix entry, thesis Fig. 4.3).
#include <Eigen/Core>
#include <span>

#include "core/calibration/calibration_info.hpp"
#include "core/result.hpp"

namespace gimballab::core::calibration {

/// Angles for the column pairs (x,y), (x,z), (y,z) of a 3x3 matrix, deg.
struct ColumnAnglesDeg {
  double xy = 0.0;  ///< columns 0 and 1
  double xz = 0.0;  ///< columns 0 and 2
  double yz = 0.0;  ///< columns 1 and 2
};

/// 90 deg minus the angle between each pair of columns of `m`, deg (0 for an orthogonal matrix;
/// positive when the columns lean towards each other). Zero columns give 0.
ColumnAnglesDeg columnNonOrthogonalityDeg(const Eigen::Matrix3d& m);

/// Angle between column j of `a` and column j of `b`, deg, for j = x, y, z (zero columns: 0).
Eigen::Vector3d columnAnglesDeg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b);

/// Change of a calibration against a previous one of the same sensor.
struct CalibrationChange {
  Eigen::Vector3d R_a_column_angle_deg =
      Eigen::Vector3d::Zero();  ///< angles between R_a columns X/Y/Z, deg
  Eigen::Vector3d R_g_column_angle_deg =
      Eigen::Vector3d::Zero();  ///< angles between R_g columns X/Y/Z, deg
  Eigen::Vector3d K_a_relative = Eigen::Vector3d::Zero();  ///< K_a diagonal now / before - 1
  Eigen::Vector3d K_g_relative = Eigen::Vector3d::Zero();  ///< K_g diagonal now / before - 1
  Eigen::Vector3d b_a_change = Eigen::Vector3d::Zero();    ///< b_a now - before, from-unit
  Eigen::Vector3d b_g_change = Eigen::Vector3d::Zero();    ///< b_g now - before, from-unit
};

/// Compares `now` with `before`; error when their from-units differ (the numbers would not be
/// comparable).
Result<CalibrationChange> compareCalibrations(const CalibrationInfo& now,
                                              const CalibrationInfo& before);

/// Repeatability over N calibrations of one sensor: mean and sample STD (N-1) of every entry.
struct CalibrationRepeatability {
  std::size_t n = 0;     ///< number of calibrations
  CalibrationInfo mean;  ///< entry-wise mean (units from the first)
  Eigen::Matrix3d K_a_std = Eigen::Matrix3d::Zero(),
                  R_a_std = Eigen::Matrix3d::Zero();  ///< STD per entry
  Eigen::Matrix3d K_g_std = Eigen::Matrix3d::Zero(),
                  R_g_std = Eigen::Matrix3d::Zero();   ///< STD per entry
  Eigen::Matrix3d K_ga_std = Eigen::Matrix3d::Zero();  ///< STD per entry
  Eigen::Vector3d b_a_std = Eigen::Vector3d::Zero(),
                  b_g_std = Eigen::Vector3d::Zero();  ///< STD per entry
};

/// Entry-wise mean and STD (N-1) of at least two calibrations with equal from-units.
Result<CalibrationRepeatability> calibrationRepeatability(std::span<const CalibrationInfo> cals);

/// Thesis Tables 4.2 / 4.3: mean over `cals` of the absolute angle between each R_a (resp. R_g)
/// column and the same column of `reference` (e.g. a turntable calibration), deg, X/Y/Z.
struct ColumnAngleMae {
  Eigen::Vector3d R_a_deg = Eigen::Vector3d::Zero();  ///< MAE of R_a column angles, deg
  Eigen::Vector3d R_g_deg = Eigen::Vector3d::Zero();  ///< MAE of R_g column angles, deg
};
/// Error when `cals` is empty.
Result<ColumnAngleMae> columnAngleMae(std::span<const CalibrationInfo> cals,
                                      const CalibrationInfo& reference);

}  // namespace gimballab::core::calibration
