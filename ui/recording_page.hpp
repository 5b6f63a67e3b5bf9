#pragma once
/// \file recording_page.hpp
/// Replay / inspection of one recording: a summary panel (format, firmware, rate, duration,
/// sensors, warnings) and time-linked plots of acc, gyr (and mag when present).
#include <QWidget>
#include <memory>

#include "core/recording.hpp"

class QLabel;
class QListWidget;

namespace gimballab::widgets {
class TimeSeriesPlot;
}

namespace gimballab::ui {

class RecordingPage : public QWidget {
  Q_OBJECT
 public:
  explicit RecordingPage(QWidget* parent = nullptr);
  /// Shows this recording (kept by the page).
  void setRecording(std::shared_ptr<const core::Recording> rec);
  std::shared_ptr<const core::Recording> recording() const { return m_rec; }
  widgets::TimeSeriesPlot* accPlot() const { return m_acc; }
  widgets::TimeSeriesPlot* gyrPlot() const { return m_gyr; }
  /// The summary as shown (plain text), for tests and copying.
  QString summaryText() const;
  /// The units the plots show, e.g. "acc m/s² · gyr °/s · mag µT" (gyr in rad/s is drawn in
  /// °/s; raw units are drawn as they are).
  static QString shownUnits(const core::Recording& r);
  /// The units stored in the file when they differ from shownUnits() (e.g. a NilsPod file's
  /// "raw counts; factory scaling to m/s² and °/s applied", BROAD's "gyr rad/s"); empty when
  /// they are the same or not known.
  static QString fileUnits(const core::Recording& r);

 private:
  void showSummary();
  std::shared_ptr<const core::Recording> m_rec;
  QLabel* m_summary;
  QListWidget* m_warnings;
  widgets::TimeSeriesPlot* m_acc;
  widgets::TimeSeriesPlot* m_gyr;
  widgets::TimeSeriesPlot* m_mag;
  QLabel* m_empty;
};

}  // namespace gimballab::ui
