#include "ui/report_charts.hpp"

#include <QFont>
#include <QSharedPointer>
#include <algorithm>
#include <cmath>
#include <map>
#include <qcustomplot.h>

#include "core/math/rotation.hpp"

namespace gimballab::ui {

namespace cal = core::calibration;
namespace ev = core::evaluation;

namespace {

const QColor kLineColours[] = {QColor(214, 39, 40),  QColor(31, 119, 180), QColor(44, 160, 44),
                               QColor(255, 127, 14), QColor(148, 103, 189), QColor(140, 86, 75)};
const QColor kAxisColours[3] = {QColor(200, 40, 40), QColor(40, 150, 60), QColor(40, 80, 200)};

QFont chartFont(const QCustomPlot* plot, const ChartStyle& s, double factor = 1.0, bool bold = false) {
  QFont f = plot->font();
  if (s.paper) {
    f.setFamily(QStringLiteral("DejaVu Sans"));
    f.setPixelSize(std::max(1, static_cast<int>(std::lround(s.font_px * factor))));
    f.setStyleStrategy(QFont::PreferNoShaping);  // no ligatures in the PDF's text
  } else if (factor != 1.0) {
    f.setPointSizeF(std::max(6.0, f.pointSizeF() * factor));
  }
  f.setBold(bold);
  return f;
}

void styleAxes(QCPAxisRect* rect, const QFont& tick, const QFont& label) {
  for (QCPAxis* a : rect->axes()) {
    a->setTickLabelFont(tick);
    a->setLabelFont(label);
  }
}

void resetPlot(QCustomPlot* plot) {
  plot->clearGraphs();
  plot->clearPlottables();
  plot->clearItems();
  auto* layout = plot->plotLayout();
  // The legend goes back into the first axis rect; extra rows (titles) and axis rects from an
  // earlier chart go; the first axis rect stays with plain tickers.
  if (plot->legend->layout() == layout) {
    layout->take(plot->legend);
    plot->axisRect(0)->insetLayout()->addElement(plot->legend, Qt::AlignTop | Qt::AlignRight);
  }
  for (int i = layout->elementCount() - 1; i >= 0; --i) {
    auto* el = layout->elementAt(i);
    if (el && el != plot->axisRect(0)) layout->remove(el);
  }
  layout->simplify();
  plot->legend->setVisible(false);
  for (QCPAxis* a : plot->axisRect(0)->axes()) {
    a->setTicker(QSharedPointer<QCPAxisTicker>(new QCPAxisTicker));
    a->setLabel(QString());
    a->grid()->setVisible(a->axisType() == QCPAxis::atBottom || a->axisType() == QCPAxis::atLeft);
  }
}

/// The legend in a row of its own under the title, its entries side by side.
void legendRow(QCustomPlot* plot, const ChartStyle& s, int columns) {
  auto* layout = plot->plotLayout();
  if (plot->legend->layout() != layout) {
    if (auto* owner = qobject_cast<QCPLayoutInset*>(plot->legend->layout())) owner->take(plot->legend);
    layout->insertRow(1);
    layout->addElement(1, 0, plot->legend);
    layout->setRowStretchFactor(1, 0.001);
  }
  plot->legend->setVisible(true);
  plot->legend->setWrap(columns);
  plot->legend->setFillOrder(QCPLayoutGrid::foColumnsFirst, true);
  plot->legend->setIconSize(s.paper ? QSize(20, 8) : QSize(24, 12));
  plot->legend->setFont(chartFont(plot, s, 0.9));
  plot->legend->setBorderPen(Qt::NoPen);
  plot->legend->setBrush(Qt::NoBrush);
  plot->legend->setMargins(QMargins(2, 0, 2, 0));
}

void addTitle(QCustomPlot* plot, const QString& title, const ChartStyle& s) {
  plot->plotLayout()->insertRow(0);
  plot->plotLayout()->addElement(0, 0, new QCPTextElement(plot, title, chartFont(plot, s, 1.15, true)));
}

}  // namespace

QColor gradeColour(cal::Grade g) {
  switch (g) {
    case cal::Grade::Pass: return QColor(60, 160, 80);
    case cal::Grade::Warn: return QColor(230, 160, 30);
    case cal::Grade::Fail: return QColor(210, 50, 50);
  }
  return Qt::gray;
}

std::vector<GradeCheck> gradeChecks(const cal::CalibrationOutcome& c, const cal::GradeLimits& l) {
  std::vector<GradeCheck> out;
  if (!c.graded) return out;
  const auto& q = c.result.quality;
  auto add = [&](const std::string& section, const char* figure, const char* unit, double v, double warn,
                 double fail) {
    out.push_back({section, figure, unit, std::abs(v), warn, fail, cal::gradeValue(v, warn, fail)});
  };
  for (const auto& s : q.statics) {
    add(s.label, "|acc| STD", "%", s.acc_norm_std_rel * 100.0, l.acc_std_rel_warn * 100.0, l.acc_std_rel_fail * 100.0);
    if (s.gyr_std_dps) add(s.label, "gyro STD", "deg/s", *s.gyr_std_dps, l.gyr_std_dps_warn, l.gyr_std_dps_fail);
    add(s.label, "tilt", "deg", s.position_tilt_deg, l.tilt_deg_warn, l.tilt_deg_fail);
    add(s.label, "| |acc_cal| - g |", "m/s^2", s.acc_cal_error_m_s2, l.acc_cal_error_warn, l.acc_cal_error_fail);
  }
  for (const auto& s : q.rotations) {
    if (s.angle_raw_deg && c.result.expected_angle_deg != 0.0)
      add(s.label, "turn angle off expected", "%",
          (std::abs(*s.angle_raw_deg) / std::abs(c.result.expected_angle_deg) - 1.0) * 100.0,
          l.angle_rel_warn * 100.0, l.angle_rel_fail * 100.0);
    add(s.label, "axis offset", "deg", s.axis_offset_deg, l.axis_offset_deg_warn, l.axis_offset_deg_fail);
  }
  auto worst = [](const cal::ColumnAnglesDeg& a) { return std::max({std::abs(a.xy), std::abs(a.xz), std::abs(a.yz)}); };
  add("R_a", "non-orthogonality", "deg", worst(q.R_a_non_orthogonality_deg), l.non_orth_deg_warn, l.non_orth_deg_fail);
  add("R_g", "non-orthogonality", "deg", worst(q.R_g_non_orthogonality_deg), l.non_orth_deg_warn, l.non_orth_deg_fail);
  return out;
}

std::vector<GradeCheck> worstCheckPerSection(const std::vector<GradeCheck>& checks) {
  std::vector<GradeCheck> out;
  auto ratio = [](const GradeCheck& c) { return c.fail > 0 ? c.value / c.fail : 0.0; };
  for (const auto& c : checks) {
    auto it = std::find_if(out.begin(), out.end(), [&](const GradeCheck& o) { return o.section == c.section; });
    if (it == out.end()) out.push_back(c);
    else if (ratio(c) > ratio(*it)) *it = c;
  }
  return out;
}

void plotStepErrors(QCustomPlot* plot, const ev::EvaluationResult& r, const ChartStyle& s, StepAxis axis) {
  resetPlot(plot);
  const bool roll = axis == StepAxis::Roll || (axis == StepAxis::Protocol && r.axis == "roll");
  addTitle(plot,
           QObject::tr("%1 error per step (RMSE over repetitions)")
               .arg(roll ? QObject::tr("Roll") : QObject::tr("Pitch")),
           s);
  std::map<std::string, int> filter_index;
  double ymax = 0.0;
  std::size_t nmax = 0;
  for (const auto& row : r.table) {
    const auto& v = roll ? row.roll.per_step_rmse_deg : row.pitch.per_step_rmse_deg;
    if (v.empty()) continue;
    const int fi = filter_index.emplace(row.filter, static_cast<int>(filter_index.size())).first->second;
    QCPGraph* g = plot->addGraph();
    QPen pen(kLineColours[fi % 6]);
    pen.setWidthF(1.5);
    if (!r.table.empty() && row.sensor != r.table.front().sensor) pen.setStyle(Qt::DashLine);
    g->setPen(pen);
    g->setScatterStyle(QCPScatterStyle(QCPScatterStyle::ssDisc, 3.5));
    g->setName(QString::fromStdString(row.sensor + " · " + row.filter));
    QVector<double> x, y;
    for (std::size_t i = 0; i < v.size(); ++i) {
      x.push_back(static_cast<double>(i + 1));
      y.push_back(v[i]);
      if (std::isfinite(v[i])) ymax = std::max(ymax, v[i]);
    }
    g->setData(x, y, true);
    nmax = std::max(nmax, v.size());
  }
  plot->xAxis->setLabel(QObject::tr("step"));
  plot->yAxis->setLabel(QObject::tr("RMSE (°)"));
  plot->xAxis->setRange(0.5, static_cast<double>(std::max<std::size_t>(nmax, 1)) + 0.5);
  plot->yAxis->setRange(0.0, ymax > 0 ? ymax * 1.15 : 1.0);
  QSharedPointer<QCPAxisTickerFixed> ticker(new QCPAxisTickerFixed);
  ticker->setTickStep(nmax > 20 ? 5.0 : (nmax > 10 ? 2.0 : 1.0));
  ticker->setScaleStrategy(QCPAxisTickerFixed::ssNone);
  plot->xAxis->setTicker(ticker);
  styleAxes(plot->axisRect(), chartFont(plot, s), chartFont(plot, s));
  if (plot->graphCount() > 0) legendRow(plot, s, std::max(1, static_cast<int>(filter_index.size())));
}

void plotGrades(QCustomPlot* plot, const std::vector<GradeCheck>& checks, const ChartStyle& s) {
  resetPlot(plot);
  addTitle(plot, QObject::tr("Checks: each figure over its fail limit (warn and fail limits dashed)"), s);
  // One horizontal bar per check, top to bottom in the order given.
  QSharedPointer<QCPAxisTickerText> labels(new QCPAxisTickerText);
  const int n = static_cast<int>(checks.size());
  double xmax = 1.25;
  for (const auto g : {cal::Grade::Pass, cal::Grade::Warn, cal::Grade::Fail}) {
    auto* bars = new QCPBars(plot->yAxis, plot->xAxis);
    bars->setWidth(0.7);
    bars->setPen(Qt::NoPen);
    bars->setBrush(gradeColour(g));
    bars->setName(QString::fromLatin1(cal::gradeName(g)));
    QVector<double> key, val;
    for (int i = 0; i < n; ++i) {
      const auto& c = checks[static_cast<std::size_t>(i)];
      if (c.grade != g) continue;
      const double ratio = c.fail > 0 ? c.value / c.fail : 0.0;
      key.push_back(n - i);
      val.push_back(std::isfinite(ratio) ? std::min(ratio, 3.0) : 3.0);
      xmax = std::max(xmax, std::min(ratio, 3.0) * 1.05);
    }
    bars->setData(key, val, true);
  }
  for (int i = 0; i < n; ++i) {
    const auto& c = checks[static_cast<std::size_t>(i)];
    labels->addTick(n - i, QString::fromStdString(c.section + "  " + c.figure));
  }
  plot->yAxis->setTicker(labels);
  plot->yAxis->setRange(0.4, n + 0.6);
  plot->yAxis->grid()->setVisible(false);
  plot->xAxis->setRange(0.0, xmax);
  plot->xAxis->setLabel(QObject::tr("figure / fail limit"));
  // Warn limits differ per figure (as a fraction of the fail limit): a short tick per bar.
  QPen warnPen(QColor(200, 130, 0));
  warnPen.setWidthF(1.2);
  warnPen.setStyle(Qt::DashLine);
  for (int i = 0; i < n; ++i) {
    const auto& c = checks[static_cast<std::size_t>(i)];
    if (c.fail <= 0) continue;
    auto* line = new QCPItemLine(plot);
    line->setPen(warnPen);
    line->start->setCoords(c.warn / c.fail, n - i - 0.45);
    line->end->setCoords(c.warn / c.fail, n - i + 0.45);
  }
  auto* failLine = new QCPItemStraightLine(plot);
  QPen failPen(QColor(180, 30, 30));
  failPen.setWidthF(1.2);
  failPen.setStyle(Qt::DashLine);
  failLine->setPen(failPen);
  failLine->point1->setCoords(1.0, 0.0);
  failLine->point2->setCoords(1.0, 1.0);
  styleAxes(plot->axisRect(), chartFont(plot, s, 0.9), chartFont(plot, s));
  legendRow(plot, s, 3);
}

void plotRawData(QCustomPlot* plot, const core::Recording& rec, const std::vector<TimeBand>& bands,
                 const ChartStyle& s, std::size_t max_points) {
  resetPlot(plot);
  const QString sensor = rec.sensor_id.empty() ? QString() : QStringLiteral(" (%1)").arg(QString::fromStdString(rec.sensor_id));
  addTitle(plot, QObject::tr("Raw data%1 with its sections").arg(sensor), s);
  auto* accRect = plot->axisRect(0);
  auto* gyrRect = new QCPAxisRect(plot);
  plot->plotLayout()->addElement(2, 0, gyrRect);
  auto* group = new QCPMarginGroup(plot);
  accRect->setMarginGroup(QCP::msLeft | QCP::msRight, group);
  gyrRect->setMarginGroup(QCP::msLeft | QCP::msRight, group);
  const bool accSi = rec.units.acc == "m/s^2";
  const bool gyrRad = rec.units.gyr == "rad/s";
  const double gyrScale = gyrRad ? core::math::kDegPerRad : 1.0;
  accRect->axis(QCPAxis::atLeft)->setLabel(accSi ? QObject::tr("acc (m/s²)") : QObject::tr("acc (%1)").arg(QString::fromStdString(rec.units.acc)));
  gyrRect->axis(QCPAxis::atLeft)->setLabel(gyrRad ? QObject::tr("gyr (°/s)") : QObject::tr("gyr (%1)").arg(QString::fromStdString(rec.units.gyr)));
  gyrRect->axis(QCPAxis::atBottom)->setLabel(QObject::tr("time (s)"));
  const std::size_t n = std::min({rec.t_s.size(), rec.acc_m_s2.size(), rec.gyr_rad_s.size()});
  const std::size_t bucket = std::max<std::size_t>(1, (2 * n + max_points - 1) / std::max<std::size_t>(max_points, 2));
  const double t0 = n ? rec.t_s.front() : 0.0, t1 = n ? rec.t_s[n - 1] : 1.0;
  for (int which = 0; which < 2; ++which) {
    QCPAxisRect* rect = which == 0 ? accRect : gyrRect;
    const auto& data = which == 0 ? rec.acc_m_s2 : rec.gyr_rad_s;
    const double scale = which == 0 ? 1.0 : gyrScale;
    double lo = 0, hi = 0;
    for (int k = 0; k < 3; ++k) {
      auto* g = plot->addGraph(rect->axis(QCPAxis::atBottom), rect->axis(QCPAxis::atLeft));
      QPen pen(kAxisColours[k]);
      pen.setWidthF(0.8);
      g->setPen(pen);
      g->setName(QStringList{QStringLiteral("x"), QStringLiteral("y"), QStringLiteral("z")}[k]);
      QVector<double> x, y;
      for (std::size_t i = 0; i < n; i += bucket) {
        const std::size_t e = std::min(n, i + bucket);
        std::size_t imin = i, imax = i;
        for (std::size_t j = i; j < e; ++j) {
          if (data[j](k) < data[imin](k)) imin = j;
          if (data[j](k) > data[imax](k)) imax = j;
        }
        for (std::size_t j : {std::min(imin, imax), std::max(imin, imax)}) {
          x.push_back(rec.t_s[j]);
          y.push_back(data[j](k) * scale);
          lo = std::min(lo, y.back());
          hi = std::max(hi, y.back());
        }
        if (imin == imax) x.pop_back(), y.pop_back();
      }
      g->setData(x, y, true);
      if (which == 1) g->removeFromLegend();
    }
    rect->axis(QCPAxis::atBottom)->setRange(t0, t1 > t0 ? t1 : t0 + 1.0);
    const double pad = std::max(1e-6, (hi - lo) * 0.08);
    rect->axis(QCPAxis::atLeft)->setRange(lo - pad, hi + pad * (which == 0 ? 3.0 : 1.0));
    styleAxes(rect, chartFont(plot, s), chartFont(plot, s));
    for (const auto& b : bands) {
      QColor c;
      switch (b.kind) {
        case TimeBand::Kind::Static: c = QColor(90, 140, 220, 45); break;
        case TimeBand::Kind::Rotation: c = QColor(240, 150, 40, 55); break;
        case TimeBand::Kind::Step: c = QColor(120, 120, 120, 35); break;
        case TimeBand::Kind::Skipped: c = QColor(210, 50, 50, 40); break;
        case TimeBand::Kind::Redo: c = QColor(230, 160, 30, 45); break;
      }
      auto* r = new QCPItemRect(plot);
      r->setClipAxisRect(rect);
      r->setLayer(QStringLiteral("grid"));
      for (QCPItemPosition* pos : {r->topLeft, r->bottomRight}) {
        pos->setAxes(rect->axis(QCPAxis::atBottom), rect->axis(QCPAxis::atLeft));
        pos->setAxisRect(rect);
      }
      r->topLeft->setTypeY(QCPItemPosition::ptAxisRectRatio);
      r->bottomRight->setTypeY(QCPItemPosition::ptAxisRectRatio);
      r->topLeft->setCoords(b.t0_s, 0.0);
      r->bottomRight->setCoords(b.t1_s, 1.0);
      r->setPen(Qt::NoPen);
      r->setBrush(c);
    }
  }
  // Band labels above the acc curves, alternating between two lines so neighbours do not run together.
  int k = 0;
  for (const auto& b : bands) {
    auto* t = new QCPItemText(plot);
    t->setClipAxisRect(accRect);
    t->position->setAxes(accRect->axis(QCPAxis::atBottom), accRect->axis(QCPAxis::atLeft));
    t->position->setAxisRect(accRect);
    t->position->setTypeY(QCPItemPosition::ptAxisRectRatio);
    t->position->setCoords(0.5 * (b.t0_s + b.t1_s), (k++ % 2) ? 0.10 : 0.02);
    t->setPositionAlignment(Qt::AlignHCenter | Qt::AlignTop);
    t->setText(QString::fromStdString(b.label));
    t->setFont(chartFont(plot, s, 0.75));
    t->setClipToAxisRect(true);
  }
  if (n > 0) legendRow(plot, s, 3);
}

void renderPlot(QCustomPlot* plot, QCPPainter* painter, const QRectF& target, const QSizeF& logical) {
  const int w = static_cast<int>(logical.width()), h = static_cast<int>(logical.height());
  plot->resize(w, h);
  painter->save();
  painter->translate(target.topLeft());
  painter->scale(target.width() / logical.width(), target.height() / logical.height());
  painter->setMode(QCPPainter::pmVectorized);
  painter->setMode(QCPPainter::pmNoCaching);
  plot->toPainter(painter, w, h);
  painter->restore();
}

}  // namespace gimballab::ui
