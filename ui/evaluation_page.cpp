#include "ui/evaluation_page.hpp"
#include "ui/app_settings.hpp"

#include <qcustomplot.h>
#include <QApplication>
#include <QClipboard>
#include <QComboBox>
#include <QFileDialog>
#include <QFileInfo>
#include <QFormLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QKeySequence>
#include <QLabel>
#include <QLineEdit>
#include <QMessageBox>
#include <QPointer>
#include <QProgressBar>
#include <QPushButton>
#include <QShortcut>
#include <QSplitter>
#include <QTabWidget>
#include <QTableWidget>
#include <QThread>
#include <QTimer>
#include <QTreeWidget>
#include <QVBoxLayout>
#include <cmath>
#include <limits>

#include "core/calibration/calibration_info.hpp"
#include "core/evaluation/evaluation_tables.hpp"
#include "core/filters/filter_registry.hpp"
#include "core/io/recording_loader.hpp"
#include "core/protocols/protocol_simulator.hpp"
#include "ui/recording_loader_service.hpp"
#include "ui/report_charts.hpp"
#include "ui/report_export.hpp"
#include "ui/theme.hpp"
#include "widgets/time_series_plot.hpp"

namespace gimballab::ui {

namespace ev = core::evaluation;

namespace {
/// The page's remembered choices (settings::pageValue).
const QString kPage = QStringLiteral("evaluation");
QString filterKey(const QString& filter, const QString& what) {
  return QStringLiteral("filters/%1/%2").arg(filter, what);
}

/// An error message in the theme's error colour.
QString errorHtml(const QString& text) {
  return QStringLiteral("<span style='color:%1'>%2</span>")
      .arg(Theme::instance()->statusColour(Theme::Status::Error).name(), text.toHtmlEscaped());
}

/// The bootstrap intervals at the level chosen on `page` (its "ciLevel" box), or none.
std::optional<ev::EvaluationIntervals> intervalsFor(const QWidget* page, const ev::EvaluationResult& r) {
  const auto* box = page->findChild<QComboBox*>(QStringLiteral("ciLevel"));
  const double level = box ? box->currentData().toDouble() : 0.0;
  if (!(level > 0.0)) return std::nullopt;
  ev::BootstrapParams p;
  p.level_pct = level;
  auto ci = ev::bootstrapEvaluation(r, p);
  if (!ci) return std::nullopt;
  return std::move(*ci);
}

/// An empty step chart; plotStepErrors (the report's chart) fills it after a run.
QCustomPlot* stepPlot(const QString& name, QWidget* parent) {
  auto* p = new QCustomPlot(parent);
  p->setObjectName(name);
  p->setInteractions(QCP::iRangeDrag | QCP::iRangeZoom);
  p->setMinimumHeight(220);
  return p;
}

QTableWidgetItem* cell(const QString& text, bool number = false) {
  auto* it = new QTableWidgetItem(text);
  it->setFlags(it->flags() & ~Qt::ItemIsEditable);
  if (number) it->setTextAlignment(Qt::AlignRight | Qt::AlignVCenter);
  return it;
}
}  // namespace

EvaluationPage::EvaluationPage(QWidget* parent) : QWidget(parent) {
  m_loader = new RecordingLoaderService(this);  // asks with CalibrationUnitsDialog by default
  // --- inputs -------------------------------------------------------------------------
  m_protocol = new QComboBox(this);
  for (auto& p : core::protocols::loadAllProtocols())
    if (p.purpose != "calibration") {
      m_protocol->addItem(QStringLiteral("%1 — %2").arg(QString::fromStdString(p.name), QString::fromStdString(p.title)),
                          QString::fromStdString(p.name));
      m_protocols.push_back(std::move(p));
    }
  m_inputTable = new QTableWidget(0, 3, this);
  m_inputTable->setHorizontalHeaderLabels({tr("Recording"), tr("Sensor"), tr("Rep.")});
  m_inputTable->horizontalHeader()->setSectionResizeMode(0, QHeaderView::Stretch);
  m_inputTable->verticalHeader()->hide();
  m_inputTable->setSelectionBehavior(QAbstractItemView::SelectRows);
  connect(m_inputTable, &QTableWidget::itemChanged, this, [this](QTableWidgetItem* it) {
    if (it->column() == 1 && it->row() < static_cast<int>(m_inputs.size())) {
      m_inputs[static_cast<std::size_t>(it->row())].sensor = it->text();
      refreshInputTable();
    }
  });
  auto* addButton = new QPushButton(tr("Add recordings…"), this);
  auto* simulate = new QPushButton(tr("Simulate 2 × 5"), this);
  simulate->setToolTip(tr("Replace the list by five simulated repetitions of two sensors with typical errors"));
  auto* remove = new QPushButton(tr("Remove"), this);
  connect(addButton, &QPushButton::clicked, this, [this] {
    const QStringList files = settings::openFileNames(this, QStringLiteral("evaluation-page-add-recordings"), tr("Add recordings"), tr("Recordings (*.bin *.csv *.hdf5 *.gimbal);;All files (*)"));
    addFiles(files);
  });
  connect(simulate, &QPushButton::clicked, this, [this] { addSimulated(2, 5); });
  connect(remove, &QPushButton::clicked, this, [this] {
    const int row = m_inputTable->currentRow();
    if (row >= 0 && row < static_cast<int>(m_inputs.size())) m_inputs.erase(m_inputs.begin() + row);
    refreshInputTable();
  });
  m_calPath = new QLineEdit(this);
  m_calPath->setObjectName(QStringLiteral("calibrationPath"));
  m_calPath->setPlaceholderText(tr("none (recordings in m/s², rad/s)"));
  auto* calBrowse = new QPushButton(tr("…"), this);
  calBrowse->setFixedWidth(32);
  connect(calBrowse, &QPushButton::clicked, this, [this] {
    const QString f = settings::openFileName(this, QStringLiteral("evaluation-page-calibration"), tr("Calibration"), tr("Calibration (*.json)"));
    if (!f.isEmpty()) m_calPath->setText(f);
  });
  m_filters = new QTreeWidget(this);
  m_filters->setHeaderLabels({tr("Filter / parameter"), tr("Value"), tr("Unit")});
  m_filters->header()->setSectionResizeMode(0, QHeaderView::ResizeToContents);
  m_filters->setMinimumHeight(180);
  buildFilterTree();
  m_sections = new QComboBox(this);
  m_sections->addItem(tr("rest detection (gyro + acc)"), QStringLiteral("rest"));
  m_sections->addItem(tr("thesis (peaks of dw/dt)"), QStringLiteral("thesis"));
  m_aggregation = new QComboBox(this);
  m_aggregation->addItem(tr("RMSE per step over repetitions"), QStringLiteral("steps"));
  m_aggregation->addItem(tr("RMSE per repetition over steps"), QStringLiteral("repetitions"));
  m_runButton = new QPushButton(tr("Evaluate"), this);
  m_runButton->setDefault(true);
  m_cancelButton = new QPushButton(tr("Cancel"), this);
  m_cancelButton->setEnabled(false);
  m_progress = new QProgressBar(this);
  m_progress->setRange(0, 1000);
  m_progress->setValue(0);
  m_status = new QLabel(this);
  m_status->setWordWrap(true);
  connect(m_runButton, &QPushButton::clicked, this, &EvaluationPage::run);
  connect(m_cancelButton, &QPushButton::clicked, this, &EvaluationPage::cancel);
  for (QComboBox* c : {m_sections, m_aggregation}) connect(c, &QComboBox::currentIndexChanged, this, &EvaluationPage::scheduleRerun);
  // Bootstrap intervals of the RMSEs (core/evaluation/bootstrap.hpp): shown and exported with
  // the table; changing the level redraws the table without re-running the filters.
  auto* ciLevel = new QComboBox(this);
  ciLevel->setObjectName(QStringLiteral("ciLevel"));
  ciLevel->addItem(tr("none"), 0.0);
  ciLevel->addItem(tr("90 % bootstrap CI"), 90.0);
  ciLevel->addItem(tr("95 % bootstrap CI"), 95.0);
  ciLevel->addItem(tr("99 % bootstrap CI"), 99.0);
  ciLevel->setToolTip(tr("Bias-corrected expanded percentile bootstrap over the repetitions (2000 resamples, "
                         "seed 1) for every RMSE, and the paired comparison of the filters; a nominal 95 % "
                         "interval contains the long-run RMSE in about 93 to 96 % of cases from 5 or 20 "
                         "repetitions (less for strongly skewed errors)."));
  connect(ciLevel, &QComboBox::currentIndexChanged, this, [this] {
    if (m_result && !m_running) showResult();
  });

  auto* left = new QWidget(this);
  auto* ll = new QVBoxLayout(left);
  auto* form = new QFormLayout;
  form->addRow(tr("Protocol"), m_protocol);
  auto* calRow = new QHBoxLayout;
  calRow->addWidget(m_calPath, 1);
  calRow->addWidget(calBrowse);
  form->addRow(tr("Calibration"), calRow);
  form->addRow(tr("Static sections"), m_sections);
  form->addRow(tr("Table"), m_aggregation);
  form->addRow(tr("Uncertainty"), ciLevel);
  ll->addLayout(form);
  auto* recBox = new QGroupBox(tr("Recordings (repetitions)"), left);
  auto* rl = new QVBoxLayout(recBox);
  rl->addWidget(m_inputTable);
  auto* recButtons = new QHBoxLayout;
  recButtons->addWidget(addButton);
  recButtons->addWidget(simulate);
  recButtons->addWidget(remove);
  rl->addLayout(recButtons);
  ll->addWidget(recBox, 2);
  auto* filterBox = new QGroupBox(tr("Filters"), left);
  auto* fl = new QVBoxLayout(filterBox);
  fl->addWidget(m_filters);
  ll->addWidget(filterBox, 2);
  auto* runRow = new QHBoxLayout;
  runRow->addWidget(m_runButton);
  runRow->addWidget(m_cancelButton);
  runRow->addWidget(m_progress, 1);
  ll->addLayout(runRow);
  ll->addWidget(m_status);
  left->setMinimumWidth(380);
  left->setMaximumWidth(520);

  // --- results ------------------------------------------------------------------------
  m_table = new QTableWidget(0, 0, this);
  m_table->verticalHeader()->hide();
  m_table->horizontalHeader()->setSectionResizeMode(QHeaderView::ResizeToContents);
  m_table->setSelectionMode(QAbstractItemView::ContiguousSelection);
  m_tableNote = new QLabel(this);
  m_tableNote->setWordWrap(true);
  auto* copy = new QPushButton(tr("Copy table"), this);
  auto* exportButton = new QPushButton(tr("Export CSV…"), this);
  connect(copy, &QPushButton::clicked, this, [this] { QApplication::clipboard()->setText(tableText()); });
  auto* copyShortcut = new QShortcut(QKeySequence::Copy, m_table);
  connect(copyShortcut, &QShortcut::activated, this, [this] { QApplication::clipboard()->setText(tableText()); });
  connect(exportButton, &QPushButton::clicked, this, [this] {
    const QString dir = settings::existingFolder(this, QStringLiteral("evaluation-page-export-evaluation-to-folder"), tr("Export evaluation to folder"));
    if (dir.isEmpty()) return;
    const QString err = exportCsv(dir);
    if (!err.isEmpty()) QMessageBox::warning(this, tr("Export failed"), err);
  });
  auto* tablePage = new QWidget(this);
  auto* tl = new QVBoxLayout(tablePage);
  tl->addWidget(m_tableNote);
  tl->addWidget(m_table, 1);
  auto* tableButtons = new QHBoxLayout;
  tableButtons->addStretch(1);
  tableButtons->addWidget(copy);
  tableButtons->addWidget(exportButton);
  auto* reportButton = new QPushButton(tr("Export report…"), this);
  reportButton->setToolTip(tr("PDF report of this evaluation: its table and the error per step"));
  connect(reportButton, &QPushButton::clicked, this, [this] {
    if (!m_result) {
      QMessageBox::information(this, tr("Export report"), tr("Run an evaluation first."));
      return;
    }
    // The report shows the intervals chosen on the page, as the CLI's report of `evaluate --ci`.
    ReportInputs inputs = evaluationReportInputs(*m_result, "evaluation " + m_result->protocol);
    if (const auto ci = intervalsFor(this, *m_result); ci && !inputs.evaluations.empty())
      ev::addIntervalsToSummary(inputs.evaluations.front().summary, *ci);
    exportReportDialog(this, inputs);
  });
  tableButtons->addWidget(reportButton);
  tl->addLayout(tableButtons);
  m_rollPlot = stepPlot(QStringLiteral("rollSteps"), this);
  m_pitchPlot = stepPlot(QStringLiteral("pitchSteps"), this);
  auto* stepsPage = new QWidget(this);
  auto* sp = new QVBoxLayout(stepsPage);
  sp->addWidget(m_rollPlot);
  sp->addWidget(m_pitchPlot);
  m_sectionInput = new QComboBox(this);
  m_sectionPlot = new widgets::TimeSeriesPlot(tr("Gyroscope with the static sections used"), tr("gyr (°/s)"), this);
  connect(m_sectionInput, &QComboBox::currentIndexChanged, this, [this](int i) { showSections(i); });
  auto* sectionsPage = new QWidget(this);
  auto* secl = new QVBoxLayout(sectionsPage);
  secl->addWidget(m_sectionInput);
  secl->addWidget(m_sectionPlot, 1);
  auto* results = new QTabWidget(this);
  results->addTab(tablePage, tr("Table"));
  results->addTab(stepsPage, tr("Per-step errors"));
  results->addTab(sectionsPage, tr("Static sections"));

  auto* layout = new QHBoxLayout(this);
  layout->addWidget(left);
  layout->addWidget(results, 1);

  m_rerun = new QTimer(this);
  m_rerun->setSingleShot(true);
  m_rerun->setInterval(400);
  connect(m_rerun, &QTimer::timeout, this, [this] {
    if (m_result && !m_running) run();
  });
  m_status->setText(tr("Add recordings (or simulate some), choose the filters, then Evaluate."));

  // The choices of the last run of the app, then every change remembered.
  restoreChoices();
  connect(m_protocol, &QComboBox::currentIndexChanged, this,
          [this] { settings::setPageValue(kPage, QStringLiteral("protocol"), m_protocol->currentData()); });
  connect(m_calPath, &QLineEdit::textChanged, this,
          [](const QString& path) { settings::setPageValue(kPage, QStringLiteral("calibration"), path.trimmed()); });
  for (auto [box, key] : {std::pair{m_sections, QStringLiteral("sections")},
                          std::pair{m_aggregation, QStringLiteral("aggregation")},
                          std::pair{ciLevel, QStringLiteral("ciLevel")}})
    connect(box, &QComboBox::currentIndexChanged, this,
            [box, key] { settings::setPageValue(kPage, key, box->currentData()); });
  connect(m_filters, &QTreeWidget::itemChanged, this, [](QTreeWidgetItem* it, int) {
    if (!it->parent()) {
      settings::setPageValue(kPage, filterKey(it->data(0, Qt::UserRole).toString(), QStringLiteral("enabled")),
                             it->checkState(0) == Qt::Checked);
      return;
    }
    bool ok = false;
    const double v = it->text(1).toDouble(&ok);
    if (ok && std::isfinite(v))
      settings::setPageValue(kPage,
                             filterKey(it->parent()->data(0, Qt::UserRole).toString(), it->data(0, Qt::UserRole).toString()),
                             v);
  });
}

void EvaluationPage::restoreChoices() {
  const QSignalBlocker blockFilters(m_filters);
  if (const QVariant p = settings::pageValue(kPage, QStringLiteral("protocol")); p.isValid()) setProtocol(p.toString());
  // A calibration file that has gone since is not brought back.
  if (const QString cal = settings::pageValue(kPage, QStringLiteral("calibration")).toString();
      !cal.isEmpty() && QFileInfo(cal).isFile())
    m_calPath->setText(cal);
  auto* ciLevel = findChild<QComboBox*>(QStringLiteral("ciLevel"));
  for (auto [box, key] : {std::pair{m_sections, QStringLiteral("sections")},
                          std::pair{m_aggregation, QStringLiteral("aggregation")},
                          std::pair{ciLevel, QStringLiteral("ciLevel")}}) {
    const QVariant v = settings::pageValue(kPage, key);
    if (!v.isValid() || !box) continue;
    // Stored as the item's data (a name or a level); a value no item has is ignored.
    for (int i = 0; i < box->count(); ++i)
      if (box->itemData(i).toString() == v.toString()) box->setCurrentIndex(i);
  }
  for (int i = 0; i < m_filters->topLevelItemCount(); ++i) {
    QTreeWidgetItem* it = m_filters->topLevelItem(i);
    const QString name = it->data(0, Qt::UserRole).toString();
    if (const QVariant on = settings::pageValue(kPage, filterKey(name, QStringLiteral("enabled"))); on.isValid())
      it->setCheckState(0, on.toBool() ? Qt::Checked : Qt::Unchecked);
    const auto* info = core::filters::findFilter(name.toStdString());
    for (int c = 0; c < it->childCount(); ++c) {
      QTreeWidgetItem* child = it->child(c);
      const QString param = child->data(0, Qt::UserRole).toString();
      bool ok = false;
      const double v = settings::pageValue(kPage, filterKey(name, param)).toDouble(&ok);
      if (!ok || !std::isfinite(v)) continue;
      // Only values inside the parameter's sensible range come back.
      bool inRange = true;
      if (info)
        for (const auto& p : info->params)
          if (p.name == param.toStdString()) inRange = v >= p.min_value && v <= p.max_value;
      if (inRange) child->setText(1, QString::number(v, 'g', 10));
    }
  }
}

void EvaluationPage::buildFilterTree() {
  m_filters->clear();
  for (const auto& f : core::filters::listFilters()) {
    auto* item = new QTreeWidgetItem(m_filters, {QString::fromStdString(f.name), QString(), QString()});
    item->setToolTip(0, QString::fromStdString(f.description));
    const bool thesis = f.name == "gyro" || f.name == "madgwick" || f.name == "mahony";
    item->setCheckState(0, thesis ? Qt::Checked : Qt::Unchecked);
    item->setData(0, Qt::UserRole, QString::fromStdString(f.name));
    for (const auto& p : f.params) {
      auto* child = new QTreeWidgetItem(item, {QString::fromStdString(p.name), QString::number(p.default_value, 'g', 8),
                                               QString::fromStdString(p.unit)});
      child->setFlags(child->flags() | Qt::ItemIsEditable);
      child->setToolTip(0, QString::fromStdString(p.description));
      child->setData(0, Qt::UserRole, QString::fromStdString(p.name));
    }
  }
  connect(m_filters, &QTreeWidget::itemChanged, this, [this](QTreeWidgetItem*, int) { scheduleRerun(); });
}

void EvaluationPage::scheduleRerun() {
  if (m_result) m_rerun->start();
}

bool EvaluationPage::setProtocol(const QString& name) {
  const int i = m_protocol->findData(name);
  if (i < 0) return false;
  m_protocol->setCurrentIndex(i);
  return true;
}

void EvaluationPage::setFilterEnabled(const QString& filter, bool on) {
  for (int i = 0; i < m_filters->topLevelItemCount(); ++i) {
    auto* it = m_filters->topLevelItem(i);
    if (it->data(0, Qt::UserRole).toString() == filter) it->setCheckState(0, on ? Qt::Checked : Qt::Unchecked);
  }
}

void EvaluationPage::setFilterParam(const QString& filter, const QString& param, double value) {
  for (int i = 0; i < m_filters->topLevelItemCount(); ++i) {
    auto* it = m_filters->topLevelItem(i);
    if (it->data(0, Qt::UserRole).toString() != filter) continue;
    for (int c = 0; c < it->childCount(); ++c)
      if (it->child(c)->data(0, Qt::UserRole).toString() == param) it->child(c)->setText(1, QString::number(value, 'g', 10));
  }
}

QString EvaluationPage::protocolName() const { return m_protocol->currentData().toString(); }

bool EvaluationPage::filterEnabled(const QString& filter) const {
  for (int i = 0; i < m_filters->topLevelItemCount(); ++i) {
    const auto* it = m_filters->topLevelItem(i);
    if (it->data(0, Qt::UserRole).toString() == filter) return it->checkState(0) == Qt::Checked;
  }
  return false;
}

double EvaluationPage::filterParam(const QString& filter, const QString& param) const {
  for (int i = 0; i < m_filters->topLevelItemCount(); ++i) {
    const auto* it = m_filters->topLevelItem(i);
    if (it->data(0, Qt::UserRole).toString() != filter) continue;
    for (int c = 0; c < it->childCount(); ++c)
      if (it->child(c)->data(0, Qt::UserRole).toString() == param) {
        bool ok = false;
        const double v = it->child(c)->text(1).toDouble(&ok);
        return ok ? v : std::numeric_limits<double>::quiet_NaN();
      }
  }
  return std::numeric_limits<double>::quiet_NaN();
}

void EvaluationPage::addRecording(std::shared_ptr<const core::Recording> rec, const QString& sensor) {
  QString label = sensor;
  if (label.isEmpty()) label = rec->sensor_id.empty() ? QFileInfo(QString::fromStdString(rec->source_path)).baseName()
                                                      : QString::fromStdString(rec->sensor_id);
  m_inputs.push_back({std::move(rec), label, 1});
  refreshInputTable();
}

void EvaluationPage::addFiles(const QStringList& files) {
  for (const QString& f : files)
    m_loader->load(f, {}, [this, f](core::Result<core::Recording> r) {
      if (!r) {
        if (!core::io::isCancelled(r.error()))
          QMessageBox::warning(this, tr("Cannot add recording"), QString::fromStdString(r.error().message));
        emit fileAdded(f, false);
        return;
      }
      addRecording(std::make_shared<const core::Recording>(std::move(*r)));
      m_status->setText(tr("Added %1 (%n recording(s) in the list).", "", recordingCount()).arg(QFileInfo(f).fileName()));
      emit fileAdded(f, true);
    });
}

void EvaluationPage::addSimulated(int sensors, int repetitions) {
  const int pi = m_protocol->currentIndex();
  if (pi < 0) return;
  const auto& protocol = m_protocols[static_cast<std::size_t>(pi)];
  m_inputs.clear();
  for (int s = 0; s < sensors; ++s)
    for (int r = 0; r < repetitions; ++r) {
      core::gimbal::SimulationParams params;
      params.imu = core::gimbal::ImuErrors::typical(static_cast<uint64_t>(100 + s));
      // A calibrated sensor: what is left is noise, quantisation and small residuals.
      params.imu.K_a.setIdentity();
      params.imu.R_a.setIdentity();
      params.imu.K_g.setIdentity();
      params.imu.R_g.setIdentity();
      params.imu.b_a.setZero();
      params.imu.b_g *= 0.05;
      params.seed = static_cast<uint64_t>(1000 * (s + 1) + r);
      params.sensor_id = "sim-sensor-" + std::to_string(s + 1);
      auto sim = core::protocols::simulateProtocol(protocol, params);
      sim.recording.source_path = protocol.name + "-s" + std::to_string(s + 1) + "-r" + std::to_string(r + 1);
      m_inputs.push_back({std::make_shared<const core::Recording>(std::move(sim.recording)),
                          QStringLiteral("Sensor %1").arg(s + 1), r + 1});
    }
  refreshInputTable();
  m_status->setText(tr("%1 simulated recordings of %2 (calibrated sensors: noise, quantisation and a small gyro bias "
                       "remain).").arg(m_inputs.size()).arg(QString::fromStdString(protocol.name)));
}

void EvaluationPage::refreshInputTable() {
  // Repetitions count per sensor in list order.
  std::map<QString, int> count;
  for (auto& in : m_inputs) in.repetition = ++count[in.sensor];
  const QSignalBlocker block(m_inputTable);
  m_inputTable->setRowCount(static_cast<int>(m_inputs.size()));
  for (int i = 0; i < static_cast<int>(m_inputs.size()); ++i) {
    const auto& in = m_inputs[static_cast<std::size_t>(i)];
    m_inputTable->setItem(i, 0, cell(QFileInfo(QString::fromStdString(in.rec->source_path)).fileName()));
    auto* s = new QTableWidgetItem(in.sensor);
    m_inputTable->setItem(i, 1, s);
    m_inputTable->setItem(i, 2, cell(QString::number(in.repetition), true));
  }
}

ev::EvaluationOptions EvaluationPage::currentOptions(QString* error) const {
  ev::EvaluationOptions o;
  o.filters.clear();
  for (int i = 0; i < m_filters->topLevelItemCount(); ++i) {
    auto* it = m_filters->topLevelItem(i);
    if (it->checkState(0) != Qt::Checked) continue;
    ev::FilterSpec spec;
    spec.name = it->data(0, Qt::UserRole).toString().toStdString();
    const auto* info = core::filters::findFilter(spec.name);
    for (int c = 0; c < it->childCount(); ++c) {
      bool ok = false;
      const double v = it->child(c)->text(1).toDouble(&ok);
      const std::string pname = it->child(c)->data(0, Qt::UserRole).toString().toStdString();
      if (!ok) {
        *error = tr("%1: parameter %2 is not a number").arg(QString::fromStdString(spec.name), QString::fromStdString(pname));
        return o;
      }
      double dflt = v;
      if (info)
        for (const auto& p : info->params)
          if (p.name == pname) dflt = p.default_value;
      if (v != dflt) spec.params[pname] = v;
    }
    o.filters.push_back(std::move(spec));
  }
  if (o.filters.empty()) *error = tr("choose at least one filter");
  o.sections = m_sections->currentData().toString() == QLatin1String("thesis") ? ev::SectionMethod::Thesis : ev::SectionMethod::Rest;
  o.aggregation = m_aggregation->currentData().toString() == QLatin1String("repetitions") ? ev::Aggregation::Repetitions
                                                                                           : ev::Aggregation::Steps;
  if (!m_calPath->text().trimmed().isEmpty()) {
    auto cal = core::calibration::readCalibrationFile(m_calPath->text().trimmed().toStdString());
    if (!cal) *error = QString::fromStdString(cal.error().message);
    else o.calibration = cal->info;
  }
  if (error->isEmpty()) {
    const auto problems = o.validate();
    if (!problems.empty()) *error = QString::fromStdString(problems.front());
  }
  return o;
}

void EvaluationPage::run() {
  if (m_running) return;
  if (m_inputs.empty()) {
    m_lastError = tr("no recordings: add some or simulate them first");
    m_status->setText(m_lastError);
    emit finished(false);
    return;
  }
  QString error;
  ev::EvaluationOptions options = currentOptions(&error);
  if (!error.isEmpty()) {
    m_lastError = error;
    m_status->setText(errorHtml(error));
    emit finished(false);
    return;
  }
  const auto& protocol = m_protocols[static_cast<std::size_t>(m_protocol->currentIndex())];
  auto inputs = std::make_shared<std::vector<ev::EvaluationInput>>();
  for (const auto& in : m_inputs) inputs->push_back({*in.rec, in.sensor.toStdString(), in.repetition});
  m_cancel = std::make_shared<std::atomic<bool>>(false);
  auto cancelFlag = m_cancel;
  QPointer<EvaluationPage> self(this);
  options.progress = [cancelFlag, self](double fraction, const std::string& stage) {
    const QString text = QString::fromStdString(stage);
    QMetaObject::invokeMethod(qApp, [self, fraction, text] {
      if (!self) return;
      self->m_progress->setValue(static_cast<int>(fraction * 1000));
      self->m_status->setText(text);
    });
    return !cancelFlag->load();
  };
  auto result = std::make_shared<core::Result<ev::EvaluationResult>>(core::fail("not run"));
  QThread* worker = QThread::create([=] { *result = ev::evaluate(*inputs, protocol, options); });
  m_running = true;
  m_runButton->setEnabled(false);
  m_cancelButton->setEnabled(true);
  m_progress->setValue(0);
  connect(worker, &QThread::finished, this, [this, worker, result, cancelFlag] {
    worker->deleteLater();
    m_running = false;
    m_runButton->setEnabled(true);
    m_cancelButton->setEnabled(false);
    if (cancelFlag->load()) {
      m_lastError = tr("cancelled");
      m_status->setText(tr("Evaluation cancelled."));
      emit finished(false);
      return;
    }
    if (!result->has_value()) {
      m_lastError = QString::fromStdString(result->error().message);
      m_status->setText(errorHtml(m_lastError));
      emit finished(false);
      return;
    }
    m_lastError.clear();
    m_result = std::move(**result);
    m_progress->setValue(1000);
    showResult();
    emit finished(true);
  });
  worker->start();
}

void EvaluationPage::cancel() {
  if (m_cancel) m_cancel->store(true);
}

void EvaluationPage::showResult() {
  const auto& r = *m_result;
  const auto& protocol =
      m_protocols[static_cast<std::size_t>(std::max(0, m_protocol->currentIndex()))];
  const std::optional<ev::EvaluationIntervals> ci = intervalsFor(this, r);
  if (ci)
    m_shown = protocol.name == r.protocol ? ev::evaluationTable(r, protocol, *ci) : ev::evaluationTable(r, *ci);
  else
    m_shown = protocol.name == r.protocol ? ev::evaluationTable(r, protocol) : ev::evaluationTable(r);
  if (ci)
    for (const auto& c : ci->comparisons)
      m_shown.notes.push_back(
          "Paired, " + c.sensor + ": " + c.filter_a + " - " + c.filter_b + " roll " +
          core::formatFixed(c.roll_diff_deg, 3) + " [" + core::formatFixed(c.roll.lo_deg, 3) + ", " +
          core::formatFixed(c.roll.hi_deg, 3) + "] deg, pitch " + core::formatFixed(c.pitch_diff_deg, 3) + " [" +
          core::formatFixed(c.pitch.lo_deg, 3) + ", " + core::formatFixed(c.pitch.hi_deg, 3) + "] deg");
  m_table->clear();
  m_table->setColumnCount(static_cast<int>(m_shown.headers.size()));
  QStringList headers;
  for (const auto& h : m_shown.headers) headers << QString::fromStdString(h);
  m_table->setHorizontalHeaderLabels(headers);
  m_table->setRowCount(static_cast<int>(m_shown.rows.size()));
  for (std::size_t i = 0; i < m_shown.rows.size(); ++i)
    for (std::size_t c = 0; c < m_shown.rows[i].size(); ++c)
      m_table->setItem(static_cast<int>(i), static_cast<int>(c),
                       cell(QString::fromStdString(m_shown.rows[i][c]), m_shown.isNumber(i, c)));
  QString note =
      QStringLiteral("<b>%1</b>").arg(QString::fromStdString(m_shown.title).toHtmlEscaped());
  for (const auto& n : m_shown.notes)
    note += QStringLiteral("<br>") + QString::fromStdString(n).toHtmlEscaped();
  m_tableNote->setText(note);
  // The report's chart (ui/report_charts), one for each axis.
  for (auto [plot, axis] : {std::pair{m_rollPlot, StepAxis::Roll}, std::pair{m_pitchPlot, StepAxis::Pitch}}) {
    plotStepErrors(plot, r, ChartStyle{}, axis);
    plot->replot();
  }
  {
    const QSignalBlocker block(m_sectionInput);
    m_sectionInput->clear();
    for (const auto& in : m_inputs)
      m_sectionInput->addItem(QStringLiteral("%1 · rep %2 · %3").arg(in.sensor).arg(in.repetition)
                                  .arg(QFileInfo(QString::fromStdString(in.rec->source_path)).fileName()));
  }
  showSections(0);
  m_status->setText(
      tr("Done: %1 recordings, %2 filters.").arg(m_inputs.size()).arg(r.filters.size()));
}

void EvaluationPage::showSections(int input) {
  if (!m_result || input < 0 || input >= static_cast<int>(m_inputs.size())) return;
  const auto& rec = *m_inputs[static_cast<std::size_t>(input)].rec;
  m_sectionPlot->setData(rec.t_s, rec.gyr_rad_s, rec.units.gyr == "rad/s" ? core::math::kDegPerRad : 1.0,
                         {"gyr_x", "gyr_y", "gyr_z"});
  m_sectionPlot->clearBands();
  for (const auto& s : m_result->sections) {
    if (s.input != static_cast<std::size_t>(input)) continue;
    for (std::size_t k = 0; k < s.ranges.size(); ++k) {
      const auto& range = s.ranges[k];
      if (range.end == 0 || range.end > rec.n()) continue;
      m_sectionPlot->addBand(rec.t_s[range.start], rec.t_s[range.end - 1], QString::number(k + 1), QColor(46, 134, 193));
    }
    break;  // thesis detector: the first filter's sections
  }
}

QString EvaluationPage::tableText() const { return QString::fromStdString(core::tsvText(m_shown)); }

QString EvaluationPage::exportCsv(const QString& dir) const {
  if (!m_result) return tr("nothing to export yet: run the evaluation first");
  std::vector<ev::InputLabel> labels;
  for (const auto& in : m_inputs)
    labels.push_back({in.rec->source_path, in.sensor.toStdString(), in.repetition});
  const std::optional<ev::EvaluationIntervals> ci = intervalsFor(this, *m_result);
  if (auto w = ci ? ev::writeEvaluationFolder(dir.toStdString(), *m_result, labels, *ci)
                  : ev::writeEvaluationFolder(dir.toStdString(), *m_result, labels);
      !w)
    return QString::fromStdString(w.error().message);
  return {};
}

}  // namespace gimballab::ui
