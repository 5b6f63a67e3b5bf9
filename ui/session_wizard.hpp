#pragma once
/// \file session_wizard.hpp
/// The guided session: a setup page (sensor, operator, protocol, repetitions, data source,
/// calibration to apply, session file), one step view that follows the SessionEngine step by
/// step (3D gimbal at the target dials with the joint to turn highlighted, the target dials in
/// large text, instruction, live acc / gyr plots, stillness, hold countdown or rotation
/// progress, status colour red -> yellow -> green, engine messages, step list) and a result
/// page (Ferraris calibration or evaluation table). Every sample goes to a SessionWriter as it
/// arrives and every engine event to the session's step log, so an interrupted session can be
/// resumed at the step where it stopped (resumeSession()).
#include "core/calibration/ferraris_calibration.hpp"
#include "core/evaluation/evaluation.hpp"
#include "core/gimbal/imu_simulator.hpp"
#include "core/protocols/step_log_alignment.hpp"
#include "core/recording.hpp"
#include "core/session/session_writer.hpp"

#include <QElapsedTimer>
#include <QPointer>
#include <QString>
#include <QWidget>
#include <functional>
#include <memory>
#include <optional>

class QComboBox;
class QLabel;
class QLineEdit;
class QListWidget;
class QProgressBar;
class QPushButton;
class QSpinBox;
class QStackedWidget;
class QTableWidget;
class QTextEdit;
class QFrame;
class QTimer;

namespace gimballab::widgets {
class GimbalView3D;
class TimeSeriesPlot;
class DialControl;
}  // namespace gimballab::widgets

namespace gimballab::core::protocols {
class SessionEngine;
}  // namespace gimballab::core::protocols

namespace gimballab::core::filters {
class Vqf;
}  // namespace gimballab::core::filters

namespace gimballab::ui {

class SampleSource;

/// Where the samples of a guided session come from.
enum class WizardSource {
  SimulatorAuto,    ///< simulated operator performing the protocol (speed factor applies)
  SimulatorManual,  ///< simulated gimbal driven by hand through three dials
  Serial,           ///< serial port, CSV line protocol (device_source.hpp)
  Udp,              ///< UDP port, CSV line protocol
  /// The sensor records to its own memory (NilsPod): the operator confirms each step, the
  /// wizard logs the step times on the computer clock, and the sensor's file is imported at
  /// the end and aligned to the log (step_log_alignment.hpp).
  Internal
};

/// The guided-session wizard (setup -> steps -> results). Used as the "Guided session" tab.
class SessionWizard : public QWidget {
  Q_OBJECT
 public:
  explicit SessionWizard(QWidget* parent = nullptr);
  ~SessionWizard() override;

  /// Preselects a protocol by name (e.g. "ferraris-gimbal"); false if it is not known.
  bool setProtocol(const QString& name);
  /// Name of the selected protocol.
  QString protocolName() const;
  /// Sensor id and operator of the setup page.
  void setSensorId(const QString& id);
  void setOperatorName(const QString& name);
  /// Repetitions of the protocol (>= 1).
  void setRepetitions(int n);
  /// Data source; `speed` is the simulator's speed factor (auto-operator only, > 0).
  void setSource(WizardSource source, double speed = 1.0);
  /// Source from a command-line spec: "simulator", "serial:PORT", "udp:PORT" or "internal"; false if
  /// the spec is not understood.
  bool setSourceSpec(const QString& spec);
  /// Simulated sensor and gimbal used by the simulator sources. Default: ideal IMU.
  void setSimulation(const core::gimbal::SimulationParams& params);
  /// Folder the session file is created in. Default: setting "session/dir", else
  /// ~/GimbalLab/sessions.
  void setSessionDir(const QString& dir);
  QString sessionDir() const;
  /// Root of the calibration store (as the calibration workspace). Default: setting
  /// "calibration/storeRoot", else ~/GimbalLab/calibrations.
  void setCalibrationStoreRoot(const QString& root);
  QString calibrationStoreRoot() const;

  /// Creates the session file and starts the source; false with lastError() on failure.
  bool start();
  /// Looks for the newest incomplete session in sessionDir() and, if `ask`, asks whether to
  /// resume it; returns its path when one was found (and resumed when accepted / !ask).
  /// Called with ask = true the first time the wizard is shown, unless the environment
  /// variable GIMBALLAB_NO_RESUME_PROMPT is set (unattended runs, tests).
  QString offerResume(bool ask = true);
  /// Resumes the interrupted session `path`: replays its committed samples through a fresh
  /// engine (the engine ends where it stopped, step log not written twice), reopens the file
  /// for appending and restarts the source. The simulated operator continues after the
  /// samples already recorded. False with lastError() on failure.
  bool resumeSession(const QString& path);
  /// "Sensor records internally": after the last step, imports the sensor's recording (any
  /// format loadRecording reads, SI units), aligns the logged step times to it, stores its
  /// samples, the aligned steps and the alignment in the session and computes the results.
  /// False with lastError() (naming the file and the problem) when it cannot be aligned; the
  /// operator may then import another file.
  bool importRecording(const QString& path);
  /// The alignment of the last imported recording.
  const std::optional<core::protocols::StepAlignment>& alignment() const { return m_alignment; }
  /// The step log of a "sensor records internally" session, or nullptr.
  const core::protocols::TimedStepLog* timedLog() const { return m_timed.get(); }
  /// Clock of the step log (s). Default: Unix time of the system clock. For tests.
  void setClockForTest(std::function<double()> clock) { m_clock = std::move(clock); }
  /// Reads the clock now: advances a running hold countdown (also done every 100 ms).
  void pollClock();
  /// Drops the source and the writer WITHOUT closing the session (as a crash would), back to
  /// the setup page. For tests of the recovery path.
  void abandonForTest();

  /// Operator actions (also on the buttons and keys Space/Enter, R, Esc).
  bool next();
  void redo();
  bool skip(const QString& reason);
  void togglePause();

  /// The engine of the running (or last) session, or nullptr.
  const core::protocols::SessionEngine* engine() const { return m_engine.get(); }
  /// The session file of the running (or last) session.
  QString sessionPath() const { return m_sessionPath; }
  /// Path of the calibration saved to the store at the end of a calibration session.
  QString savedCalibrationPath() const { return m_savedCalPath; }
  /// The computed calibration, when a Ferraris session finished.
  const std::optional<core::calibration::FerrarisResult>& calibrationResult() const { return m_calResult; }
  /// The evaluation, when an evaluation session finished.
  const std::optional<core::evaluation::EvaluationResult>& evaluationResult() const { return m_evalResult; }
  /// Last error or warning shown to the operator.
  QString lastError() const { return m_lastError; }
  /// Samples stored in the session so far.
  std::size_t samplesWritten() const;
  /// The result table of the results page.
  QTableWidget* resultTable() const { return m_resultTable; }
  /// The live orientation estimate q_ES (VQF on the live, calibrated data), if samples came.
  std::optional<core::math::Quat> liveEstimate() const { return m_liveQ; }
  /// The hand-driven simulator's dials (bearing, outer, inner), for tests.
  widgets::DialControl* manualDial(int i) const { return m_manualDials[i]; }
  /// The step view (for screenshots).
  QWidget* stepPage() const { return m_stepPage; }

 signals:
  /// The session ended: ok = results computed and the session file closed.
  void finished(bool ok);
  /// A message of the engine or the wizard for the operator.
  void message(const QString& text);

 protected:
  void keyPressEvent(QKeyEvent* e) override;
  void showEvent(QShowEvent* e) override;

 private:
  QWidget* buildSetupPage();
  QWidget* buildStepPage();
  QWidget* buildResultPage();
  void reloadCalibrations();
  void updateSourceFields();
  bool startSource(std::size_t skipSamples);
  void onSamples(const core::Recording& chunk);
  void handleEvents();
  void refreshStepView();
  void rebuildStepList();
  void finish();
  bool computeCalibration(QString* summary);
  bool computeEvaluation(QString* summary);
  void fail(const QString& msg);
  void showMessage(const QString& text, bool alarm);
  bool internalSource() const;
  double now() const;
  void afterTimedAction(const core::Result<void>& r);
  void logTimedSteps();
  void refreshTimedView();
  /// Title, target dials (the one to turn framed) and the 3D view of step `index`.
  void showStepTarget(const core::protocols::Protocol& p, std::size_t index);
  void showImport();
  void plotSessionSteps();
  void resetLiveViews();
  core::Recording liveData(const core::Recording& chunk);
  void updateLiveEstimate(const core::Recording& live);
  const std::vector<core::protocols::StepMarker>& stepMarkers() const;

  // Setup page.
  QStackedWidget* m_stack;
  QLineEdit* m_sensor;
  QLineEdit* m_operator;
  QComboBox* m_protocol;
  QLabel* m_protocolInfo;
  QSpinBox* m_reps;
  QComboBox* m_source;
  QLineEdit* m_serialPort;
  QSpinBox* m_baud;
  QLineEdit* m_profile;
  QSpinBox* m_udpPort;
  QComboBox* m_calibration;
  QLineEdit* m_sessionDir;
  QLineEdit* m_storeRoot;
  QPushButton* m_start;

  // Step page.
  QWidget* m_stepPage;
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
  QPushButton* m_redo;
  QPushButton* m_skip;
  QPushButton* m_pause;
  widgets::TimeSeriesPlot* m_accPlot;
  widgets::TimeSeriesPlot* m_gyrPlot;
  widgets::TimeSeriesPlot* m_oriPlot;
  QWidget* m_manualBox;
  widgets::DialControl* m_manualDials[3];
  QWidget* m_importBox;
  QLineEdit* m_importPath;

  // Result page.
  QLabel* m_resultTitle;
  QTextEdit* m_resultText;
  QTableWidget* m_resultTable;
  widgets::TimeSeriesPlot* m_resultPlot;

  // Session.
  std::unique_ptr<core::protocols::SessionEngine> m_engine;
  std::optional<core::session::SessionWriter> m_writer;
  QPointer<SampleSource> m_sourceObj;
  core::Recording m_rec;  // every sample of the session (for the results)
  core::gimbal::SimulationParams m_sim;
  double m_speed = 1.0;
  double m_timeOffset_s = 0.0;  // added to a resumed live source's times
  bool m_running = false;
  std::optional<std::size_t> m_viewStep;  // step the 3D view shows
  bool m_resumeOffered = false;
  QString m_sessionPath, m_savedCalPath, m_lastError;
  std::optional<core::calibration::CalibrationInfo> m_applyCal;
  std::optional<core::calibration::FerrarisResult> m_calResult;
  std::optional<core::evaluation::EvaluationResult> m_evalResult;

  // Live orientation estimate (VQF on the live data) shown as a plot and as the ghost sensor.
  std::unique_ptr<core::filters::Vqf> m_live;
  std::optional<core::math::Quat> m_liveQ;
  double m_liveT = -1.0;
  bool m_liveCalWarned = false;
  QElapsedTimer m_ghostClock;

  // "Sensor records internally".
  std::unique_ptr<core::protocols::TimedStepLog> m_timed;
  std::optional<core::protocols::StepAlignment> m_alignment;
  QString m_alignmentText;
  QTimer* m_tick = nullptr;
  std::function<double()> m_clock;
};

}  // namespace gimballab::ui
