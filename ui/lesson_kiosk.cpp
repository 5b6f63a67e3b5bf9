#include "ui/lesson_kiosk.hpp"

#include <QDir>
#include <QLabel>
#include <QTimer>
#include <QVBoxLayout>
#include <filesystem>

#include "core/guided/guided_setup.hpp"
#include "ui/report_writer.hpp"
#include "ui/session_wizard.hpp"

namespace gimballab::ui {

namespace fs = std::filesystem;

KioskDemo::KioskDemo(KioskOptions options, QWidget* parent) : QWidget(parent), m_o(std::move(options)) {
  if (m_o.out_dir.isEmpty()) m_o.out_dir = QDir::temp().filePath(QStringLiteral("gimballab-kiosk"));
  m_banner = new QLabel(this);
  m_banner->setWordWrap(true);
  m_banner->setMinimumHeight(70);
  m_banner->setStyleSheet(QStringLiteral("font-size:16pt; padding:8px; background:#1f3a5f; color:white;"));
  m_wizard = new SessionWizard(this);
  m_wizard->setResumePrompt(false);
  m_wizard->setProtocol(m_o.protocol);
  m_wizard->setSource(core::guided::SourceKind::Simulator, m_o.speed);
  m_wizard->setSimulation(m_o.simulation);
  m_wizard->setSensorId(QStringLiteral("KIOSK-1"));
  m_wizard->setOperatorName(tr("automatic operator"));
  m_next = new QTimer(this);
  m_next->setSingleShot(true);
  connect(m_next, &QTimer::timeout, this, &KioskDemo::start);
  connect(m_wizard, &SessionWizard::finished, this, &KioskDemo::onFinished);
  auto* lay = new QVBoxLayout(this);
  lay->setContentsMargins(0, 0, 0, 0);
  lay->addWidget(m_banner);
  lay->addWidget(m_wizard, 1);
}

QString KioskDemo::banner() const { return m_banner->text(); }

void KioskDemo::start() {
  // One session at a time is kept: the folder of the last one is emptied first.
  const fs::path dir = fs::path(m_o.out_dir.toStdString()) / "current";
  std::error_code ec;
  fs::remove_all(dir, ec);
  fs::create_directories(dir / "sessions", ec);
  m_wizard->setSessionDir(QString::fromStdString((dir / "sessions").string()));
  m_wizard->setCalibrationStoreRoot(QString::fromStdString((dir / "store").string()));
  m_banner->setText(tr("Session %1: a guided %2 on the simulated gimbal, played by the automatic operator at %3x speed")
                        .arg(m_loops + 1)
                        .arg(m_wizard->protocolName())
                        .arg(m_o.speed));
  if (!m_wizard->start()) {
    m_banner->setText(tr("The demo session did not start: %1").arg(m_wizard->lastError()));
    ++m_loops;
    emit loopFinished(m_loops, false, {});
    if (m_o.loops == 0 || m_loops < m_o.loops) m_next->start(m_o.pause_ms);
    else emit allDone();
  }
}

void KioskDemo::onFinished(bool ok) {
  ++m_loops;
  m_report.clear();
  m_pages = 0;
  bool written = false;
  if (ok) {
    const std::string session = m_wizard->sessionPath().toStdString();
    const std::string pdf = (fs::path(m_o.out_dir.toStdString()) / "kiosk_report.pdf").string();
    auto inputs = collectReportInputs(session);
    if (inputs) {
      if (auto r = writeReportPdf(*inputs, pdf); r) {
        m_report = QString::fromStdString(pdf);
        m_pages = r->pages;
        written = true;
      } else {
        m_banner->setText(tr("Report not written: %1").arg(QString::fromStdString(r.error().message)));
      }
    } else {
      m_banner->setText(tr("Report not written: %1").arg(QString::fromStdString(inputs.error().message)));
    }
  } else {
    m_banner->setText(tr("The session ended without results: %1").arg(m_wizard->lastError()));
  }
  if (written)
    m_banner->setText(tr("Session %1 done: the results below; its %2-page PDF report is %3. The next session starts in "
                         "%4 s.")
                          .arg(m_loops)
                          .arg(m_pages)
                          .arg(m_report)
                          .arg(m_o.pause_ms / 1000));
  emit loopFinished(m_loops, written, m_report);
  if (m_o.loops == 0 || m_loops < m_o.loops) m_next->start(m_o.pause_ms);
  else emit allDone();
}

}  // namespace gimballab::ui
