#pragma once
/// \file source_link.hpp
/// The link to the live source of a running session (docs/ALGORITHMS.md, "A device that
/// vanishes"): notices when the source falls silent or goes away, reopens a device that went
/// away, and says when it delivers again and after how long. The CLI (`session run`) and the
/// wizard (ui/stream_source) poll the source through it, so both behave alike; the session
/// (GuidedSession::sourceLost / sourceReturned) records the loss and the gap.
///
///   SourceLink link(std::move(stream), reopenSerial, params);
///   auto chunk = link.poll(now_s, 0.05);           // samples, empty while silent or gone
///   for (const auto& e : link.takeEvents()) ...    // Lost, StillLost, Reopened, Returned, Notice
///
/// A source counts as lost after `lost_after_s` of silence on the caller's clock, or at once
/// when its read fails with ErrorKind::Device (a serial port unplugged, its other end closed).
/// A source with a reopen function is then closed and reopened after 0.25 s, 0.5 s, 1 s, ...
/// (doubling up to `retry_max_s`) until it opens; a UDP socket stays open and keeps listening.
/// Pure logic over io::LiveStream; the clock is the caller's (steady, seconds).
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "core/guided/guided_setup.hpp"
#include "core/io/live_stream.hpp"
#include "core/protocols/protocol.hpp"
#include "core/recording.hpp"
#include "core/result.hpp"

namespace gimballab::core::guided {

/// Timing of a SourceLink.
struct LinkParams {
  double lost_after_s = 1.0;    ///< silence after which the source counts as lost, s
  double retry_first_s = 0.25;  ///< first wait before reopening a device that went away, s
  double retry_max_s = 2.0;     ///< longest wait between reopen attempts, s (the waits double)
  double remind_every_s = 5.0;  ///< a StillLost event this often while the source stays lost, s
};

enum class LinkEventKind {
  Lost,       ///< silent for lost_after_s, or the device went away (once per loss)
  StillLost,  ///< still nothing, every remind_every_s
  Reopened,   ///< a device that went away is open again (data may follow)
  Returned,   ///< samples again after a loss; silent_s is the whole time without data
  Notice,     ///< what the source noticed for the operator (a second UDP sender ignored)
};

/// What the link noticed; the message names the source and how long it has been silent.
struct LinkEvent {
  LinkEventKind kind = LinkEventKind::Lost;
  double silent_s = 0.0;  ///< time since the last sample (or since the start, before any)
  std::string message;
};

/// "lost", "still_lost", "reopened", "returned", "notice".
const char* toString(LinkEventKind kind);

class SourceLink {
 public:
  /// Makes and opens a new stream of the same device.
  using Reopen = std::function<Result<std::unique_ptr<io::LiveStream>>()>;
  /// `stream` is open; `reopen` may be empty (a failing read then ends the link with its error).
  SourceLink(std::unique_ptr<io::LiveStream> stream, Reopen reopen, LinkParams params = {});
  SourceLink(SourceLink&&) noexcept;
  SourceLink& operator=(SourceLink&&) noexcept;
  ~SourceLink();

  /// Reads the source at `now_s` (waiting up to `max_wait_s` for data while it is open; while
  /// it is gone, waiting until the next reopen attempt at most) and returns the samples that
  /// came (empty while silent or gone). Errors: those reopening cannot cure (a socket failing
  /// with Io, a stream not open), and a Device error when there is no reopen function.
  Result<Recording> poll(double now_s, double max_wait_s);
  /// Events since the last call, in order.
  std::vector<LinkEvent> takeEvents();

  /// The source counts as lost (silent past lost_after_s or gone) and has not delivered since.
  bool lost() const { return m_lost; }
  /// A stream is open (false while a device that went away is being reopened).
  bool connected() const { return m_stream != nullptr; }
  /// Seconds since the last sample (since the first poll before any sample) at `now_s`.
  double silentFor(double now_s) const;
  /// One line for a status display while lost, e.g. "udp 0.0.0.0:5005: no data for 4 s;
  /// waiting for the device to come back"; empty while data comes.
  std::string statusText(double now_s) const;
  /// Reopen attempts of the current loss (0 while connected or never gone).
  int reopenAttempts() const { return m_attempts; }
  /// Whether any sample came.
  bool hadData() const { return m_hadData; }

  /// The stream now, or nullptr while a device is being reopened.
  io::LiveStream* stream() { return m_stream.get(); }
  const io::LiveStream* stream() const { return m_stream.get(); }
  /// The source's name: the open stream's (a UDP port bound when it opens shows its number),
  /// kept while it is gone.
  std::string name() const { return m_stream ? m_stream->name() : m_name; }
  /// The descriptor of the open stream (-1 while gone or for streams without one).
  int fd() const { return m_stream ? m_stream->fd() : -1; }
  /// Counter drops and malformed lines of every stream the link had, added up.
  std::int64_t counterDrops() const;
  std::size_t malformedCount() const;
  std::vector<io::MalformedLine> takeMalformed();
  /// The senders the stream ignores (UDP: every sender but the device's).
  std::vector<io::LiveStream::IgnoredSender> ignoredSenders() const {
    return m_stream ? m_stream->ignoredSenders() : std::vector<io::LiveStream::IgnoredSender>{};
  }
  /// The stream has delivered everything (simulator, replay).
  bool finished() const { return m_stream && m_stream->finished(); }
  /// Closes the stream (no reopening afterwards).
  void close();

 private:
  void goneAt(double now_s, const std::string& why);
  void tryReopen(double now_s);
  void event(LinkEventKind kind, double now_s, std::string message);

  std::unique_ptr<io::LiveStream> m_stream;
  Reopen m_reopen;
  LinkParams m_p;
  std::string m_name;
  std::vector<LinkEvent> m_events;
  bool m_started = false, m_hadData = false, m_lost = false, m_closed = false, m_reopened = false;
  double m_lastData_s = 0.0;     // the last sample (or the first poll)
  double m_nextRemind_s = 0.0;   // the next StillLost
  double m_nextTry_s = 0.0;      // the next reopen attempt
  double m_retry_s = 0.0;        // the current wait between attempts
  int m_attempts = 0;
  std::string m_goneWhy;         // the error of the read that failed
  std::string m_lastOpenError;   // of the last failed reopen
  std::int64_t m_dropsBefore = 0;     // of the streams closed before
  std::size_t m_malformedBefore = 0;  // likewise
};

/// The reopen function for a session's source: a new serial port stream of `setup` (made by
/// makeSource); empty for the other kinds (a UDP socket keeps listening; a simulator or a
/// replay never goes away; a Bluetooth LE link ends the run, resumable).
SourceLink::Reopen reopenFor(const GuidedSessionSetup& setup, const protocols::Protocol& protocol);

}  // namespace gimballab::core::guided
