#include "widgets/gimbal_view_3d.hpp"

#include <cmath>
#include <vtkActor.h>
#include <vtkAxesActor.h>
#include <vtkCamera.h>
#include <vtkCellArray.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyLine.h>
#include <vtkConeSource.h>
#include <vtkCubeSource.h>
#include <vtkCylinderSource.h>
#include <vtkLineSource.h>
#include <vtkMatrix4x4.h>
#include <vtkNew.h>
#include <vtkParametricFunctionSource.h>
#include <vtkParametricTorus.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>
#include <vtkGenericOpenGLRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkCoordinate.h>
#include <vtkTextActor.h>
#include <vtkTextProperty.h>
#include <vtkTransform.h>
#include <vtkTubeFilter.h>
#include <vtkTransformPolyDataFilter.h>
#include <vector>

namespace gimballab::widgets {

using core::math::Quat;
using core::math::Vec3;

namespace {

struct Rgb {
  double r, g, b;
};
constexpr Rgb kBase{0.35, 0.37, 0.40}, kBearing{0.55, 0.58, 0.62}, kYoke{0.30, 0.45, 0.70},
    kInner{0.85, 0.55, 0.20}, kPlate{0.70, 0.70, 0.72}, kSensor{0.15, 0.15, 0.17},
    kHighlight{1.0, 0.85, 0.10}, kCube{0.88, 0.86, 0.80}, kTable{0.62, 0.50, 0.38}, kTableEdge{0.45, 0.35, 0.26};
/// Edge length of the drawn calibration cube, m (the sensor sits at its centre).
constexpr double kCubeSide = 0.22;

vtkSmartPointer<vtkActor> actorFrom(vtkAlgorithm* source, const Rgb& c, vtkTransform* place = nullptr) {
  vtkSmartPointer<vtkPolyDataMapper> mapper = vtkSmartPointer<vtkPolyDataMapper>::New();
  if (place) {
    auto tf = vtkSmartPointer<vtkTransformPolyDataFilter>::New();
    tf->SetInputConnection(source->GetOutputPort());
    tf->SetTransform(place);
    mapper->SetInputConnection(tf->GetOutputPort());
  } else {
    mapper->SetInputConnection(source->GetOutputPort());
  }
  auto actor = vtkSmartPointer<vtkActor>::New();
  actor->SetMapper(mapper);
  actor->GetProperty()->SetColor(c.r, c.g, c.b);
  actor->GetProperty()->SetSpecular(0.3);
  actor->GetProperty()->SetSpecularPower(20);
  return actor;
}

vtkSmartPointer<vtkActor> box(double sx, double sy, double sz, const Vec3& center, const Rgb& c) {
  auto cube = vtkSmartPointer<vtkCubeSource>::New();
  cube->SetXLength(sx);
  cube->SetYLength(sy);
  cube->SetZLength(sz);
  cube->SetCenter(center.x(), center.y(), center.z());
  return actorFrom(cube, c);
}

/// A cylinder of radius r and height h along the given axis (0 x, 1 y, 2 z), centred at c.
vtkSmartPointer<vtkActor> cylinder(double r, double h, int axis, const Vec3& c, const Rgb& color) {
  auto cyl = vtkSmartPointer<vtkCylinderSource>::New();
  cyl->SetRadius(r);
  cyl->SetHeight(h);
  cyl->SetResolution(48);
  auto t = vtkSmartPointer<vtkTransform>::New();
  t->Translate(c.x(), c.y(), c.z());
  if (axis == 0) t->RotateZ(-90);  // vtkCylinderSource is along Y
  if (axis == 2) t->RotateX(90);
  return actorFrom(cyl, color, t);
}

/// An arrow from the origin along `dir` of length `len` (shaft + cone).
std::vector<vtkSmartPointer<vtkActor>> arrow(const Vec3& origin, const Vec3& dir, double len, const Rgb& c) {
  std::vector<vtkSmartPointer<vtkActor>> out;
  const Vec3 d = dir.normalized();
  const Vec3 tipBase = origin + d * (len * 0.8);
  auto line = vtkSmartPointer<vtkLineSource>::New();
  line->SetPoint1(origin.data());
  line->SetPoint2(tipBase.data());
  auto a = actorFrom(line, c);
  a->GetProperty()->SetLineWidth(4);
  a->GetProperty()->SetLighting(false);
  out.push_back(a);
  auto cone = vtkSmartPointer<vtkConeSource>::New();
  cone->SetHeight(len * 0.2);
  cone->SetRadius(len * 0.06);
  cone->SetResolution(24);
  const Vec3 cc = origin + d * (len * 0.9);
  cone->SetCenter(cc.x(), cc.y(), cc.z());
  cone->SetDirection(d.x(), d.y(), d.z());
  out.push_back(actorFrom(cone, c));
  return out;
}

void setPose(vtkProp3D* prop, const Quat& q) {
  const Eigen::Matrix3d r = q.toRotationMatrix();
  vtkNew<vtkMatrix4x4> m;
  m->Identity();
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) m->SetElement(i, k, r(i, k));
  prop->SetUserMatrix(m);
}

}  // namespace

struct GimbalView3D::Parts {
  std::vector<vtkSmartPointer<vtkActor>> yoke, inner, sensor, ghost;
  /// setGhosts: one group (box and axes) per ghost, made when first needed.
  std::vector<std::vector<vtkSmartPointer<vtkActor>>> ghosts;
  std::vector<vtkSmartPointer<vtkActor>> base, bearingRing;
  // Without the gimbal: the cube (posed as the sensor), the table it stands on, and the
  // turntable's fixed stand and turning disc (posed as the yoke: it turns with the bearing).
  std::vector<vtkSmartPointer<vtkActor>> cube, table, turntableStand, turntableDisc;
  vtkSmartPointer<vtkTextActor> legend;
  vtkSmartPointer<vtkAxesActor> earth;
  vtkSmartPointer<vtkActor> axisBearing, axisOuter, axisInner;
  vtkSmartPointer<vtkLineSource> lineBearing, lineOuter, lineInner;
  // Sense of a rotation: an arc with a cone at its end.
  vtkSmartPointer<vtkPolyData> arc;
  vtkSmartPointer<vtkActor> arcActor, arcTip;
  vtkSmartPointer<vtkConeSource> arcCone;
};

GimbalView3D::GimbalView3D(QWidget* parent) : VtkGlWidget(parent), m_parts(new Parts) { build(); }

GimbalView3D::~GimbalView3D() { delete m_parts; }

void GimbalView3D::build() {
  vtkRenderer* ren = renderer();
  ren->SetBackground(0.97, 0.97, 0.98);
  ren->SetBackground2(0.80, 0.84, 0.90);
  ren->GradientBackgroundOn();
  Parts& p = *m_parts;

  // Fixed base and bearing ring (the ring turns with the bearing: drawn with the yoke's pose).
  p.base.push_back(box(0.62, 0.62, 0.03, Vec3(0, 0, -0.335), kBase));
  auto ring = cylinder(0.20, 0.03, 2, Vec3(0, 0, -0.305), kBearing);
  p.bearingRing.push_back(ring);
  // Yoke: a turntable disc, two posts carrying the outer pivots at (0, +-0.26, 0).
  p.yoke.push_back(cylinder(0.22, 0.02, 2, Vec3(0, 0, -0.28), kYoke));
  p.yoke.push_back(box(0.05, 0.03, 0.30, Vec3(0, 0.275, -0.13), kYoke));
  p.yoke.push_back(box(0.05, 0.03, 0.30, Vec3(0, -0.275, -0.13), kYoke));
  p.yoke.push_back(cylinder(0.025, 0.04, 1, Vec3(0, 0.25, 0), kYoke));
  p.yoke.push_back(cylinder(0.025, 0.04, 1, Vec3(0, -0.25, 0), kYoke));
  // Inner frame: a ring in the X-Y plane on the outer pivots, with a cross-bar carrying the
  // inner turning device below the sensor plate.
  auto torus = vtkSmartPointer<vtkParametricTorus>::New();
  torus->SetRingRadius(0.23);
  torus->SetCrossSectionRadius(0.014);
  auto torusSource = vtkSmartPointer<vtkParametricFunctionSource>::New();
  torusSource->SetParametricFunction(torus);
  torusSource->SetUResolution(72);
  torusSource->SetVResolution(12);
  p.inner.push_back(actorFrom(torusSource, kInner));
  p.inner.push_back(box(0.03, 0.46, 0.02, Vec3(0, 0, -0.045), kInner));
  // Sensor plate (inner turning device) and the sensor box with its axes.
  p.sensor.push_back(cylinder(0.13, 0.015, 2, Vec3(0, 0, -0.025), kPlate));
  p.sensor.push_back(box(0.14, 0.09, 0.03, Vec3(0, 0, 0.0), kSensor));
  for (const auto& a : arrow(Vec3(0, 0, 0.0), Vec3::UnitX(), 0.20, {0.85, 0.15, 0.15})) p.sensor.push_back(a);
  for (const auto& a : arrow(Vec3(0, 0, 0.0), Vec3::UnitY(), 0.20, {0.15, 0.65, 0.20})) p.sensor.push_back(a);
  for (const auto& a : arrow(Vec3(0, 0, 0.0), Vec3::UnitZ(), 0.20, {0.15, 0.30, 0.90})) p.sensor.push_back(a);
  // Ghost: a translucent copy of the sensor box and its axes.
  p.ghost.push_back(box(0.14, 0.09, 0.03, Vec3(0, 0, 0.0), {0.2, 0.6, 0.9}));
  for (const auto& a : arrow(Vec3(0, 0, 0.0), Vec3::UnitX(), 0.20, {0.85, 0.15, 0.15})) p.ghost.push_back(a);
  for (const auto& a : arrow(Vec3(0, 0, 0.0), Vec3::UnitY(), 0.20, {0.15, 0.65, 0.20})) p.ghost.push_back(a);
  for (const auto& a : arrow(Vec3(0, 0, 0.0), Vec3::UnitZ(), 0.20, {0.15, 0.30, 0.90})) p.ghost.push_back(a);
  for (auto& a : p.ghost) {
    a->GetProperty()->SetOpacity(0.35);
    a->SetVisibility(false);
  }

  // Calibration cube: the sensor sits at its centre, axes along the cube's edges. A coloured
  // sticker on each positive face tells the faces apart; the negative faces are plain.
  const double half = kCubeSide / 2;
  p.cube.push_back(box(kCubeSide, kCubeSide, kCubeSide, Vec3::Zero(), kCube));
  const Rgb axisColours[3] = {{0.85, 0.15, 0.15}, {0.15, 0.65, 0.20}, {0.15, 0.30, 0.90}};
  for (int k = 0; k < 3; ++k) {
    Vec3 size = Vec3::Constant(0.7 * kCubeSide);
    size(k) = 0.006;
    const Vec3 centre = Vec3::Unit(k) * (half + 0.002);
    p.cube.push_back(box(size.x(), size.y(), size.z(), centre, axisColours[k]));
  }
  for (int k = 0; k < 3; ++k)
    for (const auto& a : arrow(Vec3::Zero(), Vec3::Unit(k), half + 0.12, axisColours[k])) p.cube.push_back(a);
  // The table the cube is placed on (its top touches the cube's lowest face).
  p.table.push_back(box(0.70, 0.62, 0.03, Vec3(0, 0, -half - 0.015), kTable));
  p.table.push_back(box(0.70, 0.03, 0.05, Vec3(0, 0.295, -half + 0.025), kTableEdge));  // the edge to press against
  // Turntable: a fixed stand, and the disc with a marker so that its turning shows.
  const double discTop = -half;
  p.turntableStand.push_back(box(0.56, 0.56, 0.04, Vec3(0, 0, discTop - 0.13), kBase));
  p.turntableStand.push_back(cylinder(0.06, 0.09, 2, Vec3(0, 0, discTop - 0.065), kBearing));
  p.turntableDisc.push_back(cylinder(0.25, 0.025, 2, Vec3(0, 0, discTop - 0.0125), kYoke));
  p.turntableDisc.push_back(box(0.07, 0.03, 0.012, Vec3(0.205, 0, discTop + 0.002), kSensor));
  for (auto* group : {&p.cube, &p.table, &p.turntableStand, &p.turntableDisc})
    for (auto& a : *group) a->SetVisibility(false);

  for (auto* group : {&p.base, &p.bearingRing, &p.yoke, &p.inner, &p.sensor, &p.ghost, &p.cube, &p.table,
                      &p.turntableStand, &p.turntableDisc})
    for (auto& a : *group) ren->AddActor(a);

  // Joint axes as long thin lines through the centre.
  auto axisLine = [&](vtkSmartPointer<vtkLineSource>& src, const Rgb& c) {
    src = vtkSmartPointer<vtkLineSource>::New();
    auto a = actorFrom(src, c);
    a->GetProperty()->SetLineWidth(2);
    a->GetProperty()->SetLighting(false);
    a->GetProperty()->SetLineStipplePattern(0xf0f0);
    ren->AddActor(a);
    return a;
  };
  p.axisBearing = axisLine(p.lineBearing, {0.3, 0.3, 0.3});
  p.axisOuter = axisLine(p.lineOuter, kYoke);
  p.axisInner = axisLine(p.lineInner, kInner);

  // Sense of rotation of the part to turn (hidden until a rotation step asks for it).
  p.arc = vtkSmartPointer<vtkPolyData>::New();
  {
    // A tube, not a wide line: OpenGL core profiles draw lines one pixel wide.
    auto tube = vtkSmartPointer<vtkTubeFilter>::New();
    tube->SetInputData(p.arc);
    tube->SetRadius(0.009);
    tube->SetNumberOfSides(12);
    auto mapper = vtkSmartPointer<vtkPolyDataMapper>::New();
    mapper->SetInputConnection(tube->GetOutputPort());
    p.arcActor = vtkSmartPointer<vtkActor>::New();
    p.arcActor->SetMapper(mapper);
    p.arcActor->GetProperty()->SetColor(0.90, 0.25, 0.10);
    p.arcActor->SetVisibility(false);
    ren->AddActor(p.arcActor);
    p.arcCone = vtkSmartPointer<vtkConeSource>::New();
    p.arcCone->SetHeight(0.07);
    p.arcCone->SetRadius(0.028);
    p.arcCone->SetResolution(24);
    p.arcTip = actorFrom(p.arcCone, {0.90, 0.25, 0.10});
    p.arcTip->SetVisibility(false);
    ren->AddActor(p.arcTip);
  }

  // Earth axes (placed in a corner of the base, table or stand by updatePoses()).
  p.earth = vtkSmartPointer<vtkAxesActor>::New();
  auto& earth = p.earth;
  earth->SetTotalLength(0.12, 0.12, 0.12);
  earth->SetXAxisLabelText("X_E");
  earth->SetYAxisLabelText("Y_E");
  earth->SetZAxisLabelText("Z_E");
  earth->SetShaftTypeToCylinder();
  earth->SetCylinderRadius(0.03);
  earth->AxisLabelsOff();
  ren->AddActor(earth);

  p.legend = vtkSmartPointer<vtkTextActor>::New();
  p.legend->GetTextProperty()->SetFontSize(14);
  p.legend->GetTextProperty()->SetColor(0.2, 0.2, 0.25);
  p.legend->GetTextProperty()->SetVerticalJustificationToTop();
  p.legend->GetPositionCoordinate()->SetCoordinateSystemToNormalizedViewport();
  p.legend->SetPosition(0.015, 0.985);
  ren->AddActor2D(p.legend);

  resetCamera();
  updatePoses();
}

void GimbalView3D::resetCamera() {
  vtkCamera* cam = renderer()->GetActiveCamera();
  cam->SetFocalPoint(0, 0, -0.05);
  cam->SetPosition(1.25, -0.95, 0.75);
  cam->SetViewUp(0, 0, 1);
  cam->SetViewAngle(30);
  renderer()->ResetCameraClippingRange();
  render();
}

Apparatus GimbalView3D::apparatusFromName(const std::string& device) {
  if (device == "cube") return Apparatus::Cube;
  if (device == "turntable") return Apparatus::Turntable;
  return Apparatus::Gimbal;
}

void GimbalView3D::setApparatus(Apparatus apparatus) {
  m_apparatus = apparatus;
  updatePoses();
}

void GimbalView3D::setDials(const core::gimbal::DialAngles& d) {
  m_dials = d;
  updatePoses();
}

void GimbalView3D::setModel(const core::gimbal::GimbalModel& model) {
  m_model = model;
  updatePoses();
}

void GimbalView3D::setHighlight(std::optional<core::gimbal::Joint> joint) {
  m_highlight = joint;
  updatePoses();
}

void GimbalView3D::setGhost(std::optional<Quat> q_ES) {
  m_ghost = q_ES;
  updatePoses();
}

void GimbalView3D::setGhosts(const std::vector<GhostPose>& ghosts) {
  m_ghosts = ghosts;
  Parts& p = *m_parts;
  while (p.ghosts.size() < m_ghosts.size()) {
    std::vector<vtkSmartPointer<vtkActor>> g;
    g.push_back(box(0.14, 0.09, 0.03, Vec3(0, 0, 0.0), {0.2, 0.6, 0.9}));
    for (const auto& a : arrow(Vec3(0, 0, 0.0), Vec3::UnitX(), 0.20, {0.85, 0.15, 0.15})) g.push_back(a);
    for (const auto& a : arrow(Vec3(0, 0, 0.0), Vec3::UnitY(), 0.20, {0.15, 0.65, 0.20})) g.push_back(a);
    for (const auto& a : arrow(Vec3(0, 0, 0.0), Vec3::UnitZ(), 0.20, {0.15, 0.30, 0.90})) g.push_back(a);
    for (auto& a : g) {
      a->GetProperty()->SetOpacity(0.4);
      renderer()->AddActor(a);
    }
    p.ghosts.push_back(std::move(g));
  }
  updatePoses();
}

void GimbalView3D::setSensorPose(std::optional<Quat> q_ES) {
  m_sensorPose = q_ES;
  updatePoses();
}

void GimbalView3D::setRotationArrow(std::optional<core::gimbal::Joint> joint, double dial_travel_deg) {
  m_arrowJoint = joint;
  m_arrowTravel_deg = dial_travel_deg;
  updatePoses();
}

void GimbalView3D::setShowJointAxes(bool on) {
  m_showAxes = on;
  updatePoses();
}

void GimbalView3D::updateRotationArrow(const core::gimbal::GimbalModel::StagePoses& poses) {
  using core::gimbal::Joint;
  Parts& p = *m_parts;
  m_arrowAxis.reset();
  const bool show = m_arrowJoint.has_value() && m_arrowTravel_deg != 0.0;
  p.arcActor->SetVisibility(show);
  p.arcTip->SetVisibility(show);
  if (!show) return;
  // The sense from the model itself: how the moving part turns for a small dial travel.
  core::gimbal::DialAngles d = m_dials;
  const double step = m_arrowTravel_deg > 0 ? 1.0 : -1.0;
  Quat before, after;
  const auto moved = [&](const core::gimbal::GimbalModel::StagePoses& s) {
    return *m_arrowJoint == Joint::Bearing ? s.yoke_E : *m_arrowJoint == Joint::Outer ? s.innerFrame_E : s.sensor_E;
  };
  before = moved(poses);
  if (*m_arrowJoint == Joint::Bearing) d.bearing_deg += step;
  if (*m_arrowJoint == Joint::Outer) d.outer_deg += step;
  if (*m_arrowJoint == Joint::Inner) d.inner_deg += step;
  after = moved(m_model.stagePoses(d));
  const Vec3 w = core::math::quatLog(after * before.conjugate());
  if (!(w.norm() > 0)) return;
  const Vec3 axis = w.normalized();
  m_arrowAxis = axis;
  // Where to draw it: around the base for the bearing, beside the frame for the outer device,
  // just above the sensor plate for the inner device.
  // (Placed along the joint's own axis direction, whatever the sense of the turn.)
  const auto jointAxes = m_model.axes(m_dials);
  double radius = 0.19, offset = 0.06;
  Vec3 along = jointAxes.inner_E;
  if (*m_arrowJoint == Joint::Bearing) {
    // Gimbal: around the base; cube: around the cube; turntable: around the disc.
    radius = m_apparatus == Apparatus::Gimbal ? 0.34 : m_apparatus == Apparatus::Cube ? 0.24 : 0.31;
    offset = m_apparatus == Apparatus::Gimbal ? -0.25 : m_apparatus == Apparatus::Cube ? 0.0 : -kCubeSide / 2;
    along = jointAxes.bearing_E.z() < 0 ? Vec3(-jointAxes.bearing_E) : jointAxes.bearing_E;
  } else if (*m_arrowJoint == Joint::Outer) {
    radius = 0.33;
    offset = 0.0;
    along = jointAxes.outer_E;
  }
  const Vec3 centre = along.normalized() * offset;
  const int n = 60;
  const double sweep = 1.5 * core::math::kPi;  // three quarters of a turn
  // The arrowhead ends on the side facing the default camera, where nothing hides it.
  const Vec3 camera(1.25, -0.95, 0.75);
  Vec3 e = camera - camera.dot(axis) * axis;
  e = e.norm() > 1e-6 ? Vec3(e.normalized()) : axis.unitOrthogonal();
  const Vec3 u = std::cos(-sweep) * e + std::sin(-sweep) * axis.cross(e);
  const Vec3 v = axis.cross(u);
  auto points = vtkSmartPointer<vtkPoints>::New();
  auto line = vtkSmartPointer<vtkPolyLine>::New();
  line->GetPointIds()->SetNumberOfIds(n + 1);
  for (int i = 0; i <= n; ++i) {
    const double th = sweep * i / n;
    const Vec3 q = centre + radius * (std::cos(th) * u + std::sin(th) * v);
    points->InsertNextPoint(q.x(), q.y(), q.z());
    line->GetPointIds()->SetId(i, i);
  }
  auto cells = vtkSmartPointer<vtkCellArray>::New();
  cells->InsertNextCell(line);
  p.arc->SetPoints(points);
  p.arc->SetLines(cells);
  p.arc->Modified();
  const Vec3 tip = centre + radius * (std::cos(sweep) * u + std::sin(sweep) * v);
  const Vec3 tangent = -std::sin(sweep) * u + std::cos(sweep) * v;
  const Vec3 cc = tip + tangent * 0.03;
  p.arcCone->SetCenter(cc.x(), cc.y(), cc.z());
  p.arcCone->SetDirection(tangent.x(), tangent.y(), tangent.z());
}

void GimbalView3D::updatePoses() {
  using core::gimbal::Joint;
  Parts& p = *m_parts;
  const auto poses = m_model.stagePoses(m_dials);
  const bool gimbal = m_apparatus == Apparatus::Gimbal, turntable = m_apparatus == Apparatus::Turntable;
  const auto show = [](std::vector<vtkSmartPointer<vtkActor>>& parts, bool on) {
    for (auto& a : parts) a->SetVisibility(on);
  };
  const bool sensorOnly = m_apparatus == Apparatus::Sensor;
  for (auto* group : {&p.base, &p.bearingRing, &p.yoke, &p.inner, &p.sensor}) show(*group, gimbal);
  show(p.cube, !gimbal && !sensorOnly);
  show(p.table, m_apparatus == Apparatus::Cube);
  show(p.turntableStand, turntable);
  show(p.turntableDisc, turntable);
  // The cube is where the gimbal would hold the sensor: the step's expected orientation.
  for (auto& a : p.cube) setPose(a, poses.sensor_E);
  for (auto& a : p.turntableDisc) setPose(a, poses.yoke_E);
  // Earth axes in a corner of whatever stands on the ground (by a user transform: with
  // SetPosition the axes were drawn at the origin, inside the sensor).
  const Vec3 corner = gimbal      ? Vec3(-0.27, -0.27, -0.32)
                      : turntable ? Vec3(-0.25, -0.25, -kCubeSide / 2 - 0.11)
                                  : Vec3(-0.31, -0.27, -kCubeSide / 2);
  auto place = vtkSmartPointer<vtkTransform>::New();
  place->Translate(corner.x(), corner.y(), corner.z());
  p.earth->SetUserTransform(place);
  // The legend names the joint axes only while they are drawn (setShowJointAxes).
  // Short lines: the view is often narrow (the wizard, the replay), and a line longer than the
  // view is cut at its right edge.
  p.legend->SetInput(gimbal ? (m_showAxes ? "sensor axes: X_S red, Y_S green, Z_S blue\ndashed: joint axes"
                                          : "sensor axes: X_S red, Y_S green, Z_S blue")
                     : turntable
                         ? (m_showAxes ? "sensor axes: X_S red, Y_S green, Z_S blue\nfaces +X, +Y, +Z; line: turntable axis"
                                       : "sensor axes: X_S red, Y_S green, Z_S blue\nfaces +X, +Y, +Z")
                         : "sensor axes: X_S red, Y_S green, Z_S blue\ncoloured faces of the cube: +X, +Y, +Z");
  for (auto& a : p.bearingRing) setPose(a, poses.yoke_E);
  for (auto& a : p.yoke) setPose(a, poses.yoke_E);
  for (auto& a : p.inner) setPose(a, poses.innerFrame_E);
  for (auto& a : p.sensor) setPose(a, poses.sensor_E);
  if (sensorOnly) {
    // The sensor box and its axes without the plate (the first part), at the given pose.
    for (std::size_t i = 1; i < p.sensor.size(); ++i) {
      p.sensor[i]->SetVisibility(m_sensorPose.has_value());
      if (m_sensorPose) setPose(p.sensor[i], *m_sensorPose);
    }
    p.legend->SetInput("X_S red   Y_S green   Z_S blue");
  }
  for (std::size_t k = 0; k < p.ghosts.size(); ++k) {
    const bool on = k < m_ghosts.size();
    for (std::size_t i = 0; i < p.ghosts[k].size(); ++i) {
      auto& a = p.ghosts[k][i];
      a->SetVisibility(on);
      if (!on) continue;
      setPose(a, m_ghosts[k].q_ES);
      if (i == 0) a->GetProperty()->SetColor(m_ghosts[k].r, m_ghosts[k].g, m_ghosts[k].b);
    }
  }
  for (auto& a : p.ghost) {
    a->SetVisibility(m_ghost.has_value());
    if (m_ghost) setPose(a, *m_ghost);
  }
  auto tint = [&](std::vector<vtkSmartPointer<vtkActor>>& parts, const Rgb& normal, bool on, std::size_t count) {
    for (std::size_t i = 0; i < parts.size() && i < count; ++i) {
      const Rgb c = on ? kHighlight : normal;
      parts[i]->GetProperty()->SetColor(c.r, c.g, c.b);
    }
  };
  tint(p.bearingRing, kBearing, m_highlight == Joint::Bearing, 1);
  tint(p.yoke, kYoke, m_highlight == Joint::Bearing, p.yoke.size());
  tint(p.inner, kInner, m_highlight == Joint::Outer, p.inner.size());
  tint(p.sensor, kPlate, m_highlight == Joint::Inner, 1);
  tint(p.turntableDisc, kYoke, m_highlight == Joint::Bearing, 1);

  const auto axes = m_model.axes(m_dials);
  const double lock = m_model.lockMargin_deg(m_dials);
  auto setLine = [&](vtkLineSource* src, vtkActor* actor, const Vec3& dir, double len, bool locked) {
    const Vec3 a = -dir * len, b = dir * len;
    src->SetPoint1(a.data());
    src->SetPoint2(b.data());
    actor->SetVisibility(m_showAxes && gimbal);
    if (locked) actor->GetProperty()->SetColor(0.9, 0.1, 0.1);
  };
  const bool locked = lock < 5.0;
  setLine(p.lineBearing, p.axisBearing, axes.bearing_E, 0.45, locked && gimbal);
  if (!locked || !gimbal) p.axisBearing->GetProperty()->SetColor(0.3, 0.3, 0.3);
  if (turntable) p.axisBearing->SetVisibility(m_showAxes);  // the turntable's own axis
  setLine(p.lineOuter, p.axisOuter, axes.outer_E, 0.42, false);
  setLine(p.lineInner, p.axisInner, axes.inner_E, 0.40, locked);
  if (!locked) p.axisInner->GetProperty()->SetColor(kInner.r, kInner.g, kInner.b);
  updateRotationArrow(poses);
  render();
}

QRect GimbalView3D::captionRect() const {
  if (framesRendered() == 0) return {};
  // The box is relative to the caption's anchor (its position); VTK counts rows from the
  // bottom.
  double b[4] = {0, 0, 0, 0};
  m_parts->legend->GetBoundingBox(renderer(), b);
  const int* anchor = m_parts->legend->GetPositionCoordinate()->GetComputedDisplayValue(renderer());
  const int* size = renderWindow()->GetSize();
  if (!anchor || !size) return {};
  const double x0 = anchor[0] + b[0], x1 = anchor[0] + b[1], y0 = anchor[1] + b[2], y1 = anchor[1] + b[3];
  const int h = size[1];
  return QRect(QPoint(static_cast<int>(std::floor(x0)), h - static_cast<int>(std::ceil(y1))),
               QPoint(static_cast<int>(std::ceil(x1)), h - static_cast<int>(std::floor(y0))));
}

double GimbalView3D::sensorFacingCamera() const {
  vtkCamera* cam = renderer()->GetActiveCamera();
  double pos[3], focal[3];
  cam->GetPosition(pos);
  cam->GetFocalPoint(focal);
  const auto poses = m_model.stagePoses(m_dials);
  const Vec3 up_S = poses.sensor_E * Vec3::UnitZ();
  const Vec3 to_cam = Vec3(pos[0] - focal[0], pos[1] - focal[1], pos[2] - focal[2]).normalized();
  return up_S.dot(to_cam);
}

void GimbalView3D::aimCameraAtSensor() {
  vtkCamera* cam = renderer()->GetActiveCamera();
  double pos[3], focal[3];
  cam->GetPosition(pos);
  cam->GetFocalPoint(focal);
  const Vec3 f(focal[0], focal[1], focal[2]);
  const Vec3 from = Vec3(pos[0], pos[1], pos[2]) - f;
  const double dist = from.norm();
  const Vec3 up_S = m_model.stagePoses(m_dials).sensor_E * Vec3::UnitZ();
  // Halfway between the default oblique direction and the sensor's face, kept above the
  // ground plane (at least 20 deg elevation), so the stand stays in view.
  Vec3 d = (from.normalized() + up_S).normalized();
  if (!d.allFinite() || d.norm() < 0.5) d = from.normalized();
  const double min_z = std::sin(20.0 * core::math::kRadPerDeg);
  if (d.z() < min_z) {
    const Vec3 h(d.x(), d.y(), 0.0);
    d = h.norm() > 1e-9 ? (h.normalized() * std::cos(20.0 * core::math::kRadPerDeg) + Vec3(0, 0, min_z)).normalized()
                        : Vec3(0, 0, 1);
  }
  const Vec3 p = f + dist * d;
  cam->SetPosition(p.x(), p.y(), p.z());
  cam->SetViewUp(0, 0, 1);
  renderer()->ResetCameraClippingRange();
  render();
}

bool GimbalView3D::sensorShown() const {
  return m_parts->sensor.size() > 1 && m_parts->sensor[1]->GetVisibility() != 0;
}

QString GimbalView3D::captionText() const { return QString::fromUtf8(m_parts->legend->GetInput()); }

}  // namespace gimballab::widgets
