// Filter throughput (ns per update, single core). Reference numbers of the original C/C++
// implementations on this kind of machine (docs/ALGORITHMS.md, "Reference speed"): gyro
// integration 27 ns, Mahony 30, Madgwick 41, VQF 239. Data: a smoothly rotating sensor at 200 Hz
// with gravity, noise and a gyro bias, so every branch of the filters is exercised as in real
// recordings.
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "core/filters/gyro_integrator.hpp"
#include "core/filters/madgwick.hpp"
#include "core/filters/mahony.hpp"
#include "core/filters/offline_smoother.hpp"
#include "core/filters/vqf.hpp"

using namespace gimballab::core::filters;
namespace math = gimballab::core::math;

namespace {

struct Data {
  std::vector<Vec3> gyr, acc;
  double dt = 1.0 / 200.0;
};

const Data& data() {
  static const Data d = [] {
    Data x;
    const std::size_t n = 1 << 16;
    std::mt19937 rng(1);
    std::normal_distribution<double> nd;
    Quat q = Quat::Identity();
    for (std::size_t i = 0; i < n; ++i) {
      const double t = static_cast<double>(i) * x.dt;
      const Vec3 w(0.8 * std::sin(0.7 * t), 0.6 * std::cos(0.45 * t), 0.5 * std::sin(0.3 * t + 1.0));
      q = (q * detail::gyroStep(w, x.dt)).normalized();
      x.gyr.push_back(w + Vec3(0.01, -0.02, 0.005) + 0.002 * Vec3(nd(rng), nd(rng), nd(rng)));
      x.acc.push_back(q.conjugate() * Vec3(0, 0, 9.81) + 0.05 * Vec3(nd(rng), nd(rng), nd(rng)));
    }
    return x;
  }();
  return d;
}

template <class F>
void runStreaming(benchmark::State& state, F f) {
  const Data& d = data();
  const std::size_t n = d.gyr.size();
  std::size_t i = 0;
  for (auto _ : state) {
    f.update(d.gyr[i], d.acc[i], d.dt);
    benchmark::DoNotOptimize(f.q_ES());
    if (++i == n) i = 0;
  }
  state.SetItemsProcessed(state.iterations());
}

template <class Batch>
void runBatch(benchmark::State& state, Batch batch) {
  const Data& d = data();
  const BatchInput in{d.gyr, d.acc, d.dt};
  for (auto _ : state) {
    auto q = batch(in);
    benchmark::DoNotOptimize(q.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(d.gyr.size()));
}

}  // namespace

static void BM_GyroIntegrator(benchmark::State& s) { runStreaming(s, GyroIntegrator({}, Quat::Identity())); }
static void BM_Madgwick(benchmark::State& s) { runStreaming(s, Madgwick({}, Quat::Identity())); }
static void BM_Mahony(benchmark::State& s) { runStreaming(s, Mahony({}, Quat::Identity())); }
static void BM_Vqf(benchmark::State& s) { runStreaming(s, Vqf({}, 1.0 / 200.0, Quat::Identity())); }
static void BM_VqfBasic(benchmark::State& s) {
  VqfParams p;
  p.motion_bias_est = false;
  p.rest_bias_est = false;
  runStreaming(s, Vqf(p, 1.0 / 200.0, Quat::Identity()));
}
BENCHMARK(BM_GyroIntegrator);
BENCHMARK(BM_Madgwick);
BENCHMARK(BM_Mahony);
BENCHMARK(BM_Vqf);
BENCHMARK(BM_VqfBasic);

// Batch functions (including storing every output quaternion).
static void BM_MadgwickBatch(benchmark::State& s) {
  runBatch(s, [](const BatchInput& in) { return madgwickBatch({}, in, Quat::Identity()); });
}
static void BM_VqfBatch(benchmark::State& s) {
  runBatch(s, [](const BatchInput& in) { return vqfBatch({}, in, Quat::Identity()); });
}
static void BM_VqfOfflineBatch(benchmark::State& s) {
  runBatch(s, [](const BatchInput& in) { return vqfOfflineBatch({}, in, Quat::Identity()); });
}
BENCHMARK(BM_MadgwickBatch)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_VqfBatch)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_VqfOfflineBatch)->Unit(benchmark::kMillisecond);

// Offline smoother (forward Kalman filter and backward RTS pass): the 65536-sample data, and one
// hour at 204.8 Hz (737280 samples, the data repeated), whose run time is the figure that
// matters for evaluations of long recordings.
static void BM_SmootherBatch(benchmark::State& s) {
  runBatch(s, [](const BatchInput& in) { return smootherBatch({}, in, Quat::Identity()); });
}
static void BM_SmootherBatchHour(benchmark::State& s) {
  const Data& d = data();
  const std::size_t n = 737280;
  std::vector<Vec3> gyr(n), acc(n);
  for (std::size_t i = 0; i < n; ++i) {
    gyr[i] = d.gyr[i % d.gyr.size()];
    acc[i] = d.acc[i % d.acc.size()];
  }
  const BatchInput in{gyr, acc, 1.0 / 204.8};
  for (auto _ : s) {
    auto q = smootherBatch({}, in, Quat::Identity());
    benchmark::DoNotOptimize(q.data());
  }
  s.SetItemsProcessed(s.iterations() * static_cast<int64_t>(n));
}
BENCHMARK(BM_SmootherBatch)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SmootherBatchHour)->Unit(benchmark::kMillisecond);
