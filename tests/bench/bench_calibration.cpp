// Speed of the Ferraris calibration and of the automatic sectioning on imucal's annotated
// session (9414 samples, raw units).
#include <benchmark/benchmark.h>

#include "calibration/annotated_csv.hpp"
#include "core/calibration/auto_sections.hpp"
#include "core/calibration/ferraris_calibration.hpp"
#include "test_paths.hpp"

namespace {

const gimballab::test::AnnotatedSession& session() {
  static const auto s = gimballab::test::readAnnotatedSession(
      gimballab::test::testData("imucal/annotated_session.csv"));
  return s;
}

void BM_FerrarisCompute(benchmark::State& state) {
  const auto& s = session();
  if (!s.ok) {
    state.SkipWithError(gimballab::test::missingTestData({"imucal/annotated_session.csv"}).c_str());
    return;
  }
  for (auto _ : state) {
    auto r = gimballab::core::calibration::computeFerraris(s.rec, s.sections);
    benchmark::DoNotOptimize(r);
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()) *
                          static_cast<int64_t>(s.rec.n()));
}
BENCHMARK(BM_FerrarisCompute);

void BM_AutoSections(benchmark::State& state) {
  const auto& s = session();
  if (!s.ok) {
    state.SkipWithError(gimballab::test::missingTestData({"imucal/annotated_session.csv"}).c_str());
    return;
  }
  for (auto _ : state) {
    auto r = gimballab::core::calibration::autoSections(s.rec);
    benchmark::DoNotOptimize(r);
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()) *
                          static_cast<int64_t>(s.rec.n()));
}
BENCHMARK(BM_AutoSections);

}  // namespace
