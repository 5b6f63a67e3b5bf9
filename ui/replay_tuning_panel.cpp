#include "ui/replay_tuning_panel.hpp"
#include "ui/app_settings.hpp"

#include <qcustomplot.h>
#include <QCheckBox>
#include <QComboBox>
#include <QDoubleSpinBox>
#include <QFileDialog>
#include <QFileInfo>
#include <QFormLayout>
#include <QGridLayout>
#include <QHBoxLayout>
#include <QLabel>
#include <QListWidget>
#include <QPointer>
#include <QProgressBar>
#include <QPushButton>
#include <QSpinBox>
#include <QVBoxLayout>
#include <cmath>

#include "core/filters/filter_registry.hpp"
#include "core/io/recording_loader.hpp"

namespace gimballab::ui {

namespace ce = core::evaluation;

ReplayTuningPanel::ReplayTuningPanel(QWidget* parent)
    : QWidget(parent), m_cancel(std::make_shared<std::atomic<bool>>(false)) {
  m_filter = new QComboBox(this);
  for (const auto& f : core::filters::listFilters())
    if (!f.params.empty()) m_filter->addItem(QString::fromStdString(f.name));
  m_metric = new QComboBox(this);
  m_metric->addItem(tr("BROAD inclination RMSE"), QStringLiteral("broad"));
  m_metric->addItem(tr("thesis step errors"), QStringLiteral("thesis"));
  auto* grid = new QGridLayout;
  grid->addWidget(new QLabel(tr("parameter"), this), 0, 0);
  grid->addWidget(new QLabel(tr("from"), this), 0, 1);
  grid->addWidget(new QLabel(tr("to"), this), 0, 2);
  grid->addWidget(new QLabel(tr("values"), this), 0, 3);
  for (int k = 0; k < 2; ++k) {
    AxisRow& a = m_axis[k];
    a.param = new QComboBox(this);
    a.lo = new QDoubleSpinBox(this);
    a.hi = new QDoubleSpinBox(this);
    for (auto* s : {a.lo, a.hi}) {
      s->setDecimals(5);
      s->setRange(0.0, 1e6);
    }
    a.n = new QSpinBox(this);
    a.n->setRange(1, 60);
    a.n->setValue(k == 0 ? 12 : 6);
    a.log = new QCheckBox(tr("log"), this);
    a.log->setChecked(true);
    grid->addWidget(a.param, k + 1, 0);
    grid->addWidget(a.lo, k + 1, 1);
    grid->addWidget(a.hi, k + 1, 2);
    grid->addWidget(a.n, k + 1, 3);
    grid->addWidget(a.log, k + 1, 4);
    connect(a.param, &QComboBox::currentIndexChanged, this, [this, k] {
      const auto* info = core::filters::findFilter(m_filter->currentText().toStdString());
      if (!info) return;
      for (const auto& p : info->params)
        if (p.name == m_axis[k].param->currentText().toStdString()) {
          const double d = p.default_value > 0 ? p.default_value : 0.1;
          m_axis[k].lo->setValue(d / 10.0);
          m_axis[k].hi->setValue(d * 5.0);
          m_axis[k].lo->setSuffix(QStringLiteral(" ") + QString::fromStdString(p.unit));
          m_axis[k].hi->setSuffix(QStringLiteral(" ") + QString::fromStdString(p.unit));
        }
    });
  }
  m_two = new QCheckBox(tr("second parameter (heat map)"), this);
  connect(m_two, &QCheckBox::toggled, this, [this](bool on) {
    for (QWidget* w : {static_cast<QWidget*>(m_axis[1].param), static_cast<QWidget*>(m_axis[1].lo),
                       static_cast<QWidget*>(m_axis[1].hi), static_cast<QWidget*>(m_axis[1].n),
                       static_cast<QWidget*>(m_axis[1].log)})
      w->setEnabled(on);
  });
  m_two->setChecked(false);
  for (QWidget* w : {static_cast<QWidget*>(m_axis[1].param), static_cast<QWidget*>(m_axis[1].lo),
                     static_cast<QWidget*>(m_axis[1].hi), static_cast<QWidget*>(m_axis[1].n),
                     static_cast<QWidget*>(m_axis[1].log)})
    w->setEnabled(false);
  connect(m_filter, &QComboBox::currentIndexChanged, this, &ReplayTuningPanel::fillParams);
  m_files = new QListWidget(this);
  m_files->setMaximumHeight(70);
  auto* add = new QPushButton(tr("Add recordings…"), this);
  connect(add, &QPushButton::clicked, this, [this] {
    const QStringList paths = settings::openFileNames(this, QStringLiteral("replay-tuning-panel-recordings-to-tune-on"), tr("Recordings to tune on"), {});
    for (const QString& p : paths) {
      auto r = core::io::loadRecording(p.toStdString());
      if (!r) {
        m_status->setText(QString::fromStdString(r.error().message));
        continue;
      }
      addRecording(std::make_shared<const core::Recording>(std::move(*r)));
    }
  });
  m_run = new QPushButton(tr("Run grid"), this);
  connect(m_run, &QPushButton::clicked, this, &ReplayTuningPanel::run);
  m_cancelButton = new QPushButton(tr("Cancel"), this);
  m_cancelButton->setEnabled(false);
  connect(m_cancelButton, &QPushButton::clicked, this, &ReplayTuningPanel::cancel);
  m_use = new QPushButton(tr("Use best"), this);
  m_use->setEnabled(false);
  m_use->setToolTip(tr("Compare the filter with the best parameters of the grid"));
  connect(m_use, &QPushButton::clicked, this, [this] {
    if (!m_result || m_result->grid.empty()) return;
    emit useParameters(m_result->filter, m_result->grid[m_result->best].params);
  });
  m_progress = new QProgressBar(this);
  m_progress->setRange(0, 1000);
  m_progress->setValue(0);
  m_progress->setTextVisible(false);
  m_progress->setMaximumHeight(8);
  m_status = new QLabel(this);
  m_status->setWordWrap(true);
  m_plot = new QCustomPlot(this);
  m_plot->setMinimumHeight(200);
  m_plot->setNotAntialiasedElements(QCP::aeAll);

  auto* form = new QFormLayout;
  form->addRow(tr("Filter"), m_filter);
  form->addRow(tr("Metric"), m_metric);
  auto* buttons = new QHBoxLayout;
  buttons->addWidget(add);
  buttons->addStretch(1);
  buttons->addWidget(m_run);
  buttons->addWidget(m_cancelButton);
  buttons->addWidget(m_use);
  m_onSelection = new QCheckBox(tr("selected range only"), this);
  m_onSelection->setToolTip(
      tr("Run the grid on the range selected on the plots (drag on a plot, or I and O) of the "
         "recording shown; the other files are tuned on whole"));
  m_onSelection->setEnabled(false);
  auto* layout = new QVBoxLayout(this);
  layout->addLayout(form);
  layout->addLayout(grid);
  layout->addWidget(m_two);
  layout->addWidget(m_onSelection);
  layout->addWidget(new QLabel(tr("Also tuned on:"), this));
  layout->addWidget(m_files);
  layout->addLayout(buttons);
  layout->addWidget(m_progress);
  layout->addWidget(m_status);
  layout->addWidget(m_plot, 1);
  const int madgwick = m_filter->findText(QStringLiteral("madgwick"));
  if (madgwick >= 0) m_filter->setCurrentIndex(madgwick);
  fillParams();
}

ReplayTuningPanel::~ReplayTuningPanel() {
  m_cancel->store(true);
  joinWorker();
}

void ReplayTuningPanel::joinWorker() {
  if (m_worker.joinable()) m_worker.join();
}

void ReplayTuningPanel::fillParams() {
  const auto* info = core::filters::findFilter(m_filter->currentText().toStdString());
  for (int k = 0; k < 2; ++k) {
    const QSignalBlocker block(m_axis[k].param);
    m_axis[k].param->clear();
    if (info)
      for (const auto& p : info->params)
        if (p.unit != "bool") m_axis[k].param->addItem(QString::fromStdString(p.name));
    m_axis[k].param->setCurrentIndex(std::min(k, m_axis[k].param->count() - 1));
    emit m_axis[k].param->currentIndexChanged(m_axis[k].param->currentIndex());
  }
  m_two->setEnabled(m_axis[0].param->count() > 1);
  if (m_axis[0].param->count() < 2) m_two->setChecked(false);
}

void ReplayTuningPanel::setRecording(std::shared_ptr<const core::Recording> rec,
                                     const std::string& protocol) {
  cancel();
  m_rec = std::move(rec);
  m_protocol = protocol;
  setSelection(0, 0);
  const bool broad =
      m_rec && m_rec->ref_q_ES.size() == m_rec->n() && m_rec->movement.size() == m_rec->n();
  m_metric->setCurrentIndex(broad || protocol.empty() ? 0 : 1);
  m_status->setText(
      m_rec
          ? tr("Tunes on %1%2.")
                .arg(QFileInfo(QString::fromStdString(m_rec->source_path)).fileName(),
                     m_more.empty() ? QString()
                                    : tr(" and %n more", nullptr, static_cast<int>(m_more.size())))
          : QString());
}

void ReplayTuningPanel::setSelection(std::size_t first, std::size_t last) {
  m_selFirst = first;
  m_selLast = last;
  const bool have = m_rec && first < last && last <= m_rec->n();
  m_onSelection->setEnabled(have);
  m_onSelection->setText(have ? tr("selected range only (%n samples)", nullptr,
                                   static_cast<int>(last - first))
                              : tr("selected range only"));
}

void ReplayTuningPanel::setOnSelection(bool on) { m_onSelection->setChecked(on); }

bool ReplayTuningPanel::onSelection() const { return m_onSelection->isChecked(); }

std::pair<std::size_t, std::size_t> ReplayTuningPanel::tunedRange() const {
  const std::size_t n = m_rec ? m_rec->n() : 0;
  if (m_onSelection->isChecked() && m_selFirst < m_selLast && m_selLast <= n)
    return {m_selFirst, m_selLast};
  return {0, n};
}

void ReplayTuningPanel::addRecording(std::shared_ptr<const core::Recording> rec) {
  m_files->addItem(QFileInfo(QString::fromStdString(rec->source_path)).fileName());
  m_more.push_back(std::move(rec));
}

ce::TuneRequest ReplayTuningPanel::request() const {
  ce::TuneRequest r;
  r.filter = m_filter->currentText().toStdString();
  r.metric = m_metric->currentData().toString().toStdString();
  r.protocol = m_protocol;
  r.init = r.metric == "broad" ? core::filters::InitMode::BroadFirst
                               : core::filters::InitMode::Median100;
  for (int k = 0; k < (m_two->isChecked() ? 2 : 1); ++k) {
    ce::TuneAxis a;
    a.param = m_axis[k].param->currentText().toStdString();
    a.lo = m_axis[k].lo->value();
    a.hi = m_axis[k].hi->value();
    a.n = m_axis[k].n->value();
    a.log = m_axis[k].log->isChecked();
    r.axes.push_back(a);
  }
  return r;
}

void ReplayTuningPanel::setRequest(const ce::TuneRequest& r) {
  m_filter->setCurrentText(QString::fromStdString(r.filter));
  m_metric->setCurrentIndex(m_metric->findData(QString::fromStdString(r.metric)));
  m_two->setChecked(r.axes.size() > 1);
  for (std::size_t k = 0; k < r.axes.size() && k < 2; ++k) {
    AxisRow& a = m_axis[k];
    a.param->setCurrentText(QString::fromStdString(r.axes[k].param));
    a.lo->setValue(r.axes[k].lo);
    a.hi->setValue(r.axes[k].hi);
    a.n->setValue(r.axes[k].n);
    a.log->setChecked(r.axes[k].log);
  }
}

QString ReplayTuningPanel::statusText() const { return m_status->text(); }

void ReplayTuningPanel::cancel() {
  m_cancel->store(true);
  joinWorker();
  if (m_running) m_status->setText(tr("Cancelled."));
  m_running = false;
  m_run->setEnabled(true);
  m_cancelButton->setEnabled(false);
}

void ReplayTuningPanel::run() {
  cancel();
  if (!m_rec) {
    m_status->setText(tr("Open a recording first."));
    return;
  }
  const ce::TuneRequest req = request();
  if (auto ok = ce::checkTuneRequest(req); !ok) {
    m_status->setText(QString::fromStdString(ok.error().message));
    return;
  }
  std::vector<core::Recording> inputs;
  const auto [first, last] = tunedRange();
  if (first == 0 && last == m_rec->n())
    inputs.push_back(*m_rec);
  else
    inputs.push_back(m_rec->slice(first, last));
  for (const auto& r : m_more) inputs.push_back(*r);
  m_cancel = std::make_shared<std::atomic<bool>>(false);
  m_running = true;
  m_run->setEnabled(false);
  m_cancelButton->setEnabled(true);
  m_use->setEnabled(false);
  m_progress->setValue(0);
  m_status->setText(
      tr("Running %1 grid points on %n recording(s)…", nullptr, static_cast<int>(inputs.size()))
          .arg(req.axes.size() == 2 ? req.axes[0].n * req.axes[1].n : req.axes[0].n));
  const std::uint64_t id = ++m_runId;
  QPointer<ReplayTuningPanel> self(this);
  m_worker = std::thread([self, id, req, inputs = std::move(inputs), cancelFlag = m_cancel] {
    const auto progress = [self, cancelFlag](std::size_t done, std::size_t total) {
      const int v = total ? static_cast<int>(1000 * done / total) : 0;
      QMetaObject::invokeMethod(
          self.data(),
          [self, v] {
            if (self) self->m_progress->setValue(v);
          },
          Qt::QueuedConnection);
      return !cancelFlag->load();
    };
    auto result = std::make_shared<core::Result<ce::TuneResult>>(
        ce::tuneFilter(req, inputs, progress, cancelFlag.get()));
    QMetaObject::invokeMethod(
        self.data(),
        [self, id, result] {
          if (!self || id != self->m_runId) return;
          self->joinWorker();
          self->m_running = false;
          self->m_run->setEnabled(true);
          self->m_cancelButton->setEnabled(false);
          if (!*result) {
            self->m_status->setText(QString::fromStdString(result->error().message));
            emit self->finished(false);
            return;
          }
          self->m_result = std::move(**result);
          self->showResult();
          emit self->finished(true);
        },
        Qt::QueuedConnection);
  });
}

void ReplayTuningPanel::showResult() {
  m_plot->clearPlottables();
  m_plot->clearItems();
  if (m_plot->plotLayout()->elementCount() > 1) {
    // The colour scale of an earlier heat map.
    for (int i = m_plot->plotLayout()->elementCount() - 1; i > 0; --i)
      if (auto* el = m_plot->plotLayout()->elementAt(i)) m_plot->plotLayout()->remove(el);
    m_plot->plotLayout()->simplify();
  }
  if (!m_result || m_result->grid.empty()) return;
  const ce::TuneResult& r = *m_result;
  const ce::TunePoint& best = r.grid[r.best];
  QString bestText;
  for (const auto& [k, v] : best.params)
    bestText += QStringLiteral("%1 = %2  ").arg(QString::fromStdString(k)).arg(v, 0, 'g', 4);
  m_status->setText(tr("Best: %1→ mean RMSE %2°").arg(bestText).arg(best.mean_rmse_deg, 0, 'f', 3));
  m_use->setEnabled(true);
  const auto logAxis = [](QCPAxis* ax, bool log) {
    ax->setScaleType(log ? QCPAxis::stLogarithmic : QCPAxis::stLinear);
    if (log)
      ax->setTicker(QSharedPointer<QCPAxisTickerLog>(new QCPAxisTickerLog));
    else
      ax->setTicker(QSharedPointer<QCPAxisTicker>(new QCPAxisTicker));
  };
  const ce::TuneAxis& a0 = r.axes[0];
  m_plot->xAxis->setLabel(QString::fromStdString(a0.param));
  logAxis(m_plot->xAxis, a0.log);
  if (r.axes.size() == 1) {
    QVector<double> x, y;
    for (const auto& p : r.grid) {
      x << p.params.at(a0.param);
      y << p.mean_rmse_deg;
    }
    auto* g = m_plot->addGraph();
    g->setData(x, y, true);
    g->setPen(QPen(QColor(30, 90, 180), 1.5));
    g->setScatterStyle(QCPScatterStyle(QCPScatterStyle::ssCircle, 5));
    auto* opt = m_plot->addGraph();
    opt->setData({best.params.at(a0.param)}, {best.mean_rmse_deg});
    opt->setLineStyle(QCPGraph::lsNone);
    opt->setScatterStyle(QCPScatterStyle(QCPScatterStyle::ssStar, QColor(220, 40, 40), 14));
    m_plot->yAxis->setLabel(tr("mean RMSE (°)"));
    logAxis(m_plot->yAxis, false);
    m_plot->rescaleAxes();
    m_plot->xAxis->scaleRange(1.08, m_plot->xAxis->range().center());
    m_plot->yAxis->scaleRange(1.15, m_plot->yAxis->range().center());
  } else {
    const ce::TuneAxis& a1 = r.axes[1];
    // A colour map has cells of equal size in its coordinates: log axes are drawn as log10.
    const auto coord = [](const ce::TuneAxis& a, double v) { return a.log ? std::log10(v) : v; };
    const auto axisLabel = [](const ce::TuneAxis& a) {
      return a.log ? QStringLiteral("log10 %1").arg(QString::fromStdString(a.param))
                   : QString::fromStdString(a.param);
    };
    logAxis(m_plot->xAxis, false);
    logAxis(m_plot->yAxis, false);
    m_plot->xAxis->setLabel(axisLabel(a0));
    m_plot->yAxis->setLabel(axisLabel(a1));
    const auto v0 = a0.values(), v1 = a1.values();
    auto* map = new QCPColorMap(m_plot->xAxis, m_plot->yAxis);
    map->data()->setSize(a0.n, a1.n);
    map->data()->setRange(QCPRange(coord(a0, v0.front()), coord(a0, v0.back())),
                          QCPRange(coord(a1, v1.front()), coord(a1, v1.back())));
    for (int i = 0; i < a0.n; ++i)
      for (int j = 0; j < a1.n; ++j)
        map->data()->setCell(i, j, r.grid[static_cast<std::size_t>(i * a1.n + j)].mean_rmse_deg);
    auto* scale = new QCPColorScale(m_plot);
    m_plot->plotLayout()->addElement(0, 1, scale);
    scale->setLabel(tr("mean RMSE (°)"));
    map->setColorScale(scale);
    map->setGradient(QCPColorGradient::gpThermal);
    map->rescaleDataRange();
    auto* opt = m_plot->addGraph();
    opt->setData({coord(a0, best.params.at(a0.param))}, {coord(a1, best.params.at(a1.param))});
    opt->setLineStyle(QCPGraph::lsNone);
    opt->setScatterStyle(
        QCPScatterStyle(QCPScatterStyle::ssStar, QPen(Qt::white, 2), QBrush(Qt::white), 16));
    m_plot->rescaleAxes();
  }
  auto* label = new QCPItemText(m_plot);
  label->position->setType(QCPItemPosition::ptAxisRectRatio);
  label->position->setCoords(0.98, 0.04);
  label->setPositionAlignment(Qt::AlignTop | Qt::AlignRight);
  label->setText(tr("optimum: %1(%2°)").arg(bestText).arg(best.mean_rmse_deg, 0, 'f', 3));
  label->setBrush(QColor(255, 255, 255, 210));
  label->setPadding(QMargins(4, 2, 4, 2));
  m_plot->replot();
}

}  // namespace gimballab::ui
