#include "ui/device_source.hpp"

#include <QFile>
#include <QNetworkDatagram>
#include <QSerialPort>
#include <QUdpSocket>
#include <cmath>
#include <string_view>

namespace gimballab::ui {

namespace {
/// The bytes of a QByteArray for the decoder.
std::string_view bytesOf(const QByteArray& b) {
  return {b.constData(), static_cast<std::size_t>(b.size())};
}
}  // namespace

// ---------------------------------------------------------------------------------------------
// Profile

core::Result<DeviceProfile> loadDeviceProfile(const QString& path) {
  return core::io::loadDeviceProfile(QFile::encodeName(path).toStdString());
}

// ---------------------------------------------------------------------------------------------
// Base source

SampleSource::SampleSource(QObject* parent) : QObject(parent) {
  m_watchdog.setInterval(100);
  connect(&m_watchdog, &QTimer::timeout, this, &SampleSource::checkSilence);
}

SampleSource::~SampleSource() = default;

void SampleSource::setStallTimeout(double seconds) {
  if (std::isfinite(seconds) && seconds > 0.0) m_stall_s = seconds;
}

void SampleSource::setStatus(const QString& s) {
  if (s == m_status) return;
  m_status = s;
  emit statusChanged(s);
}

void SampleSource::beginWatching() {
  m_sinceData.start();
  m_stalled = false;
  m_reportedWhole_s = 0;
  m_watchdog.start();
}

void SampleSource::endWatching() {
  m_watchdog.stop();
  m_stalled = false;
}

void SampleSource::checkSilence() {
  if (!m_running) return;
  const double silent = static_cast<double>(m_sinceData.elapsed()) / 1000.0;
  if (silent < m_stall_s) return;
  const int whole = static_cast<int>(std::floor(silent));
  if (!m_stalled) {
    m_stalled = true;
    m_reportedWhole_s = whole;
    emit stalled(silent);
    setStatus(QStringLiteral("no data for %1 s").arg(silent, 0, 'f', 1));
  } else if (whole > m_reportedWhole_s) {
    m_reportedWhole_s = whole;
    setStatus(QStringLiteral("no data for %1 s").arg(whole));
  }
}

void SampleSource::deliver(const SampleChunk& chunk) {
  if (chunk.n() == 0) return;
  const double silent = static_cast<double>(m_sinceData.elapsed()) / 1000.0;
  m_sinceData.start();
  if (m_stalled) {
    m_stalled = false;
    emit recovered(silent);
    setStatus(QStringLiteral("receiving again after %1 s without data").arg(silent, 0, 'f', 1));
  } else if (!m_status.startsWith(QLatin1String("receiving"))) {
    setStatus(QStringLiteral("receiving"));
  }
  m_delivered += static_cast<qint64>(chunk.n());
  emit samplesArrived(chunk);
}

void SampleSource::reportMalformed(DeviceLineDecoder& decoder) {
  for (const auto& m : decoder.takeMalformed()) {
    // The text is the bytes as received; Latin-1 shows any byte.
    const QString text = QString::fromLatin1(m.text.data(), static_cast<qsizetype>(m.text.size()));
    emit error(QStringLiteral("line %1 malformed (%2): \"%3\"")
                   .arg(m.line_no)
                   .arg(QString::fromStdString(m.reason), text));
  }
}

// ---------------------------------------------------------------------------------------------
// Simulator

SimulatorSource::SimulatorSource(core::protocols::SimulatedStream stream, int interval_ms, QObject* parent)
    : SampleSource(parent), m_stream(std::move(stream)) {
  m_timer.setInterval(interval_ms > 0 ? interval_ms : 20);
  connect(&m_timer, &QTimer::timeout, this, &SimulatorSource::tick);
}

bool SimulatorSource::start() {
  if (m_running) return true;
  if (m_stream.finished()) {
    emit error(QStringLiteral("simulator: the simulated session has ended"));
    return false;
  }
  m_running = true;
  m_clock.start();
  m_lastMs = 0;
  beginWatching();
  setStatus(QStringLiteral("simulating (%1x)").arg(m_stream.speed()));
  m_timer.start();
  return true;
}

void SimulatorSource::stop() {
  m_timer.stop();
  endWatching();
  m_running = false;
  setStatus(m_stream.finished() ? QStringLiteral("finished") : QStringLiteral("stopped"));
}

void SimulatorSource::tick() {
  const qint64 now = m_clock.elapsed();
  const double dt = static_cast<double>(now - m_lastMs) / 1000.0;
  m_lastMs = now;
  deliver(m_stream.advance(dt));
  if (m_stream.finished()) stop();
}

// ---------------------------------------------------------------------------------------------
// Serial

SerialSource::SerialSource(QString port, DeviceProfile profile, QObject* parent)
    : SampleSource(parent), m_portName(std::move(port)), m_decoder(profile) {
  setStallTimeout(profile.stall_s);
}

SerialSource::~SerialSource() { stop(); }

bool SerialSource::start() {
  if (m_running) return true;
  if (auto problems = m_decoder.profile().validate(); !problems.empty()) {
    emit error(QStringLiteral("serial %1: device profile: %2").arg(m_portName, QString::fromStdString(problems.front())));
    return false;
  }
  m_port = new QSerialPort(this);
  m_port->setPortName(m_portName);
  m_port->setBaudRate(m_decoder.profile().baud);
  m_port->setDataBits(QSerialPort::Data8);
  m_port->setParity(QSerialPort::NoParity);
  m_port->setStopBits(QSerialPort::OneStop);
  m_port->setFlowControl(QSerialPort::NoFlowControl);
  if (!m_port->open(QIODevice::ReadOnly)) {
    const QString msg = QStringLiteral("serial %1: cannot open (%2)").arg(m_portName, m_port->errorString());
    m_port->deleteLater();
    m_port = nullptr;
    setStatus(QStringLiteral("stopped: ") + msg);
    emit error(msg);
    return false;
  }
  connect(m_port, &QSerialPort::readyRead, this, &SerialSource::onReadyRead);
  connect(m_port, &QSerialPort::errorOccurred, this, [this](QSerialPort::SerialPortError e) {
    if (e == QSerialPort::NoError || !m_port) return;
    const QString msg = QStringLiteral("serial %1: %2").arg(m_portName, m_port->errorString());
    emit error(msg);
    if (e == QSerialPort::ResourceError) {
      // The device went away (unplugged): close, the operator may start again.
      stop();
      setStatus(QStringLiteral("stopped: ") + msg);
    }
  });
  m_running = true;
  beginWatching();
  setStatus(QStringLiteral("waiting for data on %1 (%2 baud)").arg(m_portName).arg(m_decoder.profile().baud));
  return true;
}

void SerialSource::stop() {
  endWatching();
  if (m_port) {
    m_port->disconnect(this);
    m_port->close();
    m_port->deleteLater();
    m_port = nullptr;
  }
  if (m_running) setStatus(QStringLiteral("stopped"));
  m_running = false;
}

void SerialSource::onReadyRead() {
  if (!m_port) return;
  const SampleChunk chunk = m_decoder.feed(bytesOf(m_port->readAll()));
  reportMalformed(m_decoder);
  deliver(chunk);
}

// ---------------------------------------------------------------------------------------------
// UDP

UdpSource::UdpSource(quint16 port, DeviceProfile profile, QHostAddress address, QObject* parent)
    : SampleSource(parent), m_port(port), m_address(std::move(address)), m_decoder(profile) {
  setStallTimeout(profile.stall_s);
}

UdpSource::~UdpSource() { stop(); }

bool UdpSource::start() {
  if (m_running) return true;
  if (auto problems = m_decoder.profile().validate(); !problems.empty()) {
    emit error(QStringLiteral("udp port %1: device profile: %2").arg(m_port).arg(QString::fromStdString(problems.front())));
    return false;
  }
  m_socket = new QUdpSocket(this);
  if (!m_socket->bind(m_address, m_port)) {
    const QString msg = QStringLiteral("udp %1:%2: cannot listen (%3)").arg(m_address.toString()).arg(m_port).arg(m_socket->errorString());
    m_socket->deleteLater();
    m_socket = nullptr;
    setStatus(QStringLiteral("stopped: ") + msg);
    emit error(msg);
    return false;
  }
  connect(m_socket, &QUdpSocket::readyRead, this, &UdpSource::onReadyRead);
  m_running = true;
  beginWatching();
  setStatus(QStringLiteral("waiting for data on udp port %1").arg(boundPort()));
  return true;
}

void UdpSource::stop() {
  endWatching();
  if (m_socket) {
    m_socket->disconnect(this);
    m_socket->close();
    m_socket->deleteLater();
    m_socket = nullptr;
  }
  if (m_running) setStatus(QStringLiteral("stopped"));
  m_running = false;
}

quint16 UdpSource::boundPort() const { return m_socket ? m_socket->localPort() : m_port; }

void UdpSource::onReadyRead() {
  if (!m_socket) return;
  SampleChunk all = m_decoder.emptyChunk();
  auto append = [&all](const SampleChunk& part) {
    all.t_s.insert(all.t_s.end(), part.t_s.begin(), part.t_s.end());
    all.acc_m_s2.insert(all.acc_m_s2.end(), part.acc_m_s2.begin(), part.acc_m_s2.end());
    all.gyr_rad_s.insert(all.gyr_rad_s.end(), part.gyr_rad_s.begin(), part.gyr_rad_s.end());
  };
  while (m_socket->hasPendingDatagrams()) {
    const QNetworkDatagram d = m_socket->receiveDatagram();
    append(m_decoder.feed(bytesOf(d.data())));
    append(m_decoder.flushPartial());  // a datagram ends its last line
  }
  reportMalformed(m_decoder);
  deliver(all);
}

}  // namespace gimballab::ui
