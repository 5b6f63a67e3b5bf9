#pragma once
/// \file stillness.hpp
/// Is an IMU still? The one measure behind the session engine's stillness window
/// (core/protocols/session_engine.hpp), the rest sections of the evaluation
/// (core/evaluation/static_sections.hpp) and the rest / motion segmentation of the automatic
/// calibration sections (core/calibration/auto_sections.hpp, which also places the steps of an
/// internal recording, core/protocols/step_log_alignment.hpp): over a window of samples, the
/// mean gyro norm and the accelerometer STD, each below its limit. The callers differ in their
/// window length, limits and units, and in whether a gyro bias is removed first; each states
/// why next to its parameters.
#include <cmath>
#include <cstddef>
#include <iterator>
#include <span>
#include <vector>

#include "core/math/rotation.hpp"

namespace gimballab::core::math {

/// Stillness measures of one window of samples.
struct WindowStillness {
  double gyr_norm_mean = 0.0;    ///< mean of the gyro norms, gyro data unit
  double acc_std = 0.0;          ///< root of the summed per-axis variances (1/N) of acc
  Vec3 acc_mean = Vec3::Zero();  ///< mean acc (the gravity direction when still)
};

/// The limits of a stillness test; both must hold (strictly below).
struct StillnessLimits {
  double max_gyr_norm_mean = 0.0;  ///< still only while the mean gyro norm is below this
  double max_acc_std = 0.0;        ///< still only while the acc STD is below this
  bool still(const WindowStillness& w) const {
    return w.gyr_norm_mean < max_gyr_norm_mean && w.acc_std < max_acc_std;
  }
};

/// Measures of one window given as two sequences of the same length (any range of Vec3, such
/// as the deques of a streaming window): the acc samples and the gyro samples, whose norms are
/// averaged (remove a bias first if it matters). Two passes (mean, then deviations), so the
/// STD is accurate at any offset. An empty window gives zeros.
template <class AccRange, class GyrRange>
WindowStillness windowStillness(const AccRange& acc, const GyrRange& gyr) {
  WindowStillness w;
  const auto count = static_cast<std::size_t>(std::distance(std::begin(acc), std::end(acc)));
  if (count == 0) return w;
  const double n = static_cast<double>(count);
  Vec3 sum = Vec3::Zero();
  for (const Vec3& a : acc) sum += a;
  double gnorm = 0.0;
  for (const Vec3& g : gyr) gnorm += g.norm();
  w.acc_mean = sum / n;
  w.gyr_norm_mean = gnorm / n;
  double var = 0.0;
  for (const Vec3& a : acc) var += (a - w.acc_mean).squaredNorm();
  w.acc_std = std::sqrt(var / n);
  return w;
}

/// Measures of the window [i - before, i + after] around every sample i of a recording,
/// clipped at its ends (the first and last windows hold fewer samples; a caller that wants
/// full windows only uses i in [before, n - 1 - after]). By prefix sums in one pass, O(n);
/// equal to windowStillness of each window up to rounding (the acc STD comes from
/// mean(a^2) - mean(a)^2 per axis, clamped at 0). gyr_norm: the gyro norm of each sample, with
/// any bias already removed. A window that holds a non-finite value has infinite measures (it
/// is never still). n = the shorter of the two inputs.
std::vector<WindowStillness> slidingStillness(std::span<const Vec3> acc,
                                              std::span<const double> gyr_norm, std::size_t before,
                                              std::size_t after);

/// The gyro norms |gyr_i - bias| of a series, for slidingStillness.
std::vector<double> gyroNorms(std::span<const Vec3> gyr, const Vec3& bias = Vec3::Zero());

}  // namespace gimballab::core::math
