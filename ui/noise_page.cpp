/// \file noise_page.cpp
/// The Noise page (noise_page.hpp).
#include "ui/noise_page.hpp"
#include "ui/app_settings.hpp"

#include <qcustomplot.h>

#include <QApplication>
#include <QClipboard>
#include <QDoubleSpinBox>
#include <QFileDialog>
#include <QFileInfo>
#include <QHeaderView>
#include <QHBoxLayout>
#include <QLabel>
#include <QPlainTextEdit>
#include <QPushButton>
#include <QShortcut>
#include <QSplitter>
#include <QTableWidget>
#include <QVBoxLayout>
#include <cmath>
#include <limits>

#include "ui/recording_loader_service.hpp"
#include "ui/result_table_view.hpp"

namespace gimballab::ui {

namespace ev = core::evaluation;

namespace {

const QColor kAxisColour[] = {QColor(214, 39, 40), QColor(44, 160, 44), QColor(31, 119, 180)};

QCustomPlot* allanPlot(const QString& title, const QString& yLabel, QWidget* parent) {
  auto* p = new QCustomPlot(parent);
  p->plotLayout()->insertRow(0);
  p->plotLayout()->addElement(
      0, 0, new QCPTextElement(p, title, QFont(parent->font().family(), 10, QFont::Bold)));
  for (QCPAxis* a : {p->xAxis, p->yAxis}) {
    a->setScaleType(QCPAxis::stLogarithmic);
    a->setTicker(QSharedPointer<QCPAxisTickerLog>(new QCPAxisTickerLog));
    a->setNumberFormat(QStringLiteral("eb"));
    a->setNumberPrecision(0);
    a->grid()->setSubGridVisible(true);
  }
  p->xAxis->setLabel(QObject::tr("τ (s)"));
  p->yAxis->setLabel(yLabel);
  p->legend->setVisible(true);
  p->legend->setFont(QFont(parent->font().family(), 8));
  p->axisRect()->insetLayout()->setInsetAlignment(0, Qt::AlignTop | Qt::AlignRight);
  p->setMinimumHeight(260);
  return p;
}

/// Draws the curves of channels [first, first + 3) with their fitted lines.
void drawChannels(QCustomPlot* p, const ev::AllanResult& r, int first) {
  p->clearGraphs();
  p->clearItems();
  const QVector<double> taus(r.taus_s.begin(), r.taus_s.end());
  double lo = std::numeric_limits<double>::infinity(), hi = 0.0;
  for (int k = 0; k < 3; ++k) {
    const auto& ch = r.channels[static_cast<std::size_t>(first + k)];
    const QColor colour = kAxisColour[k];
    QVector<double> y(ch.adev.begin(), ch.adev.end());
    for (const double v : y)
      if (v > 0.0) {
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
    QCPGraph* g = p->addGraph();
    g->setName(QString::fromStdString(ch.key));
    g->setPen(QPen(colour, 1.8));
    g->setScatterStyle(QCPScatterStyle(QCPScatterStyle::ssCircle, 4));
    g->setData(taus, y, true);
    // The fitted lines over the whole tau range: white noise N / sqrt(tau) and rate random walk
    // K sqrt(tau / 3), dashed; the bias-instability minimum as a square.
    auto line = [&](auto fn, Qt::PenStyle style) {
      QVector<double> ly;
      for (const double t : taus) ly << fn(t);
      QCPGraph* l = p->addGraph();
      l->removeFromLegend();
      QPen pen(colour, 1.0, style);
      l->setPen(pen);
      l->setData(taus, ly, true);
    };
    if (std::isfinite(ch.white) && ch.white > 0.0)
      line([&](double t) { return ch.white / std::sqrt(t); }, Qt::DashLine);
    if (std::isfinite(ch.rate_random_walk) && ch.rate_random_walk > 0.0)
      line([&](double t) { return ch.rate_random_walk * std::sqrt(t / 3.0); }, Qt::DotLine);
    if (std::isfinite(ch.bias_instability)) {
      QCPGraph* m = p->addGraph();
      m->removeFromLegend();
      m->setLineStyle(QCPGraph::lsNone);
      m->setScatterStyle(QCPScatterStyle(QCPScatterStyle::ssSquare, colour, colour, 8));
      m->setData({ch.bias_instability_tau_s}, {ch.bias_instability * ev::kBiasInstabilityFactor});
    }
  }
  p->xAxis->setRange(r.taus_s.front() / 1.5, r.taus_s.back() * 1.5);
  if (hi > 0.0) p->yAxis->setRange(lo / 3.0, hi * 3.0);
  p->replot();
}

}  // namespace

NoisePage::NoisePage(QWidget* parent) : QWidget(parent) {
  m_loader = new RecordingLoaderService(this);
  auto* open = new QPushButton(tr("Open recording…"), this);
  m_file = new QLabel(tr("No recording. Record a static hold (protocol static-hold) and open it."), this);
  m_file->setTextInteractionFlags(Qt::TextSelectableByMouse);
  m_from = new QDoubleSpinBox(this);
  m_to = new QDoubleSpinBox(this);
  for (QDoubleSpinBox* b : {m_from, m_to}) {
    b->setDecimals(1);
    b->setRange(0.0, 1e7);
    b->setSuffix(tr(" s"));
    b->setEnabled(false);
  }
  m_analyse = new QPushButton(tr("Analyse span"), this);
  m_analyse->setEnabled(false);
  // Plain text without word wrap: a wrapped label in this layout got too little height and cut
  // the warnings off (seen on a screenshot).
  m_status = new QLabel(this);
  m_status->setTextFormat(Qt::PlainText);
  m_accPlot = allanPlot(tr("Accelerometer: Allan deviation"), tr("σ(τ) (m/s²)"), this);
  m_gyrPlot = allanPlot(tr("Gyroscope: Allan deviation"), tr("σ(τ) (°/s)"), this);
  m_table = new QTableWidget(this);
  m_table->setEditTriggers(QAbstractItemView::NoEditTriggers);
  // The notes and warnings in a read-only text box: labels of several lines were squeezed to one
  // by the splitter (seen on a screenshot).
  m_notes = new QPlainTextEdit(this);
  m_notes->setReadOnly(true);
  m_notes->setMinimumHeight(9 * m_notes->fontMetrics().lineSpacing());
  auto* copy = new QPushButton(tr("Copy table"), this);
  auto* exportButton = new QPushButton(tr("Export CSV…"), this);

  connect(open, &QPushButton::clicked, this, [this] {
    const QString f = settings::openFileName(this, QStringLiteral("noise-page-open-a-static-recording"), tr("Open a static recording"), {});
    if (!f.isEmpty()) openFile(f);
  });
  connect(m_analyse, &QPushButton::clicked, this, [this] { analyse(); });
  connect(copy, &QPushButton::clicked, this, [this] { QApplication::clipboard()->setText(tableText()); });
  auto* copyShortcut = new QShortcut(QKeySequence::Copy, m_table);
  connect(copyShortcut, &QShortcut::activated, this, [this] { QApplication::clipboard()->setText(tableText()); });
  connect(exportButton, &QPushButton::clicked, this, [this] {
    const QString f = settings::saveFileName(this, QStringLiteral("noise-page-export-the-noise-figures"), tr("Export the noise figures"), tr("CSV (*.csv)"), QStringLiteral("noise.csv"));
    if (f.isEmpty()) return;
    if (const QString e = exportCsv(f); !e.isEmpty()) m_status->setText(e);
  });

  auto* top = new QHBoxLayout;
  top->addWidget(open);
  top->addWidget(m_file, 1);
  top->addWidget(new QLabel(tr("From"), this));
  top->addWidget(m_from);
  top->addWidget(new QLabel(tr("to"), this));
  top->addWidget(m_to);
  top->addWidget(m_analyse);
  auto* plots = new QHBoxLayout;
  plots->addWidget(m_accPlot);
  plots->addWidget(m_gyrPlot);
  auto* tableButtons = new QHBoxLayout;
  tableButtons->addWidget(copy);
  tableButtons->addWidget(exportButton);
  tableButtons->addStretch(1);
  auto* lower = new QWidget(this);
  auto* ll = new QVBoxLayout(lower);
  ll->setContentsMargins(0, 0, 0, 0);
  ll->addWidget(m_table);
  ll->addLayout(tableButtons);
  ll->addWidget(m_notes, 1);
  auto* upper = new QWidget(this);
  upper->setLayout(plots);
  plots->setContentsMargins(0, 0, 0, 0);
  auto* split = new QSplitter(Qt::Vertical, this);
  split->addWidget(upper);
  split->addWidget(lower);
  split->setStretchFactor(0, 3);
  split->setStretchFactor(1, 2);
  auto* layout = new QVBoxLayout(this);
  layout->addLayout(top);
  layout->addWidget(m_status);
  layout->addWidget(split, 1);
}

void NoisePage::openFile(const QString& path) {
  m_status->setText(tr("Reading %1 …").arg(QFileInfo(path).fileName()));
  m_loader->load(path, {}, [this, path](core::Result<core::Recording> r) {
    if (!r) {
      if (r.error().kind != core::ErrorKind::Cancelled) clearResult(QString::fromStdString(r.error().message));
      return;
    }
    if (r->source_path.empty()) r->source_path = path.toStdString();
    setRecording(std::move(*r));
  });
}

void NoisePage::setRecording(core::Recording rec) {
  m_recording = std::move(rec);
  const auto& r = *m_recording;
  const double end = r.t_s.empty() ? 0.0 : r.t_s.back() + (r.rate_hz > 0.0 ? 1.0 / r.rate_hz : 0.0);
  {
    const QSignalBlocker a(m_from), b(m_to);
    for (QDoubleSpinBox* box : {m_from, m_to}) {
      box->setRange(r.t_s.empty() ? 0.0 : r.t_s.front(), std::max(end, 0.1));
      box->setEnabled(true);
    }
    m_from->setValue(r.t_s.empty() ? 0.0 : r.t_s.front());
    m_to->setValue(end);
  }
  m_analyse->setEnabled(true);
  m_file->setText(QStringLiteral("%1 · %2 samples · %3 s")
                      .arg(r.source_path.empty() ? tr("(recording)")
                                                 : QFileInfo(QString::fromStdString(r.source_path)).fileName())
                      .arg(r.n())
                      .arg(core::formatFixed(end, 1).c_str()));
  analyse();
}

QString NoisePage::setSpan(double from_s, double to_s) {
  m_from->setValue(from_s);
  m_to->setValue(to_s);
  return analyse();
}

QString NoisePage::analyse() {
  if (!m_recording) {
    clearResult(tr("Open a static recording first."));
    return m_status->text();
  }
  // The box shows one decimal: a span end at the recording's end is taken as "to the end".
  const double end = m_to->maximum();
  const std::optional<double> to = m_to->value() >= end - 0.05 ? std::nullopt : std::optional(m_to->value());
  const std::optional<double> from =
      m_from->value() <= m_from->minimum() + 0.05 ? std::nullopt : std::optional(m_from->value());
  auto r = ev::allanAnalysis(*m_recording, {}, from, to);
  if (!r) {
    clearResult(QString::fromStdString(r.error().message));
    emit analysed(false);
    return m_status->text();
  }
  m_result = std::move(*r);
  showAnalysis(*m_result);
  emit analysed(true);
  return {};
}

void NoisePage::showAnalysis(const ev::AllanResult& r) {
  drawChannels(m_accPlot, r, 0);
  drawChannels(m_gyrPlot, r, 3);
  m_shown = ev::allanTable(r);
  showResultTable(m_table, m_shown);
  m_table->horizontalHeader()->setStretchLastSection(false);
  m_table->resizeColumnsToContents();
  // As tall as its six rows, so that the notes below stay in view.
  int h = m_table->horizontalHeader()->height() + 2 * m_table->frameWidth();
  for (int row = 0; row < m_table->rowCount(); ++row) h += m_table->rowHeight(row);
  m_table->setMaximumHeight(h + 2);
  QString notes;
  for (const auto& n : m_shown.notes) notes += QString::fromStdString(n) + QLatin1Char('\n');
  notes += tr("Plots: dashed the fitted −½ line (white noise), dotted the +½ line (rate random walk), "
              "squares the minimum (0.664 × bias instability).");
  for (const auto& w : r.warnings) notes += QLatin1Char('\n') + tr("Warning: ") + QString::fromStdString(w.message);
  m_notes->setPlainText(notes);
  QString status = tr("%1 taus from %2 s to %3 s.")
                       .arg(r.taus_s.size())
                       .arg(core::formatFixed(r.taus_s.front(), 4).c_str())
                       .arg(core::formatFixed(r.taus_s.back(), 1).c_str());
  if (!r.warnings.empty())
    status += QLatin1Char(' ') + tr("%n warning(s) below; first: %1", nullptr, static_cast<int>(r.warnings.size()))
                                     .arg(QString::fromStdString(r.warnings.front().message));
  m_status->setText(status);
}

void NoisePage::clearResult(const QString& message) {
  m_result.reset();
  m_shown = {};
  m_table->clear();
  m_table->setRowCount(0);
  m_table->setColumnCount(0);
  for (QCustomPlot* p : {m_accPlot, m_gyrPlot}) {
    p->clearGraphs();
    p->replot();
  }
  m_notes->clear();
  m_status->setText(message);
}

QString NoisePage::tableText() const { return QString::fromStdString(core::tsvText(m_shown)); }

QString NoisePage::exportCsv(const QString& path) const {
  if (!m_result) return tr("nothing to export yet: open a static recording first");
  if (auto w = core::writeCsv(m_shown, path.toStdString()); !w) return QString::fromStdString(w.error().message);
  return {};
}

QString NoisePage::statusText() const { return m_status->text(); }

}  // namespace gimballab::ui
