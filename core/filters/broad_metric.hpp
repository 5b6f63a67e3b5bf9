#pragma once
/// \file broad_metric.hpp
/// The error metric of the BROAD benchmark (D. Laidig, M. Caruso, A. Cereatti, T. Seel, "BROAD -
/// A Benchmark for Robust Inertial Orientation Estimation", Data 6(7):72, 2021), as its
/// evaluation code computes it:
/// - error quaternion in the earth frame q_err = q_est * conj(q_ref) (both normalised);
/// - total error 2 acos(|w|), heading error 2 atan(|z / w|), inclination error
///   2 acos(sqrt(w^2 + z^2)) of q_err;
/// - RMSE over the samples with movement == 1, ignoring samples whose error is NaN (reference
///   missing where the optical markers were occluded).
///
/// BROAD applies no heading alignment: its reference frame is aligned with the IMU's ENU frame
/// for 9D filters. A 6D filter's earth frame has an arbitrary heading, q_est = Rz(d) q_true;
/// the inclination error is nevertheless exact because w^2 + z^2 of q_err is unchanged by
/// multiplying q_err from the left (or right) with any rotation about the vertical. This holds
/// only for the earth-frame error; the sensor-frame error conj(q_ref) * q_est would mix heading
/// offset into inclination. Heading and total errors of 6D filters are therefore meaningless
/// (reported for completeness).
#include <cstdint>
#include <span>
#include <vector>

#include "core/math/rotation.hpp"
#include "core/recording.hpp"
#include "core/result.hpp"

namespace gimballab::core::filters {

/// BROAD RMSEs of one trial.
struct BroadErrors {
  double inclination_rmse_deg = 0.0;  ///< RMSE of the inclination error, deg
  double heading_rmse_deg = 0.0;      ///< RMSE of the heading error, deg (9D only meaningful)
  double total_rmse_deg = 0.0;        ///< RMSE of the total angle, deg (9D only meaningful)
  std::size_t n_movement = 0;         ///< samples with movement == 1
  std::size_t n_scored = 0;           ///< of those, samples with a valid reference
};

/// Per-sample earth-frame error q_est * conj(q_ref), normalised (NaN if either is NaN).
math::Quat broadErrorQuat(const math::Quat& q_est_ES, const math::Quat& q_ref_ES);

/// Inclination error of one sample in rad (NaN if either quaternion is NaN).
double broadInclinationError(const math::Quat& q_est_ES, const math::Quat& q_ref_ES);

/// The BROAD metric over aligned series. All three spans must have equal length. Errors when
/// lengths differ or no movement sample has a valid reference.
Result<BroadErrors> broadErrors(std::span<const math::Quat> q_est_ES, std::span<const math::Quat> q_ref_ES,
                                std::span<const std::uint8_t> movement);

/// Same, with the reference and movement mask of a BROAD recording (ref_q_ES, movement).
Result<BroadErrors> broadErrors(std::span<const math::Quat> q_est_ES, const Recording& rec);

}  // namespace gimballab::core::filters
