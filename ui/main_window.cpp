#include "ui/main_window.hpp"

#include <QApplication>
#include <QDragEnterEvent>
#include <QFileDialog>
#include <QFileInfo>
#include <QMenuBar>
#include <QMessageBox>
#include <QMimeData>
#include <QSettings>
#include <QStatusBar>
#include <QTabWidget>
#include <QTimer>
#include <cstdio>
#include <memory>

#include "core/io/recording_loader.hpp"
#include "ui/calibration_page.hpp"
#include "ui/evaluation_page.hpp"
#include "ui/gimbal_model_page.hpp"
#include "ui/interactive_gimbal_page.hpp"
#include "ui/lesson_player.hpp"
#include "ui/noise_page.hpp"
#include "ui/recording_loader_service.hpp"
#include "ui/report_export.hpp"
#include "ui/recording_page.hpp"
#include "ui/replay_workspace.hpp"
#include "ui/session_wizard.hpp"

namespace gimballab::ui {

namespace {
constexpr int kMaxRecent = 8;
const char* kRecentKey = "recentFiles";
}  // namespace

MainWindow::MainWindow(const StartOptions& options, QWidget* parent) : QMainWindow(parent) {
  setWindowTitle(tr("GimbalLab"));
  setAcceptDrops(true);
  installExportMenus(qApp);  // every plot: save as PNG / SVG / PDF; every table: copy, save as CSV
  m_quietErrors = options.quiet_errors;
  m_loader = new RecordingLoaderService(this);
  if (m_quietErrors) m_loader->setOptionsProvider({});  // no units question when nobody may be there
  m_tabs = new QTabWidget(this);
  m_tabs->setDocumentMode(true);
  m_gimbal = new InteractiveGimbalPage(this);
  m_recording = new RecordingPage(this);
  m_tabs->addTab(m_gimbal, tr("Interactive gimbal"));
  {
    // Teach mode's lessons (resources/lessons); a lesson file with an error is named in the log.
    auto course = core::lessons::loadCourse();
    for (const auto& e : course.errors) std::fprintf(stderr, "warning: %s\n", e.message.c_str());
    auto* lessons = new LessonPlayer(this);
    lessons->setLessons(std::move(course.lessons));
    m_tabs->addTab(lessons, tr("Lessons"));
  }
  m_tabs->addTab(m_recording, tr("Recording"));
  m_replay = new ReplayWorkspace(this);
  m_tabs->addTab(m_replay, tr("Replay"));
  m_calibration = new CalibrationPage(this);
  m_tabs->addTab(m_calibration, tr("Calibration"));
  m_evaluation = new EvaluationPage(this);
  m_tabs->addTab(m_evaluation, tr("Evaluation"));
  m_tabs->addTab(new GimbalModelPage(this), tr("Gimbal"));
  m_tabs->addTab(new NoisePage(this), tr("Noise"));
  m_wizard = new SessionWizard(this);
  m_tabs->addTab(m_wizard, tr("Guided session"));
  if (options.mode == QLatin1String("guided")) {
    if (!options.protocol.isEmpty() && !m_wizard->setProtocol(options.protocol))
      std::fprintf(stderr, "warning: unknown protocol '%s'\n", qPrintable(options.protocol));
    if (!m_wizard->setSourceSpec(options.source))
      std::fprintf(stderr, "warning: unknown source '%s'\n", qPrintable(options.source));
    if (!options.device_profile.isEmpty()) m_wizard->setDeviceProfile(options.device_profile);
    if (!options.session_dir.isEmpty()) m_wizard->setSessionDir(options.session_dir);
    if (!options.store_root.isEmpty()) m_wizard->setCalibrationStoreRoot(options.store_root);
    if (!options.sensor_id.isEmpty()) m_wizard->setSensorId(options.sensor_id);
    if (options.repetitions > 0) m_wizard->setRepetitions(options.repetitions);
    if (options.simulation) m_wizard->setSimulation(*options.simulation);
    if (options.speed > 0.0 && options.source == QLatin1String("simulator"))
      m_wizard->setSource(core::guided::SourceKind::Simulator, options.speed);
    if (options.resume || options.start_session) m_wizard->setResumePrompt(false);
    if (options.quit_when_done)
      connect(m_wizard, &SessionWizard::finished, this, [this](bool ok) {
        // Every non-zero exit says why.
        if (!ok) std::fprintf(stderr, "error: %s\n", qPrintable(m_wizard->lastError()));
        QCoreApplication::exit(ok ? 0 : 1);
      });
    if (options.resume) {
      QTimer::singleShot(0, this, [this, quit = options.quit_when_done] {
        const QString path = m_wizard->offerResume(false);
        if (path.isEmpty() || !m_wizard->lastError().isEmpty()) {
          std::fprintf(stderr, "error: %s\n",
                       qPrintable(path.isEmpty() ? tr("no interrupted session in %1").arg(m_wizard->sessionDir())
                                                 : m_wizard->lastError()));
          if (quit) QCoreApplication::exit(1);
        }
      });
    } else if (options.start_session) {
      QTimer::singleShot(0, this, [this, quit = options.quit_when_done] {
        if (!m_wizard->start()) {
          std::fprintf(stderr, "error: %s\n", qPrintable(m_wizard->lastError()));
          if (quit) QCoreApplication::exit(1);
        }
      });
    }
    m_tabs->setCurrentWidget(m_wizard);
  }
  setCentralWidget(m_tabs);
  buildMenus();
  statusBar()->showMessage(tr("Source: %1  ·  turn the dials or drag the view (left: orbit, wheel: zoom)").arg(options.source));
  resize(1280, 800);
  m_replayMode = options.mode == QLatin1String("replay");
  if (m_replayMode) m_tabs->setCurrentWidget(m_replay);
  if (!options.file.isEmpty()) QTimer::singleShot(0, this, [this, f = options.file] { openFile(f); });
}

void MainWindow::buildMenus() {
  QMenu* file = menuBar()->addMenu(tr("&File"));
  file->addAction(tr("&Open recording…"), QKeySequence::Open, this, [this] {
    const QString path = QFileDialog::getOpenFileName(
        this, tr("Open recording"), QString(),
        tr("Recordings (*.bin *.csv *.hdf5 *.h5 *.gimbal);;All files (*)"));
    if (!path.isEmpty()) openFile(path);
  });
  m_recentMenu = file->addMenu(tr("Open &recent"));
  QMenu* calib = menuBar()->addMenu(tr("&Calibration"));
  QAction* calibrate = calib->addAction(tr("&Calibrate this recording"), this, [this] {
    if (!m_recording->recording()) return;
    m_calibration->setRecording(m_recording->recording());
    m_tabs->setCurrentWidget(m_calibration);
  });
  calibrate->setShortcut(QKeySequence(Qt::CTRL | Qt::Key_K));
  calibrate->setEnabled(false);
  connect(this, &MainWindow::recordingLoaded, calibrate, [calibrate] { calibrate->setEnabled(true); });
  rebuildRecentMenu();
  file->addSeparator();
  file->addAction(tr("&Quit"), QKeySequence::Quit, qApp, &QApplication::quit);
  QMenu* help = menuBar()->addMenu(tr("&Help"));
  help->addAction(tr("&About GimbalLab"), this, [this] {
    QMessageBox::about(this, tr("About GimbalLab"),
                       tr("<b>GimbalLab %1</b><p>Lab assistant for IMU calibration and orientation "
                          "evaluation on a manual 3-axis gimbal.</p>")
                           .arg(QStringLiteral(GIMBALLAB_VERSION)));
  });
}

void MainWindow::openFile(const QString& path) {
  m_loader->load(path, {}, [this, path](core::Result<core::Recording> result) {
    if (!result.has_value() && core::io::isCancelled(result.error())) {
      statusBar()->showMessage(tr("Loading %1 cancelled").arg(path), 5000);
      emit loadCancelled(path);
      return;
    }
    if (!result.has_value()) {
      m_lastError = QString::fromStdString(result.error().message);
      emit loadFailed(m_lastError);
      if (m_quietErrors) {
        std::fprintf(stderr, "error: %s\n", qPrintable(m_lastError));
      } else {
        QMessageBox::critical(this, tr("Cannot open recording"),
                              tr("<b>%1</b><p>%2</p>").arg(path.toHtmlEscaped(), m_lastError.toHtmlEscaped()));
      }
      statusBar()->showMessage(tr("Could not open %1").arg(path), 8000);
      return;
    }
    m_lastError.clear();
    auto rec = std::make_shared<const core::Recording>(std::move(*result));
    showRecording(rec);
    m_tabs->setCurrentWidget(m_replayMode ? static_cast<QWidget*>(m_replay) : m_recording);
    addRecent(QFileInfo(path).absoluteFilePath());
    statusBar()->showMessage(tr("Opened %1: %2 samples, %3 s")
                                 .arg(path).arg(rec->n()).arg(rec->duration_s(), 0, 'f', 1));
    emit recordingLoaded(path);
  });
}

void MainWindow::showRecording(std::shared_ptr<const core::Recording> rec) {
  m_recording->setRecording(rec);
  m_replay->openRecording(rec);
  m_calibration->offerRecording(std::move(rec));
}

void MainWindow::addRecent(const QString& path) {
  QSettings s;
  QStringList recent = s.value(kRecentKey).toStringList();
  recent.removeAll(path);
  recent.prepend(path);
  while (recent.size() > kMaxRecent) recent.removeLast();
  s.setValue(kRecentKey, recent);
  rebuildRecentMenu();
}

void MainWindow::rebuildRecentMenu() {
  m_recentMenu->clear();
  const QStringList recent = QSettings().value(kRecentKey).toStringList();
  for (const QString& f : recent) m_recentMenu->addAction(f, this, [this, f] { openFile(f); });
  if (recent.isEmpty()) m_recentMenu->addAction(tr("(none yet)"))->setEnabled(false);
}

void MainWindow::dragEnterEvent(QDragEnterEvent* e) {
  if (e->mimeData()->hasUrls()) e->acceptProposedAction();
}

void MainWindow::dropEvent(QDropEvent* e) {
  for (const QUrl& url : e->mimeData()->urls())
    if (url.isLocalFile()) {
      openFile(url.toLocalFile());
      break;
    }
}

}  // namespace gimballab::ui
