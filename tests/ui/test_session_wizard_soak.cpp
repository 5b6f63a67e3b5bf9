// The short soak of the suite (the long one is tests/bench/bench_soak): a 1 kHz device sending
// device lines over UDP into the wizard on the ferraris-gimbal protocol, 40 s of data at 10 times
// real time. Every sample sent is stored in the session and none is missing by its time stamp;
// the protocol keeps running (no early end) and the live views got the data.
#include <QtTest>

#include "../bench/bench_soak_driver.hpp"
#include "widgets/vtk_gl_widget.hpp"

class TestSessionWizardSoak : public QObject {
  Q_OBJECT
 private slots:
  void initTestCase() { QStandardPaths::setTestModeEnabled(true); }

  void oneKilohertzOverUdpLosesNoSample() {
    gimballab::soak::SoakOptions o;
    o.data_s = 40.0;
    o.speed = 10.0;
    o.warmup_s = 10.0;
    const auto r = gimballab::soak::runSoak(o);
    QVERIFY2(r.error.empty(), r.error.c_str());
    QCOMPARE(r.sent, std::size_t{40000});
    QCOMPARE(r.stored, r.sent);
    QCOMPARE(r.missing, std::int64_t{0});
    QVERIFY(!r.finishedEarly);
    QVERIFY(!r.latency_ms.empty());
    qInfo("short soak: %.2f cores at 10 kHz of samples, latency p50 %.2f p99 %.2f ms, %.1f bytes/sample",
          r.cores(), r.latencyPercentile(50), r.latencyPercentile(99), r.bytesPerSample());
  }
};

int main(int argc, char** argv) {
  gimballab::widgets::VtkGlWidget::setDefaultSurfaceFormat();
  QApplication app(argc, argv);
  TestSessionWizardSoak t;
  return QTest::qExec(&t, argc, argv);
}

#include "test_session_wizard_soak.moc"
