#include "widgets/time_series_plot.hpp"

#include <QVBoxLayout>
#include <algorithm>
#include <cmath>
#include <qcustomplot.h>

#include "core/evaluation/replay_model.hpp"

namespace gimballab::widgets {

namespace {
const QColor kAxisColours[3] = {QColor(200, 40, 40), QColor(40, 150, 60), QColor(40, 80, 200)};
}

TimeSeriesPlot::TimeSeriesPlot(const QString& title, const QString& value_label, QWidget* parent) : QWidget(parent) {
  m_plot = new QCustomPlot(this);
  auto* layout = new QVBoxLayout(this);
  layout->setContentsMargins(0, 0, 0, 0);
  layout->addWidget(m_plot);
  m_plot->setBufferDevicePixelRatio(devicePixelRatioF());
  m_plot->setNotAntialiasedElements(QCP::aeAll);
  m_plot->setPlottingHint(QCP::phFastPolylines, true);
  m_plot->setInteractions(QCP::iRangeDrag | QCP::iRangeZoom);
  m_plot->axisRect()->setRangeDrag(Qt::Horizontal);
  m_plot->axisRect()->setRangeZoom(Qt::Horizontal);
  m_plot->xAxis->setLabel(tr("time (s)"));
  m_plot->yAxis->setLabel(value_label);
  // Above the axes: the title, and the legend at its right, where it hides no data.
  m_plot->plotLayout()->insertRow(0);
  m_top = new QCPLayoutGrid;
  m_plot->plotLayout()->addElement(0, 0, m_top);
  m_title = new QCPTextElement(m_plot, title, QFont(font().family(), 10, QFont::Bold));
  m_top->addElement(0, 0, m_title);
  for (int k = 0; k < 3; ++k) {
    QCPGraph* g = m_plot->addGraph();
    QPen pen(kAxisColours[k]);
    pen.setWidthF(1.0);
    g->setPen(pen);
    g->setAdaptiveSampling(true);
    // QCustomPlot names a new graph "Graph N"; the legend shows only named graphs with data.
    g->setName(QStringList{QStringLiteral("x"), QStringLiteral("y"), QStringLiteral("z")}[k]);
  }
  m_plot->legend->setVisible(true);
  m_plot->legend->setFont(QFont(font().family(), 8));
  // No box: above the axes it covers nothing, and on a row of its own it spans the plot.
  m_plot->legend->setBrush(Qt::NoBrush);
  m_plot->legend->setBorderPen(Qt::NoPen);
  // One row: a column of entries would hide the right end of a short plot.
  m_plot->legend->setFillOrder(QCPLayoutGrid::foColumnsFirst);
  m_plot->legend->setWrap(8);
  m_plot->legend->setRowSpacing(0);
  m_plot->legend->setColumnSpacing(6);
  if (m_plot->axisRect()->insetLayout()->take(m_plot->legend)) m_plot->axisRect()->insetLayout()->simplify();
  m_top->addElement(0, 1, m_plot->legend);
  m_top->setColumnSpacing(8);
  m_plot->legend->setMargins(QMargins(4, 1, 4, 1));
  m_plot->plotLayout()->setRowStretchFactor(0, 0.001);
  updateLegend();
  m_plot->addLayer(QStringLiteral("cursor"), m_plot->layer(QStringLiteral("main")), QCustomPlot::limAbove);
  m_plot->layer(QStringLiteral("cursor"))->setMode(QCPLayer::lmBuffered);
  m_plot->addLayer(QStringLiteral("bands"), m_plot->layer(QStringLiteral("grid")), QCustomPlot::limAbove);
  connect(m_plot->xAxis, qOverload<const QCPRange&>(&QCPAxis::rangeChanged), this, [this](const QCPRange& r) {
    refreshLod(false);
    if (!m_syncing) emit timeRangeChanged(r.lower, r.upper);
  });
  connect(m_plot, &QCustomPlot::beforeReplot, this, [this] { updateBandLabels(); });
  connect(m_plot, &QCustomPlot::mousePress, this, [this](QMouseEvent* e) {
    emit clickedAt(m_plot->xAxis->pixelToCoord(e->position().x()));
  });
  setMinimumHeight(160);
}

void TimeSeriesPlot::setData(const std::vector<double>& t_s, const std::vector<Eigen::Vector3d>& values, double scale,
                             const QStringList& names) {
  if (!m_series.empty() || m_plot->graphCount() != 3) {
    m_series.clear();
    m_lodValid = false;
    m_plot->clearGraphs();
    for (int k = 0; k < 3; ++k) {
      QCPGraph* g = m_plot->addGraph();
      g->setPen(QPen(kAxisColours[k], 1.0));
      g->setAdaptiveSampling(true);
    }
  }
  const int n = static_cast<int>(std::min(t_s.size(), values.size()));
  QVector<double> keys(n);
  for (int i = 0; i < n; ++i) keys[i] = t_s[static_cast<std::size_t>(i)];
  for (int k = 0; k < 3; ++k) {
    QVector<double> v(n);
    for (int i = 0; i < n; ++i) v[i] = values[static_cast<std::size_t>(i)](k) * scale;
    m_plot->graph(k)->setData(keys, v, true);
    m_plot->graph(k)->setName(k < names.size() ? names[k] : QString());
  }
  updateLegend();
  showAll();
}

void TimeSeriesPlot::appendData(const std::vector<double>& t_s, const std::vector<Eigen::Vector3d>& values,
                                double scale, double window_s) {
  const std::size_t n = std::min(t_s.size(), values.size());
  if (n == 0) return;
  // The legend lists the named graphs that have data: it changes only when an empty one gets
  // its first points (rebuilding it deletes and makes its items and lays the plot out again).
  bool legendChanges = false;
  for (int k = 0; k < 3; ++k) {
    QVector<double> keys(static_cast<int>(n)), v(static_cast<int>(n));
    if (m_plot->graph(k)->data()->isEmpty()) legendChanges = true;
    for (std::size_t i = 0; i < n; ++i) {
      keys[static_cast<int>(i)] = t_s[i];
      v[static_cast<int>(i)] = values[i](k) * scale;
    }
    m_plot->graph(k)->addData(keys, v, true);
    if (window_s > 0) m_plot->graph(k)->data()->removeBefore(t_s.back() - 2.0 * window_s);
  }
  if (legendChanges) updateLegend();
  const double end = t_s.back();
  m_syncing = true;
  m_plot->xAxis->setRange(window_s > 0 ? end - window_s : m_plot->xAxis->range().lower, end);
  m_syncing = false;
  m_plot->yAxis->rescale(true);
  m_plot->yAxis->scaleRange(1.1, m_plot->yAxis->range().center());
  m_plot->replot(QCustomPlot::rpQueuedReplot);
}

void TimeSeriesPlot::resizeEvent(QResizeEvent* e) {
  QWidget::resizeEvent(e);
  placeLegend();
}

void TimeSeriesPlot::placeLegend() {
  if (!m_top || !m_title) return;
  const QFontMetrics fm(m_title->font());
  const int title_w = m_title->text().isEmpty() ? 0 : fm.horizontalAdvance(m_title->text()) + 16;
  const int legend_w = m_plot->legend->minimumOuterSizeHint().width();
  const bool beside = title_w + legend_w + 8 <= width();
  const bool isBeside = m_top->columnCount() > 1 && m_top->element(0, 1) == m_plot->legend;
  if (beside != isBeside) {
    m_top->take(m_plot->legend);
    m_top->simplify();
    if (beside) m_top->addElement(0, 1, m_plot->legend);
    else m_top->addElement(1, 0, m_plot->legend);
  }
  if (beside) {
    m_top->setColumnStretchFactor(0, 1.0);
    m_top->setColumnStretchFactor(1, 0.01);
  }
  m_plot->replot(QCustomPlot::rpQueuedReplot);
}

void TimeSeriesPlot::updateLegend() {
  // Rebuilt in graph order so that x, y, z keep their places whatever came and went.
  for (int k = 0; k < m_plot->graphCount(); ++k) m_plot->graph(k)->removeFromLegend();
  for (int k = 0; k < m_plot->graphCount(); ++k) {
    QCPGraph* g = m_plot->graph(k);
    if (!g->name().isEmpty() && !g->data()->isEmpty()) g->addToLegend();
  }
  m_plot->legend->setVisible(m_plot->legend->itemCount() > 0);
  placeLegend();
}

QStringList TimeSeriesPlot::legendEntries() const {
  QStringList out;
  if (!m_plot->legend->visible()) return out;
  for (int i = 0; i < m_plot->legend->itemCount(); ++i)
    if (auto* item = qobject_cast<QCPPlottableLegendItem*>(m_plot->legend->item(i)))
      out << item->plottable()->name();
  return out;
}

void TimeSeriesPlot::setValueLabel(const QString& label) {
  m_plot->yAxis->setLabel(label);
  m_plot->replot(QCustomPlot::rpQueuedReplot);
}

void TimeSeriesPlot::clear() {
  for (int k = 0; k < m_plot->graphCount(); ++k) m_plot->graph(k)->data()->clear();
  m_series.clear();
  m_lodValid = false;
  updateLegend();
  clearBands();
  m_plot->replot();
}

int TimeSeriesPlot::addBand(double t0, double t1, const QString& label, const QColor& color) {
  auto* rect = new QCPItemRect(m_plot);
  rect->setLayer(QStringLiteral("bands"));
  rect->topLeft->setTypeX(QCPItemPosition::ptPlotCoords);
  rect->topLeft->setTypeY(QCPItemPosition::ptAxisRectRatio);
  rect->bottomRight->setTypeX(QCPItemPosition::ptPlotCoords);
  rect->bottomRight->setTypeY(QCPItemPosition::ptAxisRectRatio);
  rect->topLeft->setCoords(t0, 0.0);
  rect->bottomRight->setCoords(t1, 1.0);
  QColor fill = color;
  fill.setAlpha(50);
  rect->setBrush(fill);
  QColor edge = color;
  edge.setAlpha(160);
  rect->setPen(QPen(edge));
  auto* text = new QCPItemText(m_plot);
  text->setLayer(QStringLiteral("bands"));
  text->position->setTypeX(QCPItemPosition::ptPlotCoords);
  text->position->setTypeY(QCPItemPosition::ptAxisRectRatio);
  text->position->setCoords(0.5 * (t0 + t1), 0.02);
  text->setPositionAlignment(Qt::AlignTop | Qt::AlignHCenter);
  text->setText(label);
  text->setColor(color.darker(150));
  text->setFont(QFont(font().family(), 8, QFont::Bold));
  m_bands.push_back({rect, text});
  m_plot->replot(QCustomPlot::rpQueuedReplot);
  return static_cast<int>(m_bands.size()) - 1;
}

void TimeSeriesPlot::setBand(int index, double t0, double t1) {
  if (index < 0 || index >= bandCount()) return;
  auto& b = m_bands[static_cast<std::size_t>(index)];
  b.rect->topLeft->setCoords(t0, 0.0);
  b.rect->bottomRight->setCoords(t1, 1.0);
  b.text->position->setCoords(0.5 * (t0 + t1), 0.02);
  m_plot->replot(QCustomPlot::rpQueuedReplot);
}

void TimeSeriesPlot::clearBands() {
  for (auto& b : m_bands) {
    m_plot->removeItem(b.rect);
    m_plot->removeItem(b.text);
  }
  m_bands.clear();
  m_plot->replot(QCustomPlot::rpQueuedReplot);
}

void TimeSeriesPlot::setCursor(double t) {
  if (!m_cursor) {
    m_cursor = new QCPItemStraightLine(m_plot);
    m_cursor->setLayer(QStringLiteral("cursor"));
    m_cursor->setPen(QPen(QColor(30, 30, 30), 1, Qt::DashLine));
  }
  m_cursorT = t;
  m_cursor->setVisible(std::isfinite(t));
  if (std::isfinite(t)) {
    m_cursor->point1->setCoords(t, 0);
    m_cursor->point2->setCoords(t, 1);
  }
  m_plot->layer(QStringLiteral("cursor"))->replot();
}

void TimeSeriesPlot::showAll() {
  if (!m_series.empty()) {
    const auto t = m_series.front().envelope->times();
    if (!t.empty()) {
      const double pad = t.size() > 1 ? 0.0 : 0.5;
      m_plot->xAxis->setRange(t.front() - pad, t.back() + pad);
    }
    refreshLod(true);
    fitValueAxis();
    return;
  }
  m_plot->rescaleAxes(true);
  m_plot->yAxis->scaleRange(1.1, m_plot->yAxis->range().center());
  m_plot->replot();
}

void TimeSeriesPlot::fitValueAxis() {
  bool found = false;
  QCPRange r;
  for (int k = 0; k < m_plot->graphCount(); ++k) {
    bool ok = false;
    const QCPRange g = m_plot->graph(k)->getValueRange(ok, QCP::sdBoth, m_plot->xAxis->range());
    if (!ok) continue;
    r = found ? QCPRange(std::min(r.lower, g.lower), std::max(r.upper, g.upper)) : g;
    found = true;
  }
  if (found) {
    if (!(r.size() > 0)) r = QCPRange(r.lower - 1.0, r.upper + 1.0);
    m_plot->yAxis->setRange(r);
    m_plot->yAxis->scaleRange(1.1, r.center());
  }
  m_plot->replot(QCustomPlot::rpQueuedReplot);
}

double TimeSeriesPlot::timeRangeLower() const { return m_plot->xAxis->range().lower; }
double TimeSeriesPlot::timeRangeUpper() const { return m_plot->xAxis->range().upper; }

void TimeSeriesPlot::setTimeRange(double t0, double t1) {
  const QCPRange now = m_plot->xAxis->range();
  if (now.lower == t0 && now.upper == t1) return;  // ends the round trip of linked plots
  m_plot->xAxis->setRange(t0, t1);  // emits timeRangeChanged: the plots linked to this follow
  m_plot->replot(QCustomPlot::rpQueuedReplot);
}

void TimeSeriesPlot::setTitle(const QString& title, const QColor& colour) {
  m_title->setText(title);
  m_title->setTextColor(colour.isValid() ? colour : QColor(Qt::black));
  m_plot->replot(QCustomPlot::rpQueuedReplot);
}

void TimeSeriesPlot::setSelection(double t0, double t1) {
  if (!m_selection) {
    m_selection = new QCPItemRect(m_plot);
    m_selection->setLayer(QStringLiteral("bands"));
    for (auto* pos : {m_selection->topLeft, m_selection->bottomRight}) {
      pos->setTypeX(QCPItemPosition::ptPlotCoords);
      pos->setTypeY(QCPItemPosition::ptAxisRectRatio);
    }
    m_selection->setBrush(QColor(255, 190, 0, 60));
    m_selection->setPen(QPen(QColor(220, 150, 0), 1.5));
  }
  const bool on = std::isfinite(t0) && std::isfinite(t1);
  m_selection->setVisible(on);
  if (on) {
    m_selection->topLeft->setCoords(std::min(t0, t1), 0.0);
    m_selection->bottomRight->setCoords(std::max(t0, t1), 1.0);
  }
  m_plot->replot(QCustomPlot::rpQueuedReplot);
}

void TimeSeriesPlot::setSeries(const std::vector<Series>& series, bool keep_range) {
  m_plot->clearGraphs();
  m_series.clear();
  for (const Series& s : series) {
    if (!s.envelope) continue;
    m_series.push_back(s);
    QCPGraph* g = m_plot->addGraph();
    QPen pen(s.colour, 1.0, s.style);
    g->setPen(pen);
    // The envelope already reduced the points to about two per pixel; QCustomPlot's own
    // adaptive sampling thins them further while the range is wide.
    g->setAdaptiveSampling(true);
    g->setName(s.name);
  }
  m_lodValid = false;
  if (keep_range && !m_series.empty()) {
    refreshLod(true);
    updateLegend();
    m_plot->replot(QCustomPlot::rpQueuedReplot);
    return;
  }
  if (m_series.empty()) {
    updateLegend();
    m_plot->replot(QCustomPlot::rpQueuedReplot);
    return;
  }
  refreshLod(true);  // data first: the legend lists only graphs with data
  updateLegend();
  showAll();
}

std::size_t TimeSeriesPlot::pointsLoaded() const {
  std::size_t n = 0;
  for (int k = 0; k < m_plot->graphCount(); ++k) n += static_cast<std::size_t>(m_plot->graph(k)->data()->size());
  return n;
}

void TimeSeriesPlot::refreshLod(bool force) {
  if (m_series.empty()) return;
  const auto t = m_series.front().envelope->times();
  if (t.empty()) return;
  const QCPRange r = m_plot->xAxis->range();
  const auto i0 = static_cast<std::size_t>(std::lower_bound(t.begin(), t.end(), r.lower) - t.begin());
  const auto i1 = static_cast<std::size_t>(std::upper_bound(t.begin(), t.end(), r.upper) - t.begin());
  const std::size_t visible = std::max<std::size_t>(1, i1 > i0 ? i1 - i0 : 1);
  // About one min / max pair per two pixels of the plot's width: still every extreme, and
  // QCustomPlot's adaptive sampling has little left to thin.
  const auto px = static_cast<std::size_t>(std::max(400, m_plot->axisRect()->width()));
  const std::size_t bucket = core::replay::envelopeBucket(visible, px);
  if (!force && m_lodValid && bucket == m_lodBucket && i0 >= m_lodFirst && std::min(i1, t.size()) <= m_lodLast) return;
  // One view's width of data either side, so that panning does not reload at every step.
  const std::size_t first = i0 > visible ? i0 - visible : 0;
  const std::size_t last = std::min(t.size(), i1 + visible + 1);
  std::vector<double> keys, values;
  QVector<QCPGraphData> pts;
  for (std::size_t k = 0; k < m_series.size(); ++k) {
    keys.clear();
    values.clear();
    m_series[k].envelope->points(first, last, bucket, keys, values);
    pts.resize(static_cast<int>(keys.size()));
    for (std::size_t i = 0; i < keys.size(); ++i) pts[static_cast<int>(i)] = QCPGraphData(keys[i], values[i]);
    m_plot->graph(static_cast<int>(k))->data()->set(pts, true);
  }
  m_lodFirst = first;
  m_lodLast = last;
  m_lodBucket = bucket;
  m_lodValid = true;
}

void TimeSeriesPlot::updateBandLabels() {
  // A label wider than its band would run into its neighbours: shown only where it fits.
  const QFontMetrics fm(QFont(font().family(), 8, QFont::Bold));
  for (const Band& b : m_bands) {
    const double x0 = m_plot->xAxis->coordToPixel(b.rect->topLeft->coords().x());
    const double x1 = m_plot->xAxis->coordToPixel(b.rect->bottomRight->coords().x());
    b.text->setVisible(std::abs(x1 - x0) > fm.horizontalAdvance(b.text->text()) + 4);
  }
}

void TimeSeriesPlot::linkTimeAxis(TimeSeriesPlot* other) {
  connect(this, &TimeSeriesPlot::timeRangeChanged, other, &TimeSeriesPlot::setTimeRange);
  connect(other, &TimeSeriesPlot::timeRangeChanged, this, &TimeSeriesPlot::setTimeRange);
}

}  // namespace gimballab::widgets
