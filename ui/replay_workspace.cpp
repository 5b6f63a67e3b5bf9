#include "ui/replay_workspace.hpp"

#include "core/sample_timing.hpp"

#include <QCheckBox>
#include <QComboBox>
#include <QCoreApplication>
#include <QDir>
#include <QDoubleSpinBox>
#include <QFileDialog>
#include <QFileInfo>
#include <QGridLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QKeyEvent>
#include <QLabel>
#include <QListWidget>
#include <QMenu>
#include <QMessageBox>
#include <QPushButton>
#include <QScrollArea>
#include <QScrollBar>
#include <QSettings>
#include <QSplitter>
#include <QStyle>
#include <QSvgGenerator>
#include <QTabWidget>
#include <QTableWidget>
#include <QToolButton>
#include <QVBoxLayout>
#include <algorithm>
#include <array>
#include <cmath>
#if defined(__GLIBC__)
#include <malloc.h>
#endif
#include <qcustomplot.h>
#include <vtkCamera.h>
#include <vtkRenderer.h>

#include "core/atomic_file.hpp"
#include "core/calibration/calibration_store.hpp"
#include "core/filters/filter_registry.hpp"
#include "core/gimbal/gimbal_identification.hpp"
#include "core/io/recording_csv.hpp"
#include "ui/theme.hpp"
#include "ui/app_settings.hpp"
#include "ui/replay_filter_panel.hpp"
#include "ui/report_export.hpp"
#include "ui/replay_tuning_panel.hpp"
#include "widgets/gimbal_view_3d.hpp"
#include "widgets/time_series_plot.hpp"

namespace gimballab::ui {

namespace cr = core::replay;
using widgets::TimeSeriesPlot;

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
const QColor kX(200, 40, 40), kY(40, 150, 60), kZ(40, 80, 200), kW(90, 90, 90);

QString pretty(const std::string& unit) {
  if (unit == "m/s^2") return QStringLiteral("m/s²");
  if (unit == "deg/s") return QStringLiteral("°/s");
  return QString::fromStdString(unit);
}

using Env = cr::Envelope;
std::shared_ptr<const Env> vecEnvelope(const std::shared_ptr<const core::Recording>& rec,
                                       const std::vector<Eigen::Vector3d>& v, int k, double scale) {
  if (v.size() != rec->n() || v.empty()) return {};
  return std::make_shared<Env>(rec->t_s, Env::Channel{v.front().data() + k, 3, scale}, rec);
}

std::vector<TimeSeriesPlot::Series> vecSeries(const std::shared_ptr<const core::Recording>& rec,
                                              const std::vector<Eigen::Vector3d>& v,
                                              const QString& prefix, double scale) {
  std::vector<TimeSeriesPlot::Series> out;
  const QColor c[3] = {kX, kY, kZ};
  const char* axis[3] = {"_x", "_y", "_z"};
  for (int k = 0; k < 3; ++k)
    if (auto e = vecEnvelope(rec, v, k, scale))
      out.push_back({prefix + QLatin1String(axis[k]), c[k], e});
  return out;
}

/// Key of a run in the cache: the filter and its parameters.
std::string choiceKey(const cr::FilterChoice& c) {
  std::string k = c.name;
  for (const auto& [p, v] : c.params) k += ";" + p + "=" + std::to_string(v);
  return k;
}

QString fmtTime(double t) { return QString::number(t, 'f', 3); }

/// Runs of movement == 0 in a BROAD mask, as [t0, t1] (the samples not scored).
std::vector<std::pair<double, double>> unscoredRuns(const core::Recording& r) {
  std::vector<std::pair<double, double>> out;
  if (r.movement.size() != r.n()) return out;
  std::size_t i = 0;
  while (i < r.n()) {
    if (r.movement[i]) {
      ++i;
      continue;
    }
    const std::size_t a = i;
    while (i < r.n() && !r.movement[i]) ++i;
    out.emplace_back(r.t_s[a], r.t_s[i - 1]);
  }
  return out;
}

/// A step's status in the theme's colours (readable in light and dark).
QColor statusColour(core::session::StepStatus s) {
  using core::session::StepStatus;
  const Theme* theme = Theme::instance();
  switch (s) {
    case StepStatus::kDone:
      return theme->statusColour(Theme::Status::Ok);
    case StepStatus::kSkipped:
      return theme->statusColour(Theme::Status::Warning);
    case StepStatus::kRedo:
      return theme->statusColour(Theme::Status::Error);
    default:
      return theme->mutedTextColour();
  }
}
}  // namespace

ReplayWorkspace::ReplayWorkspace(QWidget* parent) : QWidget(parent), m_selA(kNaN), m_selB(kNaN) {
  buildUi();
  m_playTimer.setInterval(16);  // 60 frames per second
  connect(&m_playTimer, &QTimer::timeout, this, &ReplayWorkspace::tick);
  m_debounce.setSingleShot(true);
  m_debounce.setInterval(150);
  connect(&m_debounce, &QTimer::timeout, this, &ReplayWorkspace::recompute);
  setFocusPolicy(Qt::StrongFocus);
}

ReplayWorkspace::~ReplayWorkspace() {
  // Runs deliver through queued calls to this object: none may outlive it.
  m_runs.cancelAll();
  m_runs.wait();
}

void ReplayWorkspace::buildUi() {
  // Transport bar.
  auto* bar = new QWidget(this);
  auto* bl = new QHBoxLayout(bar);
  bl->setContentsMargins(4, 2, 4, 2);
  const auto tool = [&](QStyle::StandardPixmap icon, const QString& tip, auto slot) {
    auto* b = new QToolButton(bar);
    b->setIcon(style()->standardIcon(icon));
    b->setToolTip(tip);
    b->setAutoRaise(true);
    connect(b, &QToolButton::clicked, this, slot);
    bl->addWidget(b);
    return b;
  };
  tool(QStyle::SP_MediaSkipBackward, tr("Previous step or section (PageUp)"), [this] {
    if (m_clock.jumpPrevious(m_marks)) updateCursorViews();
  });
  tool(QStyle::SP_MediaSeekBackward, tr("One sample back (Left)"), [this] {
    m_clock.stepFrames(-1);
    updateCursorViews();
  });
  m_playButton = tool(QStyle::SP_MediaPlay, tr("Play / pause (Space)"),
                      [this] { m_clock.playing() ? pause() : play(); });
  tool(QStyle::SP_MediaSeekForward, tr("One sample on (Right)"), [this] {
    m_clock.stepFrames(1);
    updateCursorViews();
  });
  tool(QStyle::SP_MediaSkipForward, tr("Next step or section (PageDown)"), [this] {
    if (m_clock.jumpNext(m_marks)) updateCursorViews();
  });
  m_loopButton = new QToolButton(bar);
  m_loopButton->setText(tr("Loop"));
  m_loopButton->setCheckable(true);
  m_loopButton->setToolTip(
      tr("Loop the selected range (L); select by dragging on a plot, or with I and O at the "
         "cursor"));
  connect(m_loopButton, &QToolButton::toggled, this, [this](bool on) { setLoop(on); });
  bl->addWidget(m_loopButton);
  bl->addSpacing(8);
  bl->addWidget(new QLabel(tr("Speed"), bar));
  m_speed = new QDoubleSpinBox(bar);
  m_speed->setRange(cr::ReplayClock::kMinSpeed, cr::ReplayClock::kMaxSpeed);
  m_speed->setDecimals(2);
  m_speed->setSingleStep(0.1);
  m_speed->setValue(1.0);
  m_speed->setSuffix(QStringLiteral(" x"));
  m_speed->setToolTip(tr("Play speed, 0.1x to 10x (+ / -)"));
  m_speed->setKeyboardTracking(false);
  connect(m_speed, &QDoubleSpinBox::valueChanged, this, [this](double v) { m_clock.setSpeed(v); });
  bl->addWidget(m_speed);
  bl->addSpacing(12);
  m_timeLabel = new QLabel(bar);
  m_timeLabel->setTextFormat(Qt::RichText);
  m_timeLabel->setMinimumWidth(360);
  bl->addWidget(m_timeLabel, 1);
  bl->addWidget(new QLabel(tr("Orientation"), bar));
  m_oriMode = new QComboBox(bar);
  m_oriMode->addItems({tr("quaternion q_ES"), tr("Euler ZYX (°)")});
  m_oriMode->setToolTip(tr("How the orientation plots show each filter's estimate (Q)"));
  connect(m_oriMode, &QComboBox::currentIndexChanged, this, [this](int i) { setEuler(i == 1); });
  bl->addWidget(m_oriMode);
  auto* exportButton = new QToolButton(bar);
  exportButton->setText(tr("Export"));
  exportButton->setPopupMode(QToolButton::InstantPopup);
  auto* menu = new QMenu(exportButton);
  menu->addAction(tr("Selected range as recording CSV…"), this, [this] {
    const QString path = settings::saveFileName(this, QStringLiteral("replay-workspace-export-range"), tr("Export range"), tr("Recording CSV (*.csv)"));
    if (path.isEmpty()) return;
    if (auto r = exportRangeCsv(path); !r)
      QMessageBox::warning(this, tr("Export"), QString::fromStdString(r.error().message));
  });
  for (const QString& ext : {QStringLiteral("png"), QStringLiteral("svg"), QStringLiteral("pdf")})
    menu->addAction(tr("Every plot as %1…").arg(ext.toUpper()), this, [this, ext] {
      const QString dir = settings::existingFolder(this, QStringLiteral("replay-workspace-folder-for-the-plots"), tr("Folder for the plots"));
      if (dir.isEmpty()) return;
      if (auto r = saveAllPlots(dir, ext); !r)
        QMessageBox::warning(this, tr("Export"), QString::fromStdString(r.error().message));
    });
  menu->addAction(tr("3D view as PNG…"), this, [this] {
    const QString path =
        settings::saveFileName(this, QStringLiteral("replay-workspace-3d-view"), tr("3D view"), tr("PNG (*.png)"));
    if (path.isEmpty()) return;
    if (auto r = save3dView(path); !r)
      QMessageBox::warning(this, tr("Export"), QString::fromStdString(r.error().message));
  });
  menu->addSeparator();
  menu->addAction(tr("Report (PDF)…"), this, &ReplayWorkspace::exportReport);
  exportButton->setMenu(menu);
  bl->addWidget(exportButton);

  // Plots.
  m_plotHost = new QWidget(this);
  m_plotLayout = new QVBoxLayout(m_plotHost);
  m_plotLayout->setContentsMargins(0, 0, 0, 0);
  m_plotLayout->setSpacing(2);
  m_empty = new QLabel(
      tr("<h3>Nothing to replay yet</h3><p>Open a recording or a session file with <b>File › "
         "Open</b> "
         "(Ctrl+O): its signals, the orientation of the filters you choose and their errors appear "
         "here on one time line with the 3D view.</p>"),
      m_plotHost);
  m_empty->setAlignment(Qt::AlignCenter);
  m_empty->setWordWrap(true);
  m_plotLayout->addWidget(m_empty);
  const auto makePlot = [&](const QString& title, const QString& unit) {
    auto* p = new TimeSeriesPlot(title, unit, m_plotHost);
    p->setMinimumHeight(130);
    p->hide();
    m_plotLayout->addWidget(p, 1);
    connect(p, &TimeSeriesPlot::clickedAt, this, [this](double t) { setCursor(t); });
    attachRangeDrag(p);
    return p;
  };
  m_acc = makePlot(tr("Accelerometer"), tr("acc (m/s²)"));
  m_gyr = makePlot(tr("Gyroscope"), tr("gyr (°/s)"));
  m_mag = makePlot(tr("Magnetometer"), tr("mag"));
  m_error = makePlot(tr("Error against the reference"), tr("error (°)"));
  // Every plot follows the accelerometer's time axis (and it follows any of them).
  for (auto* p : {m_gyr, m_mag, m_error}) m_acc->linkTimeAxis(p);
  m_scroll = new QScrollArea(this);
  m_scroll->setWidget(m_plotHost);
  m_scroll->setWidgetResizable(true);
  m_scroll->setFrameShape(QFrame::NoFrame);

  // Side: 3D view above the tabs.
  m_view = new widgets::GimbalView3D(this);
  m_view->setMinimumSize(320, 260);
  m_side = new QTabWidget(this);
  // Filters tab: choice, parameters, errors, calibration.
  auto* filtersTab = new QWidget(m_side);
  auto* fl = new QVBoxLayout(filtersTab);
  m_filterPanel = new ReplayFilterPanel(filtersTab);
  connect(m_filterPanel, &ReplayFilterPanel::changed, this, &ReplayWorkspace::scheduleRecompute);
  fl->addWidget(m_filterPanel, 1);
  m_metrics = new QTableWidget(0, 6, filtersTab);
  m_metrics->setHorizontalHeaderLabels({tr("filter"), tr("RMSE (°)"), tr("scored"), tr("pose (°)"),
                                        tr("thesis (°)"), tr("in sel. (°)")});
  m_metrics->horizontalHeaderItem(3)->setToolTip(
      tr("RMSE of the error against the expected pose of the static steps"));
  m_metrics->horizontalHeaderItem(5)->setToolTip(
      tr("RMSE of the error in the selected range (drag on a plot to select)"));
  m_metrics->verticalHeader()->hide();
  // Up to six columns in the side panel: each as wide as its text, the filter name takes the rest.
  m_metrics->horizontalHeader()->setSectionResizeMode(QHeaderView::ResizeToContents);
  m_metrics->horizontalHeader()->setSectionResizeMode(0, QHeaderView::Stretch);
  m_metrics->setEditTriggers(QAbstractItemView::NoEditTriggers);
  m_metrics->setMaximumHeight(130);
  auto* errBox = new QGroupBox(tr("Errors"), filtersTab);
  m_errBox = errBox;
  auto* el = new QVBoxLayout(errBox);
  el->addWidget(m_metrics);
  fl->addWidget(errBox);
  auto* calBox = new QGroupBox(tr("Calibration"), filtersTab);
  auto* cl = new QGridLayout(calBox);
  m_calApply = new QCheckBox(tr("Apply"), calBox);
  m_calApply->setEnabled(false);
  connect(m_calApply, &QCheckBox::toggled, this, [this](bool on) { setCalibrationApplied(on); });
  auto* fromStore = new QPushButton(tr("From store"), calBox);
  fromStore->setToolTip(
      tr("The calibration of this sensor closest in time, from the calibration store"));
  connect(fromStore, &QPushButton::clicked, this, &ReplayWorkspace::calibrationFromStore);
  auto* fromFile = new QPushButton(tr("File…"), calBox);
  connect(fromFile, &QPushButton::clicked, this, &ReplayWorkspace::chooseCalibrationFile);
  m_calStatus = new QLabel(tr("none"), calBox);
  m_calStatus->setWordWrap(true);
  Theme::instance()->setMuted(m_calStatus);
  cl->addWidget(m_calApply, 0, 0);
  cl->addWidget(fromStore, 0, 1);
  cl->addWidget(fromFile, 0, 2);
  cl->addWidget(m_calStatus, 1, 0, 1, 3);
  fl->addWidget(calBox);
  m_statusLabel = new QLabel(filtersTab);
  m_statusLabel->setWordWrap(true);
  fl->addWidget(m_statusLabel);
  m_side->addTab(filtersTab, tr("Filters"));
  // Steps tab: the step list and the step log.
  m_sessionTab = new QWidget(m_side);
  auto* sl = new QVBoxLayout(m_sessionTab);
  m_steps = new QTableWidget(0, 6, m_sessionTab);
  m_steps->setHorizontalHeaderLabels(
      {tr("step"), tr("rep"), tr("status"), tr("from (s)"), tr("to (s)"), tr("note")});
  m_steps->verticalHeader()->hide();
  m_steps->horizontalHeader()->setStretchLastSection(true);
  m_steps->setSelectionBehavior(QAbstractItemView::SelectRows);
  m_steps->setSelectionMode(QAbstractItemView::SingleSelection);
  m_steps->setEditTriggers(QAbstractItemView::NoEditTriggers);
  connect(m_steps, &QTableWidget::cellClicked, this, [this](int row, int) {
    if (!m_session || row < 0 || row >= static_cast<int>(m_session->rows.size())) return;
    const auto& r = m_session->rows[static_cast<std::size_t>(row)];
    if (std::isfinite(r.t0_s)) setCursor(r.t0_s);
  });
  auto* gimbalRow = new QHBoxLayout;
  auto* gimbalButton = new QPushButton(tr("Gimbal model…"), m_sessionTab);
  gimbalButton->setToolTip(
      tr("A calibrated gimbal (GIMBAL.json of gimbal-cal): the expected poses of the steps are "
         "those of this gimbal instead of the ideal one"));
  connect(gimbalButton, &QPushButton::clicked, this, &ReplayWorkspace::chooseGimbalFile);
  m_gimbalStatus = new QLabel(tr("expected poses: ideal gimbal"), m_sessionTab);
  Theme::instance()->setMuted(m_gimbalStatus);
  gimbalRow->addWidget(gimbalButton);
  gimbalRow->addWidget(m_gimbalStatus, 1);
  sl->addLayout(gimbalRow);
  auto* logBox = new QWidget(m_sessionTab);
  auto* lbl = new QVBoxLayout(logBox);
  lbl->setContentsMargins(0, 0, 0, 0);
  auto* filterRow = new QHBoxLayout;
  filterRow->addWidget(new QLabel(tr("Step log"), logBox));
  filterRow->addStretch(1);
  filterRow->addWidget(new QLabel(tr("show"), logBox));
  m_logKind = new QComboBox(logBox);
  m_logKind->setToolTip(tr("Show only the log entries of one kind"));
  connect(m_logKind, &QComboBox::currentIndexChanged, this, [this] { applyLogFilter(); });
  filterRow->addWidget(m_logKind);
  lbl->addLayout(filterRow);
  m_log = new QListWidget(logBox);
  lbl->addWidget(m_log, 1);
  m_log->setWordWrap(true);
  m_log->setAlternatingRowColors(true);
  connect(m_log, &QListWidget::itemClicked, this, [this](QListWidgetItem* item) {
    const double t = item->data(Qt::UserRole).toDouble();
    if (std::isfinite(t)) setCursor(t);
  });
  auto* split = new QSplitter(Qt::Vertical, m_sessionTab);
  split->addWidget(m_steps);
  split->addWidget(logBox);
  sl->addWidget(split);
  m_side->addTab(m_sessionTab, tr("Steps"));
  // Tuning tab: a grid over one or two parameters.
  m_tuning = new ReplayTuningPanel(m_side);
  connect(m_tuning, &ReplayTuningPanel::useParameters, this,
          [this](const std::string& filter, const std::map<std::string, double>& params) {
            auto choices = m_filterPanel->choices();
            auto it = std::find_if(choices.begin(), choices.end(),
                                   [&](const auto& c) { return c.name == filter; });
            if (it == choices.end()) {
              choices.push_back({filter, {}});
              it = std::prev(choices.end());
            }
            for (const auto& [k, v] : params) it->params[k] = v;
            setFilters(choices);
            m_side->setCurrentIndex(0);
          });
  m_side->addTab(m_tuning, tr("Tuning"));
  // Recording tab: what was opened.
  m_info = new QLabel(m_side);
  m_info->setTextFormat(Qt::RichText);
  m_info->setAlignment(Qt::AlignTop | Qt::AlignLeft);
  m_info->setWordWrap(true);
  m_info->setTextInteractionFlags(Qt::TextSelectableByMouse);
  m_info->setMargin(6);
  m_side->addTab(m_info, tr("Recording"));

  auto* viewBox = new QWidget(this);
  auto* vl = new QVBoxLayout(viewBox);
  vl->setContentsMargins(0, 0, 0, 0);
  vl->setSpacing(0);
  m_ghostLegend = new QLabel(viewBox);
  m_ghostLegend->setTextFormat(Qt::RichText);
  m_ghostLegend->setContentsMargins(6, 2, 6, 2);
  vl->addWidget(m_ghostLegend);
  vl->addWidget(m_view, 1);
  auto* side = new QSplitter(Qt::Vertical, this);
  side->addWidget(viewBox);
  side->addWidget(m_side);
  side->setStretchFactor(0, 2);
  side->setStretchFactor(1, 3);
  side->setMinimumWidth(380);
  auto* main = new QSplitter(Qt::Horizontal, this);
  main->addWidget(m_scroll);
  main->addWidget(side);
  main->setStretchFactor(0, 3);
  main->setStretchFactor(1, 1);
  main->setSizes({1000, 420});
  auto* layout = new QVBoxLayout(this);
  layout->setContentsMargins(0, 0, 0, 0);
  layout->addWidget(bar);
  layout->addWidget(main, 1);
  updateCursorViews();
}

// ---- Opening ------------------------------------------------------------------------------

void ReplayWorkspace::openRecording(std::shared_ptr<const core::Recording> rec) {
  pause();
  m_runs.cancelAll();
  m_original = std::move(rec);
  m_work = m_original;
  m_cal.reset();
  m_calApplied = false;
  {
    const QSignalBlocker block(m_calApply);
    m_calApply->setChecked(false);
    m_calApply->setEnabled(false);
  }
  m_calStatus->setText(tr("none"));
  m_session.reset();
  m_gimbalStatus->setText(tr("expected poses: ideal gimbal"));
  m_cache.clear();
  m_tracks.clear();
  QStringList problems;
  if (m_original->format == "session" && !m_original->source_path.empty()) {
    auto tl = cr::readSessionTimeline(m_original->source_path, *m_original);
    if (tl) {
      m_session = std::make_shared<cr::SessionTimeline>(std::move(*tl));
      for (const auto& p : m_session->problems) problems << QString::fromStdString(p);
    } else {
      problems << QString::fromStdString(tl.error().message);
    }
  }
  m_reference = cr::referenceOf(*m_work, m_session.get());
  m_marks = m_session ? m_session->marks() : cr::sectionMarks(*m_work);
  m_clock = cr::ReplayClock(m_work->t_s);
  m_clock.setSpeed(m_speed->value());
  m_selA = m_selB = kNaN;
  {
    const QSignalBlocker block(m_loopButton);
    m_loopButton->setChecked(false);
  }
  // The device the session's protocol names; the sensor alone for other recordings.
  if (m_session && m_session->protocol) {
    m_view->setApparatus(m_session->protocol->device);
  } else {
    m_view->setApparatus(widgets::Apparatus::Sensor);
  }
  m_view->setDials({});
  m_view->resetCamera();
  if (m_view->apparatus() == widgets::Apparatus::Sensor) {
    // The sensor alone is small beside the gimbal the default view is made for.
    vtkCamera* cam = m_view->renderer()->GetActiveCamera();
    cam->SetFocalPoint(0, 0, 0);
    cam->Zoom(1.6);
    m_view->renderer()->ResetCameraClippingRange();
    m_view->render();
  }
  // Default filters: the first offered (an offline smoother when the registry has one) and
  // Madgwick with the thesis' parameters.
  if (m_filterPanel->choices().empty()) {
    std::vector<cr::FilterChoice> defaults;
    const auto offered = cr::offeredFilters();
    if (!offered.empty()) defaults.push_back({offered.front(), {}});
    if (offered.empty() || offered.front() != "madgwick") defaults.push_back({"madgwick", {}});
    const QSignalBlocker block(m_filterPanel);
    m_filterPanel->setChoices(defaults);
  }
  rebuildSignalPlots();
  rebuildSessionPanel();
  rebuildTrackPlots();
  m_tuning->setRecording(m_original, m_session ? m_session->protocol_name : std::string());
  // The summary.
  const core::Recording& r = *m_work;
  const QString muted = Theme::instance()->mutedTextColour().name();
  auto row = [&muted](const QString& k, const QString& v) {
    return QStringLiteral("<tr><td style='color:%1; padding-right:10px'>%2</td><td><b>%3</b></td></tr>")
        .arg(muted, k, v.toHtmlEscaped());
  };
  QString html = QStringLiteral("<table>");
  html += row(tr("File"), QFileInfo(QString::fromStdString(r.source_path)).fileName());
  html += row(tr("Format"), QString::fromStdString(r.format));
  if (!r.sensor_id.empty()) html += row(tr("Sensor"), QString::fromStdString(r.sensor_id));
  html += row(tr("Rate"), tr("%1 Hz").arg(r.rate_hz, 0, 'g', 6));
  html += row(tr("Samples"), QString::number(r.n()));
  html += row(tr("Duration"), tr("%1 s").arg(r.duration_s(), 0, 'f', 2));
  html += row(tr("Time stamps"), QString::fromStdString(core::timingSummary(core::analyseTiming(r))));
  html += row(tr("Units"),
              QStringLiteral("acc %1 · gyr %2").arg(pretty(r.units.acc), pretty(r.units.gyr)));
  html += row(tr("Reference"), QString::fromLatin1(cr::referenceLabel(m_reference)));
  if (m_session) {
    html += row(tr("Protocol"), QString::fromStdString(m_session->protocol_name));
    html += row(tr("Steps"), QString::number(m_session->rows.size()));
  }
  html += QStringLiteral("</table>");
  for (const QString& p : problems)
    html += QStringLiteral("<p style='color:%1'>%2</p>")
                .arg(Theme::instance()->statusColour(Theme::Status::Error).name(), p.toHtmlEscaped());
  for (const auto& w : r.warnings)
    html += QStringLiteral("<p style='color:%1'>%2</p>")
                .arg(Theme::instance()->statusColour(Theme::Status::Warning).name(),
                     QString::fromStdString(w.message).toHtmlEscaped());
  m_info->setText(html);
  m_side->setTabEnabled(m_side->indexOf(m_sessionTab), m_session != nullptr);
  m_status = problems.join(QLatin1Char('\n'));
  m_statusLabel->setText(m_status);
  recompute();
  updateCursorViews();
}

void ReplayWorkspace::rebuildSignalPlots() {
  const auto& rec = m_work;
  m_empty->setVisible(!rec);
  if (!rec) return;
  const bool gyrDeg = rec->units.gyr == "rad/s";
  m_acc->setValueLabel(tr("acc (%1)").arg(pretty(rec->units.acc)));
  m_gyr->setValueLabel(tr("gyr (%1)").arg(gyrDeg ? QStringLiteral("°/s") : pretty(rec->units.gyr)));
  const bool keep = m_acc->isVisible() && m_acc->pointsLoaded() > 0 &&
                    m_acc->timeRangeUpper() <= rec->t_s.back() + 1.0;
  m_acc->setSeries(vecSeries(rec, rec->acc_m_s2, QStringLiteral("acc"), 1.0), keep);
  m_gyr->setSeries(
      vecSeries(rec, rec->gyr_rad_s, QStringLiteral("gyr"), gyrDeg ? core::math::kDegPerRad : 1.0),
      keep);
  const bool hasMag = rec->mag_uT.size() == rec->n() && rec->n() > 0;
  if (hasMag) {
    m_mag->setValueLabel(
        tr("mag (%1)").arg(rec->format == "hdf5-broad" ? QStringLiteral("µT") : tr("raw")));
    m_mag->setSeries(vecSeries(rec, rec->mag_uT, QStringLiteral("mag"), 1.0), keep);
  } else {
    m_mag->setSeries({});
  }
  m_acc->show();
  m_gyr->show();
  m_mag->setVisible(hasMag);
  for (auto* p : {m_acc, m_gyr, m_mag, m_error}) applyBands(p);
  if (!keep) m_acc->showAll();
  for (auto* p : {m_acc, m_gyr, m_mag}) p->fitValueAxis();
}

void ReplayWorkspace::applyBands(TimeSeriesPlot* plot) {
  plot->clearBands();
  if (!m_work) return;
  if (m_session) {
    for (const auto& r : m_session->rows) {
      if (!r.hasSpan() || r.status != core::session::StepStatus::kDone) continue;
      bool isStatic = true;
      if (m_session->protocol && r.step < m_session->protocol->steps.size())
        isStatic = m_session->protocol->steps[r.step].kind == core::protocols::StepKind::Static;
      plot->addBand(r.t0_s, r.t1_s, QString::fromStdString(r.id),
                    isStatic ? QColor(70, 120, 200) : QColor(230, 140, 30));
    }
  } else {
    for (const auto& s : m_work->sections)
      if (s.start < m_work->n() && s.end > s.start)
        plot->addBand(m_work->t_s[s.start], m_work->t_s[std::min(s.end, m_work->n()) - 1],
                      QString::fromStdString(s.label), QColor(70, 120, 200));
  }
  if (plot == m_error)
    for (const auto& [a, b] : unscoredRuns(*m_work))
      plot->addBand(a, b, QString(), QColor(150, 150, 150));
  plot->setSelection(m_selA, m_selB);
}

void ReplayWorkspace::rebuildSessionPanel() {
  m_steps->setRowCount(0);
  m_log->clear();
  {
    const QSignalBlocker block(m_logKind);
    const QVariant was = m_logKind->currentData();
    m_logKind->clear();
    m_logKind->addItem(tr("every entry"), QVariant());
    if (m_session) {
      std::map<cr::LogKind, int> count;
      for (const auto& e : m_session->log) ++count[e.kind];
      for (const cr::LogKind k : cr::kLogKinds)
        if (count[k] > 0)
          m_logKind->addItem(
              QStringLiteral("%1 (%2)").arg(QLatin1String(cr::logKindName(k))).arg(count[k]),
              static_cast<int>(k));
    }
    const int keep = was.isValid() ? m_logKind->findData(was) : 0;
    m_logKind->setCurrentIndex(std::max(0, keep));
  }
  if (!m_session) return;
  m_steps->setRowCount(static_cast<int>(m_session->rows.size()));
  for (std::size_t i = 0; i < m_session->rows.size(); ++i) {
    const auto& r = m_session->rows[i];
    const int row = static_cast<int>(i);
    const auto put = [&](int col, const QString& text) {
      auto* item = new QTableWidgetItem(text);
      if (col == 2) item->setForeground(statusColour(r.status));  // others: the palette's text
      m_steps->setItem(row, col, item);
    };
    put(0, QString::fromStdString(r.id));
    put(1, QString::number(r.repetition + 1));
    put(2, QString::fromLatin1(core::session::toString(r.status).data()));
    put(3, std::isfinite(r.t0_s) ? fmtTime(r.t0_s) : QStringLiteral("–"));
    put(4, std::isfinite(r.t1_s) ? fmtTime(r.t1_s) : QStringLiteral("–"));
    put(5, QString::fromStdString(r.note));
  }
  m_steps->resizeColumnsToContents();
  for (const auto& e : m_session->log) {
    const QString when =
        std::isfinite(e.t_s) ? QStringLiteral("%1 s").arg(e.t_s, 0, 'f', 2) : QStringLiteral("–");
    auto* item = new QListWidgetItem(
        QStringLiteral("%1  [%2]  %3")
            .arg(when, QLatin1String(cr::logKindName(e.kind)), QString::fromStdString(e.text)),
        m_log);
    item->setData(Qt::UserRole, e.t_s);
    item->setData(Qt::UserRole + 1, static_cast<int>(e.kind));
    switch (e.kind) {
      case cr::LogKind::Redo:
        item->setForeground(QColor(180, 40, 40));
        break;
      case cr::LogKind::Skip:
        item->setForeground(QColor(190, 110, 0));
        break;
      case cr::LogKind::Gap:
      case cr::LogKind::Warning:
        item->setForeground(QColor(160, 90, 0));
        break;
      case cr::LogKind::Hold:
        item->setForeground(QColor(150, 60, 150));
        break;
      case cr::LogKind::Event:
        item->setForeground(QColor(60, 60, 140));
        break;
      case cr::LogKind::Marker:
        item->setForeground(QColor(20, 120, 130));
        break;
      case cr::LogKind::Step:
      case cr::LogKind::Note:
        break;
    }
  }
  applyLogFilter();
}

void ReplayWorkspace::setLogFilter(std::optional<cr::LogKind> kind) {
  const int i = kind ? m_logKind->findData(static_cast<int>(*kind)) : 0;
  if (i >= 0) m_logKind->setCurrentIndex(i);
  applyLogFilter();
}

void ReplayWorkspace::applyLogFilter() {
  const QVariant want = m_logKind->currentData();
  for (int i = 0; i < m_log->count(); ++i) {
    QListWidgetItem* item = m_log->item(i);
    item->setHidden(want.isValid() && item->data(Qt::UserRole + 1).toInt() != want.toInt());
  }
}

// ---- Filters --------------------------------------------------------------------------------

void ReplayWorkspace::setFilters(const std::vector<cr::FilterChoice>& filters) {
  {
    const QSignalBlocker block(m_filterPanel);
    m_filterPanel->setChoices(filters);
  }
  recompute();
}

std::vector<cr::FilterChoice> ReplayWorkspace::filters() const { return m_filterPanel->choices(); }

void ReplayWorkspace::scheduleRecompute() { m_debounce.start(); }

void ReplayWorkspace::recompute() {
  m_debounce.stop();
  if (!m_work) return;
  const auto choices = m_filterPanel->choices();
  if (!m_work->units.isSi()) {
    m_runs.cancelAll();
    m_pending = false;
    m_tracks.clear();
    m_status = tr("The filters need acc in m/s² and gyr in rad/s: this recording is in %1 / %2. "
                  "Apply a calibration.")
                   .arg(pretty(m_work->units.acc), pretty(m_work->units.gyr));
    m_statusLabel->setText(m_status);
    rebuildTrackPlots();
    return;
  }
  std::vector<cr::FilterChoice> missing;
  for (const auto& c : choices)
    if (!m_cache.count(choiceKey(c))) missing.push_back(c);
  if (missing.empty()) {
    m_runs.cancelAll();
    m_pending = false;
    onRuns(0, std::vector<cr::FilterTrack>{});
    return;
  }
  m_pending = true;
  QStringList names;
  for (const auto& c : missing) names << QString::fromStdString(c.name);
  m_status = tr("Computing %1…").arg(names.join(QStringLiteral(", ")));
  m_statusLabel->setText(m_status);
  // BROAD trials start as `broad` does (first acc and mag sample, ENU heading), so that its
  // RMSE is reproduced and 6D ghosts share the optical reference's heading; else the thesis'
  // median of the first 100 samples.
  const auto init = m_reference == cr::ReferenceKind::Broad ? core::filters::InitMode::BroadFirst
                                                            : core::filters::InitMode::Median100;
  QPointer<ReplayWorkspace> self(this);
  m_wanted = m_runs.submit(
      m_work, m_session, missing, init,
      [self](std::uint64_t gen, core::Result<std::vector<cr::FilterTrack>> result) {
        auto shared =
            std::make_shared<core::Result<std::vector<cr::FilterTrack>>>(std::move(result));
        QMetaObject::invokeMethod(
            self.data(),
            [self, gen, shared] {
              if (self) self->onRuns(gen, std::move(*shared));
            },
            Qt::QueuedConnection);
      });
}

void ReplayWorkspace::onRuns(std::uint64_t generation,
                             core::Result<std::vector<cr::FilterTrack>> result) {
  if (generation != 0 && generation != m_wanted) return;  // a stale run
  m_pending = false;
  if (!result) {
    m_status = tr("Filter run failed: %1").arg(QString::fromStdString(result.error().message));
    m_statusLabel->setText(m_status);
    return;
  }
  for (auto& t : *result) {
    const std::string key = choiceKey(t.choice);
    m_cache[key] = std::make_shared<const cr::FilterTrack>(std::move(t));
  }
  m_tracks.clear();
  for (const auto& c : m_filterPanel->choices())
    if (auto it = m_cache.find(choiceKey(c)); it != m_cache.end()) m_tracks.push_back(it->second);
  // Keep the cache to what is chosen and the previous values (switching back is instant).
  if (m_cache.size() > 12) {
    std::map<std::string, std::shared_ptr<const cr::FilterTrack>> keep;
    for (const auto& t : m_tracks) keep[choiceKey(t->choice)] = t;
    m_cache.swap(keep);
  }
#if defined(__GLIBC__)
  // The runs' temporaries (an hour of samples several times over) go back to the system.
  malloc_trim(0);
#endif
  m_status = m_tracks.empty() ? tr("Choose filters to compare in the list above.") : QString();
  if (m_runs.cancelledRuns() > 0 && !m_tracks.empty())
    m_status =
        tr("%n outdated run(s) cancelled", nullptr, static_cast<int>(m_runs.cancelledRuns()));
  m_statusLabel->setText(m_status);
  rebuildTrackPlots();
  updateMetrics();
  updateCursorViews();
  emit tracksChanged();
}

void ReplayWorkspace::rebuildTrackPlots() {
  // One orientation plot per track (reused), then the error plot.
  while (m_oriPlots.size() > m_tracks.size()) {
    delete m_oriPlots.back();
    m_oriPlots.pop_back();
  }
  const bool keep = m_acc->isVisible() && m_acc->pointsLoaded() > 0;
  const double t0 = m_acc->timeRangeLower(), t1 = m_acc->timeRangeUpper();
  while (m_oriPlots.size() < m_tracks.size()) {
    auto* p = new TimeSeriesPlot(QString(), QString(), m_plotHost);
    p->setMinimumHeight(130);
    m_plotLayout->insertWidget(m_plotLayout->indexOf(m_error), p, 1);
    connect(p, &TimeSeriesPlot::clickedAt, this, [this](double t) { setCursor(t); });
    attachRangeDrag(p);
    m_acc->linkTimeAxis(p);
    applyBands(p);
    m_oriPlots.push_back(p);
  }
  const auto& rec = m_work;
  for (std::size_t k = 0; k < m_tracks.size(); ++k) {
    const auto& tr_ = m_tracks[k];
    TimeSeriesPlot* p = m_oriPlots[k];
    applyBands(p);
    const QColor c = ReplayFilterPanel::colour(tr_->choice.name);
    std::vector<TimeSeriesPlot::Series> s;
    if (!tr_->q_ES.empty() && tr_->q_ES.size() == rec->n()) {
      if (m_euler) {
        auto e = std::make_shared<std::array<std::vector<double>, 3>>();
        for (auto& v : *e) v.resize(tr_->q_ES.size());
        for (std::size_t i = 0; i < tr_->q_ES.size(); ++i) {
          const auto a = core::math::toEulerZyxDeg(tr_->q_ES[i]);
          (*e)[0][i] = a.roll_deg;
          (*e)[1][i] = a.pitch_deg;
          (*e)[2][i] = a.yaw_deg;
        }
        const QString names[3] = {tr("roll"), tr("pitch"), tr("yaw")};
        const QColor cols[3] = {kX, kY, kZ};
        for (int a = 0; a < 3; ++a)
          s.push_back(
              {names[a], cols[a],
               std::make_shared<Env>(
                   rec->t_s, Env::Channel{(*e)[static_cast<std::size_t>(a)].data(), 1, 1.0}, e)});
        p->setValueLabel(tr("Euler ZYX (°)"));
      } else {
        const double* base = tr_->q_ES.front().coeffs().data();  // x, y, z, w per sample
        const QString names[4] = {QStringLiteral("q_w"), QStringLiteral("q_x"),
                                  QStringLiteral("q_y"), QStringLiteral("q_z")};
        const int offs[4] = {3, 0, 1, 2};
        const QColor cols[4] = {kW, kX, kY, kZ};
        for (int a = 0; a < 4; ++a)
          s.push_back({names[a], cols[a],
                       std::make_shared<Env>(rec->t_s, Env::Channel{base + offs[a], 4, 1.0}, tr_)});
        p->setValueLabel(tr("q_ES"));
      }
    }
    p->setTitle(tr("%1 · orientation").arg(QString::fromStdString(tr_->choice.name)),
                c.darker(120));
    p->setSeries(s, true);
    p->setTimeRange(t0, t1);
    p->fitValueAxis();
    p->show();
  }
  // Error plot: one line per filter in its colour.
  std::vector<TimeSeriesPlot::Series> es;
  for (const auto& t : m_tracks)
    if (t->error_deg.size() == rec->n() && t->n_scored > 0)
      es.push_back({QString::fromStdString(t->choice.name),
                    ReplayFilterPanel::colour(t->choice.name),
                    std::make_shared<Env>(rec->t_s, Env::Channel{t->error_deg.data(), 1, 1.0}, t)});
  // Beside the truth or BROAD's reference: the error against the expected pose of each static
  // step, dashed in the filter's colour.
  bool anyPose = false;
  for (const auto& t : m_tracks)
    if (t->pose_error_deg.size() == rec->n() && t->pose_n_scored > 0) {
      anyPose = true;
      es.push_back(
          {tr("%1 · pose").arg(QString::fromStdString(t->choice.name)),
           ReplayFilterPanel::colour(t->choice.name).darker(130),
           std::make_shared<Env>(rec->t_s, Env::Channel{t->pose_error_deg.data(), 1, 1.0}, t),
           Qt::DashLine});
    }
  QString errTitle = tr("Error · %1").arg(QString::fromLatin1(cr::referenceLabel(m_reference)));
  if (anyPose)
    errTitle += tr(" · dashed: %1")
                    .arg(QString::fromLatin1(cr::referenceLabel(cr::ReferenceKind::ExpectedPose)));
  m_error->setTitle(errTitle);
  m_error->setSeries(es, true);
  m_error->setVisible(m_reference != cr::ReferenceKind::None && !es.empty());
  if (keep) {
    m_error->setTimeRange(t0, t1);
    // The error axis starts at 0: the size of an error is what counts.
    m_error->fitValueAxis();
    QCustomPlot* cp = m_error->plot();
    cp->yAxis->setRangeLower(0.0);
    cp->replot(QCustomPlot::rpQueuedReplot);
  }
  // Room for every plot: the scroll area scrolls only when they would get too small.
  const int shown = static_cast<int>(plots().size());
  m_plotHost->setMinimumHeight(shown * 130);
}

void ReplayWorkspace::updateMetrics() {
  m_errBox->setVisible(m_reference != cr::ReferenceKind::None);
  m_errBox->setToolTip(QString::fromLatin1(cr::referenceLabel(m_reference)));
  QString legend;
  for (const auto& t : m_tracks)
    legend += QStringLiteral("<span style='color:%1'>&#9632;</span>&nbsp;%2&nbsp;&nbsp; ")
                  .arg(ReplayFilterPanel::colour(t->choice.name).name(),
                       QString::fromStdString(t->choice.name));
  const bool gimbal = m_view->apparatus() != widgets::Apparatus::Sensor;
  const bool solid = !gimbal && (m_work && (m_work->true_q_ES.size() == m_work->n() ||
                                            m_work->ref_q_ES.size() == m_work->n()));
  m_ghostLegend->setText(tr("<small>%1%2</small>")
                             .arg(gimbal  ? tr("gimbal at the step's setting · ghosts: ")
                                  : solid ? tr("solid: reference · ghosts: ")
                                          : tr("ghosts: "),
                                  legend.isEmpty() ? tr("none") : legend));
  m_metrics->setRowCount(static_cast<int>(m_tracks.size()));
  const QString refTip = QString::fromLatin1(cr::referenceLabel(m_reference));
  m_metrics->horizontalHeaderItem(1)->setToolTip(refTip);
  bool anyThesis = false, anyPose = false;
  const auto sel = selectionSamples();
  const bool haveSel = sel.second > sel.first;
  for (std::size_t k = 0; k < m_tracks.size(); ++k) {
    const auto& t = *m_tracks[k];
    const int row = static_cast<int>(k);
    auto* name = new QTableWidgetItem(QString::fromStdString(t.choice.name));
    name->setForeground(ReplayFilterPanel::colour(t.choice.name).darker(110));
    m_metrics->setItem(row, 0, name);
    m_metrics->setItem(
        row, 1,
        new QTableWidgetItem(std::isfinite(t.rmse_deg) ? QString::number(t.rmse_deg, 'f', 3)
                                                       : QStringLiteral("–")));
    m_metrics->item(row, 1)->setToolTip(refTip);
    m_metrics->setItem(row, 2, new QTableWidgetItem(QString::number(t.n_scored)));
    const bool pose = std::isfinite(t.pose_rmse_deg);
    anyPose = anyPose || pose;
    m_metrics->setItem(row, 3,
                       new QTableWidgetItem(pose ? QString::number(t.pose_rmse_deg, 'f', 3)
                                                 : QStringLiteral("–")));
    m_metrics->item(row, 3)->setToolTip(
        tr("%1: %n samples", nullptr, static_cast<int>(t.pose_n_scored))
            .arg(QString::fromLatin1(cr::referenceLabel(cr::ReferenceKind::ExpectedPose))));
    m_metrics->setItem(
        row, 4,
        new QTableWidgetItem(t.thesis_rmse_deg ? QString::number(*t.thesis_rmse_deg, 'f', 3)
                                               : QStringLiteral("–")));
    if (t.thesis_rmse_deg) {
      anyThesis = true;
      m_metrics->item(row, 4)->setToolTip(tr("RMSE over the steps of the %1 method's error angle")
                                              .arg(QString::fromStdString(t.thesis_method)));
    }
    if (haveSel) {
      const auto [r, m] = cr::rmseOver(t.error_deg, sel.first, sel.second);
      m_metrics->setItem(row, 5,
                         new QTableWidgetItem(std::isfinite(r) ? QString::number(r, 'f', 3)
                                                               : QStringLiteral("–")));
      m_metrics->item(row, 5)->setToolTip(
          tr("%1 in %2–%3 s: %n samples scored", nullptr, static_cast<int>(m))
              .arg(refTip, fmtTime(std::min(m_selA, m_selB)), fmtTime(std::max(m_selA, m_selB))));
    }
  }
  m_metrics->setColumnHidden(3, !anyPose);
  m_metrics->setColumnHidden(4, !anyThesis);
  m_metrics->setColumnHidden(5, !haveSel);
}

// ---- Cursor, play, selection ----------------------------------------------------------------

void ReplayWorkspace::setCursor(double t) {
  m_clock.seek(t);
  updateCursorViews();
}

void ReplayWorkspace::play() {
  if (!m_work) return;
  m_clock.play();
  m_playElapsed.start();
  m_playTimer.start();
  m_playButton->setIcon(style()->standardIcon(QStyle::SP_MediaPause));
}

void ReplayWorkspace::pause() {
  m_clock.pause();
  m_playTimer.stop();
  m_playButton->setIcon(style()->standardIcon(QStyle::SP_MediaPlay));
}

void ReplayWorkspace::tick() {
  const double dt = static_cast<double>(m_playElapsed.nsecsElapsed()) * 1e-9;
  m_playElapsed.start();
  m_clock.advance(dt);
  if (!m_clock.playing()) pause();
  ensureCursorVisible();
  updateCursorViews();
}

void ReplayWorkspace::ensureCursorVisible() {
  if (!m_work) return;
  const double lo = m_acc->timeRangeLower(), hi = m_acc->timeRangeUpper(), t = m_clock.cursor();
  if (t >= lo && t <= hi) return;
  const double span = hi - lo;
  m_acc->setTimeRange(t - 0.1 * span, t + 0.9 * span);
}

void ReplayWorkspace::updateCursorViews() {
  const double t = m_work ? m_clock.cursor() : kNaN;
  for (auto* p : plots()) p->setCursor(t);
  if (!m_work) {
    m_timeLabel->setText(tr("<span style='color:%1'>no recording</span>")
                             .arg(Theme::instance()->mutedTextColour().name()));
    return;
  }
  QString step;
  if (m_session) {
    if (const auto row = m_session->rowAt(t)) {
      const auto& r = m_session->rows[*row];
      step = tr(" · step <b>%1</b> (repetition %2)")
                 .arg(QString::fromStdString(r.id))
                 .arg(r.repetition + 1);
      if (m_steps->currentRow() != static_cast<int>(*row)) {
        const QSignalBlocker block(m_steps);
        m_steps->setCurrentCell(static_cast<int>(*row), 0);
      }
    }
  }
  QString extra;
  if (m_clock.loop())
    extra =
        tr(" · loop %1–%2 s").arg(fmtTime(m_clock.loop()->first), fmtTime(m_clock.loop()->second));
  m_timeLabel->setText(tr("<b>%1 s</b> of %2 s · sample %3%4%5")
                           .arg(fmtTime(t), QString::number(m_clock.end(), 'f', 1))
                           .arg(m_clock.sample())
                           .arg(step, extra));
  update3d();
  emit cursorMoved(t);
}

void ReplayWorkspace::update3d() {
  if (!m_work) return;
  const std::size_t i = m_clock.sample();
  std::vector<widgets::GhostPose> ghosts;
  for (const auto& t : m_tracks) {
    if (i >= t->q_ES.size()) continue;
    const QColor c = ReplayFilterPanel::colour(t->choice.name);
    ghosts.push_back(
        {(t->heading_align * t->q_ES[i]).normalized(), c.redF(), c.greenF(), c.blueF()});
  }
  if (m_session && m_session->protocol) {
    if (const auto d = m_session->dialsAt(m_clock.cursor())) m_view->setDials(*d);
  } else {
    // The reference where there is one: the sensor as it really was.
    std::optional<core::math::Quat> ref;
    if (m_work->true_q_ES.size() == m_work->n()) ref = m_work->true_q_ES[i];
    if (m_work->ref_q_ES.size() == m_work->n() && std::isfinite(m_work->ref_q_ES[i].w()))
      ref = m_work->ref_q_ES[i];
    m_view->setSensorPose(ref);
  }
  m_view->setGhosts(ghosts);
}

void ReplayWorkspace::setSelection(double t0, double t1) {
  m_selA = t0;
  m_selB = t1;
  for (auto* p : plots()) p->setSelection(t0, t1);
  if (m_loopButton->isChecked()) setLoop(true);
  const auto [first, last] = selectionSamples();
  m_tuning->setSelection(first, last);
  updateMetrics();
}

std::pair<std::size_t, std::size_t> ReplayWorkspace::selectionSamples() const {
  if (!m_work || !std::isfinite(m_selA) || !std::isfinite(m_selB) || m_selA == m_selB)
    return {0, 0};
  const double a = std::min(m_selA, m_selB), b = std::max(m_selA, m_selB);
  const auto& t = m_work->t_s;
  const auto first = static_cast<std::size_t>(std::lower_bound(t.begin(), t.end(), a) - t.begin());
  const auto last = static_cast<std::size_t>(std::upper_bound(t.begin(), t.end(), b) - t.begin());
  return last > first ? std::make_pair(first, last) : std::make_pair(std::size_t{0}, std::size_t{0});
}

void ReplayWorkspace::attachRangeDrag(TimeSeriesPlot* plot) {
  QCustomPlot* cp = plot->plot();
  // The press comes to these slots before QCustomPlot hands it to the axis rect, so the drag
  // interaction can be chosen per press: Shift+drag pans the time axis, a plain drag selects.
  connect(cp, &QCustomPlot::mousePress, this, [this, plot, cp](QMouseEvent* e) {
    const bool pan = e->modifiers().testFlag(Qt::ShiftModifier);
    cp->setInteraction(QCP::iRangeDrag, pan);
    m_drag = {};
    if (!m_work || pan || e->button() != Qt::LeftButton) return;
    if (!cp->axisRect()->rect().contains(e->position().toPoint())) return;
    m_drag.plot = plot;
    m_drag.x0 = e->position().x();
    m_drag.t0 = std::clamp(cp->xAxis->pixelToCoord(m_drag.x0), m_clock.begin(), m_clock.end());
  });
  connect(cp, &QCustomPlot::mouseMove, this, [this, plot, cp](QMouseEvent* e) {
    if (m_drag.plot != plot || !e->buttons().testFlag(Qt::LeftButton)) return;
    // A few pixels of slack: a click that shakes a little is still a click.
    if (!m_drag.selecting && std::abs(e->position().x() - m_drag.x0) < 4.0) return;
    m_drag.selecting = true;
    const double t =
        std::clamp(cp->xAxis->pixelToCoord(e->position().x()), m_clock.begin(), m_clock.end());
    setSelection(m_drag.t0, t);
    if (m_clock.loop()) updateCursorViews();
  });
  connect(cp, &QCustomPlot::mouseRelease, this, [this, plot, cp](QMouseEvent*) {
    if (m_drag.plot == plot && m_drag.selecting && std::isfinite(m_selA) && std::isfinite(m_selB))
      setSelection(std::min(m_selA, m_selB), std::max(m_selA, m_selB));
    m_drag = {};
    cp->setInteraction(QCP::iRangeDrag, true);
  });
}

void ReplayWorkspace::setLoop(bool on) {
  const bool have = std::isfinite(m_selA) && std::isfinite(m_selB) && m_selA != m_selB;
  if (on && have) {
    m_clock.setLoop(std::make_pair(m_selA, m_selB));
  } else {
    m_clock.setLoop(std::nullopt);
  }
  {
    const QSignalBlocker block(m_loopButton);
    m_loopButton->setChecked(m_clock.loop().has_value());
  }
  updateCursorViews();
}

void ReplayWorkspace::setEuler(bool on) {
  if (m_euler == on) return;
  m_euler = on;
  {
    const QSignalBlocker block(m_oriMode);
    m_oriMode->setCurrentIndex(on ? 1 : 0);
  }
  rebuildTrackPlots();
  updateCursorViews();
}

void ReplayWorkspace::zoomToSelection() {
  if (!std::isfinite(m_selA) || !std::isfinite(m_selB) || m_selA == m_selB) return;
  const double a = std::min(m_selA, m_selB), b = std::max(m_selA, m_selB), pad = 0.05 * (b - a);
  m_acc->setTimeRange(a - pad, b + pad);
  for (auto* p : plots()) p->fitValueAxis();
}

void ReplayWorkspace::showAllTime() {
  if (!m_work) return;
  m_acc->showAll();
  for (auto* p : plots()) p->fitValueAxis();
}

void ReplayWorkspace::keyPressEvent(QKeyEvent* e) {
  const bool shift = e->modifiers().testFlag(Qt::ShiftModifier);
  const double rate = m_work && m_work->rate_hz > 0 ? m_work->rate_hz : 100.0;
  switch (e->key()) {
    case Qt::Key_Space:
      m_clock.playing() ? pause() : play();
      break;
    case Qt::Key_Left:
      m_clock.stepFrames(shift ? -static_cast<long>(std::lround(rate)) : -1);
      break;
    case Qt::Key_Right:
      m_clock.stepFrames(shift ? static_cast<long>(std::lround(rate)) : 1);
      break;
    case Qt::Key_PageUp:
      m_clock.jumpPrevious(m_marks);
      break;
    case Qt::Key_PageDown:
      m_clock.jumpNext(m_marks);
      break;
    case Qt::Key_Home:
      m_clock.seek(m_clock.begin());
      break;
    case Qt::Key_End:
      m_clock.seek(m_clock.end());
      break;
    case Qt::Key_Plus:
    case Qt::Key_Equal:
      m_clock.faster();
      m_speed->setValue(m_clock.speed());
      break;
    case Qt::Key_Minus:
      m_clock.slower();
      m_speed->setValue(m_clock.speed());
      break;
    case Qt::Key_I:
      setSelection(m_clock.cursor(),
                   std::isfinite(m_selB) && m_selB > m_clock.cursor() ? m_selB : kNaN);
      break;
    case Qt::Key_O:
      setSelection(std::isfinite(m_selA) ? m_selA : m_clock.begin(), m_clock.cursor());
      break;
    case Qt::Key_L:
      setLoop(!m_clock.loop().has_value());
      break;
    case Qt::Key_Z:
      zoomToSelection();
      break;
    case Qt::Key_A:
      showAllTime();
      break;
    case Qt::Key_Q:
      setEuler(!m_euler);
      break;
    case Qt::Key_Escape:
      setSelection(kNaN, kNaN);
      setLoop(false);
      break;
    default:
      QWidget::keyPressEvent(e);
      return;
  }
  ensureCursorVisible();
  updateCursorViews();
  e->accept();
}

std::vector<TimeSeriesPlot*> ReplayWorkspace::plots() const {
  std::vector<TimeSeriesPlot*> out;
  if (!m_work) return out;
  out.push_back(m_acc);
  out.push_back(m_gyr);
  if (!m_mag->isHidden()) out.push_back(m_mag);
  for (auto* p : m_oriPlots) out.push_back(p);
  if (!m_error->isHidden()) out.push_back(m_error);
  return out;
}

TimeSeriesPlot* ReplayWorkspace::orientationPlot(std::size_t k) const {
  return k < m_oriPlots.size() ? m_oriPlots[k] : nullptr;
}

QString ReplayWorkspace::statusText() const { return m_status; }

// ---- Calibration ----------------------------------------------------------------------------

core::Result<void> ReplayWorkspace::setCalibration(
    std::optional<core::calibration::CalibrationInfo> cal, const QString& label) {
  if (!m_original) return core::fail(core::ErrorKind::State, "no recording open");
  if (cal) {
    auto applied = core::calibration::applyCalibration(*m_original, *cal);
    if (!applied) return std::unexpected(applied.error());
  }
  m_cal = std::move(cal);
  m_calLabel = label;
  m_calApply->setEnabled(m_cal.has_value());
  m_calStatus->setText(m_cal ? label : tr("none"));
  {
    const QSignalBlocker block(m_calApply);
    m_calApply->setChecked(m_cal.has_value());
  }
  setCalibrationApplied(m_cal.has_value());
  return {};
}

void ReplayWorkspace::setCalibrationApplied(bool on) {
  if (!m_original) return;
  on = on && m_cal.has_value();
  m_calApplied = on;
  if (on) {
    auto applied = core::calibration::applyCalibration(*m_original, *m_cal);
    if (!applied) {
      m_status = QString::fromStdString(applied.error().message);
      m_statusLabel->setText(m_status);
      return;
    }
    m_work = std::make_shared<const core::Recording>(std::move(*applied));
  } else {
    m_work = m_original;
  }
  {
    const QSignalBlocker block(m_calApply);
    m_calApply->setChecked(on);
  }
  m_cache.clear();
  m_tracks.clear();
  m_clock = [&] {
    cr::ReplayClock c(m_work->t_s);
    c.seek(m_clock.cursor());
    c.setSpeed(m_clock.speed());
    return c;
  }();
  rebuildSignalPlots();
  rebuildTrackPlots();
  recompute();
  updateCursorViews();
}

core::Result<void> ReplayWorkspace::setGimbalModel(
    std::optional<core::gimbal::GimbalErrors> gimbal, const QString& label) {
  if (!m_session) return core::fail(core::ErrorKind::State, "no session open (no steps)");
  if (gimbal)
    if (const auto bad = gimbal->validate(); !bad.empty())
      return core::fail(core::ErrorKind::Format, "gimbal model: " + bad.front());
  auto s = std::make_shared<cr::SessionTimeline>(*m_session);
  s->gimbal = std::move(gimbal);
  m_session = std::move(s);
  m_gimbalStatus->setText(m_session->gimbal ? tr("expected poses: %1").arg(label)
                                            : tr("expected poses: ideal gimbal"));
  m_cache.clear();
  m_tracks.clear();
  rebuildTrackPlots();
  recompute();
  return {};
}

void ReplayWorkspace::chooseGimbalFile() {
  const QString path = settings::openFileName(this, QStringLiteral("replay-workspace-gimbal"),
                                              tr("Gimbal model"), tr("Gimbal model (*.json)"));
  if (path.isEmpty()) return;
  auto read = core::gimbal::readGimbalFile(path.toStdString());
  if (!read) {
    QMessageBox::warning(this, tr("Gimbal model"), QString::fromStdString(read.error().message));
    return;
  }
  if (auto r = setGimbalModel(*read, QFileInfo(path).fileName()); !r)
    QMessageBox::warning(this, tr("Gimbal model"), QString::fromStdString(r.error().message));
}

void ReplayWorkspace::chooseCalibrationFile() {
  const QString path = settings::openFileName(this, QStringLiteral("replay-workspace-calibration"), tr("Calibration"), tr("Calibration JSON (*.json)"));
  if (path.isEmpty()) return;
  auto read = core::calibration::readCalibrationFile(path.toStdString());
  if (!read) {
    QMessageBox::warning(this, tr("Calibration"), QString::fromStdString(read.error().message));
    return;
  }
  if (auto r = setCalibration(read->info, QFileInfo(path).fileName()); !r)
    QMessageBox::warning(this, tr("Calibration"), QString::fromStdString(r.error().message));
}

void ReplayWorkspace::calibrationFromStore() {
  if (!m_original) return;
  const QString root = QSettings()
                           .value(QStringLiteral("calibration/storeRoot"),
                                  QDir::home().filePath(QStringLiteral("GimbalLab/calibrations")))
                           .toString();
  const core::calibration::CalibrationStore store(root.toStdString());
  auto found = store.closestForRecording(*m_original);
  if (!found) {
    QMessageBox::information(this, tr("Calibration"),
                             QString::fromStdString(found.error().message));
    return;
  }
  auto read = core::calibration::readCalibrationFile(found->path);
  if (!read) {
    QMessageBox::warning(this, tr("Calibration"), QString::fromStdString(read.error().message));
    return;
  }
  if (auto r = setCalibration(
          read->info,
          tr("store: %1").arg(QFileInfo(QString::fromStdString(found->path)).fileName()));
      !r)
    QMessageBox::warning(this, tr("Calibration"), QString::fromStdString(r.error().message));
}

// ---- Export ---------------------------------------------------------------------------------

core::Result<void> ReplayWorkspace::exportRangeCsv(const QString& path) const {
  if (!m_work) return core::fail(core::ErrorKind::State, "no recording open");
  double a = m_selA, b = m_selB;
  if (!std::isfinite(a) || !std::isfinite(b) || a == b) {
    a = m_acc->timeRangeLower();
    b = m_acc->timeRangeUpper();
  }
  if (a > b) std::swap(a, b);
  const auto& t = m_work->t_s;
  const auto first = static_cast<std::size_t>(std::lower_bound(t.begin(), t.end(), a) - t.begin());
  const auto last = static_cast<std::size_t>(std::upper_bound(t.begin(), t.end(), b) - t.begin());
  if (last <= first)
    return core::fail(core::ErrorKind::Usage, "the range " + std::to_string(a) + " .. " +
                                                  std::to_string(b) + " s holds no samples");
  std::vector<cr::FilterTrack> tracks;
  for (const auto& tr_ : m_tracks) tracks.push_back(*tr_);
  const core::Recording out = cr::exportRange(*m_work, first, last, tracks);
  core::io::CsvWriteOptions opt;
  opt.all_channels = true;
  return core::io::writeRecordingCsv(out, path.toStdString(), opt);
}

core::Result<void> ReplayWorkspace::savePlot(TimeSeriesPlot* plot, const QString& path) {
  QCustomPlot* cp = plot->plot();
  const QString ext = QFileInfo(path).suffix().toLower();
  const int w = std::max(cp->width(), 800), h = std::max(cp->height(), 300);
  if (ext != QLatin1String("png") && ext != QLatin1String("pdf") && ext != QLatin1String("svg"))
    return core::fail(core::ErrorKind::Usage,
                      path.toStdString() + ": the plot is saved as .png, .svg or .pdf");
  // Drawn into a temporary file beside the target, renamed when complete (core/atomic_file).
  return core::writeFileAtomicVia(path.toStdString(), [&](const std::string& temp_path) -> core::Result<void> {
  const QString temp = QString::fromStdString(temp_path);
  bool ok = false;
  if (ext == QLatin1String("png")) {
    ok = cp->savePng(temp, w, h, 2.0);
  } else if (ext == QLatin1String("pdf")) {
    ok = cp->savePdf(temp, w, h);
  } else {
    QSvgGenerator gen;
    gen.setFileName(temp);
    gen.setSize(QSize(w, h));
    gen.setViewBox(QRect(0, 0, w, h));
    gen.setTitle(plot->windowTitle());
    QCPPainter painter;
    if (painter.begin(&gen)) {
      cp->toPainter(&painter, w, h);
      ok = painter.end();
    }
  }
  if (!ok) return core::fail(core::ErrorKind::Io, path.toStdString() + ": cannot write the plot");
  return {};
  });
}

core::Result<QStringList> ReplayWorkspace::saveAllPlots(const QString& dir,
                                                        const QString& ext) const {
  QStringList files;
  QDir d(dir);
  if (!d.exists() && !QDir().mkpath(dir))
    return core::fail(core::ErrorKind::Io, dir.toStdString() + ": cannot create the folder");
  std::vector<std::pair<TimeSeriesPlot*, QString>> all{{m_acc, QStringLiteral("acc")},
                                                       {m_gyr, QStringLiteral("gyr")}};
  if (!m_mag->isHidden()) all.emplace_back(m_mag, QStringLiteral("mag"));
  for (std::size_t k = 0; k < m_oriPlots.size() && k < m_tracks.size(); ++k)
    all.emplace_back(m_oriPlots[k], QStringLiteral("orientation_%1_%2")
                                        .arg(k + 1)
                                        .arg(QString::fromStdString(m_tracks[k]->choice.name)));
  if (!m_error->isHidden()) all.emplace_back(m_error, QStringLiteral("error"));
  for (const auto& [plot, name] : all) {
    const QString path = d.filePath(name + QLatin1Char('.') + ext);
    if (auto r = savePlot(plot, path); !r) return std::unexpected(r.error());
    files << path;
  }
  return files;
}

core::Result<void> ReplayWorkspace::save3dView(const QString& path) const {
  m_view->render();
  const QImage img = m_view->grabFramebuffer();
  return core::writeFileAtomicVia(path.toStdString(), [&](const std::string& temp) -> core::Result<void> {
    if (img.isNull() || !img.save(QString::fromStdString(temp), "PNG"))
      return core::fail(core::ErrorKind::Io, path.toStdString() + ": cannot write the 3D view");
    return {};
  });
}

void ReplayWorkspace::exportReport() {
  if (!m_original) return;
  const std::string path = m_original->source_path;
  // A session's report has its metadata, step log and stored results; any other recording is
  // reported as its raw data with its sections and the errors of the compared filters.
  if (m_session && !path.empty()) {
    exportReportDialog(this, path);
    return;
  }
  ReportInputs in;
  const std::string name = path.empty() ? std::string("recording") : QFileInfo(QString::fromStdString(path)).fileName().toStdString();
  in.title = "Replay of " + name;
  in.source = path;
  ReportInputs::RawData raw;
  raw.name = name;
  raw.recording = *m_original;
  const auto& rec = *m_original;
  for (const auto& sec : rec.sections)
    if (sec.start < sec.end && sec.end <= rec.n())
      raw.bands.push_back({rec.t_s[sec.start], rec.t_s[sec.end - 1], sec.label, TimeBand::Kind::Step});
  in.raw.push_back(std::move(raw));
  const std::string ref = cr::referenceLabel(m_reference);
  for (const auto& t : m_tracks)
    if (std::isfinite(t->rmse_deg))
      in.notes.push_back(t->choice.name + ": RMSE " + core::formatFixed(t->rmse_deg, 3) + " deg (" + ref + ", " +
                         std::to_string(t->n_scored) + " samples scored)" +
                         (t->thesis_rmse_deg ? "; thesis step RMSE " + core::formatFixed(*t->thesis_rmse_deg, 3) + " deg" : ""));
  exportReportDialog(this, in, QString::fromStdString(name) + QStringLiteral(".pdf"));
}

}  // namespace gimballab::ui
