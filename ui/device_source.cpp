#include "ui/device_source.hpp"

#include <cmath>

#include "ui/log_file.hpp"

namespace gimballab::ui {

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
  qCInfo(lcDevice).noquote() << "source:" << s;  // started, receiving, silent, stopped, failing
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

}  // namespace gimballab::ui
