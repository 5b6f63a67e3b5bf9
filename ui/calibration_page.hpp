#pragma once
/// \file calibration_page.hpp
/// The calibration workspace: a Ferraris session (ALGORITHMS.md) on time-linked acc / gyr plots
/// with its nine sections as coloured, named bands whose edges can be dragged; the section list
/// with status and quality (CalibrationSectionTable); keyboard review (N / P or Page Down / Up:
/// next / previous section, Enter: accept it and go on); automatic sectioning; undo / redo of
/// every section edit; compute; the results panel (CalibrationResultsView: matrices, biases,
/// quality figures graded pass / warn / fail); saving into the sensor's calibration store;
/// applying the result to view calibrated data; and the sensor's stored calibrations compared
/// over time (CalibrationHistoryTable). Files open through RecordingLoaderService; with no
/// session open, the page offers the Recording tab's recording.
#include <QDateTime>
#include <QWidget>
#include <array>
#include <functional>
#include <memory>
#include <optional>
#include <vector>

#include "core/calibration/calibration_report.hpp"
#include "core/calibration/ferraris_calibration.hpp"
#include "core/io/recording_loader.hpp"
#include "core/recording.hpp"
#include "ui/calibration_history_table.hpp"
#include "ui/calibration_results_view.hpp"
#include "ui/calibration_section_table.hpp"

class QAction;
class QKeyEvent;
class QComboBox;
class QDateTimeEdit;
class QDoubleSpinBox;
class QLabel;
class QLineEdit;
class QPushButton;
class QTableWidget;
class QUndoStack;
class QCheckBox;
class QTabWidget;

namespace gimballab::widgets {
class SectionBandEditor;
class TimeSeriesPlot;
}  // namespace gimballab::widgets

namespace gimballab::ui {

class RecordingLoaderService;

class CalibrationPage : public QWidget {
  Q_OBJECT
 public:
  /// Asks for load options when a file needs them (default: CalibrationUnitsDialog). Receives
  /// the file and the loader's message; nullopt = the user cancelled.
  using LoadOptionsProvider = std::function<std::optional<core::io::LoadOptions>(const QString& path, const QString& why)>;

  explicit CalibrationPage(QWidget* parent = nullptr);
  ~CalibrationPage() override;

  /// Calibrates this recording: shows it, takes its sections through core::calibration's
  /// chooseSections (sections annotated in the file, e.g. imucal's annotated CSV, else a
  /// section list next to it, `<file>.sections.json` or `<stem>_sections.json`; automatic
  /// detection only by the Auto-detect button), clears the undo history and the result.
  void setRecording(std::shared_ptr<const core::Recording> rec);
  std::shared_ptr<const core::Recording> recording() const { return m_rec; }
  /// Opens a recording through the page's RecordingLoaderService (worker thread, progress
  /// dialog with Cancel after a second; when the file needs units or a rate the
  /// LoadOptionsProvider is asked and the file read again). Returns at once; openFinished
  /// tells the outcome (message in lastMessage()). A failed or cancelled open keeps the
  /// recording the page has.
  void openFile(const QString& path);
  /// Opens with the given options (asks only if they are not enough).
  void loadFile(const QString& path, const core::io::LoadOptions& options);
  void setLoadOptionsProvider(LoadOptionsProvider provider);
  /// The service the page loads with.
  RecordingLoaderService* loader() const { return m_loader; }

  /// Offers a recording that is open elsewhere (the Recording tab): while the page has no
  /// recording it shows a button "Calibrate <file name>" that calibrates it (no second read).
  /// Null withdraws the offer.
  void offerRecording(std::shared_ptr<const core::Recording> rec);
  std::shared_ptr<const core::Recording> offeredRecording() const { return m_offered; }
  /// The offer's button (visible only while it applies), for tests.
  QPushButton* offerButton() const { return m_offerButton; }

  /// Replaces all sections from a section-list JSON file (one undo step).
  bool loadSectionsFile(const QString& path);
  /// Writes the sections as a section-list JSON file.
  bool saveSectionsFile(const QString& path);
  /// The sections as edited.
  const core::calibration::FerrarisSections& sections() const { return m_sections; }
  /// Sets one section (index in kFerrarisLabels order) as one undo step named `what`.
  void setSection(int index, core::calibration::SampleRange range, const QString& what = {});
  /// Replaces all sections as one undo step named `what`.
  void setSections(const core::calibration::FerrarisSections& s, const QString& what);
  /// Runs the automatic sectioning on the recording (one undo step). False with the missing
  /// sections in lastMessage() when it cannot find all nine.
  bool autoDetect();

  /// Selects a section (the list follows; with `zoom` the plots show it with its
  /// surroundings); -1 for none.
  void selectSection(int index, bool zoom = true);
  int selectedSection() const { return m_selected; }
  /// Marks the selected section as reviewed and selects the next one.
  void acceptSelected();
  /// Whether a section has been reviewed (reset when it is edited).
  bool isAccepted(int index) const { return m_accepted[static_cast<std::size_t>(index)]; }

  /// Settings used by compute(). Defaults: Ferraris, the expected angle of the recording's
  /// protocol if it names one (else imucal's -360 deg), 9.81 m/s^2, the recording's rate.
  core::calibration::FerrarisParams params() const;
  void setExpectedAngleDeg(double deg);
  /// Computes the calibration from the current sections and shows the results.
  bool compute();
  /// The last computed result (nullopt before compute or after a section edit), computed by
  /// core::calibration::calibrateRecording as every front end computes it.
  const std::optional<core::calibration::FerrarisResult>& result() const { return m_result; }
  /// The grades of result() (meaningless without one).
  const core::calibration::CalibrationGrades& grades() const { return m_grades; }

  /// Root folder of the calibration store. Default: the setting "calibration/storeRoot", else
  /// ~/GimbalLab/calibrations.
  void setStoreRoot(const QString& root);
  QString storeRoot() const;
  /// Sensor id the calibration is stored under (default: the recording's sensor id).
  void setSensorId(const QString& id);
  QString sensorId() const;
  /// Calibration time (UTC) written into the file name (default: the recording's start time,
  /// else the file's modification time, else now).
  void setCalibrationTime(const QDateTime& utc);
  /// Saves the result into the store; the path in lastSavedPath(). Refreshes the history.
  bool saveToStore();
  QString lastSavedPath() const { return m_lastSaved; }
  /// Reloads the sensor history table from the store.
  void refreshHistory();

  /// Applies the result to the recording and shows the calibrated data (m/s², °/s) on the
  /// plots (true), or the raw data again (false).
  bool showCalibrated(bool on);
  /// The calibrated recording (after showCalibrated(true)).
  std::shared_ptr<const core::Recording> calibratedRecording() const { return m_calibrated; }

  /// Last message shown in the status line (errors and outcomes), plain text.
  QString lastMessage() const { return m_message; }

  widgets::TimeSeriesPlot* accPlot() const { return m_acc; }
  widgets::TimeSeriesPlot* gyrPlot() const { return m_gyr; }
  widgets::SectionBandEditor* accBands() const { return m_accBands; }
  widgets::SectionBandEditor* gyrBands() const { return m_gyrBands; }
  QTableWidget* sectionTable() const { return m_table; }
  QTextBrowser* resultsView() const { return m_results; }
  QTableWidget* historyTable() const { return m_history; }
  QTabWidget* sideTabs() const { return m_sideTabs; }
  QUndoStack* undoStack() const { return m_undo; }
  /// Start / end times of a section's band (s), for tests and tool tips.
  std::pair<double, double> sectionTimes(int index) const;
  /// Sample range for a band dragged to [t0, t1] s (edges snapped to samples).
  core::calibration::SampleRange rangeForTimes(double t0_s, double t1_s) const;

 signals:
  /// The calibrated recording is ready (after showCalibrated(true)).
  void calibratedRecordingReady(std::shared_ptr<const core::Recording> rec);
  /// A calibration file was written.
  void calibrationSaved(const QString& path);
  /// openFile / loadFile of `path` ended: ok = the page shows it now.
  void openFinished(const QString& path, bool ok);

 private:
  friend class SectionsCommand;
  void applySections(const core::calibration::FerrarisSections& s, const std::array<bool, 9>& accepted);
  bool eventFilter(QObject* watched, QEvent* event) override;
  void keyPressEvent(QKeyEvent* e) override;
  bool handleKey(QKeyEvent* e);
  void buildUi();
  void showMessage(const QString& text, bool error = false);
  void loadThroughService(const QString& path, const core::io::LoadOptions& options);
  void refreshOffer();
  void rebuildBands();
  void refreshTable();
  void refreshActions();
  void showResult();
  void plotRecording(const core::Recording& r, bool calibrated);
  void onEdgeMoving(int index, double t0, double t1);
  void onEdgeMoved(int index, double old_t0, double old_t1, double t0, double t1);
  void onTimeTyped(int index, bool start, double t_s);
  void invalidateResult();
  double timeOfSample(std::size_t i) const;
  std::size_t sampleAtTime(double t) const;

  std::shared_ptr<const core::Recording> m_rec;
  std::shared_ptr<const core::Recording> m_calibrated;
  core::calibration::FerrarisSections m_sections;
  std::array<bool, 9> m_accepted{};
  std::array<int, 9> m_bandOf{};   // band index of each label (-1: missing)
  std::vector<int> m_labelOf;      // label index of each band
  std::optional<core::calibration::FerrarisResult> m_result;
  core::calibration::CalibrationGrades m_grades;  // of m_result, when there is one
  int m_selected = -1;
  QString m_message;
  QString m_lastSaved;
  std::shared_ptr<const core::Recording> m_offered;
  RecordingLoaderService* m_loader;
  QPushButton* m_offerButton;

  QUndoStack* m_undo;
  widgets::TimeSeriesPlot* m_acc;
  widgets::TimeSeriesPlot* m_gyr;
  widgets::SectionBandEditor* m_accBands;
  widgets::SectionBandEditor* m_gyrBands;
  CalibrationSectionTable* m_table;
  CalibrationResultsView* m_results;
  CalibrationHistoryTable* m_history;
  QTabWidget* m_sideTabs;
  QLabel* m_title;
  QLabel* m_status;
  QLabel* m_verdict;
  QComboBox* m_calType;
  QDoubleSpinBox* m_expected;
  QDoubleSpinBox* m_gravity;
  QLineEdit* m_sensor;
  QDateTimeEdit* m_calTime;
  QLineEdit* m_store;
  QCheckBox* m_showCal;
  QAction* m_actAuto;
  QAction* m_actCompute;
  QAction* m_actSave;
  QAction* m_actUndo;
  QAction* m_actRedo;
};

}  // namespace gimballab::ui
