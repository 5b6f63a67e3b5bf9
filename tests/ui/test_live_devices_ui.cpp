// Live devices in the GUI: the wizard shows the rate measured on the device clock beside the
// profile's nominal rate, with the warning when they differ by more than 0.5 % (a 102.4 Hz
// device behind a 100 Hz profile over UDP), and stores it in the session; the setup page lists
// the serial ports and says plainly when a port may not be opened (the dialout group).
#include "core/protocols/session_engine.hpp"  // before Qt: a member is named like `emit`
//
#include <sys/stat.h>
#include <unistd.h>

#include <QComboBox>
#include <QDir>
#include <QFile>
#include <QLineEdit>
#include <QStandardPaths>
#include <QTemporaryDir>
#include <QUdpSocket>
#include <QtTest>

#include "core/protocols/protocol_simulator.hpp"
#include "core/session/session_reader.hpp"
#include "ui/session_wizard.hpp"
#include "wizard_test_util.hpp"
#include "ui/wizard_setup_page.hpp"

using gimballab::ui::SessionWizard;
using gimballab::ui::WizardSetupPage;
namespace core = gimballab::core;
namespace proto = gimballab::core::protocols;

namespace {
void maybeScreenshot(QWidget& w, const QString& name) {
  const QByteArray dir = qgetenv("GIMBALLAB_SCREENSHOT_DIR");
  if (!dir.isEmpty()) w.grab().save(QDir(QString::fromLocal8Bit(dir)).filePath(name));
}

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
}  // namespace

class TestLiveDevicesUi : public QObject {
  Q_OBJECT
 private slots:
  void initTestCase() { QStandardPaths::setTestModeEnabled(true); }

  void wizardShowsAndStoresTheDeviceRateBesideTheNominalOne() {
    QTemporaryDir dir;
    QVERIFY(dir.isValid());
    core::gimbal::SimulationParams sp;
    sp.rate_hz = 102.4;  // the device; the generic profile says 100 Hz
    const auto p = proto::findProtocol("ferraris-gimbal");
    QVERIFY(p.has_value());
    const auto sim = proto::simulateProtocol(*p, sp);
    SessionWizard w;
    QVERIFY(gimballab::test::setUpFerrarisWizard(w, dir));
    const quint16 port = gimballab::test::freeLocalUdpPort();
    QVERIFY(port > 0);
    QVERIFY(w.setSourceSpec(QStringLiteral("udp:%1").arg(port)));
    QSignalSpy done(&w, &SessionWizard::finished);
    QVERIFY2(w.start(), qPrintable(w.lastError()));
    QVERIFY(w.rateText().isEmpty());
    QUdpSocket sender;
    const std::size_t n = sim.recording.n(), per = 40;
    bool shot = false;
    for (std::size_t b = 0; b < n && done.count() == 0; b += per) {
      const QByteArray lines = deviceLines(sim.recording, b, b + per);
      QCOMPARE(sender.writeDatagram(lines, QHostAddress::LocalHost, port), lines.size());
      QTest::qWait(4);
      if (!shot && b > n / 3) {
        // Live, during the session: the measured rate beside the nominal one, and the warning.
        QTRY_VERIFY(w.rateWarningShown());
        QVERIFY2(w.rateText().contains(QStringLiteral("102.40 Hz measured")), qPrintable(w.rateText()));
        QVERIFY2(w.rateText().contains(QStringLiteral("profile 100 Hz")), qPrintable(w.rateText()));
        QVERIFY2(w.rateText().contains(QStringLiteral("+2.40 %")), qPrintable(w.rateText()));
        maybeScreenshot(w, QStringLiteral("wizard_rate_warning.png"));
        shot = true;
      }
    }
    QVERIFY(shot);
    QTRY_COMPARE_WITH_TIMEOUT(done.count(), 1, 20000);
    QVERIFY2(done.first().first().toBool(), qPrintable(w.lastError()));
    // The gyro scale of an ideal sensor from the device's time stamps, not 2.4 % off.
    const auto& c = w.calibrationResult()->info;
    for (int i = 0; i < 3; ++i) QVERIFY2(std::abs(c.K_g(i, i) - 1.0) < 3e-3, qPrintable(QString::number(c.K_g(i, i))));
    // Stored: the typed warning and the rates.
    QVERIFY(w.result().has_value());
    QCOMPARE(static_cast<int>(w.result()->warnings.size()), 1);
    QVERIFY(w.result()->warnings[0].kind == core::WarningKind::Timing);
    auto reader = core::session::SessionReader::open(w.sessionPath().toStdString());
    QVERIFY(reader.has_value());
    const auto& v = reader->meta().values;
    QVERIFY(v.count("rate_warning") == 1);
    QCOMPARE(QString::fromStdString(v.at("nominal_rate_hz")), QStringLiteral("100"));
    QVERIFY(std::abs(std::stod(v.at("measured_rate_hz")) - 102.4) < 1e-3);
  }

  void setupPageListsSerialPortsAndExplainsMissingPermission() {
    WizardSetupPage page;
    page.resize(1200, 900);
    page.show();
    core::guided::SourceSettings s;
    s.kind = core::guided::SourceKind::Serial;
    s.serial_port = "/dev/null";
    page.setSource(s);
    // The list is QSerialPortInfo's (none in a container); it always offers something to read.
    const int found = page.refreshSerialPorts();
    QVERIFY(found >= 0);
    const auto combos = page.findChildren<QComboBox*>();
    bool listed = false;
    for (auto* cb : combos)
      for (int i = 0; i < cb->count(); ++i)
        listed |= cb->itemText(i).contains(QStringLiteral("no serial port found")) || !cb->itemData(i).toString().isEmpty();
    QVERIFY(listed);
    QVERIFY(page.serialPortHint().isEmpty());  // /dev/null may be opened by anyone
    maybeScreenshot(page, QStringLiteral("wizard_setup_serial.png"));
    if (::geteuid() == 0) QSKIP("running as root: every port may be opened, the dialout hint cannot show");
    QTemporaryDir dir;
    const QString locked = dir.filePath(QStringLiteral("ttyLocked"));
    QFile f(locked);
    QVERIFY(f.open(QIODevice::WriteOnly));
    f.close();
    QVERIFY(::chmod(locked.toLocal8Bit().constData(), 0) == 0);
    s.serial_port = locked.toStdString();
    page.setSource(s);
    QVERIFY2(page.serialPortHint().contains(QStringLiteral("\"dialout\" group")), qPrintable(page.serialPortHint()));
    QVERIFY2(page.serialPortHint().contains(QStringLiteral("sudo usermod -aG dialout $USER")), qPrintable(page.serialPortHint()));
  }

  void setupPagePassesTheBluetoothAddressOnlyWhereItIsShown() {
    WizardSetupPage page;
    page.resize(1200, 900);
    page.show();
    QComboBox* address = nullptr;
    for (auto* cb : page.findChildren<QComboBox*>())
      if (cb->isEditable() && cb->lineEdit()->placeholderText().contains(QStringLiteral("C4:9E"))) address = cb;
    QVERIFY(address != nullptr);
    core::guided::SourceSettings s;
    s.kind = core::guided::SourceKind::Ble;
    s.ble_address = "C4:9E:8A:12:6F:13";
    page.setSource(s);
    QVERIFY(address->isVisible());
    QCOMPARE(QString::fromStdString(page.setup().source.ble_address), QStringLiteral("C4:9E:8A:12:6F:13"));
    // "Sensor records internally" shows the address too: the session starts the sensor's logging.
    s.kind = core::guided::SourceKind::Internal;
    page.setSource(s);
    QVERIFY(address->isVisible());
    QVERIFY2(address->toolTip().contains(QStringLiteral("empty")), qPrintable(address->toolTip()));
    QCOMPARE(QString::fromStdString(page.setup().source.ble_address), QStringLiteral("C4:9E:8A:12:6F:13"));
    maybeScreenshot(page, QStringLiteral("wizard_setup_internal_ble.png"));
    // Cleared, the operator starts the recording by hand.
    address->setEditText(QString());
    QVERIFY(page.setup().source.ble_address.empty());
    QVERIFY2(address->lineEdit()->placeholderText().contains(QStringLiteral("by hand")),
             qPrintable(address->lineEdit()->placeholderText()));
    maybeScreenshot(page, QStringLiteral("wizard_setup_internal_by_hand.png"));
    // A source that hides the field never gets the address typed earlier.
    address->setEditText(QStringLiteral("C4:9E:8A:12:6F:13"));
    s.kind = core::guided::SourceKind::Simulator;
    s.ble_address.clear();
    page.setSource(s);
    QVERIFY(!address->isVisible());
    QVERIFY(page.setup().source.ble_address.empty());
  }
};

QTEST_MAIN(TestLiveDevicesUi)
#include "test_live_devices_ui.moc"
