// Session store throughput: appending samples as a live source does (small chunks, 1 kHz
// sample times, blocks of 0.2 s), for both durability settings, against the alternative
// layout of one table row per sample; and reading a session back.
#include "core/session/session_reader.hpp"
#include "core/session/session_writer.hpp"

#include <benchmark/benchmark.h>
#include <sqlite3.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <string>

namespace {

using namespace gimballab::core;
using namespace gimballab::core::session;

constexpr double kRate_hz = 1000.0;
constexpr std::size_t kChunk = 20;  // samples per append call

std::string scratchFile(const char* name) {
  const auto path = std::filesystem::temp_directory_path() /
                    ("gimballab_bench_" + std::to_string(::getpid()) + "_" + name);
  std::error_code ec;
  for (const char* suffix : {"", "-wal", "-shm", "-journal"})
    std::filesystem::remove(path.string() + suffix, ec);
  return path.string();
}

/// Channel c of sample i: a smooth, never whole-numbered value like real sensor data (SQLite
/// would store whole-numbered REALs in fewer bytes, which would flatter the row layout).
double valueAt(std::size_t i, int c) {
  return std::sin(0.001 * static_cast<double>(i) * (c + 1) + 0.3 * c) * 9.81 + 0.123456789;
}
Eigen::Quaterniond truthAt(std::size_t i) {
  const double half = 0.0005 * static_cast<double>(i);
  return {std::cos(half), std::sin(half) * 0.6, std::sin(half) * 0.8, 1e-3 * std::sin(half)};
}

Recording chunkAt(std::size_t first, bool with_truth) {
  Recording r;
  for (std::size_t i = first; i < first + kChunk; ++i) {
    r.t_s.push_back(static_cast<double>(i) / kRate_hz);
    r.acc_m_s2.emplace_back(valueAt(i, 0), valueAt(i, 1), valueAt(i, 2));
    r.gyr_rad_s.emplace_back(valueAt(i, 3), valueAt(i, 4), valueAt(i, 5));
    r.counter.push_back(static_cast<std::uint32_t>(i));
    if (with_truth) r.true_q_ES.push_back(truthAt(i));
  }
  return r;
}

// Arg 0: 0 = Durability::kNormal, 1 = kFull. Arg 1: samples per iteration.
void BM_SessionAppend(benchmark::State& state) {
  SessionWriterParams params;
  params.durability = state.range(0) == 1 ? Durability::kFull : Durability::kNormal;
  const auto n = static_cast<std::size_t>(state.range(1));
  const std::string path = scratchFile("append.gimbal");
  std::size_t total = 0;
  for (auto _ : state) {
    state.PauseTiming();
    std::filesystem::remove(path);
    std::vector<Recording> chunks;
    for (std::size_t first = 0; first < n; first += kChunk) chunks.push_back(chunkAt(first, true));
    SessionMeta meta;
    meta.rate_hz = kRate_hz;
    auto w = SessionWriter::create(path, meta, params);
    if (!w) {
      state.SkipWithError(w.error().message.c_str());
      return;
    }
    state.ResumeTiming();
    for (const Recording& c : chunks)
      if (!w->appendSamples(c)) state.SkipWithError("append failed");
    if (!w->close()) state.SkipWithError("close failed");
    total += n;
  }
  state.counters["samples_per_s"] =
      benchmark::Counter(static_cast<double>(total), benchmark::Counter::kIsRate);
  state.counters["file_bytes_per_sample"] =
      static_cast<double>(std::filesystem::file_size(path)) / static_cast<double>(n);
  std::filesystem::remove(path);
}
BENCHMARK(BM_SessionAppend)
    ->Args({0, 100000})
    ->Args({1, 100000})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The alternative layout: one row of 12 columns per sample, same commit policy (a
// transaction per 200 samples).
void BM_RowPerSampleAppend(benchmark::State& state) {
  const bool full = state.range(0) == 1;
  const auto n = static_cast<std::size_t>(state.range(1));
  const std::string path = scratchFile("rows.sqlite");
  std::size_t total = 0;
  for (auto _ : state) {
    std::filesystem::remove(path);
    sqlite3* db = nullptr;
    sqlite3_open(path.c_str(), &db);
    sqlite3_exec(db, "PRAGMA journal_mode=WAL", nullptr, nullptr, nullptr);
    sqlite3_exec(db, full ? "PRAGMA synchronous=FULL" : "PRAGMA synchronous=NORMAL", nullptr,
                 nullptr, nullptr);
    sqlite3_exec(db,
                 "CREATE TABLE sample (i INTEGER PRIMARY KEY, t REAL, ax REAL, ay REAL, az REAL, "
                 "gx REAL, gy REAL, gz REAL, counter INTEGER, qw REAL, qx REAL, qy REAL, qz REAL)",
                 nullptr, nullptr, nullptr);
    sqlite3_stmt* ins = nullptr;
    sqlite3_prepare_v2(db, "INSERT INTO sample VALUES (?,?,?,?,?,?,?,?,?,?,?,?,?)", -1, &ins,
                       nullptr);
    for (std::size_t i = 0; i < n; ++i) {
      if (i % 200 == 0) sqlite3_exec(db, "BEGIN", nullptr, nullptr, nullptr);
      sqlite3_bind_int64(ins, 1, static_cast<sqlite3_int64>(i));
      sqlite3_bind_double(ins, 2, static_cast<double>(i) / kRate_hz);
      for (int c = 0; c < 6; ++c) sqlite3_bind_double(ins, 3 + c, valueAt(i, c));
      sqlite3_bind_int64(ins, 9, static_cast<sqlite3_int64>(i));
      const Eigen::Quaterniond q = truthAt(i);
      sqlite3_bind_double(ins, 10, q.w());
      sqlite3_bind_double(ins, 11, q.x());
      sqlite3_bind_double(ins, 12, q.y());
      sqlite3_bind_double(ins, 13, q.z());
      if (sqlite3_step(ins) != SQLITE_DONE) state.SkipWithError("insert failed");
      sqlite3_reset(ins);
      if (i % 200 == 199 || i + 1 == n) sqlite3_exec(db, "COMMIT", nullptr, nullptr, nullptr);
    }
    sqlite3_finalize(ins);
    sqlite3_close(db);  // last connection: checkpoints the log into the main file
    total += n;
  }
  state.counters["samples_per_s"] =
      benchmark::Counter(static_cast<double>(total), benchmark::Counter::kIsRate);
  state.counters["file_bytes_per_sample"] =
      static_cast<double>(std::filesystem::file_size(path)) / static_cast<double>(n);
  std::error_code ec;
  for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(path + suffix, ec);
}
BENCHMARK(BM_RowPerSampleAppend)
    ->Args({0, 100000})
    ->Args({1, 100000})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_SessionRead(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  const std::string path = scratchFile("read.gimbal");
  {
    SessionWriterParams params;
    params.durability = Durability::kNormal;
    SessionMeta meta;
    meta.rate_hz = kRate_hz;
    auto w = SessionWriter::create(path, meta, params);
    if (!w) {
      state.SkipWithError(w.error().message.c_str());
      return;
    }
    for (std::size_t first = 0; first < n; first += kChunk)
      (void)w->appendSamples(chunkAt(first, true));
    (void)w->close();
  }
  std::size_t total = 0;
  for (auto _ : state) {
    auto rec = loadSessionRecording(path);
    if (!rec || rec->n() != n) state.SkipWithError("read failed");
    benchmark::DoNotOptimize(rec);
    total += n;
  }
  state.counters["samples_per_s"] =
      benchmark::Counter(static_cast<double>(total), benchmark::Counter::kIsRate);
  std::filesystem::remove(path);
}
BENCHMARK(BM_SessionRead)->Arg(1000000)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
