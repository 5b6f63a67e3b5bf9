#pragma once
/// \file device_source.hpp
/// Live sample sources for the GUI: the embedded simulator, a serial device and a UDP device.
/// All deliver chunks of samples (core::Recording, SI units, t_s from the first sample) through
/// SampleSource::samplesArrived, so the session engine and the plots consume any of them alike.
///
/// Device line protocol (serial and UDP; also resources/devices/README.md):
///   one sample per text line, ASCII, fields separated by commas, line end "\n" ("\r\n" ok):
///     t_ms,ax,ay,az,gx,gy,gz
///   t_ms   device time in milliseconds (integer or decimal), non-decreasing; a smaller value
///          than the last one is taken as a device restart (or a 32-bit wrap) and the time
///          continues from the last sample plus one nominal sample interval
///   ax..az accelerometer, gx..gz gyroscope, in the sensor frame, as numbers whose unit and
///          scale the device profile gives: value_in_unit = number * scale, with the acc unit
///          "g" or "m/s^2" and the gyr unit "deg/s" or "rad/s"
///   Empty lines and lines starting with '#' (banners, comments) are ignored. Any other line
///   that is not exactly seven finite numbers is malformed: it is counted and reported with
///   its text and line number, and the stream goes on. A line longer than 256 characters is
///   malformed as well (noise on the wire without line ends).
///   UDP: the same lines, one or more per datagram; a datagram ends its last line even
///   without "\n".
/// Device profile (resources/devices/*.json):
///   {"format": "gimballab-device", "name": "...", "baud": 115200,
///    "acc": {"unit": "g", "scale": 0.00048828125}, "gyr": {"unit": "deg/s", "scale": 0.0609756},
///    "rate_hz": 100}
/// A source that receives nothing for DeviceProfile::stall_s reports "no data for N s" and,
/// when lines arrive again, "receiving again after N s".
#include <QByteArray>
#include <QElapsedTimer>
#include <QHostAddress>
#include <QObject>
#include <QString>
#include <QTimer>
#include <optional>
#include <vector>

#include "core/protocols/simulated_stream.hpp"
#include "core/recording.hpp"
#include "core/result.hpp"

class QSerialPort;
class QUdpSocket;

namespace gimballab::ui {

/// A chunk of samples as delivered by a source: SI units, t_s in seconds since the source's
/// first sample.
using SampleChunk = core::Recording;

/// How a device's numbers become SI samples, and what to expect from it.
struct DeviceProfile {
  QString name = QStringLiteral("generic (g, deg/s)");  ///< shown in the UI
  qint32 baud = 115200;                 ///< serial baud rate. Default: 115200
  QString acc_unit = QStringLiteral("g");      ///< "g" or "m/s^2". Default: "g"
  double acc_scale = 1.0;               ///< number * scale = value in acc_unit. Default: 1
  QString gyr_unit = QStringLiteral("deg/s");  ///< "deg/s" or "rad/s". Default: "deg/s"
  double gyr_scale = 1.0;               ///< number * scale = value in gyr_unit. Default: 1
  double rate_hz = 100.0;               ///< expected sampling rate, Hz. Default: 100
  double stall_s = 1.0;                 ///< silence before "no data" is reported, s. Default: 1

  /// Factor from a line's acc number to m/s^2 (scale times 9.81 for g).
  double accToSi() const;
  /// Factor from a line's gyro number to rad/s (scale times pi/180 for deg/s).
  double gyrToSi() const;
  /// Problems with the values (unknown unit, non-positive scale, baud, rate), empty if valid.
  std::vector<std::string> validate() const;
};

/// Parses a device profile JSON text; `where` names the source in messages.
core::Result<DeviceProfile> parseDeviceProfile(const QByteArray& json, const QString& where);
/// Loads a device profile file.
core::Result<DeviceProfile> loadDeviceProfile(const QString& path);

/// One line that could not be used.
struct MalformedLine {
  qint64 line_no = 0;  ///< 1-based count of lines received (comments included)
  QString text;        ///< the line as received (cut to 256 characters)
  QString reason;      ///< why it was refused
};

/// Turns the bytes of the line protocol into sample chunks. Pure, no I/O; tested on its own.
class DeviceLineDecoder {
 public:
  explicit DeviceLineDecoder(DeviceProfile profile = {});
  /// Feeds received bytes; returns the samples of every complete line among them.
  SampleChunk feed(const QByteArray& bytes);
  /// Treats buffered bytes without a line end as a complete line (end of a datagram).
  SampleChunk flushPartial();
  /// Malformed lines since the last call.
  std::vector<MalformedLine> takeMalformed();
  /// Malformed lines in total.
  qint64 malformedCount() const { return m_malformedCount; }
  /// Good samples in total.
  qint64 sampleCount() const { return m_samples; }
  /// Device restarts (time going backwards) seen.
  int restarts() const { return m_restarts; }
  const DeviceProfile& profile() const { return m_profile; }
  /// An empty chunk with this device's metadata (format "device", rate, name).
  SampleChunk emptyChunk() const;

 private:
  void decodeLine(const QByteArray& line, SampleChunk& out);

  DeviceProfile m_profile;
  QByteArray m_buffer;
  qint64 m_lineNo = 0, m_malformedCount = 0, m_samples = 0;
  int m_restarts = 0;
  bool m_skipToLineEnd = false;  // inside an over-long line that was already reported
  std::optional<double> m_firstMs, m_lastMs;
  double m_offset_s = 0.0, m_lastT_s = 0.0;
  std::vector<MalformedLine> m_malformed;
};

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
