#include "ui/session_wizard.hpp"

#include <QDateTime>
#include <QDir>
#include <QFileInfo>
#include <QKeyEvent>
#include <QLabel>
#include <QHBoxLayout>
#include <QMessageBox>
#include <QPushButton>
#include <QStackedWidget>
#include <QTimer>
#include <QVBoxLayout>

#include "core/guided/source_factory.hpp"
#include "core/io/load_progress.hpp"
#include "core/session/session_scan.hpp"
#include "ui/recording_loader_service.hpp"
#include "ui/stream_source.hpp"
#include "ui/theme.hpp"
#include "ui/wizard_result_page.hpp"
#include "ui/wizard_setup_page.hpp"
#include "ui/wizard_step_page.hpp"

namespace gimballab::ui {

namespace {
namespace gd = core::guided;
QString q(const std::string& s) { return QString::fromStdString(s); }
}  // namespace

SessionWizard::SessionWizard(QWidget* parent) : QWidget(parent) {
  m_stack = new QStackedWidget(this);
  auto* lay = new QVBoxLayout(this);
  lay->setContentsMargins(0, 0, 0, 0);
  // The device clock's rate beside the nominal one, shown while live data arrives.
  m_rate = new QLabel(this);
  m_rate->setObjectName(QStringLiteral("rateLine"));
  m_rate->setWordWrap(true);
  m_rate->setVisible(false);
  lay->addWidget(m_rate);
  // While the live source is lost: which source, how long it has been silent, what happens.
  m_linkLine = new QLabel(this);
  m_linkLine->setObjectName(QStringLiteral("sourceLossLine"));
  m_linkLine->setWordWrap(true);
  m_linkLine->setStyleSheet(
      QStringLiteral("QLabel { font-size:12pt; font-weight:bold; padding:6px; background:#fff3e0; color:#b71c1c; }"));
  m_linkLine->setVisible(false);
  lay->addWidget(m_linkLine);
  // What the source noticed and goes on doing (a second UDP sender ignored): stays shown.
  m_noticeLine = new QLabel(this);
  m_noticeLine->setObjectName(QStringLiteral("sourceNoticeLine"));
  m_noticeLine->setWordWrap(true);
  m_noticeLine->setVisible(false);
  lay->addWidget(m_noticeLine);
  lay->addWidget(m_stack);
  // Below the steps while a session runs: whether a sensor that records internally is logging,
  // and Cancel (the file so far is kept and can be resumed).
  m_sessionBar = new QWidget(this);
  auto* bar = new QHBoxLayout(m_sessionBar);
  bar->setContentsMargins(8, 2, 8, 4);
  m_sensorLine = new QLabel(m_sessionBar);
  m_sensorLine->setObjectName(QStringLiteral("sensorLoggingLine"));
  m_sensorLine->setWordWrap(true);
  bar->addWidget(m_sensorLine, 1);
  m_cancel = new QPushButton(tr("Cancel session…"), m_sessionBar);
  m_cancel->setObjectName(QStringLiteral("cancelSession"));
  m_cancel->setFocusPolicy(Qt::NoFocus);
  bar->addWidget(m_cancel);
  connect(m_cancel, &QPushButton::clicked, this, [this] { cancelSession(true); });
  m_sessionBar->setVisible(false);
  lay->addWidget(m_sessionBar);
  m_setup = new WizardSetupPage(this);
  m_steps = new WizardStepPage(this);
  m_results = new WizardResultPage(this);
  m_stack->addWidget(m_setup);
  m_stack->addWidget(m_steps);
  m_stack->addWidget(m_results);
  setFocusPolicy(Qt::StrongFocus);
  m_clock = [] { return static_cast<double>(QDateTime::currentMSecsSinceEpoch()) / 1000.0; };
  m_tick = new QTimer(this);
  m_tick->setInterval(100);
  connect(m_tick, &QTimer::timeout, this, [this] { pollClock(); });
  m_frame = new QTimer(this);
  m_frame->setSingleShot(true);
  m_frame->setInterval(1000 / kMaxFps);
  connect(m_frame, &QTimer::timeout, this, [this] { drawFrame(); });

  connect(m_setup, &WizardSetupPage::startRequested, this, [this] { start(); });
  connect(m_setup, &WizardSetupPage::resumeRequested, this, [this] {
    if (offerResume(true).isEmpty() && m_lastError.isEmpty())
      QMessageBox::information(this, tr("Resume"), tr("No interrupted session in %1.").arg(sessionDir()));
  });
  connect(m_steps, &WizardStepPage::nextClicked, this, [this] { next(); });
  connect(m_steps, &WizardStepPage::redoClicked, this, [this] { redo(); });
  connect(m_steps, &WizardStepPage::pauseClicked, this, [this] { togglePause(); });
  connect(m_steps, &WizardStepPage::skipRequested, this, [this](const QString& why) { skip(why); });
  connect(m_steps, &WizardStepPage::importRequested, this, [this](const QString& path) { importRecording(path); });
  connect(m_steps, &WizardStepPage::dialsChanged, this, [this](const core::gimbal::DialAngles& d) {
    if (!m_source) return;
    if (!m_source->hasStream()) return;
    if (auto* sim = dynamic_cast<gd::SimulatorStream*>(&m_source->stream())) sim->stream().setTargetDials(d);
  });
  connect(m_results, &WizardResultPage::newSessionRequested, this, [this] { m_stack->setCurrentWidget(m_setup); });
}

SessionWizard::~SessionWizard() { stopSource(); }

// Setup ---------------------------------------------------------------------------------

bool SessionWizard::setProtocol(const QString& name) { return m_setup->setProtocol(name); }
QString SessionWizard::protocolName() const { return m_setup->protocolName(); }
void SessionWizard::setSensorId(const QString& id) { m_setup->setSensorId(id); }
void SessionWizard::setOperatorName(const QString& name) { m_setup->setOperatorName(name); }
void SessionWizard::setRepetitions(int n) { m_setup->setRepetitions(n); }
void SessionWizard::setSimulation(const core::gimbal::SimulationParams& params) { m_setup->setSimulation(params); }
void SessionWizard::setSessionDir(const QString& dir) { m_setup->setSessionDir(dir); }
QString SessionWizard::sessionDir() const { return m_setup->sessionDir(); }
void SessionWizard::setCalibrationStoreRoot(const QString& root) { m_setup->setCalibrationStoreRoot(root); }
QString SessionWizard::calibrationStoreRoot() const { return m_setup->calibrationStoreRoot(); }

void SessionWizard::setSource(gd::SourceKind kind, double speed) {
  gd::SourceSettings s = m_setup->setup().source;
  s.kind = kind;
  if (speed > 0.0 && std::isfinite(speed)) s.speed = speed;
  m_setup->setSource(s);
}

bool SessionWizard::setSourceSpec(const QString& spec) {
  auto s = gd::SourceSettings::fromSpec(spec.toStdString());
  if (!s) return false;
  const auto current = m_setup->setup().source;
  s->speed = current.speed;
  s->device_profile = current.device_profile;
  m_setup->setSource(*s);
  return true;
}

void SessionWizard::setDeviceProfile(const QString& path) {
  gd::SourceSettings s = m_setup->setup().source;
  s.device_profile = path.toStdString();
  m_setup->setSource(s);
}

// State -----------------------------------------------------------------------------------

const core::protocols::SessionEngine* SessionWizard::engine() const { return m_session ? m_session->engine() : nullptr; }
const core::protocols::TimedStepLog* SessionWizard::timedLog() const {
  return m_session ? m_session->timedLog() : nullptr;
}
const std::optional<core::protocols::StepAlignment>& SessionWizard::alignment() const {
  static const std::optional<core::protocols::StepAlignment> none;
  return m_session ? m_session->alignment() : none;
}
QString SessionWizard::sessionPath() const { return m_session ? q(m_session->path()) : QString(); }
QString SessionWizard::savedCalibrationPath() const {
  return m_result && m_result->calibration ? q(m_result->calibration->saved_path) : QString();
}
const core::calibration::FerrarisResult* SessionWizard::calibrationResult() const {
  return m_result && m_result->calibration ? &m_result->calibration->outcome.result : nullptr;
}
const core::evaluation::EvaluationResult* SessionWizard::evaluationResult() const {
  return m_result && m_result->evaluation ? &*m_result->evaluation : nullptr;
}
std::size_t SessionWizard::samplesWritten() const { return m_session ? m_session->samplesWritten() : 0; }
QTableWidget* SessionWizard::resultTable() const { return m_results->table(); }
std::optional<core::math::Quat> SessionWizard::liveEstimate() const { return m_steps->liveEstimate(); }
widgets::DialControl* SessionWizard::manualDial(int i) const { return m_steps->manualDial(i); }
QWidget* SessionWizard::stepPage() const { return m_steps; }
QString SessionWizard::rateText() const { return m_rate->text(); }

void SessionWizard::updateRateLine() {
  if (!m_session) return;
  const auto& t = m_session->timing();
  if (t.samples() < 2) return;
  const auto w = t.rateWarning();
  m_rateWarning = w.has_value();
  m_rateClock.restart();
  QString text = tr("Sampling rate: %1").arg(q(t.summary()));
  if (w) text += QStringLiteral("<br>") + tr("Warning: %1").arg(q(w->message).toHtmlEscaped());
  if (m_rate->text() != text) m_rate->setText(text);
  // A style sheet is costly to apply: only when the warning comes or goes.
  if (m_rateStyle != static_cast<int>(m_rateWarning)) {
    m_rateStyle = static_cast<int>(m_rateWarning);
    m_rate->setStyleSheet(m_rateWarning ? QStringLiteral("QLabel { font-size:12pt; padding:4px; background:#fff3e0; color:#b71c1c; }")
                                        : QStringLiteral("QLabel { font-size:12pt; padding:4px; }"));
  }
  m_rate->setVisible(true);
}

void SessionWizard::fail(const QString& msg) {
  m_lastError = msg;
  m_steps->showMessage(msg, true);
  emit message(msg);
}

// Running ---------------------------------------------------------------------------------

bool SessionWizard::start() {
  m_lastError.clear();
  auto s = gd::GuidedSession::create(m_setup->setup(), now());
  if (!s) {
    fail(q(s.error().message));
    return false;
  }
  m_setup->remember();
  return begin(std::move(*s));
}

bool SessionWizard::begin(gd::GuidedSession session) {
  stopSource();
  m_session.emplace(std::move(session));
  m_result.reset();
  m_rate->clear();
  m_rate->setVisible(false);
  m_rateWarning = false;
  m_rateClock.invalidate();
  m_pendingLive = {};
  m_frame->stop();
  m_steps->begin(*m_session, m_session->setup().source.kind == gd::SourceKind::SimulatorManual);
  m_stack->setCurrentWidget(m_steps);
  m_sessionBar->setVisible(true);
  setFocus();
  if (m_session->internal()) {
    if (!m_session->timedLog()->finished()) m_tick->start();
  } else if (!startSource()) {
    return false;
  }
  refreshFromSession();
  return true;
}

bool SessionWizard::startSource() {
  auto stream = gd::makeSource(m_session->setup(), m_session->protocol(), m_session->resumedSamples());
  if (!stream) {
    fail(tr("The data source did not start: %1").arg(q(stream.error().message)));
    return false;
  }
  // A serial port that goes away is reopened until it is back (core/guided/source_link).
  auto* src = new StreamSource(std::move(*stream), gd::reopenFor(m_session->setup(), m_session->protocol()), this);
  m_source = src;
  connect(src, &StreamSource::linkEvent, this, [this](const gd::LinkEvent& e) { onLinkEvent(e); });
  connect(src, &StreamSource::linkStatusChanged, this, [this](const QString& text) { showLinkStatus(text); });
  connect(src, &SampleSource::samplesArrived, this, [this](const SampleChunk& c) { onSamples(c); });
  connect(src, &SampleSource::error, this, [this](const QString& m) { fail(m); });
  connect(src, &SampleSource::stalled, this, [this](double silent_s) {
    if (!m_session || m_session->finished()) return;
    m_session->dataTimeout(silent_s);
    refreshFromSession();
  });
  if (!src->start()) {
    fail(tr("The data source did not start: %1").arg(src->status()));
    return false;
  }
  return true;
}

void SessionWizard::onLinkEvent(const gd::LinkEvent& e) {
  if (!m_session || m_session->finished() || !m_source) return;
  switch (e.kind) {
    case gd::LinkEventKind::Lost:
      m_session->sourceLost(m_source->sourceName().toStdString(), e.message, e.silent_s);
      break;
    case gd::LinkEventKind::Returned: m_session->sourceReturned(e.silent_s); break;  // before its samples
    case gd::LinkEventKind::StillLost:
    case gd::LinkEventKind::Reopened: emit message(q(e.message)); break;
    case gd::LinkEventKind::Notice:
      m_session->sourceNotice(e.message);
      showSourceNotice(q(e.message));
      emit message(q(e.message));
      break;
  }
  refreshFromSession();
}

void SessionWizard::showSourceNotice(const QString& text) {
  QStringList lines = m_noticeLine->text().isEmpty() ? QStringList{} : m_noticeLine->text().split(QLatin1Char('\n'));
  if (lines.contains(text)) return;
  lines << text;
  while (lines.size() > 3) lines.removeFirst();
  m_noticeLine->setText(lines.join(QLatin1Char('\n')));
  m_noticeLine->setStyleSheet(QStringLiteral("QLabel { padding:4px; color:%1; }")
                                  .arg(Theme::instance()->statusColour(Theme::Status::Warning).name()));
  m_noticeLine->setVisible(true);
}

QString SessionWizard::sourceNoticeText() const { return m_noticeLine->isVisible() ? m_noticeLine->text() : QString(); }

void SessionWizard::showLinkStatus(const QString& text) {
  m_linkLine->setText(text);
  m_linkLine->setVisible(!text.isEmpty());
}

QString SessionWizard::sensorLoggingText() const {
  if (!m_session || !m_session->internal()) return {};
  const gd::SensorLogging* l = m_session->sensorLogging();
  if (!l)
    return tr("Sensor logging: started and stopped by hand (no Bluetooth address): make sure the sensor records.");
  return (l->logging() ? tr("Sensor logging: on — %1") : tr("Sensor logging: off — %1")).arg(q(l->describe()));
}

void SessionWizard::updateSensorLine() {
  const QString text = sensorLoggingText();
  if (m_sensorLine->text() != text) m_sensorLine->setText(text);
  m_sensorLine->setVisible(!text.isEmpty());
}

QString SessionWizard::cancelConfirmationText() const {
  if (!m_session) return {};
  QString text = tr("Cancel the session without results?\n\nKept: the session file %1 with everything recorded so "
                    "far (%2 samples and the steps logged); it can be resumed later with \"Resume\" on the setup page.")
                     .arg(QDir::toNativeSeparators(sessionPath()))
                     .arg(samplesWritten());
  if (const gd::SensorLogging* l = m_session->sensorLogging(); l && l->state() != gd::SensorLogging::State::Stopped)
    text += tr("\nThe sensor's recording to its flash is stopped.");
  return text;
}

bool SessionWizard::cancelSession(bool ask) {
  if (!m_session || m_session->finished()) return false;
  if (ask && QMessageBox::question(this, tr("Cancel session"), cancelConfirmationText(),
                                   QMessageBox::Yes | QMessageBox::No, QMessageBox::No) != QMessageBox::Yes)
    return false;
  stopSource();
  m_frame->stop();
  m_pendingLive = {};
  m_session->cancel("by the operator");
  refreshFromSession();
  m_sessionBar->setVisible(false);
  m_stack->setCurrentWidget(m_setup);
  return true;
}

QString SessionWizard::sourceLossText() const { return m_linkLine->isVisible() ? m_linkLine->text() : QString(); }

void SessionWizard::stopSource() {
  showLinkStatus({});
  m_tick->stop();
  if (!m_source) return;
  m_source->stop();
  m_source->deleteLater();
  m_source = nullptr;
}

void SessionWizard::onSamples(const core::Recording& chunk) {
  if (!m_session || m_session->finished() || chunk.n() == 0) return;
  // Every sample is stored and seen by the engine now; the views catch up once per frame.
  if (auto r = m_session->push(chunk); !r) m_lastError = q(r.error().message);
  if (m_source) m_session->setCounterDrops(m_source->counterDrops());
  if (m_pendingLive.n() == 0)
    m_pendingLive = m_session->calibrated(chunk);
  else
    m_pendingLive.append(m_session->calibrated(chunk));
  if (m_session->readyToFinish())
    drawFrame();
  else if (!m_frame->isActive())
    m_frame->start();
}

void SessionWizard::flushLiveViews() {
  if (!m_session || m_pendingLive.n() == 0) return;
  m_steps->appendLive(m_pendingLive, m_session->protocol());
  m_pendingLive = {};
}

void SessionWizard::drawFrame() {
  m_frame->stop();
  if (!m_session || m_session->finished()) return;
  flushLiveViews();
  if (!m_rateClock.isValid() || m_rateClock.elapsed() >= 500) updateRateLine();
  refreshFromSession();
}

void SessionWizard::refreshFromSession() {
  if (!m_session) return;
  for (const auto& m : m_session->takeMessages()) {
    m_steps->showMessage(q(m.text), m.alarm);
    emit message(q(m.text));
  }
  if (m_session->takeStepsChanged()) m_steps->rebuildStepList(*m_session);
  updateSensorLine();
  m_steps->refresh(*m_session, now());
  if (m_session->internal() && m_session->timedLog()->finished() && !m_session->finished()) {
    m_tick->stop();
    m_steps->showImport(true);
  }
  if (m_session->readyToFinish()) finish();
}

void SessionWizard::finish() {
  stopSource();
  m_frame->stop();
  m_pendingLive = {};
  updateRateLine();
  m_steps->showImport(false);
  m_result = m_session->finish();
  m_steps->rebuildStepList(*m_session);
  if (!m_result->ok) m_lastError = q(m_result->problems.empty() ? m_result->summary : m_result->problems.front());
  m_sessionBar->setVisible(false);
  m_results->show(*m_session, *m_result);
  m_stack->setCurrentWidget(m_results);
  emit finished(m_result->ok);
}

void SessionWizard::pollClock() {
  if (!m_session || !m_session->internal() || m_session->finished()) return;
  m_session->tick(now());
  refreshFromSession();
}

bool SessionWizard::next() {
  if (!m_session || m_session->finished()) return false;
  if (m_session->internal() && m_session->timedLog()->finished()) return importRecording(m_steps->importPath());
  auto r = m_session->next(now());
  refreshFromSession();
  return r.has_value();
}

void SessionWizard::redo() {
  if (!m_session || m_session->finished()) return;
  m_session->redo(now());
  refreshFromSession();
}

bool SessionWizard::skip(const QString& reason) {
  if (!m_session || m_session->finished()) return false;
  auto r = m_session->skip(reason.trimmed().toStdString(), now());
  refreshFromSession();
  return r.has_value();
}

void SessionWizard::togglePause() {
  if (!m_session || m_session->finished()) return;
  m_session->togglePause(now());
  if (m_session->internal()) {
    if (m_session->paused())
      m_tick->stop();
    else
      m_tick->start();
  }
  refreshFromSession();
}

bool SessionWizard::importRecording(const QString& path) {
  m_lastError.clear();
  if (!m_session || !m_session->internal() || m_session->finished()) {
    fail(tr("Import: no session that records internally is running."));
    return false;
  }
  if (!m_session->timedLog()->finished()) {
    fail(tr("Import: step %1 of %2 is not done yet.")
             .arg(m_session->timedLog()->step() + 1)
             .arg(m_session->protocol().steps.size()));
    return false;
  }
  if (path.trimmed().isEmpty()) {
    fail(tr("Import: choose the sensor's recording first."));
    return false;
  }
  auto* loader = findChild<RecordingLoaderService*>();
  if (!loader) loader = new RecordingLoaderService(this);
  if (loader->busy()) {
    fail(tr("Import: %1 is still being read.").arg(loader->currentPath()));
    return false;
  }
  m_steps->showMessage(tr("Reading %1 …").arg(QFileInfo(path).fileName()), false);
  loader->load(path, {}, [this, path](core::Result<core::Recording> rec) {
    if (!m_session || m_session->finished()) return;
    if (!rec) {
      if (!core::io::isCancelled(rec.error())) fail(tr("Import: %1").arg(q(rec.error().message)));
      return;
    }
    if (auto r = m_session->importRecording(*rec, path.toStdString()); !r) {
      fail(q(r.error().message));
      return;
    }
    refreshFromSession();
  });
  return true;
}

// Keys and start-up -----------------------------------------------------------------------

void SessionWizard::keyPressEvent(QKeyEvent* e) {
  if (m_stack->currentWidget() == m_steps) {
    switch (e->key()) {
      case Qt::Key_Space:
      case Qt::Key_Return:
      case Qt::Key_Enter: next(); return;
      case Qt::Key_R: redo(); return;
      case Qt::Key_Escape: togglePause(); return;
      default: break;
    }
  }
  QWidget::keyPressEvent(e);
}

void SessionWizard::showEvent(QShowEvent* e) {
  QWidget::showEvent(e);
  if (m_resumeOffered || (m_session && !m_session->finished())) return;
  m_resumeOffered = true;
  if (m_resumePrompt) offerResume(true);
}

QString SessionWizard::offerResume(bool ask) {
  m_lastError.clear();
  const auto last = core::session::findLastIncompleteSession(sessionDir().toStdString());
  if (!last) {
    fail(q(last.error().message));
    return {};
  }
  if (!*last) return {};
  const auto& s = **last;
  const QString path = q(s.path);
  if (ask) {
    const QString where = s.last_step ? tr("step %1 (%2) of repetition %3")
                                            .arg(s.last_step->step_index + 1)
                                            .arg(q(s.last_step->step_id))
                                            .arg(s.last_step->repetition + 1)
                                      : tr("the first step");
    const auto answer = QMessageBox::question(
        this, tr("Resume session"),
        tr("The session %1 (%2, sensor %3) was not finished; it stopped at %4 after %5 samples.\nResume it?")
            .arg(QFileInfo(path).fileName(), q(s.meta.protocol), q(s.meta.sensor_id), where)
            .arg(s.n_samples));
    if (answer != QMessageBox::Yes) return path;
  }
  resumeSession(path);
  return path;
}

bool SessionWizard::resumeSession(const QString& path) {
  m_lastError.clear();
  auto s = gd::GuidedSession::resume(path.toStdString(), now());
  if (!s) {
    fail(q(s.error().message));
    return false;
  }
  m_setup->setSetup(s->setup());
  return begin(std::move(*s));
}

}  // namespace gimballab::ui
