// The calibration workspace on real and simulated Ferraris sessions: sections from the file,
// imucal's result, opening through the loader service (units question, cancel), the offer of
// the Recording tab's recording, band dragging with undo, keyboard review, automatic
// sectioning, the store and the sensor history, calibrated data.
#include <QDir>
#include <QFile>
#include <QMouseEvent>
#include <QProcess>
#include <QProgressDialog>
#include <QPushButton>
#include <QSignalSpy>
#include <QTabWidget>
#include <QTableWidget>
#include <QTemporaryDir>
#include <QTextBrowser>
#include <QThread>
#include <QTimeZone>
#include <QUndoStack>
#include <QtTest>
#include <cmath>
#include <qcustomplot.h>

#include "core/calibration/calibration_info.hpp"
#include "core/calibration/calibration_store.hpp"
#include "core/protocols/protocol_simulator.hpp"
#include "test_paths.hpp"
#include "core/calibration/calibration_grades.hpp"
#include "core/calibration/calibration_report.hpp"
#include "ui/calibration_page.hpp"
#include "ui/main_window.hpp"
#include "ui/recording_loader_service.hpp"
#include "ui/recording_page.hpp"
#include "widgets/section_band_editor.hpp"
#include "widgets/time_series_plot.hpp"
#include "widgets/vtk_gl_widget.hpp"

using gimballab::test::sharedData;
using gimballab::ui::CalibrationPage;
namespace cal = gimballab::core::calibration;

namespace {

QString annotatedPath() { return QString::fromStdString(sharedData("imucal/annotated_session.csv")); }

gimballab::core::io::LoadOptions rawOptions() {
  gimballab::core::io::LoadOptions o;
  o.from_acc_unit = "a.u.";
  o.from_gyr_unit = "a.u.";
  o.rate_hz = 204.8;
  return o;
}

/// Opens `path` on the page (with `options`: loadFile, else openFile) and waits for the
/// outcome; true when the page shows the file.
bool openAndWait(CalibrationPage& page, const QString& path,
                 std::optional<gimballab::core::io::LoadOptions> options = std::nullopt) {
  QSignalSpy done(&page, &CalibrationPage::openFinished);
  if (options)
    page.loadFile(path, *options);
  else
    page.openFile(path);
  if (done.isEmpty() && !done.wait(30000)) return false;
  return done.count() == 1 && done.first().at(0).toString() == path && done.first().at(1).toBool();
}

/// max |a_ij - e_ij| / max |e_ij|: relative to the matrix' size, so zero entries count too.
double relErr(const Eigen::MatrixXd& a, const Eigen::MatrixXd& e) {
  return (a - e).cwiseAbs().maxCoeff() / e.cwiseAbs().maxCoeff();
}

/// Saves a picture of `w` when GIMBALLAB_SCREENSHOT_DIR is set (for looking at the layout).
void screenshot(QWidget* w, const QString& name) {
  const QByteArray dir = qgetenv("GIMBALLAB_SCREENSHOT_DIR");
  if (dir.isEmpty()) return;
  QDir().mkpath(QString::fromLocal8Bit(dir));
  QCoreApplication::processEvents();
  w->grab().save(QDir(QString::fromLocal8Bit(dir)).filePath(name + QStringLiteral(".png")));
}

void sendMouse(QWidget* w, QEvent::Type type, QPointF pos, Qt::MouseButton button, Qt::MouseButtons buttons) {
  QMouseEvent e(type, pos, w->mapToGlobal(pos), button, buttons, Qt::NoModifier);
  QApplication::sendEvent(w, &e);
}

/// Drags from x0 to x1 (pixels) at mid height of the plot's axis rect, in a few steps.
void dragOnPlot(gimballab::widgets::TimeSeriesPlot* plot, double x0, double x1) {
  QCustomPlot* cp = plot->plot();
  const double y = cp->axisRect()->rect().center().y();
  sendMouse(cp, QEvent::MouseButtonPress, {x0, y}, Qt::LeftButton, Qt::LeftButton);
  for (int k = 1; k <= 5; ++k)
    sendMouse(cp, QEvent::MouseMove, {x0 + (x1 - x0) * k / 5.0, y}, Qt::NoButton, Qt::LeftButton);
  sendMouse(cp, QEvent::MouseButtonRelease, {x1, y}, Qt::LeftButton, Qt::NoButton);
}

const cal::CalibrationInfo& imucalResult() {
  static const auto r = cal::readCalibrationFile(sharedData("imucal/example_cal.json"));
  if (!r.has_value()) qFatal("example_cal.json: %s", r.error().message.c_str());
  return r->info;
}

}  // namespace

class TestCalibrationPage : public QObject {
  Q_OBJECT
 private slots:
  void annotatedSessionGivesImucalsCalibration() {
    CalibrationPage page;
    // The file has raw counts and no time column: the page asks, once.
    int asked = 0;
    QString why;
    page.setLoadOptionsProvider([&](const QString&, const QString& w) -> std::optional<gimballab::core::io::LoadOptions> {
      ++asked;
      why = w;
      return rawOptions();
    });
    QVERIFY2(openAndWait(page, annotatedPath()), qPrintable(page.lastMessage()));
    QCOMPARE(asked, 1);
    QVERIFY2(why.contains(QLatin1String("declare the units")), qPrintable(why));
    QCOMPARE(QString::fromStdString(page.recording()->units.acc), QStringLiteral("a.u."));
    QCOMPARE(page.recording()->rate_hz, 204.8);

    // Sections from the file's `part` column: nine bands on both plots, named.
    QVERIFY(page.sections().missing().empty());
    QCOMPARE(page.accPlot()->bandCount(), 9);
    QCOMPARE(page.gyrPlot()->bandCount(), 9);
    QCOMPARE(page.accBands()->band(6).label, QStringLiteral("x_rot"));
    QVERIFY(page.sectionTimes(0).second > page.sectionTimes(0).first);

    QVERIFY2(page.compute(), qPrintable(page.lastMessage()));
    const auto& c = page.result()->info;
    const auto& e = imucalResult();
    QVERIFY2(relErr(c.K_a, e.K_a) < 1e-9, qPrintable(QString::number(relErr(c.K_a, e.K_a))));
    QVERIFY2(relErr(c.b_a, e.b_a) < 1e-9, qPrintable(QString::number(relErr(c.b_a, e.b_a))));
    QVERIFY(relErr(c.R_a, e.R_a) < 1e-9);
    QVERIFY(relErr(c.K_g, e.K_g) < 1e-9);
    QVERIFY(relErr(c.R_g, e.R_g) < 1e-9);
    QVERIFY(relErr(c.K_ga, e.K_ga) < 1e-9);
    QVERIFY(relErr(c.b_g, e.b_g) < 1e-9);
    QCOMPARE(c.from_acc_unit.value_or(""), std::string("a.u."));

    // imucal's example session was turned the other way round: R_g ~ -I, a fail that says so.
    const auto graded = gimballab::core::calibration::gradeResult(*page.result());
    QCOMPARE(graded.grade, gimballab::core::calibration::Grade::Fail);
    const QString html = page.resultsView()->toPlainText();
    QVERIFY2(html.contains(QLatin1String("negative diagonal")), qPrintable(html));
    QVERIFY(html.contains(QStringLiteral("a.u. per m/s²")));
    QVERIFY(page.sectionTable()->item(0, 6)->text().contains(QLatin1String("pass")));
    QVERIFY(page.sectionTable()->item(6, 6)->text().contains(QLatin1String("other way")));
    if (!qEnvironmentVariableIsEmpty("GIMBALLAB_SCREENSHOT_DIR")) {
      // The whole results panel, unscrolled.
      QTextBrowser full;
      full.setHtml(page.resultsView()->toHtml());
      full.resize(540, 1500);
      full.show();
      screenshot(&full, QStringLiteral("calibration_result_panel"));
    }

    // Applying it: at rest the calibrated |acc| is g.
    QVERIFY2(page.showCalibrated(true), qPrintable(page.lastMessage()));
    const auto calRec = page.calibratedRecording();
    QVERIFY(calRec != nullptr);
    const auto zp = *page.sections().get("z_p");
    double mean = 0;
    for (std::size_t i = zp.start; i < zp.end; ++i) mean += calRec->acc_m_s2[i].norm();
    mean /= static_cast<double>(zp.size());
    QVERIFY2(std::abs(mean - 9.81) < 0.02, qPrintable(QString::number(mean)));
    QCOMPARE(page.accPlot()->plot()->graph(2)->dataCount(), static_cast<int>(calRec->n()));

    // The opposite sense fixes the reversal.
    page.setExpectedAngleDeg(360.0);
    QVERIFY(page.compute());
    QVERIFY(!page.result()->quality.reversed_rotation);
    QVERIFY(page.result()->info.R_g(0, 0) > 0.99);
  }

  void pageAndCliGiveByteIdenticalCalibrationAndGrades() {
    // One file, the Calibration page and `gimballab-cli calibrate`: the same calibration JSON
    // byte for byte and the same quality figures and grades (the page once converted a raw
    // gyro's rest noise with K_g itself, so the two graded the same file differently).
    const QString cli = qEnvironmentVariable("GIMBALLAB_CLI");
    QVERIFY2(!cli.isEmpty(), "GIMBALLAB_CLI names the command-line program (ctest sets it)");
    CalibrationPage page;
    QVERIFY(openAndWait(page, annotatedPath(), rawOptions()));
    QVERIFY2(page.compute(), qPrintable(page.lastMessage()));
    QTemporaryDir dir;
    const std::string pageJson = dir.filePath(QStringLiteral("page.json")).toStdString();
    QVERIFY(cal::writeCalibrationFile(page.result()->info, pageJson).has_value());
    QProcess p;
    p.start(cli, {QStringLiteral("calibrate"), annotatedPath(), QStringLiteral("--from-units"), QStringLiteral("a.u.,a.u."),
                  QStringLiteral("--rate-hz"), QStringLiteral("204.8"), QStringLiteral("--out"),
                  dir.filePath(QStringLiteral("cli.json")), QStringLiteral("--json")});
    QVERIFY(p.waitForFinished(60000));
    QCOMPARE(p.exitCode(), 0);
    const auto out = nlohmann::json::parse(p.readAllStandardOutput().toStdString());
    QFile a(QString::fromStdString(pageJson)), b(dir.filePath(QStringLiteral("cli.json")));
    QVERIFY(a.open(QIODevice::ReadOnly) && b.open(QIODevice::ReadOnly));
    const QByteArray pageBytes = a.readAll(), cliBytes = b.readAll();
    QVERIFY(!pageBytes.isEmpty());
    QCOMPARE(pageBytes, cliBytes);
    const nlohmann::json pageQuality = cal::qualityToJson(*page.result(), page.grades());
    QCOMPARE(QString::fromStdString(pageQuality.dump()), QString::fromStdString(out.at("quality").dump()));
    // Raw units: the rest noise is graded in deg/s in both.
    for (const auto& s : out.at("quality").at("static")) QVERIFY(s.at("gyr_std_dps").is_number());
    QCOMPARE(QString::fromStdString(out.at("quality").at("grade").get<std::string>()),
             QString::fromLatin1(cal::gradeName(page.grades().overall.grade)));
  }

  void cancelledUnitsDialogLoadsNothing() {
    CalibrationPage page;
    page.setLoadOptionsProvider([](const QString&, const QString&) { return std::nullopt; });
    QVERIFY(!openAndWait(page, annotatedPath()));
    QVERIFY(page.recording() == nullptr);
    QVERIFY(page.lastMessage().contains(QLatin1String("cancelled")));
  }

  void openingRunsThroughTheLoaderServiceAndCancelKeepsTheRecording() {
    CalibrationPage page;
    int asked = 0;
    bool onGuiThread = false;
    page.setLoadOptionsProvider([&](const QString&, const QString&) -> std::optional<gimballab::core::io::LoadOptions> {
      ++asked;
      onGuiThread = QThread::currentThread() == qApp->thread();
      return rawOptions();
    });
    QSignalSpy reads(page.loader(), &gimballab::ui::RecordingLoaderService::loadStarted);
    QSignalSpy done(&page, &CalibrationPage::openFinished);
    page.openFile(annotatedPath());
    QVERIFY(page.recording() == nullptr);  // openFile returned before the file was read
    QVERIFY(page.loader()->busy());
    QVERIFY(done.wait(30000));
    QVERIFY2(done.first().at(1).toBool(), qPrintable(page.lastMessage()));
    QCOMPARE(asked, 1);  // raw counts: one question, then read again with the answer
    QVERIFY(onGuiThread);
    QCOMPARE(reads.count(), 2);
    const auto before = page.recording();
    QVERIFY(before != nullptr);
    QCOMPARE(before->rate_hz, 204.8);

    // A large file cancelled from its progress dialog: the session stays as it was.
    QTemporaryDir dir;
    const QString big = dir.filePath(QStringLiteral("big.csv"));
    {
      QFile f(big);
      QVERIFY(f.open(QIODevice::WriteOnly));
      QByteArray chunk = "t_s,acc_x_m_s2,acc_y_m_s2,acc_z_m_s2,gyr_x_rad_s,gyr_y_rad_s,gyr_z_rad_s\n";
      for (int i = 0; i < 600000; ++i) chunk += QByteArray::number(i * 0.005, 'f', 3) + ",0.0125,-0.25,9.8125,0.002,-0.5,0.0625\n";
      QVERIFY(f.write(chunk) == chunk.size());
    }
    page.openFile(big);
    auto* dialog = page.findChild<QProgressDialog*>();
    QVERIFY(dialog != nullptr);
    auto* cancel = dialog->findChild<QPushButton*>();
    QVERIFY(cancel != nullptr);
    cancel->click();
    QTRY_COMPARE_WITH_TIMEOUT(done.count(), 2, 30000);
    QCOMPARE(done.last().at(0).toString(), big);
    QVERIFY(!done.last().at(1).toBool());
    QCOMPARE(page.recording(), before);
    QVERIFY(page.sections().missing().empty());
    QVERIFY2(page.lastMessage().contains(QLatin1String("cancelled")), qPrintable(page.lastMessage()));
    QCOMPARE(asked, 1);
    QTRY_VERIFY(page.findChild<QProgressDialog*>() == nullptr);

    // A file that is no recording: the message names it, the session stays too.
    QVERIFY(!openAndWait(page, dir.filePath(QStringLiteral("missing.csv"))));
    QCOMPARE(page.recording(), before);
    QVERIFY2(page.lastMessage().contains(QLatin1String("missing.csv")), qPrintable(page.lastMessage()));
  }

  void calibrationTabOffersTheRecordingOpenOnTheRecordingTab() {
    gimballab::ui::StartOptions opts;
    opts.quiet_errors = true;
    gimballab::ui::MainWindow w(opts);
    w.show();
    QVERIFY(QTest::qWaitForWindowExposed(&w));
    CalibrationPage* page = w.calibrationPage();
    QPushButton* offer = page->offerButton();
    QVERIFY(offer->isHidden());  // nothing open anywhere
    QSignalSpy ok(&w, &gimballab::ui::MainWindow::recordingLoaded);
    QSignalSpy pageReads(page->loader(), &gimballab::ui::RecordingLoaderService::loadStarted);

    const QString bin = QString::fromStdString(sharedData("nilspod/18_0_sample/NilsPodX-6F13_20210109_162824.bin"));
    w.openFile(bin);
    QTRY_COMPARE_WITH_TIMEOUT(ok.count(), 1, 20000);
    QVERIFY(!offer->isHidden());
    QCOMPARE(offer->text(), QStringLiteral("Calibrate NilsPodX-6F13_20210109_162824.bin"));
    QCOMPARE(page->offeredRecording(), w.recordingPage()->recording());
    w.tabs()->setCurrentWidget(page);
    QVERIFY(offer->isVisible());
    screenshot(&w, QStringLiteral("calibration_offer"));

    // Another recording on the Recording tab: the offer follows it.
    const QString csv = QString::fromStdString(sharedData("nilspod/18_0_sample/NilsPodX-6F13_20210109_162824_data.csv"));
    w.openFile(csv);
    QTRY_COMPARE_WITH_TIMEOUT(ok.count(), 2, 20000);
    QCOMPARE(offer->text(), QStringLiteral("Calibrate NilsPodX-6F13_20210109_162824_data.csv"));
    w.tabs()->setCurrentWidget(page);

    // One click: the very recording of the Recording tab, not read again.
    QTest::mouseClick(offer, Qt::LeftButton);
    QCOMPARE(page->recording(), w.recordingPage()->recording());
    QCOMPARE(QString::fromStdString(page->recording()->source_path), csv);
    QCOMPARE(pageReads.count(), 0);
    QVERIFY(offer->isHidden());  // the page has a recording now
    QVERIFY(page->lastMessage().contains(QLatin1String("Auto-detect")));  // no sections in that file

    // While the page has its own recording, a new one elsewhere offers nothing here.
    w.openFile(bin);
    QTRY_COMPARE_WITH_TIMEOUT(ok.count(), 3, 20000);
    QVERIFY(offer->isHidden());
    QVERIFY(page->recording() != w.recordingPage()->recording());
    // Closed on the page: offered again, the Recording tab's current one.
    page->setRecording(nullptr);
    QVERIFY(!offer->isHidden());
    QCOMPARE(offer->text(), QStringLiteral("Calibrate NilsPodX-6F13_20210109_162824.bin"));
    page->offerRecording(nullptr);
    QVERIFY(offer->isHidden());
  }

  void draggingAnEdgeIsUndoable() {
    CalibrationPage page;
    page.resize(1280, 800);
    page.show();
    QVERIFY(QTest::qWaitForWindowExposed(&page));
    QVERIFY2(openAndWait(page, annotatedPath(), rawOptions()), qPrintable(page.lastMessage()));
    const int z = 4;  // z_p
    page.selectSection(z);
    page.accPlot()->plot()->replot();
    const cal::SampleRange before = *page.sections().ranges[z];
    const auto [t0, t1] = page.sectionTimes(z);
    const double x1 = page.accBands()->timeToPixel(t1);
    const double x_in = page.accBands()->timeToPixel(t1 - 0.3 * (t1 - t0));
    const double range_before = page.accPlot()->plot()->xAxis->range().lower;

    dragOnPlot(page.accPlot(), x1, x_in);
    QCOMPARE(page.undoStack()->count(), 1);
    const cal::SampleRange after = *page.sections().ranges[z];
    QCOMPARE(after.start, before.start);
    // Dragged 30 % of the section to the left, give or take a pixel.
    const double moved = static_cast<double>(before.end - after.end) / static_cast<double>(before.size());
    QVERIFY2(std::abs(moved - 0.3) < 0.02, qPrintable(QString::number(moved)));
    // The drag moved the edge, not the view; the gyr plot shows the same band.
    QCOMPARE(page.accPlot()->plot()->xAxis->range().lower, range_before);
    QCOMPARE(page.gyrBands()->band(z).t1_s, page.sectionTimes(z).second);
    QVERIFY(page.sectionTable()->item(z, 3)->text().toDouble() < t1 - 0.2 * (t1 - t0));

    page.undoStack()->undo();
    QCOMPARE(*page.sections().ranges[z], before);
    QCOMPARE(page.accBands()->band(z).t1_s, t1);
    page.undoStack()->redo();
    QCOMPARE(*page.sections().ranges[z], after);

    // Typing a start time is an undo step as well.
    page.sectionTable()->item(z, 2)->setText(QString::number(t0 + 1.0, 'f', 3));
    QCOMPARE(page.undoStack()->count(), 2);
    QVERIFY(page.sections().ranges[z]->start > before.start);
    page.undoStack()->undo();
    page.undoStack()->undo();
    QCOMPARE(*page.sections().ranges[z], before);
    screenshot(&page, QStringLiteral("calibration_sections"));
  }

  void keyboardReview() {
    CalibrationPage page;
    page.show();
    QVERIFY(QTest::qWaitForWindowExposed(&page));
    QVERIFY2(openAndWait(page, annotatedPath(), rawOptions()), qPrintable(page.lastMessage()));
    page.sectionTable()->setFocus();
    page.selectSection(0);
    QTest::keyClick(page.sectionTable(), Qt::Key_N);
    QCOMPARE(page.selectedSection(), 1);
    QTest::keyClick(page.sectionTable(), Qt::Key_PageDown);
    QCOMPARE(page.selectedSection(), 2);
    QTest::keyClick(page.sectionTable(), Qt::Key_P);
    QCOMPARE(page.selectedSection(), 1);
    QVERIFY(!page.isAccepted(1));
    QTest::keyClick(page.sectionTable(), Qt::Key_Return);
    QVERIFY(page.isAccepted(1));
    QCOMPARE(page.selectedSection(), 2);
    QVERIFY(page.sectionTable()->item(1, 5)->text().contains(QLatin1String("reviewed")));
    // The plots follow the selection.
    const auto [t0, t1] = page.sectionTimes(2);
    const auto r = page.accPlot()->plot()->xAxis->range();
    QVERIFY(r.lower < t0 && r.upper > t1 && r.size() < 3.0 * (t1 - t0) + 4.1);
    // Editing a section takes its review mark away.
    auto s = *page.sections().ranges[1];
    s.end -= 10;
    page.setSection(1, s);
    QVERIFY(!page.isAccepted(1));
  }

  void autoDetectFindsTheNineSections() {
    CalibrationPage page;
    QVERIFY2(openAndWait(page, annotatedPath(), rawOptions()), qPrintable(page.lastMessage()));
    const cal::FerrarisSections fromFile = page.sections();
    page.setSections({}, QStringLiteral("clear"));
    QCOMPARE(page.accPlot()->bandCount(), 0);
    QVERIFY(!page.compute());
    QVERIFY2(page.autoDetect(), qPrintable(page.lastMessage()));
    QCOMPARE(page.accPlot()->bandCount(), 9);
    for (std::size_t i = 0; i < 9; ++i) {
      const auto a = *page.sections().ranges[i], m = *fromFile.ranges[i];
      // Every detected section lies inside the annotated one.
      QCOMPARE(a.overlap(m), a.size());
    }
    QVERIFY(page.compute());
    QVERIFY(relErr(page.result()->info.K_a, imucalResult().K_a) < 2e-4);
    page.undoStack()->undo();
    QVERIFY(page.sections().missing().size() == 9);
    QVERIFY(!page.result().has_value());
  }

  void savesIntoTheStoreAndComparesOverTime() {
    QTemporaryDir store;
    CalibrationPage page;
    page.resize(1280, 800);
    page.show();
    QVERIFY(QTest::qWaitForWindowExposed(&page));
    QVERIFY2(openAndWait(page, annotatedPath(), rawOptions()), qPrintable(page.lastMessage()));
    page.setStoreRoot(store.path());
    page.setSensorId(QStringLiteral("Imucal01"));
    QVERIFY(!page.saveToStore());  // nothing computed yet
    QVERIFY(page.compute());
    page.setCalibrationTime(QDateTime(QDate(2020, 3, 1), QTime(10, 30), QTimeZone::utc()));
    QVERIFY2(page.saveToStore(), qPrintable(page.lastMessage()));
    const QString first = page.lastSavedPath();
    QCOMPARE(first, QDir(store.path()).filePath(QStringLiteral("imucal01/Ferraris/imucal01_2020-03-01_10-30.json")));
    const auto back = cal::readCalibrationFile(first.toStdString());
    QVERIFY(back.has_value());
    QVERIFY(relErr(back->info.K_a, imucalResult().K_a) < 1e-12);
    QCOMPARE(page.historyTable()->columnCount(), 3);  // quantity, unit, the calibration
    QCOMPARE(page.historyTable()->item(2, 0)->text(), QStringLiteral("K_a x"));
    QCOMPARE(page.historyTable()->item(2, 1)->text(), QStringLiteral("a.u. per m/s²"));
    QCOMPARE(page.historyTable()->item(2, 2)->text(), QStringLiteral("208.5457"));
    page.sideTabs()->setCurrentIndex(0);
    screenshot(&page, QStringLiteral("calibration_result"));

    // A second calibration with a shorter z_p, a week later: two rows, the change, the spread.
    auto s = *page.sections().ranges[4];
    s.end = s.start + s.size() / 2;
    page.setSection(4, s);
    QVERIFY(page.compute());
    page.setCalibrationTime(QDateTime(QDate(2020, 3, 8), QTime(9, 0), QTimeZone::utc()));
    QVERIFY(page.saveToStore());
    QTableWidget* h = page.historyTable();
    QCOMPARE(h->columnCount(), 5);  // quantity, unit, two calibrations and their STD
    QVERIFY(h->horizontalHeaderItem(2)->text().startsWith(QLatin1String("2020-03-01")));
    QVERIFY(h->horizontalHeaderItem(3)->text().startsWith(QLatin1String("2020-03-08")));
    QVERIFY(h->horizontalHeaderItem(4)->text().contains(QLatin1String("STD")));
    int moved = -1;
    for (int row = 0; row < h->rowCount(); ++row)
      if (h->item(row, 0)->text() == QStringLiteral("R_a columns moved")) moved = row;
    QVERIFY(moved >= 0);
    QCOMPARE(h->item(moved, 2)->text(), QStringLiteral("first"));
    // Half of z_p gives a slightly different R_a: a real, small number of degrees.
    bool ok = false;
    const double deg = h->item(moved, 3)->text().toDouble(&ok);
    QVERIFY2(ok && deg > 0.0 && deg < 1.0, qPrintable(h->item(moved, 3)->text()));
    // The STD of K_a x over the two is |difference| / sqrt(2).
    const auto second = cal::readCalibrationFile(page.lastSavedPath().toStdString());
    QVERIFY(second.has_value());
    const double sd = std::abs(second->info.K_a(0, 0) - back->info.K_a(0, 0)) / std::sqrt(2.0);
    QCOMPARE(h->item(2, 4)->text(), QString::number(sd, 'f', 4));
    const cal::CalibrationStore st(store.path().toStdString());
    QCOMPARE(st.list("imucal01")->size(), std::size_t{2});
    page.sideTabs()->setCurrentIndex(1);
    screenshot(&page, QStringLiteral("calibration_history"));
  }

  void simulatedSessionRecoversTheTrueErrors() {
    const auto protocol = gimballab::core::protocols::findProtocol("ferraris-gimbal");
    QVERIFY(protocol.has_value());
    gimballab::core::gimbal::SimulationParams sp;
    sp.seed = 3;
    sp.imu = gimballab::core::gimbal::ImuErrors::typical(3);
    auto sim = gimballab::core::protocols::simulateProtocol(*protocol, sp);
    CalibrationPage page;
    page.resize(1280, 800);
    page.show();
    QVERIFY(QTest::qWaitForWindowExposed(&page));
    page.setRecording(std::make_shared<const gimballab::core::Recording>(sim.recording));
    QCOMPARE(page.params().expectedAngleDeg(), protocol->expected_angle_deg);
    QVERIFY2(page.autoDetect(), qPrintable(page.lastMessage()));
    QVERIFY2(page.compute(), qPrintable(page.lastMessage()));
    const auto& c = page.result()->info;
    const Eigen::Vector3d ka = c.K_a.diagonal().cwiseQuotient(sp.imu.K_a.diagonal()) - Eigen::Vector3d::Ones();
    const Eigen::Vector3d kg = c.K_g.diagonal().cwiseQuotient(sp.imu.K_g.diagonal()) - Eigen::Vector3d::Ones();
    QVERIFY2(ka.cwiseAbs().maxCoeff() < 2e-3, qPrintable(QString::number(ka.cwiseAbs().maxCoeff())));
    QVERIFY2(kg.cwiseAbs().maxCoeff() < 5e-3, qPrintable(QString::number(kg.cwiseAbs().maxCoeff())));
    QVERIFY((c.b_a - sp.imu.b_a).cwiseAbs().maxCoeff() < 0.02);
    QVERIFY((c.b_g - sp.imu.b_g).cwiseAbs().maxCoeff() < 0.05);
    QVERIFY(!page.result()->quality.reversed_rotation);
    // A clean simulated session passes the rotation checks (known gyro unit: angles checked).
    for (const auto& rq : page.result()->quality.rotations) {
      QVERIFY(rq.angle_raw_deg.has_value());
      QVERIFY2(gimballab::core::calibration::gradeRotation(rq, page.result()->expected_angle_deg).grade != gimballab::core::calibration::Grade::Fail,
               rq.label.c_str());
    }
    QVERIFY(page.showCalibrated(true));
    screenshot(&page, QStringLiteral("calibration_simulated"));
  }

  void mainWindowHandsTheRecordingOver() {
    gimballab::ui::StartOptions opts;
    opts.quiet_errors = true;
    gimballab::ui::MainWindow w(opts);
    QSignalSpy ok(&w, &gimballab::ui::MainWindow::recordingLoaded);
    w.openFile(QString::fromStdString(sharedData("nilspod/18_0_sample/NilsPodX-6F13_20210109_162824.bin")));
    QTRY_VERIFY_WITH_TIMEOUT(ok.count() > 0, 20000);
    QAction* act = nullptr;
    for (QAction* a : w.findChildren<QAction*>())
      if (a->text().remove(QLatin1Char('&')) == QStringLiteral("Calibrate this recording")) act = a;
    QVERIFY(act != nullptr);
    QVERIFY(act->isEnabled());
    act->trigger();
    QCOMPARE(w.tabs()->currentWidget(), static_cast<QWidget*>(w.calibrationPage()));
    QCOMPARE(w.calibrationPage()->recording(), w.recordingPage()->recording());
    QCOMPARE(w.calibrationPage()->sensorId(), QStringLiteral("6f13"));
    // A short sample recording is no calibration session: auto-detect says what is missing.
    QVERIFY(!w.calibrationPage()->autoDetect());
    QVERIFY2(w.calibrationPage()->lastMessage().contains(QLatin1String("missing")), qPrintable(w.calibrationPage()->lastMessage()));
  }
};

int main(int argc, char** argv) {
  gimballab::widgets::VtkGlWidget::setDefaultSurfaceFormat();
  QApplication app(argc, argv);
  QApplication::setOrganizationName(QStringLiteral("GimbalLabTest"));
  TestCalibrationPage t;
  return QTest::qExec(&t, argc, argv);
}

#include "test_calibration_page.moc"
