#pragma once
/// \file device_source.hpp
/// The base of the GUI's live sample sources: SampleSource delivers chunks of samples
/// (core::Recording, SI units, t_s from the first sample) through SampleSource::samplesArrived,
/// so the session engine and the plots consume any source alike. The one implementation is
/// StreamSource (ui/stream_source.hpp), which reads any core live stream made by
/// core::guided::makeSource: the simulator, a serial or UDP device, a replayed recording.
///
/// A source that receives nothing for its stall timeout (a device profile's stall_s) reports
/// "no data for N s" and, when samples arrive again, "receiving again after N s".
#include <QElapsedTimer>
#include <QObject>
#include <QString>
#include <QTimer>

#include "core/recording.hpp"

namespace gimballab::ui {

/// A chunk of samples as delivered by a source: SI units, t_s in seconds since the source's
/// first sample.
using SampleChunk = core::Recording;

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
  /// Current status text ("receiving from udp 0.0.0.0:5005", "no data for 3 s", "stopped", ...).
  QString status() const { return m_status; }
  /// Samples delivered so far.
  qint64 samplesDelivered() const { return m_delivered; }
  /// Malformed lines so far (0 for the simulator).
  virtual qint64 malformedCount() const { return 0; }
  /// Silence before "no data for N s" is reported, s (finite and positive, else ignored).
  /// Default: 1.
  void setStallTimeout(double seconds);
  double stallTimeout() const { return m_stall_s; }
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

}  // namespace gimballab::ui

Q_DECLARE_METATYPE(gimballab::ui::SampleChunk)
