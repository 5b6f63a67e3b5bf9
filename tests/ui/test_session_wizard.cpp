// The guided-session wizard's pages over a running GuidedSession (whose logic is tested
// without a window in tests/core/guided): whole protocols with the simulated operator, a
// Ferraris calibration against the simulated sensor's known errors, an evaluation on an ideal
// IMU, an interrupted session resumed where it stopped, live devices over UDP and a serial
// port, the hand-driven dials, and a sensor that records internally.
#include "core/protocols/session_engine.hpp"  // before Qt: a member is named like `emit`
//
#include "ui/session_wizard.hpp"

#include <QDir>
#include <QFileInfo>
#include <QLabel>
#include <QMessageBox>
#include <QPushButton>
#include <QStandardPaths>
#include <QTableWidget>
#include <QTemporaryDir>
#include <QUdpSocket>
#include <QtTest>

#include "core/io/nilspod_ble_transport.hpp"
#include "core/io/recording_csv.hpp"
#include "core/protocols/protocol_simulator.hpp"
#include "core/protocols/simulated_stream.hpp"
#include "core/session/session_reader.hpp"
#include "core/session/session_scan.hpp"
#include "widgets/dial_control.hpp"
#include "pty_pair.hpp"

using gimballab::ui::SessionWizard;
using SourceKind = gimballab::core::guided::SourceKind;
namespace core = gimballab::core;
namespace ses = gimballab::core::session;
namespace proto = gimballab::core::protocols;

namespace {
void maybeScreenshot(QWidget& w, const QString& name) {
  const QByteArray dir = qgetenv("GIMBALLAB_SCREENSHOT_DIR");
  if (!dir.isEmpty()) w.grab().save(QDir(QString::fromLocal8Bit(dir)).filePath(name));
}

/// A sensor with known accelerometer and gyroscope errors, no noise.
gimballab::core::gimbal::SimulationParams biasedSensor() {
  gimballab::core::gimbal::SimulationParams sp;
  sp.imu.b_a = Eigen::Vector3d(0.21, -0.14, 0.09);
  sp.imu.K_a = Eigen::Vector3d(1.012, 0.991, 1.004).asDiagonal();
  sp.imu.b_g = Eigen::Vector3d(0.4, -0.25, 0.15);
  sp.sensor_id = "s1";
  return sp;
}

std::size_t totalSamples(const std::string& protocol, const gimballab::core::gimbal::SimulationParams& sp, int reps) {
  const auto p = proto::findProtocol(protocol);
  if (!p) return 0;
  const auto s = proto::SimulatedStream::autoOperator(*p, sp, {}, reps);
  return s ? s->totalSamples() : 0;
}

/// The operator of a session without live data, on a test clock: for the steps
/// [from, to) of `sim`, presses Space 0.5 s after a hold began (the countdown then runs out on
/// the clock) and 0.6 s after a turn ended. `clock0` is the computer-clock time of the
/// simulated recording's first sample.
void operateSteps(SessionWizard& w, const proto::ProtocolSimulation& sim, const proto::Protocol& p, double clock0,
                  double& clock, std::size_t from, std::size_t to) {
  for (std::size_t i = from; i < to && i < sim.spans.size(); ++i) {
    const auto& span = sim.spans[i];
    const auto& ps = p.steps[span.step];
    if (ps.kind == proto::StepKind::Static) {
      clock = clock0 + span.t0_s + 0.5;
      QTest::keyClick(&w, Qt::Key_Space);
      clock += ps.hold_s * 0.5;
      w.pollClock();
      clock += ps.hold_s * 0.5 + 0.05;
      w.pollClock();
    } else {
      clock = clock0 + span.t1_s + 0.6;
      QTest::keyClick(&w, Qt::Key_Space);
    }
  }
}

/// Samples [b, e) as the documented device lines `t_ms,ax,ay,az,gx,gy,gz` in the generic
/// profile's units (g, deg/s).
QByteArray deviceLines(const core::Recording& rec, std::size_t b, std::size_t e) {
  QByteArray out;
  for (std::size_t i = b; i < e && i < rec.n(); ++i) {
    out += QByteArray::number(rec.t_s[i] * 1000.0, 'f', 3);
    for (int c = 0; c < 3; ++c) out += ',' + QByteArray::number(rec.acc_m_s2[i][c] / 9.81, 'f', 7);
    for (int c = 0; c < 3; ++c) out += ',' + QByteArray::number(rec.gyr_rad_s[i][c] * 180.0 / M_PI, 'f', 6);
    out += '\n';
  }
  return out;
}

using Pty = gimballab::test::PtyPair;

/// A transport that forwards to a simulated NilsPod the test keeps (the session owns the
/// transport it gets from the factory).
class SharedFake final : public gimballab::core::io::nilspod_ble::Transport {
 public:
  using Fake = gimballab::core::io::nilspod_ble::FakePeripheral;
  explicit SharedFake(std::shared_ptr<Fake> p) : m_p(std::move(p)) {}
  core::Result<std::vector<gimballab::core::io::nilspod_ble::Advertisement>> scan(double t) override {
    return m_p->scan(t);
  }
  core::Result<void> connect(const std::string& a, double t) override { return m_p->connect(a, t); }
  std::vector<std::string> services() const override { return m_p->services(); }
  core::Result<gimballab::core::io::nilspod_ble::Bytes> read(std::string_view s, std::string_view c,
                                                              double t) override {
    return m_p->read(s, c, t);
  }
  core::Result<void> write(std::string_view s, std::string_view c,
                           const gimballab::core::io::nilspod_ble::Bytes& v) override {
    return m_p->write(s, c, v);
  }
  core::Result<void> subscribe(std::string_view s, std::string_view c) override { return m_p->subscribe(s, c); }
  core::Result<std::vector<gimballab::core::io::nilspod_ble::Notification>> wait(double t) override {
    return m_p->wait(t);
  }
  void disconnect() override { m_p->disconnect(); }
  bool connected() const override { return m_p->connected(); }

 private:
  std::shared_ptr<Fake> m_p;
};

void prepare(SessionWizard& w, const QTemporaryDir& dir) {
  w.setSessionDir(dir.filePath(QStringLiteral("sessions")));
  w.setCalibrationStoreRoot(dir.filePath(QStringLiteral("store")));
  w.setSensorId(QStringLiteral("NilsPodX-6F13"));  // a real NilsPod name, with a hyphen
  w.setOperatorName(QStringLiteral("tester"));
  w.setResumePrompt(false);
  w.resize(1500, 950);
  w.show();
}
}  // namespace

class TestSessionWizard : public QObject {
  Q_OBJECT

  /// A whole Ferraris session from a live device (UDP on 127.0.0.1 or a serial port through a
  /// pseudo-terminal) sending the documented lines faster than real time, with a malformed
  /// line and a 1.5 s silence in the middle: the wizard pauses, continues when data returns,
  /// and the calibration recovers the sensor.
  void ferrarisFromADevice(bool serial) {
    QTemporaryDir dir;
    QVERIFY(dir.isValid());
    auto sp = biasedSensor();
    sp.rate_hz = 100.0;  // the generic device profile's rate
    const auto p = proto::findProtocol("ferraris-gimbal");
    QVERIFY(p.has_value());
    const auto sim = proto::simulateProtocol(*p, sp);
    SessionWizard w;
    prepare(w, dir);
    QVERIFY(w.setProtocol(QStringLiteral("ferraris-gimbal")));
    w.setRepetitions(1);
    Pty pty;
    quint16 port = 0;
    if (serial) {
      QVERIFY2(pty.master >= 0, "posix_openpt failed");
      QVERIFY(w.setSourceSpec(QStringLiteral("serial:") + pty.slavePath));
    } else {
      QUdpSocket probe;  // a free port
      QVERIFY(probe.bind(QHostAddress::LocalHost, 0));
      port = probe.localPort();
      probe.close();
      QVERIFY(w.setSourceSpec(QStringLiteral("udp:%1").arg(port)));
    }
    QSignalSpy messages(&w, &SessionWizard::message);
    QSignalSpy done(&w, &SessionWizard::finished);
    QVERIFY2(w.start(), qPrintable(w.lastError()));
    QUdpSocket sender;
    const auto send = [&](const QByteArray& bytes) {
      if (serial) return pty.write(bytes);
      return sender.writeDatagram(bytes, QHostAddress::LocalHost, port) == bytes.size();
    };
    const std::size_t n = sim.recording.n(), per = 40;
    const std::size_t gapAt = n * 3 / 10 / per * per, badAt = n / 5 / per * per;
    for (std::size_t b = 0; b < n && done.count() == 0; b += per) {
      QByteArray lines = deviceLines(sim.recording, b, b + per);
      if (b == badAt) lines += "12.5,not,a,sample\n";
      QVERIFY(send(lines));
      QTest::qWait(b == gapAt ? 1500 : 5);
    }
    QTRY_COMPARE_WITH_TIMEOUT(done.count(), 1, 20000);
    QVERIFY2(done.first().first().toBool(), qPrintable(w.lastError()));
    const auto said = [&](const QString& what) {
      for (const auto& m : messages)
        if (m.first().toString().contains(what)) return true;
      return false;
    };
    QVERIFY(said(QStringLiteral("not,a,sample")));       // the malformed line, quoted
    QVERIFY(said(QStringLiteral("paused until data returns")));
    const auto& c = w.calibrationResult()->info;
    for (int i = 0; i < 3; ++i) {
      QVERIFY2(std::abs(c.b_a[i] - sp.imu.b_a[i]) < 0.01, qPrintable(QStringLiteral("b_a[%1] = %2").arg(i).arg(c.b_a[i])));
      QVERIFY2(std::abs(c.K_a(i, i) - sp.imu.K_a(i, i)) < 1e-3, qPrintable(QStringLiteral("K_a[%1] = %2").arg(i).arg(c.K_a(i, i))));
      QVERIFY2(std::abs(c.b_g[i] - sp.imu.b_g[i]) < 0.05, qPrintable(QStringLiteral("b_g[%1] = %2").arg(i).arg(c.b_g[i])));
      QVERIFY2(std::abs(c.K_g(i, i) - 1.0) < 5e-3, qPrintable(QStringLiteral("K_g[%1] = %2").arg(i).arg(c.K_g(i, i))));
    }
    auto reader = ses::SessionReader::open(w.sessionPath().toStdString());
    QVERIFY(reader.has_value());
    QVERIFY(reader->status() == ses::SessionStatus::kClosed);
    QVERIFY(reader->sampleCount().value() > n / 2);
  }

 private slots:
  void initTestCase() {
    QStandardPaths::setTestModeEnabled(true);
  }

  void ferrarisCalibrationMatchesTheSimulatedSensor() {
    QTemporaryDir dir;
    QVERIFY(dir.isValid());
    SessionWizard w;
    prepare(w, dir);
    QVERIFY(w.setProtocol(QStringLiteral("ferraris-gimbal")));
    w.setRepetitions(1);
    const auto sp = biasedSensor();
    w.setSimulation(sp);
    w.setSource(SourceKind::Simulator, 50.0);
    QSignalSpy done(&w, &SessionWizard::finished);
    QVERIFY2(w.start(), qPrintable(w.lastError()));
    // The step view while a hold runs, for the screenshot.
    // (A hold from step 5 on; generous timeout for sanitizer builds, where chunks are slow.)
    QTRY_VERIFY_WITH_TIMEOUT(w.engine()->progress().step >= 4 && !w.engine()->finished() &&
                                 w.engine()->progress().status == proto::EngineStepStatus::Settling,
                             90000);
    // The live estimate beside the target: during a hold its up axis is the step's (read
    // before any further samples arrive).
    {
      w.flushLiveViews();  // the views take the samples once per frame
      const auto pr = w.engine()->progress();
      const auto& st = w.engine()->protocol().steps[pr.step];
      QVERIFY(w.liveEstimate().has_value());
      const Eigen::Vector3d upEst = w.liveEstimate()->conjugate() * Eigen::Vector3d::UnitZ();
      const Eigen::Vector3d upExp = st.expected_q_ES.conjugate() * Eigen::Vector3d::UnitZ();
      const double off = std::acos(std::clamp(upEst.dot(upExp), -1.0, 1.0)) * 180.0 / M_PI;
      QVERIFY2(off < 3.0, qPrintable(QStringLiteral("live estimate %1 deg from step %2's pose").arg(off).arg(pr.step)));
    }
    QTest::qWait(50);  // queued replots of the live plots
    maybeScreenshot(w, QStringLiteral("session_wizard_step.png"));
    QTRY_COMPARE_WITH_TIMEOUT(done.count(), 1, 60000);
    QVERIFY2(done.first().first().toBool(), qPrintable(w.lastError()));
    maybeScreenshot(w, QStringLiteral("session_wizard_calibration.png"));

    // The calibration against the truth.
    QVERIFY(w.calibrationResult() != nullptr);
    const auto& c = w.calibrationResult()->info;
    for (int i = 0; i < 3; ++i) {
      QVERIFY2(std::abs(c.b_a[i] - sp.imu.b_a[i]) < 0.01, qPrintable(QStringLiteral("b_a[%1] = %2").arg(i).arg(c.b_a[i])));
      QVERIFY2(std::abs(c.K_a(i, i) - sp.imu.K_a(i, i)) < 1e-3, qPrintable(QStringLiteral("K_a[%1] = %2").arg(i).arg(c.K_a(i, i))));
    }
    QVERIFY(QFileInfo::exists(w.savedCalibrationPath()));
    QVERIFY(w.savedCalibrationPath().startsWith(dir.filePath(QStringLiteral("store"))));
    // The sensor id with a hyphen names its store folder (in lower case).
    QVERIFY2(w.savedCalibrationPath().contains(QStringLiteral("/nilspodx-6f13/")), qPrintable(w.savedCalibrationPath()));

    // The session file: every sample, the step log, the calibration; closed.
    auto reader = ses::SessionReader::open(w.sessionPath().toStdString());
    QVERIFY2(reader.has_value(), reader ? "" : reader.error().message.c_str());
    QVERIFY(reader->status() == ses::SessionStatus::kClosed);
    // Every sample that arrived is in the file (the source stops once the last step is done).
    QCOMPARE(reader->sampleCount().value(), w.engine()->samplesSeen());
    QVERIFY(w.engine()->samplesSeen() <= totalSamples("ferraris-gimbal", sp, 1));
    const auto& p = w.engine()->protocol();
    std::size_t doneSteps = 0;
    for (const auto& s : reader->steps())
      if (s.status == ses::StepStatus::kDone) ++doneSteps;
    QVERIFY(doneSteps >= p.steps.size());
    bool hasCal = false;
    for (const auto& r : reader->results()) hasCal = hasCal || (r.kind == "calibration" && r.json.find("b_a") != std::string::npos);
    QVERIFY(hasCal);
  }

  void steps18EvaluationOnAnIdealImu() {
    QTemporaryDir dir;
    QVERIFY(dir.isValid());
    SessionWizard w;
    prepare(w, dir);
    QVERIFY(w.setProtocol(QStringLiteral("steps18-pitch")));
    w.setRepetitions(2);
    w.setSimulation({});
    w.setSource(SourceKind::Simulator, 100.0);
    QSignalSpy done(&w, &SessionWizard::finished);
    QVERIFY2(w.start(), qPrintable(w.lastError()));
    QTRY_VERIFY_WITH_TIMEOUT(w.engine()->progress().repetition == 1, 40000);  // "repetition 2 of 2"
    QTRY_COMPARE_WITH_TIMEOUT(done.count(), 1, 60000);
    QVERIFY2(done.first().first().toBool(), qPrintable(w.lastError()));
    maybeScreenshot(w, QStringLiteral("session_wizard_evaluation.png"));
    QVERIFY(w.evaluationResult() != nullptr);
    const auto& r = *w.evaluationResult();
    QCOMPARE(static_cast<int>(r.table.size()), 3);  // gyro, madgwick, mahony
    QCOMPARE(w.resultTable()->rowCount(), 3);
    for (const auto& row : r.table) {
      QCOMPARE(row.n_repetitions, 2);
      if (row.filter == "gyro")
        QVERIFY2(row.angle.max_abs_deg < 0.05, qPrintable(QString::number(row.angle.max_abs_deg)));
      if (row.filter == "madgwick")
        QVERIFY2(row.pitch.rmse_mean_deg < 0.05, qPrintable(QString::number(row.pitch.rmse_mean_deg)));
    }
    auto reader = ses::SessionReader::open(w.sessionPath().toStdString());
    QVERIFY(reader.has_value());
    // Every sample that arrived is in the file (the source stops once the last step is done).
    QCOMPARE(reader->sampleCount().value(), w.engine()->samplesSeen());
    QVERIFY(w.engine()->samplesSeen() <= totalSamples("steps18-pitch", {}, 2));
    QVERIFY(!reader->steps().empty());
    bool hasEval = false;
    for (const auto& res : reader->results()) hasEval = hasEval || res.kind == "evaluation";
    QVERIFY(hasEval);
  }

  void interruptedSessionResumesWhereItStopped() {
    QTemporaryDir dir;
    QVERIFY(dir.isValid());
    const auto sp = biasedSensor();
    QString path;
    std::size_t stoppedAt = 0;
    {
      SessionWizard w;
      prepare(w, dir);
      QVERIFY(w.setProtocol(QStringLiteral("ferraris-gimbal")));
      w.setRepetitions(1);
      w.setSimulation(sp);
      w.setSource(SourceKind::Simulator, 50.0);
      QVERIFY2(w.start(), qPrintable(w.lastError()));
      QTRY_VERIFY_WITH_TIMEOUT(w.engine()->progress().step >= 4, 30000);
      stoppedAt = w.engine()->progress().step;
      path = w.sessionPath();
    }  // the wizard goes away without finishing, as if the app had died: the session stays open
    SessionWizard w2;
    prepare(w2, dir);
    w2.setSimulation(sp);
    QSignalSpy done(&w2, &SessionWizard::finished);
    QCOMPARE(w2.offerResume(false), path);
    QVERIFY2(w2.lastError().isEmpty(), qPrintable(w2.lastError()));
    QVERIFY(w2.engine()->progress().step >= stoppedAt);
    QTRY_COMPARE_WITH_TIMEOUT(done.count(), 1, 60000);
    QVERIFY2(done.first().first().toBool(), qPrintable(w2.lastError()));
    const auto& c = w2.calibrationResult()->info;
    for (int i = 0; i < 3; ++i) QVERIFY(std::abs(c.b_a[i] - sp.imu.b_a[i]) < 0.01);
    auto reader = ses::SessionReader::open(path.toStdString());
    QVERIFY(reader.has_value());
    QVERIFY(reader->status() == ses::SessionStatus::kClosed);
    // The stored samples of both parts, and no more than the simulated operator produced.
    QCOMPARE(reader->sampleCount().value(), w2.engine()->samplesSeen());
    QVERIFY(w2.engine()->samplesSeen() <= totalSamples("ferraris-gimbal", sp, 1));
    auto rec = reader->recording();
    QVERIFY(rec.has_value());
    for (std::size_t i = 1; i < rec->n(); ++i) QVERIFY(rec->t_s[i] > rec->t_s[i - 1]);
  }

  // Every bundled protocol, from the setup page to a saved result, with the simulated operator.
  void everyBundledProtocolEndsWithASavedResult() {
    const auto all = proto::loadAllProtocols();
    QVERIFY(all.size() >= 9);
    for (const auto& p : all) {
      QTemporaryDir dir;
      QVERIFY(dir.isValid());
      SessionWizard w;
      prepare(w, dir);
      QVERIFY(w.setProtocol(QString::fromStdString(p.name)));
      w.setRepetitions(1);
      w.setSimulation({});
      w.setSource(SourceKind::Simulator, 400.0);
      QSignalSpy done(&w, &SessionWizard::finished);
      if (p.name == "steps18-pitch") maybeScreenshot(w, QStringLiteral("session_wizard_setup.png"));
      QVERIFY2(w.start(), qPrintable(w.lastError()));
      QTRY_COMPARE_WITH_TIMEOUT(done.count(), 1, 120000);
      QVERIFY2(done.first().first().toBool(), qPrintable(QString::fromStdString(p.name) + ": " + w.lastError()));
      maybeScreenshot(w, QStringLiteral("session_wizard_result_%1.png").arg(QString::fromStdString(p.name)));
      auto reader = ses::SessionReader::open(w.sessionPath().toStdString());
      QVERIFY(reader.has_value());
      QVERIFY(reader->status() == ses::SessionStatus::kClosed);
      QVERIFY2(!reader->results().empty(), p.name.c_str());
      if (p.method == "ferraris") {
        QVERIFY2(QFileInfo::exists(w.savedCalibrationPath()), p.name.c_str());
        // Ideal sensor: the calibration is the identity.
        const auto& c = w.calibrationResult()->info;
        QVERIFY2((c.K_a - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < 2e-3, p.name.c_str());
        QVERIFY2(c.b_a.norm() < 0.01, p.name.c_str());
      } else if (p.method == "noise" || p.method == "gimbal-identify") {
        // The noise figures (one row per channel) or the gimbal model (one row per error key),
        // stored in the session under their kind.
        const std::string kind = p.method == "noise" ? "noise" : "gimbal";
        QVERIFY2(std::any_of(reader->results().begin(), reader->results().end(),
                             [&](const auto& r) { return r.kind == kind; }),
                 p.name.c_str());
        QVERIFY2(w.resultTable()->rowCount() == (p.method == "noise" ? 6 : 14), p.name.c_str());
      } else {
        QVERIFY2(w.evaluationResult() != nullptr, p.name.c_str());
        const auto& r = *w.evaluationResult();
        if (p.method == "construction-z")
          QVERIFY2(!r.z_turns.empty() && std::abs(r.z_turns.front().inner_mean_g - 1.0) < 0.01 &&
                       r.z_turns.front().inner_std_g < 0.005,
                   p.name.c_str());
        else if (p.method == "construction-y")
          QVERIFY2(!r.y_axis.empty() && r.y_axis.front().max_abs_qx < 0.01, p.name.c_str());
        else
          QVERIFY2(!r.table.empty(), p.name.c_str());
        QVERIFY2(w.resultTable()->rowCount() > 0, p.name.c_str());
      }
    }
  }

  void udpDeviceRunsAFerrarisSession() { ferrarisFromADevice(false); }
  void serialDeviceRunsAFerrarisSession() { ferrarisFromADevice(true); }

  // The simulator driven by hand through the dials: the wrong pose is named with the dial that
  // is probably off, a hold restarts on R, a step is skipped with a reason.
  void handDrivenDialsWrongPoseRedoAndSkip() {
    QTemporaryDir dir;
    QVERIFY(dir.isValid());
    SessionWizard w;
    prepare(w, dir);
    QVERIFY(w.setProtocol(QStringLiteral("ferraris-gimbal")));
    w.setRepetitions(1);
    w.setSimulation(biasedSensor());
    w.setSource(SourceKind::SimulatorManual);
    QSignalSpy messages(&w, &SessionWizard::message);
    QVERIFY2(w.start(), qPrintable(w.lastError()));
    const auto& st0 = w.engine()->protocol().steps[0];
    // Outer right, inner a quarter turn off.
    w.manualDial(0)->setValue(st0.dials.bearing_deg);
    w.manualDial(1)->setValue(st0.dials.outer_deg);
    w.manualDial(2)->setValue(st0.dials.inner_deg + 90.0);
    const auto saidInnerIsOff = [&] {
      for (const auto& m : messages)
        if (m.first().toString().contains(QStringLiteral("inner dial is probably"))) return true;
      return false;
    };
    QTRY_VERIFY_WITH_TIMEOUT(saidInnerIsOff(), 20000);
    QCOMPARE(w.engine()->progress().step, std::size_t{0});
    maybeScreenshot(w, QStringLiteral("session_wizard_wrong_pose.png"));
    w.manualDial(2)->setValue(st0.dials.inner_deg);
    QTRY_VERIFY_WITH_TIMEOUT(w.engine()->progress().status == proto::EngineStepStatus::Settling, 20000);
    QTest::qWait(1500);
    const double heldBefore = w.engine()->progress().held_s;
    QVERIFY(heldBefore > 1.0);
    QTest::keyClick(&w, Qt::Key_R);  // redo: the countdown starts over
    QVERIFY(w.engine()->progress().held_s < heldBefore);
    bool redoMarker = false;
    for (const auto& m : w.engine()->markers()) redoMarker = redoMarker || (m.step == 0 && m.status == proto::EngineStepStatus::Redo);
    QVERIFY(redoMarker);
    QTRY_VERIFY_WITH_TIMEOUT(w.engine()->progress().step == 1, 30000);  // held again, done, next step
    QVERIFY(!w.skip(QString()));  // a reason is required
    QVERIFY(w.skip(QStringLiteral("bolt stuck")));
    QCOMPARE(w.engine()->progress().step, std::size_t{2});
    const auto* skipped = w.engine()->marker(1, 0);
    QVERIFY(skipped && skipped->status == proto::EngineStepStatus::Skipped);
    QCOMPARE(QString::fromStdString(skipped->note), QStringLiteral("bolt stuck"));
    // The step log in the session file has the skip with its reason.
    auto reader = ses::SessionReader::open(w.sessionPath().toStdString());
    QVERIFY(reader.has_value());
    bool logged = false;
    for (const auto& r : reader->steps())
      logged = logged || (r.status == ses::StepStatus::kSkipped && r.note.find("bolt stuck") != std::string::npos);
    QVERIFY(logged);
  }

  // "Sensor records internally": the operator confirms the steps (no live data), the app is
  // killed half-way and resumed, then the sensor's file (clock 3.2 s off) is imported.
  void sensorRecordsInternallyThenItsFileIsAligned() {
    QTemporaryDir dir;
    QVERIFY(dir.isValid());
    const auto p = proto::findProtocol("ferraris-gimbal");
    QVERIFY(p.has_value());
    const auto sp = biasedSensor();
    const auto sim = proto::simulateProtocol(*p, sp);
    const double clock0 = 1.9e9 + 0.25;
    double clock = clock0;
    QString path;
    const std::size_t half = sim.spans.size() / 2;
    {
      SessionWizard w;
      prepare(w, dir);
      w.setClock([&clock] { return clock; });
      QVERIFY(w.setProtocol(QStringLiteral("ferraris-gimbal")));
      w.setRepetitions(1);
      w.setSource(SourceKind::Internal);
      QVERIFY2(w.start(), qPrintable(w.lastError()));
      QVERIFY(w.timedLog() != nullptr);
      // A hold in progress, for the screenshot.
      clock = clock0 + sim.spans[0].t0_s + 0.5;
      QTest::keyClick(&w, Qt::Key_Space);
      QVERIFY(w.timedLog()->holding());
      clock += 2.0;
      w.pollClock();
      maybeScreenshot(w, QStringLiteral("session_wizard_internal_step.png"));
      QTest::keyClick(&w, Qt::Key_R);  // redo: the attempt is discarded
      QVERIFY(!w.timedLog()->holding());
      QCOMPARE(w.timedLog()->step(), std::size_t{0});
      operateSteps(w, sim, *p, clock0, clock, 0, half);
      QCOMPARE(w.timedLog()->step(), half);
      path = w.sessionPath();
    }  // gone without finishing: the session stays open
    SessionWizard w;
    prepare(w, dir);
    w.setClock([&clock] { return clock; });
    QSignalSpy done(&w, &SessionWizard::finished);
    QCOMPARE(w.offerResume(false), path);
    QVERIFY2(w.lastError().isEmpty(), qPrintable(w.lastError()));
    QVERIFY(w.timedLog() != nullptr);
    QCOMPARE(w.timedLog()->step(), half);
    operateSteps(w, sim, *p, clock0, clock, half, sim.spans.size());
    QVERIFY(w.timedLog()->finished());
    QCOMPARE(w.timedLog()->steps().size(), sim.spans.size());

    // A file that is not a recording is refused by name; nothing is computed.
    const QString junk = dir.filePath(QStringLiteral("notes.txt"));
    {
      QFile f(junk);
      QVERIFY(f.open(QIODevice::WriteOnly));
      f.write("this is not a recording\n");
    }
    w.importRecording(junk);  // read on a worker thread
    QTRY_VERIFY_WITH_TIMEOUT(w.lastError().contains(QStringLiteral("notes.txt")), 10000);
    QCOMPARE(done.count(), 0);

    // The sensor's own file: its clock says it started 3.2 s later than it did.
    core::Recording rec = sim.recording;
    rec.true_q_ES.clear();
    rec.first_sample_unix_s = clock0 + 3.2;
    const QString csv = dir.filePath(QStringLiteral("sensor.csv"));
    QVERIFY(core::io::writeRecordingCsv(rec, csv.toStdString()).has_value());
    QVERIFY2(w.importRecording(csv), qPrintable(w.lastError()));
    QTRY_COMPARE_WITH_TIMEOUT(done.count(), 1, 20000);
    QVERIFY2(done.first().first().toBool(), qPrintable(w.lastError()));
    maybeScreenshot(w, QStringLiteral("session_wizard_internal_result.png"));
    QVERIFY(w.alignment().has_value());
    QVERIFY2(std::abs(w.alignment()->correction_s - 3.2) < 0.25,
             qPrintable(QStringLiteral("clock correction %1 s").arg(w.alignment()->correction_s)));
    QCOMPARE(w.alignment()->unrefined, std::size_t{0});
    const auto& c = w.calibrationResult()->info;
    for (int i = 0; i < 3; ++i) {
      QVERIFY2(std::abs(c.b_a[i] - sp.imu.b_a[i]) < 0.01, qPrintable(QStringLiteral("b_a[%1] = %2").arg(i).arg(c.b_a[i])));
      QVERIFY2(std::abs(c.K_a(i, i) - sp.imu.K_a(i, i)) < 1e-3, qPrintable(QStringLiteral("K_a[%1] = %2").arg(i).arg(c.K_a(i, i))));
      QVERIFY2(std::abs(c.b_g[i] - sp.imu.b_g[i]) < 0.05,
               qPrintable(QStringLiteral("b_g[%1] = %2 deg/s").arg(i).arg(c.b_g[i])));
    }
    QVERIFY(QFileInfo::exists(w.savedCalibrationPath()));
    auto reader = ses::SessionReader::open(path.toStdString());
    QVERIFY(reader.has_value());
    QVERIFY(reader->status() == ses::SessionStatus::kClosed);
    QCOMPARE(reader->sampleCount().value(), rec.n());
    std::size_t aligned = 0;
    for (const auto& s : reader->steps())
      if (s.start_sample) ++aligned;
    QCOMPARE(aligned, sim.spans.size());
    bool hasCal = false;
    for (const auto& r : reader->results()) hasCal = hasCal || r.kind == "calibration";
    QVERIFY(hasCal);
  }

  // "Sensor records internally" over Bluetooth (the simulated NilsPod): the status line says
  // whether the sensor logs, also once its link is lost; Cancel asks first, saying what is kept,
  // then stops the sensor's recording and leaves the session file resumable.
  void internalBluetoothLoggingLineAndCancel() {
    namespace ble = core::io::nilspod_ble;
    ble::FakePeripheral::Options o;
    o.samples.t_s = {0.0};
    o.samples.acc_m_s2 = {{0.0, 0.0, 9.81}};
    o.samples.gyr_rad_s = {{0.0, 0.0, 0.0}};
    const QString address = QString::fromStdString(o.address);
    auto fake = std::make_shared<ble::FakePeripheral>(o);
    ble::setTransportFactory([fake] { return std::make_unique<SharedFake>(fake); });
    struct Unregister {
      ~Unregister() { ble::setTransportFactory({}); }
    } unregister;
    QTemporaryDir dir;
    QVERIFY(dir.isValid());
    double clock = 1.9e9;
    SessionWizard w;
    prepare(w, dir);
    w.setClock([&clock] { return clock; });
    QVERIFY(w.setProtocol(QStringLiteral("ferraris-gimbal")));
    w.setRepetitions(1);
    QVERIFY(w.setSourceSpec(QStringLiteral("internal:ble:") + address));
    QVERIFY2(w.start(), qPrintable(w.lastError()));
    QVERIFY(fake->state() == ble::OperationState::Logging);
    auto* line = w.findChild<QLabel*>(QStringLiteral("sensorLoggingLine"));
    auto* cancel = w.findChild<QPushButton*>(QStringLiteral("cancelSession"));
    QVERIFY(line && cancel);
    QVERIFY(line->isVisible() && cancel->isVisible());
    QCOMPARE(line->text(), w.sensorLoggingText());
    QVERIFY2(line->text().startsWith(QStringLiteral("Sensor logging: on")), qPrintable(line->text()));
    QVERIFY(line->text().contains(address + QStringLiteral(" records to its flash")));
    QTest::keyClick(&w, Qt::Key_Space);  // the first hold begins
    clock += 2.0;
    w.pollClock();
    maybeScreenshot(w, QStringLiteral("session_wizard_sensor_logging.png"));

    // The link drops: the line says so at the next tick.
    fake->loseLink(true);
    clock += 0.1;
    w.pollClock();
    QVERIFY2(line->text().startsWith(QStringLiteral("Sensor logging: off")), qPrintable(line->text()));
    QVERIFY(line->text().contains(QStringLiteral("link lost")));

    // What the question says is kept: the file so far, resumable; and that the sensor stops.
    const QString question = w.cancelConfirmationText();
    QVERIFY2(question.contains(QFileInfo(w.sessionPath()).fileName()), qPrintable(question));
    QVERIFY(question.contains(QStringLiteral("can be resumed")));
    QVERIFY(question.contains(QStringLiteral("recording to its flash is stopped")));
    // Cancel asks; "No" keeps the session running.
    const auto answer = [](QMessageBox::StandardButton b) {
      QTimer::singleShot(100, [b] {
        if (auto* box = qobject_cast<QMessageBox*>(QApplication::activeModalWidget())) box->button(b)->click();
      });
    };
    QString shown;
    QTimer::singleShot(50, [&shown] {
      if (auto* box = qobject_cast<QMessageBox*>(QApplication::activeModalWidget())) shown = box->text();
    });
    answer(QMessageBox::No);
    cancel->click();
    QCOMPARE(shown, question);
    QVERIFY(!w.session()->finished());
    QVERIFY(fake->state() == ble::OperationState::Logging);
    answer(QMessageBox::Yes);
    cancel->click();
    QVERIFY(w.session()->finished());
    QVERIFY2(fake->state() == ble::OperationState::Idle, "the sensor's recording is stopped");
    QVERIFY(!cancel->isVisible());
    const QString path = w.sessionPath();
    QVERIFY(QFileInfo::exists(path));
    auto reader = ses::SessionReader::open(path.toStdString());
    QVERIFY(reader.has_value());
    QVERIFY(reader->status() == ses::SessionStatus::kOpen);
    QVERIFY(!reader->notes().empty());
    QCOMPARE(QString::fromStdString(reader->notes().back().text), QStringLiteral("session cancelled: by the operator"));
    const auto last = ses::findLastIncompleteSession(w.sessionDir().toStdString());
    QVERIFY(last.has_value() && last->has_value());
    QCOMPARE(QString::fromStdString((*last)->path), path);
  }
};

QTEST_MAIN(TestSessionWizard)
#include "test_session_wizard.moc"
