#include "core/filters/filter_speed.hpp"

#include <algorithm>
#include <chrono>
#include <ctime>
#include <random>
#include <vector>

#include "core/filters/filter_registry.hpp"
#include "core/filters/gyro_integrator.hpp"
#include "core/filters/madgwick.hpp"
#include "core/filters/mahony.hpp"
#include "core/filters/vqf.hpp"

namespace gimballab::core::filters {

namespace {

struct SyntheticImu {
  std::vector<Vec3> gyr, acc;
  double dt = 1.0 / 200.0;
};

SyntheticImu makeData(std::size_t n) {
  SyntheticImu d;
  d.gyr.resize(n);
  d.acc.resize(n);
  std::mt19937 rng(42);
  std::normal_distribution<double> noise(0.0, 1.0);
  Quat q = Quat::Identity();
  const Vec3 bias(0.01, -0.02, 0.005);
  for (std::size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) * d.dt;
    const Vec3 w(0.8 * std::sin(0.7 * t), 0.6 * std::cos(0.45 * t), 0.5 * std::sin(0.3 * t + 1.0));
    q = (q * detail::gyroStep(w, d.dt)).normalized();
    d.gyr[i] = w + bias + 0.002 * Vec3(noise(rng), noise(rng), noise(rng));
    d.acc[i] = q.conjugate() * Vec3(0, 0, math::kGravity_m_s2) + 0.05 * Vec3(noise(rng), noise(rng), noise(rng));
  }
  return d;
}

/// CPU time of the calling thread, ns (not inflated when other processes share the cores).
double threadCpuNs() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e9 + static_cast<double>(ts.tv_nsec);
}

struct Timing {
  double cpu_ns = 1e300;   ///< best thread CPU time per update
  double wall_ns = 1e300;  ///< best wall-clock time per update
};

template <class F>
Timing nsPerUpdate(F proto, const SyntheticImu& d) {
  Timing best;
  volatile double sink = 0.0;
  const double n = static_cast<double>(d.gyr.size());
  for (int rep = 0; rep < 3; ++rep) {
    F f = proto;
    const auto t0 = std::chrono::steady_clock::now();
    const double c0 = threadCpuNs();
    for (std::size_t i = 0; i < d.gyr.size(); ++i) f.update(d.gyr[i], d.acc[i], d.dt);
    const double c1 = threadCpuNs();
    const auto t1 = std::chrono::steady_clock::now();
    sink = sink + f.q_ES().w();
    best.cpu_ns = std::min(best.cpu_ns, (c1 - c0) / n);
    best.wall_ns = std::min(best.wall_ns, std::chrono::duration<double, std::nano>(t1 - t0).count() / n);
  }
  return best;
}

}  // namespace

nlohmann::json measureFilterSpeed(const std::string& only_filter, std::size_t samples) {
  nlohmann::json out = nlohmann::json::object();
  if (!only_filter.empty()) {
    const FilterInfo* info = findFilter(only_filter);
    if (!info) return {{"error", "unknown filter '" + only_filter + "'"}};
    if (!info->streaming) return {{"error", "filter '" + only_filter + "' is batch-only and has no per-update speed"}};
  }
  const SyntheticImu d = makeData(std::max<std::size_t>(samples, 1000));
  const Quat q0 = math::orientationFromGravity(d.acc[0]);
  auto want = [&](const char* name) { return only_filter.empty() || only_filter == name; };
  auto put = [&](const char* name, const Timing& t) {
    out[name] = {{"ns_per_update", t.cpu_ns}, {"wall_ns_per_update", t.wall_ns}, {"samples", d.gyr.size()}};
  };
  if (want("gyro")) put("gyro", nsPerUpdate(GyroIntegrator({}, q0), d));
  if (want("madgwick")) put("madgwick", nsPerUpdate(Madgwick({}, q0), d));
  if (want("mahony")) put("mahony", nsPerUpdate(Mahony({}, q0), d));
  if (want("vqf")) put("vqf", nsPerUpdate(Vqf({}, d.dt, q0), d));
  if (want("vqf_basic")) {
    VqfParams p;
    p.motion_bias_est = false;
    p.rest_bias_est = false;
    put("vqf_basic", nsPerUpdate(Vqf(p, d.dt, q0), d));
  }
  return out;
}

}  // namespace gimballab::core::filters
