#include "ui/lesson_kiosk.hpp"

#include <QDir>
#include <QHBoxLayout>
#include <QLabel>
#include <QPainter>
#include <QProcess>
#include <QStackedWidget>
#include <QStandardPaths>
#include <QTimer>
#include <QVBoxLayout>
#include <algorithm>
#include <filesystem>

#include "core/guided/guided_setup.hpp"
#include "ui/report_writer.hpp"
#include "ui/session_wizard.hpp"

namespace gimballab::ui {

namespace fs = std::filesystem;

namespace {

/// The longest a report may take to render before the kiosk gives up on showing it.
constexpr int kRenderTimeoutMs = 60000;

/// One report page, scaled to fit, on the dark table of the report view.
class PageView : public QWidget {
 public:
  explicit PageView(QWidget* parent) : QWidget(parent) { setMinimumSize(200, 280); }
  void setImage(const QImage& image) {
    m_image = image;
    update();
  }

 protected:
  void paintEvent(QPaintEvent*) override {
    QPainter p(this);
    if (m_image.isNull()) return;
    const QSize fit = m_image.size().scaled(size() - QSize(16, 16), Qt::KeepAspectRatio);
    const QRect r(QPoint((width() - fit.width()) / 2, (height() - fit.height()) / 2), fit);
    p.fillRect(r.translated(5, 5), QColor(0, 0, 0, 90));  // shadow
    p.setRenderHint(QPainter::SmoothPixmapTransform);
    p.drawImage(r, m_image);
  }

 private:
  QImage m_image;
};

}  // namespace

KioskDemo::KioskDemo(KioskOptions options, QWidget* parent)
    : QWidget(parent), m_o(std::move(options)) {
  if (m_o.out_dir.isEmpty()) m_o.out_dir = QDir::temp().filePath(QStringLiteral("gimballab-kiosk"));
  m_banner = new QLabel(this);
  m_banner->setWordWrap(true);
  m_banner->setMinimumHeight(70);
  m_banner->setStyleSheet(
      QStringLiteral("font-size:16pt; padding:8px; background:#1f3a5f; color:white;"));
  m_wizard = new SessionWizard(this);
  m_wizard->setResumePrompt(false);
  m_wizard->setProtocol(m_o.protocol);
  m_wizard->setSource(core::guided::SourceKind::Simulator, m_o.speed);
  m_wizard->setSimulation(m_o.simulation);
  m_wizard->setSensorId(QStringLiteral("KIOSK-1"));
  m_wizard->setOperatorName(tr("automatic operator"));

  m_reportView = new QWidget(this);
  m_reportView->setObjectName(QStringLiteral("kioskReport"));
  m_reportView->setAutoFillBackground(true);
  m_reportView->setStyleSheet(QStringLiteral("QWidget#kioskReport { background:#3a3f47; }"));
  m_caption = new QLabel(m_reportView);
  m_caption->setStyleSheet(QStringLiteral("font-size:14pt; color:white; padding:4px;"));
  m_caption->setAlignment(Qt::AlignCenter);
  auto* pages = new QHBoxLayout;
  for (auto*& v : m_pageViews) {
    v = new PageView(m_reportView);
    pages->addWidget(v, 1);
  }
  auto* rl = new QVBoxLayout(m_reportView);
  rl->addWidget(m_caption);
  rl->addLayout(pages, 1);

  m_stack = new QStackedWidget(this);
  m_stack->addWidget(m_wizard);
  m_stack->addWidget(m_reportView);

  m_next = new QTimer(this);
  m_next->setSingleShot(true);
  connect(m_next, &QTimer::timeout, this, &KioskDemo::start);
  m_phase = new QTimer(this);
  m_phase->setSingleShot(true);
  connect(m_phase, &QTimer::timeout, this, &KioskDemo::onPhaseTimeout);
  connect(m_wizard, &SessionWizard::finished, this, &KioskDemo::onFinished);
  auto* lay = new QVBoxLayout(this);
  lay->setContentsMargins(0, 0, 0, 0);
  lay->addWidget(m_banner);
  lay->addWidget(m_stack, 1);
}

QString KioskDemo::banner() const { return m_banner->text(); }

void KioskDemo::start() {
  m_phaseKind = Phase::Session;
  m_stack->setCurrentWidget(m_wizard);
  // One session at a time is kept: the folder of the last one is emptied first.
  const fs::path dir = fs::path(m_o.out_dir.toStdString()) / "current";
  std::error_code ec;
  fs::remove_all(dir, ec);
  fs::create_directories(dir / "sessions", ec);
  m_wizard->setSessionDir(QString::fromStdString((dir / "sessions").string()));
  m_wizard->setCalibrationStoreRoot(QString::fromStdString((dir / "store").string()));
  m_banner->setText(tr("Session %1: a guided %2 on the simulated gimbal, played by the automatic "
                       "operator at %3x speed")
                        .arg(m_loops + 1)
                        .arg(m_wizard->protocolName())
                        .arg(m_o.speed));
  if (!m_wizard->start()) {
    m_banner->setText(tr("The demo session did not start: %1").arg(m_wizard->lastError()));
    ++m_loops;
    m_written = false;
    endLoop();
  }
}

void KioskDemo::onFinished(bool ok) {
  ++m_loops;
  m_report.clear();
  m_pages = 0;
  m_written = false;
  m_resultsDone = false;
  m_renderDone = false;
  m_renderError.clear();
  m_pageImages.clear();
  m_spread = -1;
  m_shownPages = 0;
  if (ok) {
    const std::string session = m_wizard->sessionPath().toStdString();
    const std::string pdf = (fs::path(m_o.out_dir.toStdString()) / "kiosk_report.pdf").string();
    auto inputs = collectReportInputs(session);
    if (inputs) {
      if (auto r = writeReportPdf(*inputs, pdf); r) {
        m_report = QString::fromStdString(pdf);
        m_pages = r->pages;
        m_written = true;
      } else {
        m_banner->setText(
            tr("Report not written: %1").arg(QString::fromStdString(r.error().message)));
      }
    } else {
      m_banner->setText(
          tr("Report not written: %1").arg(QString::fromStdString(inputs.error().message)));
    }
  } else {
    m_banner->setText(tr("The session ended without results: %1").arg(m_wizard->lastError()));
  }
  if (m_written) {
    m_banner->setText(tr("Session %1 done: its results below; its %2-page PDF report follows.")
                          .arg(m_loops)
                          .arg(m_pages));
    renderPages();
  }
  m_phaseKind = Phase::Results;
  emit resultsShown();
  m_phase->start(m_o.results_ms);
}

void KioskDemo::onPhaseTimeout() {
  if (m_phaseKind == Phase::Results) {
    m_resultsDone = true;
    maybeShowReport();
  } else if (m_phaseKind == Phase::Report) {
    if (m_spread + 2 < static_cast<int>(m_pageImages.size()))
      showSpread(m_spread + 2);
    else
      endLoop();
  }
}

void KioskDemo::renderPages() {
  if (m_render) {
    m_render->disconnect(this);
    m_render->kill();
    m_render->waitForFinished(2000);
    m_render->deleteLater();
    m_render = nullptr;
  }
  const QString exe = QStandardPaths::findExecutable(QStringLiteral("pdftoppm"));
  if (exe.isEmpty()) {
    m_renderError = tr("its pages cannot be shown here: pdftoppm (poppler-utils) is not installed");
    m_renderDone = true;
    return;
  }
  const fs::path dir = fs::path(m_o.out_dir.toStdString()) / "current" / "pages";
  std::error_code ec;
  fs::remove_all(dir, ec);
  fs::create_directories(dir, ec);
  // The long side of a page in pixels: about the height the view has, with some margin for a
  // sharp downscale.
  const int px = std::clamp(static_cast<int>(1.3 * std::max(height(), 600)), 900, 1600);
  m_render = new QProcess(this);
  connect(m_render, &QProcess::finished, this, [this](int code, QProcess::ExitStatus status) {
    if (status != QProcess::NormalExit || code != 0)
      m_renderError = tr("its pages cannot be shown here: pdftoppm failed (%1)")
                          .arg(QString::fromLocal8Bit(m_render->readAllStandardError()).trimmed());
    onPagesRendered();
  });
  connect(m_render, &QProcess::errorOccurred, this, [this](QProcess::ProcessError e) {
    if (e != QProcess::FailedToStart) return;
    m_renderError = tr("its pages cannot be shown here: pdftoppm did not start");
    onPagesRendered();
  });
  QProcess* p = m_render;
  QTimer::singleShot(kRenderTimeoutMs, p, [p] { p->kill(); });
  m_render->start(exe, {QStringLiteral("-png"), QStringLiteral("-scale-to"), QString::number(px),
                        m_report, QString::fromStdString((dir / "page").string())});
}

void KioskDemo::onPagesRendered() {
  if (m_renderDone) return;
  m_renderDone = true;
  if (m_renderError.isEmpty()) {
    // pdftoppm names the pages page-1.png ... (zero-padded to the page count's digits).
    const QDir dir(QString::fromStdString(
        (fs::path(m_o.out_dir.toStdString()) / "current" / "pages").string()));
    for (const QString& f : dir.entryList({QStringLiteral("page*.png")}, QDir::Files, QDir::Name)) {
      QImage img(dir.filePath(f));
      if (!img.isNull()) m_pageImages.push_back(img);
    }
    if (m_pageImages.isEmpty())
      m_renderError = tr("its pages cannot be shown here: no page was rendered");
  }
  maybeShowReport();
}

void KioskDemo::maybeShowReport() {
  if (!m_resultsDone) return;
  if (!m_written) {
    endLoop();
    return;
  }
  if (!m_renderDone) return;  // onPagesRendered comes back here
  if (m_pageImages.isEmpty()) {
    m_banner->setText(tr("Session %1 done: its %2-page PDF report is %3, but %4.")
                          .arg(m_loops)
                          .arg(m_pages)
                          .arg(m_report, m_renderError));
    endLoop();
    return;
  }
  m_phaseKind = Phase::Report;
  m_stack->setCurrentWidget(m_reportView);
  m_banner->setText(tr("Session %1: its PDF report, %2 pages, written to %3")
                        .arg(m_loops)
                        .arg(m_pages)
                        .arg(m_report));
  showSpread(0);
}

void KioskDemo::showSpread(int first) {
  const int n = static_cast<int>(m_pageImages.size());
  m_spread = first;
  const int count = std::min(2, n - first);
  for (int k = 0; k < 2; ++k) {
    auto* v = static_cast<PageView*>(m_pageViews[k]);
    v->setImage(k < count ? m_pageImages[first + k] : QImage());
  }
  m_caption->setText(count == 2
                         ? tr("Report pages %1 and %2 of %3").arg(first + 1).arg(first + 2).arg(n)
                         : tr("Report page %1 of %2").arg(first + 1).arg(n));
  m_shownPages = std::max(m_shownPages, first + count);
  emit reportPagesDisplayed(first, count);
  m_phase->start(m_o.page_ms);
}

QString KioskDemo::nextText() const {
  return tr(" The next session starts in %1 s.").arg((m_o.pause_ms + 500) / 1000);
}

void KioskDemo::endLoop() {
  m_phaseKind = Phase::Session;
  const bool more = m_o.loops == 0 || m_loops < m_o.loops;
  if (more) m_banner->setText(m_banner->text() + nextText());
  emit loopFinished(m_loops, m_written, m_report);
  if (more)
    m_next->start(m_o.pause_ms);
  else
    emit allDone();
}

}  // namespace gimballab::ui
