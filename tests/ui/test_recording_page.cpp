// Opening real recordings in the main window: summary, plots, errors for bad files.
#include <QProgressDialog>
#include <QPushButton>
#include <QSignalSpy>
#include <QTemporaryDir>
#include <QtTest>
#include <qcustomplot.h>

#include "core/io/recording_loader.hpp"
#include "core/session/session_reader.hpp"
#include "test_paths.hpp"
#include "ui/main_window.hpp"
#include "ui/recording_page.hpp"
#include "widgets/time_series_plot.hpp"
#include "widgets/vtk_gl_widget.hpp"

using gimballab::test::testData;

class TestRecordingPage : public QObject {
  Q_OBJECT
 private slots:
  void opensEveryKindOfRecording_data() {
    QTest::addColumn<QString>("rel");  // inside tests/data
    QTest::addColumn<QString>("format");
    QTest::addColumn<int>("samples");
    QTest::newRow("nilspod 0.18") << QString("nilspod/18_0_sample/NilsPodX-6F13_20210109_162824.bin") << "nilspod" << 635;
    QTest::newRow("nilspod 0.14") << QString("nilspod/14_1_legacy_sample/NilsPodX-4BFA_20190611_1348.bin") << "nilspod" << -1;
    QTest::newRow("nilspod 0.11") << QString("nilspod/11_2_legacy_sample/NilsPodX-8433_20190412_172203.bin") << "nilspod" << -1;
    QTest::newRow("broad") << QString("broad/02_undisturbed_slow_rotation_B.hdf5") << "hdf5-broad" << -1;
    QTest::newRow("nilspodlib csv") << QString("nilspod/18_0_sample/NilsPodX-6F13_20210109_162824_data.csv") << "csv" << 635;
  }
  void opensEveryKindOfRecording() {
    QFETCH(QString, rel);
    QFETCH(QString, format);
    QFETCH(int, samples);
    GIMBALLAB_QSKIP_WITHOUT_TEST_DATA(rel.toStdString());
    const QString path = QString::fromStdString(testData(rel.toStdString()));
    gimballab::ui::StartOptions opts;
    opts.quiet_errors = true;
    gimballab::ui::MainWindow w(opts);
    QSignalSpy ok(&w, &gimballab::ui::MainWindow::recordingLoaded);
    QSignalSpy bad(&w, &gimballab::ui::MainWindow::loadFailed);
    w.openFile(path);
    QTRY_VERIFY_WITH_TIMEOUT(ok.count() + bad.count() > 0, 20000);
    QVERIFY2(bad.isEmpty(), qPrintable(w.lastError()));
    auto rec = w.recordingPage()->recording();
    QVERIFY(rec != nullptr);
    QCOMPARE(QString::fromStdString(rec->format), format);
    if (samples > 0) QCOMPARE(static_cast<int>(rec->n()), samples);
    QCOMPARE(w.tabs()->currentWidget(), static_cast<QWidget*>(w.recordingPage()));
    // Every sample is on the plots, and the summary names the format.
    QCOMPARE(w.recordingPage()->accPlot()->plot()->graph(0)->dataCount(), static_cast<int>(rec->n()));
    QCOMPARE(w.recordingPage()->gyrPlot()->plot()->graph(2)->dataCount(), static_cast<int>(rec->n()));
    QVERIFY(w.recordingPage()->summaryText().contains(format));
  }

  void badFilesGiveAMessageNamingTheFile() {
    QTemporaryDir dir;
    const QString junk = dir.filePath("junk.bin");
    QFile f(junk);
    QVERIFY(f.open(QIODevice::WriteOnly));
    f.write("this is not a recording at all\n");
    f.close();
    for (const QString& path : {junk, dir.filePath("missing.csv")}) {
      gimballab::ui::StartOptions opts;
      opts.quiet_errors = true;
      gimballab::ui::MainWindow w(opts);
      QSignalSpy bad(&w, &gimballab::ui::MainWindow::loadFailed);
      w.openFile(path);
      QTRY_COMPARE_WITH_TIMEOUT(bad.count(), 1, 10000);
      QVERIFY2(w.lastError().contains(QFileInfo(path).fileName()), qPrintable(w.lastError()));
      QVERIFY(w.recordingPage()->recording() == nullptr);
    }
  }

  void cancellingALargeLoadStopsTheReaderAndKeepsTheRecording() {
    GIMBALLAB_QSKIP_WITHOUT_TEST_DATA("nilspod/18_0_sample/NilsPodX-6F13_20210109_162824.bin");
    QTemporaryDir dir;
    // About 50 MB of recording CSV: far more than the reader gets through before Cancel.
    const QString big = dir.filePath("big.csv");
    {
      QFile f(big);
      QVERIFY(f.open(QIODevice::WriteOnly));
      QByteArray chunk = "t_s,acc_x_m_s2,acc_y_m_s2,acc_z_m_s2,gyr_x_rad_s,gyr_y_rad_s,gyr_z_rad_s\n";
      for (int i = 0; i < 1000000; ++i) {
        chunk += QByteArray::number(i * 0.005, 'f', 3) + ",0.0125,-0.25,9.8125,0.001953125,-0.5,0.0625\n";
        if (chunk.size() > (1 << 20)) {
          QVERIFY(f.write(chunk) == chunk.size());
          chunk.clear();
        }
      }
      QVERIFY(f.write(chunk) == chunk.size());
      QVERIFY(f.size() > 50'000'000);
    }
    gimballab::ui::StartOptions opts;
    opts.quiet_errors = true;
    gimballab::ui::MainWindow w(opts);
    QSignalSpy ok(&w, &gimballab::ui::MainWindow::recordingLoaded);
    QSignalSpy bad(&w, &gimballab::ui::MainWindow::loadFailed);
    QSignalSpy cancelled(&w, &gimballab::ui::MainWindow::loadCancelled);
    w.openFile(QString::fromStdString(testData("nilspod/18_0_sample/NilsPodX-6F13_20210109_162824.bin")));
    QTRY_COMPARE_WITH_TIMEOUT(ok.count(), 1, 20000);
    const auto before = w.recordingPage()->recording();
    QVERIFY(before != nullptr);

    w.openFile(big);
    auto* dialog = w.findChild<QProgressDialog*>();
    QVERIFY(dialog != nullptr);
    QCOMPARE(dialog->maximum(), 100);  // a real percentage, not a busy indicator
    auto* cancel = dialog->findChild<QPushButton*>();
    QVERIFY(cancel != nullptr);
    cancel->click();
    // loadCancelled means the reader itself returned "cancelled" (it did not run to the end
    // with the result thrown away).
    QTRY_COMPARE_WITH_TIMEOUT(cancelled.count(), 1, 30000);
    QCOMPARE(cancelled.first().first().toString(), big);
    QTRY_VERIFY(w.findChild<QProgressDialog*>() == nullptr);
    QCOMPARE(bad.count(), 0);
    QCOMPARE(ok.count(), 1);
    QVERIFY(w.lastError().isEmpty());
    QCOMPARE(w.recordingPage()->recording(), before);
  }
};

int main(int argc, char** argv) {
  gimballab::core::io::setSessionRecordingLoader(gimballab::core::session::loadSessionRecording);
  gimballab::widgets::VtkGlWidget::setDefaultSurfaceFormat();
  QApplication app(argc, argv);
  QApplication::setOrganizationName(QStringLiteral("GimbalLabTest"));
  TestRecordingPage t;
  return QTest::qExec(&t, argc, argv);
}

#include "test_recording_page.moc"
