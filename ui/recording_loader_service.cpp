#include "ui/recording_loader_service.hpp"

#include <QFileInfo>
#include <QProgressDialog>
#include <QThread>
#include <QTimer>
#include <limits>
#include <QPointer>
#include <QWidget>
#include <atomic>
#include <utility>

#include "ui/calibration_units_dialog.hpp"

namespace gimballab::ui {

namespace {

constexpr int kPollMs = 50;  // how often the dialog takes the reader's progress

bool sameDeclaration(const core::io::LoadOptions& a, const core::io::LoadOptions& b) {
  return a.from_acc_unit == b.from_acc_unit && a.from_gyr_unit == b.from_gyr_unit &&
         a.rate_hz == b.rate_hz;
}

}  // namespace

/// One read on the worker thread. The thread holds a reference, so a Job outlives the service
/// if need be; the GUI thread touches `result` only after the thread has finished.
struct RecordingLoaderService::Job {
  std::string path;
  core::io::LoadOptions options;
  std::atomic<bool> cancelled{false};
  std::atomic<int> percent{0};
  core::Result<core::Recording> result = core::fail(core::ErrorKind::Other, "not read");
};

RecordingLoaderService::RecordingLoaderService(QWidget* dialogParent)
    : QObject(dialogParent), m_dialogParent(dialogParent) {
  m_provider = [this](const QString& path, const QString& why,
                      const core::io::LoadOptions& tried) -> std::optional<core::io::LoadOptions> {
    core::io::LoadOptions initial = tried;
    if (initial.from_acc_unit.empty()) initial.from_acc_unit = "a.u.";
    if (initial.from_gyr_unit.empty()) initial.from_gyr_unit = "a.u.";
    CalibrationUnitsDialog d(path, why, initial, m_dialogParent);
    if (d.exec() != QDialog::Accepted) return std::nullopt;
    return d.options();
  };
  m_poll = new QTimer(this);
  m_poll->setInterval(kPollMs);
  connect(m_poll, &QTimer::timeout, this, [this] {
    if (m_job && m_progress && !m_progress->wasCanceled()) {
      const int percent = m_job->percent.load();
      if (percent != m_progress->value()) m_progress->setValue(percent);
    }
  });
}

RecordingLoaderService::~RecordingLoaderService() {
  m_queue.clear();
  if (m_thread) {
    m_job->cancelled.store(true);
    m_thread->disconnect(this);
    m_thread->wait();
    delete m_thread;
  }
  if (m_progress) delete m_progress.data();
}

QString RecordingLoaderService::currentPath() const {
  return m_current ? m_current->path : QString();
}

void RecordingLoaderService::load(const QString& path, core::io::LoadOptions options, Done done) {
  auto request = std::make_shared<Request>();
  request->path = path;
  request->options = std::move(options);
  request->options.progress = nullptr;
  request->done = std::move(done);
  m_queue.push_back(std::move(request));
  if (!m_current) startNext();
}

void RecordingLoaderService::cancel() {
  auto queued = std::move(m_queue);
  m_queue.clear();
  if (m_job) m_job->cancelled.store(true);
  for (const auto& r : queued)
    if (r->done)
      r->done(core::fail(core::ErrorKind::Cancelled, r->path.toStdString() + ": loading cancelled",
                         {r->path.toStdString(), {}, {}, {}}));
}

void RecordingLoaderService::startNext() {
  if (m_current || m_queue.empty()) return;
  m_current = std::move(m_queue.front());
  m_queue.pop_front();
  startRead(m_current);
}

void RecordingLoaderService::startRead(std::shared_ptr<Request> request) {
  auto job = std::make_shared<Job>();
  job->path = request->path.toStdString();
  job->options = request->options;
  Job* j = job.get();  // the thread's reference keeps it alive while the reader calls this
  job->options.progress = [j](double fraction) {
    j->percent.store(static_cast<int>(fraction * 100.0));
    return !j->cancelled.load();
  };
  m_job = job;
  m_thread =
      QThread::create([job] { job->result = core::io::loadRecording(job->path, job->options); });
  connect(m_thread, &QThread::finished, this, &RecordingLoaderService::onReadFinished);

  m_progress = new QProgressDialog(tr("Loading %1…").arg(QFileInfo(request->path).fileName()),
                                   tr("Cancel"), 0, 100, m_dialogParent);
  m_progress->setWindowModality(Qt::WindowModal);
  m_progress->setAutoClose(false);
  m_progress->setAutoReset(false);
  // Shown by a timer after the delay, not by QProgressDialog's own guess: that shows the dialog
  // as soon as the first percent predicts a long read, which flashes it for reads that end early.
  m_progress->setMinimumDuration(std::numeric_limits<int>::max());
  m_progress->setValue(0);
  QTimer::singleShot(m_delayMs, m_progress, [this, dialog = QPointer<QProgressDialog>(m_progress)] {
    if (dialog && dialog == m_progress && m_job && !dialog->wasCanceled()) dialog->show();
  });
  connect(m_progress, &QProgressDialog::canceled, this, [this] {
    if (!m_job) return;
    m_job->cancelled.store(true);
    emit cancelRequested(currentPath());
  });
  m_poll->start();
  emit loadStarted(request->path);
  m_thread->start();
}

void RecordingLoaderService::onReadFinished() {
  m_poll->stop();
  if (m_thread) m_thread->deleteLater();
  m_thread = nullptr;
  if (m_progress) {
    m_progress->hide();
    m_progress->deleteLater();  // may be inside its own setValue (modal event processing)
  }
  m_progress = nullptr;
  const std::shared_ptr<Job> job = std::move(m_job);
  m_job.reset();
  if (!job || !m_current) return;
  core::Result<core::Recording> result = std::move(job->result);
  const std::string file = m_current->path.toStdString();

  if (job->cancelled.load()) {
    // Cancel never delivers a recording, even when the reader got to the end first.
    if (result.has_value() || result.error().kind != core::ErrorKind::Cancelled)
      result =
          core::fail(core::ErrorKind::Cancelled, file + ": loading cancelled", {file, {}, {}, {}});
    finish(std::move(result));
    return;
  }
  if (!result.has_value() && loadErrorNeedsOptions(result.error()) && m_provider) {
    const QPointer<RecordingLoaderService> self(this);
    const auto answer = m_provider(m_current->path, QString::fromStdString(result.error().message),
                                   m_current->options);
    if (!self) return;
    if (!answer) {
      finish(core::fail(core::ErrorKind::Cancelled,
                        file + ": loading cancelled (units not declared)", {file, {}, {}, {}}));
      return;
    }
    // Asked before and told the same again: the declaration itself is what the reader refuses.
    if (m_current->asked == 0 || !sameDeclaration(*answer, m_current->options)) {
      ++m_current->asked;
      m_current->options = *answer;
      m_current->options.progress = nullptr;
      startRead(m_current);
      return;
    }
  }
  finish(std::move(result));
}

void RecordingLoaderService::finish(core::Result<core::Recording> result) {
  const std::shared_ptr<Request> request = std::move(m_current);
  m_current.reset();
  const QPointer<RecordingLoaderService> self(this);
  if (request && request->done) request->done(std::move(result));
  if (self) startNext();
}

}  // namespace gimballab::ui
