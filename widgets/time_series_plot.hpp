#pragma once
/// \file time_series_plot.hpp
/// A QCustomPlot of one three-axis signal over time (x, y, z in red, green, blue) with a unit
/// on the value axis, zoom and pan on the time axis, a legend, labelled bands (sections, static
/// periods) and a time cursor. Several plots keep their time axes in step via linkTimeAxis().
///
/// Long recordings: setSeries() draws any number of channels from core's drawing envelopes
/// (core/evaluation/replay_model.hpp): only the samples in view (and one view's width either
/// side) are handed to QCustomPlot, as min / max pairs when there are more of them than the
/// plot has pixels, so that pan and zoom replot in milliseconds whatever the length.
#include <QColor>
#include <QWidget>
#include <QString>
#include <QStringList>
#include <limits>
#include <memory>
#include <vector>

#include <Eigen/Core>

namespace gimballab::core::replay {
class Envelope;
}

class QCustomPlot;
class QCPItemRect;
class QCPItemText;
class QCPItemStraightLine;
class QCPRange;
class QCPTextElement;
class QCPLayoutGrid;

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

  /// One channel of setSeries().
  struct Series {
    QString name;    ///< legend entry (empty: none)
    QColor colour;
    std::shared_ptr<const core::replay::Envelope> envelope;  ///< the samples (times included)
    Qt::PenStyle style = Qt::SolidLine;
  };
  /// Replaces every channel by these (drawn through their envelopes; see the file comment).
  /// The time axis keeps its range when `keep_range`, else shows everything.
  void setSeries(const std::vector<Series>& series, bool keep_range = false);
  /// Points QCustomPlot holds now, over all channels (for tests and the benchmarks).
  std::size_t pointsLoaded() const;
  /// Samples per point of the data loaded now (1: the samples themselves).
  std::size_t bucketLoaded() const { return m_lodBucket; }
  /// Fits the value axis to the data in view.
  void fitValueAxis();
  /// The title shown above the plot.
  void setTitle(const QString& title, const QColor& colour = QColor());
  /// A shaded range (the selection; NaN hides it), drawn above the bands.
  void setSelection(double t0_s, double t1_s);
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
  double cursor() const { return m_cursorT; }
  /// Shows the whole time range.
  void showAll();
  /// Keeps this plot's time axis in step with `other`'s (both ways). Links chain: a plot
  /// linked to one that is linked to a third follows the third as well.
  void linkTimeAxis(TimeSeriesPlot* other);
  /// Shows [t0, t1] (nothing happens when it is shown already; otherwise timeRangeChanged is
  /// emitted, which moves the linked plots).
  void setTimeRange(double t0_s, double t1_s);
  double timeRangeLower() const;
  double timeRangeUpper() const;
  QCustomPlot* plot() const { return m_plot; }
  /// Names shown in the legend, in order: only channels that have a name and data (an empty
  /// plot has none and hides its legend).
  QStringList legendEntries() const;

 signals:
  void timeRangeChanged(double t0_s, double t1_s);
  /// The user clicked at time t (for cursors and selecting a section).
  void clickedAt(double t_s);

 protected:
  void resizeEvent(QResizeEvent* e) override;

 private:
  void updateLegend();
  /// The legend beside the title when both fit the plot's width, else on its own row below
  /// the title: above the axes either way.
  void placeLegend();
  void refreshLod(bool force);
  void updateBandLabels();
  struct Band {
    QCPItemRect* rect;
    QCPItemText* text;
  };
  QCustomPlot* m_plot;
  std::vector<Band> m_bands;
  QCPItemStraightLine* m_cursor = nullptr;
  QCPItemRect* m_selection = nullptr;
  QCPTextElement* m_title = nullptr;
  QCPLayoutGrid* m_top = nullptr;  // title and legend
  double m_cursorT = std::numeric_limits<double>::quiet_NaN();
  bool m_syncing = false;
  std::vector<Series> m_series;
  std::size_t m_lodFirst = 0, m_lodLast = 0, m_lodBucket = 0;
  bool m_lodValid = false;
};

}  // namespace gimballab::widgets
