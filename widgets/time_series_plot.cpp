#include "widgets/time_series_plot.hpp"

#include <QVBoxLayout>
#include <cmath>
#include <qcustomplot.h>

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
  m_plot->setInteractions(QCP::iRangeDrag | QCP::iRangeZoom);
  m_plot->axisRect()->setRangeDrag(Qt::Horizontal);
  m_plot->axisRect()->setRangeZoom(Qt::Horizontal);
  m_plot->xAxis->setLabel(tr("time (s)"));
  m_plot->yAxis->setLabel(value_label);
  m_plot->plotLayout()->insertRow(0);
  auto* titleElement = new QCPTextElement(m_plot, title, QFont(font().family(), 10, QFont::Bold));
  m_plot->plotLayout()->addElement(0, 0, titleElement);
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
  m_plot->legend->setBrush(QColor(255, 255, 255, 200));
  m_plot->axisRect()->insetLayout()->setInsetAlignment(0, Qt::AlignTop | Qt::AlignRight);
  updateLegend();
  m_plot->addLayer(QStringLiteral("cursor"), m_plot->layer(QStringLiteral("main")), QCustomPlot::limAbove);
  m_plot->layer(QStringLiteral("cursor"))->setMode(QCPLayer::lmBuffered);
  m_plot->addLayer(QStringLiteral("bands"), m_plot->layer(QStringLiteral("grid")), QCustomPlot::limAbove);
  connect(m_plot->xAxis, qOverload<const QCPRange&>(&QCPAxis::rangeChanged), this, [this](const QCPRange& r) {
    if (!m_syncing) emit timeRangeChanged(r.lower, r.upper);
  });
  connect(m_plot, &QCustomPlot::mousePress, this, [this](QMouseEvent* e) {
    emit clickedAt(m_plot->xAxis->pixelToCoord(e->position().x()));
  });
  setMinimumHeight(160);
}

void TimeSeriesPlot::setData(const std::vector<double>& t_s, const std::vector<Eigen::Vector3d>& values, double scale,
                             const QStringList& names) {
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
  for (int k = 0; k < 3; ++k) {
    QVector<double> keys(static_cast<int>(n)), v(static_cast<int>(n));
    for (std::size_t i = 0; i < n; ++i) {
      keys[static_cast<int>(i)] = t_s[i];
      v[static_cast<int>(i)] = values[i](k) * scale;
    }
    m_plot->graph(k)->addData(keys, v, true);
    if (window_s > 0) m_plot->graph(k)->data()->removeBefore(t_s.back() - 2.0 * window_s);
  }
  updateLegend();
  const double end = t_s.back();
  m_syncing = true;
  m_plot->xAxis->setRange(window_s > 0 ? end - window_s : m_plot->xAxis->range().lower, end);
  m_syncing = false;
  m_plot->yAxis->rescale(true);
  m_plot->yAxis->scaleRange(1.1, m_plot->yAxis->range().center());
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
  for (int k = 0; k < 3; ++k) m_plot->graph(k)->data()->clear();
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
  m_cursor->setVisible(std::isfinite(t));
  if (std::isfinite(t)) {
    m_cursor->point1->setCoords(t, 0);
    m_cursor->point2->setCoords(t, 1);
  }
  m_plot->layer(QStringLiteral("cursor"))->replot();
}

void TimeSeriesPlot::showAll() {
  m_plot->rescaleAxes(true);
  m_plot->yAxis->scaleRange(1.1, m_plot->yAxis->range().center());
  m_plot->replot();
}

void TimeSeriesPlot::setTimeRange(double t0, double t1) {
  m_syncing = true;
  m_plot->xAxis->setRange(t0, t1);
  m_syncing = false;
  m_plot->replot(QCustomPlot::rpQueuedReplot);
}

void TimeSeriesPlot::linkTimeAxis(TimeSeriesPlot* other) {
  connect(this, &TimeSeriesPlot::timeRangeChanged, other, &TimeSeriesPlot::setTimeRange);
  connect(other, &TimeSeriesPlot::timeRangeChanged, this, &TimeSeriesPlot::setTimeRange);
}

}  // namespace gimballab::widgets
