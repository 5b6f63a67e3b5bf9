// Parser throughput: NilsPod .bin decoding and recording-CSV reading from memory buffers.
// Goals: NilsPod >= 300 MB/s, CSV >= 100 MB/s on one core (MB = 1e6 bytes of input).
#include <benchmark/benchmark.h>

#include <cmath>

#include "core/io/io_bench.hpp"
#include "core/io/nilspod_reader.hpp"
#include "core/io/recording_csv.hpp"

using namespace gimballab::core;
using namespace gimballab::core::io;

static void BM_NilsPodBuffer(benchmark::State& state) {
  SyntheticNilsPodSpec spec;
  spec.n_samples = static_cast<std::size_t>(state.range(0));
  spec.enabled_bits = static_cast<std::uint8_t>(state.range(1));
  const auto buf = makeSyntheticNilsPod(spec);
  for (auto _ : state) {
    auto rec = readNilsPodBuffer(buf, "synthetic.bin");
    if (!rec) state.SkipWithError(rec.error().message.c_str());
    benchmark::DoNotOptimize(rec->acc_m_s2.data());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) *
                          static_cast<std::int64_t>(buf.size()));
}
// 16-byte samples (acc + gyro, the thesis setup) and 32-byte samples (all sensors of 0.18).
BENCHMARK(BM_NilsPodBuffer)
    ->Args({2'000'000, 0x03})
    ->Args({1'000'000, 0x9f})
    ->Unit(benchmark::kMillisecond);

static std::string syntheticCsv(std::size_t n) {
  Recording rec;
  rec.rate_hz = 204.8;
  for (std::size_t i = 0; i < n; ++i) {
    const double x = static_cast<double>(i);
    rec.t_s.push_back(x / rec.rate_hz);
    rec.acc_m_s2.emplace_back(std::sin(x * 1e-3), 9.81 * std::cos(x * 1e-4), 0.1 * std::sin(x));
    rec.gyr_rad_s.emplace_back(0.01 * std::cos(x * 1e-2), -0.5 * std::sin(x * 3e-3), 1e-8 * x);
    rec.counter.push_back(static_cast<std::uint32_t>(i));
  }
  return formatRecordingCsv(rec);
}

static void BM_RecordingCsvRead(benchmark::State& state) {
  const std::string text = syntheticCsv(static_cast<std::size_t>(state.range(0)));
  for (auto _ : state) {
    auto rec = readRecordingCsvBuffer(text, {}, "synthetic.csv");
    if (!rec) state.SkipWithError(rec.error().message.c_str());
    benchmark::DoNotOptimize(rec->acc_m_s2.data());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) *
                          static_cast<std::int64_t>(text.size()));
}
BENCHMARK(BM_RecordingCsvRead)->Arg(300'000)->Unit(benchmark::kMillisecond);

static void BM_RecordingCsvWrite(benchmark::State& state) {
  const std::string text = syntheticCsv(static_cast<std::size_t>(state.range(0)));
  auto rec = readRecordingCsvBuffer(text, {}, "synthetic.csv");
  std::size_t bytes = 0;
  for (auto _ : state) {
    const std::string out = formatRecordingCsv(*rec);
    bytes += out.size();
    benchmark::DoNotOptimize(out.data());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(bytes));
}
BENCHMARK(BM_RecordingCsvWrite)->Arg(300'000)->Unit(benchmark::kMillisecond);

// The figure `gimballab-cli bench` reports.
static void BM_MeasureParserSpeed(benchmark::State& state) {
  nlohmann::json j;
  for (auto _ : state) j = measureParserSpeed();
  state.counters["nilspod_MB_s"] = j["nilspod"]["mb_per_s"].get<double>();
  state.counters["csv_MB_s"] = j["csv"]["mb_per_s"].get<double>();
}
BENCHMARK(BM_MeasureParserSpeed)->Iterations(1)->Unit(benchmark::kSecond);
