// Soak of a live guided session: a device at 1 kHz sending device lines over UDP into the wizard
// running the ferraris-gimbal protocol (bench_soak_driver.hpp). Opt-in and long: run it alone,
// under the build lock, with a display (the 3D view):
//
//   flock /tmp/gimballab-build.lock xvfb-run -a -s "-screen 0 1600x1200x24" build/dev/tests/bench/bench_soak
//
// BM_SoakRealTime/1 and /0: 1 kHz in real time for GIMBALLAB_SOAK_REALTIME_S (default 30) s with
//   and without the 3D view: CPU in cores, event-loop latency, samples lost.
// BM_SoakFast: the equivalent of GIMBALLAB_SOAK_MINUTES (default 120) minutes of 1 kHz data at
//   GIMBALLAB_SOAK_SPEED (default 20) times real time: samples lost (sent - stored, and those
//   the time stamps show missing), event-loop latency percentiles, resident set after a minute of
//   data and at the end, and its growth per stored sample.
#include <benchmark/benchmark.h>

#include <QApplication>
#include <cstdio>
#include <cstdlib>

#include "bench_soak_driver.hpp"
#include "widgets/vtk_gl_widget.hpp"

namespace {

using namespace gimballab;

double envNumber(const char* name, double fallback) {
  const char* v = std::getenv(name);
  if (!v || !*v) return fallback;
  char* end = nullptr;
  const double d = std::strtod(v, &end);
  return end && *end == '\0' && d > 0 ? d : fallback;
}

void report(benchmark::State& state, const soak::SoakResult& r) {
  if (!r.error.empty()) {
    state.SkipWithError(r.error.c_str());
    return;
  }
  state.counters["samples_sent"] = static_cast<double>(r.sent);
  state.counters["samples_lost"] = static_cast<double>(r.lost());
  state.counters["samples_missing_by_time"] = static_cast<double>(r.missing);
  state.counters["cpu_cores"] = r.cores();
  state.counters["latency_p50_ms"] = r.latencyPercentile(50);
  state.counters["latency_p95_ms"] = r.latencyPercentile(95);
  state.counters["latency_p99_ms"] = r.latencyPercentile(99);
  state.counters["latency_max_ms"] = r.latencyPercentile(100);
  state.counters["rss_warm_MB"] = r.rssWarmup_kB / 1024.0;
  state.counters["rss_end_MB"] = r.rssEnd_kB / 1024.0;
  state.counters["rss_bytes_per_sample"] = r.bytesPerSample();
  state.counters["wall_s"] = r.wall_s;
  if (r.finishedEarly) state.SetLabel("the protocol finished before the end of the data");
  std::fprintf(stderr,
               "soak: %zu sent, %zu lost, %lld missing by time, %.2f cores, latency p50 %.2f p99 %.2f max %.1f ms, "
               "RSS %.1f -> %.1f MB (%.1f bytes/sample), %.1f s\n",
               r.sent, r.lost(), static_cast<long long>(r.missing), r.cores(), r.latencyPercentile(50),
               r.latencyPercentile(99), r.latencyPercentile(100), r.rssWarmup_kB / 1024.0, r.rssEnd_kB / 1024.0,
               r.bytesPerSample(), r.wall_s);
}

void BM_SoakRealTime(benchmark::State& state) {
  for (auto _ : state) {
    soak::SoakOptions o;
    o.data_s = envNumber("GIMBALLAB_SOAK_REALTIME_S", 30.0);
    o.speed = 1.0;
    o.view3d = state.range(0) != 0;
    o.warmup_s = o.data_s / 3.0;
    report(state, soak::runSoak(o));
  }
}
BENCHMARK(BM_SoakRealTime)->Arg(1)->Arg(0)->ArgName("view3d")->Iterations(1)->Unit(benchmark::kSecond);

void BM_SoakFast(benchmark::State& state) {
  for (auto _ : state) {
    soak::SoakOptions o;
    o.data_s = envNumber("GIMBALLAB_SOAK_MINUTES", 120.0) * 60.0;
    o.speed = envNumber("GIMBALLAB_SOAK_SPEED", 20.0);
    o.warmup_s = std::min(60.0, o.data_s / 3.0);
    report(state, soak::runSoak(o));
  }
}
BENCHMARK(BM_SoakFast)->Iterations(1)->Unit(benchmark::kSecond);

}  // namespace

int main(int argc, char** argv) {
  widgets::VtkGlWidget::setDefaultSurfaceFormat();
  QApplication app(argc, argv);
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
