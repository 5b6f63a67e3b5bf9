#include "ui/stream_source.hpp"

#include "ui/log_file.hpp"

namespace gimballab::ui {

StreamSource::StreamSource(std::unique_ptr<core::io::LiveStream> stream, QObject* parent)
    : SampleSource(parent), m_stream(std::move(stream)) {
  // A device reports silence after its profile's stall_s; the simulator and a replay after
  // the default.
  if (const auto* d = m_stream->decoder()) setStallTimeout(d->profile().stall_s);
  m_timer.setInterval(20);
  connect(&m_timer, &QTimer::timeout, this, &StreamSource::readNow);
}

StreamSource::~StreamSource() { StreamSource::stop(); }

bool StreamSource::start() {
  if (m_running) return true;
  if (auto r = m_stream->open(); !r) {
    setStatus(tr("stopped: %1").arg(QString::fromStdString(r.error().message)));
    emit error(QString::fromStdString(r.error().message));
    return false;
  }
  if (m_stream->fd() >= 0) {
    m_notifier =
        new QSocketNotifier(static_cast<qintptr>(m_stream->fd()), QSocketNotifier::Read, this);
    connect(m_notifier, &QSocketNotifier::activated, this, &StreamSource::readNow);
  } else {
    m_timer.start();
  }
  m_running = true;
  setStatus(tr("receiving from %1").arg(QString::fromStdString(m_stream->name())));
  beginWatching();
  return true;
}

void StreamSource::stop() {
  if (!m_running) return;
  m_running = false;
  m_timer.stop();
  delete m_notifier;
  m_notifier = nullptr;
  endWatching();
  m_stream->close();
  setStatus(tr("stopped"));
}

qint64 StreamSource::malformedCount() const {
  const auto* d = m_stream->decoder();
  return d ? static_cast<qint64>(d->malformedCount()) : 0;
}

void StreamSource::readNow() {
  if (!m_running) return;
  auto chunk = m_stream->read(0.0);
  for (const auto& m : m_stream->takeMalformed()) {
    // The text is the bytes as received, quoted; Latin-1 shows any byte.
    const QString text = QString::fromLatin1(m.text.data(), static_cast<qsizetype>(m.text.size()));
    qCWarning(lcDevice).noquote() << m_stream->name().c_str() << "line" << m.line_no << "malformed:" << m.reason.c_str();
    emit error(tr("%1: line %2 malformed (%3): \"%4\"")
                   .arg(QString::fromStdString(m_stream->name()))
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
  if (chunk->n() > 0) deliver(*chunk);
  if (m_stream->finished()) {  // a simulator or a replay at its end: no silence to report
    stop();
    setStatus(tr("finished"));
  }
}

}  // namespace gimballab::ui
