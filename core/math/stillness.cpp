#include "core/math/stillness.hpp"

#include <algorithm>
#include <limits>

namespace gimballab::core::math {

std::vector<WindowStillness> slidingStillness(std::span<const Vec3> acc,
                                              std::span<const double> gyr_norm, std::size_t before,
                                              std::size_t after) {
  const std::size_t n = std::min(acc.size(), gyr_norm.size());
  std::vector<WindowStillness> out(n);
  if (n == 0) return out;
  // Prefix sums of the gyro norms, of acc and of acc squared per axis, and of the samples that
  // are not finite (left out of the sums, so that they cannot spoil the later windows).
  std::vector<double> g(n + 1, 0.0);
  std::vector<Vec3> a(n + 1, Vec3::Zero()), a2(n + 1, Vec3::Zero());
  std::vector<std::size_t> bad(n + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3& v = acc[i];
    const Vec3 v2 = v.cwiseProduct(v);
    const bool ok = std::isfinite(gyr_norm[i]) && v2.allFinite();
    g[i + 1] = g[i] + (ok ? gyr_norm[i] : 0.0);
    a[i + 1] = a[i] + (ok ? v : Vec3(Vec3::Zero()));
    a2[i + 1] = a2[i] + (ok ? v2 : Vec3(Vec3::Zero()));
    bad[i + 1] = bad[i] + (ok ? 0 : 1);
  }
  constexpr double kInf = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t b = i >= before ? i - before : 0;
    const std::size_t e = i + std::min(after, n - 1 - i) + 1;
    WindowStillness& w = out[i];
    if (bad[e] != bad[b]) {
      w.gyr_norm_mean = kInf;
      w.acc_std = kInf;
      w.acc_mean = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
      continue;
    }
    const double len = static_cast<double>(e - b);
    w.gyr_norm_mean = (g[e] - g[b]) / len;
    const Vec3 m = (a[e] - a[b]) / len, m2 = (a2[e] - a2[b]) / len;
    double var = 0.0;
    for (int c = 0; c < 3; ++c) var += std::max(0.0, m2(c) - m(c) * m(c));
    w.acc_mean = m;
    w.acc_std = std::sqrt(var);
  }
  return out;
}

std::vector<double> gyroNorms(std::span<const Vec3> gyr, const Vec3& bias) {
  std::vector<double> out(gyr.size());
  for (std::size_t i = 0; i < gyr.size(); ++i) out[i] = (gyr[i] - bias).norm();
  return out;
}

}  // namespace gimballab::core::math
