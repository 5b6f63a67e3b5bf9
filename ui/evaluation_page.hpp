#pragma once
/// \file evaluation_page.hpp
/// Evaluation workspace: pick recordings (repetitions, sensor labels), protocol, calibration,
/// filters and their parameters; run the thesis-style evaluation in a worker thread with
/// progress and cancel; show the result table in the thesis layout (core's evaluationTable,
/// copyable, exported as the evaluation folder of `gimballab-cli evaluate`),
/// per-step error plots for roll and pitch (the PDF report's chart, ui/report_charts), and the
/// static sections on the recording's plot. Files are read through RecordingLoaderService
/// (worker thread, progress, units question). The protocol, calibration file, section method,
/// table, interval level and every filter's check and parameters are remembered (QSettings,
/// settings::pageValue) and come back in the next page made.
#include <QWidget>
#include <atomic>
#include <memory>
#include <optional>

#include "core/evaluation/evaluation.hpp"
#include "core/result_table.hpp"

class QComboBox;
class QCustomPlot;
class QLabel;
class QProgressBar;
class QPushButton;
class QTableWidget;
class QTreeWidget;
class QTimer;
class QSpinBox;
class QLineEdit;

namespace gimballab::widgets {
class TimeSeriesPlot;
}

namespace gimballab::ui {

class RecordingLoaderService;

class EvaluationPage : public QWidget {
  Q_OBJECT
 public:
  explicit EvaluationPage(QWidget* parent = nullptr);

  /// Adds a recording as a repetition of `sensor` (empty: sensor id or file name).
  void addRecording(std::shared_ptr<const core::Recording> rec, const QString& sensor = {});
  /// Adds the recordings in `files`, in this order, each under its sensor id or file name.
  /// Returns at once: the page's RecordingLoaderService reads them one after the other and
  /// fileAdded tells each outcome. A file that cannot be read adds nothing and is named in a
  /// warning; a cancelled read adds nothing and says nothing.
  void addFiles(const QStringList& files);
  /// The service the page reads files with.
  RecordingLoaderService* loader() const { return m_loader; }
  /// Replaces the list by simulated repetitions of the current protocol: `sensors` sensors with
  /// their own typical IMU errors x `repetitions` runs (seeded, reproducible).
  void addSimulated(int sensors, int repetitions);
  /// Selects the protocol by name; returns false if it is unknown or not an evaluation protocol.
  bool setProtocol(const QString& name);
  /// Enables a filter and sets a parameter (the GUI's tree does the same).
  void setFilterEnabled(const QString& filter, bool on);
  void setFilterParam(const QString& filter, const QString& param, double value);
  /// Starts the evaluation in a worker thread (no-op while one runs).
  void run();
  void cancel();
  bool running() const { return m_running; }
  /// The last result (empty before the first successful run).
  const std::optional<core::evaluation::EvaluationResult>& result() const { return m_result; }
  QString lastError() const { return m_lastError; }
  QTableWidget* resultTable() const { return m_table; }
  /// The table as tab-separated text (what Copy puts on the clipboard).
  QString tableText() const;
  /// The table shown (core/evaluation/evaluation_tables.hpp evaluationTable of the result).
  const core::ResultTable& shownTable() const { return m_shown; }
  /// Writes the evaluation folder (summary.csv, steps.csv, summary.json) into `dir`; returns an
  /// error message or "".
  QString exportCsv(const QString& dir) const;
  int recordingCount() const { return static_cast<int>(m_inputs.size()); }
  /// The list of recordings: file name, sensor, repetition.
  QTableWidget* inputTable() const { return m_inputTable; }
  /// The per-step error charts of the last result (plotStepErrors for roll and for pitch).
  QCustomPlot* rollPlot() const { return m_rollPlot; }
  QCustomPlot* pitchPlot() const { return m_pitchPlot; }
  /// The protocol chosen (its name).
  QString protocolName() const;
  /// Whether a filter is checked, and a parameter's value as shown (NaN when unknown).
  bool filterEnabled(const QString& filter) const;
  double filterParam(const QString& filter, const QString& param) const;

 signals:
  void finished(bool ok);
  /// A file given to addFiles was read and added (ok) or not.
  void fileAdded(const QString& path, bool ok);

 private:
  void buildFilterTree();
  void restoreChoices();
  void refreshInputTable();
  void showResult();
  void showSections(int input);
  core::evaluation::EvaluationOptions currentOptions(QString* error) const;
  void scheduleRerun();

  struct Input {
    std::shared_ptr<const core::Recording> rec;
    QString sensor;
    int repetition = 1;
  };
  std::vector<Input> m_inputs;
  std::vector<core::protocols::Protocol> m_protocols;
  std::optional<core::evaluation::EvaluationResult> m_result;
  core::ResultTable m_shown;  ///< the result's table as shown
  QString m_lastError;
  bool m_running = false;
  std::shared_ptr<std::atomic<bool>> m_cancel;
  RecordingLoaderService* m_loader;

  QComboBox* m_protocol;
  QTableWidget* m_inputTable;
  QTreeWidget* m_filters;
  QComboBox* m_sections;
  QComboBox* m_aggregation;
  QLineEdit* m_calPath;
  QPushButton* m_runButton;
  QPushButton* m_cancelButton;
  QProgressBar* m_progress;
  QLabel* m_status;
  QTableWidget* m_table;
  QLabel* m_tableNote;
  QCustomPlot* m_rollPlot;
  QCustomPlot* m_pitchPlot;
  QComboBox* m_sectionInput;
  widgets::TimeSeriesPlot* m_sectionPlot;
  QTimer* m_rerun;
};

}  // namespace gimballab::ui
