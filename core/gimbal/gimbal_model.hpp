#pragma once
/// \file gimbal_model.hpp
/// Kinematic chain of the manual 3-axis gimbal (docs/DOMAIN.md): ball bearing about Z_E, outer
/// turning device about a horizontal axis (Y_E at zero position), inner turning device about the
/// sensor's Z_S. Positive dial angles turn clockwise seen from the axis tip, so with an ideal
/// build
///   q_ES = Rz(-bearing) * Ry(-outer) * Rz(-inner) * q_mount.
/// Construction errors enter as small extra rotations at each joint.
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/math/rotation.hpp"
#include "core/result.hpp"

namespace gimballab::core::gimbal {

using math::Quat;
using math::Vec3;

/// The three dial readings, degrees. Detents of the turning devices are multiples of 18 deg.
struct DialAngles {
  double bearing_deg = 0.0;  ///< ball bearing, about the vertical Z_E
  double outer_deg = 0.0;    ///< outer turning device, about the horizontal outer axis
  double inner_deg = 0.0;    ///< inner turning device, about the sensor's Z_S
  bool operator==(const DialAngles&) const = default;
};

/// Names of the joints, base outwards.
enum class Joint { Bearing, Outer, Inner };
/// "bearing" / "outer" / "inner".
std::string jointName(Joint j);
/// Parses "bearing" / "outer" / "inner".
Result<Joint> jointFromName(const std::string& name);
/// Reads the angle of one joint from a set of dials.
double& dial(DialAngles& d, Joint j);
double dial(const DialAngles& d, Joint j);

/// Detent spacing of the turning devices (and the bearing's hand-drawn marks), degrees.
constexpr double kDetent_deg = 18.0;
/// Nearest detent of an angle in degrees.
double snapToDetent(double angle_deg);

/// Construction errors of a real gimbal build. All angles in degrees; all zero = ideal gimbal.
struct GimbalErrors {
  /// Tilt of the bearing axis away from Z_E, as a small rotation about X_E and Y_E. Default 0.
  double bearing_tilt_x_deg = 0.0, bearing_tilt_y_deg = 0.0;
  /// Tilt of the outer axis away from its nominal Y direction, about X and Z. Default 0.
  double outer_tilt_x_deg = 0.0, outer_tilt_z_deg = 0.0;
  /// Tilt of the inner axis away from Z_S, about X and Y of the inner frame. Default 0.
  double inner_tilt_x_deg = 0.0, inner_tilt_y_deg = 0.0;
  /// Zero offsets of the three dials (true angle = reading + offset). Default 0.
  double bearing_zero_deg = 0.0, outer_zero_deg = 0.0, inner_zero_deg = 0.0;
  /// Bearing wobble: a tilt of the turning platform whose direction turns with the bearing,
  /// amplitude and phase. Default 0.
  double bearing_wobble_deg = 0.0, bearing_wobble_phase_deg = 0.0;
  /// Sensor mounting rotation on the inner device, ZYX Euler degrees. Default 0.
  double mount_roll_deg = 0.0, mount_pitch_deg = 0.0, mount_yaw_deg = 0.0;

  /// Problems with the values (non-finite, or larger than 10 deg where a small error is meant).
  std::vector<std::string> validate() const;
  /// The ideal gimbal.
  static GimbalErrors none() { return {}; }
  /// Errors of the size the thesis build showed (frames off by up to about 0.4 deg, inner-frame
  /// misalignment visible as quaternion components up to about 0.03), drawn from `seed`.
  static GimbalErrors typical(uint64_t seed);
  nlohmann::json toJson() const;
  static Result<GimbalErrors> fromJson(const nlohmann::json& j, const std::string& where);
};

/// Orientation of the sensor for given dial readings, with optional construction errors.
class GimbalModel {
 public:
  explicit GimbalModel(GimbalErrors errors = {});
  /// q_ES at the given dial readings.
  Quat q_ES(const DialAngles& d) const;
  /// The ideal chain (no errors): the expected orientation of a protocol step.
  static Quat idealQ_ES(const DialAngles& d);
  /// Orientation of each moving stage in E: the yoke that turns on the bearing, the inner
  /// frame on the outer turning device, and the sensor plate on the inner device (= q_ES).
  struct StagePoses {
    Quat yoke_E, innerFrame_E, sensor_E;
  };
  StagePoses stagePoses(const DialAngles& d) const;
  /// Earth-frame directions of the three joint axes at these dials (unit vectors):
  /// bearing, outer, inner. Used to draw the gimbal and to explain gimbal lock.
  struct Axes {
    Vec3 bearing_E, outer_E, inner_E;
  };
  Axes axes(const DialAngles& d) const;
  /// Angle between the inner and the bearing axes, degrees, in [0, 90]: 0 = gimbal lock (both
  /// turn the sensor about the same vertical axis, one degree of freedom lost), 90 = independent.
  double lockMargin_deg(const DialAngles& d) const;
  const GimbalErrors& errors() const { return m_errors; }

 private:
  GimbalErrors m_errors;
  Quat m_bearingTilt, m_outerTilt, m_innerTilt, m_mount;
};

/// Which sensor axis points up for an orientation: "+X", "-X", "+Y", "-Y", "+Z", "-Z", with the
/// angle in degrees between that axis and the vertical.
struct AxisUp {
  std::string axis;
  double off_vertical_deg = 0.0;
};
AxisUp axisUp(const Quat& q_ES);

}  // namespace gimballab::core::gimbal
