#include "core/recording.hpp"

#include <algorithm>

namespace gimballab::core {

namespace {
template <class V>
bool badSize(const V& v, std::size_t n, bool optional) {
  return optional ? (!v.empty() && v.size() != n) : v.size() != n;
}
template <class V>
V sliceOf(const V& v, std::size_t b, std::size_t e) {
  if (v.empty()) return v;
  return V(v.begin() + static_cast<std::ptrdiff_t>(b), v.begin() + static_cast<std::ptrdiff_t>(e));
}
}  // namespace

std::string Recording::checkConsistent() const {
  const std::size_t count = n();
  if (badSize(acc_m_s2, count, false)) return "acc has " + std::to_string(acc_m_s2.size()) + " samples, time has " + std::to_string(count);
  if (badSize(gyr_rad_s, count, false)) return "gyr has " + std::to_string(gyr_rad_s.size()) + " samples, time has " + std::to_string(count);
  if (badSize(mag_uT, count, true)) return "mag track length differs from time";
  if (badSize(counter, count, true)) return "counter track length differs from time";
  if (badSize(true_q_ES, count, true)) return "ground-truth track length differs from time";
  if (badSize(ref_q_ES, count, true)) return "reference orientation track length differs from time";
  if (badSize(movement, count, true)) return "movement mask length differs from time";
  for (const auto& [name, values] : extra)
    if (values.size() != count) return "channel '" + name + "' length differs from time";
  return {};
}

Recording Recording::slice(std::size_t begin, std::size_t end) const {
  end = std::min(end, n());
  begin = std::min(begin, end);
  Recording r = *this;
  r.t_s = sliceOf(t_s, begin, end);
  r.acc_m_s2 = sliceOf(acc_m_s2, begin, end);
  r.gyr_rad_s = sliceOf(gyr_rad_s, begin, end);
  r.mag_uT = sliceOf(mag_uT, begin, end);
  r.counter = sliceOf(counter, begin, end);
  r.true_q_ES = sliceOf(true_q_ES, begin, end);
  r.ref_q_ES = sliceOf(ref_q_ES, begin, end);
  r.movement = sliceOf(movement, begin, end);
  for (auto& [name, values] : r.extra) values = sliceOf(extra.at(name), begin, end);
  return r;
}

}  // namespace gimballab::core
