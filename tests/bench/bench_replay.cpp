// Replay workspace on a 1 h recording at 204.8 Hz (737 280 samples with acc, gyr and mag):
// reading its CSV, opening it in the workspace, moving the cursor (plots and 3D view), pan and
// zoom of every plot, one filter's recomputation over the hour, and the memory the workspace
// holds. Needs a display (the 3D view): run under xvfb-run.
//
//   xvfb-run -a -s "-screen 0 1600x1200x24" build/dev/tests/bench/bench_replay
#include <benchmark/benchmark.h>

#include <qcustomplot.h>
#include <QApplication>
#include <QElapsedTimer>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>

#include "core/evaluation/replay_model.hpp"
#include "core/io/recording_csv.hpp"
#include "core/io/recording_loader.hpp"
#include "core/math/rotation.hpp"
#include "ui/replay_workspace.hpp"
#include "widgets/gimbal_view_3d.hpp"
#include "widgets/time_series_plot.hpp"
#include "widgets/vtk_gl_widget.hpp"

namespace {

using namespace gimballab;
constexpr double kRate = 204.8;
constexpr std::size_t kHour = 737280;

/// A sensor turned slowly about changing axes for an hour: consistent acc (gravity in the
/// sensor frame) and gyr, a magnetometer, small noise.
std::shared_ptr<const core::Recording> hourRecording() {
  static std::shared_ptr<const core::Recording> rec = [] {
    auto r = std::make_shared<core::Recording>();
    r->rate_hz = kRate;
    r->format = "simulated";
    r->t_s.resize(kHour);
    r->acc_m_s2.resize(kHour);
    r->gyr_rad_s.resize(kHour);
    r->mag_uT.resize(kHour);
    core::math::Quat q = core::math::Quat::Identity();
    const double dt = 1.0 / kRate;
    for (std::size_t i = 0; i < kHour; ++i) {
      const double t = static_cast<double>(i) * dt;
      r->t_s[i] = t;
      const Eigen::Vector3d w(0.6 * std::sin(0.21 * t), 0.5 * std::sin(0.13 * t + 1.0),
                              0.8 * std::sin(0.07 * t + 2.0));
      r->gyr_rad_s[i] =
          w + Eigen::Vector3d(1e-3 * std::sin(37.0 * t), 1e-3 * std::cos(41.0 * t), 0.0);
      r->acc_m_s2[i] = q.conjugate() * Eigen::Vector3d(0, 0, 9.81) +
                       Eigen::Vector3d(0.02 * std::sin(29.0 * t), 0.0, 0.0);
      r->mag_uT[i] = q.conjugate() * Eigen::Vector3d(20.0, 0.0, -40.0);
      const Eigen::Vector3d h = 0.5 * w * dt;
      q = (q * core::math::Quat(1.0, h.x(), h.y(), h.z())).normalized();
    }
    return std::shared_ptr<const core::Recording>(r);
  }();
  return rec;
}

double rssMiB(const char* key) {
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind(key, 0) == 0) return std::stod(line.substr(std::string(key).size())) / 1024.0;
  return 0.0;
}

struct Shown {
  std::unique_ptr<ui::ReplayWorkspace> w;
};
Shown g_shown;              // destroyed by main() while the QApplication exists
double g_baseline_MiB = 0;  // resident set with the workspace shown, before the recording

/// The workspace, shown, with the hour and two filters (an offline one first when the
/// registry has one, then Madgwick) computed.
ui::ReplayWorkspace& workspace() {
  static Shown& s = []() -> Shown& {
    Shown& x = g_shown;
    x.w = std::make_unique<ui::ReplayWorkspace>();
    x.w->resize(1600, 1000);
    x.w->show();
    QCoreApplication::processEvents();
    g_baseline_MiB = rssMiB("VmRSS:");
    x.w->openRecording(hourRecording());
    QElapsedTimer t;
    t.start();
    while ((x.w->computing() || x.w->tracks().size() < x.w->filters().size()) &&
           t.elapsed() < 60000)
      QCoreApplication::processEvents(QEventLoop::AllEvents, 10);
    QCoreApplication::processEvents();
    return x;
  }();
  return *s.w;
}

void replotAll(ui::ReplayWorkspace& w) {
  for (auto* p : w.plots()) p->plot()->replot(QCustomPlot::rpImmediateRefresh);
}

/// Memory: resident set of the process with the hour open and its filters shown (run first,
/// before the other benchmarks allocate and free their own copies).
void BM_Memory(benchmark::State& state) {
  ui::ReplayWorkspace& w = workspace();
  for (auto _ : state) benchmark::DoNotOptimize(w.tracks().size());
  state.counters["rss_MiB"] = rssMiB("VmRSS:");
  // What the recording, the two filters and the plots add to an empty workspace (Qt, VTK and
  // the GL driver are the baseline).
  state.counters["baseline_MiB"] = g_baseline_MiB;
  state.counters["workspace_MiB"] = rssMiB("VmRSS:") - g_baseline_MiB;
  state.counters["peak_MiB"] = rssMiB("VmHWM:");
  // What the data itself takes: the recording's samples and the filters' tracks.
  const auto& r = *w.recording();
  const double rec_bytes = static_cast<double>(
      r.t_s.capacity() * sizeof(double) +
      (r.acc_m_s2.capacity() + r.gyr_rad_s.capacity() + r.mag_uT.capacity()) *
          sizeof(Eigen::Vector3d));
  double track_bytes = 0.0;
  for (const auto& t : w.tracks())
    track_bytes += static_cast<double>(
        t->q_ES.capacity() * sizeof(core::math::Quat) +
        (t->error_deg.capacity() + t->pose_error_deg.capacity()) * sizeof(double));
  state.counters["recording_MiB"] = rec_bytes / 1048576.0;
  state.counters["tracks_MiB"] = track_bytes / 1048576.0;
}
BENCHMARK(BM_Memory)->Iterations(1);

void BM_ReadHourCsv(benchmark::State& state) {
  const std::string path =
      (std::filesystem::temp_directory_path() / "gimballab_bench_replay_hour.csv").string();
  core::io::CsvWriteOptions opt;
  opt.all_channels = true;
  if (!std::filesystem::exists(path))
    (void)core::io::writeRecordingCsv(*hourRecording(), path, opt);
  for (auto _ : state) {
    auto r = core::io::loadRecording(path);
    benchmark::DoNotOptimize(r);
    if (!r) state.SkipWithError(r.error().message.c_str());
  }
  state.counters["MB"] = static_cast<double>(std::filesystem::file_size(path)) / 1e6;
}
BENCHMARK(BM_ReadHourCsv)->Unit(benchmark::kMillisecond)->Iterations(2);

/// openRecording: envelopes, plots, session lookup and the start of the filter runs (they end
/// in the background; BM_OpenUntilFiltersShown waits for them).
void BM_OpenHour(benchmark::State& state) {
  ui::ReplayWorkspace w;
  w.resize(1600, 1000);
  w.show();
  QCoreApplication::processEvents();
  for (auto _ : state) {
    w.openRecording(hourRecording());
    QCoreApplication::processEvents();
  }
}
BENCHMARK(BM_OpenHour)->Unit(benchmark::kMillisecond)->Iterations(3);

void BM_OpenUntilFiltersShown(benchmark::State& state) {
  ui::ReplayWorkspace w;
  w.resize(1600, 1000);
  w.show();
  QCoreApplication::processEvents();
  for (auto _ : state) {
    w.openRecording(hourRecording());
    while (w.computing() || w.tracks().size() < w.filters().size())
      QCoreApplication::processEvents(QEventLoop::AllEvents, 5);
    replotAll(w);
  }
  state.counters["filters"] = static_cast<double>(w.filters().size());
}
BENCHMARK(BM_OpenUntilFiltersShown)->Unit(benchmark::kMillisecond)->Iterations(2);

/// Moving the cursor: every plot's cursor layer, the 3D view's poses and its frame.
void BM_CursorRedraw(benchmark::State& state) {
  ui::ReplayWorkspace& w = workspace();
  double t = 100.0;
  for (auto _ : state) {
    t += 0.37;
    w.setCursor(t);
    w.view3d()->repaint();  // the GL frame now, not at the next event loop turn
  }
  state.counters["plots"] = static_cast<double>(w.plots().size());
}
BENCHMARK(BM_CursorRedraw)->Unit(benchmark::kMillisecond)->Iterations(60);

/// Pan at a zoom level (the visible span in s): every plot follows and is replotted.
void BM_PanReplot(benchmark::State& state) {
  ui::ReplayWorkspace& w = workspace();
  const double span = static_cast<double>(state.range(0));
  double t0 = 10.0;
  w.accPlot()->setTimeRange(t0, t0 + span);
  replotAll(w);
  for (auto _ : state) {
    t0 += 0.13 * span;
    if (t0 + span > 3590.0) t0 = 10.0;
    w.accPlot()->setTimeRange(t0, t0 + span);
    replotAll(w);
  }
  std::size_t points = 0;
  for (auto* p : w.plots()) points += p->pointsLoaded();
  state.counters["points_loaded"] = static_cast<double>(points);
}
BENCHMARK(BM_PanReplot)
    ->Arg(3580)
    ->Arg(600)
    ->Arg(60)
    ->Arg(5)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(40);

/// Zoom in and out about the middle: each step changes the envelope's resolution.
void BM_ZoomReplot(benchmark::State& state) {
  ui::ReplayWorkspace& w = workspace();
  double span = 3600.0;
  bool in = true;
  for (auto _ : state) {
    span = in ? span / 2.0 : span * 2.0;
    if (span < 2.0) in = false;
    if (span > 3000.0) in = true;
    w.accPlot()->setTimeRange(1800.0 - span / 2, 1800.0 + span / 2);
    replotAll(w);
  }
}
BENCHMARK(BM_ZoomReplot)->Unit(benchmark::kMillisecond)->Iterations(40);

/// One filter over the hour with its errors, as the background job runs it.
void BM_RecomputeFilterHour(benchmark::State& state, const char* name) {
  const auto rec = hourRecording();
  for (auto _ : state) {
    auto t = core::replay::runTrack({name, {}}, *rec, nullptr, core::filters::InitMode::Median100);
    benchmark::DoNotOptimize(t);
  }
}
BENCHMARK_CAPTURE(BM_RecomputeFilterHour, madgwick, "madgwick")
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);
BENCHMARK_CAPTURE(BM_RecomputeFilterHour, mahony, "mahony")
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);
BENCHMARK_CAPTURE(BM_RecomputeFilterHour, vqf, "vqf")->Unit(benchmark::kMillisecond)->Iterations(3);

/// Playing at 10x: the time of one frame (advance, cursor, 3D) while the view pages along.
void BM_PlayFrame10x(benchmark::State& state) {
  ui::ReplayWorkspace& w = workspace();
  w.accPlot()->setTimeRange(100.0, 160.0);
  w.setCursor(100.0);
  w.clock().setSpeed(10.0);
  w.clock().play();
  for (auto _ : state) {
    w.clock().advance(1.0 / 60.0);
    w.setCursor(w.clock().cursor());
    if (w.cursor() > w.accPlot()->timeRangeUpper()) {
      w.accPlot()->setTimeRange(w.cursor() - 6.0, w.cursor() + 54.0);
      replotAll(w);
    }
    w.view3d()->repaint();
  }
  w.clock().pause();
}
BENCHMARK(BM_PlayFrame10x)->Unit(benchmark::kMillisecond)->Iterations(300);

}  // namespace

int main(int argc, char** argv) {
  widgets::VtkGlWidget::setDefaultSurfaceFormat();
  QApplication app(argc, argv);
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  g_shown.w.reset();
  return 0;
}
