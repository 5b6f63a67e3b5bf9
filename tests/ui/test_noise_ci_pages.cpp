// The Noise page (Allan deviation of a simulated static hold: core's figures cell for cell,
// the curves and fitted lines drawn, a bad span named) and the bootstrap intervals on the
// evaluation page (the CI option adds the interval columns and they reach summary.csv).
#include <QComboBox>
#include <QDir>
#include <QFile>
#include <QSignalSpy>
#include <QTableWidget>
#include <QSettings>
#include <QStandardPaths>
#include <QTemporaryDir>
#include <QtTest>
#include <qcustomplot.h>

#include "core/evaluation/allan.hpp"
#include "core/evaluation/evaluation_tables.hpp"
#include "core/protocols/protocol.hpp"
#include "core/protocols/protocol_simulator.hpp"
#include "ui/evaluation_page.hpp"
#include "ui/noise_page.hpp"

using gimballab::ui::EvaluationPage;
using gimballab::ui::NoisePage;
namespace ev = gimballab::core::evaluation;

namespace {
void maybeScreenshot(QWidget& w, const QString& name) {
  const QByteArray dir = qgetenv("GIMBALLAB_SCREENSHOT_DIR");
  if (!dir.isEmpty()) w.grab().save(QDir(QString::fromLocal8Bit(dir)).filePath(name));
}

/// 10 min of the static-hold protocol with a typical sensor (datasheet noise, bias walk,
/// quantisation).
gimballab::core::Recording staticHold() {
  auto p = gimballab::core::protocols::findProtocol("static-hold");
  if (!p) qFatal("%s", p.error().message.c_str());
  gimballab::core::gimbal::SimulationParams sp;
  sp.seed = 4;
  sp.imu = gimballab::core::gimbal::ImuErrors::typical(4);
  auto rec = gimballab::core::protocols::simulateProtocol(*p, sp).recording;
  rec.source_path = "static-hold-sim4.csv";
  return rec;
}
}  // namespace

class TestNoiseCiPages : public QObject {
  Q_OBJECT
 private slots:
  void initTestCase() {
    // The evaluation page remembers its choices: in Qt's test folder (not the user's settings),
    // emptied before the tests.
    QStandardPaths::setTestModeEnabled(true);
    QSettings().clear();
  }
  void noisePageShowsCoresFigures() {
    NoisePage page;
    page.resize(1400, 900);
    page.show();
    QVERIFY(!page.result());
    const gimballab::core::Recording rec = staticHold();
    page.setRecording(rec);
    QVERIFY2(page.result().has_value(), qPrintable(page.statusText()));
    const auto core = ev::allanAnalysis(rec);
    QVERIFY(core.has_value());
    const auto table = ev::allanTable(*core);
    QCOMPARE(page.shownTable().rows, table.rows);
    QCOMPARE(page.table()->rowCount(), 6);
    QCOMPARE(page.table()->item(3, 0)->text(), QStringLiteral("gyr_x_deg_s"));
    QCOMPARE(page.table()->item(3, 1)->text(), QString::fromStdString(table.rows[3][1]));
    // ARW of the typical sensor: 0.007 (deg/s)/sqrt(Hz) one-sided -> 0.297 deg/sqrt(h).
    QVERIFY2(std::abs(page.table()->item(3, 1)->text().toDouble() / 0.297 - 1.0) < 0.1,
             qPrintable(page.table()->item(3, 1)->text()));
    // Each plot: 3 curves in the legend, and their fitted lines and minima.
    for (QCustomPlot* p : {page.accPlot(), page.gyrPlot()}) {
      QVERIFY(p->graphCount() >= 9);
      QCOMPARE(p->legend->itemCount(), 3);
      QCOMPARE(p->graph(0)->data()->size(), static_cast<int>(core->taus_s.size()));
    }
    QCOMPARE(page.tableText().count('\n'), 7);
    QTemporaryDir dir;
    const QString csv = dir.filePath("noise.csv");
    QCOMPARE(page.exportCsv(csv), QString());
    QFile f(csv);
    QVERIFY(f.open(QIODevice::ReadOnly));
    QVERIFY(f.readLine().startsWith("channel,random_walk,random_walk_unit,bias_instability"));
    maybeScreenshot(page, "noise-page.png");

    // A span too short is named, and the old result is gone.
    const QString e = page.setSpan(10.0, 12.0);
    QVERIFY2(e.contains("too short"), qPrintable(e));
    QVERIFY(!page.result());
    QCOMPARE(page.table()->rowCount(), 0);
    // A valid span again.
    QCOMPARE(page.setSpan(100.0, 400.0), QString());
    QVERIFY(page.result());
    QCOMPARE(page.result()->from_s, 100.0);
  }

  void evaluationPageShowsIntervals() {
    EvaluationPage page;
    page.resize(1400, 850);
    page.show();
    QVERIFY(page.setProtocol("steps18-pitch"));
    page.addSimulated(1, 4);
    auto* ci = page.findChild<QComboBox*>(QStringLiteral("ciLevel"));
    QVERIFY(ci);
    ci->setCurrentIndex(ci->findData(95.0));
    QSignalSpy done(&page, &EvaluationPage::finished);
    page.run();
    QTRY_COMPARE_WITH_TIMEOUT(done.count(), 1, 60000);
    QVERIFY2(done.first().first().toBool(), qPrintable(page.lastError()));
    const auto& r = *page.result();
    ev::BootstrapParams bp;
    const auto intervals = ev::bootstrapEvaluation(r, bp);
    QVERIFY(intervals.has_value());
    const auto core = ev::evaluationTable(r, *intervals);
    QCOMPARE(page.shownTable().rows, core.rows);
    QCOMPARE(page.resultTable()->columnCount(), 13);
    QCOMPARE(page.resultTable()->horizontalHeaderItem(8)->text(), QStringLiteral("Roll CI low (deg)"));
    // Each row's RMSE lies inside its interval.
    for (int row = 0; row < page.resultTable()->rowCount(); ++row) {
      const double rmse = page.shownTable().values[static_cast<std::size_t>(row)][6];
      QVERIFY(page.shownTable().values[static_cast<std::size_t>(row)][10] <= rmse);
      QVERIFY(page.shownTable().values[static_cast<std::size_t>(row)][11] >= rmse);
    }
    bool paired = false;
    for (const auto& n : page.shownTable().notes) paired = paired || n.rfind("Paired, ", 0) == 0;
    QVERIFY(paired);
    QTemporaryDir dir;
    QCOMPARE(page.exportCsv(dir.path()), QString());
    QFile summary(dir.filePath("summary.csv"));
    QVERIFY(summary.open(QIODevice::ReadOnly));
    QVERIFY(summary.readLine().trimmed().endsWith(
        "n_repetitions,rmse_roll_ci_lo_deg,rmse_roll_ci_hi_deg,rmse_pitch_ci_lo_deg,rmse_pitch_ci_hi_deg"));
    maybeScreenshot(page, "evaluation-page-ci.png");
    // Without intervals the table is the plain one again.
    ci->setCurrentIndex(0);
    QCOMPARE(page.resultTable()->columnCount(), 9);
  }
};

QTEST_MAIN(TestNoiseCiPages)
#include "test_noise_ci_pages.moc"
