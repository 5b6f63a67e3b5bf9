#include "ui/device_source.hpp"

#include <QFile>
#include <QJsonDocument>
#include <QJsonObject>
#include <QNetworkDatagram>
#include <QSerialPort>
#include <QUdpSocket>
#include <cmath>

#include "core/math/rotation.hpp"

namespace gimballab::ui {

namespace {
constexpr int kMaxLine = 256;

std::string str(const QString& s) { return s.toStdString(); }
}  // namespace

// ---------------------------------------------------------------------------------------------
// Profile

double DeviceProfile::accToSi() const { return acc_scale * (acc_unit == QLatin1String("g") ? core::math::kGravity_m_s2 : 1.0); }

double DeviceProfile::gyrToSi() const { return gyr_scale * (gyr_unit == QLatin1String("deg/s") ? core::math::kRadPerDeg : 1.0); }

std::vector<std::string> DeviceProfile::validate() const {
  std::vector<std::string> p;
  if (acc_unit != QLatin1String("g") && acc_unit != QLatin1String("m/s^2"))
    p.push_back("acc unit must be \"g\" or \"m/s^2\", not \"" + str(acc_unit) + "\"");
  if (gyr_unit != QLatin1String("deg/s") && gyr_unit != QLatin1String("rad/s"))
    p.push_back("gyr unit must be \"deg/s\" or \"rad/s\", not \"" + str(gyr_unit) + "\"");
  if (!std::isfinite(acc_scale) || acc_scale <= 0.0) p.push_back("acc scale must be a positive number");
  if (!std::isfinite(gyr_scale) || gyr_scale <= 0.0) p.push_back("gyr scale must be a positive number");
  if (baud <= 0) p.push_back("baud must be positive");
  if (!std::isfinite(rate_hz) || rate_hz <= 0.0) p.push_back("rate_hz must be a positive number");
  if (!std::isfinite(stall_s) || stall_s <= 0.0) p.push_back("stall_s must be a positive number");
  return p;
}

core::Result<DeviceProfile> parseDeviceProfile(const QByteArray& json, const QString& where) {
  const std::string w = str(where);
  QJsonParseError err;
  const QJsonDocument doc = QJsonDocument::fromJson(json, &err);
  if (err.error != QJsonParseError::NoError)
    return core::fail(w + ": not valid JSON (" + str(err.errorString()) + " at offset " + std::to_string(err.offset) + ")");
  if (!doc.isObject()) return core::fail(w + ": a device profile must be a JSON object");
  const QJsonObject o = doc.object();
  if (o.contains(QLatin1String("format")) && o.value(QLatin1String("format")).toString() != QLatin1String("gimballab-device"))
    return core::fail(w + ": 'format' must be \"gimballab-device\"");
  DeviceProfile p;
  if (!o.value(QLatin1String("name")).isString() || o.value(QLatin1String("name")).toString().isEmpty())
    return core::fail(w + ": missing field 'name' (a non-empty string)");
  p.name = o.value(QLatin1String("name")).toString();
  auto number = [&](const QJsonObject& obj, const char* key, const std::string& ctx, double dflt, bool required,
                    double& out) -> core::Result<void> {
    const QJsonValue v = obj.value(QLatin1String(key));
    if (v.isUndefined()) {
      if (required) return core::fail(w + ": missing field '" + ctx + key + "'");
      out = dflt;
      return {};
    }
    if (!v.isDouble()) return core::fail(w + ": field '" + ctx + key + "' must be a number");
    out = v.toDouble();
    return {};
  };
  double baud = 0, rate = 0, stall = 0;
  if (auto r = number(o, "baud", "", 115200, false, baud); !r) return std::unexpected(r.error());
  if (auto r = number(o, "rate_hz", "", 0, true, rate); !r) return std::unexpected(r.error());
  if (auto r = number(o, "stall_s", "", 1.0, false, stall); !r) return std::unexpected(r.error());
  if (baud != std::floor(baud) || baud <= 0 || baud > 1e8) return core::fail(w + ": field 'baud' must be a positive integer");
  p.baud = static_cast<qint32>(baud);
  p.rate_hz = rate;
  p.stall_s = stall;
  for (const char* sensor : {"acc", "gyr"}) {
    const QJsonValue v = o.value(QLatin1String(sensor));
    if (!v.isObject()) return core::fail(w + ": missing object '" + sensor + "' {unit, scale}");
    const QJsonObject so = v.toObject();
    if (!so.value(QLatin1String("unit")).isString()) return core::fail(w + ": missing field '" + sensor + ".unit'");
    double scale = 1.0;
    if (auto r = number(so, "scale", std::string(sensor) + ".", 1.0, true, scale); !r) return std::unexpected(r.error());
    if (std::string(sensor) == "acc") {
      p.acc_unit = so.value(QLatin1String("unit")).toString();
      p.acc_scale = scale;
    } else {
      p.gyr_unit = so.value(QLatin1String("unit")).toString();
      p.gyr_scale = scale;
    }
  }
  if (auto problems = p.validate(); !problems.empty()) return core::fail(w + ": " + problems.front());
  return p;
}

core::Result<DeviceProfile> loadDeviceProfile(const QString& path) {
  QFile f(path);
  if (!f.open(QIODevice::ReadOnly)) return core::fail(str(path) + ": cannot open device profile (" + str(f.errorString()) + ")");
  return parseDeviceProfile(f.readAll(), path);
}

// ---------------------------------------------------------------------------------------------
// Line decoder

DeviceLineDecoder::DeviceLineDecoder(DeviceProfile profile) : m_profile(std::move(profile)) {}

SampleChunk DeviceLineDecoder::emptyChunk() const {
  SampleChunk c;
  c.format = "device";
  c.rate_hz = m_profile.rate_hz;
  c.metadata["device"] = str(m_profile.name);
  return c;
}

SampleChunk DeviceLineDecoder::feed(const QByteArray& bytes) {
  SampleChunk out = emptyChunk();
  m_buffer.append(bytes);
  qsizetype from = 0;
  for (;;) {
    const qsizetype nl = m_buffer.indexOf('\n', from);
    if (nl < 0) break;
    decodeLine(m_buffer.mid(from, nl - from), out);
    from = nl + 1;
  }
  m_buffer.remove(0, from);
  if (m_buffer.size() > kMaxLine) {
    // No line end in sight: count it once and resynchronise at the next line end.
    ++m_lineNo;
    ++m_malformedCount;
    m_malformed.push_back({m_lineNo, QString::fromLatin1(m_buffer.left(kMaxLine)),
                           QStringLiteral("line longer than %1 characters without a line end").arg(kMaxLine)});
    m_buffer.clear();
    m_skipToLineEnd = true;
  }
  return out;
}

SampleChunk DeviceLineDecoder::flushPartial() {
  SampleChunk out = emptyChunk();
  if (!m_buffer.isEmpty()) decodeLine(m_buffer, out);
  m_buffer.clear();
  m_skipToLineEnd = false;
  return out;
}

void DeviceLineDecoder::decodeLine(const QByteArray& raw, SampleChunk& out) {
  if (m_skipToLineEnd) {
    // The rest of an over-long line, already reported.
    m_skipToLineEnd = false;
    return;
  }
  QByteArray line = raw;
  if (line.endsWith('\r')) line.chop(1);
  ++m_lineNo;
  const QByteArray trimmed = line.trimmed();
  if (trimmed.isEmpty() || trimmed.startsWith('#')) return;
  auto reject = [&](const QString& why) {
    ++m_malformedCount;
    m_malformed.push_back({m_lineNo, QString::fromLatin1(line.left(kMaxLine)), why});
  };
  if (line.size() > kMaxLine) return reject(QStringLiteral("line longer than %1 characters").arg(kMaxLine));
  const QList<QByteArray> fields = trimmed.split(',');
  if (fields.size() != 7)
    return reject(QStringLiteral("expected 7 fields t_ms,ax,ay,az,gx,gy,gz, got %1").arg(fields.size()));
  double v[7];
  for (int i = 0; i < 7; ++i) {
    bool ok = false;
    v[i] = fields[i].trimmed().toDouble(&ok);
    if (!ok || !std::isfinite(v[i])) return reject(QStringLiteral("field %1 is not a finite number").arg(i + 1));
  }
  const double t_ms = v[0];
  if (!m_firstMs) m_firstMs = t_ms;
  if (m_lastMs && t_ms < *m_lastMs) {
    // Device restart or counter wrap: continue the time axis one sample after the last one.
    ++m_restarts;
    m_firstMs = t_ms;
    m_offset_s = m_lastT_s + 1.0 / m_profile.rate_hz;
  }
  m_lastMs = t_ms;
  const double t_s = (t_ms - *m_firstMs) / 1000.0 + m_offset_s;
  m_lastT_s = t_s;
  const double a = m_profile.accToSi(), g = m_profile.gyrToSi();
  out.t_s.push_back(t_s);
  out.acc_m_s2.emplace_back(v[1] * a, v[2] * a, v[3] * a);
  out.gyr_rad_s.emplace_back(v[4] * g, v[5] * g, v[6] * g);
  ++m_samples;
}

std::vector<MalformedLine> DeviceLineDecoder::takeMalformed() {
  std::vector<MalformedLine> out;
  out.swap(m_malformed);
  return out;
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
  for (const auto& m : decoder.takeMalformed())
    emit error(QStringLiteral("line %1 malformed (%2): \"%3\"").arg(m.line_no).arg(m.reason, m.text));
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
  const SampleChunk chunk = m_decoder.feed(m_port->readAll());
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
    append(m_decoder.feed(d.data()));
    append(m_decoder.flushPartial());  // a datagram ends its last line
  }
  reportMalformed(m_decoder);
  deliver(all);
}

}  // namespace gimballab::ui
