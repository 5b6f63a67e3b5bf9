// The real app is killed (SIGKILL) in the middle of a simulated Ferraris session and started
// again with --resume: the session continues where it stopped and ends with the calibration of
// the simulated sensor, with every committed sample kept.
#include <QDir>
#include <QFileInfo>
#include <QProcess>
#include <QTemporaryDir>
#include <QtTest>

#include "core/gimbal/imu_model.hpp"
#include "core/session/session_reader.hpp"

namespace ses = gimballab::core::session;

namespace {

QProcessEnvironment childEnv(const QTemporaryDir& dir) {
  QProcessEnvironment env = QProcessEnvironment::systemEnvironment();
  env.insert(QStringLiteral("XDG_CONFIG_HOME"), dir.filePath(QStringLiteral("config")));
  return env;
}

QString onlySession(const QString& folder) {
  const auto files = QDir(folder).entryList({QStringLiteral("*.gimbal")}, QDir::Files);
  return files.size() == 1 ? QDir(folder).filePath(files.first()) : QString();
}

std::size_t committedSamples(const QString& path) {
  auto r = ses::SessionReader::open(path.toStdString());
  if (!r) return 0;
  auto n = r->sampleCount();
  return n ? *n : 0;
}

}  // namespace

class TestAppKillResume : public QObject {
  Q_OBJECT
 private slots:
  void killedSessionIsResumedByTheNextStart() {
    QTemporaryDir dir;
    QVERIFY(dir.isValid());
    const QString sessions = dir.filePath(QStringLiteral("sessions"));
    const QString store = dir.filePath(QStringLiteral("store"));
    const QStringList common = {QStringLiteral("--mode"), QStringLiteral("guided"), QStringLiteral("--session-dir"),
                                sessions, QStringLiteral("--store"), store, QStringLiteral("--quit-when-done")};

    QProcess first;
    first.setProcessEnvironment(childEnv(dir));
    first.setProcessChannelMode(QProcess::ForwardedErrorChannel);
    first.start(QStringLiteral(GIMBALLAB_APP),
                common + QStringList{QStringLiteral("--protocol"), QStringLiteral("ferraris-gimbal"),
                                     QStringLiteral("--source"), QStringLiteral("simulator"), QStringLiteral("--speed"),
                                     QStringLiteral("8"), QStringLiteral("--sim-imu"), QStringLiteral("typical"),
                                     QStringLiteral("--seed"), QStringLiteral("3"), QStringLiteral("--sensor"),
                                     QStringLiteral("k1"), QStringLiteral("--start")});
    QVERIFY2(first.waitForStarted(10000), qPrintable(first.errorString()));
    // Kill it once about 40 s of the roughly 95 s session are committed.
    QString path;
    std::size_t before = 0;
    QElapsedTimer t;
    t.start();
    while (t.elapsed() < 60000 && first.state() == QProcess::Running) {
      QTest::qWait(100);
      if (path.isEmpty()) path = onlySession(sessions);
      if (!path.isEmpty() && (before = committedSamples(path)) > 40 * 205) break;
    }
    QVERIFY2(first.state() == QProcess::Running, "the app ended before it could be killed");
    QVERIFY2(!path.isEmpty() && before > 40 * 205, qPrintable(QStringLiteral("%1 samples committed").arg(before)));
    first.kill();  // SIGKILL: no destructor, no close
    QVERIFY(first.waitForFinished(10000));
    {
      auto r = ses::SessionReader::open(path.toStdString());
      QVERIFY2(r.has_value(), r ? "" : r.error().message.c_str());
      QVERIFY(r->status() == ses::SessionStatus::kOpen);  // interrupted
      before = r->sampleCount().value();
    }

    QProcess second;
    second.setProcessEnvironment(childEnv(dir));
    second.setProcessChannelMode(QProcess::ForwardedErrorChannel);
    second.start(QStringLiteral(GIMBALLAB_APP), common + QStringList{QStringLiteral("--resume")});
    QVERIFY2(second.waitForStarted(10000), qPrintable(second.errorString()));
    QVERIFY2(second.waitForFinished(120000), "the resumed session did not end");
    QCOMPARE(second.exitStatus(), QProcess::NormalExit);
    QCOMPARE(second.exitCode(), 0);

    auto r = ses::SessionReader::open(path.toStdString());
    QVERIFY(r.has_value());
    QVERIFY(r->status() == ses::SessionStatus::kClosed);
    auto rec = r->recording();
    QVERIFY(rec.has_value());
    QVERIFY(rec->n() > before);  // nothing committed before the kill was lost, more came after
    for (std::size_t i = 1; i < rec->n(); ++i) QVERIFY(rec->t_s[i] > rec->t_s[i - 1]);
    bool note = false;
    for (const auto& n : r->notes()) note = note || n.text == "session resumed";
    QVERIFY(note);
    // The calibration of the resumed session recovers the simulated sensor (same simulation:
    // it is stored in the session), and it is in the store.
    const auto truth = gimballab::core::gimbal::ImuErrors::typical(3);
    std::string calJson;
    for (const auto& res : r->results())
      if (res.kind == "calibration") calJson = res.json;
    QVERIFY(!calJson.empty());
    // Stored with its quality figures: {"calibration": imucal JSON, "quality": ...}.
    const auto stored = nlohmann::json::parse(calJson);
    QVERIFY(stored.contains("quality"));
    const auto& j = stored.at("calibration");
    for (int i = 0; i < 3; ++i) {
      const double b = j.at("b_a").at(i).get<double>();
      QVERIFY2(std::abs(b - truth.b_a[i]) < 0.02, qPrintable(QStringLiteral("b_a[%1] = %2, true %3").arg(i).arg(b).arg(truth.b_a[i])));
    }
    QVERIFY(QDir(store + QStringLiteral("/k1")).exists());
  }
};

QTEST_GUILESS_MAIN(TestAppKillResume)
#include "test_app_kill_resume.moc"
