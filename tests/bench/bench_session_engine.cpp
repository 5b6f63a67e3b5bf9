// Session engine and simulated stream throughput: how much faster than real time a recorded
// session can be replayed through the engine (a live source at 204.8 Hz needs 204.8 samples/s).
#include <benchmark/benchmark.h>

#include "core/protocols/session_engine.hpp"
#include "core/protocols/simulated_stream.hpp"
#include "test_paths.hpp"

using namespace gimballab::core;
using namespace gimballab::core::protocols;

namespace {
const Protocol& protocol() {
  static const Protocol p = *loadProtocolFile(gimballab::test::resources("protocols/ferraris-gimbal.json"));
  return p;
}
const ProtocolSimulation& simulation() {
  static const ProtocolSimulation sim = [] {
    gimbal::SimulationParams sp;
    sp.imu = gimbal::ImuErrors::typical(1);
    return simulateProtocol(protocol(), sp);
  }();
  return sim;
}
}  // namespace

// Whole Ferraris session (about 80 s at 204.8 Hz) through a fresh engine.
static void BM_EngineFerrarisSession(benchmark::State& state) {
  const Recording& rec = simulation().recording;
  for (auto _ : state) {
    SessionEngine engine(protocol());
    auto ok = engine.push(rec);
    benchmark::DoNotOptimize(ok);
    if (!engine.finished()) state.SkipWithError("engine did not finish");
  }
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(rec.n()));
  state.counters["realtime_factor"] = benchmark::Counter(
      static_cast<double>(state.iterations()) * rec.duration_s(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_EngineFerrarisSession)->Unit(benchmark::kMillisecond);

// Producing the same session chunk by chunk (50 chunks per simulated second).
static void BM_StreamFerrarisSession(benchmark::State& state) {
  std::size_t n = 0;
  for (auto _ : state) {
    auto stream = SimulatedStream::autoOperator(protocol(), simulation().params);
    n = 0;
    while (!stream->finished()) n += stream->advance(0.02).n();
    benchmark::DoNotOptimize(n);
  }
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(n));
}
BENCHMARK(BM_StreamFerrarisSession)->Unit(benchmark::kMillisecond);
