#pragma once
/// \file stream_source.hpp
/// Any core live stream (core/io/live_stream.hpp: UDP, serial; core/guided/source_factory.hpp:
/// the simulator, a replayed recording) as a SampleSource for the GUI: read when its
/// descriptor becomes readable (QSocketNotifier), or every 20 ms for streams without one (the
/// simulator, a replay). The stream is made by core::guided::makeSource, the one factory for
/// every source kind, so the wizard and `gimballab-cli session run` read the same sources.
///
/// Malformed lines are reported through error() with the stream's name, the line number, the
/// reason and the line's text in quotes; a device that goes away (unplugged, the other end
/// closed) stops the source with an error naming the port, unless the source was made with a
/// reopen function (a guided session's serial port, core::guided::reopenFor): it is then
/// reopened with doubling waits until it is back. The source's link (core/guided/source_link)
/// reports a source lost after its stall timeout (a line device's profile stall_s) through
/// linkEvent() and linkStatusChanged(), read at least every 100 ms.
#include <QElapsedTimer>
#include <QSocketNotifier>
#include <QTimer>
#include <memory>

#include "core/guided/source_link.hpp"
#include "core/io/live_stream.hpp"
#include "ui/device_source.hpp"

namespace gimballab::ui {

/// A core live stream read from the event loop.
class StreamSource : public SampleSource {
  Q_OBJECT
 public:
  /// Takes an opened stream.
  explicit StreamSource(std::unique_ptr<core::io::LiveStream> stream, QObject* parent = nullptr);
  /// With `reopen`: a device that goes away is reopened until it is back.
  StreamSource(std::unique_ptr<core::io::LiveStream> stream, core::guided::SourceLink::Reopen reopen,
               QObject* parent = nullptr);
  ~StreamSource() override;
  bool start() override;
  void stop() override;
  qint64 malformedCount() const override;
  /// The stream (for the simulator's dials and the decoder's counts). A source with a reopen
  /// function has none while its device is away: use hasStream() first.
  core::io::LiveStream& stream() { return *m_link.stream(); }
  const core::io::LiveStream& stream() const { return *m_link.stream(); }
  bool hasStream() const { return m_link.stream() != nullptr; }
  /// The samples the device's counter shows missing, over every reopening.
  std::int64_t counterDrops() const { return m_link.counterDrops(); }
  /// The link's status line while the source is lost ("udp 0.0.0.0:5005: no data for 4 s;
  /// waiting for the device to come back"), empty while data comes.
  QString linkStatus() const { return m_linkStatus; }
  /// The source's name ("udp 0.0.0.0:5005").
  QString sourceName() const { return QString::fromStdString(m_link.name()); }

 signals:
  /// The link noticed a loss, a reminder, a reopened port or data again (before the samples
  /// that ended the loss are delivered).
  void linkEvent(const gimballab::core::guided::LinkEvent& event);
  /// linkStatus() changed (also to empty when data comes again).
  void linkStatusChanged(const QString& status);

 private:
  void readNow();
  double clock_s() const { return static_cast<double>(m_clock.nsecsElapsed()) * 1e-9; }
  void watchDescriptor();
  core::guided::SourceLink m_link;
  QSocketNotifier* m_notifier = nullptr;
  int m_notifierFd = -1;
  QTimer m_timer;
  QTimer m_linkTimer;  // reads the link while it is silent or away
  QElapsedTimer m_clock;
  QString m_linkStatus;
};

}  // namespace gimballab::ui
