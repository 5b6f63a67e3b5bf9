#pragma once
/// \file time_series_plot.hpp
/// A QCustomPlot of one three-axis signal over time (x, y, z in red, green, blue) with a unit
/// on the value axis, zoom and pan on the time axis, a legend, labelled bands (sections, static
/// periods) and a time cursor. Several plots keep their time axes in step via linkTimeAxis().
#include <QColor>
#include <QWidget>
#include <QString>
#include <QStringList>
#include <vector>

#include <Eigen/Core>

class QCustomPlot;
class QCPItemRect;
class QCPItemText;
class QCPItemStraightLine;
class QCPRange;

namespace gimballab::widgets {

class TimeSeriesPlot : public QWidget {
  Q_OBJECT
 public:
  explicit TimeSeriesPlot(const QString& title, const QString& value_label, QWidget* parent = nullptr);

  /// Replaces the data: times in s and three channels, scaled by `scale` for display
  /// (e.g. rad/s -> deg/s). Names label the legend entries (an empty name: no entry).
  void setData(const std::vector<double>& t_s, const std::vector<Eigen::Vector3d>& values, double scale = 1.0,
               const QStringList& names = {QStringLiteral("x"), QStringLiteral("y"), QStringLiteral("z")});
  /// Adds samples at the end (live data) and keeps only the last `window_s` seconds in view
  /// (0: keep everything and follow the end).
  void appendData(const std::vector<double>& t_s, const std::vector<Eigen::Vector3d>& values, double scale = 1.0,
                  double window_s = 20.0);
  void clear();
  /// Label of the value axis, with its unit, e.g. "gyr (°/s)".
  void setValueLabel(const QString& label);

  /// A shaded band from t0 to t1 with a label (drawn below the curves).
  int addBand(double t0_s, double t1_s, const QString& label, const QColor& color);
  /// Moves a band's edges.
  void setBand(int index, double t0_s, double t1_s);
  void clearBands();
  int bandCount() const { return static_cast<int>(m_bands.size()); }

  /// Vertical line at t (NaN hides it). Redraws only its own layer.
  void setCursor(double t_s);
  /// Shows the whole time range.
  void showAll();
  /// Keeps this plot's time axis in step with `other`'s (both ways).
  void linkTimeAxis(TimeSeriesPlot* other);
  void setTimeRange(double t0_s, double t1_s);
  QCustomPlot* plot() const { return m_plot; }
  /// Names shown in the legend, in order: only channels that have a name and data (an empty
  /// plot has none and hides its legend).
  QStringList legendEntries() const;

 signals:
  void timeRangeChanged(double t0_s, double t1_s);
  /// The user clicked at time t (for cursors and selecting a section).
  void clickedAt(double t_s);

 private:
  void updateLegend();
  struct Band {
    QCPItemRect* rect;
    QCPItemText* text;
  };
  QCustomPlot* m_plot;
  std::vector<Band> m_bands;
  QCPItemStraightLine* m_cursor = nullptr;
  bool m_syncing = false;
};

}  // namespace gimballab::widgets
