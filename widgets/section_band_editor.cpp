#include "widgets/section_band_editor.hpp"

#include <QMouseEvent>
#include <cmath>
#include <qcustomplot.h>

#include "widgets/time_series_plot.hpp"

namespace gimballab::widgets {

SectionBandEditor::SectionBandEditor(TimeSeriesPlot* plot, QObject* parent) : QObject(parent), m_plot(plot) {
  QCustomPlot* cp = plot->plot();
  cp->setMouseTracking(true);
  connect(cp, &QCustomPlot::mousePress, this, &SectionBandEditor::press);
  connect(cp, &QCustomPlot::mouseMove, this, &SectionBandEditor::move);
  connect(cp, &QCustomPlot::mouseRelease, this, &SectionBandEditor::release);
}

void SectionBandEditor::setBands(const std::vector<EditableBand>& bands) {
  m_plot->clearBands();
  m_bands = bands;
  for (const auto& b : m_bands) m_plot->addBand(b.t0_s, b.t1_s, b.label, b.color);
  if (m_selected >= bandCount()) m_selected = -1;
  m_drag = {};
  updateHighlight();
}

void SectionBandEditor::setBandRange(int index, double t0, double t1) {
  if (index < 0 || index >= bandCount()) return;
  auto& b = m_bands[static_cast<std::size_t>(index)];
  b.t0_s = t0;
  b.t1_s = t1;
  m_plot->setBand(index, t0, t1);
  if (index == m_selected) updateHighlight();
}

void SectionBandEditor::setSelected(int index) {
  m_selected = index >= 0 && index < bandCount() ? index : -1;
  updateHighlight();
}

double SectionBandEditor::timeToPixel(double t_s) const { return m_plot->plot()->xAxis->coordToPixel(t_s); }

void SectionBandEditor::updateHighlight() {
  QCustomPlot* cp = m_plot->plot();
  if (!m_highlight) {
    m_highlight = new QCPItemRect(cp);
    m_highlight->setLayer(QStringLiteral("bands"));
    m_highlight->setSelectable(false);
    for (QCPItemPosition* p : {m_highlight->topLeft, m_highlight->bottomRight}) {
      p->setTypeX(QCPItemPosition::ptPlotCoords);
      p->setTypeY(QCPItemPosition::ptAxisRectRatio);
    }
    m_highlight->setBrush(Qt::NoBrush);
  }
  if (m_selected < 0) {
    m_highlight->setVisible(false);
  } else {
    const auto& b = m_bands[static_cast<std::size_t>(m_selected)];
    m_highlight->topLeft->setCoords(b.t0_s, 0.0);
    m_highlight->bottomRight->setCoords(b.t1_s, 1.0);
    m_highlight->setPen(QPen(b.color.darker(140), 2.5));
    m_highlight->setVisible(true);
  }
  cp->replot(QCustomPlot::rpQueuedReplot);
}

SectionBandEditor::Grab SectionBandEditor::edgeAt(double x) const {
  Grab best;
  double best_d = m_tolerance_px;
  // The selected band first, so that touching edges of neighbours go to the one being edited.
  auto consider = [&](int i) {
    const auto& b = m_bands[static_cast<std::size_t>(i)];
    const double d0 = std::abs(timeToPixel(b.t0_s) - x), d1 = std::abs(timeToPixel(b.t1_s) - x);
    if (d0 < best_d) best_d = d0, best = {i, true, b.t0_s, b.t1_s};
    if (d1 < best_d) best_d = d1, best = {i, false, b.t0_s, b.t1_s};
  };
  if (m_selected >= 0) consider(m_selected);
  if (best.index >= 0) return best;
  for (int i = 0; i < bandCount(); ++i) consider(i);
  return best;
}

void SectionBandEditor::press(QMouseEvent* e) {
  if (e->button() != Qt::LeftButton) return;
  QCustomPlot* cp = m_plot->plot();
  if (!cp->axisRect()->rect().contains(e->position().toPoint())) return;
  const double x = e->position().x();
  if (m_editable) {
    m_drag = edgeAt(x);
    if (m_drag.index >= 0) {
      // The press would otherwise also pan the time axis.
      m_restoreRangeDrag = cp->interactions().testFlag(QCP::iRangeDrag);
      cp->setInteraction(QCP::iRangeDrag, false);
      if (m_drag.index != m_selected) {
        setSelected(m_drag.index);
        emit bandClicked(m_drag.index);
      }
      return;
    }
  }
  const double t = cp->xAxis->pixelToCoord(x);
  for (int i = 0; i < bandCount(); ++i) {
    const auto& b = m_bands[static_cast<std::size_t>(i)];
    if (t >= b.t0_s && t <= b.t1_s) {
      setSelected(i);
      emit bandClicked(i);
      return;
    }
  }
}

void SectionBandEditor::move(QMouseEvent* e) {
  QCustomPlot* cp = m_plot->plot();
  const double x = e->position().x();
  if (m_drag.index < 0) {
    if (m_editable && e->buttons() == Qt::NoButton)
      cp->setCursor(edgeAt(x).index >= 0 ? Qt::SizeHorCursor : Qt::ArrowCursor);
    return;
  }
  auto& b = m_bands[static_cast<std::size_t>(m_drag.index)];
  const double t = cp->xAxis->pixelToCoord(x);
  // An edge cannot cross the other edge of its band.
  const double min_width = std::abs(cp->xAxis->pixelToCoord(x + 2.0) - t);
  double t0 = b.t0_s, t1 = b.t1_s;
  if (m_drag.left)
    t0 = std::min(t, t1 - min_width);
  else
    t1 = std::max(t, t0 + min_width);
  setBandRange(m_drag.index, t0, t1);
  emit edgeMoving(m_drag.index, t0, t1);
}

void SectionBandEditor::release(QMouseEvent* e) {
  if (e->button() != Qt::LeftButton || m_drag.index < 0) return;
  const Grab g = m_drag;
  m_drag = {};
  QCustomPlot* cp = m_plot->plot();
  if (m_restoreRangeDrag) cp->setInteraction(QCP::iRangeDrag, true);
  m_restoreRangeDrag = false;
  const auto& b = m_bands[static_cast<std::size_t>(g.index)];
  if (b.t0_s != g.old_t0 || b.t1_s != g.old_t1) emit edgeMoved(g.index, g.old_t0, g.old_t1, b.t0_s, b.t1_s);
}

}  // namespace gimballab::widgets
