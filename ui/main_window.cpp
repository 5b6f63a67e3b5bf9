#include "ui/main_window.hpp"

#include <QApplication>
#include <QMenuBar>
#include <QMessageBox>
#include <QStatusBar>
#include <QTabWidget>

#include "ui/interactive_gimbal_page.hpp"

namespace gimballab::ui {

MainWindow::MainWindow(const StartOptions& options, QWidget* parent) : QMainWindow(parent) {
  setWindowTitle(tr("GimbalLab"));
  m_tabs = new QTabWidget(this);
  m_tabs->setDocumentMode(true);
  m_gimbal = new InteractiveGimbalPage(this);
  m_tabs->addTab(m_gimbal, tr("Interactive gimbal"));
  setCentralWidget(m_tabs);
  buildMenus();
  statusBar()->showMessage(tr("Source: %1  ·  turn the dials or drag the view (left: orbit, wheel: zoom)").arg(options.source));
  resize(1280, 800);
}

void MainWindow::buildMenus() {
  QMenu* file = menuBar()->addMenu(tr("&File"));
  file->addAction(tr("&Quit"), QKeySequence::Quit, qApp, &QApplication::quit);
  QMenu* help = menuBar()->addMenu(tr("&Help"));
  help->addAction(tr("&About GimbalLab"), this, [this] {
    QMessageBox::about(this, tr("About GimbalLab"),
                       tr("<b>GimbalLab %1</b><p>Lab assistant for IMU calibration and orientation "
                          "evaluation on a manual 3-axis gimbal.</p>")
                           .arg(QStringLiteral(GIMBALLAB_VERSION)));
  });
}

}  // namespace gimballab::ui
