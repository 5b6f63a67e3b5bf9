#pragma once
/// \file device_source.hpp
/// Live sample sources for the GUI: the embedded simulator, a serial device and a UDP device.
/// All deliver chunks of samples (core::Recording, SI units, t_s from the first sample) through
/// SampleSource::samplesArrived, so the session engine and the plots consume any of them alike.
///
/// The line protocol and the device profile are core's (core/io/device_lines.hpp, also
/// resources/devices/README.md); these sources only move bytes from Qt's serial port and UDP
/// socket into core::io::DeviceLineDecoder.
/// A source that receives nothing for DeviceProfile::stall_s reports "no data for N s" and,
/// when lines arrive again, "receiving again after N s".
#include <QElapsedTimer>
#include <QHostAddress>
#include <QObject>
#include <QString>
#include <QTimer>

#include "core/io/device_lines.hpp"
#include "core/protocols/simulated_stream.hpp"
#include "core/recording.hpp"
#include "core/result.hpp"

class QSerialPort;
class QUdpSocket;

namespace gimballab::ui {

/// A chunk of samples as delivered by a source: SI units, t_s in seconds since the source's
/// first sample.
using SampleChunk = core::Recording;

/// How a device's numbers become SI samples (core's profile, std::string fields).
using DeviceProfile = core::io::DeviceProfile;
/// One line that could not be used (its text as received, bytes).
using MalformedLine = core::io::MalformedLine;
/// The line decoder of core.
using DeviceLineDecoder = core::io::DeviceLineDecoder;

/// Loads a device profile file (core::io::loadDeviceProfile with a QString path).
core::Result<DeviceProfile> loadDeviceProfile(const QString& path);

/// A live source of samples. Subclasses call deliver() with decoded chunks; the base class
/// watches for silence and reports it.
class SampleSource : public QObject {
  Q_OBJECT
 public:
  explicit SampleSource(QObject* parent = nullptr);
  ~SampleSource() override;
  /// Opens the device / starts the timer. False (and error()) if it cannot.
  virtual bool start() = 0;
  /// Closes the device / stops the timer.
  virtual void stop() = 0;
  /// Whether the source is started.
  bool isRunning() const { return m_running; }
  /// Current status text ("receiving 100 Hz", "no data for 3 s", "stopped", ...).
  QString status() const { return m_status; }
  /// Samples delivered so far.
  qint64 samplesDelivered() const { return m_delivered; }
  /// Malformed lines so far (0 for the simulator).
  virtual qint64 malformedCount() const { return 0; }
  /// Silence before "no data for N s" is reported, s. Default: 1.
  void setStallTimeout(double seconds);
  /// True while the source is silent for longer than the stall timeout.
  bool isStalled() const { return m_stalled; }

 signals:
  /// New samples (never empty).
  void samplesArrived(const gimballab::ui::SampleChunk& chunk);
  /// The status text changed.
  void statusChanged(const QString& status);
  /// A problem: a malformed line (with its text), a device error. The source keeps going
  /// unless it also stops (statusChanged "stopped: ...").
  void error(const QString& message);
  /// Silence longer than the stall timeout began (seconds silent so far) / ended.
  void stalled(double silent_s);
  void recovered(double silent_s);

 protected:
  /// Emits samplesArrived for a non-empty chunk and notes that data came.
  void deliver(const SampleChunk& chunk);
  /// Reports the malformed lines of a decoder through error().
  void reportMalformed(DeviceLineDecoder& decoder);
  void setStatus(const QString& s);
  /// Starts / stops the silence watchdog (call from start() / stop()).
  void beginWatching();
  void endWatching();
  bool m_running = false;

 private:
  void checkSilence();

  QString m_status = QStringLiteral("stopped");
  qint64 m_delivered = 0;
  QTimer m_watchdog;
  QElapsedTimer m_sinceData;
  double m_stall_s = 1.0;
  bool m_stalled = false;
  int m_reportedWhole_s = 0;
};

/// The embedded simulator as a live source: a QTimer pulls the samples of the elapsed wall
/// time (times the speed factor) from a core::protocols::SimulatedStream.
class SimulatorSource : public SampleSource {
  Q_OBJECT
 public:
  /// `interval_ms`: timer period. Default: 20 (50 chunks per second).
  explicit SimulatorSource(core::protocols::SimulatedStream stream, int interval_ms = 20, QObject* parent = nullptr);
  bool start() override;
  void stop() override;
  /// Replay speed (1 = real time).
  void setSpeed(double factor) { m_stream.setSpeed(factor); }
  /// Manual mode: where the interactive dials point.
  bool setTargetDials(const core::gimbal::DialAngles& d) { return m_stream.setTargetDials(d); }
  const core::protocols::SimulatedStream& stream() const { return m_stream; }

 private:
  void tick();
  core::protocols::SimulatedStream m_stream;
  QTimer m_timer;
  QElapsedTimer m_clock;
  qint64 m_lastMs = 0;
};

/// A device on a serial port (USB CDC, FTDI, ...) speaking the line protocol.
class SerialSource : public SampleSource {
  Q_OBJECT
 public:
  /// `port`: a port name ("ttyACM0") or a path ("/dev/pts/3").
  SerialSource(QString port, DeviceProfile profile, QObject* parent = nullptr);
  ~SerialSource() override;
  bool start() override;
  void stop() override;
  qint64 malformedCount() const override { return m_decoder.malformedCount(); }
  const DeviceLineDecoder& decoder() const { return m_decoder; }

 private:
  void onReadyRead();
  QString m_portName;
  QSerialPort* m_port = nullptr;
  DeviceLineDecoder m_decoder;
};

/// A device sending the line protocol in UDP datagrams to a local port.
class UdpSource : public SampleSource {
  Q_OBJECT
 public:
  /// Listens on `address`:`port` (port 0: any free port, see boundPort()).
  UdpSource(quint16 port, DeviceProfile profile, QHostAddress address = QHostAddress::Any, QObject* parent = nullptr);
  ~UdpSource() override;
  bool start() override;
  void stop() override;
  qint64 malformedCount() const override { return m_decoder.malformedCount(); }
  /// The port actually bound (after start()).
  quint16 boundPort() const;
  const DeviceLineDecoder& decoder() const { return m_decoder; }

 private:
  void onReadyRead();
  quint16 m_port;
  QHostAddress m_address;
  QUdpSocket* m_socket = nullptr;
  DeviceLineDecoder m_decoder;
};

}  // namespace gimballab::ui

Q_DECLARE_METATYPE(gimballab::ui::SampleChunk)
