#pragma once
/// \file main_window.hpp
/// The GimbalLab main window: one tab per workspace, the menus, the status bar.
#include <QMainWindow>
#include <memory>
#include <optional>

#include "core/gimbal/imu_simulator.hpp"
#include "core/recording.hpp"

class QTabWidget;
class QToolButton;
class QActionGroup;

namespace gimballab::ui {

class InteractiveGimbalPage;
class RecordingPage;
class ReplayWorkspace;
class CalibrationPage;
class EvaluationPage;
class SessionWizard;
class StartPage;
class LessonPlayer;
class RecordingLoaderService;

/// Start-up choices from the command line.
struct StartOptions {
  QString file;                 ///< recording or session to open
  QString mode = "teach";       ///< guided, replay or teach
  QString protocol;             ///< protocol for guided mode
  QString source = "simulator"; ///< a source spec (core::guided::SourceSettings::fromSpec)
  QString device_profile;       ///< device profile file for serial / UDP, empty = generic
  bool source_given = false;    ///< source or profile named on the command line (else the last one chosen)
  bool quiet_errors = false;    ///< report load errors on stderr instead of a dialog (screenshots)
  // Guided mode, unattended (demos, kiosk set-ups, tests):
  bool start_session = false;   ///< start the guided session right away
  bool resume = false;          ///< resume the newest interrupted session without asking
  bool quit_when_done = false;  ///< exit when the guided session ends (status 0 = results saved)
  double speed = 0.0;           ///< simulated operator's speed factor (> 0), 0 = default
  int repetitions = 0;          ///< repetitions of the protocol, 0 = the protocol's own
  QString sensor_id;            ///< sensor id of the session
  QString session_dir;          ///< folder of the session files, empty = the setting
  QString store_root;           ///< calibration store, empty = the setting
  std::optional<core::gimbal::SimulationParams> simulation;  ///< simulated sensor and gimbal
};

class MainWindow : public QMainWindow {
  Q_OBJECT
 public:
  explicit MainWindow(const StartOptions& options, QWidget* parent = nullptr);
  InteractiveGimbalPage* gimbalPage() const { return m_gimbal; }
  RecordingPage* recordingPage() const { return m_recording; }
  /// The replay and inspection workspace (every opened file is shown there too).
  ReplayWorkspace* replayWorkspace() const { return m_replay; }
  CalibrationPage* calibrationPage() const { return m_calibration; }
  /// The first tab: the four jobs, the interrupted session, recent files, the sensors.
  StartPage* startPage() const { return m_start; }
  EvaluationPage* evaluationPage() const { return m_evaluation; }
  QTabWidget* tabs() const { return m_tabs; }
  /// Loads a recording through the window's RecordingLoaderService (worker thread, progress
  /// dialog with Cancel after one second, the units dialog when the file needs units or a
  /// rate); errors go to a dialog naming the file (stderr with quiet_errors, which also skips
  /// the units question). Emits recordingLoaded on success, loadCancelled when the load was
  /// cancelled (the recording shown stays). Menu, recent files and drag and drop come here.
  void openFile(const QString& path);
  /// Shows `rec` on the Recording tab and offers it to the Calibration tab.
  void showRecording(std::shared_ptr<const core::Recording> rec);
  RecordingLoaderService* loader() const { return m_loader; }
  /// Last error shown (empty if none), for tests and the status bar.
  QString lastError() const { return m_lastError; }
  /// The status bar's button with the last error logged (opens the log file).
  QToolButton* errorButton() const { return m_errorButton; }
  /// Copies the focused widget's selection (text, or a table's selected cells as tab-separated
  /// rows) to the clipboard. False when nothing could be copied.
  bool copySelection();
  /// The current tab as a PNG file. False with the reason in lastError() on failure.
  bool exportViewImage(const QString& path);

 signals:
  void recordingLoaded(const QString& path);
  void loadFailed(const QString& message);
  void loadCancelled(const QString& path);

 protected:
  void dragEnterEvent(QDragEnterEvent* e) override;
  void dropEvent(QDropEvent* e) override;
  void closeEvent(QCloseEvent* e) override;

 private:
  void buildMenus();
  void connectStartPage();
  void refreshStartPage();
  void addRecent(const QString& path);
  void rebuildRecentMenu();
  void buildEditViewMenus();
  void addHelpItems(QMenu* help);
  void showLoggedError(const QString& message);
  void rememberSource() const;
  QTabWidget* m_tabs;
  StartPage* m_start = nullptr;
  LessonPlayer* m_lessons = nullptr;
  InteractiveGimbalPage* m_gimbal;
  RecordingPage* m_recording;
  ReplayWorkspace* m_replay = nullptr;
  bool m_replayMode = false;
  CalibrationPage* m_calibration;
  EvaluationPage* m_evaluation;
  SessionWizard* m_wizard = nullptr;
  QMenu* m_recentMenu = nullptr;
  RecordingLoaderService* m_loader = nullptr;
  QString m_lastError;
  bool m_quietErrors = false;
  QToolButton* m_errorButton = nullptr;
  QActionGroup* m_themeGroup = nullptr;
};

}  // namespace gimballab::ui
