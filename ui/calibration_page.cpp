#include "ui/calibration_page.hpp"
#include "core/json_text.hpp"

#include <QAction>
#include <QApplication>
#include <QCheckBox>
#include <QComboBox>
#include <QDateTimeEdit>
#include <QDir>
#include <QDoubleSpinBox>
#include <QFileDialog>
#include <QFileInfo>
#include <QFontDatabase>
#include <QFormLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QKeyEvent>
#include <QLabel>
#include <QLineEdit>
#include <QPushButton>
#include <QSettings>
#include <QSplitter>
#include <QTabWidget>
#include <QTableWidget>
#include <QTextBrowser>
#include <QTimeZone>
#include <QToolBar>
#include <QUndoStack>
#include <QVBoxLayout>
#include <algorithm>
#include <chrono>
#include <functional>
#include <cmath>
#include <qcustomplot.h>

#include "core/calibration/auto_sections.hpp"
#include "core/calibration/calibration_quality.hpp"
#include "core/calibration/calibration_store.hpp"
#include "core/calibration/section_source.hpp"
#include "core/math/rotation.hpp"
#include "core/protocols/protocol.hpp"
#include "core/calibration/calibration_grades.hpp"
#include "ui/recording_loader_service.hpp"
#include "widgets/section_band_editor.hpp"
#include "widgets/time_series_plot.hpp"

namespace gimballab::ui {

namespace cal = core::calibration;
using cal::Grade;
using cal::GradedItem;
using cal::GradeLimits;
using cal::gradeStatic;
using cal::gradeRotation;
using cal::gradeResult;
using cal::gradeValue;

namespace {

// Band colours: one hue per sensor axis, as the curves (x red, y green, z blue); the "+ up"
// position strong, the "- up" position light, the turn about the axis dark.
const QColor kSectionColours[9] = {QColor(214, 64, 64),  QColor(240, 150, 140), QColor(60, 150, 70),
                                   QColor(140, 200, 120), QColor(60, 100, 200), QColor(130, 170, 235),
                                   QColor(130, 30, 30),  QColor(25, 95, 40),    QColor(30, 50, 130)};
const char* kSectionText[9] = {"+X up", "−X up", "+Y up", "−Y up", "+Z up", "−Z up", "turn about X", "turn about Y", "turn about Z"};

struct GradeStyle {
  QColor bg, fg;
  const char* symbol;
};
// Pass green, warn amber, fail red; a symbol too, so the grade does not rest on colour alone.
GradeStyle styleOf(Grade g) {
  switch (g) {
    case Grade::Pass: return {QColor(221, 242, 226), QColor(25, 105, 50), "✓"};
    case Grade::Warn: return {QColor(255, 238, 190), QColor(125, 82, 0), "!"};
    case Grade::Fail: return {QColor(250, 215, 212), QColor(160, 25, 25), "✗"};
  }
  return {Qt::white, Qt::black, "?"};
}

QString gradeLabel(Grade g) {
  switch (g) {
    case Grade::Pass: return QObject::tr("pass");
    case Grade::Warn: return QObject::tr("warn");
    case Grade::Fail: return QObject::tr("fail");
  }
  return {};
}

QString num(double v, int decimals) { return QString::number(v, 'f', decimals); }

/// Unit shown for data in `unit` (the Recording's "rad/s" is shown as deg/s, as plotted).
QString unitText(const std::string& unit) {
  if (unit == "m/s^2") return QStringLiteral("m/s²");
  if (unit == "deg/s") return QStringLiteral("°/s");
  return QString::fromStdString(unit);
}

enum Column { kColLabel, kColWhat, kColStart, kColEnd, kColLength, kColStatus, kColQuality, kColCount };

}  // namespace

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
    const QString p = QFileDialog::getOpenFileName(this, tr("Open calibration session"), QString(),
                                                   tr("Recordings (*.bin *.csv *.hdf5 *.h5 *.gimbal);;All files (*)"));
    if (!p.isEmpty()) openFile(p);
  });
  bar->addAction(tr("Load sections…"), this, [this] {
    const QString p = QFileDialog::getOpenFileName(this, tr("Load sections"), QString(), tr("Section list (*.json)"));
    if (!p.isEmpty()) loadSectionsFile(p);
  });
  bar->addAction(tr("Save sections…"), this, [this] {
    const QString p = QFileDialog::getSaveFileName(this, tr("Save sections"), QString(), tr("Section list (*.json)"));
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

  m_table = new QTableWidget(9, kColCount, this);
  m_table->setHorizontalHeaderLabels(
      {tr("Section"), tr("Position"), tr("Start (s)"), tr("End (s)"), tr("Length (s)"), tr("Status"), tr("Quality")});
  m_table->verticalHeader()->hide();
  m_table->verticalHeader()->setDefaultSectionSize(fontMetrics().height() + 8);
  m_table->setSelectionBehavior(QAbstractItemView::SelectRows);
  m_table->setSelectionMode(QAbstractItemView::SingleSelection);
  m_table->setEditTriggers(QAbstractItemView::DoubleClicked | QAbstractItemView::EditKeyPressed);
  m_table->horizontalHeader()->setSectionResizeMode(QHeaderView::ResizeToContents);
  m_table->horizontalHeader()->setStretchLastSection(true);
  m_table->setWordWrap(false);
  m_table->installEventFilter(this);
  m_table->setToolTip(tr("N / Page Down: next section · P / Page Up: previous · Enter: accept and go on · "
                         "double-click Start / End to type a time · drag band edges on the plots"));
  connect(m_table, &QTableWidget::itemChanged, this, [this](QTableWidgetItem* it) {
    if (!m_fillingTable) onTableEdited(it->row(), it->column());
  });
  connect(m_table, &QTableWidget::currentCellChanged, this, [this](int row, int, int prev, int) {
    if (!m_fillingTable && row != prev && row != m_selected) selectSection(row);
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
    const QString d = QFileDialog::getExistingDirectory(this, tr("Calibration store"), m_store->text());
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
  m_results = new QTextBrowser(this);
  m_results->setOpenLinks(false);
  m_results->setHtml(tr("<p style='color:#666'>Set or detect the nine sections, review them, then <b>Compute</b> "
                        "(Ctrl+Enter).</p>"));
  m_history = new QTableWidget(0, 0, this);
  m_history->verticalHeader()->hide();
  m_history->verticalHeader()->setDefaultSectionSize(fontMetrics().height() + 6);
  m_history->setToolTip(tr("The sensor's stored calibrations, oldest first (times in UTC); changes against the previous one"));
  m_history->setEditTriggers(QAbstractItemView::NoEditTriggers);
  m_history->horizontalHeader()->setSectionResizeMode(QHeaderView::ResizeToContents);
  m_history->setAlternatingRowColors(true);
  m_history->setWordWrap(false);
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
  for (const char* key : {"start_time_utc", "first_sample_time"})
    if (auto it = r.metadata.find(key); !fromRecording && it != r.metadata.end())
      if (auto t = cal::parseCalTime(it->second); t.has_value()) {
        when = QDateTime::fromSecsSinceEpoch(t->time_since_epoch().count(), QTimeZone::utc());
        fromRecording = true;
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
  m_results->setHtml(tr("<p style='color:#666'>Review the sections (N / P, Enter accepts), then <b>Compute</b> "
                        "(Ctrl+Enter).</p>"));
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
  m_verdict->setStyleSheet(QStringLiteral("background:#eef1f5; color:#333; border-radius:4px"));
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
  QFile f(path);
  if (!f.open(QIODevice::WriteOnly | QIODevice::Truncate)) {
    showMessage(tr("Cannot write %1: %2").arg(path, f.errorString()), true);
    return false;
  }
  const std::string text = core::jsonText(cal::sectionsToJson(m_sections), 4) + "\n";
  f.write(text.data(), static_cast<qint64>(text.size()));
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
    bands.push_back({t0, t1, name, kSectionColours[i]});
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
  const int label = m_labelOf[static_cast<std::size_t>(band)];
  const QSignalBlocker block(m_table);
  if (auto* it = m_table->item(label, kColStart)) it->setText(num(t0, 3));
  if (auto* it = m_table->item(label, kColEnd)) it->setText(num(t1, 3));
  if (auto* it = m_table->item(label, kColLength)) it->setText(num(t1 - t0, 2));
}

void CalibrationPage::onEdgeMoved(int band, double old_t0, double, double t0, double t1) {
  const int label = m_labelOf[static_cast<std::size_t>(band)];
  const QString name = QString::fromUtf8(cal::kFerrarisLabels[static_cast<std::size_t>(label)].data());
  setSection(label, rangeForTimes(t0, t1),
             t0 != old_t0 ? tr("Move start of %1").arg(name) : tr("Move end of %1").arg(name));
}

void CalibrationPage::onTableEdited(int row, int column) {
  if (column != kColStart && column != kColEnd) return;
  bool ok = false;
  const double t = m_table->item(row, column)->text().trimmed().replace(QLatin1Char(','), QLatin1Char('.')).toDouble(&ok);
  if (!ok || !m_rec) {
    showMessage(tr("%1: not a time in seconds").arg(m_table->item(row, column)->text()), true);
    refreshTable();
    return;
  }
  auto cur = m_sections.ranges[static_cast<std::size_t>(row)];
  double t0 = cur ? timeOfSample(cur->start) : t, t1 = cur ? timeOfSample(cur->end) : t + 5.0;
  (column == kColStart ? t0 : t1) = t;
  if (t1 <= t0) {
    showMessage(tr("The end of a section must be after its start."), true);
    refreshTable();
    return;
  }
  const QString name = QString::fromUtf8(cal::kFerrarisLabels[static_cast<std::size_t>(row)].data());
  setSection(row, rangeForTimes(t0, t1), tr("Type %1 of %2").arg(column == kColStart ? tr("start") : tr("end"), name));
}

void CalibrationPage::refreshTable() {
  m_fillingTable = true;
  const QSignalBlocker block(m_table);
  for (int row = 0; row < 9; ++row) {
    const auto i = static_cast<std::size_t>(row);
    auto set = [&](int col, const QString& text, bool editable = false) {
      auto* it = m_table->item(row, col);
      if (!it) {
        it = new QTableWidgetItem;
        m_table->setItem(row, col, it);
      }
      it->setText(text);
      it->setFlags(editable ? (Qt::ItemIsSelectable | Qt::ItemIsEnabled | Qt::ItemIsEditable)
                            : (Qt::ItemIsSelectable | Qt::ItemIsEnabled));
      it->setBackground(QBrush());
      it->setForeground(QBrush());
      it->setToolTip({});
      if (col >= kColStart && col <= kColLength) it->setTextAlignment(Qt::AlignRight | Qt::AlignVCenter);
      return it;
    };
    auto* name = set(kColLabel, QString::fromUtf8(cal::kFerrarisLabels[i].data()));
    QFont bold = name->font();
    bold.setBold(true);
    name->setFont(bold);
    name->setForeground(kSectionColours[i].darker(130));
    set(kColWhat, QString::fromUtf8(kSectionText[i]));
    const auto& r = m_sections.ranges[i];
    if (r && m_rec) {
      const auto [t0, t1] = sectionTimes(row);
      set(kColStart, num(t0, 3), true);
      set(kColEnd, num(t1, 3), true);
      set(kColLength, num(t1 - t0, 2));
    } else {
      set(kColStart, QStringLiteral("—"), true);
      set(kColEnd, QStringLiteral("—"), true);
      set(kColLength, QString());
    }
    QString status;
    if (!r) {
      status = tr("missing");
    } else if (m_rec && (r->end > m_rec->n() || r->size() == 0)) {
      status = tr("out of range");
    } else {
      status = m_accepted[i] ? tr("✓ reviewed") : tr("to review");
    }
    auto* st = set(kColStatus, status);
    if (!r) st->setForeground(styleOf(Grade::Fail).fg);
    else if (m_accepted[i]) st->setForeground(styleOf(Grade::Pass).fg);

    auto* q = set(kColQuality, QString());
    if (!m_result) continue;
    const std::string& gu = m_result->info.from_gyr_unit.value_or("?");
    GradedItem g;
    QString text;
    if (i < cal::kStaticSections) {
      const auto& s = m_result->quality.statics[i];
      g = gradeStatic(s);
      text = tr("|a| σ %1 %  ·  gyr σ %2  ·  tilt %3°  ·  |a_cal|−g %4 m/s²")
                 .arg(num(s.acc_norm_std_rel * 100.0, 2))
                 .arg(s.gyr_std_dps ? tr("%1 °/s").arg(num(*s.gyr_std_dps, 2))
                                    : tr("%1 %2").arg(num(s.gyr_std, 2), unitText(gu)))
                 .arg(num(s.position_tilt_deg, 1))
                 .arg(QString::number(s.acc_cal_error_m_s2, 'f', 3));
    } else {
      const auto& s = m_result->quality.rotations[i - cal::kStaticSections];
      g = gradeRotation(s, m_result->expected_angle_deg);
      if (!s.sense_matches) text = tr("turned the other way  ·  ");
      text += tr("axis %1° off  ·  ").arg(num(s.axis_offset_deg, 2));
      text += s.angle_raw_deg ? tr("turned %1°").arg(num(*s.angle_raw_deg, 1))
                              : tr("∫ %1 %2·s").arg(num(s.integral_raw.norm(), 0), unitText(gu));
    }
    const GradeStyle gs = styleOf(g.grade);
    q->setText(QStringLiteral("%1 %2  ·  %3").arg(QString::fromUtf8(gs.symbol), gradeLabel(g.grade), text));
    q->setBackground(gs.bg);
    q->setForeground(gs.fg);
    QStringList why;
    for (const auto& w : g.reasons) why << QString::fromStdString(w);
    q->setToolTip(why.isEmpty() ? tr("All figures within limits") : why.join(QLatin1Char('\n')));
    st->setBackground(gs.bg);
  }
  m_fillingTable = false;
  if (m_selected >= 0) m_table->selectRow(m_selected);
}

void CalibrationPage::selectSection(int index, bool zoom) {
  if (index < -1 || index >= 9) return;
  m_selected = index;
  const int band = index >= 0 ? m_bandOf[static_cast<std::size_t>(index)] : -1;
  for (auto* ed : {m_accBands, m_gyrBands}) ed->setSelected(band);
  m_fillingTable = true;
  if (index >= 0) m_table->selectRow(index);
  else m_table->clearSelection();
  m_fillingTable = false;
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
  auto r = cal::computeFerraris(*m_rec, m_sections, params());
  if (!r.has_value()) {
    showMessage(tr("Compute failed: %1").arg(QString::fromStdString(r.error().message)), true);
    return false;
  }
  m_result = std::move(*r);
  // Raw gyro units have no known scale, but the calibration just computed gives one: the rest
  // noise is then judged in deg/s as well (mean |K_g| diagonal, from-unit per deg/s).
  const double kg = m_result->info.K_g.diagonal().cwiseAbs().mean();
  for (auto& st : m_result->quality.statics)
    if (!st.gyr_std_dps && kg > 0 && std::isfinite(kg)) st.gyr_std_dps = st.gyr_std / kg;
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
  const auto& res = *m_result;
  const auto& c = res.info;
  const GradedItem overall = gradeResult(res);
  const GradeStyle gs = styleOf(overall.grade);
  const int nwarn = static_cast<int>(overall.reasons.size());
  m_verdict->setText(tr("<span style='font-size:13pt'><b>%1 %2</b></span> &nbsp; %3")
                         .arg(QString::fromUtf8(gs.symbol), gradeLabel(overall.grade).toUpper(),
                              overall.grade == Grade::Pass ? tr("every figure is within its limits")
                                                           : tr("%n point(s) to look at, listed under Checks", "", nwarn)));
  m_verdict->setStyleSheet(QStringLiteral("background:%1; color:%2; border-radius:4px").arg(gs.bg.name(), gs.fg.name()));

  const QString ua = unitText(c.from_acc_unit.value_or("?"));
  const QString ug = unitText(c.from_gyr_unit.value_or("?"));
  auto cell = [](const QString& v, const QString& style = {}) {
    return QStringLiteral("<td align='right' style='padding:2px 8px; %1'>%2</td>").arg(style, v);
  };
  auto vec = [&](const Eigen::Vector3d& v, int d) {
    QString h = QStringLiteral("<table cellspacing='0' style='font-family:monospace; background:#f4f6f9'><tr>");
    for (int k = 0; k < 3; ++k) h += cell(num(v(k), d));
    return h + QStringLiteral("</tr></table>");
  };
  auto mat = [&](const Eigen::Matrix3d& m, int d) {
    QString h = QStringLiteral("<table cellspacing='0' style='font-family:monospace; background:#f4f6f9'>");
    for (int r = 0; r < 3; ++r) {
      h += QStringLiteral("<tr>");
      for (int k = 0; k < 3; ++k) h += cell(num(m(r, k), d), r == k ? QStringLiteral("font-weight:bold") : QString());
      h += QStringLiteral("</tr>");
    }
    return h + QStringLiteral("</table>");
  };
  auto row = [](const QString& name, const QString& unit, const QString& value) {
    return QStringLiteral("<tr><td valign='middle' style='padding-right:8px'><b>%1</b><br/><span style='color:#666'>%2</span></td>"
                          "<td>%3</td></tr>")
        .arg(name, unit, value);
  };
  QString h;
  h += QStringLiteral("<p style='color:#444'>") +
       tr("%1 · %2 Hz · expected turn %3° · g = %4 m/s² · raw units acc %5, gyr %6 → m/s², °/s")
           .arg(QString::fromStdString(std::string(cal::calTypeName(c.cal_type))))
           .arg(res.rate_hz, 0, 'g', 6)
           .arg(num(res.expected_angle_deg, 0), num(res.gravity_m_s2, 4), ua.toHtmlEscaped(), ug.toHtmlEscaped()) +
       QStringLiteral("</p>");
  h += QStringLiteral("<h4 style='margin-bottom:2px'>") + tr("Accelerometer") +
       QStringLiteral("</h4><p style='color:#666; margin-top:0'>acc_raw = K_a R_a acc + b_a</p><table cellspacing='4'>");
  h += row(tr("K_a (diag)"), tr("%1 per m/s²").arg(ua.toHtmlEscaped()), vec(c.K_a.diagonal(), 4));
  h += row(tr("R_a"), tr("unit rows"), mat(c.R_a, 5));
  h += row(tr("b_a"), ua.toHtmlEscaped(), vec(c.b_a, 3));
  h += QStringLiteral("</table><h4 style='margin-bottom:2px'>") + tr("Gyroscope") +
       QStringLiteral("</h4><p style='color:#666; margin-top:0'>gyr_raw = K_g R_g gyr + K_ga acc + b_g</p><table cellspacing='4'>");
  h += row(tr("K_g (diag)"), tr("%1 per °/s").arg(ug.toHtmlEscaped()), vec(c.K_g.diagonal(), 4));
  h += row(tr("R_g"), tr("unit rows"), mat(c.R_g, 5));
  h += row(tr("K_ga"), tr("%1 per m/s²").arg(ug.toHtmlEscaped()), mat(c.K_ga, 5));
  h += row(tr("b_g"), ug.toHtmlEscaped(), vec(c.b_g, 3));
  h += QStringLiteral("</table>");

  // Quality figures, graded.
  auto graded = [&](const QString& text, Grade g, const QString& tip = {}) {
    const GradeStyle s = styleOf(g);
    return QStringLiteral("<td align='right' bgcolor='%1' style='color:%2; padding:2px 6px' title='%4'>%3</td>")
        .arg(s.bg.name(), s.fg.name(), text, tip.toHtmlEscaped());
  };
  const GradeLimits lim;
  h += QStringLiteral("<h4 style='margin-bottom:2px'>") + tr("Static positions") + QStringLiteral("</h4>");
  h += QStringLiteral("<table cellspacing='1' cellpadding='0'><tr style='color:#555'><td>") + tr("section") +
       QStringLiteral("</td><td align='right'>") + tr("|acc| STD") + QStringLiteral("</td><td align='right'>") + tr("gyr STD") +
       QStringLiteral("</td><td align='right'>") + tr("tilt") + QStringLiteral("</td><td align='right'>") + tr("|acc_cal| − g") +
       QStringLiteral("</td></tr>");
  for (const auto& s : res.quality.statics) {
    h += QStringLiteral("<tr><td style='padding-right:8px'><b>%1</b></td>").arg(QString::fromStdString(s.label));
    h += graded(tr("%1 %").arg(num(s.acc_norm_std_rel * 100.0, 2)),
                gradeValue(s.acc_norm_std_rel, lim.acc_std_rel_warn, lim.acc_std_rel_fail));
    if (s.gyr_std_dps)
      h += graded(tr("%1 °/s").arg(num(*s.gyr_std_dps, 2)),
                  s.motion ? Grade::Fail : gradeValue(*s.gyr_std_dps, lim.gyr_std_dps_warn, lim.gyr_std_dps_fail));
    else
      h += graded(tr("%1 %2").arg(num(s.gyr_std, 2), ug.toHtmlEscaped()), s.motion ? Grade::Fail : Grade::Pass);
    h += graded(tr("%1°").arg(num(s.position_tilt_deg, 1)), gradeValue(s.position_tilt_deg, lim.tilt_deg_warn, lim.tilt_deg_fail));
    h += graded(tr("%1 m/s²").arg(QString::number(s.acc_cal_error_m_s2, 'f', 3)),
                gradeValue(s.acc_cal_error_m_s2, lim.acc_cal_error_warn, lim.acc_cal_error_fail));
    h += QStringLiteral("</tr>");
  }
  h += QStringLiteral("</table>");
  h += QStringLiteral("<h4 style='margin-bottom:2px'>") + tr("Turns") + QStringLiteral("</h4>");
  h += QStringLiteral("<table cellspacing='1' cellpadding='0'><tr style='color:#555'><td>") + tr("section") +
       QStringLiteral("</td><td align='right'>") + tr("raw turn") + QStringLiteral("</td><td align='right'>") + tr("axis offset") +
       QStringLiteral("</td><td align='right'>") + tr("calibrated turn") + QStringLiteral("</td><td align='right'>") + tr("sense") +
       QStringLiteral("</td></tr>");
  for (const auto& s : res.quality.rotations) {
    h += QStringLiteral("<tr><td style='padding-right:8px'><b>%1</b></td>").arg(QString::fromStdString(s.label));
    if (s.angle_raw_deg) {
      const double rel = std::abs(*s.angle_raw_deg) / std::abs(res.expected_angle_deg) - 1.0;
      h += graded(tr("%1°").arg(num(*s.angle_raw_deg, 1)), gradeValue(rel, lim.angle_rel_warn, lim.angle_rel_fail));
    } else {
      h += graded(tr("%1 %2·s").arg(num(s.integral_raw.norm(), 0), ug.toHtmlEscaped()), Grade::Pass,
                  tr("raw gyro unit has no known scale: the angle is not checked"));
    }
    h += graded(tr("%1°").arg(num(s.axis_offset_deg, 2)), gradeValue(s.axis_offset_deg, lim.axis_offset_deg_warn, lim.axis_offset_deg_fail));
    h += graded(tr("%1°").arg(num(s.angle_cal_deg, 1)), Grade::Pass);
    h += graded(s.sense_matches ? tr("as expected") : tr("reversed"), s.sense_matches ? Grade::Pass : Grade::Fail);
    h += QStringLiteral("</tr>");
  }
  h += QStringLiteral("</table>");
  h += QStringLiteral("<h4 style='margin-bottom:2px'>") + tr("Non-orthogonality (90° − angle between columns)") +
       QStringLiteral("</h4><table cellspacing='1' cellpadding='0'><tr style='color:#555'><td></td><td align='right'>x–y</td>"
                      "<td align='right'>x–z</td><td align='right'>y–z</td></tr>");
  for (const auto& [name, a] : {std::pair{QStringLiteral("R_a"), res.quality.R_a_non_orthogonality_deg},
                                std::pair{QStringLiteral("R_g"), res.quality.R_g_non_orthogonality_deg}}) {
    h += QStringLiteral("<tr><td style='padding-right:8px'><b>%1</b></td>").arg(name);
    for (double v : {a.xy, a.xz, a.yz})
      h += graded(tr("%1°").arg(QString::number(v, 'f', 3)), gradeValue(v, lim.non_orth_deg_warn, lim.non_orth_deg_fail));
    h += QStringLiteral("</tr>");
  }
  h += QStringLiteral("</table>");
  h += QStringLiteral("<h4 style='margin-bottom:2px'>") + tr("Checks") + QStringLiteral("</h4>");
  if (overall.reasons.empty()) {
    h += QStringLiteral("<p style='color:%1'>").arg(styleOf(Grade::Pass).fg.name()) + tr("✓ nothing to report") +
         QStringLiteral("</p>");
  } else {
    h += QStringLiteral("<ul style='margin-left:-20px'>");
    for (const auto& w : overall.reasons) h += QStringLiteral("<li>%1</li>").arg(QString::fromStdString(w).toHtmlEscaped());
    h += QStringLiteral("</ul>");
  }
  h += QStringLiteral("<p style='color:#777'>") +
       tr("Limits: pass ≤ warn limit < warn ≤ fail limit < fail. |acc| STD 0.5 / 2 % of g, gyr STD 0.5 / 1 °/s, tilt "
          "5 / 20°, |acc_cal| − g 0.02 / 0.1 m/s², turn 4 / 10 % off, axis 3 / 10°, non-orthogonality 1 / 3°.").toHtmlEscaped() +
       QStringLiteral("</p>");
  m_results->setHtml(h);
  showMessage(tr("Computed: %1.").arg(gradeLabel(overall.grade)));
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
  showMessage(tr("Saved %1.").arg(m_lastSaved));
  refreshHistory();
  m_sideTabs->setCurrentWidget(m_history);
  emit calibrationSaved(m_lastSaved);
  return true;
}

void CalibrationPage::refreshHistory() {
  m_history->clear();
  m_history->setRowCount(0);
  m_history->setColumnCount(0);
  const QString id = sensorId();
  if (id.isEmpty() || storeRoot().isEmpty()) return;
  const cal::CalibrationStore store(storeRoot().toStdString());
  std::vector<std::string> skipped;
  auto list = store.list(id.toStdString(), std::nullopt, &skipped);
  if (!list.has_value() || list->empty()) return;
  std::vector<cal::CalibrationInfo> infos;
  std::vector<const cal::StoredCalibration*> entries;
  for (const auto& s : *list) {
    auto r = cal::readCalibrationFile(s.path);
    if (!r.has_value()) {
      skipped.push_back(s.path + ": " + r.error().message);
      continue;
    }
    infos.push_back(r->info);
    entries.push_back(&s);
  }
  // One column per calibration (oldest first) and, for two or more, the spread: reads as
  // "how did this sensor change over time".
  const auto n = static_cast<int>(infos.size());
  std::optional<cal::CalibrationRepeatability> rep;
  if (n >= 2)
    if (auto r = cal::calibrationRepeatability(infos); r.has_value()) rep = *r;
  const int cols = 2 + n + (rep ? 1 : 0);
  m_history->setColumnCount(cols);
  QStringList headers{tr("Quantity"), tr("Unit")};
  for (int i = 0; i < n; ++i)
    headers << QDateTime::fromSecsSinceEpoch(entries[static_cast<std::size_t>(i)]->time.time_since_epoch().count(), QTimeZone::utc())
                   .toString(QStringLiteral("yyyy-MM-dd HH:mm"));
  if (rep) headers << tr("STD over %1").arg(rep->n);
  m_history->setHorizontalHeaderLabels(headers);
  for (int i = 0; i < n; ++i)
    m_history->horizontalHeaderItem(2 + i)->setToolTip(QString::fromStdString(entries[static_cast<std::size_t>(i)]->path));

  std::vector<std::optional<cal::CalibrationChange>> changes(infos.size());
  std::vector<QString> changeErrors(infos.size());
  for (std::size_t i = 1; i < infos.size(); ++i) {
    auto ch = cal::compareCalibrations(infos[i], infos[i - 1]);
    if (ch.has_value()) changes[i] = *ch;
    else changeErrors[i] = QString::fromStdString(ch.error().message);
  }
  const QFont mono = QFontDatabase::systemFont(QFontDatabase::FixedFont);
  const QString ua = unitText(infos.front().from_acc_unit.value_or("?"));
  const QString ug = unitText(infos.front().from_gyr_unit.value_or("?"));
  auto addRow = [&](const QString& name, const QString& unit, const std::function<QString(std::size_t)>& value,
                    const std::function<std::optional<Grade>(std::size_t)>& grade, const QString& spread) {
    const int row = m_history->rowCount();
    m_history->insertRow(row);
    m_history->setItem(row, 0, new QTableWidgetItem(name));
    m_history->setItem(row, 1, new QTableWidgetItem(unit));
    for (std::size_t i = 0; i < infos.size(); ++i) {
      auto* it = new QTableWidgetItem(value(i));
      it->setFont(mono);
      it->setTextAlignment(Qt::AlignRight | Qt::AlignVCenter);
      if (QString::fromStdString(entries[i]->path) == m_lastSaved) {
        QFont f = mono;
        f.setBold(true);
        it->setFont(f);
      }
      if (!changeErrors[i].isEmpty()) it->setToolTip(changeErrors[i]);
      if (auto g = grade(i)) {
        const GradeStyle gs = styleOf(*g);
        it->setBackground(gs.bg);
        it->setForeground(gs.fg);
      }
      m_history->setItem(row, 2 + static_cast<int>(i), it);
    }
    if (rep) {
      auto* it = new QTableWidgetItem(spread);
      QFont f = mono;
      f.setItalic(true);
      it->setFont(f);
      it->setTextAlignment(Qt::AlignRight | Qt::AlignVCenter);
      it->setBackground(QColor(238, 241, 245));
      m_history->setItem(row, cols - 1, it);
    }
  };
  auto none = [](std::size_t) { return std::optional<Grade>{}; };
  addRow(tr("Type"), QString(), [&](std::size_t i) { return QString::fromStdString(std::string(cal::calTypeName(infos[i].cal_type))); },
         none, QString());
  addRow(tr("Raw units"), QString(), [&](std::size_t i) {
    return QStringLiteral("%1, %2").arg(unitText(infos[i].from_acc_unit.value_or("?")), unitText(infos[i].from_gyr_unit.value_or("?")));
  }, none, QString());
  const char* axes[3] = {"x", "y", "z"};
  for (int k = 0; k < 3; ++k)
    addRow(tr("K_a %1").arg(QLatin1String(axes[k])), tr("%1 per m/s²").arg(ua), [&](std::size_t i) { return num(infos[i].K_a(k, k), 4); },
           none, rep ? num(rep->K_a_std(k, k), 4) : QString());
  for (int k = 0; k < 3; ++k)
    addRow(tr("b_a %1").arg(QLatin1String(axes[k])), ua, [&](std::size_t i) { return num(infos[i].b_a(k), 3); }, none,
           rep ? num(rep->b_a_std(k), 3) : QString());
  for (int k = 0; k < 3; ++k)
    addRow(tr("K_g %1").arg(QLatin1String(axes[k])), tr("%1 per °/s").arg(ug), [&](std::size_t i) { return num(infos[i].K_g(k, k), 4); },
           none, rep ? num(rep->K_g_std(k, k), 4) : QString());
  for (int k = 0; k < 3; ++k)
    addRow(tr("b_g %1").arg(QLatin1String(axes[k])), ug, [&](std::size_t i) { return num(infos[i].b_g(k), 3); }, none,
           rep ? num(rep->b_g_std(k), 3) : QString());
  // Change against the previous calibration: a misalignment column that moved by more than
  // 1 deg (fail: 3 deg), or a scale that changed by more than 0.5 % (fail: 2 %), deserves a look.
  auto changeRow = [&](const QString& name, const QString& unit, const std::function<double(const cal::CalibrationChange&)>& f,
                       double warn, double fail, int decimals) {
    addRow(name, unit, [&](std::size_t i) {
      if (i == 0) return tr("first");
      return changes[i] ? num(f(*changes[i]), decimals) : tr("not comparable");
    }, [&](std::size_t i) { return changes[i] ? std::optional<Grade>(gradeValue(f(*changes[i]), warn, fail)) : std::nullopt; },
           QString());
  };
  changeRow(tr("R_a columns moved"), tr("° (max)"), [](const cal::CalibrationChange& c) { return c.R_a_column_angle_deg.maxCoeff(); },
            1.0, 3.0, 3);
  changeRow(tr("R_g columns moved"), tr("° (max)"), [](const cal::CalibrationChange& c) { return c.R_g_column_angle_deg.maxCoeff(); },
            1.0, 3.0, 3);
  changeRow(tr("K_a changed"), tr("% (max)"), [](const cal::CalibrationChange& c) { return 100.0 * c.K_a_relative.cwiseAbs().maxCoeff(); },
            0.5, 2.0, 3);
  changeRow(tr("K_g changed"), tr("% (max)"), [](const cal::CalibrationChange& c) { return 100.0 * c.K_g_relative.cwiseAbs().maxCoeff(); },
            0.5, 2.0, 3);
  m_history->resizeColumnsToContents();
  if (!skipped.empty()) showMessage(tr("%n stored file(s) could not be read: %1", "", static_cast<int>(skipped.size()))
                                        .arg(QString::fromStdString(skipped.front())),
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
  m_status->setStyleSheet(error ? QStringLiteral("color:%1").arg(styleOf(Grade::Fail).fg.name()) : QString());
}

void CalibrationPage::refreshActions() {
  const bool have = m_rec != nullptr;
  m_actAuto->setEnabled(have);
  m_actCompute->setEnabled(have && m_sections.validate(m_rec->n()).empty());
  m_actSave->setEnabled(m_result.has_value());
  m_showCal->setEnabled(m_result.has_value());
}

}  // namespace gimballab::ui
