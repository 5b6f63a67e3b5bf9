// Live device sources of the GUI: profiles loaded by a QString path, a serial device through a
// pseudo-terminal pair, a UDP device on 127.0.0.1 and the simulator source. The line decoder
// and the profile parser are tested in core (tests/core/io/test_device_lines.cpp).
#include <stdlib.h>

#include <QDir>
#include <QSignalSpy>
#include <QUdpSocket>
#include <QtTest>
#include <cmath>

#include "core/math/rotation.hpp"
#include "core/protocols/protocol.hpp"
#include "test_paths.hpp"
#include "ui/device_source.hpp"
#include "pty_pair.hpp"

using namespace gimballab;
using namespace gimballab::ui;

namespace {

/// BMI160 at +-16 g and +-2000 deg/s sending raw counts.
DeviceProfile rawProfile(double stall_s = 0.3) {
  DeviceProfile p;
  p.name = "test raw";
  p.acc_unit = "g";
  p.acc_scale = 1.0 / 2048.0;
  p.gyr_unit = "deg/s";
  p.gyr_scale = 1.0 / 16.4;
  p.rate_hz = 100.0;
  p.stall_s = stall_s;
  return p;
}

/// Line k of a device at 100 Hz, flat and still apart from a slow turn about z: 2048 counts =
/// 1 g on z, 164 counts = 10 deg/s.
QByteArray goodLine(int k) { return QByteArray::number(k * 10) + ",0,0,2048,0,0,164\n"; }

using Pty = gimballab::test::PtyPair;

}  // namespace

class TestDeviceSources : public QObject {
  Q_OBJECT
 private slots:
  void bundledProfilesLoad();
  void serialThroughPseudoTerminal();
  void serialPortThatDoesNotExist();
  void udpOnLoopback();
  void simulatorSourceStreamsTheProtocol();
  void simulatorSourceManualDials();
};

void TestDeviceSources::bundledProfilesLoad() {
  const QDir dir(QString::fromStdString(test::resources("devices")));
  const QStringList files = dir.entryList({QStringLiteral("*.json")}, QDir::Files);
  QVERIFY2(files.size() >= 3, qPrintable(dir.absolutePath()));
  for (const QString& f : files) {
    auto p = loadDeviceProfile(dir.filePath(f));
    QVERIFY2(p.has_value(), p ? "" : p.error().message.c_str());
    QVERIFY(!p->name.empty());
    QVERIFY(p->validate().empty());
  }
  auto nilspod = loadDeviceProfile(dir.filePath(QStringLiteral("bmi160-raw.json")));
  QVERIFY(nilspod.has_value());
  QVERIFY(std::abs(nilspod->accToSi() * 2048.0 - 9.81) < 1e-9);
  QVERIFY(std::abs(nilspod->gyrToSi() * 16.4 - core::math::kRadPerDeg) < 1e-9);
  const auto missing = loadDeviceProfile(QStringLiteral("/nonexistent/profile.json"));
  QVERIFY(!missing.has_value());
  QVERIFY(missing.error().kind == core::ErrorKind::Io);
  QVERIFY(missing.error().message.find("/nonexistent/profile.json") != std::string::npos);
  // A path beyond ASCII reaches the file system in its local encoding.
  const QString copy = QString::fromStdString(test::tempPath("devices", "profil-\u00e4\u00f6.json"));
  QVERIFY(QFile::copy(dir.filePath(QStringLiteral("mpu6050-raw.json")), copy));
  auto umlaut = loadDeviceProfile(copy);
  QFile::remove(copy);
  QVERIFY2(umlaut.has_value(), umlaut ? "" : umlaut.error().message.c_str());
  QCOMPARE(umlaut->rate_hz, 100.0);
}

void TestDeviceSources::serialThroughPseudoTerminal() {
  Pty pty;
  QVERIFY2(pty.master >= 0, "posix_openpt failed");
  SerialSource source(pty.slavePath, rawProfile(0.3));
  QSignalSpy chunks(&source, &SampleSource::samplesArrived);
  QSignalSpy errors(&source, &SampleSource::error);
  QSignalSpy stalled(&source, &SampleSource::stalled);
  QSignalSpy recovered(&source, &SampleSource::recovered);
  QVERIFY2(source.start(), qPrintable(source.status()));
  QVERIFY(source.isRunning());

  QByteArray burst;
  for (int k = 0; k < 40; ++k) burst += goodLine(k);
  burst += "this is not a sample\n";
  for (int k = 40; k < 60; ++k) burst += goodLine(k);
  burst += "600,1,2\n";
  QVERIFY(pty.write(burst));
  QTRY_COMPARE_WITH_TIMEOUT(source.samplesDelivered(), qint64(60), 5000);
  QTRY_COMPARE_WITH_TIMEOUT(errors.count(), 2, 5000);
  QVERIFY(errors.at(0).at(0).toString().contains(QStringLiteral("\"this is not a sample\"")));
  QVERIFY(errors.at(1).at(0).toString().contains(QStringLiteral("\"600,1,2\"")));
  QCOMPARE(source.malformedCount(), qint64(2));
  QVERIFY(source.status().startsWith(QStringLiteral("receiving")));
  // The samples are SI and continuous in time.
  std::vector<double> t;
  for (const auto& args : chunks) {
    const auto c = args.at(0).value<SampleChunk>();
    t.insert(t.end(), c.t_s.begin(), c.t_s.end());
    QVERIFY(std::abs(c.acc_m_s2.front().z() - 9.81) < 1e-9);
  }
  QCOMPARE(t.size(), std::size_t(60));
  for (std::size_t i = 0; i < t.size(); ++i) QVERIFY(std::abs(t[i] - 0.01 * static_cast<double>(i)) < 1e-9);

  // The device stops sending: "no data for N s".
  QTRY_VERIFY_WITH_TIMEOUT(source.isStalled(), 5000);
  QCOMPARE(stalled.count(), 1);
  QVERIFY2(source.status().startsWith(QStringLiteral("no data for")), qPrintable(source.status()));
  // ... and comes back.
  QVERIFY(pty.write(goodLine(60) + goodLine(61)));
  QTRY_COMPARE_WITH_TIMEOUT(source.samplesDelivered(), qint64(62), 5000);
  QCOMPARE(recovered.count(), 1);
  QVERIFY(!source.isStalled());
  QVERIFY2(source.status().startsWith(QStringLiteral("receiving again after")), qPrintable(source.status()));
  source.stop();
  QCOMPARE(source.status(), QStringLiteral("stopped"));
}

void TestDeviceSources::serialPortThatDoesNotExist() {
  SerialSource source(QStringLiteral("/dev/gimballab-no-such-port"), rawProfile());
  QSignalSpy errors(&source, &SampleSource::error);
  QVERIFY(!source.start());
  QCOMPARE(errors.count(), 1);
  QVERIFY(errors.at(0).at(0).toString().contains(QStringLiteral("/dev/gimballab-no-such-port")));
  QVERIFY(source.status().startsWith(QStringLiteral("stopped: ")));
  QVERIFY(!source.isRunning());
}

void TestDeviceSources::udpOnLoopback() {
  UdpSource source(0, rawProfile(0.3), QHostAddress::LocalHost);
  QSignalSpy errors(&source, &SampleSource::error);
  QSignalSpy recovered(&source, &SampleSource::recovered);
  QVERIFY2(source.start(), qPrintable(source.status()));
  const quint16 port = source.boundPort();
  QVERIFY(port != 0);
  QUdpSocket sender;
  // Three lines per datagram; one datagram ends without "\n"; one carries a malformed line.
  int k = 0;
  for (int d = 0; d < 10; ++d) {
    QByteArray dg = goodLine(k) + goodLine(k + 1) + goodLine(k + 2);
    k += 3;
    if (d == 4) dg += "oops,1,2,3,4,5,6\n";
    if (d == 7) dg.chop(1);
    QCOMPARE(sender.writeDatagram(dg, QHostAddress::LocalHost, port), qint64(dg.size()));
  }
  QTRY_COMPARE_WITH_TIMEOUT(source.samplesDelivered(), qint64(30), 5000);
  QTRY_COMPARE_WITH_TIMEOUT(errors.count(), 1, 5000);
  QVERIFY(errors.at(0).at(0).toString().contains(QStringLiteral("\"oops,1,2,3,4,5,6\"")));
  QVERIFY(errors.at(0).at(0).toString().contains(QStringLiteral("field 1")));
  QCOMPARE(source.malformedCount(), qint64(1));
  QTRY_VERIFY_WITH_TIMEOUT(source.isStalled(), 5000);
  QVERIFY2(source.status().startsWith(QStringLiteral("no data for")), qPrintable(source.status()));
  const QByteArray again = goodLine(k);
  QCOMPARE(sender.writeDatagram(again, QHostAddress::LocalHost, port), qint64(again.size()));
  QTRY_COMPARE_WITH_TIMEOUT(source.samplesDelivered(), qint64(31), 5000);
  QCOMPARE(recovered.count(), 1);
  QVERIFY(source.status().startsWith(QStringLiteral("receiving again")));
  source.stop();
}

void TestDeviceSources::simulatorSourceStreamsTheProtocol() {
  auto protocol = core::protocols::loadProtocolFile(test::resources("protocols/ferraris-gimbal.json"));
  QVERIFY(protocol.has_value());
  auto stream = core::protocols::SimulatedStream::autoOperator(*protocol, core::gimbal::SimulationParams{});
  QVERIFY(stream.has_value());
  stream->setSpeed(200.0);
  SimulatorSource source(*stream, 10);
  QSignalSpy chunks(&source, &SampleSource::samplesArrived);
  QVERIFY(source.start());
  QVERIFY(source.status().startsWith(QStringLiteral("simulating")));
  const auto total = static_cast<qint64>(source.stream().totalSamples());
  QTRY_COMPARE_WITH_TIMEOUT(source.samplesDelivered(), total, 20000);
  QTRY_COMPARE_WITH_TIMEOUT(source.status(), QStringLiteral("finished"), 5000);
  QVERIFY(!source.isRunning());
  QVERIFY(chunks.count() > 1);
  double expect = 0.0;
  for (const auto& args : chunks) {
    const auto c = args.at(0).value<SampleChunk>();
    for (double t : c.t_s) {
      QVERIFY(std::abs(t - expect) < 1e-9);
      expect += 1.0 / 204.8;
    }
  }
}

void TestDeviceSources::simulatorSourceManualDials() {
  auto stream = core::protocols::SimulatedStream::manual(core::gimbal::SimulationParams{});
  QVERIFY(stream.has_value());
  stream->setSpeed(20.0);
  SimulatorSource source(*stream, 10);
  QVERIFY(source.setTargetDials({0.0, 90.0, 0.0}));  // +X_S up
  SampleChunk last;
  connect(&source, &SampleSource::samplesArrived, this, [&last](const SampleChunk& c) { last = c; });
  QVERIFY(source.start());
  QTRY_VERIFY_WITH_TIMEOUT(source.samplesDelivered() > 1000, 10000);
  QTRY_VERIFY_WITH_TIMEOUT(last.n() > 0 && std::abs(last.acc_m_s2.back().x() - 9.81) < 1e-9, 5000);
  source.stop();
  QCOMPARE(source.status(), QStringLiteral("stopped"));
}

QTEST_GUILESS_MAIN(TestDeviceSources)
#include "test_device_sources.moc"
