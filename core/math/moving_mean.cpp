#include "core/math/moving_mean.hpp"

#include <algorithm>

namespace gimballab::core::math {

std::vector<double> movingMean(std::span<const double> x, std::size_t before, std::size_t after) {
  const std::size_t n = x.size();
  if ((before == 0 && after == 0) || n == 0) return {x.begin(), x.end()};
  std::vector<double> prefix(n + 1, 0.0), out(n);
  for (std::size_t i = 0; i < n; ++i) prefix[i + 1] = prefix[i] + x[i];
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t b = i >= before ? i - before : 0;
    const std::size_t e = i + std::min(after, n - 1 - i) + 1;
    out[i] = (prefix[e] - prefix[b]) / static_cast<double>(e - b);
  }
  return out;
}

}  // namespace gimballab::core::math
