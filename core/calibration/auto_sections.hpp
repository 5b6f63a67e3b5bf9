#pragma once
/// \file auto_sections.hpp
/// Automatic sectioning of a Ferraris session (docs/ALGORITHMS.md, "Automatic sectioning"):
/// 1. rest / motion segmentation by the stillness measure of core/math/stillness.hpp: the
///    windowed gyro activity (mean of |gyr - bias|; threshold by Otsu's method on its
///    logarithm, so it works in any unit) and the windowed STD of the normalised acc (in units
///    of the data's own rest |acc|, the median |acc|). Unlike the session engine and the
///    evaluation's rest sections, whose data are in SI units with fixed limits, this one must
///    work on raw counts of an unknown scale, so both limits are relative to the data;
/// 2. rest segments matched to the six gravity directions +-X, +-Y, +-Z up (longest wins);
/// 3. motion segments matched to the three rotation axes by the dominant axis of their
///    integrated gyro vector; with a known gyro unit (or a gyro scale estimated from the
///    turns between positions) the turn must be near-full (|expected| within a tolerance).
/// Missing sections fail with their names; ambiguous choices are reported by name.
#include <optional>
#include <string>
#include <vector>

#include "core/calibration/ferraris_sections.hpp"
#include "core/recording.hpp"
#include "core/result.hpp"

namespace gimballab::core::calibration {

/// Settings of the automatic sectioning.
struct AutoSectionParams {
  double rate_hz = 0.0;         ///< sampling rate, Hz. Default 0: Recording::rate_hz.
  /// Centred window of the activity measures, s. Default 0.25, half the session engine's: the
  /// segment ends become the section boundaries (trimmed by only rest_margin_s), so they
  /// should follow the start and stop of a turn closely.
  double window_s = 0.25;
  double min_rest_s = 1.0;      ///< shortest rest segment kept, s. Default 1.0.
  double rest_margin_s = 0.25;  ///< trimmed off both ends of each static section, s. Default 0.25.
  double rotation_margin_s = 1.0;  ///< added to both ends of each rotation section, s. Default 1.0.
  /// Max windowed acc STD at rest, in units of the data's |g| (so raw counts work). Default
  /// 0.02 (about 0.2 m/s^2): the same fraction of g as the calibration's own motion flag of a
  /// static section (FerrarisParams::static_acc_std_limit), so that what is taken as rest here
  /// is not flagged as moving there.
  double acc_std_limit = 0.02;
  /// Max angle between a rest segment's gravity direction and a sensor axis, deg. Default 20.
  double max_tilt_deg = 20.0;
  /// Min fraction of the integrated gyro vector on one sensor axis, for a rotation. Default 0.9.
  double min_axis_dominance = 0.9;
  /// Expected rotation angle magnitude, deg. Default 360 (720 for a turntable). Either sense is
  /// accepted here; the calibration warns about the sense.
  double expected_turn_deg = 360.0;
  /// Accepted relative deviation of a turn from expected_turn_deg when the gyro scale is known.
  /// Default 0.15.
  double turn_tolerance = 0.15;
  /// Problems with the settings.
  std::vector<std::string> validate() const;
};

/// One segment found by the rest / motion segmentation.
struct AutoSegment {
  SampleRange range;                                   ///< samples
  bool rest = false;                                   ///< rest (true) or motion
  Eigen::Vector3d acc_dir = Eigen::Vector3d::Zero();   ///< mean acc direction (unit)
  Eigen::Vector3d integral = Eigen::Vector3d::Zero();  ///< integrated bias-free gyro, data unit * s
  std::optional<double> turn_deg;  ///< |integral| in deg when the gyro scale is known
  double gyro_active =
      0.0;            ///< fraction of a motion segment with gyro activity above the threshold
  std::string label;  ///< section it was chosen for, or ""
};

/// Result of autoSections.
struct AutoSectionResult {
  FerrarisSections sections;          ///< the nine sections
  std::vector<AutoSegment> segments;  ///< every rest / motion segment, in time order
  std::vector<std::string> notes;     ///< ambiguous choices, unmatched segments, scale source
  /// Gyro scale used to check the turns: deg per data unit * s (1 for deg/s data), if known.
  std::optional<double> gyr_deg_per_unit;
  Eigen::Vector3d gyr_bias = Eigen::Vector3d::Zero();  ///< rest gyro bias estimate, data unit
  double gyr_threshold = 0.0;  ///< rest / motion threshold of the gyro activity, data unit
};

/// Step 1 only: the rest / motion segments with their gravity directions and gyro integrals,
/// the bias, threshold and gyro scale (sections and labels left empty), for review and plots.
Result<AutoSectionResult> segmentRestMotion(const Recording& rec,
                                            const AutoSectionParams& params = {});

/// Finds the nine Ferraris sections in `rec` (any units; gyr in rad/s, deg/s or raw). Fails when
/// a position or rotation cannot be found, naming every missing one ("missing position x_a").
Result<AutoSectionResult> autoSections(const Recording& rec, const AutoSectionParams& params = {});

}  // namespace gimballab::core::calibration
