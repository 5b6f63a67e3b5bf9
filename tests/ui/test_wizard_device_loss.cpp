// The device vanishing and coming back during a guided session in the wizard: a serial port
// (a pseudo-terminal behind a symlink) whose other end is closed in the middle of a hold. The
// wizard shows a status line naming the port and how long it has been gone while it reopens
// it, the line clears when data comes again from a new pseudo-terminal at the same path, the
// session file has the gap, and the session finishes with its calibration.
#include "core/protocols/session_engine.hpp"  // before Qt: a member is named like `emit`
//
#include <QDir>
#include <QFile>
#include <QLabel>
#include <QStandardPaths>
#include <QTemporaryDir>
#include <QUdpSocket>
#include <QtTest>
#include <memory>

#include "core/protocols/protocol_simulator.hpp"
#include "core/session/session_reader.hpp"
#include "pty_pair.hpp"
#include "ui/session_wizard.hpp"
#include "wizard_test_util.hpp"

using gimballab::ui::SessionWizard;
namespace core = gimballab::core;
namespace proto = gimballab::core::protocols;

namespace {
void maybeScreenshot(QWidget& w, const QString& name) {
  const QByteArray dir = qgetenv("GIMBALLAB_SCREENSHOT_DIR");
  if (!dir.isEmpty()) w.grab().save(QDir(QString::fromLocal8Bit(dir)).filePath(name));
}

/// Device lines of samples [b, e), time from sample `t0`.
QByteArray deviceLines(const core::Recording& rec, std::size_t b, std::size_t e, std::size_t t0) {
  QByteArray out;
  for (std::size_t i = b; i < e && i < rec.n(); ++i) {
    out += QByteArray::number((rec.t_s[i] - rec.t_s[t0]) * 1000.0, 'f', 3);
    for (int c = 0; c < 3; ++c) out += ',' + QByteArray::number(rec.acc_m_s2[i][c] / 9.81, 'f', 7);
    for (int c = 0; c < 3; ++c) out += ',' + QByteArray::number(rec.gyr_rad_s[i][c] * 180.0 / M_PI, 'f', 6);
    out += '\n';
  }
  return out;
}

/// A simulated Ferraris session on the gimbal at 102.4 Hz (what the device sends).
proto::ProtocolSimulation simulatedFerraris() {
  core::gimbal::SimulationParams sp;
  sp.rate_hz = 102.4;
  const auto p = proto::findProtocol("ferraris-gimbal");
  return proto::simulateProtocol(*p, sp);
}

/// Points `link` at the slave of `pty`.
bool pointAt(const QString& link, const gimballab::test::PtyPair& pty) {
  QFile::remove(link + QStringLiteral(".new"));
  if (!QFile::link(pty.slavePath, link + QStringLiteral(".new"))) return false;
  return ::rename(QFile::encodeName(link + QStringLiteral(".new")).constData(), QFile::encodeName(link).constData()) == 0;
}
}  // namespace

class TestWizardDeviceLoss : public QObject {
  Q_OBJECT
 private slots:
  void initTestCase() { QStandardPaths::setTestModeEnabled(true); }

  void serialPortGoneIsShownReopenedAndTheGapStored() {
    QTemporaryDir dir;
    QVERIFY(dir.isValid());
    const auto sim = simulatedFerraris();
    std::size_t cut = 0;
    int holds = 0;
    for (const auto& s : sim.spans)
      if (s.kind == proto::StepKind::Static && ++holds == 4) cut = (s.start + s.end) / 2;
    QVERIFY(cut > 0);
    const QString link = dir.filePath(QStringLiteral("imu"));
    auto first = std::make_unique<gimballab::test::PtyPair>();
    QVERIFY(first->master >= 0);
    QVERIFY(pointAt(link, *first));

    SessionWizard w;
    QVERIFY(gimballab::test::setUpFerrarisWizard(w, dir));
    QVERIFY(w.setSourceSpec(QStringLiteral("serial:") + link));
    QSignalSpy done(&w, &SessionWizard::finished);
    QVERIFY2(w.start(), qPrintable(w.lastError()));
    const std::size_t per = 40;
    for (std::size_t b = 0; b < cut; b += per) {
      QVERIFY(first->write(deviceLines(sim.recording, b, std::min(cut, b + per), 0)));
      QTest::qWait(3);
    }
    QTRY_COMPARE_WITH_TIMEOUT(w.samplesWritten(), cut, 5000);
    QVERIFY(w.sourceLossText().isEmpty());
    auto* line = w.findChild<QLabel*>(QStringLiteral("sourceLossLine"));
    QVERIFY(line);
    QVERIFY(!line->isVisible());

    // The device goes away: the line says which port, since when, and that it is reopened.
    first->closeMaster();
    QFile::remove(link);
    QElapsedTimer gone;
    gone.start();
    QTRY_VERIFY_WITH_TIMEOUT(!w.sourceLossText().isEmpty(), 2000);
    const qint64 shown_ms = gone.elapsed();
    QVERIFY(line->isVisible());
    QVERIFY2(w.sourceLossText().startsWith(QStringLiteral("serial ") + link + QStringLiteral(": gone ")),
             qPrintable(w.sourceLossText()));
    QVERIFY2(w.sourceLossText().contains(QStringLiteral("reopening it")), qPrintable(w.sourceLossText()));
    QTRY_VERIFY_WITH_TIMEOUT(w.sourceLossText().contains(QStringLiteral(": gone 1 s ago")), 3000);
    QVERIFY(w.engine()->progress().paused);
    maybeScreenshot(w, QStringLiteral("wizard_device_lost.png"));

    // Back at the same path: reopened, then data ends the loss.
    gimballab::test::PtyPair second;
    QVERIFY(second.master >= 0);
    QVERIFY(pointAt(link, second));
    QElapsedTimer back;
    back.start();
    QTRY_VERIFY_WITH_TIMEOUT(w.sourceLossText().contains(QStringLiteral(": open again, no data for ")), 4000);
    const qint64 reopen_ms = back.elapsed();
    maybeScreenshot(w, QStringLiteral("wizard_device_reopened.png"));
    std::size_t sent = cut;
    for (std::size_t b = cut; b < sim.recording.n() && done.count() == 0; b += per) {
      QVERIFY(second.write(deviceLines(sim.recording, b, b + per, cut)));
      sent = std::min(sim.recording.n(), b + per);
      QTest::qWait(3);
      if (b == cut) {
        QTRY_VERIFY_WITH_TIMEOUT(w.sourceLossText().isEmpty(), 2000);
        QVERIFY(!line->isVisible());
      }
    }
    QTRY_COMPARE_WITH_TIMEOUT(done.count(), 1, 20000);
    QVERIFY2(done.first().first().toBool(), qPrintable(w.lastError()));
    QVERIFY(w.calibrationResult() != nullptr);
    auto reader = core::session::SessionReader::open(w.sessionPath().toStdString());
    QVERIFY(reader.has_value());
    int gaps = 0;
    double span = 0.0;
    for (const auto& n : reader->notes())
      if (n.kind == core::session::NoteKind::kGap && n.text.rfind("gap of ", 0) == 0) {
        ++gaps;
        QVERIFY(std::sscanf(n.text.c_str(), "gap of %lf s", &span) == 1);
      }
    QCOMPARE(gaps, 1);
    const double away_s = static_cast<double>(gone.elapsed() - back.elapsed()) / 1000.0;
    QVERIFY2(span >= away_s, qPrintable(QString::number(span)));
    auto rec = reader->recording();
    QVERIFY(rec.has_value());
    // Every sample before the loss, and those after it up to the end of the session.
    QVERIFY(rec->n() > cut && rec->n() <= sent);
    QVERIFY(rec->t_s[cut] - rec->t_s[cut - 1] >= away_s);
    for (std::size_t i = 0; i < cut; ++i) QVERIFY(std::abs(rec->t_s[i] - (sim.recording.t_s[i] - sim.recording.t_s[0])) < 2e-6);
    for (std::size_t i = 1; i < rec->n(); ++i) QVERIFY(rec->t_s[i] > rec->t_s[i - 1]);
    std::printf("[ measured ] wizard, serial port gone: status line after %lld ms, port reopened %lld ms after it "
                "appeared again, gap recorded %.3f s (port away %.3f s)\n",
                static_cast<long long>(shown_ms), static_cast<long long>(reopen_ms), span, away_s);
  }

  void secondUdpSenderIsShownAndIgnored() {
    // Two devices stream to the session's port: the wizard keeps to the first, shows the
    // second by address and port, and the session finishes with its calibration.
    QTemporaryDir dir;
    QVERIFY(dir.isValid());
    const auto sim = simulatedFerraris();
    SessionWizard w;
    QVERIFY(gimballab::test::setUpFerrarisWizard(w, dir));
    // A free port, then the wizard listens on it.
    const quint16 port = gimballab::test::freeLocalUdpPort();
    QVERIFY(port > 0);
    QVERIFY(w.setSourceSpec(QStringLiteral("udp:%1").arg(port)));
    QSignalSpy done(&w, &SessionWizard::finished);
    QVERIFY2(w.start(), qPrintable(w.lastError()));
    QUdpSocket a, b;
    QVERIFY(a.bind(QHostAddress::LocalHost, 0) && b.bind(QHostAddress::LocalHost, 0));
    const std::size_t per = 40;
    for (std::size_t k = 0; k < sim.recording.n() && done.count() == 0; k += per) {
      a.writeDatagram(deviceLines(sim.recording, k, k + per, 0), QHostAddress::LocalHost, port);
      if (k >= 4 * per && k < sim.recording.n() / 2)
        b.writeDatagram(deviceLines(sim.recording, k, k + per, 4 * per), QHostAddress::LocalHost, port);
      QTest::qWait(3);
      QCoreApplication::processEvents();
    }
    QTRY_COMPARE_WITH_TIMEOUT(done.count(), 1, 20000);
    QVERIFY2(done.first().first().toBool(), qPrintable(w.lastError()));
    QVERIFY(w.calibrationResult() != nullptr);
    const QString shown = w.sourceNoticeText();
    QVERIFY2(shown.contains(QStringLiteral("second sender, 127.0.0.1:%1, are ignored").arg(b.localPort())), qPrintable(shown));
    auto* line = w.findChild<QLabel*>(QStringLiteral("sourceNoticeLine"));
    QVERIFY(line && line->isVisible());
    maybeScreenshot(w, QStringLiteral("wizard_second_sender.png"));
  }
};

QTEST_MAIN(TestWizardDeviceLoss)
#include "test_wizard_device_loss.moc"
