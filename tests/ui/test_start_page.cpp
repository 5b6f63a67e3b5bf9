// The start page: the app opens on it; it offers the four jobs, the interrupted session of the
// session folder, the recent files and the sensors of the calibration store with their last
// calibration and its grade; its buttons lead to the pages that do the job.
#include <QFile>
#include <QListWidget>
#include <QPushButton>
#include <QStandardPaths>
#include <QTableWidget>
#include <QTabWidget>
#include <QTemporaryDir>
#include <QtTest>

#include "core/calibration/calibration_info.hpp"
#include "core/calibration/calibration_store.hpp"
#include "core/session/session_writer.hpp"
#include "ui/app_settings.hpp"
#include "ui/evaluation_page.hpp"
#include "ui/main_window.hpp"
#include "ui/session_wizard.hpp"
#include "ui/start_page.hpp"

namespace cal = gimballab::core::calibration;
using gimballab::ui::MainWindow;
using gimballab::ui::StartPage;

namespace {
/// A session left open (the app was killed): samples, no close.
void leaveOpenSession(const QString& path) {
  gimballab::core::session::SessionMeta meta;
  meta.sensor_id = "4bfa";
  meta.protocol = "steps18-pitch";
  meta.created_utc = "2026-12-24T10:00:00.000Z";
  meta.rate_hz = 100.0;
  auto w = gimballab::core::session::SessionWriter::create(path.toStdString(), meta);
  QVERIFY2(w.has_value(), w ? "" : w.error().message.c_str());
  gimballab::core::Recording r;
  r.rate_hz = 100.0;
  for (int i = 0; i < 50; ++i) {
    r.t_s.push_back(i * 0.01);
    r.acc_m_s2.emplace_back(0, 0, 9.81);
    r.gyr_rad_s.emplace_back(0, 0, 0);
  }
  QVERIFY(w->appendSamples(r).has_value());
}
}  // namespace

class TestStartPage : public QObject {
  Q_OBJECT
 private slots:
  void initTestCase() { QStandardPaths::setTestModeEnabled(true); }

  void showsTheResumableSessionRecentFilesAndSensors() {
    QTemporaryDir dir;
    const QString sessions = dir.filePath(QStringLiteral("sessions")), store = dir.filePath(QStringLiteral("store"));
    QDir().mkpath(sessions);
    leaveOpenSession(sessions + QStringLiteral("/4bfa_steps18-pitch.gimbal"));
    // Two sensors: one with its figures beside the calibration (graded), one without.
    const cal::CalibrationStore s(store.toStdString());
    cal::CalibrationInfo info;
    auto a = s.save(info, "6f13", cal::CalTime{std::chrono::seconds{1766570400}});
    auto b = s.save(info, "6f13", cal::CalTime{std::chrono::seconds{1766656800}});
    auto c = s.save(info, "7fad", cal::CalTime{std::chrono::seconds{1766570400}});
    QVERIFY(a && b && c);
    QVERIFY(cal::saveQualityBeside(*b, R"({"grade": "warn", "grade_reasons": []})").has_value());
    const QString recent = dir.filePath(QStringLiteral("walk.csv"));
    QFile f(recent);
    QVERIFY(f.open(QIODevice::WriteOnly));
    f.write("t\n");
    f.close();

    StartPage page;
    page.refresh(sessions, store, {recent});
    QCOMPARE(page.resumePath(), sessions + QStringLiteral("/4bfa_steps18-pitch.gimbal"));
    QVERIFY2(page.resumeText().contains(QStringLiteral("4bfa_steps18-pitch.gimbal")), qPrintable(page.resumeText()));
    QVERIFY(page.resumeText().contains(QStringLiteral("50 samples")));
    QCOMPARE(page.recentList()->count(), 1);
    QCOMPARE(page.recentList()->item(0)->data(Qt::UserRole).toString(), recent);
    QTableWidget* t = page.sensorTable();
    QCOMPARE(t->rowCount(), 2);
    QCOMPARE(t->item(0, 0)->text(), QStringLiteral("6f13"));
    QVERIFY2(t->item(0, 1)->text().startsWith(QStringLiteral("2025-12-25 10-00")), qPrintable(t->item(0, 1)->text()));
    QCOMPARE(t->item(0, 2)->text(), QStringLiteral("warn"));
    QCOMPARE(t->item(0, 3)->text(), QStringLiteral("2"));
    QCOMPARE(t->item(1, 0)->text(), QStringLiteral("7fad"));
    QCOMPARE(t->item(1, 2)->text(), QStringLiteral("not graded"));
    // Signals: the recent file opens, the session resumes.
    QSignalSpy open(&page, &StartPage::openFileRequested), resume(&page, &StartPage::resumeRequested);
    emit page.recentList()->itemActivated(page.recentList()->item(0));
    QCOMPARE(open.count(), 1);
    QCOMPARE(open.first().first().toString(), recent);
    page.findChild<QPushButton*>(QStringLiteral("startResume"))->click();
    QCOMPARE(resume.count(), 1);
    // Nothing to resume, no files, no store.
    page.refresh(dir.filePath(QStringLiteral("none")), dir.filePath(QStringLiteral("nostore")), {});
    QVERIFY(page.resumePath().isEmpty());
    QVERIFY(!page.findChild<QPushButton*>(QStringLiteral("startResume"))->isVisible());
    QCOMPARE(page.sensorTable()->rowCount(), 0);
  }

  void theAppOpensOnItAndItsJobsLeadToTheirPages() {
    gimballab::ui::StartOptions o;
    o.quiet_errors = true;
    MainWindow w(o);
    w.show();
    QCOMPARE(w.tabs()->currentWidget(), static_cast<QWidget*>(w.startPage()));
    QCOMPARE(w.tabs()->tabText(0), QStringLiteral("Start"));
    w.startPage()->jobButton(0)->click();  // calibrate a sensor: the guided session
    QCOMPARE(w.tabs()->tabText(w.tabs()->currentIndex()), QStringLiteral("Guided session"));
    w.tabs()->setCurrentWidget(w.startPage());
    w.startPage()->jobButton(1)->click();  // evaluate filters
    QCOMPARE(w.tabs()->currentWidget(), static_cast<QWidget*>(w.evaluationPage()));
    w.tabs()->setCurrentWidget(w.startPage());
    w.startPage()->jobButton(3)->click();  // teach: the lessons
    QCOMPARE(w.tabs()->tabText(w.tabs()->currentIndex()), QStringLiteral("Lessons"));
    const QByteArray shots = qgetenv("GIMBALLAB_SCREENSHOT_DIR");
    w.tabs()->setCurrentWidget(w.startPage());
    if (!shots.isEmpty()) w.grab().save(QDir(QString::fromLocal8Bit(shots)).filePath(QStringLiteral("start_page.png")));
  }
};

QTEST_MAIN(TestStartPage)
#include "test_start_page.moc"
