#include "core/filters/filter_common.hpp"

namespace gimballab::core::filters {

const char* initModeName(InitMode m) { return m == InitMode::First ? "first" : "median100"; }

Quat initialOrientation(std::span<const Vec3> acc, InitMode mode) {
  if (mode == InitMode::First) {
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

}  // namespace gimballab::core::filters
