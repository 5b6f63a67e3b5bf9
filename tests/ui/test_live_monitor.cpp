// The live monitor page: a simulated source and a UDP device, the plots and the 3D view
// redrawn at most 30 times a second, the device clock's statistics (a 102.4 Hz device behind a
// 100 Hz profile warns), the VQF orientation, and a recording with markers that a session
// reader reads back and that the page offers to open in the replay workspace; a new page
// restores the last source and device profile.
#include <QDir>
#include <QElapsedTimer>
#include <QComboBox>
#include <QFile>
#include <QPushButton>
#include <QSettings>
#include <QSignalSpy>
#include <QStandardPaths>
#include <QTemporaryDir>
#include <QUdpSocket>
#include <QtTest>
#include <cmath>

#include "core/guided/source_factory.hpp"
#include "core/protocols/protocol_simulator.hpp"
#include "core/session/session_reader.hpp"
#include "ui/app_settings.hpp"
#include "ui/live_monitor_page.hpp"

using gimballab::ui::LiveMonitorPage;
namespace core = gimballab::core;

namespace {
void maybeScreenshot(QWidget& w, const QString& name) {
  const QByteArray dir = qgetenv("GIMBALLAB_SCREENSHOT_DIR");
  if (!dir.isEmpty()) w.grab().save(QDir(QString::fromLocal8Bit(dir)).filePath(name));
}
}  // namespace

class TestLiveMonitor : public QObject {
  Q_OBJECT
 private slots:
  // The page remembers its source and profile: in Qt's test folder, emptied before each test.
  void initTestCase() { QStandardPaths::setTestModeEnabled(true); }
  void init() { QSettings().clear(); }

  void simulatorRecordsASessionWithMarkersThatReplays() {
    QTemporaryDir dir;
    QVERIFY(dir.isValid());
    LiveMonitorPage page;
    page.resize(1400, 900);
    page.show();
    page.setSessionDir(dir.filePath(QStringLiteral("monitor")));
    page.setSimulatorSpeed(10.0);  // 10 s of samples per wall second
    QVERIFY(!page.startRecording());  // nothing connected yet: said so
    QVERIFY(page.lastError().contains(QStringLiteral("Connect a source")));
    QVERIFY2(page.connectSource(QStringLiteral("simulator")), qPrintable(page.lastError()));
    QElapsedTimer clock;
    clock.start();
    QTRY_VERIFY_WITH_TIMEOUT(page.samplesReceived() > 1500, 20000);
    QVERIFY(page.startRecording());
    QTRY_VERIFY_WITH_TIMEOUT(page.samplesRecorded() > 500, 20000);
    QVERIFY(page.addMarker(QStringLiteral("first hold")));
    QTRY_VERIFY_WITH_TIMEOUT(page.samplesRecorded() > 1500, 20000);
    QVERIFY(page.addMarker(QStringLiteral("later")));
    QTest::qWait(100);
    maybeScreenshot(page, QStringLiteral("live_monitor.png"));
    const QString path = page.stopRecording();
    const double elapsed_s = static_cast<double>(clock.elapsed()) / 1000.0;
    QVERIFY(!path.isEmpty());
    // The redraws are capped (30 per second) however many chunks came.
    QVERIFY2(page.redraws() <= static_cast<int>(elapsed_s * LiveMonitorPage::kMaxFps) + 3,
             qPrintable(QStringLiteral("%1 redraws in %2 s").arg(page.redraws()).arg(elapsed_s)));
    QVERIFY(page.redraws() > 3);
    // The device clock of the simulator: its nominal rate, no drops, no warning.
    const auto& st = page.statistics();
    QVERIFY2(std::abs(st.measuredRate_hz() - st.nominalRate_hz()) < 0.01, qPrintable(page.statisticsText()));
    QCOMPARE(st.droppedSamples(), std::int64_t{0});
    QVERIFY(!st.rateWarning().has_value());
    // VQF follows the sensor: a unit quaternion.
    QVERIFY(page.orientation().has_value());
    QVERIFY(std::abs(page.orientation()->norm() - 1.0) < 1e-6);
    // The file: closed, every recorded sample, the two markers at increasing times.
    auto reader = core::session::SessionReader::open(path.toStdString());
    QVERIFY2(reader.has_value(), reader ? "" : reader.error().message.c_str());
    QVERIFY(reader->status() == core::session::SessionStatus::kClosed);
    QCOMPARE(reader->sampleCount().value(), page.samplesRecorded());
    std::vector<std::pair<std::string, double>> marks;
    for (const auto& n : reader->notes())
      if (n.t_s) {
        marks.emplace_back(n.text, *n.t_s);
        QVERIFY(n.kind == core::session::NoteKind::kMarker);  // the operator's markers
      }
    QCOMPARE(static_cast<int>(marks.size()), 2);
    QCOMPARE(QString::fromStdString(marks[0].first), QStringLiteral("first hold"));
    QVERIFY(marks[1].second > marks[0].second);
    auto rec = reader->recording();
    QVERIFY(rec.has_value());
    QVERIFY(marks[1].second <= rec->t_s.back() + 1e-9);
    QVERIFY(reader->meta().values.count("measured_rate_hz") == 1);
    // "Open in replay" hands the file over.
    QSignalSpy open(&page, &LiveMonitorPage::openInReplay);
    QPushButton* button = nullptr;
    for (auto* b : page.findChildren<QPushButton*>())
      if (b->text() == QStringLiteral("Open in replay")) button = b;
    QVERIFY(button && button->isEnabled());
    button->click();
    QCOMPARE(open.count(), 1);
    QCOMPARE(open.first().first().toString(), path);
    page.disconnectSource();
    QVERIFY(!page.connected());
  }

  void udpDeviceAtAnotherRateWarnsAndBadSpecsAreNamed() {
    LiveMonitorPage page;
    page.resize(1400, 900);
    page.show();
    QVERIFY(!page.connectSource(QStringLiteral("bluetooth")));
    QVERIFY2(page.lastError().contains(QStringLiteral("bluetooth")), qPrintable(page.lastError()));
    QUdpSocket probe;
    QVERIFY(probe.bind(QHostAddress::LocalHost, 0));
    const quint16 port = probe.localPort();
    probe.close();
    QVERIFY2(page.connectSource(QStringLiteral("udp:%1").arg(port)), qPrintable(page.lastError()));
    QUdpSocket sender;
    // 6 s of a device at 102.4 Hz (g, deg/s), 2 samples lost.
    for (int b = 0; b < 614; b += 20) {
      QByteArray lines;
      for (int i = b; i < b + 20 && i < 614; ++i) {
        if (i == 300 || i == 301) continue;
        lines += QByteArray::number(i * 1000.0 / 102.4, 'f', 3) + ",0,0,1,0,0,5\n";
      }
      sender.writeDatagram(lines, QHostAddress::LocalHost, port);
      QTest::qWait(2);
    }
    QTRY_VERIFY_WITH_TIMEOUT(page.samplesReceived() == 612, 5000);
    const auto& st = page.statistics();
    QVERIFY2(std::abs(st.measuredRate_hz() - 102.4) < 0.01, qPrintable(page.statisticsText()));
    QCOMPARE(st.droppedSamples(), std::int64_t{2});
    QVERIFY(st.rateWarning().has_value());
    QTest::qWait(80);
    maybeScreenshot(page, QStringLiteral("live_monitor_udp_warning.png"));
  }

  void aNewPageRestoresTheLastSourceAndProfileButNotAGoneProfile() {
    const auto profiles = core::guided::listDeviceProfiles();
    QString profile;
    for (const auto& e : profiles)
      if (e.problem.empty()) profile = QString::fromStdString(e.path);
    QVERIFY2(!profile.isEmpty(), "no bundled device profile (GIMBALLAB_RESOURCES)");
    const auto combos = [](LiveMonitorPage& p) {
      QComboBox *spec = nullptr, *prof = nullptr;
      for (auto* cb : p.findChildren<QComboBox*>()) (cb->isEditable() ? spec : prof) = cb;
      return std::pair{spec, prof};
    };
    QUdpSocket probe;
    QVERIFY(probe.bind(QHostAddress::LocalHost, 0));
    const QString spec = QStringLiteral("udp:%1").arg(probe.localPort());
    probe.close();
    {
      LiveMonitorPage fresh;
      auto [s, p] = combos(fresh);
      QVERIFY(s && p);
      QCOMPARE(s->currentText(), QStringLiteral("simulator"));  // nothing remembered yet
      QCOMPARE(p->currentData().toString(), QString());
      const int i = p->findData(profile);
      QVERIFY(i > 0);
      p->setCurrentIndex(i);
      QVERIFY2(fresh.connectSource(spec), qPrintable(fresh.lastError()));
      fresh.disconnectSource();
    }
    {
      LiveMonitorPage again;
      auto [s, p] = combos(again);
      QCOMPARE(s->currentText(), spec);
      QCOMPARE(p->currentData().toString(), profile);
    }
    // A remembered profile whose file is gone leaves the generic one.
    QTemporaryDir dir;
    const QString gone = dir.filePath(QStringLiteral("gone.json"));
    QVERIFY(!QFile::exists(gone));
    gimballab::ui::settings::setPageValue(QStringLiteral("monitor"), QStringLiteral("profile"), gone);
    LiveMonitorPage third;
    auto [s, p] = combos(third);
    QCOMPARE(s->currentText(), spec);
    QCOMPARE(p->currentData().toString(), QString());
  }
};

QTEST_MAIN(TestLiveMonitor)
#include "test_live_monitor.moc"
