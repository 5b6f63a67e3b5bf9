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
/// closed) stops the source with an error naming the port. A line device's stall timeout is
/// its profile's stall_s.
#include <QSocketNotifier>
#include <QTimer>
#include <memory>

#include "core/io/live_stream.hpp"
#include "ui/device_source.hpp"

namespace gimballab::ui {

/// A core live stream read from the event loop.
class StreamSource : public SampleSource {
  Q_OBJECT
 public:
  /// Takes an opened stream.
  explicit StreamSource(std::unique_ptr<core::io::LiveStream> stream, QObject* parent = nullptr);
  ~StreamSource() override;
  bool start() override;
  void stop() override;
  qint64 malformedCount() const override;
  /// The stream (for the simulator's dials and the decoder's counts).
  core::io::LiveStream& stream() { return *m_stream; }
  const core::io::LiveStream& stream() const { return *m_stream; }

 private:
  void readNow();
  std::unique_ptr<core::io::LiveStream> m_stream;
  QSocketNotifier* m_notifier = nullptr;
  QTimer m_timer;
};

}  // namespace gimballab::ui
