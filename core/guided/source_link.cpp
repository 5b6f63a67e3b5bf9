#include "core/guided/source_link.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <thread>

#include "core/guided/source_factory.hpp"

namespace gimballab::core::guided {

namespace {

std::string seconds(double s, int prec = 1) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.*f s", prec, s);
  return buf;
}

}  // namespace

const char* toString(LinkEventKind kind) {
  switch (kind) {
    case LinkEventKind::Lost: return "lost";
    case LinkEventKind::StillLost: return "still_lost";
    case LinkEventKind::Reopened: return "reopened";
    case LinkEventKind::Returned: return "returned";
    case LinkEventKind::Notice: return "notice";
  }
  return "lost";
}

SourceLink::SourceLink(std::unique_ptr<io::LiveStream> stream, Reopen reopen, LinkParams params)
    : m_stream(std::move(stream)), m_reopen(std::move(reopen)), m_p(params) {
  m_name = m_stream ? m_stream->name() : std::string("source");
  if (!(m_p.lost_after_s > 0.0)) m_p.lost_after_s = 1.0;
  if (!(m_p.retry_first_s > 0.0)) m_p.retry_first_s = 0.25;
  m_p.retry_max_s = std::max(m_p.retry_max_s, m_p.retry_first_s);
  if (!(m_p.remind_every_s > 0.0)) m_p.remind_every_s = 5.0;
}

SourceLink::SourceLink(SourceLink&&) noexcept = default;
SourceLink& SourceLink::operator=(SourceLink&&) noexcept = default;
SourceLink::~SourceLink() = default;

double SourceLink::silentFor(double now_s) const { return m_started ? std::max(0.0, now_s - m_lastData_s) : 0.0; }

void SourceLink::event(LinkEventKind kind, double now_s, std::string message) {
  m_events.push_back({kind, silentFor(now_s), std::move(message)});
}

std::vector<LinkEvent> SourceLink::takeEvents() { return std::exchange(m_events, {}); }

std::int64_t SourceLink::counterDrops() const { return m_dropsBefore + (m_stream ? m_stream->counterDrops() : 0); }

std::size_t SourceLink::malformedCount() const {
  const auto* d = m_stream ? m_stream->decoder() : nullptr;
  return m_malformedBefore + (d ? d->malformedCount() : 0);
}

std::vector<io::MalformedLine> SourceLink::takeMalformed() {
  return m_stream ? m_stream->takeMalformed() : std::vector<io::MalformedLine>{};
}

void SourceLink::close() {
  if (m_stream) m_stream->close();
  m_closed = true;
}

std::string SourceLink::statusText(double now_s) const {
  if (!m_lost) return {};
  const std::string silent = seconds(std::floor(silentFor(now_s)), 0);
  // The errors start with the source's name: said once.
  const auto own = [this](const std::string& e) {
    return e.rfind(m_name + ": ", 0) == 0 ? e.substr(m_name.size() + 2) : e;
  };
  if (!m_stream) {
    std::string s = m_name + ": gone " + silent + " ago (" + own(m_goneWhy) + "); reopening it";
    if (m_attempts > 0) s += ", attempt " + std::to_string(m_attempts);
    if (!m_lastOpenError.empty()) s += " (" + own(m_lastOpenError) + ")";
    return s;
  }
  if (m_reopened) return m_name + ": open again, no data for " + silent + "; waiting for the device to come back";
  return m_name + ": no data for " + silent + "; waiting for the device to come back";
}

void SourceLink::goneAt(double now_s, const std::string& why) {
  m_dropsBefore += m_stream->counterDrops();
  if (const auto* d = m_stream->decoder()) m_malformedBefore += d->malformedCount();
  m_stream->close();
  m_stream.reset();
  m_goneWhy = why;
  m_lastOpenError.clear();
  m_attempts = 0;
  m_retry_s = m_p.retry_first_s;
  m_nextTry_s = now_s + m_retry_s;
  const std::string text = why + "; reopening it every " + seconds(m_p.retry_max_s, 0) + " at most until it is back";
  m_nextRemind_s = now_s + m_p.remind_every_s;
  event(m_lost ? LinkEventKind::StillLost : LinkEventKind::Lost, now_s, text);
  m_lost = true;
}

void SourceLink::tryReopen(double now_s) {
  ++m_attempts;
  auto s = m_reopen();
  if (!s) {
    m_lastOpenError = s.error().message;
    m_retry_s = std::min(2.0 * m_retry_s, m_p.retry_max_s);
    m_nextTry_s = now_s + m_retry_s;
    return;
  }
  m_stream = std::move(*s);
  m_reopened = true;
  event(LinkEventKind::Reopened, now_s,
        m_name + ": open again after " + seconds(silentFor(now_s)) + " (" + std::to_string(m_attempts) +
            (m_attempts == 1 ? " attempt" : " attempts") + "); waiting for its data");
  m_attempts = 0;
  m_lastOpenError.clear();
}

Result<Recording> SourceLink::poll(double now_s, double max_wait_s) {
  if (m_closed) return fail(ErrorKind::State, m_name + ": closed", {m_name, {}, {}, {}});
  if (m_stream) m_name = m_stream->name();  // as opened (a bound port), for the messages
  if (!m_started) {
    m_started = true;
    m_lastData_s = now_s;
  }
  Recording chunk;
  if (!m_stream) {
    // Gone: wait for the next attempt (at most max_wait_s), then try.
    const double wait = std::min(max_wait_s, m_nextTry_s - now_s);
    if (wait > 0.0) {
      std::this_thread::sleep_for(std::chrono::duration<double>(wait));
      now_s += wait;
    }
    if (now_s >= m_nextTry_s) tryReopen(now_s);
  } else {
    auto r = m_stream->read(max_wait_s);
    for (auto& n : m_stream->takeNotices()) event(LinkEventKind::Notice, now_s, std::move(n));
    if (!r) {
      if (r.error().kind != ErrorKind::Device || !m_reopen) return std::unexpected(r.error());
      goneAt(now_s, r.error().message);
    } else {
      chunk = std::move(*r);
    }
  }
  if (chunk.n() > 0) {
    if (m_lost)
      event(LinkEventKind::Returned, now_s,
            m_name + ": receiving again after " + seconds(silentFor(now_s)) + " without data");
    m_lost = false;
    m_reopened = false;
    m_hadData = true;
    m_lastData_s = now_s;
    return chunk;
  }
  const double silent = silentFor(now_s);
  if (!m_lost && silent > m_p.lost_after_s) {
    m_lost = true;
    m_nextRemind_s = now_s + m_p.remind_every_s;
    event(LinkEventKind::Lost, now_s,
          m_name + (m_hadData ? ": no data for " : ": no data yet after ") + seconds(silent) +
              "; waiting for the device to come back");
  } else if (m_lost && now_s >= m_nextRemind_s) {
    m_nextRemind_s = now_s + m_p.remind_every_s;
    event(LinkEventKind::StillLost, now_s, m_name + ": still no data after " + seconds(std::floor(silent), 0));
  }
  return chunk;
}

SourceLink::Reopen reopenFor(const GuidedSessionSetup& setup, const protocols::Protocol& protocol) {
  if (setup.source.kind != SourceKind::Serial) return {};
  return [setup, protocol]() { return makeSource(setup, protocol); };
}

}  // namespace gimballab::core::guided
