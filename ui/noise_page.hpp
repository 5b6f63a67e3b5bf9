#pragma once
/// \file noise_page.hpp
/// The Noise page: the overlapping Allan deviation of a static recording (acc and gyr, each
/// channel, log-log) with the fitted -1/2 and +1/2 lines and the bias-instability minimum, and
/// core's figures table (core/evaluation/allan.hpp) with copy and CSV export. The numbers are
/// core's; the page only draws them.
#include <QWidget>
#include <optional>

#include "core/evaluation/allan.hpp"
#include "core/recording.hpp"
#include "core/result_table.hpp"

class QCustomPlot;
class QDoubleSpinBox;
class QLabel;
class QPlainTextEdit;
class QPushButton;
class QTableWidget;

namespace gimballab::ui {

class RecordingLoaderService;

/// The Noise tab of the main window.
class NoisePage : public QWidget {
  Q_OBJECT
 public:
  explicit NoisePage(QWidget* parent = nullptr);

  /// Reads a recording on the loader's worker thread, then analyses it (the whole span).
  void openFile(const QString& path);
  /// Analyses a recording already in memory (the whole span; the span boxes are reset to it).
  void setRecording(core::Recording rec);
  /// Analyses the span in the From / To boxes again; the error text, empty on success.
  QString analyse();
  /// Sets the span boxes (s) and analyses; the error text, empty on success.
  QString setSpan(double from_s, double to_s);

  /// The last analysis, if any.
  const std::optional<core::evaluation::AllanResult>& result() const { return m_result; }
  /// The figures table as shown (core::evaluation::allanTable).
  const core::ResultTable& shownTable() const { return m_shown; }
  QTableWidget* table() const { return m_table; }
  QCustomPlot* accPlot() const { return m_accPlot; }
  QCustomPlot* gyrPlot() const { return m_gyrPlot; }
  RecordingLoaderService* loader() const { return m_loader; }
  /// The table as tab-separated text (what Copy puts on the clipboard).
  QString tableText() const;
  /// Writes the table as CSV to `path`; the error text, empty on success.
  QString exportCsv(const QString& path) const;
  /// The last error or warning line shown.
  QString statusText() const;

 signals:
  /// An analysis finished (successfully or not).
  void analysed(bool ok);

 private:
  void showAnalysis(const core::evaluation::AllanResult& r);
  void clearResult(const QString& message);

  RecordingLoaderService* m_loader;
  std::optional<core::Recording> m_recording;
  std::optional<core::evaluation::AllanResult> m_result;
  core::ResultTable m_shown;
  QLabel* m_file;
  QDoubleSpinBox* m_from;
  QDoubleSpinBox* m_to;
  QPushButton* m_analyse;
  QLabel* m_status;
  QCustomPlot* m_accPlot;
  QCustomPlot* m_gyrPlot;
  QTableWidget* m_table;
  QPlainTextEdit* m_notes;
};

}  // namespace gimballab::ui
