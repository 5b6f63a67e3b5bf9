#include "ui/calibration_page.hpp"
#include "ui/app_settings.hpp"

#include <QAction>
#include <QApplication>
#include <QCheckBox>
#include <QComboBox>
#include <QDateTimeEdit>
#include <QDir>
#include <QDoubleSpinBox>
#include <QFileDialog>
#include <QFileInfo>
#include <QFormLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QKeyEvent>
#include <QLabel>
#include <QLineEdit>
#include <QMessageBox>
#include <QPushButton>
#include <QSettings>
#include <QSplitter>
#include <QTabWidget>
#include <QTimeZone>
#include <QToolBar>
#include <QUndoStack>
#include <QVBoxLayout>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <qcustomplot.h>

#include "core/atomic_file.hpp"
#include "core/calibration/auto_sections.hpp"
#include "core/calibration/calibrate_recording.hpp"
#include "core/calibration/calibration_report.hpp"
#include "core/calibration/calibration_store.hpp"
#include "core/calibration/section_source.hpp"
#include "core/json_text.hpp"
#include "core/math/rotation.hpp"
#include "core/protocols/protocol.hpp"
#include "ui/calibration_display.hpp"
#include "ui/calibration_history_table.hpp"
#include "ui/calibration_results_view.hpp"
#include "ui/calibration_section_table.hpp"
#include "ui/recording_loader_service.hpp"
#include "ui/report_export.hpp"
#include "widgets/section_band_editor.hpp"
#include "widgets/time_series_plot.hpp"

namespace gimballab::ui {

namespace cal = core::calibration;
using cal::Grade;

/// One edit of the sections: the full section set and review marks before and after.
class SectionsCommand : public QUndoCommand {
 public:
  SectionsCommand(CalibrationPage* page, cal::FerrarisSections before, std::array<bool, 9> acc_before,
                  cal::FerrarisSections after, std::array<bool, 9> acc_after, const QString& text)
      : QUndoCommand(text), m_page(page), m_before(std::move(before)), m_after(std::move(after)),
        m_accBefore(acc_before), m_accAfter(acc_after) {}
  void redo() override { m_page->applySections(m_after, m_accAfter); }
  void undo() override { m_page->applySections(m_before, m_accBefore); }

 private:
  CalibrationPage* m_page;
  cal::FerrarisSections m_before, m_after;
  std::array<bool, 9> m_accBefore, m_accAfter;
};

CalibrationPage::CalibrationPage(QWidget* parent) : QWidget(parent) {
  m_bandOf.fill(-1);
  m_undo = new QUndoStack(this);
  m_loader = new RecordingLoaderService(this);  // asks with CalibrationUnitsDialog by default
  buildUi();
  refreshActions();
}

CalibrationPage::~CalibrationPage() {
  // The undo stack's commands call back into the page; drop them first.
  m_undo->clear();
}

void CalibrationPage::buildUi() {
  auto* bar = new QToolBar(this);
  bar->setToolButtonStyle(Qt::ToolButtonTextOnly);
  bar->addAction(tr("Open…"), this, [this] {
    const QString p = settings::openFileName(this, QStringLiteral("calibration-page-open-calibration-session"), tr("Open calibration session"), tr("Recordings (*.bin *.csv *.hdf5 *.h5 *.gimbal);;All files (*)"));
    if (!p.isEmpty()) openFile(p);
  });
  bar->addAction(tr("Load sections…"), this, [this] {
    const QString p = settings::openFileName(this, QStringLiteral("calibration-page-load-sections"), tr("Load sections"), tr("Section list (*.json)"));
    if (!p.isEmpty()) loadSectionsFile(p);
  });
  bar->addAction(tr("Save sections…"), this, [this] {
    const QString p = settings::saveFileName(this, QStringLiteral("calibration-page-save-sections"), tr("Save sections"), tr("Section list (*.json)"));
    if (!p.isEmpty()) saveSectionsFile(p);
  });
  bar->addSeparator();
  m_actAuto = bar->addAction(tr("Auto-detect sections"), this, [this] { autoDetect(); });
  m_actAuto->setToolTip(tr("Find the six positions and three turns from rest / motion and gravity (one undo step)"));
  m_actUndo = m_undo->createUndoAction(this, tr("Undo"));
  m_actUndo->setShortcut(QKeySequence::Undo);
  m_actUndo->setShortcutContext(Qt::WidgetWithChildrenShortcut);
  m_actRedo = m_undo->createRedoAction(this, tr("Redo"));
  m_actRedo->setShortcut(QKeySequence::Redo);
  m_actRedo->setShortcutContext(Qt::WidgetWithChildrenShortcut);
  addAction(m_actUndo);
  addAction(m_actRedo);
  bar->addAction(m_actUndo);
  bar->addAction(m_actRedo);
  bar->addSeparator();
  m_actCompute = bar->addAction(tr("Compute"), this, [this] { compute(); });
  m_actCompute->setShortcut(QKeySequence(Qt::CTRL | Qt::Key_Return));
  m_actCompute->setShortcutContext(Qt::WidgetWithChildrenShortcut);
  addAction(m_actCompute);
  m_actSave = bar->addAction(tr("Save to calibration store"), this, [this] { saveToStore(); });
  m_showCal = new QCheckBox(tr("Apply to recording (show calibrated data)"), this);
  connect(m_showCal, &QCheckBox::toggled, this, [this](bool on) {
    if (!showCalibrated(on) && on) {
      const QSignalBlocker block(m_showCal);
      m_showCal->setChecked(false);
    }
  });
  bar->addSeparator();
  bar->addWidget(m_showCal);

  m_title = new QLabel(this);
  m_title->setTextFormat(Qt::RichText);
  m_offerButton = new QPushButton(this);
  m_offerButton->setVisible(false);
  connect(m_offerButton, &QPushButton::clicked, this, [this] {
    if (m_offered && !m_rec) setRecording(m_offered);
  });
  auto* titleRow = new QHBoxLayout;
  titleRow->setContentsMargins(0, 0, 0, 0);
  titleRow->addWidget(m_title);
  titleRow->addWidget(m_offerButton);
  titleRow->addStretch(1);
  auto* reportButton = new QPushButton(tr("Export report…"), this);
  reportButton->setToolTip(tr("PDF report of the computed calibration: matrices, grades with their limits, the "
                              "recording with its sections and the calibration file"));
  connect(reportButton, &QPushButton::clicked, this, [this] {
    if (!m_result) {
      QMessageBox::information(this, tr("Export report"), tr("Compute a calibration first."));
      return;
    }
    cal::CalibrationOutcome outcome;
    outcome.result = *m_result;
    outcome.grades = m_grades;
    outcome.origin = cal::SectionOrigin::Given;
    const std::string name = m_rec && !m_rec->source_path.empty()
                                 ? QFileInfo(QString::fromStdString(m_rec->source_path)).completeBaseName().toStdString()
                                 : std::string("calibration");
    exportReportDialog(this, calibrationReportInputs(outcome, name, m_rec.get()));
  });
  titleRow->addWidget(reportButton);

  m_acc = new widgets::TimeSeriesPlot(tr("Accelerometer"), tr("acc"), this);
  m_gyr = new widgets::TimeSeriesPlot(tr("Gyroscope"), tr("gyr"), this);
  m_acc->linkTimeAxis(m_gyr);
  m_accBands = new widgets::SectionBandEditor(m_acc, this);
  m_gyrBands = new widgets::SectionBandEditor(m_gyr, this);
  for (auto* ed : {m_accBands, m_gyrBands}) {
    connect(ed, &widgets::SectionBandEditor::edgeMoving, this, &CalibrationPage::onEdgeMoving);
    connect(ed, &widgets::SectionBandEditor::edgeMoved, this, &CalibrationPage::onEdgeMoved);
    connect(ed, &widgets::SectionBandEditor::bandClicked, this, [this](int band) {
      if (band >= 0 && band < static_cast<int>(m_labelOf.size()))
        selectSection(m_labelOf[static_cast<std::size_t>(band)], false);
    });
    ed->plot()->plot()->installEventFilter(this);
    ed->plot()->plot()->setFocusPolicy(Qt::ClickFocus);
  }

  m_table = new CalibrationSectionTable(this);
  m_table->installEventFilter(this);
  connect(m_table, &CalibrationSectionTable::sectionChosen, this, [this](int index) {
    if (index != m_selected) selectSection(index);
  });
  connect(m_table, &CalibrationSectionTable::timeTyped, this, &CalibrationPage::onTimeTyped);
  connect(m_table, &CalibrationSectionTable::timeRejected, this, [this](const QString& text) {
    showMessage(tr("%1: not a time in seconds").arg(text), true);
    refreshTable();
  });

  auto* plots = new QWidget(this);
  auto* pl = new QVBoxLayout(plots);
  pl->setContentsMargins(0, 0, 0, 0);
  pl->addWidget(m_acc, 1);
  pl->addWidget(m_gyr, 1);
  auto* left = new QSplitter(Qt::Vertical, this);
  left->addWidget(plots);
  left->addWidget(m_table);
  left->setStretchFactor(0, 3);
  left->setStretchFactor(1, 2);

  // Settings of the computation and of the store.
  m_calType = new QComboBox(this);
  m_calType->addItem(tr("Ferraris (gimbal / cube)"), static_cast<int>(cal::CalType::Ferraris));
  m_calType->addItem(tr("Turntable"), static_cast<int>(cal::CalType::Turntable));
  m_expected = new QDoubleSpinBox(this);
  m_expected->setRange(-7200, 7200);
  m_expected->setDecimals(1);
  m_expected->setSuffix(tr(" °"));
  m_expected->setValue(-360.0);
  m_expected->setToolTip(tr("Angle of each turn; negative = clockwise seen from the tip of the axis pointing up (imucal)"));
  connect(m_calType, &QComboBox::currentIndexChanged, this, [this](int) {
    const bool turntable = m_calType->currentData().toInt() == static_cast<int>(cal::CalType::Turntable);
    if (turntable && std::abs(m_expected->value()) == 360.0) m_expected->setValue(2 * m_expected->value());
    if (!turntable && std::abs(m_expected->value()) == 720.0) m_expected->setValue(0.5 * m_expected->value());
  });
  m_gravity = new QDoubleSpinBox(this);
  m_gravity->setRange(9.7, 9.9);
  m_gravity->setDecimals(4);
  m_gravity->setSingleStep(0.001);
  m_gravity->setSuffix(tr(" m/s²"));
  m_gravity->setValue(core::math::kGravity_m_s2);
  m_sensor = new QLineEdit(this);
  m_sensor->setPlaceholderText(tr("e.g. 6f13 (letters and digits)"));
  connect(m_sensor, &QLineEdit::editingFinished, this, [this] { refreshHistory(); });
  m_calTime = new QDateTimeEdit(this);
  m_calTime->setTimeSpec(Qt::UTC);
  m_calTime->setDisplayFormat(QStringLiteral("yyyy-MM-dd HH:mm 'UTC'"));
  m_calTime->setDateTime(QDateTime::currentDateTimeUtc());
  m_store = new QLineEdit(this);
  QSettings settings;
  m_store->setText(settings.value(QStringLiteral("calibration/storeRoot"),
                                  QDir::home().filePath(QStringLiteral("GimbalLab/calibrations")))
                       .toString());
  connect(m_store, &QLineEdit::editingFinished, this, [this] { setStoreRoot(m_store->text()); });
  auto* browse = new QPushButton(tr("…"), this);
  browse->setFixedWidth(32);
  connect(browse, &QPushButton::clicked, this, [this] {
    const QString d = settings::existingFolder(this, QStringLiteral("calibration-page-calibration-store"), tr("Calibration store"));
    if (!d.isEmpty()) setStoreRoot(d);
  });
  auto* storeRow = new QHBoxLayout;
  storeRow->setContentsMargins(0, 0, 0, 0);
  storeRow->addWidget(m_store, 1);
  storeRow->addWidget(browse);
  auto* settingsBox = new QGroupBox(tr("Calibration"), this);
  auto* form = new QFormLayout(settingsBox);
  form->addRow(tr("Method"), m_calType);
  form->addRow(tr("Expected turn"), m_expected);
  form->addRow(tr("Gravity"), m_gravity);
  form->addRow(tr("Sensor"), m_sensor);
  form->addRow(tr("Time"), m_calTime);
  form->addRow(tr("Store"), storeRow);

  m_verdict = new QLabel(this);
  m_verdict->setTextFormat(Qt::RichText);
  m_verdict->setWordWrap(true);
  m_verdict->setMargin(6);
  m_results = new CalibrationResultsView(this);
  m_results->showHint(tr("Set or detect the nine sections, review them, then <b>Compute</b> (Ctrl+Enter)."));
  m_history = new CalibrationHistoryTable(this);
  m_sideTabs = new QTabWidget(this);
  m_sideTabs->addTab(m_results, tr("Result"));
  m_sideTabs->addTab(m_history, tr("Sensor history"));

  auto* right = new QWidget(this);
  auto* rl = new QVBoxLayout(right);
  rl->setContentsMargins(0, 0, 0, 0);
  rl->addWidget(settingsBox);
  rl->addWidget(m_verdict);
  rl->addWidget(m_sideTabs, 1);
  right->setMinimumWidth(430);

  auto* split = new QSplitter(Qt::Horizontal, this);
  split->addWidget(left);
  split->addWidget(right);
  split->setStretchFactor(0, 3);
  split->setStretchFactor(1, 2);

  m_status = new QLabel(this);
  m_status->setWordWrap(true);
  m_status->setTextInteractionFlags(Qt::TextSelectableByMouse);

  auto* layout = new QVBoxLayout(this);
  layout->setContentsMargins(4, 4, 4, 4);
  layout->addWidget(bar);
  layout->addLayout(titleRow);
  layout->addWidget(split, 1);
  layout->addWidget(m_status);
  connect(m_undo, &QUndoStack::indexChanged, this, [this] { refreshActions(); });
  refreshOffer();
}

// ---------------------------------------------------------------------------------------------
// Recording

void CalibrationPage::setRecording(std::shared_ptr<const core::Recording> rec) {
  m_undo->clear();
  m_rec = std::move(rec);
  m_calibrated.reset();
  m_result.reset();
  m_sections = {};
  m_accepted.fill(false);
  m_selected = -1;
  {
    const QSignalBlocker block(m_showCal);
    m_showCal->setChecked(false);
  }
  refreshOffer();
  if (!m_rec) {
    m_acc->clear();
    m_gyr->clear();
    rebuildBands();
    refreshTable();
    refreshActions();
    return;
  }
  const core::Recording& r = *m_rec;
  plotRecording(r, false);
  const QString file = QFileInfo(QString::fromStdString(r.source_path)).fileName();
  m_title->setText(tr("<b>%1</b> · %2 samples at %3 Hz, %4 s · acc in %5, gyr in %6")
                       .arg(file.isEmpty() ? tr("(unnamed recording)") : file.toHtmlEscaped())
                       .arg(r.n())
                       .arg(r.rate_hz, 0, 'g', 6)
                       .arg(r.duration_s(), 0, 'f', 1)
                       .arg(unitText(r.units.acc), r.units.gyr == "rad/s" ? QStringLiteral("rad/s") : unitText(r.units.gyr)));

  // Expected angle from the protocol the recording says it followed.
  double expected = -360.0;
  if (auto it = r.metadata.find("protocol"); it != r.metadata.end())
    if (auto p = core::protocols::findProtocol(it->second); p.has_value()) expected = p->expected_angle_deg;
  m_calType->setCurrentIndex(0);
  m_expected->setValue(expected);
  m_sensor->setText(QString::fromStdString(r.sensor_id));

  // Calibration time: the recording's start, else the file's modification time, else now.
  QDateTime when = QDateTime::currentDateTimeUtc();
  bool fromRecording = false;
  if (r.first_sample_unix_s) {
    when = QDateTime::fromMSecsSinceEpoch(static_cast<qint64>(std::llround(*r.first_sample_unix_s * 1000.0)), QTimeZone::utc());
    fromRecording = true;
  } else if (!r.start_time_utc.empty()) {
    if (auto t = cal::parseCalTime(r.start_time_utc); t.has_value()) {
      when = QDateTime::fromSecsSinceEpoch(t->time_since_epoch().count(), QTimeZone::utc());
      fromRecording = true;
    }
  }
  if (!fromRecording && !r.source_path.empty()) {
    const QFileInfo fi(QString::fromStdString(r.source_path));
    if (fi.exists()) when = fi.lastModified().toUTC();
  }
  m_calTime->setDateTime(when);

  // Sections annotated in the file, else from a section list next to it; automatic detection
  // is the user's choice (Auto-detect).
  QString from;
  cal::SectionRequest request;
  request.use_sidecar = true;
  request.allow_automatic = false;
  auto choice = cal::chooseSections(r, request);
  if (choice.has_value()) {
    m_sections = choice->sections;
    from = QString::fromStdString(choice->description);
  } else if (choice.error().kind != core::ErrorKind::Sections) {
    showMessage(QString::fromStdString(choice.error().message), true);  // a source that cannot be read
  } else {
    // None, or none usable (the message says which source had what problem).
    showMessage(tr("%1. Use Auto-detect or load a section list.").arg(QString::fromStdString(choice.error().message)));
  }
  rebuildBands();
  refreshTable();
  refreshHistory();
  refreshActions();
  selectSection(m_sections.ranges[0] ? 0 : -1);
  m_results->showHint(tr("Review the sections (N / P, Enter accepts), then <b>Compute</b> (Ctrl+Enter)."));
  m_verdict->clear();
  m_verdict->setStyleSheet({});
  if (!from.isEmpty()) showMessage(tr("Loaded %1.").arg(from));
}

void CalibrationPage::openFile(const QString& path) { loadThroughService(path, {}); }

void CalibrationPage::loadFile(const QString& path, const core::io::LoadOptions& options) {
  loadThroughService(path, options);
}

void CalibrationPage::loadThroughService(const QString& path, const core::io::LoadOptions& options) {
  showMessage(tr("Opening %1…").arg(path));
  m_loader->load(path, options, [this, path](core::Result<core::Recording> rec) {
    if (!rec.has_value()) {
      if (core::io::isCancelled(rec.error()))
        showMessage(tr("Opening %1 cancelled.").arg(path));
      else
        showMessage(QString::fromStdString(rec.error().message), true);
      emit openFinished(path, false);
      return;
    }
    setRecording(std::make_shared<const core::Recording>(std::move(*rec)));
    emit openFinished(path, true);
  });
}

void CalibrationPage::setLoadOptionsProvider(LoadOptionsProvider provider) {
  if (!provider) {
    m_loader->setOptionsProvider({});
    return;
  }
  m_loader->setOptionsProvider([provider = std::move(provider)](const QString& path, const QString& why,
                                                                const core::io::LoadOptions&) { return provider(path, why); });
}

void CalibrationPage::offerRecording(std::shared_ptr<const core::Recording> rec) {
  m_offered = std::move(rec);
  refreshOffer();
}

void CalibrationPage::refreshOffer() {
  const bool offer = !m_rec && m_offered;
  if (offer) {
    const QString file = QFileInfo(QString::fromStdString(m_offered->source_path)).fileName();
    QString text = file.isEmpty() ? tr("Calibrate the open recording") : tr("Calibrate %1").arg(file);
    m_offerButton->setText(text.replace(QLatin1Char('&'), QStringLiteral("&&")));
    m_offerButton->setToolTip(tr("Calibrate the recording open on the Recording tab (%1 samples, %2 s)")
                                  .arg(m_offered->n())
                                  .arg(m_offered->duration_s(), 0, 'f', 1));
  }
  m_offerButton->setVisible(offer);
  if (m_rec) return;
  m_title->setText(offer ? tr("<b>No calibration session open</b> — open one here, or calibrate the recording "
                              "open on the Recording tab:")
                         : tr("<b>No calibration session open</b> — open one here, or use "
                              "<i>Calibration › Calibrate this recording</i> on the Recording tab."));
}

void CalibrationPage::plotRecording(const core::Recording& r, bool calibrated) {
  const QString suffix = calibrated ? tr(", calibrated") : QString();
  m_acc->setValueLabel(tr("acc (%1)").arg(unitText(r.units.acc)));
  const bool rad = r.units.gyr == "rad/s";
  m_gyr->setValueLabel(tr("gyr (%1)").arg(rad ? QStringLiteral("°/s") : unitText(r.units.gyr)));
  m_acc->setData(r.t_s, r.acc_m_s2, 1.0, {"acc_x" + suffix, "acc_y" + suffix, "acc_z" + suffix});
  m_gyr->setData(r.t_s, r.gyr_rad_s, rad ? core::math::kDegPerRad : 1.0, {"gyr_x" + suffix, "gyr_y" + suffix, "gyr_z" + suffix});
}

// ---------------------------------------------------------------------------------------------
// Sections

double CalibrationPage::timeOfSample(std::size_t i) const {
  if (!m_rec || m_rec->n() == 0) return 0.0;
  const auto& t = m_rec->t_s;
  if (i < t.size()) return t[i];
  const double dt = m_rec->rate_hz > 0 ? 1.0 / m_rec->rate_hz : 0.0;
  return t.back() + dt * static_cast<double>(i - t.size() + 1);
}

std::size_t CalibrationPage::sampleAtTime(double t) const {
  if (!m_rec || m_rec->n() == 0) return 0;
  const auto& ts = m_rec->t_s;
  const double dt = m_rec->rate_hz > 0 ? 1.0 / m_rec->rate_hz : 0.0;
  if (t >= ts.back() + 0.5 * dt) return ts.size();
  const auto it = std::lower_bound(ts.begin(), ts.end(), t);
  std::size_t i = static_cast<std::size_t>(it - ts.begin());
  if (i > 0 && (i == ts.size() || t - ts[i - 1] < ts[i] - t)) --i;
  return i;
}

cal::SampleRange CalibrationPage::rangeForTimes(double t0, double t1) const {
  cal::SampleRange r{sampleAtTime(t0), sampleAtTime(t1)};
  if (r.end <= r.start) r.end = r.start + 1;
  if (m_rec && r.end > m_rec->n()) r.end = m_rec->n();
  if (r.start >= r.end && r.end > 0) r.start = r.end - 1;
  return r;
}

std::pair<double, double> CalibrationPage::sectionTimes(int index) const {
  if (index < 0 || index >= 9 || !m_sections.ranges[static_cast<std::size_t>(index)]) return {NAN, NAN};
  const auto& r = *m_sections.ranges[static_cast<std::size_t>(index)];
  return {timeOfSample(r.start), timeOfSample(r.end)};
}

void CalibrationPage::setSection(int index, cal::SampleRange range, const QString& what) {
  if (index < 0 || index >= 9) return;
  cal::FerrarisSections after = m_sections;
  after.ranges[static_cast<std::size_t>(index)] = range;
  if (after.ranges == m_sections.ranges) {
    rebuildBands();  // a drag that snapped back to where it was
    return;
  }
  std::array<bool, 9> acc = m_accepted;
  acc[static_cast<std::size_t>(index)] = false;
  const QString label = QString::fromUtf8(cal::kFerrarisLabels[static_cast<std::size_t>(index)].data(),
                                          static_cast<qsizetype>(cal::kFerrarisLabels[static_cast<std::size_t>(index)].size()));
  m_undo->push(new SectionsCommand(this, m_sections, m_accepted, after, acc, what.isEmpty() ? tr("Edit %1").arg(label) : what));
}

void CalibrationPage::setSections(const cal::FerrarisSections& s, const QString& what) {
  std::array<bool, 9> acc{};
  for (std::size_t i = 0; i < 9; ++i) acc[i] = m_accepted[i] && s.ranges[i] == m_sections.ranges[i];
  m_undo->push(new SectionsCommand(this, m_sections, m_accepted, s, acc, what));
}

void CalibrationPage::applySections(const cal::FerrarisSections& s, const std::array<bool, 9>& accepted) {
  const bool changed = s.ranges != m_sections.ranges;
  m_sections = s;
  m_accepted = accepted;
  if (changed) invalidateResult();
  rebuildBands();
  refreshTable();
  refreshActions();
}

void CalibrationPage::invalidateResult() {
  if (!m_result) return;
  m_result.reset();
  m_verdict->setText(tr("Sections changed since the last computation: <b>Compute</b> again."));
  m_verdict->setStyleSheet(
      QStringLiteral("background:palette(alternate-base); color:palette(text); border-radius:4px"));
  if (m_calibrated) {
    m_calibrated.reset();
    const QSignalBlocker block(m_showCal);
    m_showCal->setChecked(false);
    if (m_rec) plotRecording(*m_rec, false);
  }
}

bool CalibrationPage::loadSectionsFile(const QString& path) {
  auto s = cal::readSectionsFile(path.toStdString());
  if (!s.has_value()) {
    showMessage(QString::fromStdString(s.error().message), true);
    return false;
  }
  setSections(*s, tr("Load sections from %1").arg(QFileInfo(path).fileName()));
  const auto problems = m_rec ? s->validate(m_rec->n()) : std::vector<std::string>{};
  showMessage(problems.empty() ? tr("Loaded sections from %1.").arg(path)
                               : tr("Loaded sections from %1: %2").arg(path, QString::fromStdString(problems.front())),
              !problems.empty());
  return true;
}

bool CalibrationPage::saveSectionsFile(const QString& path) {
  const std::string text = core::jsonText(cal::sectionsToJson(m_sections), 4) + "\n";
  if (auto w = core::writeFileAtomic(path.toStdString(), text); !w) {
    showMessage(QString::fromStdString(w.error().message), true);
    return false;
  }
  showMessage(tr("Sections written to %1.").arg(path));
  return true;
}

bool CalibrationPage::autoDetect() {
  if (!m_rec) {
    showMessage(tr("Open a calibration session first."), true);
    return false;
  }
  cal::AutoSectionParams p;
  p.expected_turn_deg = std::abs(m_expected->value());
  auto r = cal::autoSections(*m_rec, p);
  if (!r.has_value()) {
    showMessage(tr("Auto-detect: %1").arg(QString::fromStdString(r.error().message)), true);
    return false;
  }
  setSections(r->sections, tr("Auto-detect sections"));
  QString msg = tr("Auto-detect found all nine sections in %1 segments; review them (N / P, Enter accepts).")
                    .arg(r->segments.size());
  if (!r->notes.empty()) msg += QStringLiteral(" ") + tr("Notes: %1").arg(QString::fromStdString(r->notes.front()));
  if (r->notes.size() > 1) msg += tr(" (+%1 more)").arg(r->notes.size() - 1);
  showMessage(msg);
  selectSection(0);
  return true;
}

void CalibrationPage::rebuildBands() {
  std::vector<widgets::EditableBand> bands;
  m_labelOf.clear();
  m_bandOf.fill(-1);
  for (std::size_t i = 0; i < 9; ++i) {
    if (!m_sections.ranges[i] || !m_rec) continue;
    const auto [t0, t1] = sectionTimes(static_cast<int>(i));
    const QString name = QString::fromUtf8(cal::kFerrarisLabels[i].data(), static_cast<qsizetype>(cal::kFerrarisLabels[i].size()));
    m_bandOf[i] = static_cast<int>(bands.size());
    m_labelOf.push_back(static_cast<int>(i));
    bands.push_back({t0, t1, name, sectionColour(i)});
  }
  const int sel = m_selected >= 0 ? m_bandOf[static_cast<std::size_t>(m_selected)] : -1;
  for (auto* ed : {m_accBands, m_gyrBands}) {
    ed->setBands(bands);
    ed->setSelected(sel);
  }
}

void CalibrationPage::onEdgeMoving(int band, double t0, double t1) {
  for (auto* ed : {m_accBands, m_gyrBands})
    if (ed != sender()) ed->setBandRange(band, t0, t1);
  m_table->showTimes(m_labelOf[static_cast<std::size_t>(band)], t0, t1);
}

void CalibrationPage::onEdgeMoved(int band, double old_t0, double, double t0, double t1) {
  const int label = m_labelOf[static_cast<std::size_t>(band)];
  const QString name = QString::fromUtf8(cal::kFerrarisLabels[static_cast<std::size_t>(label)].data());
  setSection(label, rangeForTimes(t0, t1),
             t0 != old_t0 ? tr("Move start of %1").arg(name) : tr("Move end of %1").arg(name));
}

void CalibrationPage::onTimeTyped(int index, bool start, double t) {
  if (!m_rec) {
    showMessage(tr("Open a calibration session first."), true);
    refreshTable();
    return;
  }
  const auto cur = m_sections.ranges[static_cast<std::size_t>(index)];
  double t0 = cur ? timeOfSample(cur->start) : t, t1 = cur ? timeOfSample(cur->end) : t + 5.0;
  (start ? t0 : t1) = t;
  if (t1 <= t0) {
    showMessage(tr("The end of a section must be after its start."), true);
    refreshTable();
    return;
  }
  const QString name = QString::fromUtf8(cal::kFerrarisLabels[static_cast<std::size_t>(index)].data());
  setSection(index, rangeForTimes(t0, t1), tr("Type %1 of %2").arg(start ? tr("start") : tr("end"), name));
}

void CalibrationPage::refreshTable() {
  CalibrationSectionTable::Content c;
  c.sections = &m_sections;
  c.accepted = m_accepted;
  if (m_rec) c.samples = m_rec->n();
  c.times = [this](int index) { return sectionTimes(index); };
  if (m_result) {
    c.result = &*m_result;
    c.grades = &m_grades;
  }
  m_table->showContent(c);
}

void CalibrationPage::selectSection(int index, bool zoom) {
  if (index < -1 || index >= 9) return;
  m_selected = index;
  const int band = index >= 0 ? m_bandOf[static_cast<std::size_t>(index)] : -1;
  for (auto* ed : {m_accBands, m_gyrBands}) ed->setSelected(band);
  m_table->selectSection(index);
  if (zoom && index >= 0 && m_rec && m_sections.ranges[static_cast<std::size_t>(index)]) {
    const auto [t0, t1] = sectionTimes(index);
    // The section with room on both sides for its neighbours' edges.
    const double pad = std::max(2.0, 0.6 * (t1 - t0));
    m_acc->setTimeRange(t0 - pad, t1 + pad);
    m_gyr->setTimeRange(t0 - pad, t1 + pad);
    // Fit the value axes to what is in view: at full scale a turn's 2000 deg/s hides the
    // rest noise one wants to judge.
    for (auto* p : {m_acc, m_gyr}) {
      QCustomPlot* cp = p->plot();
      for (int k = 0; k < cp->graphCount(); ++k) cp->graph(k)->rescaleValueAxis(k > 0, true);
      cp->yAxis->scaleRange(1.15, cp->yAxis->range().center());
      cp->replot(QCustomPlot::rpQueuedReplot);
    }
  }
}

void CalibrationPage::acceptSelected() {
  if (m_selected < 0) {
    selectSection(0);
    return;
  }
  const auto i = static_cast<std::size_t>(m_selected);
  if (!m_sections.ranges[i]) {
    showMessage(tr("%1 has no range yet: drag it in, type its times or use Auto-detect.")
                    .arg(QString::fromUtf8(cal::kFerrarisLabels[i].data())),
                true);
    return;
  }
  m_accepted[i] = true;
  refreshTable();
  const auto reviewed = std::count(m_accepted.begin(), m_accepted.end(), true);
  if (reviewed == 9) {
    showMessage(tr("All nine sections reviewed: Compute (Ctrl+Enter)."));
    selectSection(m_selected);
  } else {
    showMessage(tr("%1 of 9 sections reviewed.").arg(reviewed));
    selectSection((m_selected + 1) % 9);
  }
}

bool CalibrationPage::handleKey(QKeyEvent* e) {
  if (e->modifiers() & (Qt::ControlModifier | Qt::AltModifier)) return false;
  switch (e->key()) {
    case Qt::Key_N:
    case Qt::Key_PageDown: selectSection(m_selected < 0 ? 0 : (m_selected + 1) % 9); return true;
    case Qt::Key_P:
    case Qt::Key_PageUp: selectSection(m_selected <= 0 ? 8 : m_selected - 1); return true;
    case Qt::Key_Return:
    case Qt::Key_Enter: acceptSelected(); return true;
    case Qt::Key_Home:
      m_acc->showAll();
      m_gyr->showAll();
      return true;
    default: return false;
  }
}

bool CalibrationPage::eventFilter(QObject* watched, QEvent* event) {
  if (event->type() == QEvent::KeyPress) {
    // Not while a Start / End cell is being typed into.
    if (QWidget* f = QApplication::focusWidget(); watched == m_table && f && f != m_table && m_table->isAncestorOf(f))
      return false;
    if (handleKey(static_cast<QKeyEvent*>(event))) return true;
  }
  return QWidget::eventFilter(watched, event);
}

void CalibrationPage::keyPressEvent(QKeyEvent* e) {
  if (!handleKey(e)) QWidget::keyPressEvent(e);
}

// ---------------------------------------------------------------------------------------------
// Compute, results

cal::FerrarisParams CalibrationPage::params() const {
  cal::FerrarisParams p;
  p.cal_type = static_cast<cal::CalType>(m_calType->currentData().toInt());
  p.expected_angle_deg = m_expected->value();
  p.gravity_m_s2 = m_gravity->value();
  return p;
}

void CalibrationPage::setExpectedAngleDeg(double deg) { m_expected->setValue(deg); }

bool CalibrationPage::compute() {
  if (!m_rec) {
    showMessage(tr("Open a calibration session first."), true);
    return false;
  }
  const auto problems = m_sections.validate(m_rec->n());
  if (!problems.empty()) {
    QStringList p;
    for (const auto& s : problems) p << QString::fromStdString(s);
    showMessage(tr("Cannot compute: %1").arg(p.join(QStringLiteral("; "))), true);
    return false;
  }
  // The one path of every front end (core/calibration/calibrate_recording.hpp): the page adds
  // no rule of its own, so it grades a file exactly as `gimballab-cli calibrate` does.
  cal::CalibrationRequest request;
  request.sections.given = m_sections;
  request.sections.given_description = "sections reviewed on the Calibration page";
  request.sections.use_annotated = false;
  request.sections.allow_automatic = false;
  request.params = params();
  auto r = cal::calibrateRecording(*m_rec, request);
  if (!r.has_value()) {
    showMessage(tr("Compute failed: %1").arg(QString::fromStdString(r.error().message)), true);
    return false;
  }
  m_result = std::move(r->outcome.result);
  m_grades = std::move(r->outcome.grades);  // the section list, verdict and panel all show these
  m_calibrated.reset();
  showResult();
  refreshTable();
  refreshActions();
  m_sideTabs->setCurrentWidget(m_results);
  if (m_showCal->isChecked()) showCalibrated(true);
  return true;
}

void CalibrationPage::showResult() {
  if (!m_result) return;
  m_verdict->setText(calibrationVerdictHtml(m_grades.overall));
  m_verdict->setStyleSheet(gradeStyleSheet(m_grades.overall.grade));
  m_results->showResult(*m_result, m_grades);
  showMessage(tr("Computed: %1.").arg(gradeLabel(m_grades.overall.grade)));
}

// ---------------------------------------------------------------------------------------------
// Store, history, apply

void CalibrationPage::setStoreRoot(const QString& root) {
  m_store->setText(root);
  QSettings().setValue(QStringLiteral("calibration/storeRoot"), root);
  refreshHistory();
}

QString CalibrationPage::storeRoot() const { return m_store->text(); }

void CalibrationPage::setSensorId(const QString& id) {
  m_sensor->setText(id);
  refreshHistory();
}

QString CalibrationPage::sensorId() const { return m_sensor->text().trimmed().toLower(); }

void CalibrationPage::setCalibrationTime(const QDateTime& utc) { m_calTime->setDateTime(utc.toUTC()); }

bool CalibrationPage::saveToStore() {
  if (!m_result) {
    showMessage(tr("Compute the calibration before saving it."), true);
    return false;
  }
  if (sensorId().isEmpty()) {
    showMessage(tr("Enter the sensor id the calibration belongs to (letters and digits, e.g. 6f13)."), true);
    m_sensor->setFocus();
    return false;
  }
  const cal::CalibrationStore store(storeRoot().toStdString());
  const cal::CalTime when{std::chrono::seconds{m_calTime->dateTime().toSecsSinceEpoch()}};
  auto path = store.save(m_result->info, sensorId().toStdString(), when);
  if (!path.has_value()) {
    showMessage(tr("Save failed: %1").arg(QString::fromStdString(path.error().message)), true);
    return false;
  }
  m_lastSaved = QString::fromStdString(*path);
  // Its figures and grades beside it (the start page shows the grade).
  if (auto q = cal::saveQualityBeside(*path, core::jsonText(cal::qualityToJson(*m_result, m_grades), 2) + "\n"); !q) {
    showMessage(tr("Saved %1, but not its quality figures: %2").arg(m_lastSaved, QString::fromStdString(q.error().message)), true);
    refreshHistory();
    return true;
  }
  showMessage(tr("Saved %1.").arg(m_lastSaved));
  refreshHistory();
  m_sideTabs->setCurrentWidget(m_history);
  emit calibrationSaved(m_lastSaved);
  return true;
}

void CalibrationPage::refreshHistory() {
  const QStringList unreadable = m_history->showSensor(storeRoot(), sensorId(), m_lastSaved);
  if (!unreadable.isEmpty())
    showMessage(tr("%n stored file(s) could not be read: %1", "", static_cast<int>(unreadable.size())).arg(unreadable.front()),
                true);
}

bool CalibrationPage::showCalibrated(bool on) {
  if (!m_rec) return false;
  if (!on) {
    m_calibrated.reset();
    plotRecording(*m_rec, false);
    const QSignalBlocker block(m_showCal);
    m_showCal->setChecked(false);
    return true;
  }
  if (!m_result) {
    showMessage(tr("Compute the calibration before applying it."), true);
    return false;
  }
  auto r = cal::applyCalibration(*m_rec, m_result->info);
  if (!r.has_value()) {
    showMessage(tr("Apply failed: %1").arg(QString::fromStdString(r.error().message)), true);
    return false;
  }
  m_calibrated = std::make_shared<const core::Recording>(std::move(*r));
  plotRecording(*m_calibrated, true);
  {
    const QSignalBlocker block(m_showCal);
    m_showCal->setChecked(true);
  }
  showMessage(tr("Showing calibrated data (m/s², °/s)."));
  emit calibratedRecordingReady(m_calibrated);
  return true;
}

// ---------------------------------------------------------------------------------------------

void CalibrationPage::showMessage(const QString& text, bool error) {
  m_message = text;
  m_status->setText(text);
  m_status->setStyleSheet(error ? QStringLiteral("color:%1").arg(gradeStyle(Grade::Fail).fg.name()) : QString());
}

void CalibrationPage::refreshActions() {
  const bool have = m_rec != nullptr;
  m_actAuto->setEnabled(have);
  m_actCompute->setEnabled(have && m_sections.validate(m_rec->n()).empty());
  m_actSave->setEnabled(m_result.has_value());
  m_showCal->setEnabled(m_result.has_value());
}

}  // namespace gimballab::ui
