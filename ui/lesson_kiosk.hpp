#pragma once
/// \file lesson_kiosk.hpp
/// The kiosk demo for open days (`gimballab --mode demo`): a guided session on the simulated
/// gimbal, played by the automatic operator at a higher speed, then its results (the wizard's
/// result page), then its PDF report page by page (two pages side by side, rendered from the
/// PDF with pdftoppm of poppler-utils), then the next session, in a loop.
#include <QImage>
#include <QList>
#include <QString>
#include <QWidget>

#include "core/gimbal/imu_simulator.hpp"

class QLabel;
class QProcess;
class QStackedWidget;
class QTimer;

namespace gimballab::ui {

class SessionWizard;

struct KioskOptions {
  QString protocol = QStringLiteral("ferraris-gimbal");
  double speed = 6.0;      ///< the automatic operator's speed factor
  int results_ms = 12000;  ///< how long the session's results stay up
  int page_ms = 7000;      ///< how long each two pages of the report stay up
  int pause_ms = 2000;     ///< after the report, before the next session
  QString out_dir;  ///< sessions and reports; empty = a "gimballab-kiosk" folder in the temp folder
  int loops = 0;    ///< sessions to play, 0 = forever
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
  /// The last report's pages as rendered for the screen (empty when they could not be).
  const QList<QImage>& reportPageImages() const { return m_pageImages; }
  /// How many of them were on screen in the last loop.
  int reportPagesShown() const { return m_shownPages; }
  SessionWizard* wizard() const { return m_wizard; }
  /// The view that shows the report's pages.
  QWidget* reportView() const { return m_reportView; }
  QString banner() const;

 signals:
  /// The session's results are on screen (the wizard's result page).
  void resultsShown();
  /// Pages first+1 .. first+count of the report are on screen.
  void reportPagesDisplayed(int first, int count);
  /// One session played to the end of its report: `ok` when its results and report were written.
  void loopFinished(int loop, bool ok, const QString& report);
  /// All `loops` sessions played (never with loops = 0).
  void allDone();

 private:
  enum class Phase { Session, Results, Report };
  void onFinished(bool ok);
  void onPhaseTimeout();
  void renderPages();
  void onPagesRendered();
  void maybeShowReport();
  void showSpread(int first);
  void endLoop();
  QString nextText() const;

  KioskOptions m_o;
  SessionWizard* m_wizard;
  QLabel* m_banner;
  QStackedWidget* m_stack;
  QWidget* m_reportView;
  QLabel* m_caption;
  QWidget* m_pageViews[2];
  QTimer* m_next;
  QTimer* m_phase;
  QProcess* m_render = nullptr;
  Phase m_phaseKind = Phase::Session;
  int m_loops = 0;
  QString m_report;
  int m_pages = 0;
  bool m_written = false;
  bool m_resultsDone = false;
  bool m_renderDone = false;
  QString m_renderError;
  QList<QImage> m_pageImages;
  int m_spread = -1;
  int m_shownPages = 0;
};

}  // namespace gimballab::ui
