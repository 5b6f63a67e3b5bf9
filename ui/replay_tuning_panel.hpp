#pragma once
/// \file replay_tuning_panel.hpp
/// Parameter tuning as the BROAD paper does it (core/evaluation/tuning.hpp): a grid over one
/// or two parameters of a filter on the recording shown and any further files, run on a worker
/// thread (Cancel stops it), the mean RMSE against the parameter as a line or, for two
/// parameters, a heat map, with the optimum marked. "Use best" hands the best parameters to
/// the filter comparison.
#include <QWidget>
#include <atomic>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "core/evaluation/tuning.hpp"
#include "core/recording.hpp"

class QCheckBox;
class QComboBox;
class QCustomPlot;
class QDoubleSpinBox;
class QLabel;
class QListWidget;
class QProgressBar;
class QPushButton;
class QSpinBox;

namespace gimballab::ui {

class ReplayTuningPanel : public QWidget {
  Q_OBJECT
 public:
  explicit ReplayTuningPanel(QWidget* parent = nullptr);
  ~ReplayTuningPanel() override;
  /// The recording shown in the workspace (always tuned on) and the session's protocol name
  /// (the thesis metric needs it; empty otherwise).
  void setRecording(std::shared_ptr<const core::Recording> rec, const std::string& protocol);
  /// Further recordings to tune on.
  void addRecording(std::shared_ptr<const core::Recording> rec);
  /// The workspace's selected range as samples [first, last) of the shown recording (first >=
  /// last: none). With "selected range only" checked the grid runs on those samples of it.
  void setSelection(std::size_t first, std::size_t last);
  /// Tune on the selected range only (has no effect without a selection).
  void setOnSelection(bool on);
  bool onSelection() const;
  /// The samples of the shown recording the grid runs on: [0, n) or the selection.
  std::pair<std::size_t, std::size_t> tunedRange() const;
  /// The request the controls describe now.
  core::evaluation::TuneRequest request() const;
  void setRequest(const core::evaluation::TuneRequest& r);
  /// Starts the grid (cancels one that runs).
  void run();
  void cancel();
  bool running() const { return m_running; }
  const std::optional<core::evaluation::TuneResult>& result() const { return m_result; }
  QCustomPlot* plot() const { return m_plot; }
  QString statusText() const;

 signals:
  /// The user wants the best parameters in the comparison.
  void useParameters(const std::string& filter, const std::map<std::string, double>& params);
  void finished(bool ok);

 private:
  void fillParams();
  void showResult();
  void joinWorker();
  struct AxisRow {
    QComboBox* param;
    QDoubleSpinBox* lo;
    QDoubleSpinBox* hi;
    QSpinBox* n;
    QCheckBox* log;
  };
  QComboBox* m_filter;
  QComboBox* m_metric;
  AxisRow m_axis[2];
  QCheckBox* m_two;
  QCheckBox* m_onSelection;
  std::size_t m_selFirst = 0, m_selLast = 0;
  QListWidget* m_files;
  QPushButton* m_run;
  QPushButton* m_cancelButton;
  QPushButton* m_use;
  QProgressBar* m_progress;
  QLabel* m_status;
  QCustomPlot* m_plot;
  std::shared_ptr<const core::Recording> m_rec;
  std::vector<std::shared_ptr<const core::Recording>> m_more;
  std::string m_protocol;
  std::optional<core::evaluation::TuneResult> m_result;
  std::thread m_worker;
  std::shared_ptr<std::atomic<bool>> m_cancel;
  std::uint64_t m_runId = 0;
  bool m_running = false;
};

}  // namespace gimballab::ui
