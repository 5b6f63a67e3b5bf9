#pragma once
/// \file replay_workspace.hpp
/// Replay and inspection of any recording or session file: stacked plots on one time axis
/// (acc, gyr, mag, the orientation of each compared filter, the error against the recording's
/// reference), one time cursor for the plots and the 3D view (the gimbal at the session's step
/// setting with each filter's estimate as a ghost in its colour, or the sensor alone), play /
/// pause at 0.1x to 10x, frame and step navigation, a looped range, the session's step list and
/// step log, filter comparison with background recomputation, a calibration to apply, and
/// export of the range, the plots and the 3D view. The state without widgets lives in
/// core/evaluation/replay_model.hpp.
///
/// Mouse on any plot: a click moves the cursor; dragging selects a range (shown on every plot;
/// the loop, the errors "in the selection", the range export and "tune on the selected range"
/// use it); Shift+drag pans; the wheel zooms the time axis.
///
/// Keys (while the workspace has the focus): Space play / pause; Left / Right one sample;
/// Shift+Left / Right one second; PageUp / PageDown previous / next step or section; Home / End;
/// + / - speed; I / O start / end of the selection at the cursor; L loop the selection;
/// Z zoom to the selection; A show everything; Esc clear the selection; Q quaternion / Euler.
#include <QElapsedTimer>
#include <QPointer>
#include <QTimer>
#include <QWidget>
#include <map>
#include <memory>
#include <optional>
#include <vector>

#include "core/calibration/calibration_info.hpp"
#include "core/evaluation/replay_model.hpp"
#include "core/recording.hpp"

class QCheckBox;
class QComboBox;
class QDoubleSpinBox;
class QGroupBox;
class QLabel;
class QListWidget;
class QPushButton;
class QScrollArea;
class QSplitter;
class QTableWidget;
class QTabWidget;
class QToolButton;
class QVBoxLayout;

namespace gimballab::widgets {
class GimbalView3D;
class TimeSeriesPlot;
}  // namespace gimballab::widgets

namespace gimballab::ui {

class ReplayFilterPanel;
class ReplayTuningPanel;

class ReplayWorkspace : public QWidget {
  Q_OBJECT
 public:
  explicit ReplayWorkspace(QWidget* parent = nullptr);
  ~ReplayWorkspace() override;

  /// Shows this recording (a session's steps and log are read from its file when
  /// rec->format is "session"). The filters chosen stay chosen and are run on it.
  void openRecording(std::shared_ptr<const core::Recording> rec);
  /// The recording shown (calibrated when a calibration is applied).
  std::shared_ptr<const core::Recording> recording() const { return m_work; }
  const core::replay::SessionTimeline* session() const { return m_session.get(); }
  core::replay::ReferenceKind reference() const { return m_reference; }

  /// Filters to compare (replaces the choice; recomputes in the background).
  void setFilters(const std::vector<core::replay::FilterChoice>& filters);
  std::vector<core::replay::FilterChoice> filters() const;
  /// Results of the runs shown now, in the order of filters().
  const std::vector<std::shared_ptr<const core::replay::FilterTrack>>& tracks() const {
    return m_tracks;
  }
  /// True while a recomputation runs.
  bool computing() const { return m_pending; }
  /// Runs stopped because a newer change came.
  std::size_t cancelledRuns() const { return m_runs.cancelledRuns(); }

  /// The time cursor.
  double cursor() const { return m_clock.cursor(); }
  void setCursor(double t_s);
  core::replay::ReplayClock& clock() { return m_clock; }
  void play();
  void pause();
  /// The selected range (NaN, NaN: none).
  std::pair<double, double> selection() const { return {m_selA, m_selB}; }
  void setSelection(double t0_s, double t1_s);
  void setLoop(bool on);
  /// Euler ZYX angles instead of quaternions in the orientation plots.
  void setEuler(bool on);
  bool euler() const { return m_euler; }

  /// Applies a calibration to the recording (nullopt: none); filters run again.
  core::Result<void> setCalibration(std::optional<core::calibration::CalibrationInfo> cal,
                                    const QString& label = {});
  /// Toggles the calibration set last (no effect without one).
  void setCalibrationApplied(bool on);
  /// A calibrated gimbal model for the expected poses of a session's steps (nullopt: the ideal
  /// gimbal); filters' errors are computed again. Refused without a session.
  core::Result<void> setGimbalModel(std::optional<core::gimbal::GimbalErrors> gimbal,
                                    const QString& label = {});
  /// The selected range as samples [first, last) of the recording ({0, 0}: none).
  std::pair<std::size_t, std::size_t> selectionSamples() const;
  /// Shows only the step-log entries of this kind (nullopt: every entry).
  void setLogFilter(std::optional<core::replay::LogKind> kind);

  /// Writes the selected range (the visible range without a selection) as recording CSV with
  /// each filter's orientation (columns FILTER_q_w ... FILTER_q_z).
  core::Result<void> exportRangeCsv(const QString& path) const;
  /// Saves a plot as PNG, SVG or PDF (by the file's extension).
  static core::Result<void> savePlot(widgets::TimeSeriesPlot* plot, const QString& path);
  /// Saves every plot shown into `dir` as NAME.EXT (ext: png, svg or pdf); returns the files.
  core::Result<QStringList> saveAllPlots(const QString& dir, const QString& ext) const;
  /// Saves the 3D view as PNG.
  core::Result<void> save3dView(const QString& path) const;
  /// Asks for a PDF file and writes the report of what is open: a session's full report, or
  /// the recording with its sections and the compared filters' errors.
  void exportReport();

  widgets::TimeSeriesPlot* accPlot() const { return m_acc; }
  widgets::TimeSeriesPlot* gyrPlot() const { return m_gyr; }
  widgets::TimeSeriesPlot* magPlot() const { return m_mag; }
  widgets::TimeSeriesPlot* errorPlot() const { return m_error; }
  /// Orientation plot of the k-th track.
  widgets::TimeSeriesPlot* orientationPlot(std::size_t k) const;
  /// Every plot shown, top to bottom.
  std::vector<widgets::TimeSeriesPlot*> plots() const;
  widgets::GimbalView3D* view3d() const { return m_view; }
  ReplayFilterPanel* filterPanel() const { return m_filterPanel; }
  ReplayTuningPanel* tuningPanel() const { return m_tuning; }
  QTableWidget* stepTable() const { return m_steps; }
  QListWidget* logList() const { return m_log; }
  QComboBox* logFilter() const { return m_logKind; }
  QTableWidget* metricsTable() const { return m_metrics; }
  /// The status line under the filters (what runs, what failed).
  QString statusText() const;

 signals:
  /// New results are shown.
  void tracksChanged();
  void cursorMoved(double t_s);

 protected:
  void keyPressEvent(QKeyEvent* e) override;

 private:
  void buildUi();
  void rebuildSignalPlots();
  void rebuildTrackPlots();
  void rebuildSessionPanel();
  void scheduleRecompute();
  void recompute();
  void onRuns(std::uint64_t generation,
              core::Result<std::vector<core::replay::FilterTrack>> result);
  void updateCursorViews();
  void update3d();
  void updateMetrics();
  void tick();
  void applyBands(widgets::TimeSeriesPlot* plot);
  void ensureCursorVisible();
  void zoomToSelection();
  void showAllTime();
  void chooseCalibrationFile();
  void chooseGimbalFile();
  void attachRangeDrag(widgets::TimeSeriesPlot* plot);
  void applyLogFilter();
  void calibrationFromStore();
  const std::vector<double>& marks() const { return m_marks; }

  std::shared_ptr<const core::Recording> m_original;  // as opened
  std::shared_ptr<const core::Recording> m_work;      // what is shown and filtered
  std::shared_ptr<const core::replay::SessionTimeline> m_session;
  core::replay::ReferenceKind m_reference = core::replay::ReferenceKind::None;
  std::optional<core::calibration::CalibrationInfo> m_cal;
  QString m_calLabel;
  bool m_calApplied = false;
  std::vector<double> m_marks;

  core::replay::ReplayClock m_clock;
  QTimer m_playTimer;
  QElapsedTimer m_playElapsed;
  double m_selA, m_selB;
  /// A press on a plot: a drag from it selects a range (the plot, its time and x in pixels).
  struct Drag {
    QPointer<widgets::TimeSeriesPlot> plot;
    double t0 = 0.0, x0 = 0.0;
    bool selecting = false;
  } m_drag;
  bool m_euler = false;

  core::replay::BackgroundRuns m_runs;
  std::uint64_t m_wanted = 0;
  bool m_pending = false;
  QTimer m_debounce;
  std::map<std::string, std::shared_ptr<const core::replay::FilterTrack>>
      m_cache;  // key: name + params
  std::vector<std::shared_ptr<const core::replay::FilterTrack>> m_tracks;
  QString m_status;

  // Widgets.
  QWidget* m_plotHost;
  QVBoxLayout* m_plotLayout;
  QScrollArea* m_scroll;
  widgets::TimeSeriesPlot* m_acc;
  widgets::TimeSeriesPlot* m_gyr;
  widgets::TimeSeriesPlot* m_mag;
  widgets::TimeSeriesPlot* m_error;
  std::vector<widgets::TimeSeriesPlot*> m_oriPlots;
  widgets::GimbalView3D* m_view;
  QLabel* m_empty;
  QLabel* m_timeLabel;
  QLabel* m_info;
  QLabel* m_statusLabel;
  QLabel* m_calStatus;
  QLabel* m_ghostLegend;
  QGroupBox* m_errBox;
  QCheckBox* m_calApply;
  QToolButton* m_playButton;
  QToolButton* m_loopButton;
  QDoubleSpinBox* m_speed;
  QComboBox* m_oriMode;
  QTabWidget* m_side;
  ReplayFilterPanel* m_filterPanel;
  ReplayTuningPanel* m_tuning = nullptr;
  QTableWidget* m_metrics;
  QTableWidget* m_steps;
  QListWidget* m_log;
  QComboBox* m_logKind;
  QLabel* m_gimbalStatus;
  QWidget* m_sessionTab;
};

}  // namespace gimballab::ui
