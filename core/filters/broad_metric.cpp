#include "core/filters/broad_metric.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace gimballab::core::filters {

using math::Quat;

Quat broadErrorQuat(const Quat& q_est_ES, const Quat& q_ref_ES) {
  // Normalising a NaN quaternion keeps it NaN, which is what marks the sample as missing.
  const Quat a = Quat(q_est_ES.coeffs() / q_est_ES.coeffs().norm());
  const Quat b = Quat(q_ref_ES.coeffs() / q_ref_ES.coeffs().norm());
  const Quat e = a * b.conjugate();
  return Quat(e.coeffs() / e.coeffs().norm());
}

double broadInclinationError(const Quat& q_est_ES, const Quat& q_ref_ES) {
  const Quat e = broadErrorQuat(q_est_ES, q_ref_ES);
  const double wz = std::sqrt(e.w() * e.w() + e.z() * e.z());
  if (std::isnan(wz)) return std::numeric_limits<double>::quiet_NaN();
  return 2.0 * std::acos(std::clamp(wz, 0.0, 1.0));
}

Result<BroadErrors> broadErrors(std::span<const Quat> q_est, std::span<const Quat> q_ref,
                                std::span<const std::uint8_t> movement) {
  if (q_est.size() != q_ref.size() || q_est.size() != movement.size())
    return fail("BROAD metric: estimate has " + std::to_string(q_est.size()) + " samples, reference " +
                std::to_string(q_ref.size()) + ", movement mask " + std::to_string(movement.size()));
  BroadErrors r;
  double s_incl = 0.0, s_head = 0.0, s_tot = 0.0;
  for (std::size_t i = 0; i < q_est.size(); ++i) {
    if (!movement[i]) continue;
    ++r.n_movement;
    const Quat e = broadErrorQuat(q_est[i], q_ref[i]);
    const double w = e.w(), z = e.z();
    const double incl = 2.0 * std::acos(std::clamp(std::sqrt(w * w + z * z), 0.0, 1.0));
    const double head = 2.0 * std::atan(std::abs(z / w));
    const double tot = 2.0 * std::acos(std::clamp(std::abs(w), 0.0, 1.0));
    if (std::isnan(w) || std::isnan(z)) continue;  // reference missing (occluded markers)
    ++r.n_scored;
    s_incl += incl * incl;
    s_head += std::isnan(head) ? 0.0 : head * head;
    s_tot += tot * tot;
  }
  if (r.n_scored == 0)
    return fail("BROAD metric: no movement sample with a valid reference (" + std::to_string(r.n_movement) +
                " movement samples)");
  const double n = static_cast<double>(r.n_scored);
  r.inclination_rmse_deg = std::sqrt(s_incl / n) * math::kDegPerRad;
  r.heading_rmse_deg = std::sqrt(s_head / n) * math::kDegPerRad;
  r.total_rmse_deg = std::sqrt(s_tot / n) * math::kDegPerRad;
  return r;
}

Result<BroadErrors> broadErrors(std::span<const Quat> q_est, const Recording& rec) {
  const std::string where = rec.source_path.empty() ? std::string("recording") : rec.source_path;
  if (rec.ref_q_ES.size() != rec.n()) return fail(where + ": no reference orientation (ref_q_ES) for the BROAD metric");
  if (rec.movement.size() != rec.n()) return fail(where + ": no movement mask for the BROAD metric");
  auto r = broadErrors(q_est, rec.ref_q_ES, rec.movement);
  if (!r) return fail(where + ": " + r.error().message);
  return r;
}

}  // namespace gimballab::core::filters
