#pragma once
/// \file main_window.hpp
/// The GimbalLab main window: one tab per workspace, the menus, the status bar.
#include <QMainWindow>

class QTabWidget;

namespace gimballab::ui {

class InteractiveGimbalPage;

/// Start-up choices from the command line.
struct StartOptions {
  QString file;                 ///< recording or session to open
  QString mode = "teach";       ///< guided, replay or teach
  QString protocol;             ///< protocol for guided mode
  QString source = "simulator"; ///< simulator, serial:PORT or udp:PORT
};

class MainWindow : public QMainWindow {
  Q_OBJECT
 public:
  explicit MainWindow(const StartOptions& options, QWidget* parent = nullptr);
  InteractiveGimbalPage* gimbalPage() const { return m_gimbal; }
  QTabWidget* tabs() const { return m_tabs; }

 private:
  void buildMenus();
  QTabWidget* m_tabs;
  InteractiveGimbalPage* m_gimbal;
};

}  // namespace gimballab::ui
