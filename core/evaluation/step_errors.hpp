#pragma once
/// \file step_errors.hpp
/// Per-step angle errors of the thesis' two evaluation methods (thesis 3.4.2; DOMAIN.md step 6).
///
/// Every error is the Euler ZYX decomposition of an ERROR rotation (small), never the
/// difference of Euler angles of two large orientations, so the Euler pitch singularity at
/// +-90 deg cannot occur even when the gimbal is at 90 or 270 deg pitch:
/// - 18 deg method: rel_est = m_{i-1}^-1 m_i (estimated rotation between consecutive static
///   means, in the sensor frame of the earlier pose), rel_exp the same from the protocol's
///   expected_q_ES; error rotation q_err = rel_exp^-1 rel_est. For a rotation about one axis this
///   is, to first order, the thesis' "deviation from the expected 18 deg" of that axis.
/// - Defined steps: the estimate is first aligned to the expected orientation in heading
///   (rotation about Z_E) using the first static section, because a 6D filter cannot observe
///   heading; then q_err = q_exp^-1 q_est (rotation from the expected orientation to the
///   estimated one, sensor frame).
/// roll / pitch / yaw errors are the Euler ZYX angles of q_err, i.e. about X_S / Y_S / Z_S. The
/// protocols turn the sensor about a horizontal axis (Y_S for pitch, X_S for roll), so the
/// error about the protocol's axis is a tilt and observable in 6D; the other two can carry
/// heading drift once the turned sensor has a horizontal Z_S. angle_err is the geodesic angle
/// of q_err, acos(2<q,p>^2 - 1) (thesis eq. 2.42).
#include <span>
#include <string>
#include <vector>

#include "core/math/rotation.hpp"

namespace gimballab::core::evaluation {

/// Error of one step, degrees.
struct StepErrorDeg {
  double expected_deg = 0.0;  ///< 18 deg method: expected rotation angle; defined steps: dial angle
  double roll_err_deg = 0.0;  ///< Euler roll of the error rotation (about X_S), deg
  double pitch_err_deg = 0.0;  ///< Euler pitch of the error rotation (about Y_S), deg
  double yaw_err_deg = 0.0;    ///< Euler yaw of the error rotation (about Z_S), deg
  double angle_err_deg = 0.0;  ///< geodesic angle of the error rotation, deg (>= 0)
};

/// Euler ZYX angles and geodesic angle of an error rotation q_err, deg (expected_deg 0).
StepErrorDeg errorOfRotation(const math::Quat& q_err);

/// The rotation about Z_E (heading) of q, i.e. the twist of q about Z_E: normalise(w, 0, 0, z).
/// Identity when w and z are both 0 (a pure 180 deg tilt has no defined heading).
math::Quat headingPart(const math::Quat& q);

/// Earth-frame rotation about Z_E that best aligns the estimate to the expected orientation:
/// headingPart(q_exp * q_est^-1). Apply as q_align * q_est.
math::Quat headingAlignment(const math::Quat& q_exp_ES, const math::Quat& q_est_ES);

/// 18 deg method: one error per consecutive pair of static means (n - 1 entries).
/// `means` and `expected` are q_ES of the static steps in order (same length, >= 2).
/// expected_deg is the geodesic angle of the expected relative rotation.
std::vector<StepErrorDeg> steps18Errors(std::span<const math::Quat> means,
                                        std::span<const math::Quat> expected);

/// Defined steps: one error per static step after the first (n - 1 entries); the first static
/// section sets the heading alignment. `dial_deg` is the dial angle of each static step (the
/// expected_deg of the entry).
std::vector<StepErrorDeg> definedStepsErrors(std::span<const math::Quat> means,
                                             std::span<const math::Quat> expected,
                                             std::span<const double> dial_deg);

}  // namespace gimballab::core::evaluation
