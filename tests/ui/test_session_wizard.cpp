// The guided session wizard runs whole protocols on the simulated operator: a Ferraris
// calibration against the simulated sensor's known errors, an evaluation on an ideal IMU, and
// an interrupted session that is resumed where it stopped.
#include "core/protocols/session_engine.hpp"  // before Qt: a member is named like `emit`
//
#include "ui/session_wizard.hpp"

#include <QDir>
#include <QFileInfo>
#include <QStandardPaths>
#include <QTableWidget>
#include <QTemporaryDir>
#include <QtTest>

#include "core/protocols/simulated_stream.hpp"
#include "core/session/session_reader.hpp"

using gimballab::ui::SessionWizard;
using gimballab::ui::WizardSource;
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

void prepare(SessionWizard& w, const QTemporaryDir& dir) {
  w.setSessionDir(dir.filePath(QStringLiteral("sessions")));
  w.setCalibrationStoreRoot(dir.filePath(QStringLiteral("store")));
  w.setSensorId(QStringLiteral("s1"));
  w.setOperatorName(QStringLiteral("tester"));
  w.resize(1500, 950);
  w.show();
}
}  // namespace

class TestSessionWizard : public QObject {
  Q_OBJECT
 private slots:
  void initTestCase() {
    QStandardPaths::setTestModeEnabled(true);
    qputenv("GIMBALLAB_NO_RESUME_PROMPT", "1");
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
    w.setSource(WizardSource::SimulatorAuto, 50.0);
    QSignalSpy done(&w, &SessionWizard::finished);
    QVERIFY2(w.start(), qPrintable(w.lastError()));
    // The step view while a hold runs, for the screenshot.
    QTRY_VERIFY_WITH_TIMEOUT(w.engine()->progress().step >= 4, 20000);
    QTest::qWait(50);  // queued replots of the live plots
    maybeScreenshot(w, QStringLiteral("session_wizard_step.png"));
    QTRY_COMPARE_WITH_TIMEOUT(done.count(), 1, 60000);
    QVERIFY2(done.first().first().toBool(), qPrintable(w.lastError()));
    maybeScreenshot(w, QStringLiteral("session_wizard_calibration.png"));

    // The calibration against the truth.
    QVERIFY(w.calibrationResult().has_value());
    const auto& c = w.calibrationResult()->info;
    for (int i = 0; i < 3; ++i) {
      QVERIFY2(std::abs(c.b_a[i] - sp.imu.b_a[i]) < 0.01, qPrintable(QStringLiteral("b_a[%1] = %2").arg(i).arg(c.b_a[i])));
      QVERIFY2(std::abs(c.K_a(i, i) - sp.imu.K_a(i, i)) < 1e-3, qPrintable(QStringLiteral("K_a[%1] = %2").arg(i).arg(c.K_a(i, i))));
    }
    QVERIFY(QFileInfo::exists(w.savedCalibrationPath()));
    QVERIFY(w.savedCalibrationPath().startsWith(dir.filePath(QStringLiteral("store"))));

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
    w.setSource(WizardSource::SimulatorAuto, 100.0);
    QSignalSpy done(&w, &SessionWizard::finished);
    QVERIFY2(w.start(), qPrintable(w.lastError()));
    QTRY_VERIFY_WITH_TIMEOUT(w.engine()->progress().repetition == 1, 40000);  // "repetition 2 of 2"
    QTRY_COMPARE_WITH_TIMEOUT(done.count(), 1, 60000);
    QVERIFY2(done.first().first().toBool(), qPrintable(w.lastError()));
    maybeScreenshot(w, QStringLiteral("session_wizard_evaluation.png"));
    QVERIFY(w.evaluationResult().has_value());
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
      w.setSource(WizardSource::SimulatorAuto, 50.0);
      QVERIFY2(w.start(), qPrintable(w.lastError()));
      QTRY_VERIFY_WITH_TIMEOUT(w.engine()->progress().step >= 4, 30000);
      stoppedAt = w.engine()->progress().step;
      path = w.sessionPath();
      w.abandonForTest();  // as if the app had died: the session stays open
    }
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
};

QTEST_MAIN(TestSessionWizard)
#include "test_session_wizard.moc"
