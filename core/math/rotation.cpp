#include "core/math/rotation.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

namespace gimballab::core::math {

Quat rotX(double a) { return Quat(std::cos(a / 2), std::sin(a / 2), 0, 0); }
Quat rotY(double a) { return Quat(std::cos(a / 2), 0, std::sin(a / 2), 0); }
Quat rotZ(double a) { return Quat(std::cos(a / 2), 0, 0, std::sin(a / 2)); }

Quat fromEulerZyxDeg(const EulerZyxDeg& e) {
  return (rotZ(e.yaw_deg * kRadPerDeg) * rotY(e.pitch_deg * kRadPerDeg) *
          rotX(e.roll_deg * kRadPerDeg))
      .normalized();
}

EulerZyxDeg toEulerZyxDeg(const Quat& qin) {
  const Quat q = qin.normalized();
  const double w = q.w(), x = q.x(), y = q.y(), z = q.z();
  EulerZyxDeg e;
  const double sp = std::clamp(2.0 * (w * y - x * z), -1.0, 1.0);
  // Within 1e-9 of the singularity, roll and yaw are not separable: put it all into yaw.
  if (std::abs(sp) > 1.0 - 1e-12) {
    e.pitch_deg = std::copysign(90.0, sp);
    e.roll_deg = 0.0;
    e.yaw_deg = -std::copysign(1.0, sp) * 2.0 * std::atan2(x, w) * kDegPerRad;
    if (e.yaw_deg > 180.0) e.yaw_deg -= 360.0;
    if (e.yaw_deg <= -180.0) e.yaw_deg += 360.0;
    return e;
  }
  e.pitch_deg = std::asin(sp) * kDegPerRad;
  e.roll_deg = std::atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y)) * kDegPerRad;
  e.yaw_deg = std::atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z)) * kDegPerRad;
  return e;
}

Quat rotationBetween(const Vec3& from, const Vec3& to) {
  const double nf = from.norm(), nt = to.norm();
  if (!(nf > 0.0) || !(nt > 0.0) || !std::isfinite(nf) || !std::isfinite(nt)) return Quat::Identity();
  const Vec3 a = from / nf, b = to / nt;
  const double d = a.dot(b);
  if (d < -1.0 + 1e-12) {
    // Opposite: any axis perpendicular to a; pick the one least aligned with a's largest component.
    Vec3 axis = a.cross(Vec3::UnitX());
    if (axis.squaredNorm() < 1e-6) axis = a.cross(Vec3::UnitY());
    axis.normalize();
    return Quat(0.0, axis.x(), axis.y(), axis.z());
  }
  const Vec3 c = a.cross(b);
  Quat q(1.0 + d, c.x(), c.y(), c.z());
  return q.normalized();
}

double angleBetween_deg(const Vec3& a, const Vec3& b) {
  if (a.isZero(0.0) || b.isZero(0.0)) return 0.0;
  return std::atan2(a.cross(b).norm(), a.dot(b)) * kDegPerRad;
}

Vec3 upInSensor(const Quat& q_ES) { return q_ES.conjugate() * Vec3::UnitZ(); }

double geodesicAngle(const Quat& q, const Quat& p) {
  const double d = q.normalized().dot(p.normalized());
  const double c = std::clamp(2.0 * d * d - 1.0, -1.0, 1.0);
  return std::acos(c);
}

InclinationHeading inclinationHeading(const Quat& qin) {
  const Quat q = qin.normalized();
  InclinationHeading r;
  const double wz = std::sqrt(std::min(1.0, q.w() * q.w() + q.z() * q.z()));
  r.inclination_rad = 2.0 * std::acos(wz);
  r.heading_rad = q.w() == 0.0 ? kPi : 2.0 * std::atan(std::abs(q.z() / q.w()));
  return r;
}

Quat quaternionMean(std::span<const Quat> qs, std::span<const double> weights) {
  if (qs.empty()) return Quat::Identity();
  Eigen::Matrix4d m = Eigen::Matrix4d::Zero();
  for (std::size_t i = 0; i < qs.size(); ++i) {
    const Quat q = qs[i].normalized();
    const Eigen::Vector4d v(q.w(), q.x(), q.y(), q.z());
    const double w = weights.empty() ? 1.0 : weights[i];
    m.noalias() += w * v * v.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> es(m);
  const Eigen::Vector4d v = es.eigenvectors().col(3);
  Quat q(v(0), v(1), v(2), v(3));
  // Keep the hemisphere of the first sample so the mean has a stable sign.
  if (q.dot(qs[0]) < 0.0) q.coeffs() = -q.coeffs();
  return q.normalized();
}

Quat orientationFromGravity(const Vec3& acc_S) { return rotationBetween(acc_S, Vec3::UnitZ()); }

Quat quatExp(const Vec3& v) {
  const double angle = v.norm();
  if (angle < 1e-8) {
    // Second-order series keeps the result unit length to machine precision.
    Quat q(1.0 - angle * angle / 8.0, v.x() / 2, v.y() / 2, v.z() / 2);
    return q.normalized();
  }
  const double s = std::sin(angle / 2) / angle;
  return Quat(std::cos(angle / 2), v.x() * s, v.y() * s, v.z() * s);
}

Vec3 quatLog(const Quat& qin) {
  const Quat q = positiveW(qin.normalized());
  const Vec3 u = q.vec();
  const double s = u.norm();
  if (s < 1e-8) return 2.0 * u / std::max(q.w(), 1e-300);
  const double angle = 2.0 * std::atan2(s, q.w());
  return u * (angle / s);
}

Vec3 medianVector(std::span<const Vec3> vs) {
  Vec3 m = Vec3::Zero();
  if (vs.empty()) return m;
  std::vector<double> c(vs.size());
  for (int k = 0; k < 3; ++k) {
    for (std::size_t i = 0; i < vs.size(); ++i) c[i] = vs[i](k);
    const auto mid = c.begin() + static_cast<std::ptrdiff_t>(c.size() / 2);
    std::nth_element(c.begin(), mid, c.end());
    double v = *mid;
    if (c.size() % 2 == 0) v = 0.5 * (v + *std::max_element(c.begin(), mid));
    m(k) = v;
  }
  return m;
}

Quat positiveW(const Quat& q) {
  if (q.w() >= 0.0) return q;
  return Quat(-q.w(), -q.x(), -q.y(), -q.z());
}

}  // namespace gimballab::core::math
