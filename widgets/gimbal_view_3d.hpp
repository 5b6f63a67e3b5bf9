#pragma once
/// \file gimbal_view_3d.hpp
/// The 3D gimbal: base, bearing ring, yoke (turns on the bearing), inner frame (turns on the
/// outer device), sensor plate and box with coloured X/Y/Z axes (turns on the inner device),
/// earth axes. Poses come from core's kinematic chain, so a dial moves exactly the right parts.
/// Protocols done without the gimbal draw their own device instead (setApparatus): a
/// calibration cube on a table, or a cube on a turntable.
#include <QRect>
#include <QString>
#include <optional>
#include <string>
#include <vector>

#include "core/gimbal/gimbal_model.hpp"
#include "widgets/vtk_gl_widget.hpp"

class vtkActor;
class vtkAssembly;
class vtkProp3D;
class vtkTextActor;

namespace gimballab::widgets {

/// The device the operator works with, as a protocol names it (Protocol::device).
enum class Apparatus {
  Gimbal,    ///< the 3-axis gimbal (bearing, outer and inner turning devices)
  Cube,      ///< the sensor in a calibration cube, placed by hand on a table on each face
  Turntable,  ///< the cube on a turntable that turns about the vertical
  Sensor      ///< the sensor alone (recordings made without the gimbal): see setSensorPose
};

/// A translucent copy of the sensor at another orientation, in a colour of its own (e.g. one
/// filter's estimate).
struct GhostPose {
  core::math::Quat q_ES = core::math::Quat::Identity();
  double r = 0.2, g = 0.6, b = 0.9;  ///< colour of the sensor box, 0..1
};

class GimbalView3D : public VtkGlWidget {
  Q_OBJECT
 public:
  explicit GimbalView3D(QWidget* parent = nullptr);
  ~GimbalView3D() override;

  /// The apparatus of a protocol's `device` field: "gimbal", "cube" or "turntable" (anything
  /// else: Gimbal).
  static Apparatus apparatusFromName(const std::string& device);
  /// Draws this device. Gimbal (default): the whole gimbal. Cube: a cube (coloured stickers on
  /// its +X red, +Y green and +Z blue faces, sensor axes) on a table, posed at the sensor's
  /// orientation for the dials, i.e. the step's expected q_ES. Turntable: the cube on a disc
  /// that turns with the bearing dial (the joint of the protocol's turns) about the vertical.
  void setApparatus(Apparatus apparatus);
  /// setApparatus(apparatusFromName(device)), e.g. `setApparatus(protocol.device)`.
  void setApparatus(const std::string& device) { setApparatus(apparatusFromName(device)); }
  Apparatus apparatus() const { return m_apparatus; }

  /// Poses the model at these dial readings.
  void setDials(const core::gimbal::DialAngles& d);
  const core::gimbal::DialAngles& dials() const { return m_dials; }
  /// The construction errors the drawn gimbal has (default: ideal).
  void setModel(const core::gimbal::GimbalModel& model);
  /// Highlights the part the operator has to move (nullopt: none).
  void setHighlight(std::optional<core::gimbal::Joint> joint);
  /// Shows a translucent "ghost" sensor at a second orientation (e.g. the live estimate beside
  /// the target); nullopt hides it.
  void setGhost(std::optional<core::math::Quat> q_ES);
  /// Several ghosts, each in its colour (drawn besides the one of setGhost); empty hides them.
  void setGhosts(const std::vector<GhostPose>& ghosts);
  const std::vector<GhostPose>& ghosts() const { return m_ghosts; }
  /// Apparatus::Sensor: the sensor is drawn at this orientation (e.g. a reference); nullopt
  /// draws only the ghosts.
  void setSensorPose(std::optional<core::math::Quat> q_ES);
  /// Draws a curved arrow around `joint`'s axis in the sense in which that part turns when its
  /// dial travels by `dial_travel_deg` (the protocol's angle_deg: positive = clockwise seen
  /// from the axis tip); nullopt hides it.
  void setRotationArrow(std::optional<core::gimbal::Joint> joint, double dial_travel_deg = 0.0);
  /// Unit axis (earth frame) about which the arrow turns right-handed, when it is shown.
  std::optional<core::math::Vec3> rotationArrowAxis() const { return m_arrowAxis; }
  /// Draws the three joint axes as lines (red when two of them are parallel: gimbal lock).
  void setShowJointAxes(bool on);
  /// Resets the camera to the default oblique view.
  void resetCamera();
  /// The caption (which colour is which axis) as drawn in the last frame, pixels of the
  /// rendered picture from its top left; empty before a frame was rendered.
  QRect captionRect() const;
  /// The caption's text.
  QString captionText() const;
  /// Whether the sensor box (on the gimbal's platform, or alone) is drawn.
  bool sensorShown() const;
  /// How squarely the gimbal's sensor faces the camera: the cosine between its +Z_S (the side
  /// it sits on the platform with) and the direction to the camera (1: seen from straight
  /// above its face; below 0: hidden behind the platform).
  double sensorFacingCamera() const;
  /// Moves the camera (same distance, focal point and view up) round to the side the gimbal's
  /// sensor faces at the current dials, so that the sensor is seen on its platform.
  void aimCameraAtSensor();

 private:
  void build();
  void updatePoses();
  void updateRotationArrow(const core::gimbal::GimbalModel::StagePoses& poses);
  struct Parts;
  Parts* m_parts;
  core::gimbal::GimbalModel m_model;
  core::gimbal::DialAngles m_dials;
  std::optional<core::gimbal::Joint> m_highlight;
  std::optional<core::math::Quat> m_ghost;
  std::optional<core::gimbal::Joint> m_arrowJoint;
  double m_arrowTravel_deg = 0.0;
  std::optional<core::math::Vec3> m_arrowAxis;
  bool m_showAxes = true;
  std::vector<GhostPose> m_ghosts;
  std::optional<core::math::Quat> m_sensorPose;
  Apparatus m_apparatus = Apparatus::Gimbal;
};

}  // namespace gimballab::widgets
