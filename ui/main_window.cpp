#include "ui/main_window.hpp"

#include <QAbstractItemView>
#include <QActionGroup>
#include <QApplication>
#include <QClipboard>
#include <QCloseEvent>
#include <QDesktopServices>
#include <QDragEnterEvent>
#include <QItemSelectionModel>
#include <QUndoStack>
#include <QToolButton>
#include <QUrl>
#include <QFileDialog>
#include <QFileInfo>
#include <QMenuBar>
#include <QMessageBox>
#include <QMimeData>
#include <QSettings>
#include <QStatusBar>
#include <QTabWidget>
#include <QTimer>
#include <algorithm>
#include <cstdio>
#include <functional>
#include <memory>

#include "core/atomic_file.hpp"
#include "core/io/recording_loader.hpp"
#include "ui/app_settings.hpp"
#include "ui/calibration_page.hpp"
#include "ui/evaluation_page.hpp"
#include "ui/gimbal_model_page.hpp"
#include "ui/interactive_gimbal_page.hpp"
#include "ui/log_file.hpp"
#include "ui/manual_dialog.hpp"
#include "ui/lesson_player.hpp"
#include "ui/live_monitor_page.hpp"
#include "ui/noise_page.hpp"
#include "ui/recording_loader_service.hpp"
#include "ui/report_export.hpp"
#include "ui/recording_page.hpp"
#include "ui/replay_workspace.hpp"
#include "ui/session_wizard.hpp"
#include "ui/start_page.hpp"
#include "ui/theme.hpp"

namespace gimballab::ui {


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
  m_start = new StartPage(this);
  m_tabs->addTab(m_start, tr("Start"));
  m_tabs->addTab(m_gimbal, tr("Interactive gimbal"));
  {
    // Teach mode's lessons (resources/lessons); a lesson file with an error is named in the log.
    auto course = core::lessons::loadCourse();
    for (const auto& e : course.errors) std::fprintf(stderr, "warning: %s\n", e.message.c_str());
    m_lessons = new LessonPlayer(this);
    m_lessons->setLessons(std::move(course.lessons));
    m_tabs->addTab(m_lessons, tr("Lessons"));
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
  {
    // Any live source without a protocol; a recording made there opens in the replay tab.
    auto* monitor = new LiveMonitorPage(this);
    m_tabs->addTab(monitor, tr("Live monitor"));
    connect(monitor, &LiveMonitorPage::openInReplay, this, [this](const QString& path) {
      connect(this, &MainWindow::recordingLoaded, this, [this] { m_tabs->setCurrentWidget(m_replay); },
              Qt::SingleShotConnection);
      openFile(path);
    });
  }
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
  connectStartPage();
  setCentralWidget(m_tabs);
  buildMenus();
  statusBar()->showMessage(tr("Source: %1").arg(options.source));
  resize(1280, 800);
  // The last error logged stays in the status bar; a click opens the log file.
  m_errorButton = new QToolButton(this);
  m_errorButton->setAutoRaise(true);
  m_errorButton->setVisible(false);
  m_errorButton->setToolTip(tr("Open the log file"));
  connect(m_errorButton, &QToolButton::clicked, this, [] {
    QDesktopServices::openUrl(QUrl::fromLocalFile(LogFile::instance()->path()));
  });
  statusBar()->addPermanentWidget(m_errorButton);
  connect(LogFile::instance(), &LogFile::errorLogged, this, &MainWindow::showLoggedError);
  connect(m_wizard, &SessionWizard::message, this, [](const QString& text) { qCInfo(lcSession).noquote() << text; });
  connect(m_wizard, &SessionWizard::finished, this, [this](bool ok) {
    if (ok) qCInfo(lcSession).noquote() << "session finished:" << m_wizard->sessionPath();
    else qCWarning(lcSession).noquote() << "session ended without results:" << m_wizard->lastError();
  });
  settings::restoreWindow(this);
  // The last live source and device profile of a guided session, unless the command line names
  // one or nobody is there to choose (unattended runs, screenshots).
  if (!options.source_given && !options.start_session && !options.resume && !options.quit_when_done &&
      !options.quiet_errors && !settings::lastSource().isEmpty()) {
    if (m_wizard->setSourceSpec(settings::lastSource()) && !settings::lastDeviceProfile().isEmpty())
      m_wizard->setDeviceProfile(settings::lastDeviceProfile());
  }
  connect(m_wizard, &SessionWizard::finished, this, [this] { rememberSource(); });
  m_replayMode = options.mode == QLatin1String("replay");
  if (m_replayMode) m_tabs->setCurrentWidget(m_replay);
  if (!options.file.isEmpty()) QTimer::singleShot(0, this, [this, f = options.file] { openFile(f); });
}

void MainWindow::connectStartPage() {
  connect(m_start, &StartPage::calibrateRequested, this, [this] {
    m_wizard->setProtocol(QStringLiteral("ferraris-gimbal"));
    m_tabs->setCurrentWidget(m_wizard);
  });
  connect(m_start, &StartPage::evaluateRequested, this, [this] { m_tabs->setCurrentWidget(m_evaluation); });
  connect(m_start, &StartPage::teachRequested, this, [this] { m_tabs->setCurrentWidget(m_lessons); });
  connect(m_start, &StartPage::openRequested, this, [this] {
    const QString path = settings::openFileName(this, QStringLiteral("open-recording"), tr("Open recording"),
                                                tr("Recordings (*.bin *.csv *.hdf5 *.h5 *.gimbal);;All files (*)"));
    if (!path.isEmpty()) openFile(path);
  });
  connect(m_start, &StartPage::openFileRequested, this, [this](const QString& path) { openFile(path); });
  connect(m_start, &StartPage::resumeRequested, this, [this](const QString& path) {
    m_wizard->setResumePrompt(false);
    m_tabs->setCurrentWidget(m_wizard);
    if (!m_wizard->resumeSession(path))
      QMessageBox::warning(this, tr("Resume"), m_wizard->lastError().toHtmlEscaped());
  });
  connect(m_start, &StartPage::sensorRequested, this, [this](const QString& id) {
    m_calibration->setStoreRoot(m_wizard->calibrationStoreRoot());
    m_calibration->setSensorId(id);
    m_tabs->setCurrentWidget(m_calibration);
  });
  // Up to date whenever it is shown.
  connect(m_tabs, &QTabWidget::currentChanged, this, [this](int) {
    if (m_tabs->currentWidget() == m_start) refreshStartPage();
  });
  refreshStartPage();
}

void MainWindow::refreshStartPage() {
  m_start->refresh(m_wizard->sessionDir(), m_wizard->calibrationStoreRoot(), settings::recentFiles());
}

void MainWindow::buildMenus() {
  QMenu* file = menuBar()->addMenu(tr("&File"));
  file->addAction(tr("&Open recording…"), QKeySequence::Open, this, [this] {
    const QString path = settings::openFileName(this, QStringLiteral("open-recording"), tr("Open recording"),
                                                tr("Recordings (*.bin *.csv *.hdf5 *.h5 *.gimbal);;All files (*)"));
    if (!path.isEmpty()) openFile(path);
  });
  m_recentMenu = file->addMenu(tr("Open &recent"));
  connect(m_recentMenu, &QMenu::aboutToShow, this, &MainWindow::rebuildRecentMenu);  // prunes missing files
  file->addAction(tr("&Export view as image…"), QKeySequence(Qt::CTRL | Qt::SHIFT | Qt::Key_E), this, [this] {
    const QString name = m_tabs->tabText(m_tabs->currentIndex()).toLower().replace(QLatin1Char(' '), QLatin1Char('-'));
    const QString path = settings::saveFileName(this, QStringLiteral("export-view"), tr("Export view as image"),
                                                tr("PNG images (*.png)"), name + QStringLiteral(".png"));
    if (!path.isEmpty() && !exportViewImage(path))
      QMessageBox::warning(this, tr("Export view"), m_lastError.toHtmlEscaped());
  });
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
  buildEditViewMenus();
  QMenu* help = menuBar()->addMenu(tr("&Help"));
  addHelpItems(help);
}

void MainWindow::openFile(const QString& path) {
  m_loader->load(path, {}, [this, path](core::Result<core::Recording> result) {
    if (!result.has_value() && core::io::isCancelled(result.error())) {
      qCInfo(lcLoad).noquote() << "loading cancelled:" << path;
      statusBar()->showMessage(tr("Loading %1 cancelled").arg(path), 5000);
      emit loadCancelled(path);
      return;
    }
    if (!result.has_value()) {
      m_lastError = QString::fromStdString(result.error().message);
      qCWarning(lcLoad).noquote() << "cannot open" << path << "-" << m_lastError;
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
    qCInfo(lcLoad).noquote() << "opened" << path << "-" << rec->n() << "samples," << rec->duration_s() << "s";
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
  settings::addRecentFile(path);
  rebuildRecentMenu();
}

void MainWindow::rebuildRecentMenu() {
  m_recentMenu->clear();
  const QStringList recent = settings::recentFiles();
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

void MainWindow::rememberSource() const {
  const core::guided::GuidedSession* session = m_wizard->session();
  if (!session) return;
  const auto& source = session->setup().source;
  settings::setLastSource(QString::fromStdString(source.spec()));
  settings::setLastDeviceProfile(QString::fromStdString(source.device_profile));
}

void MainWindow::closeEvent(QCloseEvent* e) {
  settings::saveWindow(this);
  rememberSource();
  QMainWindow::closeEvent(e);
}

void MainWindow::showLoggedError(const QString& message) {
  const QString line = message.simplified();
  m_errorButton->setText(tr("Last error: %1").arg(fontMetrics().elidedText(line, Qt::ElideRight, 420)));
  m_errorButton->setToolTip(tr("%1\n\nClick to open the log file %2").arg(line, LogFile::instance()->path()));
  QPalette pal = m_errorButton->palette();
  pal.setColor(QPalette::ButtonText, Theme::instance()->statusColour(Theme::Status::Error));
  m_errorButton->setPalette(pal);
  m_errorButton->setVisible(true);
}

bool MainWindow::copySelection() {
  QWidget* w = QApplication::focusWidget();
  if (auto* view = qobject_cast<QAbstractItemView*>(w); view && view->selectionModel() && view->model()) {
    QModelIndexList cells = view->selectionModel()->selectedIndexes();
    if (cells.isEmpty()) return false;
    std::sort(cells.begin(), cells.end(), [](const QModelIndex& a, const QModelIndex& b) {
      return a.row() != b.row() ? a.row() < b.row() : a.column() < b.column();
    });
    QString text;
    int row = cells.front().row();
    QStringList line;
    for (const QModelIndex& c : cells) {
      if (c.row() != row) {
        text += line.join(QLatin1Char('\t')) + QLatin1Char('\n');
        line.clear();
        row = c.row();
      }
      line.append(c.data().toString());
    }
    text += line.join(QLatin1Char('\t')) + QLatin1Char('\n');
    QApplication::clipboard()->setText(text);
    return true;
  }
  // Line edits, text views, labels with selectable text and the like copy themselves.
  return w && QMetaObject::invokeMethod(w, "copy");
}

bool MainWindow::exportViewImage(const QString& path) {
  QWidget* page = m_tabs->currentWidget();
  const QPixmap pix = page ? page->grab() : QPixmap();
  const auto saved = core::writeFileAtomicVia(path.toStdString(), [&](const std::string& temp) -> core::Result<void> {
    if (pix.isNull() || !pix.save(QString::fromStdString(temp), "PNG"))
      return core::fail(core::ErrorKind::Io, path.toStdString() + ": the image was not written");
    return {};
  });
  if (!saved) {
    m_lastError = tr("Cannot write the image %1").arg(path);
    qCWarning(lcApp).noquote() << m_lastError;
    return false;
  }
  qCInfo(lcApp).noquote() << "view exported to" << path;
  statusBar()->showMessage(tr("View saved as %1").arg(path), 5000);
  return true;
}

void MainWindow::buildEditViewMenus() {
  // Edit: undo / redo act on the current workspace's history (a page with a QUndoStack).
  QMenu* edit = menuBar()->addMenu(tr("&Edit"));
  const auto currentStack = [this]() -> QUndoStack* {
    QWidget* page = m_tabs->currentWidget();
    return page ? page->findChild<QUndoStack*>() : nullptr;
  };
  QAction* undo = edit->addAction(tr("&Undo"), QKeySequence::Undo, this, [currentStack] {
    if (QUndoStack* st = currentStack()) st->undo();
  });
  QAction* redo = edit->addAction(tr("&Redo"), QKeySequence::Redo, this, [currentStack] {
    if (QUndoStack* st = currentStack()) st->redo();
  });
  // The pages' own undo buttons keep their shortcuts; these menu items follow the tab shown.
  undo->setShortcutContext(Qt::WidgetShortcut);
  redo->setShortcutContext(Qt::WidgetShortcut);
  connect(edit, &QMenu::aboutToShow, this, [currentStack, undo, redo] {
    QUndoStack* st = currentStack();
    undo->setEnabled(st && st->canUndo());
    redo->setEnabled(st && st->canRedo());
    undo->setText(st && st->canUndo() ? tr("&Undo %1").arg(st->undoText()) : tr("&Undo"));
    redo->setText(st && st->canRedo() ? tr("&Redo %1").arg(st->redoText()) : tr("&Redo"));
  });
  edit->addSeparator();
  QAction* copy = edit->addAction(tr("&Copy"), this, [this] { copySelection(); });
  copy->setShortcut(QKeySequence::Copy);
  copy->setShortcutContext(Qt::WidgetShortcut);  // Ctrl+C stays with the focused widget

  // View: the workspaces, the theme and the font size.
  QMenu* view = menuBar()->addMenu(tr("&View"));
  QMenu* spaces = view->addMenu(tr("&Workspaces"));
  connect(spaces, &QMenu::aboutToShow, this, [this, spaces] {
    spaces->clear();
    for (int i = 0; i < m_tabs->count(); ++i) {
      QAction* a = spaces->addAction(m_tabs->tabText(i), this, [this, i] { m_tabs->setCurrentIndex(i); });
      a->setCheckable(true);
      a->setChecked(i == m_tabs->currentIndex());
      if (i < 9) a->setShortcut(QKeySequence(Qt::ALT | static_cast<Qt::Key>(Qt::Key_1 + i)));
      a->setShortcutContext(Qt::WidgetShortcut);  // shown here; the window's own actions below act
    }
  });
  for (int i = 0; i < 9; ++i) {  // Alt+1 .. Alt+9 also when the menu was never opened
    auto* a = new QAction(this);
    a->setShortcut(QKeySequence(Qt::ALT | static_cast<Qt::Key>(Qt::Key_1 + i)));
    connect(a, &QAction::triggered, this, [this, i] {
      if (i < m_tabs->count()) m_tabs->setCurrentIndex(i);
    });
    addAction(a);
  }
  QMenu* themes = view->addMenu(tr("&Theme"));
  m_themeGroup = new QActionGroup(this);
  const ThemeChoice current = Theme::instance()->choice();
  for (auto [choice, label] : {std::pair{ThemeChoice::System, tr("Follow the &desktop")},
                               std::pair{ThemeChoice::Light, tr("&Light")}, std::pair{ThemeChoice::Dark, tr("&Dark")}}) {
    QAction* a = themes->addAction(label, this, [choice] {
      Theme::instance()->apply(choice);
      settings::setTheme(themeName(choice));
      qCInfo(lcApp).noquote() << "theme:" << themeName(choice);
    });
    a->setCheckable(true);
    a->setChecked(choice == current);
    a->setData(themeName(choice));
    m_themeGroup->addAction(a);
  }
  view->addSeparator();
  const auto scaleBy = [](double factor) {
    Theme* t = Theme::instance();
    t->setFontScale(factor == 0.0 ? 1.0 : t->fontScale() * factor);
    settings::setFontScale(t->fontScale());
  };
  view->addAction(tr("&Larger text"), QKeySequence::ZoomIn, this, [scaleBy] { scaleBy(1.1); });
  view->addAction(tr("&Smaller text"), QKeySequence::ZoomOut, this, [scaleBy] { scaleBy(1.0 / 1.1); });
  view->addAction(tr("&Normal text size"), QKeySequence(Qt::CTRL | Qt::Key_0), this, [scaleBy] { scaleBy(0.0); });
}

void MainWindow::addHelpItems(QMenu* help) {
  help->addAction(tr("&Manual"), QKeySequence::HelpContents, this, [this] {
    auto* dlg = new ManualDialog(this);
    dlg->setAttribute(Qt::WA_DeleteOnClose);
    dlg->show();
  });
  help->addAction(tr("&Keyboard shortcuts"), this, [this] {
    QString rows;
    const std::function<void(QMenu*, const QString&)> walk = [&](QMenu* menu, const QString& where) {
      for (QAction* a : menu->actions()) {
        if (a->menu()) walk(a->menu(), where + QStringLiteral(" › ") + a->menu()->title().remove(QLatin1Char('&')));
        else if (!a->shortcut().isEmpty())
          rows += QStringLiteral("<tr><td><b>%1</b></td><td>%2 › %3</td></tr>")
                      .arg(a->shortcut().toString(QKeySequence::NativeText).toHtmlEscaped(), where.toHtmlEscaped(),
                           a->text().remove(QLatin1Char('&')).toHtmlEscaped());
      }
    };
    for (QAction* top : menuBar()->actions())
      if (top->menu()) walk(top->menu(), top->text().remove(QLatin1Char('&')));
    rows += tr("<tr><td><b>Alt+1 … Alt+9</b></td><td>Show a workspace</td></tr>"
               "<tr><td><b>Space / Enter</b></td><td>Guided session › next step</td></tr>"
               "<tr><td><b>R</b></td><td>Guided session › redo the step</td></tr>"
               "<tr><td><b>Esc</b></td><td>Guided session › pause</td></tr>");
    QMessageBox box(this);
    box.setWindowTitle(tr("Keyboard shortcuts"));
    box.setText(QStringLiteral("<table cellspacing=6>%1</table>").arg(rows));
    box.exec();
  });
  help->addSeparator();
  help->addAction(tr("&About GimbalLab"), this, [this] {
    QMessageBox::about(
        this, tr("About GimbalLab"),
        tr("<b>GimbalLab %1</b><p>Lab assistant for IMU calibration and orientation evaluation on a "
           "manual 3-axis gimbal.</p>"
           "<p>Build: %2, %3 %4, Qt %5 (running on Qt %6).</p>"
           "<p><b>Licences</b><br>"
           "GimbalLab is distributed under the GNU General Public License, version 3 or later, "
           "because it links QCustomPlot.<br>"
           "Qt: GNU LGPL version 3 (The Qt Company and contributors).<br>"
           "QCustomPlot: GNU GPL version 3 or later (Emanuel Eichhammer).<br>"
           "VTK, the Visualization Toolkit: BSD 3-clause licence (Kitware).<br>"
           "Eigen: Mozilla Public License 2.0.<br>"
           "nlohmann/json: MIT; CLI11: BSD 3-clause; HDF5: BSD-style; SQLite: public domain.</p>"
           "<p><b>Bundled data</b> (the recordings the tests read, in the source's tests/data): "
           "NilsPod recordings from NilsPodLib and BioPsyKit (MIT), a Ferraris session from imucal "
           "(MIT), five trials of the BROAD benchmark (CC BY 4.0; D. Laidig, M. Caruso, A. Cereatti, "
           "T. Seel, Data 6(7):72, 2021).</p>"
           "<p>Log file: %7</p>")
            .arg(QStringLiteral(GIMBALLAB_VERSION), QStringLiteral(__DATE__),
#if defined(__clang__)
                 QStringLiteral("clang"), QStringLiteral(__clang_version__),
#elif defined(__GNUC__)
                 QStringLiteral("GCC"), QStringLiteral(__VERSION__),
#else
                 QString(), QString(),
#endif
                 QStringLiteral(QT_VERSION_STR), QString::fromLatin1(qVersion()),
                 LogFile::instance()->path().toHtmlEscaped()));
  });
}

}  // namespace gimballab::ui
