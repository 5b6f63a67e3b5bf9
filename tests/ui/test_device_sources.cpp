// The GUI's live source: ui::StreamSource over the core streams. A UDP device on 127.0.0.1, a
// serial device through a pseudo-terminal pair (one that goes away, one that does not exist)
// and the simulator made by core::guided::makeSource as the wizard makes it. The line decoder,
// the profile parser and the streams without Qt are tested in core
// (tests/core/io/test_device_lines.cpp, test_live_stream.cpp).
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <QSignalSpy>
#include <QtTest>
#include <cmath>
#include <memory>

#include "core/guided/guided_setup.hpp"
#include "core/guided/source_factory.hpp"
#include "core/io/live_stream.hpp"
#include "core/math/rotation.hpp"
#include "core/protocols/protocol.hpp"
#include "pty_pair.hpp"
#include "test_paths.hpp"
#include "ui/stream_source.hpp"

using namespace gimballab;
using namespace gimballab::ui;
namespace gd = gimballab::core::guided;
namespace io = gimballab::core::io;

namespace {

/// Silence before a device source reports a stall in these tests, s: long enough that a busy
/// machine does not report one before the first lines are read, and not the default (1 s).
constexpr double kStall_s = 0.8;

/// BMI160 at +-16 g and +-2000 deg/s sending raw counts.
io::DeviceProfile rawProfile(double stall_s = kStall_s) {
  io::DeviceProfile p;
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

/// All samples of the chunks a spy on samplesArrived caught, in order.
SampleChunk collected(const QSignalSpy& chunks) {
  SampleChunk all;
  for (const auto& args : chunks) {
    const auto c = args.at(0).value<SampleChunk>();
    all.t_s.insert(all.t_s.end(), c.t_s.begin(), c.t_s.end());
    all.acc_m_s2.insert(all.acc_m_s2.end(), c.acc_m_s2.begin(), c.acc_m_s2.end());
    all.gyr_rad_s.insert(all.gyr_rad_s.end(), c.gyr_rad_s.begin(), c.gyr_rad_s.end());
  }
  return all;
}

/// The samples of goodLine(0), goodLine(1), ...: t = 0.01 s apart from 0, 1 g on z, 10 deg/s
/// about z. Empty when they are, else the first difference.
QString differenceFromGoodLines(const SampleChunk& s) {
  for (std::size_t i = 0; i < s.n(); ++i) {
    if (std::abs(s.t_s[i] - 0.01 * static_cast<double>(i)) > 1e-9)
      return QStringLiteral("sample %1: t %2 s").arg(i).arg(s.t_s[i], 0, 'g', 12);
    if ((s.acc_m_s2[i] - Eigen::Vector3d(0, 0, 9.81)).norm() > 1e-9)
      return QStringLiteral("sample %1: acc z %2").arg(i).arg(s.acc_m_s2[i].z(), 0, 'g', 12);
    if ((s.gyr_rad_s[i] - Eigen::Vector3d(0, 0, 10.0 * core::math::kRadPerDeg)).norm() > 1e-9)
      return QStringLiteral("sample %1: gyr z %2").arg(i).arg(s.gyr_rad_s[i].z(), 0, 'g', 12);
  }
  return {};
}

/// A device sending datagrams to 127.0.0.1.
struct UdpSender {
  int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  ~UdpSender() {
    if (fd >= 0) ::close(fd);
  }
  UdpSender() = default;
  UdpSender(const UdpSender&) = delete;
  UdpSender& operator=(const UdpSender&) = delete;
  bool send(int port, const QByteArray& datagram) const {
    sockaddr_in to{};
    to.sin_family = AF_INET;
    to.sin_port = htons(static_cast<std::uint16_t>(port));
    to.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    const auto n = ::sendto(fd, datagram.constData(), static_cast<size_t>(datagram.size()), 0,
                            reinterpret_cast<const sockaddr*>(&to), sizeof to);
    return n == datagram.size();
  }
};

/// A guided setup whose source is the simulator (automatic or hand-driven) at `speed`.
gd::GuidedSessionSetup simulatorSetup(gd::SourceKind kind, double speed) {
  gd::GuidedSessionSetup setup;
  setup.sensor_id = "SIM-1";
  setup.operator_name = "test";
  setup.protocol = "ferraris-gimbal";
  setup.source.kind = kind;
  setup.source.speed = speed;
  return setup;
}

using Pty = gimballab::test::PtyPair;

}  // namespace

class TestDeviceSources : public QObject {
  Q_OBJECT
 private slots:
  void udpOnLoopback();
  void udpPortInUse();
  void serialThroughPseudoTerminal();
  void serialDeviceGoesAway();
  void serialPortThatDoesNotExist();
  void simulatorFromTheFactory();
  void handDrivenSimulatorFromTheFactory();
};

void TestDeviceSources::udpOnLoopback() {
  auto owned = std::make_unique<io::UdpStream>(0, rawProfile(), "127.0.0.1");
  io::UdpStream* udp = owned.get();
  StreamSource source(std::move(owned));
  QCOMPARE(source.stallTimeout(), kStall_s);  // the profile's stall_s
  QSignalSpy chunks(&source, &SampleSource::samplesArrived);
  QSignalSpy errors(&source, &SampleSource::error);
  QSignalSpy stalled(&source, &SampleSource::stalled);
  QSignalSpy recovered(&source, &SampleSource::recovered);
  QVERIFY2(source.start(), qPrintable(source.status()));
  QVERIFY(source.isRunning());
  const int port = udp->boundPort();
  QVERIFY(port > 0);
  const QString name = QStringLiteral("udp 127.0.0.1:%1").arg(port);
  QCOMPARE(source.status(), QStringLiteral("receiving from ") + name);

  // Three lines per datagram; one datagram ends without "\n" (the datagram ends the line);
  // one carries a malformed line, the 16th line received.
  UdpSender sender;
  QVERIFY(sender.fd >= 0);
  int k = 0;
  for (int d = 0; d < 10; ++d) {
    QByteArray dg = goodLine(k) + goodLine(k + 1) + goodLine(k + 2);
    k += 3;
    if (d == 4) dg += "oops,1,2,3,4,5,6\n";
    if (d == 7) dg.chop(1);
    QVERIFY(sender.send(port, dg));
  }
  QTRY_COMPARE_WITH_TIMEOUT(source.samplesDelivered(), qint64(30), 10000);
  QTRY_COMPARE_WITH_TIMEOUT(errors.count(), 1, 10000);
  const QString err = errors.at(0).at(0).toString();
  QVERIFY2(err.startsWith(name + QStringLiteral(": line 16 malformed (field 1 ")), qPrintable(err));
  QVERIFY2(err.endsWith(QStringLiteral("\"oops,1,2,3,4,5,6\"")), qPrintable(err));
  QCOMPARE(source.malformedCount(), qint64(1));
  const SampleChunk got = collected(chunks);
  QCOMPARE(got.n(), std::size_t(30));
  const QString diff = differenceFromGoodLines(got);
  QVERIFY2(diff.isEmpty(), qPrintable(diff));
  QVERIFY2(source.status().startsWith(QStringLiteral("receiving")), qPrintable(source.status()));
  QCOMPARE(stalled.count(), 0);

  // The device stops sending: "no data for N s" after the profile's stall_s ...
  QTRY_VERIFY_WITH_TIMEOUT(source.isStalled(), 10000);
  QCOMPARE(stalled.count(), 1);
  QVERIFY(stalled.at(0).at(0).toDouble() >= kStall_s);
  QVERIFY2(source.status().startsWith(QStringLiteral("no data for")), qPrintable(source.status()));
  QVERIFY(source.isRunning());
  // ... and comes back.
  QVERIFY(sender.send(port, goodLine(k)));
  QTRY_COMPARE_WITH_TIMEOUT(source.samplesDelivered(), qint64(31), 10000);
  QCOMPARE(recovered.count(), 1);
  QVERIFY(recovered.at(0).at(0).toDouble() >= stalled.at(0).at(0).toDouble());
  QVERIFY(!source.isStalled());
  QVERIFY2(source.status().startsWith(QStringLiteral("receiving again after")),
           qPrintable(source.status()));
  QCOMPARE(errors.count(), 1);
  source.stop();
  QVERIFY(!source.isRunning());
  QCOMPARE(source.status(), QStringLiteral("stopped"));
}

void TestDeviceSources::udpPortInUse() {
  auto first = std::make_unique<io::UdpStream>(0, rawProfile(), "127.0.0.1");
  QVERIFY(first->open().has_value());
  const int port = first->boundPort();
  StreamSource source(std::make_unique<io::UdpStream>(port, rawProfile(), "127.0.0.1"));
  QSignalSpy errors(&source, &SampleSource::error);
  QVERIFY(!source.start());
  QVERIFY(!source.isRunning());
  QCOMPARE(errors.count(), 1);
  const QString err = errors.at(0).at(0).toString();
  QVERIFY2(err.startsWith(QStringLiteral("udp 127.0.0.1:%1: cannot listen").arg(port)),
           qPrintable(err));
  QVERIFY2(source.status().startsWith(QStringLiteral("stopped: ")), qPrintable(source.status()));
}

void TestDeviceSources::serialThroughPseudoTerminal() {
  Pty pty;
  QVERIFY2(pty.master >= 0, "posix_openpt failed");
  StreamSource source(
      std::make_unique<io::SerialStream>(pty.slavePath.toStdString(), rawProfile()));
  QCOMPARE(source.stallTimeout(), kStall_s);
  QSignalSpy chunks(&source, &SampleSource::samplesArrived);
  QSignalSpy errors(&source, &SampleSource::error);
  QSignalSpy stalled(&source, &SampleSource::stalled);
  QSignalSpy recovered(&source, &SampleSource::recovered);
  QVERIFY2(source.start(), qPrintable(source.status()));
  QVERIFY(source.isRunning());
  const QString name = QStringLiteral("serial ") + pty.slavePath;
  QCOMPARE(source.status(), QStringLiteral("receiving from ") + name);

  QByteArray burst;
  for (int k = 0; k < 40; ++k) burst += goodLine(k);
  burst += "this is not a sample\n";
  for (int k = 40; k < 60; ++k) burst += goodLine(k);
  burst += "600,1,2\n";
  QVERIFY(pty.write(burst));
  QTRY_COMPARE_WITH_TIMEOUT(source.samplesDelivered(), qint64(60), 10000);
  QTRY_COMPARE_WITH_TIMEOUT(errors.count(), 2, 10000);
  const QString first = errors.at(0).at(0).toString();
  const QString second = errors.at(1).at(0).toString();
  QVERIFY2(first.startsWith(name + QStringLiteral(": line 41 malformed (")), qPrintable(first));
  QVERIFY2(first.endsWith(QStringLiteral("\"this is not a sample\"")), qPrintable(first));
  QVERIFY2(second.startsWith(name + QStringLiteral(": line 62 malformed (")), qPrintable(second));
  QVERIFY2(second.endsWith(QStringLiteral("\"600,1,2\"")), qPrintable(second));
  QCOMPARE(source.malformedCount(), qint64(2));
  QVERIFY(source.status().startsWith(QStringLiteral("receiving")));
  // The samples are SI and continuous in time.
  const SampleChunk got = collected(chunks);
  QCOMPARE(got.n(), std::size_t(60));
  const QString diff = differenceFromGoodLines(got);
  QVERIFY2(diff.isEmpty(), qPrintable(diff));

  // The device stops sending: "no data for N s".
  QTRY_VERIFY_WITH_TIMEOUT(source.isStalled(), 10000);
  QCOMPARE(stalled.count(), 1);
  QVERIFY(stalled.at(0).at(0).toDouble() >= kStall_s);
  QVERIFY2(source.status().startsWith(QStringLiteral("no data for")), qPrintable(source.status()));
  // ... and comes back.
  QVERIFY(pty.write(goodLine(60) + goodLine(61)));
  QTRY_COMPARE_WITH_TIMEOUT(source.samplesDelivered(), qint64(62), 10000);
  QCOMPARE(recovered.count(), 1);
  QVERIFY(!source.isStalled());
  QVERIFY2(source.status().startsWith(QStringLiteral("receiving again after")),
           qPrintable(source.status()));
  source.stop();
  QVERIFY(!source.isRunning());
  QCOMPARE(source.status(), QStringLiteral("stopped"));
}

void TestDeviceSources::serialDeviceGoesAway() {
  Pty pty;
  QVERIFY2(pty.master >= 0, "posix_openpt failed");
  StreamSource source(
      std::make_unique<io::SerialStream>(pty.slavePath.toStdString(), rawProfile()));
  QSignalSpy errors(&source, &SampleSource::error);
  QSignalSpy statuses(&source, &SampleSource::statusChanged);
  QVERIFY2(source.start(), qPrintable(source.status()));
  QVERIFY(pty.write(goodLine(0) + goodLine(1) + goodLine(2)));
  QTRY_COMPARE_WITH_TIMEOUT(source.samplesDelivered(), qint64(3), 10000);
  QCOMPARE(errors.count(), 0);

  pty.closeMaster();  // unplugged
  QTRY_VERIFY_WITH_TIMEOUT(!source.isRunning(), 10000);
  QTRY_COMPARE_WITH_TIMEOUT(errors.count(), 1, 10000);
  const QString err = errors.at(0).at(0).toString();
  QVERIFY2(err.contains(pty.slavePath), qPrintable(err));
  QVERIFY2(err.contains(QStringLiteral("went away")), qPrintable(err));
  QCOMPARE(source.status(), QStringLiteral("stopped: ") + err);
  QCOMPARE(statuses.last().at(0).toString(), source.status());
  QCOMPARE(source.samplesDelivered(), qint64(3));
  // Stopping again changes nothing.
  source.stop();
  QCOMPARE(source.status(), QStringLiteral("stopped: ") + err);
  QCOMPARE(errors.count(), 1);
}

void TestDeviceSources::serialPortThatDoesNotExist() {
  for (const char* port : {"/dev/gimballab-no-such-port", "gimballab-no-such-port"}) {
    StreamSource source(std::make_unique<io::SerialStream>(port, rawProfile()));
    QSignalSpy errors(&source, &SampleSource::error);
    QVERIFY(!source.start());
    QCOMPARE(errors.count(), 1);
    const QString err = errors.at(0).at(0).toString();
    QVERIFY2(err.startsWith(QStringLiteral("serial /dev/gimballab-no-such-port: cannot open")),
             qPrintable(err));
    QCOMPARE(source.status(), QStringLiteral("stopped: ") + err);
    QVERIFY(!source.isRunning());
    QCOMPARE(source.samplesDelivered(), qint64(0));
  }
}

void TestDeviceSources::simulatorFromTheFactory() {
  auto protocol =
      core::protocols::loadProtocolFile(test::resources("protocols/ferraris-gimbal.json"));
  QVERIFY2(protocol.has_value(), protocol ? "" : protocol.error().message.c_str());
  const gd::GuidedSessionSetup setup = simulatorSetup(gd::SourceKind::Simulator, 200.0);
  auto stream = gd::makeSource(setup, *protocol);
  QVERIFY2(stream.has_value(), stream ? "" : stream.error().message.c_str());
  StreamSource source(std::move(*stream));
  QCOMPARE(source.stallTimeout(), 1.0);  // no device profile: the default
  auto* sim = dynamic_cast<gd::SimulatorStream*>(&source.stream());
  QVERIFY(sim != nullptr);
  const auto total = static_cast<qint64>(sim->stream().totalSamples());
  QVERIFY(total > 1000);
  QSignalSpy chunks(&source, &SampleSource::samplesArrived);
  QSignalSpy errors(&source, &SampleSource::error);
  QVERIFY(source.start());
  QCOMPARE(source.status(), QStringLiteral("receiving from simulator"));
  // At 200 times real time the whole protocol takes seconds.
  QTRY_COMPARE_WITH_TIMEOUT(source.samplesDelivered(), total, 60000);
  QVERIFY(chunks.count() > 1);
  QCOMPARE(errors.count(), 0);
  QCOMPARE(source.malformedCount(), qint64(0));
  // One sample every 1 / rate s from 0, across all chunks.
  const SampleChunk got = collected(chunks);
  QCOMPARE(static_cast<qint64>(got.n()), total);
  const double dt = 1.0 / setup.simulation.rate_hz;
  for (std::size_t i = 0; i < got.n(); ++i)
    QVERIFY2(std::abs(got.t_s[i] - static_cast<double>(i) * dt) < 1e-9,
             qPrintable(QStringLiteral("sample %1: t %2 s").arg(i).arg(got.t_s[i], 0, 'g', 12)));
  // At its end the simulated operator is finished: the source stops by itself and reports no
  // silence.
  QTRY_VERIFY_WITH_TIMEOUT(!source.isRunning(), 10000);
  QCOMPARE(source.status(), QStringLiteral("finished"));
  QSignalSpy stalls(&source, &SampleSource::stalled);
  QTest::qWait(1500);
  QCOMPARE(stalls.count(), 0);
}

void TestDeviceSources::handDrivenSimulatorFromTheFactory() {
  auto protocol =
      core::protocols::loadProtocolFile(test::resources("protocols/ferraris-gimbal.json"));
  QVERIFY(protocol.has_value());
  auto stream = gd::makeSource(simulatorSetup(gd::SourceKind::SimulatorManual, 20.0), *protocol);
  QVERIFY2(stream.has_value(), stream ? "" : stream.error().message.c_str());
  StreamSource source(std::move(*stream));
  auto* sim = dynamic_cast<gd::SimulatorStream*>(&source.stream());
  QVERIFY(sim != nullptr);
  QVERIFY(sim->stream().setTargetDials({0.0, 90.0, 0.0}));  // +X_S up
  SampleChunk last;
  connect(&source, &SampleSource::samplesArrived, this,
          [&last](const SampleChunk& c) { last = c; });
  QVERIFY(source.start());
  QCOMPARE(source.status(), QStringLiteral("receiving from simulator (hand-driven)"));
  QTRY_VERIFY_WITH_TIMEOUT(source.samplesDelivered() > 1000, 30000);
  QTRY_VERIFY_WITH_TIMEOUT(last.n() > 0 && std::abs(last.acc_m_s2.back().x() - 9.81) < 1e-9, 30000);
  source.stop();
  QCOMPARE(source.status(), QStringLiteral("stopped"));
}

QTEST_GUILESS_MAIN(TestDeviceSources)
#include "test_device_sources.moc"
