#pragma once
/// \file rotation.hpp
/// Quaternion helpers in the project convention (docs/DOMAIN.md, "Frames and conventions"):
/// Hamilton, scalar first (w,x,y,z) when written out; q_ES maps sensor-frame vectors into the
/// earth frame, v_E = q_ES v_S q_ES*. Euler angles are ZYX (yaw about Z, pitch about new Y, roll
/// about new X), in degrees.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <span>
#include <vector>

namespace gimballab::core::math {

using Quat = Eigen::Quaterniond;
using Vec3 = Eigen::Vector3d;

constexpr double kPi = 3.14159265358979323846;
constexpr double kDegPerRad = 180.0 / kPi;
constexpr double kRadPerDeg = kPi / 180.0;
/// Standard gravity used by NilsPod factory scaling and imucal, m/s^2.
constexpr double kGravity_m_s2 = 9.81;

/// Euler ZYX angles in degrees: q = Rz(yaw) * Ry(pitch) * Rx(roll).
struct EulerZyxDeg {
  double roll_deg = 0.0;
  double pitch_deg = 0.0;
  double yaw_deg = 0.0;
};

/// Rotation about X_E / Y_E / Z_E by an angle in radians (right-handed, counter-clockwise seen
/// from the axis tip).
Quat rotX(double angle_rad);
Quat rotY(double angle_rad);
Quat rotZ(double angle_rad);

/// Quaternion from ZYX Euler angles in degrees: Rz(yaw) Ry(pitch) Rx(roll).
Quat fromEulerZyxDeg(const EulerZyxDeg& e);
/// ZYX Euler angles in degrees of a unit quaternion. At pitch +-90 deg (Euler singularity) the
/// roll is set to 0 and the whole rotation about the vertical goes into yaw.
EulerZyxDeg toEulerZyxDeg(const Quat& q);

/// Shortest rotation q with q * from = to (directions only; zero vectors give identity).
/// Opposite vectors give a 180 deg rotation about an axis perpendicular to `from`.
Quat rotationBetween(const Vec3& from, const Vec3& to);

/// Geodesic angle between two orientations in radians, acos(2<q,p>^2 - 1) (thesis eq. 2.42),
/// in [0, pi]; insensitive to the sign of either quaternion.
double geodesicAngle(const Quat& q, const Quat& p);

/// Angle between two directions in degrees, in [0, 180] (atan2 form, accurate near 0 and
/// 180, so no clamping is needed); 0 when either vector is exactly zero (a tiny vector still
/// has a direction). The one helper for unsigned angles between vectors in core.
double angleBetween_deg(const Vec3& a, const Vec3& b);

/// The earth's up direction Z_E seen in the sensor frame, q_ES* Z_E: the axis along which a
/// resting accelerometer reads +g when the sensor has orientation q_ES (unit for a unit q_ES).
Vec3 upInSensor(const Quat& q_ES);

/// Inclination and heading parts of an earth-frame error quaternion (BROAD definitions):
/// inclination = 2 acos(sqrt(w^2 + z^2)), heading = 2 atan(|z / w|), both in radians.
struct InclinationHeading {
  double inclination_rad = 0.0;
  double heading_rad = 0.0;
};
InclinationHeading inclinationHeading(const Quat& q_err);

/// Average orientation by the eigenvector method (Markley et al. 2007): the eigenvector of
/// the largest eigenvalue of sum w_i q_i q_i^T. Sign-invariant. Empty input gives identity.
Quat quaternionMean(std::span<const Quat> qs, std::span<const double> weights = {});

/// q_ES whose earth-frame Z axis is the measured "up" direction: a resting accelerometer reads
/// +g along the sensor axis that points up, so q_ES * acc_S is along +Z_E. Yaw is chosen as the
/// shortest rotation from acc to Z_E (heading is unobservable in 6D). Zero acc gives identity.
Quat orientationFromGravity(const Vec3& acc_S);

/// Rotation vector (axis * angle, rad) to unit quaternion and back; exact for tiny angles.
Quat quatExp(const Vec3& rotvec_rad);
/// Rotation vector of q, angle in [0, pi] (the sign of q is chosen so that w >= 0).
Vec3 quatLog(const Quat& q);

/// Component-wise median of a set of vectors (used for the initial orientation).
Vec3 medianVector(std::span<const Vec3> vs);

/// q with w >= 0 (same rotation).
Quat positiveW(const Quat& q);

}  // namespace gimballab::core::math
