#pragma once
/// \file wizard_step_page.hpp
/// The step view of the guided-session wizard: the step list, the target dials in large text
/// (the one to turn framed), the instruction, red / yellow / green status, hold countdown or
/// rotation progress, the messages, live acc / gyr plots, the 3D gimbal (or cube / turntable)
/// at the target setting with the live orientation estimate as a ghost, the dials of the
/// hand-driven simulator and the import box of a sensor that records internally. It renders
/// a core::guided::GuidedSession and reports the operator's actions as signals.
#include <QElapsedTimer>
#include <QWidget>
#include <memory>
#include <optional>

#include "core/gimbal/gimbal_model.hpp"
#include "core/math/rotation.hpp"
#include "core/recording.hpp"

class QFrame;
class QLabel;
class QLineEdit;
class QListWidget;
class QProgressBar;
class QPushButton;

namespace gimballab::core::guided {
class GuidedSession;
}
namespace gimballab::core::protocols {
struct Protocol;
}
namespace gimballab::core::filters {
class Vqf;
}
namespace gimballab::widgets {
class DialControl;
class GimbalView3D;
class TimeSeriesPlot;
}  // namespace gimballab::widgets

namespace gimballab::ui {

class WizardStepPage : public QWidget {
  Q_OBJECT
 public:
  explicit WizardStepPage(QWidget* parent = nullptr);
  ~WizardStepPage() override;

  /// Prepares the page for a session: clears the live views, shows the plots (live data) or
  /// the "no live data" view (internal recording), the dials of the hand-driven simulator.
  void begin(const core::guided::GuidedSession& s, bool manualDials);
  /// Shows the current step of `s` (`now_s`: the step log's clock).
  void refresh(const core::guided::GuidedSession& s, double now_s);
  /// Rebuilds the step list (statuses of the current repetition).
  void rebuildStepList(const core::guided::GuidedSession& s);
  /// Adds calibrated live samples to the plots and the live orientation estimate.
  void appendLive(const core::Recording& calibrated, const core::protocols::Protocol& protocol);
  /// Shows a message for the operator (red when `alarm`).
  void showMessage(const QString& text, bool alarm);
  /// Shows / hides the import box (internal recordings, after the last step).
  void showImport(bool on);

  /// The live orientation estimate q_ES (VQF on the live, calibrated data), if samples came.
  std::optional<core::math::Quat> liveEstimate() const { return m_liveQ; }
  /// The hand-driven simulator's dials (bearing, outer, inner).
  widgets::DialControl* manualDial(int i) const { return m_manualDials[i]; }
  /// The path in the import box.
  QString importPath() const;

 signals:
  void nextClicked();
  void redoClicked();
  void skipRequested(const QString& reason);
  void pauseClicked();
  void importRequested(const QString& path);
  /// The hand-driven simulator's dials were turned.
  void dialsChanged(const core::gimbal::DialAngles& dials);

 private:
  void showStepTarget(const core::protocols::Protocol& p, std::size_t index);
  void refreshEngine(const core::guided::GuidedSession& s);
  void refreshTimed(const core::guided::GuidedSession& s, double now_s);
  void setStatus(int status, const QString& word);

  widgets::GimbalView3D* m_view;
  QLabel* m_repLabel;
  QLabel* m_stepTitle;
  QLabel* m_dials[3];
  QLabel* m_instruction;
  QFrame* m_statusFrame;
  QLabel* m_statusLabel;
  QLabel* m_still;
  QProgressBar* m_progress;
  QLabel* m_messageLabel;
  QListWidget* m_stepList;
  QPushButton* m_next;
  QPushButton* m_pause;
  widgets::TimeSeriesPlot* m_accPlot;
  widgets::TimeSeriesPlot* m_gyrPlot;
  widgets::TimeSeriesPlot* m_oriPlot;
  QWidget* m_manualBox;
  widgets::DialControl* m_manualDials[3];
  QWidget* m_importBox;
  QLineEdit* m_importPath;
  std::optional<std::size_t> m_viewStep;  // step the 3D view shows
  int m_statusShown = -1;  // status whose style sheet the status frame has (-1: none yet)

  // Live orientation estimate (VQF on the live data) shown as a plot and as the ghost sensor.
  std::unique_ptr<core::filters::Vqf> m_live;
  std::optional<core::math::Quat> m_liveQ;
  double m_liveT = -1.0;
  QElapsedTimer m_ghostClock;
};

}  // namespace gimballab::ui
