#pragma once
// Small known-answer IMU simulator for the filter tests: a sensor turning with a prescribed
// angular rate, true q_ES integrated with the exact exponential map, acc = gravity seen in S.
#include <functional>
#include <random>
#include <vector>

#include "core/filters/filter_common.hpp"
#include "core/math/rotation.hpp"

namespace gimballab::test {

using core::math::Quat;
using core::math::Vec3;

struct SimImu {
  std::vector<Vec3> gyr, acc;
  std::vector<Quat> q_true;
  double dt = 0.005;
};

/// rate(t) in rad/s (S frame); starts at q0; gyro bias and white noise added to the gyro,
/// white noise to the accelerometer (m/s^2).
inline SimImu simulate(std::size_t n, double dt, const Quat& q0, const std::function<Vec3(double)>& rate,
                       const Vec3& gyr_bias = Vec3::Zero(), double gyr_noise = 0.0, double acc_noise = 0.0,
                       unsigned seed = 7) {
  SimImu s;
  s.dt = dt;
  std::mt19937 rng(seed);
  std::normal_distribution<double> nd(0.0, 1.0);
  Quat q = q0;
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 w = rate(static_cast<double>(i) * dt);
    q = (q * core::filters::detail::gyroStep(w, dt)).normalized();
    s.q_true.push_back(q);
    s.gyr.push_back(w + gyr_bias + gyr_noise * Vec3(nd(rng), nd(rng), nd(rng)));
    s.acc.push_back(q.conjugate() * Vec3(0, 0, core::math::kGravity_m_s2) +
                    acc_noise * Vec3(nd(rng), nd(rng), nd(rng)));
  }
  return s;
}

/// Inclination difference (deg) between two q_ES: angle between their predicted up directions.
inline double inclinationDiffDeg(const Quat& a, const Quat& b) {
  const Vec3 ua = a.conjugate() * Vec3::UnitZ(), ub = b.conjugate() * Vec3::UnitZ();
  return std::atan2(ua.cross(ub).norm(), ua.dot(ub)) * core::math::kDegPerRad;
}

}  // namespace gimballab::test
