// The replay workspace: the 3D ghost at the cursor is the filter's estimate of that sample,
// the error plot of a BROAD trial gives `broad`'s RMSE, every plot (mag included) follows the
// accelerometer's time axis, an exported range reads back through the CSV reader, the keys
// move the cursor, the session's steps and log are listed, and the plots and 3D view are saved.
#include <qcustomplot.h>
#include <QApplication>
#include <QDir>
#include <QFile>
#include <QJsonArray>
#include <QJsonDocument>
#include <QComboBox>
#include <QJsonObject>
#include <QListWidget>
#include <QProcess>
#include <QTabWidget>
#include <QTableWidget>
#include <QTemporaryDir>
#include <QtTest>

#include <cmath>

#include "core/evaluation/replay_model.hpp"
#include "core/evaluation/step_errors.hpp"
#include "core/filters/broad_metric.hpp"
#include "core/filters/filter_registry.hpp"
#include "core/io/recording_csv.hpp"
#include "core/io/recording_loader.hpp"
#include "core/session/session_reader.hpp"
#include "replay_session.hpp"
#include "test_paths.hpp"
#include "ui/main_window.hpp"
#include "ui/recording_page.hpp"
#include "ui/replay_filter_panel.hpp"
#include "ui/replay_tuning_panel.hpp"
#include "ui/replay_workspace.hpp"
#include "widgets/gimbal_view_3d.hpp"
#include "widgets/time_series_plot.hpp"

using namespace gimballab;
using ui::ReplayWorkspace;

namespace {
const std::string kTrial = "broad/02_undisturbed_slow_rotation_B.hdf5";
const std::string kNilsPod = "nilspod/18_0_sample/NilsPodX-6F13_20210109_162824.bin";

std::shared_ptr<const core::Recording> load(const std::string& rel) {
  auto r = core::io::loadRecording(test::testData(rel));
  if (!r) qFatal("%s", r.error().message.c_str());
  return std::make_shared<const core::Recording>(std::move(*r));
}

void screenshot(QWidget* w, const QString& name) {
  const QByteArray dir = qgetenv("GIMBALLAB_SCREENSHOT_DIR");
  if (dir.isEmpty()) return;
  QDir().mkpath(QString::fromLocal8Bit(dir));
  QCoreApplication::processEvents();
  w->grab().save(QDir(QString::fromLocal8Bit(dir)).filePath(name + QStringLiteral(".png")));
}

bool waitForTracks(ReplayWorkspace& w, std::size_t n) {
  QElapsedTimer t;
  t.start();
  while (t.elapsed() < 20000) {
    QCoreApplication::processEvents(QEventLoop::AllEvents, 20);
    if (!w.computing() && w.tracks().size() == n) return true;
    QTest::qWait(10);
  }
  return false;
}

/// The replay tests' session (replay_session.hpp) written to `name` in `dir`.
std::string writeSession(const QString& dir, bool truth = true,
                         const QString& name = QStringLiteral("replay.gimbal")) {
  const std::string path = QDir(dir).filePath(name).toStdString();
  if (auto r = test::writeReplaySession(path, truth); !r) qFatal("%s", r.error().message.c_str());
  return path;
}

/// The session at `path` opened as the replay opens it; its recording.
std::shared_ptr<const core::Recording> openSession(const std::string& path) {
  auto s = test::openReplaySession(path);
  if (!s) qFatal("%s", s.error().message.c_str());
  return s->recording;
}
}  // namespace

class TestReplayWorkspace : public QObject {
  Q_OBJECT
 private slots:
  void ghostIsTheFiltersEstimateAtTheCursor() {
    GIMBALLAB_QSKIP_WITHOUT_TEST_DATA({kTrial});
    ReplayWorkspace w;
    w.resize(1500, 950);
    w.show();
    QVERIFY(QTest::qWaitForWindowExposed(&w));
    const auto rec = load(kTrial);
    w.openRecording(rec);
    w.setFilters({{"madgwick", {}}, {"mahony", {}}});
    QVERIFY(waitForTracks(w, 2));
    QCOMPARE(w.reference(), core::replay::ReferenceKind::Broad);
    QCOMPARE(w.view3d()->apparatus(), widgets::Apparatus::Sensor);
    // Independent of the workspace: the registry's batch run, BROAD's initialisation.
    const auto madgwick =
        core::filters::runFilter("madgwick", {}, *rec, core::filters::InitMode::BroadFirst);
    const auto mahony =
        core::filters::runFilter("mahony", {}, *rec, core::filters::InitMode::BroadFirst);
    QVERIFY(madgwick && mahony);
    for (std::size_t i : {std::size_t{0}, rec->n() / 3, rec->n() - 1}) {
      w.setCursor(rec->t_s[i]);
      QCOMPARE(w.clock().sample(), i);
      const auto& ghosts = w.view3d()->ghosts();
      QCOMPARE(ghosts.size(), std::size_t{2});
      QVERIFY2(ghosts[0].q_ES.isApprox((*madgwick)[i].normalized(), 1e-12),
               qPrintable(QString::number(i)));
      QVERIFY(ghosts[1].q_ES.isApprox((*mahony)[i].normalized(), 1e-12));
      const QColor c = ui::ReplayFilterPanel::colour("mahony");
      QCOMPARE(ghosts[1].r, static_cast<double>(c.redF()));
      // The cursor is drawn on every plot.
      for (auto* p : w.plots()) QCOMPARE(p->cursor(), rec->t_s[i]);
    }
    screenshot(&w, QStringLiteral("replay_broad"));
  }

  void errorPlotOfABroadTrialGivesBroadsRmse() {
    GIMBALLAB_QSKIP_WITHOUT_TEST_DATA({kTrial});
    ReplayWorkspace w;
    w.resize(1400, 900);
    w.show();
    const auto rec = load(kTrial);
    w.openRecording(rec);
    w.setFilters({{"madgwick", {}}});
    QVERIFY(waitForTracks(w, 1));
    QVERIFY(!w.errorPlot()->isHidden());
    const auto& track = *w.tracks().front();
    // What the plot draws, sample for sample, when zoomed in to single samples.
    const std::size_t a = rec->n() / 2;
    w.accPlot()->setTimeRange(rec->t_s[a], rec->t_s[a + 200]);
    QCOMPARE(w.errorPlot()->timeRangeLower(), rec->t_s[a]);
    QCOMPARE(w.errorPlot()->bucketLoaded(), std::size_t{1});
    QCPGraph* g = w.errorPlot()->plot()->graph(0);
    int checked = 0;
    for (auto it = g->data()->findBegin(rec->t_s[a]); it != g->data()->findEnd(rec->t_s[a + 200]);
         ++it) {
      const auto i = core::replay::nearestSample(rec->t_s, it->key);
      const double e = track.error_deg[i];
      if (std::isnan(e)) {
        QVERIFY(std::isnan(it->value));
      } else {
        QCOMPARE(it->value, e);
        ++checked;
      }
    }
    QVERIFY(checked > 100);
    // The RMSE of the drawn series is the BROAD metric of the same run.
    double s = 0.0;
    std::size_t n = 0;
    for (double e : track.error_deg)
      if (std::isfinite(e)) {
        s += e * e;
        ++n;
      }
    const auto broad = core::filters::broadErrors(track.q_ES, *rec);
    QVERIFY(broad.has_value());
    QCOMPARE(n, broad->n_scored);
    QVERIFY(std::abs(std::sqrt(s / static_cast<double>(n)) - broad->inclination_rmse_deg) < 1e-9);
    QVERIFY(std::abs(track.rmse_deg - broad->inclination_rmse_deg) < 1e-9);
    QCOMPARE(w.metricsTable()->item(0, 1)->text(),
             QString::number(broad->inclination_rmse_deg, 'f', 3));
    // And it is what `gimballab-cli broad` says.
    const QString cli = qEnvironmentVariable("GIMBALLAB_CLI");
    if (!cli.isEmpty() && QFile::exists(cli)) {
      QProcess p;
      p.start(cli,
              {QStringLiteral("broad"), QString::fromStdString(test::testData(kTrial)),
               QStringLiteral("--filter"), QStringLiteral("madgwick"), QStringLiteral("--json")});
      QVERIFY(p.waitForFinished(60000));
      QCOMPARE(p.exitCode(), 0);
      const auto j = QJsonDocument::fromJson(p.readAllStandardOutput()).object();
      const double cliRmse = j.value(QStringLiteral("trials"))
                                 .toArray()
                                 .at(0)
                                 .toObject()
                                 .value(QStringLiteral("inclination_rmse_deg"))
                                 .toDouble();
      QVERIFY2(std::abs(cliRmse - track.rmse_deg) < 1e-9,
               qPrintable(QStringLiteral("%1 vs %2").arg(cliRmse).arg(track.rmse_deg)));
    }
  }

  void everyPlotFollowsTheAccelerometersTimeAxis() {
    GIMBALLAB_QSKIP_WITHOUT_TEST_DATA({kNilsPod});
    ReplayWorkspace w;
    w.resize(1400, 900);
    w.show();
    const auto rec = load(kNilsPod);
    w.openRecording(rec);
    QVERIFY(waitForTracks(w, w.filters().size()));
    QVERIFY(!w.magPlot()->isHidden());
    w.accPlot()->setTimeRange(1.5, 4.0);
    for (auto* p : w.plots()) {
      QCOMPARE(p->timeRangeLower(), 1.5);
      QCOMPARE(p->timeRangeUpper(), 4.0);
    }
    // Moving the magnetometer's axis moves the others.
    w.magPlot()->plot()->xAxis->setRange(2.0, 3.0);
    QCOMPARE(w.accPlot()->timeRangeLower(), 2.0);
    QCOMPARE(w.orientationPlot(0)->timeRangeUpper(), 3.0);
    screenshot(&w, QStringLiteral("replay_nilspod"));
    // The Recording page's chain acc - gyr - mag follows as well.
    ui::RecordingPage page;
    page.setRecording(rec);
    page.accPlot()->setTimeRange(0.5, 1.0);
    auto* mag = page.findChildren<widgets::TimeSeriesPlot*>().at(2);
    QCOMPARE(mag->timeRangeLower(), 0.5);
    QCOMPARE(mag->timeRangeUpper(), 1.0);
  }

  void exportedRangeReadsBackThroughTheCsvReader() {
    GIMBALLAB_QSKIP_WITHOUT_TEST_DATA({kTrial});
    QTemporaryDir dir;
    ReplayWorkspace w;
    w.resize(1400, 900);
    w.show();
    const auto rec = load(kTrial);
    w.openRecording(rec);
    w.setFilters({{"madgwick", {}}, {"vqf", {}}});
    QVERIFY(waitForTracks(w, 2));
    const std::size_t a = 1000, b = 2500;
    w.setSelection(rec->t_s[b], rec->t_s[a]);  // either order
    const QString path = dir.filePath(QStringLiteral("range.csv"));
    auto r = w.exportRangeCsv(path);
    QVERIFY2(r.has_value(), r ? "" : r.error().message.c_str());
    auto back = core::io::readRecordingCsv(path.toStdString());
    QVERIFY2(back.has_value(), back ? "" : back.error().message.c_str());
    QCOMPARE(back->n(), b - a + 1);
    QCOMPARE(back->t_s.front(), rec->t_s[a]);
    QVERIFY(back->acc_m_s2.back() == rec->acc_m_s2[b]);
    for (const char* col :
         {"madgwick_q_w", "madgwick_q_x", "madgwick_q_y", "madgwick_q_z", "vqf_q_w", "vqf_q_z"})
      QVERIFY2(back->extra.count(col), col);
    for (std::size_t i = 0; i < back->n(); ++i) {
      QCOMPARE(back->extra.at("madgwick_q_w")[i], w.tracks()[0]->q_ES[a + i].w());
      QCOMPARE(back->extra.at("vqf_q_z")[i], w.tracks()[1]->q_ES[a + i].z());
    }
    // The reference and its mask come along.
    QCOMPARE(back->movement.size(), back->n());
    // Plots and the 3D view.
    for (const QString& ext :
         {QStringLiteral("png"), QStringLiteral("svg"), QStringLiteral("pdf")}) {
      auto files = w.saveAllPlots(dir.filePath(ext), ext);
      QVERIFY(files.has_value());
      QCOMPARE(files->size(), static_cast<qsizetype>(w.plots().size()));
      for (const QString& f : *files) QVERIFY2(QFileInfo(f).size() > 1000, qPrintable(f));
    }
    QFile svg(dir.filePath(QStringLiteral("svg/acc.svg")));
    QVERIFY(svg.open(QIODevice::ReadOnly));
    QVERIFY(svg.readAll().contains("<svg"));
    QVERIFY(!w.savePlot(w.accPlot(), dir.filePath(QStringLiteral("acc.bmp"))).has_value());
    const QString png = dir.filePath(QStringLiteral("view.png"));
    QVERIFY(w.save3dView(png).has_value());
    QImage img(png);
    QVERIFY(img.width() > 100);
  }

  void sessionStepsLogAndKeys() {
    QTemporaryDir dir;
    const std::string path = writeSession(dir.path());
    const auto rec = openSession(path);
    ReplayWorkspace w;
    w.resize(1500, 950);
    w.show();
    QVERIFY(QTest::qWaitForWindowExposed(&w));
    w.openRecording(rec);
    QVERIFY(waitForTracks(w, w.filters().size()));
    const auto* s = w.session();
    QVERIFY(s != nullptr);
    QVERIFY(s->protocol.has_value());
    QCOMPARE(w.view3d()->apparatus(), widgets::Apparatus::Gimbal);
    // 13 steps, one redone: 14 attempts, the last skipped.
    QCOMPARE(s->rows.size(), s->protocol->steps.size() + 1);
    QVERIFY(s->rows[1].status == core::session::StepStatus::kRedo);
    QVERIFY(s->rows.back().status == core::session::StepStatus::kSkipped);
    QCOMPARE(w.stepTable()->rowCount(), static_cast<int>(s->rows.size()));
    bool redoListed = false, noteListed = false;
    for (int i = 0; i < w.logList()->count(); ++i) {
      redoListed |= w.logList()->item(i)->text().contains(QStringLiteral("turned past the detent"));
      noteListed |= w.logList()->item(i)->text().contains(QStringLiteral("frame swung"));
    }
    QVERIFY(redoListed && noteListed);
    // The truth of the simulator is the reference; steps are bands on the plots.
    QCOMPARE(w.reference(), core::replay::ReferenceKind::Truth);
    QVERIFY(w.accPlot()->bandCount() >= static_cast<int>(s->protocol->steps.size()) - 1);
    QVERIFY(w.tracks().front()->thesis_rmse_deg.has_value());

    // Keys.
    w.setFocus();
    const auto marks = s->marks();
    QVERIFY(marks.size() > 3);
    const auto isMark = [&](double t) {
      return std::find(marks.begin(), marks.end(), t) != marks.end();
    };
    w.setCursor(0.0);
    QTest::keyClick(&w, Qt::Key_PageDown);
    const double m1 = w.cursor();
    QVERIFY(isMark(m1) && m1 > 0.0);
    QCOMPARE(m1, *std::upper_bound(marks.begin(), marks.end(), 0.003));
    QTest::keyClick(&w, Qt::Key_PageDown);
    QVERIFY(isMark(w.cursor()) && w.cursor() > m1);
    QTest::keyClick(&w, Qt::Key_PageUp);
    QCOMPARE(w.cursor(), m1);
    const std::size_t i0 = w.clock().sample();
    QTest::keyClick(&w, Qt::Key_Right);
    QCOMPARE(w.clock().sample(), i0 + 1);
    QTest::keyClick(&w, Qt::Key_Left);
    QTest::keyClick(&w, Qt::Key_Left);
    QCOMPARE(w.clock().sample(), i0 - 1);
    QTest::keyClick(&w, Qt::Key_Right, Qt::ShiftModifier);
    QCOMPARE(w.clock().sample(), i0 - 1 + 205);  // one second at 204.8 Hz
    QTest::keyClick(&w, Qt::Key_End);
    QCOMPARE(w.cursor(), rec->t_s.back());
    QTest::keyClick(&w, Qt::Key_Home);
    QCOMPARE(w.cursor(), rec->t_s.front());
    QTest::keyClick(&w, Qt::Key_Plus);
    QCOMPARE(w.clock().speed(), 2.0);
    QTest::keyClick(&w, Qt::Key_Minus);
    QTest::keyClick(&w, Qt::Key_Minus);
    QCOMPARE(w.clock().speed(), 0.5);
    // Select 10 .. 12 s, loop it, play at 10x: the cursor stays inside.
    w.setCursor(10.0);
    QTest::keyClick(&w, Qt::Key_I);
    w.setCursor(12.0);
    QTest::keyClick(&w, Qt::Key_O);
    QCOMPARE(w.selection().first, 10.0);
    QTest::keyClick(&w, Qt::Key_L);
    QVERIFY(w.clock().loop().has_value());
    w.clock().setSpeed(10.0);
    QTest::keyClick(&w, Qt::Key_Space);
    QVERIFY(w.clock().playing());
    QTest::qWait(400);  // 4 s of data at 10x: wraps at least once
    QVERIFY(w.cursor() >= 10.0 - 1e-9 && w.cursor() <= 12.0 + 1e-9);
    QTest::keyClick(&w, Qt::Key_Space);
    QVERIFY(!w.clock().playing());
    QTest::keyClick(&w, Qt::Key_Escape);
    QVERIFY(!w.clock().loop().has_value());
    QVERIFY(std::isnan(w.selection().first));
    QTest::keyClick(&w, Qt::Key_Q);
    QVERIFY(w.euler());
    QCOMPARE(w.orientationPlot(0)->legendEntries().front(), QStringLiteral("roll"));

    // Clicking a step moves the cursor there; the gimbal shows that step's setting and the
    // ghost is the heading-aligned estimate.
    const int row = 4;
    const auto& r = s->rows[static_cast<std::size_t>(row)];
    QTest::mouseClick(w.stepTable()->viewport(), Qt::LeftButton, {},
                      w.stepTable()->visualItemRect(w.stepTable()->item(row, 0)).center());
    QCOMPARE(w.cursor(), r.t0_s);
    const auto& step = s->protocol->steps[r.step];
    if (step.kind == core::protocols::StepKind::Static)
      QCOMPARE(w.view3d()->dials().outer_deg, step.dials.outer_deg);
    const auto& t = *w.tracks().front();
    QVERIFY(w.view3d()->ghosts().front().q_ES.isApprox(
        (t.heading_align * t.q_ES[w.clock().sample()]).normalized(), 1e-12));
    w.setEuler(false);
    w.setCursor(r.t0_s + 0.5 * (r.t1_s - r.t0_s));
    screenshot(&w, QStringLiteral("replay_session"));
  }

  void dragOnAPlotSelectsARange() {
    QTemporaryDir dir;
    const std::string path = writeSession(dir.path());
    const auto rec = openSession(path);
    ReplayWorkspace w;
    w.resize(1500, 950);
    w.show();
    QVERIFY(QTest::qWaitForWindowExposed(&w));
    w.openRecording(rec);
    w.setFilters({{"madgwick", {}}});
    QVERIFY(waitForTracks(w, 1));
    w.accPlot()->setTimeRange(0.0, 40.0);
    QCoreApplication::processEvents();
    // Drag on the gyroscope plot from 10 s to 20 s (right to left: either way).
    QCustomPlot* cp = w.gyrPlot()->plot();
    const QRect ar = cp->axisRect()->rect();
    const double y = ar.center().y();
    const QPointF from(cp->xAxis->coordToPixel(20.0), y), to(cp->xAxis->coordToPixel(10.0), y);
    const auto send = [&](QEvent::Type type, QPointF at, Qt::MouseButton b, Qt::MouseButtons bs,
                          Qt::KeyboardModifiers mods = {}) {
      QMouseEvent e(type, at, cp->mapToGlobal(at), b, bs, mods);
      QCoreApplication::sendEvent(cp, &e);
    };
    send(QEvent::MouseButtonPress, from, Qt::LeftButton, Qt::LeftButton);
    for (int k = 1; k <= 10; ++k)
      send(QEvent::MouseMove, from + (to - from) * (k / 10.0), Qt::NoButton, Qt::LeftButton);
    send(QEvent::MouseButtonRelease, to, Qt::LeftButton, Qt::NoButton);
    const double px = 40.0 / ar.width();  // one pixel in s
    QVERIFY2(std::abs(w.selection().first - 10.0) < 2 * px, qPrintable(QString::number(w.selection().first)));
    QVERIFY(std::abs(w.selection().second - 20.0) < 2 * px);
    // The drag did not pan: the time axis is where it was.
    QCOMPARE(w.accPlot()->timeRangeLower(), 0.0);
    QCOMPARE(w.accPlot()->timeRangeUpper(), 40.0);
    // The press put the cursor where the drag began.
    QVERIFY(std::abs(w.cursor() - 20.0) < 2 * px);
    // Shown on every stacked plot.
    for (auto* p : w.plots()) {
      QCPItemRect* sel = nullptr;
      for (int i = 0; i < p->plot()->itemCount(); ++i)
        if (auto* r = qobject_cast<QCPItemRect*>(p->plot()->item(i));
            r && r->visible() && r->brush().color() == QColor(255, 190, 0, 60))
          sel = r;
      QVERIFY2(sel, qPrintable(p->plot()->yAxis->label()));
      QCOMPARE(sel->topLeft->coords().x(), w.selection().first);
      QCOMPARE(sel->bottomRight->coords().x(), w.selection().second);
    }
    // The loop takes it.
    QTest::keyClick(&w, Qt::Key_L);
    QVERIFY(w.clock().loop().has_value());
    QCOMPARE(w.clock().loop()->first, w.selection().first);
    QCOMPARE(w.clock().loop()->second, w.selection().second);
    // The errors in the selection: the RMSE over its samples.
    const auto [a, b] = w.selectionSamples();
    QVERIFY(rec->t_s[a] >= w.selection().first && rec->t_s[a - 1] < w.selection().first);
    QVERIFY(rec->t_s[b - 1] <= w.selection().second && rec->t_s[b] > w.selection().second);
    const auto& e = w.tracks().front()->error_deg;
    double s = 0.0;
    std::size_t m = 0;
    for (std::size_t i = a; i < b; ++i)
      if (std::isfinite(e[i])) {
        s += e[i] * e[i];
        ++m;
      }
    QVERIFY(m > 1000);
    QVERIFY(!w.metricsTable()->isColumnHidden(5));
    QCOMPARE(w.metricsTable()->item(0, 5)->text(),
             QString::number(std::sqrt(s / static_cast<double>(m)), 'f', 3));
    // Tuning on the selection runs on those samples.
    auto* panel = w.tuningPanel();
    panel->setOnSelection(true);
    QCOMPARE(panel->tunedRange(), std::make_pair(a, b));
    panel->setOnSelection(false);
    QCOMPARE(panel->tunedRange(), std::make_pair(std::size_t{0}, rec->n()));
    // A plain click moves the cursor and keeps the selection.
    const QPointF at(cp->xAxis->coordToPixel(30.0), y);
    send(QEvent::MouseButtonPress, at, Qt::LeftButton, Qt::LeftButton);
    send(QEvent::MouseButtonRelease, at, Qt::LeftButton, Qt::NoButton);
    QVERIFY(std::abs(w.cursor() - 30.0) < 2 * px);
    QVERIFY(std::abs(w.selection().first - 10.0) < 2 * px);
    // Shift+drag pans instead of selecting.
    const auto before = w.selection();
    send(QEvent::MouseButtonPress, at, Qt::LeftButton, Qt::LeftButton, Qt::ShiftModifier);
    for (int k = 1; k <= 5; ++k)
      send(QEvent::MouseMove, at - QPointF(20.0 * k, 0), Qt::NoButton, Qt::LeftButton,
           Qt::ShiftModifier);
    send(QEvent::MouseButtonRelease, at - QPointF(100, 0), Qt::LeftButton, Qt::NoButton,
         Qt::ShiftModifier);
    QVERIFY(w.accPlot()->timeRangeLower() > 1.0);
    QCOMPARE(w.selection(), before);
    w.accPlot()->setTimeRange(0.0, 40.0);
    w.setCursor(15.0);
    screenshot(&w, QStringLiteral("replay_selection"));
  }

  void expectedPoseErrorOfASessionWithAndWithoutTruth() {
    QTemporaryDir dir;
    const std::string withTruth = writeSession(dir.path(), true, QStringLiteral("truth.gimbal"));
    const std::string noTruth = writeSession(dir.path(), false, QStringLiteral("plain.gimbal"));
    const auto recT = openSession(withTruth), recP = openSession(noTruth);
    QCOMPARE(recT->true_q_ES.size(), recT->n());
    QVERIFY(recP->true_q_ES.empty());
    ReplayWorkspace plain;
    plain.resize(1500, 950);
    plain.show();
    plain.openRecording(recP);
    plain.setFilters({{"smoother", {}}, {"madgwick", {}}});
    QVERIFY(waitForTracks(plain, 2));
    QCOMPARE(plain.reference(), core::replay::ReferenceKind::ExpectedPose);
    QVERIFY(!plain.errorPlot()->isHidden());
    const core::replay::SessionTimeline timeline = *plain.session();  // a new gimbal model replaces it
    const auto* s = &timeline;
    // Independently: the first static step's mean sets the heading, then every sample of every
    // static step is compared with its dials through the ideal gimbal chain.
    const auto keep = plain.tracks()[1];  // kept: a new gimbal model replaces the tracks
    const auto& t = *keep;
    std::vector<const core::replay::StepRow*> stat;
    for (const auto& r : s->rows)
      if (r.hasSpan() && r.status == core::session::StepStatus::kDone &&
          s->protocol->steps[r.step].kind == core::protocols::StepKind::Static)
        stat.push_back(&r);
    QVERIFY(stat.size() >= 5);
    QCOMPARE(t.q_ES.size(), recP->n());
    QVERIFY2(*stat[0]->end > *stat[0]->start && *stat[0]->end <= recP->n(),
             qPrintable(QStringLiteral("%1 %2").arg(*stat[0]->start).arg(*stat[0]->end)));
    const auto q0 = core::math::quaternionMean(
        std::span<const core::math::Quat>(t.q_ES.data() + *stat[0]->start, *stat[0]->end - *stat[0]->start));
    const auto align = core::evaluation::headingAlignment(
        core::gimbal::GimbalModel::idealQ_ES(s->protocol->steps[stat[0]->step].dials), q0);
    std::size_t scored = 0;
    for (const auto* r : stat) {
      const auto expected = core::gimbal::GimbalModel::idealQ_ES(s->protocol->steps[r->step].dials);
      for (std::size_t i = *r->start; i < *r->end; i += 37) {
        const double e = core::math::geodesicAngle(expected, align * t.q_ES[i]) * core::math::kDegPerRad;
        QVERIFY2(std::abs(t.error_deg[i] - e) < 1e-9, qPrintable(QString::number(i)));
      }
      scored += *r->end - *r->start;
    }
    QCOMPARE(t.n_scored, scored);
    // Outside the static steps nothing is scored.
    QVERIFY(std::isnan(t.error_deg[(*stat[0]->end + *stat[1]->start) / 2]));
    // On the ideal simulated gimbal the estimate is within a degree of every expected pose.
    QVERIFY2(t.rmse_deg < 1.0, qPrintable(QString::number(t.rmse_deg)));
    QVERIFY(plain.tracks()[0]->rmse_deg < 1.0);

    // The simulated session with truth: the truth is the reference, the expected pose is drawn
    // beside it (dashed) and is the same error as without truth.
    ReplayWorkspace sim;
    sim.resize(1500, 950);
    sim.show();
    sim.openRecording(recT);
    sim.setFilters({{"smoother", {}}, {"madgwick", {}}});
    QVERIFY(waitForTracks(sim, 2));
    QCOMPARE(sim.reference(), core::replay::ReferenceKind::Truth);
    for (std::size_t k = 0; k < 2; ++k) {
      const auto& a = *sim.tracks()[k];
      const auto& b = *plain.tracks()[k];
      QCOMPARE(a.pose_error_deg.size(), recT->n());
      QCOMPARE(a.pose_n_scored, b.n_scored);
      QVERIFY(std::abs(a.pose_rmse_deg - b.rmse_deg) < 1e-9);
      QVERIFY(std::abs(a.rmse_deg - a.pose_rmse_deg) > 1e-6);  // a different reference
    }
    QStringList legend = sim.errorPlot()->legendEntries();
    QVERIFY2(legend.contains(QStringLiteral("madgwick · pose")), qPrintable(legend.join(',')));
    QVERIFY(legend.contains(QStringLiteral("madgwick")));
    QVERIFY(!sim.metricsTable()->isColumnHidden(3));
    QCOMPARE(sim.metricsTable()->item(1, 3)->text(),
             QString::number(sim.tracks()[1]->pose_rmse_deg, 'f', 3));
    sim.accPlot()->setTimeRange(recT->t_s[*stat[1]->start] - 5.0, recT->t_s[*stat[3]->end] + 5.0);
    sim.setCursor(recT->t_s[(*stat[2]->start + *stat[2]->end) / 2]);
    screenshot(&sim, QStringLiteral("replay_expected_pose"));

    // A calibrated gimbal model moves the expected poses.
    core::gimbal::GimbalErrors g;
    g.outer_zero_deg = 0.5;
    g.mount_roll_deg = 0.3;
    QVERIFY(plain.setGimbalModel(g, QStringLiteral("test gimbal")).has_value());
    QVERIFY(waitForTracks(plain, 2));
    const auto keepG = plain.tracks()[1];
    const auto& tg = *keepG;
    const core::gimbal::GimbalModel model(g);
    const auto q0g = core::math::quaternionMean(
        std::span<const core::math::Quat>(tg.q_ES.data() + *stat[0]->start, *stat[0]->end - *stat[0]->start));
    const auto aligng =
        core::evaluation::headingAlignment(model.q_ES(s->protocol->steps[stat[0]->step].dials), q0g);
    const auto* r3 = stat[3];
    const std::size_t i3 = (*r3->start + *r3->end) / 2;
    const double e3 = core::math::geodesicAngle(model.q_ES(s->protocol->steps[r3->step].dials),
                                                aligng * tg.q_ES[i3]) *
                      core::math::kDegPerRad;
    QVERIFY(std::abs(tg.error_deg[i3] - e3) < 1e-9);
    QVERIFY(std::abs(tg.error_deg[i3] - t.error_deg[i3]) > 0.05);
    core::gimbal::GimbalErrors bad;
    bad.outer_zero_deg = std::nan("");
    QVERIFY(!plain.setGimbalModel(bad).has_value());
  }

  void stepLogShowsNoteKindsAndFiltersByKind() {
    QTemporaryDir dir;
    const std::string path = writeSession(dir.path());
    const auto rec = openSession(path);
    ReplayWorkspace w;
    w.resize(1500, 950);
    w.show();
    w.openRecording(rec);
    using core::replay::LogKind;
    const auto kindOf = [&](const QString& text) -> std::optional<LogKind> {
      for (const auto& e : w.session()->log)
        if (QString::fromStdString(e.text).contains(text)) return e.kind;
      return std::nullopt;
    };
    QCOMPARE(kindOf(QStringLiteral("frame swung")), std::optional(LogKind::Hold));
    QCOMPARE(kindOf(QStringLiteral("bubble level")), std::optional(LogKind::Note));
    QCOMPARE(kindOf(QStringLiteral("tapped the frame")), std::optional(LogKind::Marker));
    QCOMPARE(kindOf(QStringLiteral("samples missing")), std::optional(LogKind::Gap));
    QCOMPARE(kindOf(QStringLiteral("turned past the detent")), std::optional(LogKind::Redo));
    QCOMPARE(kindOf(QStringLiteral("clamp loose")), std::optional(LogKind::Skip));
    const auto visible = [&] {
      QStringList out;
      for (int i = 0; i < w.logList()->count(); ++i)
        if (!w.logList()->item(i)->isHidden()) out << w.logList()->item(i)->text();
      return out;
    };
    const int all = w.logList()->count();
    QCOMPARE(visible().size(), all);
    QVERIFY(visible().filter(QStringLiteral("[hold]")).size() == 1);
    // The filter lists the kinds there are, with their counts.
    QVERIFY(w.logFilter()->findText(QStringLiteral("hold (1)")) > 0);
    QVERIFY(w.logFilter()->findText(QStringLiteral("skip (1)")) > 0);
    QCOMPARE(w.logFilter()->findText(QStringLiteral("warning (0)")), -1);
    w.setLogFilter(LogKind::Hold);
    QCOMPARE(visible().size(), 1);
    QVERIFY(visible().front().contains(QStringLiteral("frame swung")));
    w.setLogFilter(LogKind::Skip);
    QCOMPARE(visible().size(), 1);
    QVERIFY(visible().front().contains(QStringLiteral("clamp loose")));
    w.logFilter()->setCurrentIndex(w.logFilter()->findText(QStringLiteral("marker (1)")));
    QCOMPARE(visible().size(), 1);
    w.setLogFilter(std::nullopt);
    QCOMPARE(visible().size(), all);
    w.setLogFilter(LogKind::Gap);
    w.findChild<QTabWidget*>()->setCurrentIndex(1);
    screenshot(&w, QStringLiteral("replay_step_log_kinds"));
  }

  void parameterChangesRecomputeAndCancelStaleRuns() {
    GIMBALLAB_QSKIP_WITHOUT_TEST_DATA({kTrial});
    ReplayWorkspace w;
    const auto rec = load(kTrial);
    w.openRecording(rec);
    w.setFilters({{"madgwick", {}}});
    QVERIFY(waitForTracks(w, 1));
    const double first = w.tracks().front()->rmse_deg;
    // Three quick changes: only the last is shown.
    for (double beta : {0.01, 0.3, 0.05}) {
      w.setFilters({{"madgwick", {{"beta", beta}}}});
    }
    QVERIFY(waitForTracks(w, 1));
    QCOMPARE(w.tracks().front()->choice.params.at("beta"), 0.05);
    QVERIFY(w.tracks().front()->rmse_deg != first);
    const auto direct = core::filters::runFilter("madgwick", {{"beta", 0.05}}, *rec,
                                                 core::filters::InitMode::BroadFirst);
    QVERIFY(w.tracks().front()->q_ES.back().isApprox(direct->back(), 1e-15));
  }

  void tuningCurvePassesThroughBroadAtEveryGridValue() {
    const std::vector<std::string> trials{
        "broad/02_undisturbed_slow_rotation_B.hdf5", "broad/16_undisturbed_fast_translation_B.hdf5",
        "broad/25_disturbed_tapping_B.hdf5", "broad/27_disturbed_phone_vibration_B.hdf5",
        "broad/32_disturbed_attached_magnet_1cm.hdf5"};
    GIMBALLAB_QSKIP_WITHOUT_TEST_DATA(trials[0], trials[1], trials[2], trials[3], trials[4]);
    ReplayWorkspace w;
    w.resize(1500, 950);
    w.show();
    std::vector<std::shared_ptr<const core::Recording>> recs;
    for (const auto& t : trials) recs.push_back(load(t));
    w.openRecording(recs[0]);
    ui::ReplayTuningPanel* panel = w.tuningPanel();
    for (std::size_t k = 1; k < recs.size(); ++k) panel->addRecording(recs[k]);
    core::evaluation::TuneRequest req;
    req.filter = "madgwick";
    req.metric = "broad";
    req.axes = {{"beta", 0.005, 0.5, 5, true}};
    panel->setRequest(req);
    QSignalSpy done(panel, &ui::ReplayTuningPanel::finished);
    panel->run();
    QVERIFY(done.wait(60000));
    QCOMPARE(done.first().at(0).toBool(), true);
    const auto& res = *panel->result();
    QCOMPARE(res.grid.size(), std::size_t{5});
    // Each grid value: the mean over the five trials of what `broad` computes.
    for (const auto& point : res.grid) {
      double sum = 0.0;
      for (const auto& rec : recs) {
        auto q = core::filters::runFilter("madgwick", point.params, *rec,
                                          core::filters::InitMode::BroadFirst);
        QVERIFY(q.has_value());
        sum += core::filters::broadErrors(*q, *rec)->inclination_rmse_deg;
      }
      QVERIFY2(std::abs(sum / 5.0 - point.mean_rmse_deg) < 1e-9,
               qPrintable(QString::number(point.params.at("beta"))));
    }
    // The optimum is marked on the curve: the best point is the smallest.
    for (const auto& point : res.grid)
      QVERIFY(res.grid[res.best].mean_rmse_deg <= point.mean_rmse_deg);
    QCOMPARE(panel->plot()->graphCount(), 2);
    QCOMPARE(panel->plot()->graph(1)->data()->at(0)->value, res.grid[res.best].mean_rmse_deg);
    // The CLI at the best value.
    const QString cli = qEnvironmentVariable("GIMBALLAB_CLI");
    if (!cli.isEmpty() && QFile::exists(cli)) {
      QStringList args{QStringLiteral("broad")};
      for (const auto& t : trials) args << QString::fromStdString(test::testData(t));
      args << QStringLiteral("--filter") << QStringLiteral("madgwick") << QStringLiteral("--param")
           << QStringLiteral("beta=%1").arg(res.grid[res.best].params.at("beta"), 0, 'g', 17)
           << QStringLiteral("--json");
      QProcess p;
      p.start(cli, args);
      QVERIFY(p.waitForFinished(60000));
      const auto j = QJsonDocument::fromJson(p.readAllStandardOutput()).object();
      QVERIFY(std::abs(j.value(QStringLiteral("mean_inclination_rmse_deg")).toDouble() -
                       res.grid[res.best].mean_rmse_deg) < 1e-9);
    }
    // "Use best" puts the parameters into the comparison.
    emit panel->useParameters(res.filter, res.grid[res.best].params);
    QVERIFY(waitForTracks(w, w.filters().size()));
    bool found = false;
    for (const auto& c : w.filters())
      if (c.name == "madgwick") found = c.params.at("beta") == res.grid[res.best].params.at("beta");
    QVERIFY(found);
    w.findChild<QTabWidget*>()->setCurrentWidget(panel);
    screenshot(&w, QStringLiteral("replay_tuning"));
  }

  void replayModeOpensTheFileInTheWorkspace() {
    GIMBALLAB_QSKIP_WITHOUT_TEST_DATA({kNilsPod});
    ui::StartOptions opts;
    opts.mode = QStringLiteral("replay");
    opts.file = QString::fromStdString(test::testData(kNilsPod));
    opts.quiet_errors = true;
    ui::MainWindow win(opts);
    QSignalSpy loaded(&win, &ui::MainWindow::recordingLoaded);
    QVERIFY(loaded.wait(20000));
    QCOMPARE(win.tabs()->currentWidget(), static_cast<QWidget*>(win.replayWorkspace()));
    QVERIFY(win.replayWorkspace()->recording() != nullptr);
    QCOMPARE(win.replayWorkspace()->recording()->n(), win.recordingPage()->recording()->n());
  }
};

int main(int argc, char** argv) {
  gimballab::core::io::setSessionRecordingLoader(gimballab::core::session::loadSessionRecording);
  gimballab::widgets::VtkGlWidget::setDefaultSurfaceFormat();
  QApplication app(argc, argv);
  QApplication::setOrganizationName(QStringLiteral("GimbalLabTest"));
  TestReplayWorkspace t;
  return QTest::qExec(&t, argc, argv);
}

#include "test_replay_workspace.moc"
