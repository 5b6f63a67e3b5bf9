#pragma once
/// \file session_wizard.hpp
/// The guided-session wizard (the "Guided session" tab): a setup page, the step view and the
/// result page over one core::guided::GuidedSession, which runs the session (file, engine,
/// step log, results; docs/ARCHITECTURE.md, "Guided sessions"). The wizard creates the
/// source with core::guided::makeSource (the same factory as `gimballab-cli session run`),
/// feeds its samples to the session, turns keys and buttons into operator actions
/// (Space / Enter = next, R = redo, Esc = pause) and renders what the session reports.
#include <QElapsedTimer>
#include <QPointer>
#include <QString>
#include <QWidget>
#include <functional>
#include <optional>

#include "core/calibration/ferraris_calibration.hpp"
#include "core/evaluation/evaluation.hpp"
#include "core/gimbal/imu_simulator.hpp"
#include "core/guided/guided_session.hpp"
#include "core/guided/source_link.hpp"

class QLabel;
class QPushButton;
class QStackedWidget;
class QTableWidget;
class QTimer;

namespace gimballab::widgets {
class DialControl;
}

namespace gimballab::ui {

class StreamSource;
class WizardResultPage;
class WizardSetupPage;
class WizardStepPage;

class SessionWizard : public QWidget {
  Q_OBJECT
 public:
  explicit SessionWizard(QWidget* parent = nullptr);
  ~SessionWizard() override;

  // Setup (the setup page's fields).
  bool setProtocol(const QString& name);
  QString protocolName() const;
  void setSensorId(const QString& id);
  void setOperatorName(const QString& name);
  void setRepetitions(int n);
  /// Data source; `speed` is the simulator's speed factor (automatic operator only, > 0).
  void setSource(core::guided::SourceKind kind, double speed = 1.0);
  /// Source from a command-line spec ("simulator", "simulator-manual", "serial:PORT",
  /// "udp:PORT", "internal"); false if the spec is not understood.
  bool setSourceSpec(const QString& spec);
  /// Device profile file for serial / UDP devices (empty: generic, g and deg/s).
  void setDeviceProfile(const QString& path);
  /// Simulated sensor and gimbal used by the simulator sources. Default: ideal IMU.
  void setSimulation(const core::gimbal::SimulationParams& params);
  /// Folder the session file is created in (default: setting "session/dir", else
  /// ~/GimbalLab/sessions) and root of the calibration store.
  void setSessionDir(const QString& dir);
  QString sessionDir() const;
  void setCalibrationStoreRoot(const QString& root);
  QString calibrationStoreRoot() const;
  /// Whether the wizard offers to resume an interrupted session when it is first shown.
  /// Default: true; unattended runs (--start, --resume) turn it off.
  void setResumePrompt(bool on) { m_resumePrompt = on; }
  /// The clock of a step log without live data (Unix time, s). Default: the system clock.
  void setClock(std::function<double()> clock) { m_clock = std::move(clock); }

  /// Creates the session and starts its source; false with lastError() on failure.
  bool start();
  /// Looks for the newest interrupted session in sessionDir() and, if `ask`, asks whether to
  /// resume it; returns its path when one was found (and resumed when accepted / !ask).
  QString offerResume(bool ask = true);
  /// Resumes the interrupted session `path` where it stopped. False with lastError().
  bool resumeSession(const QString& path);
  /// "Sensor records internally": after the last step, loads the sensor's recording, aligns
  /// the logged steps to it and computes the results. False with lastError().
  bool importRecording(const QString& path);
  /// Reads the clock now: advances a running hold countdown (also done every 100 ms).
  void pollClock();

  /// Operator actions (also on the buttons and keys Space/Enter, R, Esc).
  bool next();
  void redo();
  bool skip(const QString& reason);
  void togglePause();

  /// The running (or last) session, or nullptr.
  const core::guided::GuidedSession* session() const { return m_session ? &*m_session : nullptr; }
  const core::protocols::SessionEngine* engine() const;
  const core::protocols::TimedStepLog* timedLog() const;
  const std::optional<core::protocols::StepAlignment>& alignment() const;
  /// The session file of the running (or last) session.
  QString sessionPath() const;
  /// What the last session computed.
  const std::optional<core::guided::GuidedResult>& result() const { return m_result; }
  /// Path of the calibration saved to the store at the end of a calibration session.
  QString savedCalibrationPath() const;
  /// The computed calibration / evaluation of the last session, or nullptr.
  const core::calibration::FerrarisResult* calibrationResult() const;
  const core::evaluation::EvaluationResult* evaluationResult() const;
  /// Last error shown to the operator.
  QString lastError() const { return m_lastError; }
  /// Samples stored in the session so far.
  std::size_t samplesWritten() const;
  /// The result table of the results page.
  QTableWidget* resultTable() const;
  /// The live orientation estimate q_ES (VQF on the live, calibrated data), if samples came, as
  /// drawn: the views take the samples once per frame (flushLiveViews() draws them now).
  std::optional<core::math::Quat> liveEstimate() const;
  /// Gives the live views (plots, estimate) the samples received since the last frame now.
  void flushLiveViews();
  /// The hand-driven simulator's dials (bearing, outer, inner).
  widgets::DialControl* manualDial(int i) const;
  /// The step view (for screenshots).
  QWidget* stepPage() const;
  /// The live rate line: the rate measured on the device clock beside the nominal one, jitter
  /// and drops, with the warning when they differ by more than 0.5 % (empty before data).
  QString rateText() const;
  /// The rate line is showing the rate warning.
  bool rateWarningShown() const { return m_rateWarning; }
  /// Ends the running session without results (the "Cancel session…" button): with `ask`, asks
  /// first, saying what is kept (cancelConfirmationText()). The session file keeps what was
  /// recorded and stays resumable; a sensor's recording over Bluetooth is stopped
  /// (GuidedSession::cancel). Back on the setup page; true when the session was cancelled.
  bool cancelSession(bool ask = true);
  /// The question cancelSession() asks: the session file so far is kept and can be resumed.
  QString cancelConfirmationText() const;
  /// The status line of a sensor that records internally: whether it is logging to its flash
  /// (GuidedSession::sensorLogging()), or that it is started by hand; empty for live sources.
  QString sensorLoggingText() const;
  /// The status line shown while the live source is lost (names it and how long it has been
  /// silent; "gone ..., reopening it" for a serial port), empty while data comes.
  QString sourceLossText() const;
  /// What the live source noticed (a second UDP sender ignored, ...), empty when nothing.
  QString sourceNoticeText() const;

 signals:
  /// The session ended: ok = results computed and the session file closed.
  void finished(bool ok);
  /// A message of the session for the operator.
  void message(const QString& text);

 protected:
  void keyPressEvent(QKeyEvent* e) override;
  void showEvent(QShowEvent* e) override;

 private:
  bool begin(core::guided::GuidedSession session);
  bool startSource();
  void stopSource();
  void onSamples(const core::Recording& chunk);
  /// Shows the session's messages and, when its steps changed, the step list; finishes
  /// when the session is ready.
  void refreshFromSession();
  void finish();
  void fail(const QString& msg);
  double now() const { return m_clock(); }

  /// Draws what arrived since the last frame (plots, live estimate, rate line, step view):
  /// at most kMaxFps times a second, however often samples come.
  void drawFrame();
  void updateRateLine();
  void onLinkEvent(const core::guided::LinkEvent& e);
  void showLinkStatus(const QString& text);
  void showSourceNotice(const QString& text);
  void updateSensorLine();
  static constexpr int kMaxFps = 30;
  QStackedWidget* m_stack;
  QLabel* m_rate = nullptr;
  QWidget* m_sessionBar = nullptr;    // sensor logging line and Cancel, while a session runs
  QLabel* m_sensorLine = nullptr;     // whether the sensor records internally
  QPushButton* m_cancel = nullptr;
  QLabel* m_linkLine = nullptr;  // the source is lost
  QLabel* m_noticeLine = nullptr;  // what the source noticed
  bool m_rateWarning = false;
  int m_rateStyle = -1;            // the style sheet the rate line has (-1 none, 0 normal, 1 warning)
  QElapsedTimer m_rateClock;       // the rate line is rewritten twice a second
  core::Recording m_pendingLive;   // calibrated samples not drawn yet
  QTimer* m_frame = nullptr;
  WizardSetupPage* m_setup;
  WizardStepPage* m_steps;
  WizardResultPage* m_results;
  std::optional<core::guided::GuidedSession> m_session;
  std::optional<core::guided::GuidedResult> m_result;
  QPointer<StreamSource> m_source;
  QTimer* m_tick = nullptr;
  std::function<double()> m_clock;
  QString m_lastError;
  bool m_resumePrompt = true;
  bool m_resumeOffered = false;
};

}  // namespace gimballab::ui
