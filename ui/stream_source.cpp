#include "ui/stream_source.hpp"

#include "ui/log_file.hpp"

namespace gimballab::ui {

StreamSource::StreamSource(std::unique_ptr<core::io::LiveStream> stream, QObject* parent)
    : StreamSource(std::move(stream), {}, parent) {}

StreamSource::StreamSource(std::unique_ptr<core::io::LiveStream> stream, core::guided::SourceLink::Reopen reopen,
                           QObject* parent)
    : SampleSource(parent), m_link([&] {
        // A device reports silence after its profile's stall_s; the simulator and a replay
        // after the default.
        core::guided::LinkParams p;
        if (const auto* d = stream->decoder()) p.lost_after_s = d->profile().stall_s;
        return core::guided::SourceLink(std::move(stream), std::move(reopen), p);
      }()) {
  if (const auto* d = m_link.stream()->decoder()) setStallTimeout(d->profile().stall_s);
  m_timer.setInterval(20);
  connect(&m_timer, &QTimer::timeout, this, &StreamSource::readNow);
  m_linkTimer.setInterval(100);
  connect(&m_linkTimer, &QTimer::timeout, this, &StreamSource::readNow);
}

StreamSource::~StreamSource() { StreamSource::stop(); }

void StreamSource::watchDescriptor() {
  const int fd = m_link.fd();
  if (fd == m_notifierFd) return;
  delete m_notifier;
  m_notifier = nullptr;
  m_notifierFd = fd;
  if (fd < 0) return;
  m_notifier = new QSocketNotifier(static_cast<qintptr>(fd), QSocketNotifier::Read, this);
  connect(m_notifier, &QSocketNotifier::activated, this, &StreamSource::readNow);
}

bool StreamSource::start() {
  if (m_running) return true;
  if (auto r = m_link.stream()->open(); !r) {
    setStatus(tr("stopped: %1").arg(QString::fromStdString(r.error().message)));
    emit error(QString::fromStdString(r.error().message));
    return false;
  }
  m_clock.start();
  if (m_link.fd() >= 0) {
    watchDescriptor();
    m_linkTimer.start();  // silence and a device gone show without data to wake the notifier
  } else {
    m_timer.start();
  }
  m_running = true;
  setStatus(tr("receiving from %1").arg(QString::fromStdString(m_link.name())));
  beginWatching();
  return true;
}

void StreamSource::stop() {
  if (!m_running) return;
  m_running = false;
  m_timer.stop();
  m_linkTimer.stop();
  delete m_notifier;
  m_notifier = nullptr;
  m_notifierFd = -1;
  endWatching();
  m_link.close();
  setStatus(tr("stopped"));
}

qint64 StreamSource::malformedCount() const { return static_cast<qint64>(m_link.malformedCount()); }

void StreamSource::readNow() {
  if (!m_running) return;
  const double now = clock_s();
  auto chunk = m_link.poll(now, 0.0);
  for (const auto& m : m_link.takeMalformed()) {
    // The text is the bytes as received, quoted; Latin-1 shows any byte.
    const QString text = QString::fromLatin1(m.text.data(), static_cast<qsizetype>(m.text.size()));
    qCWarning(lcDevice).noquote() << m_link.name().c_str() << "line" << m.line_no << "malformed:" << m.reason.c_str();
    emit error(tr("%1: line %2 malformed (%3): \"%4\"")
                   .arg(QString::fromStdString(m_link.name()))
                   .arg(m.line_no)
                   .arg(QString::fromStdString(m.reason), text));
  }
  if (!chunk) {
    const QString why = QString::fromStdString(chunk.error().message);
    qCWarning(lcDevice).noquote() << "source failed:" << why;
    stop();
    setStatus(tr("stopped: %1").arg(why));
    emit error(why);
    return;
  }
  // A device gone has no descriptor; a reopened one has a new one.
  if (m_link.fd() != m_notifierFd) watchDescriptor();
  for (const auto& e : m_link.takeEvents()) {
    qCWarning(lcDevice).noquote() << "source" << core::guided::toString(e.kind) << ":" << e.message.c_str();
    emit linkEvent(e);
  }
  const QString status = QString::fromStdString(m_link.statusText(now));
  if (status != m_linkStatus) {
    m_linkStatus = status;
    emit linkStatusChanged(status);
  }
  if (chunk->n() > 0) deliver(*chunk);
  if (m_link.finished()) {  // a simulator or a replay at its end: no silence to report
    stop();
    setStatus(tr("finished"));
  }
}

}  // namespace gimballab::ui
