#pragma once
/// \file main_window.hpp
/// The GimbalLab main window: one tab per workspace, the menus, the status bar.
#include <QMainWindow>

class QTabWidget;

namespace gimballab::ui {

class InteractiveGimbalPage;
class RecordingPage;
class CalibrationPage;
class EvaluationPage;
class SessionWizard;

/// Start-up choices from the command line.
struct StartOptions {
  QString file;                 ///< recording or session to open
  QString mode = "teach";       ///< guided, replay or teach
  QString protocol;             ///< protocol for guided mode
  QString source = "simulator"; ///< simulator, serial:PORT or udp:PORT
  bool quiet_errors = false;    ///< report load errors on stderr instead of a dialog (screenshots)
};

class MainWindow : public QMainWindow {
  Q_OBJECT
 public:
  explicit MainWindow(const StartOptions& options, QWidget* parent = nullptr);
  InteractiveGimbalPage* gimbalPage() const { return m_gimbal; }
  RecordingPage* recordingPage() const { return m_recording; }
  CalibrationPage* calibrationPage() const { return m_calibration; }
  EvaluationPage* evaluationPage() const { return m_evaluation; }
  QTabWidget* tabs() const { return m_tabs; }
  /// Loads a recording in a worker thread (progress dialog with cancel after one second; Cancel
  /// stops the reader); errors go to a dialog naming the file. Emits recordingLoaded on
  /// success, loadCancelled when Cancel stopped the reader.
  void openFile(const QString& path);
  /// Last error shown (empty if none), for tests and the status bar.
  QString lastError() const { return m_lastError; }

 signals:
  void recordingLoaded(const QString& path);
  void loadFailed(const QString& message);
  void loadCancelled(const QString& path);

 protected:
  void dragEnterEvent(QDragEnterEvent* e) override;
  void dropEvent(QDropEvent* e) override;

 private:
  void buildMenus();
  void addRecent(const QString& path);
  void rebuildRecentMenu();
  QTabWidget* m_tabs;
  InteractiveGimbalPage* m_gimbal;
  RecordingPage* m_recording;
  CalibrationPage* m_calibration;
  EvaluationPage* m_evaluation;
  SessionWizard* m_wizard = nullptr;
  QMenu* m_recentMenu = nullptr;
  QString m_lastError;
  bool m_quietErrors = false;
};

}  // namespace gimballab::ui
