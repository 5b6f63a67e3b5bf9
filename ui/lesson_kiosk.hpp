#pragma once
/// \file lesson_kiosk.hpp
/// The kiosk demo for open days (`gimballab --mode demo`): a guided session on the simulated
/// gimbal, played by the automatic operator at a higher speed, then its results and its PDF
/// report, then the next session, in a loop.
#include <QString>
#include <QWidget>

#include "core/gimbal/imu_simulator.hpp"

class QLabel;
class QTimer;

namespace gimballab::ui {

class SessionWizard;

struct KioskOptions {
  QString protocol = QStringLiteral("ferraris-gimbal");
  double speed = 6.0;    ///< the automatic operator's speed factor
  int pause_ms = 20000;  ///< how long the results stay up before the next session
  QString out_dir;       ///< sessions and reports; empty = a "gimballab-kiosk" folder in the temp folder
  int loops = 0;         ///< sessions to play, 0 = forever
  core::gimbal::SimulationParams simulation = [] {
    core::gimbal::SimulationParams p;
    p.imu = core::gimbal::ImuErrors::typical(7);
    p.gimbal = core::gimbal::GimbalErrors::typical(7);
    return p;
  }();
};

class KioskDemo : public QWidget {
  Q_OBJECT
 public:
  explicit KioskDemo(KioskOptions options, QWidget* parent = nullptr);
  /// Starts the first session.
  void start();
  int loopsDone() const { return m_loops; }
  /// The report of the last finished session and its page count.
  QString lastReport() const { return m_report; }
  int lastReportPages() const { return m_pages; }
  SessionWizard* wizard() const { return m_wizard; }
  QString banner() const;

 signals:
  /// One session played: `ok` when its results and report were written.
  void loopFinished(int loop, bool ok, const QString& report);
  /// All `loops` sessions played (never with loops = 0).
  void allDone();

 private:
  void onFinished(bool ok);
  KioskOptions m_o;
  SessionWizard* m_wizard;
  QLabel* m_banner;
  QTimer* m_next;
  int m_loops = 0;
  QString m_report;
  int m_pages = 0;
};

}  // namespace gimballab::ui
