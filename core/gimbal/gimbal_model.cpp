#include "core/gimbal/gimbal_model.hpp"

#include <cmath>
#include <random>

namespace gimballab::core::gimbal {

using math::kRadPerDeg;

std::string jointName(Joint j) {
  switch (j) {
    case Joint::Bearing: return "bearing";
    case Joint::Outer: return "outer";
    case Joint::Inner: return "inner";
  }
  return "?";
}

Result<Joint> jointFromName(const std::string& name) {
  if (name == "bearing") return Joint::Bearing;
  if (name == "outer") return Joint::Outer;
  if (name == "inner") return Joint::Inner;
  return fail("unknown joint '" + name + "' (expected bearing, outer or inner)");
}

double& dial(DialAngles& d, Joint j) {
  return j == Joint::Bearing ? d.bearing_deg : j == Joint::Outer ? d.outer_deg : d.inner_deg;
}
double dial(const DialAngles& d, Joint j) {
  return j == Joint::Bearing ? d.bearing_deg : j == Joint::Outer ? d.outer_deg : d.inner_deg;
}

double snapToDetent(double a) { return std::round(a / kDetent_deg) * kDetent_deg; }

namespace {
Quat smallTilt(double about_a_deg, int axis_a, double about_b_deg, int axis_b) {
  auto rot = [](int axis, double deg) {
    const double r = deg * kRadPerDeg;
    return axis == 0 ? math::rotX(r) : axis == 1 ? math::rotY(r) : math::rotZ(r);
  };
  return rot(axis_a, about_a_deg) * rot(axis_b, about_b_deg);
}
}  // namespace

std::vector<std::string> GimbalErrors::validate() const {
  std::vector<std::string> problems;
  const std::pair<const char*, double> fields[] = {
      {"bearing_tilt_x_deg", bearing_tilt_x_deg}, {"bearing_tilt_y_deg", bearing_tilt_y_deg},
      {"outer_tilt_x_deg", outer_tilt_x_deg},     {"outer_tilt_z_deg", outer_tilt_z_deg},
      {"inner_tilt_x_deg", inner_tilt_x_deg},     {"inner_tilt_y_deg", inner_tilt_y_deg},
      {"bearing_zero_deg", bearing_zero_deg},     {"outer_zero_deg", outer_zero_deg},
      {"inner_zero_deg", inner_zero_deg},         {"bearing_wobble_deg", bearing_wobble_deg},
      {"mount_roll_deg", mount_roll_deg},         {"mount_pitch_deg", mount_pitch_deg},
      {"mount_yaw_deg", mount_yaw_deg}};
  for (const auto& [name, v] : fields) {
    if (!std::isfinite(v)) problems.push_back(std::string(name) + " is not a finite number");
    else if (std::abs(v) > 10.0) problems.push_back(std::string(name) + " = " + std::to_string(v) + " deg is not a small construction error (limit 10 deg)");
  }
  if (!std::isfinite(bearing_wobble_phase_deg)) problems.push_back("bearing_wobble_phase_deg is not a finite number");
  return problems;
}

GimbalErrors GimbalErrors::typical(uint64_t seed) {
  std::mt19937_64 rng(seed ^ 0x9e3779b97f4a7c15ULL);
  std::uniform_real_distribution<double> tilt(-0.4, 0.4), zero(-0.3, 0.3), phase(0.0, 360.0);
  std::uniform_real_distribution<double> inner(-1.5, 1.5), wobble(0.05, 0.2);
  GimbalErrors e;
  e.bearing_tilt_x_deg = tilt(rng);
  e.bearing_tilt_y_deg = tilt(rng);
  e.outer_tilt_x_deg = tilt(rng);
  e.outer_tilt_z_deg = tilt(rng);
  // The thesis saw inner-frame misalignment as quaternion parts up to 0.03 (about 1.7 deg).
  e.inner_tilt_x_deg = inner(rng);
  e.inner_tilt_y_deg = inner(rng);
  e.bearing_zero_deg = zero(rng);
  e.outer_zero_deg = zero(rng);
  e.inner_zero_deg = zero(rng);
  e.bearing_wobble_deg = wobble(rng);
  e.bearing_wobble_phase_deg = phase(rng);
  e.mount_roll_deg = tilt(rng);
  e.mount_pitch_deg = tilt(rng);
  e.mount_yaw_deg = tilt(rng);
  return e;
}

nlohmann::json GimbalErrors::toJson() const {
  return {{"bearing_tilt_x_deg", bearing_tilt_x_deg}, {"bearing_tilt_y_deg", bearing_tilt_y_deg},
          {"outer_tilt_x_deg", outer_tilt_x_deg},     {"outer_tilt_z_deg", outer_tilt_z_deg},
          {"inner_tilt_x_deg", inner_tilt_x_deg},     {"inner_tilt_y_deg", inner_tilt_y_deg},
          {"bearing_zero_deg", bearing_zero_deg},     {"outer_zero_deg", outer_zero_deg},
          {"inner_zero_deg", inner_zero_deg},         {"bearing_wobble_deg", bearing_wobble_deg},
          {"bearing_wobble_phase_deg", bearing_wobble_phase_deg},
          {"mount_roll_deg", mount_roll_deg},         {"mount_pitch_deg", mount_pitch_deg},
          {"mount_yaw_deg", mount_yaw_deg}};
}

Result<GimbalErrors> GimbalErrors::fromJson(const nlohmann::json& j, const std::string& where) {
  if (!j.is_object()) return fail(where + ": gimbal errors must be a JSON object");
  GimbalErrors e;
  const nlohmann::json known = e.toJson();
  for (const auto& [key, value] : j.items()) {
    if (!known.contains(key)) return fail(where + ": unknown gimbal error field '" + key + "'");
    if (!value.is_number()) return fail(where + ": field '" + key + "' must be a number (degrees)");
  }
  auto get = [&](const char* k, double& v) { if (j.contains(k)) v = j.at(k).get<double>(); };
  get("bearing_tilt_x_deg", e.bearing_tilt_x_deg);
  get("bearing_tilt_y_deg", e.bearing_tilt_y_deg);
  get("outer_tilt_x_deg", e.outer_tilt_x_deg);
  get("outer_tilt_z_deg", e.outer_tilt_z_deg);
  get("inner_tilt_x_deg", e.inner_tilt_x_deg);
  get("inner_tilt_y_deg", e.inner_tilt_y_deg);
  get("bearing_zero_deg", e.bearing_zero_deg);
  get("outer_zero_deg", e.outer_zero_deg);
  get("inner_zero_deg", e.inner_zero_deg);
  get("bearing_wobble_deg", e.bearing_wobble_deg);
  get("bearing_wobble_phase_deg", e.bearing_wobble_phase_deg);
  get("mount_roll_deg", e.mount_roll_deg);
  get("mount_pitch_deg", e.mount_pitch_deg);
  get("mount_yaw_deg", e.mount_yaw_deg);
  const auto problems = e.validate();
  if (!problems.empty()) return fail(where + ": " + problems.front());
  return e;
}

GimbalModel::GimbalModel(GimbalErrors errors) : m_errors(errors) {
  m_bearingTilt = smallTilt(errors.bearing_tilt_x_deg, 0, errors.bearing_tilt_y_deg, 1);
  m_outerTilt = smallTilt(errors.outer_tilt_x_deg, 0, errors.outer_tilt_z_deg, 2);
  m_innerTilt = smallTilt(errors.inner_tilt_x_deg, 0, errors.inner_tilt_y_deg, 1);
  m_mount = math::fromEulerZyxDeg({errors.mount_roll_deg, errors.mount_pitch_deg, errors.mount_yaw_deg});
}

Quat GimbalModel::idealQ_ES(const DialAngles& d) {
  return (math::rotZ(-d.bearing_deg * kRadPerDeg) * math::rotY(-d.outer_deg * kRadPerDeg) *
          math::rotZ(-d.inner_deg * kRadPerDeg))
      .normalized();
}

GimbalModel::StagePoses GimbalModel::stagePoses(const DialAngles& d) const {
  const GimbalErrors& e = m_errors;
  // A tilted joint axis: rotate about tilt * nominal axis, i.e. tilt * R(nominal) * tilt^-1.
  const Quat bearing = m_bearingTilt * math::rotZ(-(d.bearing_deg + e.bearing_zero_deg) * kRadPerDeg) * m_bearingTilt.conjugate();
  Quat wobble = Quat::Identity();
  if (e.bearing_wobble_deg != 0.0) {
    const double phase = (d.bearing_deg + e.bearing_wobble_phase_deg) * kRadPerDeg;
    wobble = math::quatExp(Vec3(std::cos(phase), std::sin(phase), 0.0) * (e.bearing_wobble_deg * kRadPerDeg));
  }
  const Quat outer = m_outerTilt * math::rotY(-(d.outer_deg + e.outer_zero_deg) * kRadPerDeg) * m_outerTilt.conjugate();
  const Quat inner = m_innerTilt * math::rotZ(-(d.inner_deg + e.inner_zero_deg) * kRadPerDeg) * m_innerTilt.conjugate();
  StagePoses p;
  p.yoke_E = (bearing * wobble).normalized();
  p.innerFrame_E = (p.yoke_E * outer).normalized();
  p.sensor_E = (p.innerFrame_E * inner * m_mount).normalized();
  return p;
}

Quat GimbalModel::q_ES(const DialAngles& d) const { return stagePoses(d).sensor_E; }

GimbalModel::Axes GimbalModel::axes(const DialAngles& d) const {
  const StagePoses p = stagePoses(d);
  Axes a;
  a.bearing_E = m_bearingTilt * Vec3::UnitZ();
  a.outer_E = p.yoke_E * (m_outerTilt * Vec3::UnitY());
  a.inner_E = p.innerFrame_E * (m_innerTilt * Vec3::UnitZ());
  return a;
}

double GimbalModel::lockMargin_deg(const DialAngles& d) const {
  const Axes a = axes(d);
  const double c = std::min(1.0, std::abs(a.inner_E.normalized().dot(a.bearing_E.normalized())));
  return std::acos(c) * math::kDegPerRad;
}

AxisUp axisUp(const Quat& q_ES) {
  const Vec3 up_S = math::upInSensor(q_ES);
  int best = 0;
  for (int k = 1; k < 3; ++k)
    if (std::abs(up_S(k)) > std::abs(up_S(best))) best = k;
  AxisUp r;
  r.axis = std::string(up_S(best) >= 0 ? "+" : "-") + "XYZ"[best];
  r.off_vertical_deg = std::acos(std::min(1.0, std::abs(up_S(best)))) * math::kDegPerRad;
  return r;
}

}  // namespace gimballab::core::gimbal
