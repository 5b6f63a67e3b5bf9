#include "core/filters/filter_common.hpp"

namespace gimballab::core::filters {

const char* initModeName(InitMode m) {
  switch (m) {
    case InitMode::First:
      return "first";
    case InitMode::BroadFirst:
      return "broad-first";
    case InitMode::Median100:
      break;
  }
  return "median100";
}

std::optional<Quat> broadInitialOrientation(const Vec3& acc, const Vec3& mag) {
  if (!detail::usableAcc(acc) || !detail::usableAcc(mag)) return std::nullopt;
  // Earth axes in S: up along acc, x horizontal (the horizontal part of -mag turned by the
  // double cross product), y completing the right-handed frame.
  const Vec3 x = acc.cross(-mag).cross(acc);
  const Vec3 y = acc.cross(x);
  const double nx = x.norm(), ny = y.norm();
  if (!(nx > 0.0) || !(ny > 0.0) || !std::isfinite(nx * ny)) return std::nullopt;
  Eigen::Matrix3d r;
  r.col(0) = x / nx;
  r.col(1) = y / ny;
  r.col(2) = acc / acc.norm();
  // Quaternion of r from its diagonal (all four magnitudes), the signs of x, y, z from the
  // antisymmetric part relative to w >= 0.
  const double d0 = r(0, 0), d1 = r(1, 1), d2 = r(2, 2);
  auto root = [](double v) { return std::sqrt(std::max(v, 0.0)); };
  const Quat q0(root((1.0 + d0 + d1 + d2) / 4.0),
                std::copysign(root((1.0 + d0 - d1 - d2) / 4.0), r(2, 1) - r(1, 2)),
                std::copysign(root((1.0 - d0 + d1 - d2) / 4.0), r(0, 2) - r(2, 0)),
                std::copysign(root((1.0 - d0 - d1 + d2) / 4.0), r(1, 0) - r(0, 1)));
  const double h = 1.0 / std::sqrt(2.0);
  const Quat enu(h, 0.0, 0.0, h);
  return detail::normalisedOr(enu * q0, Quat::Identity());
}

Quat initialOrientation(std::span<const Vec3> acc, std::span<const Vec3> mag, InitMode mode) {
  if (mode == InitMode::BroadFirst) {
    const std::size_t n = std::min(acc.size(), mag.size());
    for (std::size_t i = 0; i < n; ++i)
      if (auto q = broadInitialOrientation(acc[i], mag[i])) return *q;
    return initialOrientation(acc, InitMode::First);
  }
  return initialOrientation(acc, mode);
}

Quat initialOrientation(std::span<const Vec3> acc, InitMode mode) {
  if (mode != InitMode::Median100) {
    for (const Vec3& a : acc)
      if (detail::usableAcc(a)) return math::orientationFromGravity(a);
    return Quat::Identity();
  }
  std::vector<Vec3> first;
  first.reserve(100);
  for (std::size_t i = 0; i < acc.size() && first.size() < 100; ++i)
    if (detail::usableAcc(acc[i])) first.push_back(acc[i]);
  if (first.empty()) return Quat::Identity();
  return math::orientationFromGravity(math::medianVector(first));
}

namespace detail {
namespace {
void require(std::vector<std::string>& problems, bool ok, double v, const char* name, const char* bound,
             const char* unit) {
  if (ok) return;
  std::string m = std::string(name) + " must be finite and " + bound;
  if (unit && *unit) m += std::string(" (") + unit + ")";
  problems.push_back(m + ", got " + std::to_string(v));
}
}  // namespace

void requirePositive(std::vector<std::string>& problems, double v, const char* name, const char* unit) {
  require(problems, std::isfinite(v) && v > 0.0, v, name, "> 0", unit);
}

void requireNonNegative(std::vector<std::string>& problems, double v, const char* name, const char* unit) {
  require(problems, std::isfinite(v) && v >= 0.0, v, name, ">= 0", unit);
}
}  // namespace detail

}  // namespace gimballab::core::filters
