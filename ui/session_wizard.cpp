#include "ui/session_wizard.hpp"
#include "core/json_text.hpp"

#include "core/protocols/session_engine.hpp"

#include <QCheckBox>
#include <QComboBox>
#include <QDateTime>
#include <QDir>
#include <QFileInfo>
#include <QFont>
#include <QFormLayout>
#include <QFrame>
#include <QGridLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QInputDialog>
#include <QKeyEvent>
#include <QLabel>
#include <QLineEdit>
#include <QListWidget>
#include <QMessageBox>
#include <QProgressBar>
#include <QPushButton>
#include <QSettings>
#include <QSpinBox>
#include <QSplitter>
#include <QStackedWidget>
#include <QTableWidget>
#include <QTextEdit>
#include <QTimer>
#include <QFileDialog>
#include <QVBoxLayout>
#include <chrono>
#include <cmath>

#include "core/calibration/calibration_info.hpp"
#include "core/calibration/calibration_store.hpp"
#include "core/calibration/auto_sections.hpp"
#include "core/calibration/ferraris_sections.hpp"
#include "core/io/recording_loader.hpp"
#include "core/filters/vqf.hpp"
#include "core/math/rotation.hpp"
#include "core/protocols/engine_step_log.hpp"
#include "core/protocols/simulated_stream.hpp"
#include "core/session/session_reader.hpp"
#include "core/session/session_scan.hpp"
#include "ui/device_source.hpp"
#include "widgets/dial_control.hpp"
#include "widgets/gimbal_view_3d.hpp"
#include "widgets/time_series_plot.hpp"

namespace gimballab::ui {

namespace proto = core::protocols;
namespace cal = core::calibration;
namespace ev = core::evaluation;
namespace ses = core::session;

namespace {

QString q(const std::string& s) { return QString::fromStdString(s); }

/// Background / text colour of a step status: red, yellow, green, grey.
QString statusStyle(proto::EngineStepStatus s) {
  switch (s) {
    case proto::EngineStepStatus::Active: return QStringLiteral("background:#c62828; color:white;");
    case proto::EngineStepStatus::Settling: return QStringLiteral("background:#f9a825; color:black;");
    case proto::EngineStepStatus::Done: return QStringLiteral("background:#2e7d32; color:white;");
    case proto::EngineStepStatus::Skipped: return QStringLiteral("background:#6d4c41; color:white;");
    case proto::EngineStepStatus::Redo: return QStringLiteral("background:#ad1457; color:white;");
    case proto::EngineStepStatus::Pending: break;
  }
  return QStringLiteral("background:#9e9e9e; color:white;");
}

QColor statusColor(proto::EngineStepStatus s) {
  switch (s) {
    case proto::EngineStepStatus::Active: return QColor(0xef, 0x9a, 0x9a);
    case proto::EngineStepStatus::Settling: return QColor(0xff, 0xe0, 0x82);
    case proto::EngineStepStatus::Done: return QColor(0xa5, 0xd6, 0xa7);
    case proto::EngineStepStatus::Skipped: return QColor(0xbc, 0xaa, 0xa4);
    case proto::EngineStepStatus::Redo: return QColor(0xf4, 0x8f, 0xb1);
    case proto::EngineStepStatus::Pending: break;
  }
  return QColor(Qt::white);
}

QString statusWord(proto::EngineStepStatus s) {
  switch (s) {
    case proto::EngineStepStatus::Active: return SessionWizard::tr("NOT YET");
    case proto::EngineStepStatus::Settling: return SessionWizard::tr("HOLD ON");
    case proto::EngineStepStatus::Done: return SessionWizard::tr("DONE");
    case proto::EngineStepStatus::Skipped: return SessionWizard::tr("SKIPPED");
    case proto::EngineStepStatus::Redo: return SessionWizard::tr("REDO");
    case proto::EngineStepStatus::Pending: break;
  }
  return SessionWizard::tr("WAITING");
}

/// Appends the samples of `chunk` to `all` (same tracks assumed; ground truth kept only while
/// every chunk has it).
void appendRecording(core::Recording& all, const core::Recording& chunk) {
  if (all.n() == 0 && all.t_s.empty()) {
    all = chunk;
    return;
  }
  all.t_s.insert(all.t_s.end(), chunk.t_s.begin(), chunk.t_s.end());
  all.acc_m_s2.insert(all.acc_m_s2.end(), chunk.acc_m_s2.begin(), chunk.acc_m_s2.end());
  all.gyr_rad_s.insert(all.gyr_rad_s.end(), chunk.gyr_rad_s.begin(), chunk.gyr_rad_s.end());
  if (all.true_q_ES.size() + chunk.n() == all.n() && chunk.true_q_ES.size() == chunk.n())
    all.true_q_ES.insert(all.true_q_ES.end(), chunk.true_q_ES.begin(), chunk.true_q_ES.end());
  else
    all.true_q_ES.clear();
  if (all.counter.size() + chunk.n() == all.n() && chunk.counter.size() == chunk.n())
    all.counter.insert(all.counter.end(), chunk.counter.begin(), chunk.counter.end());
  else
    all.counter.clear();
  if (all.mag_uT.size() + chunk.n() == all.n() && chunk.mag_uT.size() == chunk.n())
    all.mag_uT.insert(all.mag_uT.end(), chunk.mag_uT.begin(), chunk.mag_uT.end());
  else
    all.mag_uT.clear();
}

/// The part of a session's recording a session file can store (no reference / movement /
/// extra tracks).
core::Recording storable(const core::Recording& chunk) {
  core::Recording r = chunk;
  r.ref_q_ES.clear();
  r.movement.clear();
  r.extra.clear();
  return r;
}

QString dialText(const char* name, double deg) {
  return QStringLiteral("<div style='font-size:15pt'>%1</div><div style='font-size:40pt; font-weight:bold'>%2°</div>")
      .arg(QString::fromLatin1(name))
      .arg(deg, 0, 'f', 0);
}

}  // namespace

SessionWizard::SessionWizard(QWidget* parent) : QWidget(parent) {
  m_sim.imu = core::gimbal::ImuErrors::none();
  m_stack = new QStackedWidget(this);
  auto* lay = new QVBoxLayout(this);
  lay->setContentsMargins(0, 0, 0, 0);
  lay->addWidget(m_stack);
  m_stack->addWidget(buildSetupPage());
  m_stack->addWidget(m_stepPage = buildStepPage());
  m_stack->addWidget(buildResultPage());
  setFocusPolicy(Qt::StrongFocus);
  m_clock = [] { return static_cast<double>(QDateTime::currentMSecsSinceEpoch()) / 1000.0; };
  m_tick = new QTimer(this);
  m_tick->setInterval(100);
  connect(m_tick, &QTimer::timeout, this, [this] { pollClock(); });
}

SessionWizard::~SessionWizard() {
  if (m_sourceObj) m_sourceObj->stop();
  // The writer's destructor commits what is buffered and leaves the session open (resumable)
  // unless it was closed at the end.
}

QWidget* SessionWizard::buildSetupPage() {
  auto* page = new QWidget(this);
  auto* outer = new QVBoxLayout(page);
  auto* title = new QLabel(tr("<h1>Guided session</h1>"), page);
  outer->addWidget(title);
  auto* form = new QFormLayout;
  QSettings settings;
  m_sensor = new QLineEdit(settings.value(QStringLiteral("session/sensor")).toString(), page);
  m_sensor->setPlaceholderText(tr("e.g. 6f13"));
  m_operator = new QLineEdit(settings.value(QStringLiteral("session/operator")).toString(), page);
  m_protocol = new QComboBox(page);
  for (const auto& p : proto::loadAllProtocols())
    m_protocol->addItem(QStringLiteral("%1 — %2").arg(q(p.name), q(p.title)), q(p.name));
  m_protocolInfo = new QLabel(page);
  m_protocolInfo->setWordWrap(true);
  m_reps = new QSpinBox(page);
  m_reps->setRange(1, 50);
  m_source = new QComboBox(page);
  m_source->addItem(tr("Simulator, automatic operator, 1x"), 1.0);
  m_source->addItem(tr("Simulator, automatic operator, 10x"), 10.0);
  m_source->addItem(tr("Simulator, driven by hand through dials"), 0.0);
  m_source->addItem(tr("Serial port"), -1.0);
  m_source->addItem(tr("UDP port"), -2.0);
  m_source->addItem(tr("Sensor records internally (import its file afterwards)"), -3.0);
  m_serialPort = new QLineEdit(QStringLiteral("/dev/ttyUSB0"), page);
  m_baud = new QSpinBox(page);
  m_baud->setRange(1200, 4000000);
  m_baud->setValue(115200);
  m_profile = new QLineEdit(page);
  m_profile->setPlaceholderText(tr("device profile JSON (empty: generic, g and deg/s)"));
  m_udpPort = new QSpinBox(page);
  m_udpPort->setRange(1, 65535);
  m_udpPort->setValue(5005);
  m_calibration = new QComboBox(page);
  m_sessionDir = new QLineEdit(
      settings.value(QStringLiteral("session/dir"), QDir::home().filePath(QStringLiteral("GimbalLab/sessions"))).toString(),
      page);
  m_storeRoot = new QLineEdit(settings
                                  .value(QStringLiteral("calibration/storeRoot"),
                                         QDir::home().filePath(QStringLiteral("GimbalLab/calibrations")))
                                  .toString(),
                              page);
  form->addRow(tr("Sensor id"), m_sensor);
  form->addRow(tr("Operator"), m_operator);
  form->addRow(tr("Protocol"), m_protocol);
  form->addRow(QString(), m_protocolInfo);
  form->addRow(tr("Repetitions"), m_reps);
  form->addRow(tr("Data source"), m_source);
  form->addRow(tr("Serial port"), m_serialPort);
  form->addRow(tr("Baud rate"), m_baud);
  form->addRow(tr("Device profile"), m_profile);
  form->addRow(tr("UDP port"), m_udpPort);
  form->addRow(tr("Calibration to apply"), m_calibration);
  form->addRow(tr("Calibration store"), m_storeRoot);
  form->addRow(tr("Session folder"), m_sessionDir);
  auto* formBox = new QWidget(page);
  formBox->setLayout(form);
  formBox->setMaximumWidth(1100);
  outer->addWidget(formBox);
  m_start = new QPushButton(tr("Start session"), page);
  m_start->setStyleSheet(QStringLiteral("font-size:16pt; padding:10px;"));
  auto* resume = new QPushButton(tr("Resume last interrupted session…"), page);
  auto* row = new QHBoxLayout;
  row->addWidget(m_start);
  row->addWidget(resume);
  row->addStretch();
  outer->addLayout(row);
  outer->addStretch();
  page->setStyleSheet(QStringLiteral("QLabel, QLineEdit, QComboBox, QSpinBox { font-size:12pt; }"));

  auto protoChanged = [this] {
    const auto p = proto::findProtocol(protocolName().toStdString());
    if (!p) return;
    m_protocolInfo->setText(q(p->description));
    m_reps->setValue(std::max(1, p->repetitions));
  };
  connect(m_protocol, &QComboBox::currentIndexChanged, this, protoChanged);
  protoChanged();
  connect(m_source, &QComboBox::currentIndexChanged, this, [this] { updateSourceFields(); });
  connect(m_sensor, &QLineEdit::editingFinished, this, [this] { reloadCalibrations(); });
  connect(m_storeRoot, &QLineEdit::editingFinished, this, [this] { reloadCalibrations(); });
  connect(m_start, &QPushButton::clicked, this, [this] { start(); });
  connect(resume, &QPushButton::clicked, this, [this] {
    if (offerResume(true).isEmpty() && m_lastError.isEmpty())
      QMessageBox::information(this, tr("Resume"), tr("No interrupted session in %1.").arg(sessionDir()));
  });
  updateSourceFields();
  reloadCalibrations();
  return page;
}

QWidget* SessionWizard::buildStepPage() {
  auto* page = new QWidget(this);
  auto* grid = new QHBoxLayout(page);

  // Left: step list.
  auto* left = new QVBoxLayout;
  m_repLabel = new QLabel(page);
  m_repLabel->setStyleSheet(QStringLiteral("font-size:16pt; font-weight:bold;"));
  left->addWidget(m_repLabel);
  m_stepList = new QListWidget(page);
  m_stepList->setStyleSheet(QStringLiteral("font-size:12pt;"));
  m_stepList->setMaximumWidth(300);
  m_stepList->setFocusPolicy(Qt::NoFocus);
  m_stepList->setSelectionMode(QAbstractItemView::NoSelection);
  left->addWidget(m_stepList, 1);
  grid->addLayout(left);

  // Centre: what to do.
  auto* centre = new QVBoxLayout;
  m_stepTitle = new QLabel(page);
  m_stepTitle->setStyleSheet(QStringLiteral("font-size:20pt; font-weight:bold;"));
  centre->addWidget(m_stepTitle);
  auto* dials = new QHBoxLayout;
  for (auto*& d : m_dials) {
    d = new QLabel(page);
    d->setAlignment(Qt::AlignCenter);
    d->setFrameShape(QFrame::StyledPanel);
    d->setMinimumWidth(160);
    dials->addWidget(d);
  }
  centre->addLayout(dials);
  m_instruction = new QLabel(page);
  m_instruction->setWordWrap(true);
  m_instruction->setStyleSheet(QStringLiteral("font-size:18pt;"));
  centre->addWidget(m_instruction);
  m_statusFrame = new QFrame(page);
  auto* sf = new QHBoxLayout(m_statusFrame);
  m_statusLabel = new QLabel(m_statusFrame);
  m_statusLabel->setStyleSheet(QStringLiteral("font-size:28pt; font-weight:bold; background:transparent; color:inherit;"));
  m_still = new QLabel(m_statusFrame);
  m_still->setStyleSheet(QStringLiteral("font-size:16pt; background:transparent;"));
  m_still->setMinimumWidth(220);
  m_still->setAlignment(Qt::AlignRight | Qt::AlignVCenter);
  sf->addWidget(m_statusLabel, 1);
  sf->addWidget(m_still);
  centre->addWidget(m_statusFrame);
  m_progress = new QProgressBar(page);
  m_progress->setRange(0, 1000);
  m_progress->setMinimumHeight(40);
  m_progress->setStyleSheet(QStringLiteral("QProgressBar { font-size:16pt; }"));
  centre->addWidget(m_progress);
  m_messageLabel = new QLabel(page);
  m_messageLabel->setWordWrap(true);
  m_messageLabel->setMinimumHeight(60);
  m_messageLabel->setStyleSheet(QStringLiteral("font-size:15pt;"));
  centre->addWidget(m_messageLabel);
  m_importBox = new QGroupBox(tr("Import the sensor's recording"), page);
  {
    auto* il = new QHBoxLayout(m_importBox);
    m_importPath = new QLineEdit(m_importBox);
    m_importPath->setPlaceholderText(tr("NilsPod .bin, CSV or session file recorded during these steps"));
    auto* browse = new QPushButton(tr("Browse…"), m_importBox);
    auto* align = new QPushButton(tr("Align and compute"), m_importBox);
    for (auto* b : {browse, align}) b->setStyleSheet(QStringLiteral("font-size:14pt; padding:6px;"));
    m_importPath->setStyleSheet(QStringLiteral("font-size:13pt;"));
    il->addWidget(m_importPath, 1);
    il->addWidget(browse);
    il->addWidget(align);
    connect(browse, &QPushButton::clicked, this, [this] {
      const QString f = QFileDialog::getOpenFileName(this, tr("Sensor recording"), QString(),
                                                     tr("Recordings (*.bin *.csv *.gimbal);;All files (*)"));
      if (!f.isEmpty()) m_importPath->setText(f);
    });
    connect(align, &QPushButton::clicked, this, [this] { importRecording(m_importPath->text()); });
    connect(m_importPath, &QLineEdit::returnPressed, this, [this] { importRecording(m_importPath->text()); });
  }
  m_importBox->setVisible(false);
  centre->addWidget(m_importBox);
  auto* buttons = new QHBoxLayout;
  m_next = new QPushButton(tr("Next  [Space]"), page);
  m_redo = new QPushButton(tr("Redo  [R]"), page);
  m_skip = new QPushButton(tr("Skip…"), page);
  m_pause = new QPushButton(tr("Pause  [Esc]"), page);
  for (auto* b : {m_next, m_redo, m_skip, m_pause}) {
    b->setStyleSheet(QStringLiteral("font-size:15pt; padding:8px;"));
    b->setFocusPolicy(Qt::NoFocus);
    buttons->addWidget(b);
  }
  centre->addLayout(buttons);
  m_accPlot = new widgets::TimeSeriesPlot(tr("Accelerometer"), tr("m/s²"), page);
  m_gyrPlot = new widgets::TimeSeriesPlot(tr("Gyroscope"), tr("deg/s"), page);
  m_accPlot->setMinimumHeight(150);
  m_gyrPlot->setMinimumHeight(150);
  centre->addWidget(m_accPlot, 1);
  centre->addWidget(m_gyrPlot, 1);
  grid->addLayout(centre, 3);

  // Right: the gimbal and (manual simulator) the dials.
  auto* right = new QVBoxLayout;
  m_view = new widgets::GimbalView3D(page);
  m_view->setMinimumSize(360, 360);
  right->addWidget(m_view, 1);
  m_oriPlot = new widgets::TimeSeriesPlot(tr("Estimated orientation (live, Euler ZYX)"), tr("deg"), page);
  m_oriPlot->setMinimumHeight(170);
  right->addWidget(m_oriPlot);
  m_manualBox = new QGroupBox(tr("Simulated gimbal dials"), page);
  auto* ml = new QHBoxLayout(m_manualBox);
  const char* names[3] = {"Bearing", "Outer", "Inner"};
  for (int i = 0; i < 3; ++i) {
    m_manualDials[i] = new widgets::DialControl(tr(names[i]), m_manualBox);
    ml->addWidget(m_manualDials[i]);
    connect(m_manualDials[i], &widgets::DialControl::valueChanged, this, [this] {
      auto* sim = qobject_cast<SimulatorSource*>(m_sourceObj.data());
      if (!sim) return;
      core::gimbal::DialAngles d;
      d.bearing_deg = m_manualDials[0]->value();
      d.outer_deg = m_manualDials[1]->value();
      d.inner_deg = m_manualDials[2]->value();
      sim->setTargetDials(d);
    });
  }
  right->addWidget(m_manualBox);
  grid->addLayout(right, 2);

  connect(m_next, &QPushButton::clicked, this, [this] { next(); });
  connect(m_redo, &QPushButton::clicked, this, [this] { redo(); });
  connect(m_pause, &QPushButton::clicked, this, [this] { togglePause(); });
  connect(m_skip, &QPushButton::clicked, this, [this] {
    bool ok = false;
    const QString reason = QInputDialog::getText(this, tr("Skip step"), tr("Why is this step skipped?"),
                                                 QLineEdit::Normal, QString(), &ok);
    if (ok) skip(reason);
  });
  return page;
}

QWidget* SessionWizard::buildResultPage() {
  auto* page = new QWidget(this);
  auto* lay = new QVBoxLayout(page);
  m_resultTitle = new QLabel(page);
  m_resultTitle->setStyleSheet(QStringLiteral("font-size:20pt; font-weight:bold;"));
  m_resultText = new QTextEdit(page);
  m_resultText->setReadOnly(true);
  m_resultText->setStyleSheet(QStringLiteral("font-size:12pt;"));
  m_resultTable = new QTableWidget(page);
  m_resultPlot = new widgets::TimeSeriesPlot(tr("Gyroscope of the session, with the recorded steps"), tr("deg/s"), page);
  m_resultPlot->setMinimumHeight(220);
  auto* again = new QPushButton(tr("New session"), page);
  lay->addWidget(m_resultTitle);
  lay->addWidget(m_resultText, 1);
  lay->addWidget(m_resultTable, 1);
  lay->addWidget(m_resultPlot, 2);
  lay->addWidget(again);
  connect(again, &QPushButton::clicked, this, [this] { m_stack->setCurrentIndex(0); });
  return page;
}

bool SessionWizard::setProtocol(const QString& name) {
  const int i = m_protocol->findData(name);
  if (i < 0) return false;
  m_protocol->setCurrentIndex(i);
  return true;
}

QString SessionWizard::protocolName() const { return m_protocol->currentData().toString(); }
void SessionWizard::setSensorId(const QString& id) {
  m_sensor->setText(id);
  reloadCalibrations();
}
void SessionWizard::setOperatorName(const QString& name) { m_operator->setText(name); }
void SessionWizard::setRepetitions(int n) { m_reps->setValue(n); }
void SessionWizard::setSimulation(const core::gimbal::SimulationParams& params) { m_sim = params; }
void SessionWizard::setSessionDir(const QString& dir) { m_sessionDir->setText(dir); }
QString SessionWizard::sessionDir() const { return m_sessionDir->text(); }
void SessionWizard::setCalibrationStoreRoot(const QString& root) {
  m_storeRoot->setText(root);
  reloadCalibrations();
}
QString SessionWizard::calibrationStoreRoot() const { return m_storeRoot->text(); }

void SessionWizard::setSource(WizardSource source, double speed) {
  switch (source) {
    case WizardSource::SimulatorAuto:
      if (speed != 1.0 && speed > 0.0 && std::isfinite(speed)) {
        // The second simulator entry takes any speed other than 1x, and says which.
        m_source->setItemText(1, tr("Simulator, automatic operator, %1x").arg(speed));
        m_source->setItemData(1, speed);
      }
      m_source->setCurrentIndex(speed == 1.0 ? 0 : 1);
      break;
    case WizardSource::SimulatorManual: m_source->setCurrentIndex(2); break;
    case WizardSource::Serial: m_source->setCurrentIndex(3); break;
    case WizardSource::Udp: m_source->setCurrentIndex(4); break;
    case WizardSource::Internal: m_source->setCurrentIndex(5); break;
  }
  if (source == WizardSource::SimulatorAuto && speed > 0.0 && std::isfinite(speed)) m_speed = speed;
}

bool SessionWizard::setSourceSpec(const QString& spec) {
  if (spec == QLatin1String("simulator")) {
    m_source->setCurrentIndex(0);
    return true;
  }
  if (spec == QLatin1String("internal")) {
    m_source->setCurrentIndex(5);
    return true;
  }
  const qsizetype colon = spec.indexOf(QLatin1Char(':'));
  if (colon < 0) return false;
  const QString kind = spec.left(colon), arg = spec.mid(colon + 1);
  if (kind == QLatin1String("serial") && !arg.isEmpty()) {
    m_source->setCurrentIndex(3);
    m_serialPort->setText(arg);
    return true;
  }
  bool ok = false;
  const int port = arg.toInt(&ok);
  if (kind == QLatin1String("udp") && ok && port > 0 && port < 65536) {
    m_source->setCurrentIndex(4);
    m_udpPort->setValue(port);
    return true;
  }
  return false;
}

void SessionWizard::updateSourceFields() {
  const double v = m_source->currentData().toDouble();
  m_serialPort->setEnabled(v == -1.0);
  m_baud->setEnabled(v == -1.0);
  m_profile->setEnabled(v < 0.0);
  m_udpPort->setEnabled(v == -2.0);
  if (v > 0.0) m_speed = v;
}

void SessionWizard::reloadCalibrations() {
  m_calibration->clear();
  m_calibration->addItem(tr("none (data as it comes)"), QString());
  const QString id = m_sensor->text().trimmed();
  if (id.isEmpty() || m_storeRoot->text().isEmpty()) return;
  const cal::CalibrationStore store(m_storeRoot->text().toStdString());
  const auto list = store.list(id.toLower().toStdString());
  if (!list) return;
  for (const auto& c : *list)
    m_calibration->addItem(tr("%1 (%2)").arg(q(cal::formatCalTime(c.time)), q(std::string(cal::calTypeName(c.cal_type)))),
                           q(c.path));
  // Propose the newest one (list is in time order).
  if (m_calibration->count() > 1) m_calibration->setCurrentIndex(m_calibration->count() - 1);
}

std::size_t SessionWizard::samplesWritten() const { return m_writer ? m_writer->appendedSamples() : 0; }

void SessionWizard::fail(const QString& msg) {
  m_lastError = msg;
  showMessage(msg, true);
}

void SessionWizard::showMessage(const QString& text, bool alarm) {
  m_messageLabel->setText(text);
  m_messageLabel->setStyleSheet(alarm ? QStringLiteral("font-size:15pt; font-weight:bold; color:white; background:#b71c1c; padding:6px;")
                                      : QStringLiteral("font-size:15pt; padding:6px;"));
  emit message(text);
}

bool SessionWizard::start() {
  m_lastError.clear();
  const auto p = proto::findProtocol(protocolName().toStdString());
  if (!p) {
    fail(q(p.error().message));
    return false;
  }
  m_applyCal.reset();
  const QString calPath = m_calibration->currentData().toString();
  if (!calPath.isEmpty()) {
    auto c = cal::readCalibrationFile(calPath.toStdString());
    if (!c) {
      fail(q(c.error().message));
      return false;
    }
    m_applyCal = c->info;
  }
  if (!QDir().mkpath(sessionDir())) {
    fail(tr("cannot create the session folder %1").arg(sessionDir()));
    return false;
  }
  const QString sensor = m_sensor->text().trimmed();
  const QString stamp = QDateTime::currentDateTimeUtc().toString(QStringLiteral("yyyyMMdd-HHmmss-zzz"));
  m_sessionPath = QDir(sessionDir()).filePath(
      QStringLiteral("%1_%2_%3.gimbal").arg(sensor.isEmpty() ? QStringLiteral("sensor") : sensor, q(p->name), stamp));
  ses::SessionMeta meta;
  meta.sensor_id = sensor.toStdString();
  meta.operator_name = m_operator->text().toStdString();
  meta.protocol = p->name;
  meta.values["repetitions"] = std::to_string(m_reps->value());
  meta.values["source"] = m_source->currentText().toStdString();
  meta.values["source_index"] = std::to_string(m_source->currentIndex());
  meta.values["speed"] = std::to_string(m_speed);
  if (!calPath.isEmpty()) meta.values["calibration_applied"] = calPath.toStdString();
  const bool internal = internalSource();
  if (internal) {
    meta.values["source_kind"] = "internal";
    meta.values["step_clock"] = "Unix time of the computer, s";
    meta.values["log_started_unix_s"] = std::to_string(now());
  }
  ses::SessionWriterParams wp;
  // A simulated session can be produced again; live data gets one fsync per block.
  if (m_source->currentData().toDouble() >= 0.0) wp.durability = ses::Durability::kNormal;
  const bool simulated = m_source->currentData().toDouble() >= 0.0;
  meta.rate_hz = simulated ? m_sim.rate_hz : 0.0;
  if (simulated) {  // so that a resumed session simulates the same sensor and gimbal
    meta.values["sim_rate_hz"] = std::to_string(m_sim.rate_hz);
    meta.values["sim_gravity_m_s2"] = std::to_string(m_sim.gravity_m_s2);
    meta.values["sim_seed"] = std::to_string(m_sim.seed);
    meta.values["sim_sensor_id"] = m_sim.sensor_id;
    meta.values["sim_imu"] = core::jsonText(m_sim.imu.toJson());
    meta.values["sim_gimbal"] = core::jsonText(m_sim.gimbal.toJson());
  }
  auto w = ses::SessionWriter::create(m_sessionPath.toStdString(), meta, wp);
  if (!w) {
    fail(q(w.error().message));
    return false;
  }
  m_writer.emplace(std::move(*w));
  proto::EngineParams ep;
  ep.repetitions = m_reps->value();
  m_engine = std::make_unique<proto::SessionEngine>(*p, ep);
  m_rec = core::Recording{};
  m_timeOffset_s = 0.0;
  m_calResult.reset();
  m_evalResult.reset();
  m_savedCalPath.clear();
  QSettings s;
  s.setValue(QStringLiteral("session/sensor"), sensor);
  s.setValue(QStringLiteral("session/operator"), m_operator->text());
  s.setValue(QStringLiteral("session/dir"), sessionDir());
  resetLiveViews();
  m_viewStep.reset();
  m_timed.reset();
  m_alignment.reset();
  m_alignmentText.clear();
  m_accPlot->clearBands();
  m_gyrPlot->clearBands();
  m_importBox->setVisible(false);
  m_accPlot->setVisible(!internal);
  m_gyrPlot->setVisible(!internal);
  if (internal) {
    m_timed = std::make_unique<proto::TimedStepLog>(*p, m_reps->value());
    m_timed->begin(std::stod(meta.values["log_started_unix_s"]));
    m_manualBox->setVisible(false);
  }
  handleEvents();
  rebuildStepList();
  m_stack->setCurrentIndex(1);
  setFocus();
  if (internal) {
    m_running = true;
    m_tick->start();
    refreshStepView();
    showMessage(tr("Start the sensor's own recording now. No live data: confirm each step with Space."), false);
    return true;
  }
  if (!startSource(0)) return false;
  m_running = true;
  refreshStepView();
  return true;
}

void SessionWizard::showStepTarget(const proto::Protocol& p, std::size_t index) {
  const auto& st = p.steps[index];
  m_stepTitle->setText(tr("Step %1 of %2 · %3 (%4)")
                           .arg(index + 1)
                           .arg(p.steps.size())
                           .arg(q(st.id), q(proto::stepKindName(st.kind))));
  m_dials[0]->setText(dialText("Bearing", st.dials.bearing_deg));
  m_dials[1]->setText(dialText("Outer", st.dials.outer_deg));
  m_dials[2]->setText(dialText("Inner", st.dials.inner_deg));
  for (int i = 0; i < 3; ++i) {
    const bool turned = st.joint && static_cast<int>(*st.joint) == i;
    m_dials[i]->setStyleSheet(turned ? QStringLiteral("background:#fff59d; border:3px solid #f57f17;") : QString());
  }
  if (m_viewStep != index) {  // the 3D view renders only when the step changes
    m_viewStep = index;
    m_view->setDials(st.dials);
    m_view->setHighlight(st.joint);
    m_view->setRotationArrow(st.kind == proto::StepKind::Rotation ? st.joint : std::nullopt, st.angle_deg);
  }
}

bool SessionWizard::internalSource() const { return m_source->currentData().toDouble() == -3.0; }

double SessionWizard::now() const { return m_clock(); }

void SessionWizard::pollClock() {
  if (!m_timed || !m_running || m_timed->finished()) return;
  const std::size_t step = m_timed->step();
  const int rep = m_timed->repetition();
  m_timed->tick(now());
  if (m_timed->step() != step || m_timed->repetition() != rep)
    afterTimedAction({});
  else
    refreshTimedView();
}

void SessionWizard::afterTimedAction(const core::Result<void>& r) {
  if (!r) showMessage(q(r.error().message), true);
  logTimedSteps();
  rebuildStepList();
  refreshTimedView();
  if (m_timed->finished()) showImport();
}

void SessionWizard::logTimedSteps() {
  const auto& p = m_timed->protocol();
  for (const auto& t : m_timed->takeCompleted()) {
    if (t.skipped)
      showMessage(tr("Step %1 skipped: %2").arg(q(t.step_id), q(t.note)), false);
    else
      showMessage(tr("Step %1 done (%2 s). Next: %3")
                      .arg(q(t.step_id))
                      .arg(t.done_s - t.mark_s, 0, 'f', 1)
                      .arg(m_timed->finished() ? tr("import the recording")
                                               : q(p.steps[m_timed->step()].id)),
                  false);
    // No samples yet: the times are the computer clock's (session value step_clock).
    if (m_writer)
      if (auto w = m_writer->logStep(proto::toStepRecord(t)); !w) m_lastError = q(w.error().message);
  }
}

void SessionWizard::showImport() {
  m_tick->stop();
  m_importBox->setVisible(true);
  m_importPath->setFocus();
  showMessage(tr("All steps are logged. Stop the sensor's recording, copy its file to this computer and import it "
                 "below: the steps are found in it by their times and by what the data shows."),
              false);
}

void SessionWizard::refreshTimedView() {
  const auto& p = m_timed->protocol();
  m_repLabel->setText(tr("Repetition %1 of %2").arg(m_timed->repetition() + 1).arg(m_timed->repetitions()));
  if (m_timed->finished()) {
    m_stepTitle->setText(tr("All steps logged: import the sensor's recording"));
    m_statusFrame->setStyleSheet(QStringLiteral("QFrame { %1 border-radius:8px; }").arg(statusStyle(proto::EngineStepStatus::Done)));
    m_statusLabel->setText(tr("DONE"));
    m_still->setText(QString());
    m_progress->setValue(1000);
    m_progress->setFormat(tr("waiting for the recording"));
    m_next->setEnabled(false);
    return;
  }
  const auto& st = p.steps[m_timed->step()];
  showStepTarget(p, m_timed->step());
  QString instr = q(st.instruction);
  const double t = now();
  proto::EngineStepStatus status = proto::EngineStepStatus::Active;
  if (st.kind == proto::StepKind::Static) {
    instr += m_timed->holding() ? tr("<br><b>Hold still: %1 s left.</b>").arg(m_timed->holdRemaining_s(t), 0, 'f', 0)
                                : tr("<br><b>Set the gimbal, then press Space and hold still for %1 s.</b>").arg(st.hold_s, 0, 'f', 0);
    if (m_timed->holding()) status = proto::EngineStepStatus::Settling;
    const double frac = st.hold_s > 0 ? 1.0 - m_timed->holdRemaining_s(t) / st.hold_s : 1.0;
    m_progress->setValue(static_cast<int>(std::lround(std::clamp(frac, 0.0, 1.0) * 1000.0)));
    m_progress->setFormat(tr("hold: %1 s left").arg(m_timed->holdRemaining_s(t), 0, 'f', 1));
  } else {
    if (st.kind == proto::StepKind::Rotation && st.joint)
      instr += tr("<br><b>Turn the %1 by %2°, then press Space.</b>").arg(q(core::gimbal::jointName(*st.joint))).arg(st.angle_deg, 0, 'f', 0);
    else
      instr += tr("<br><b>Move the gimbal, then press Space.</b>");
    m_progress->setValue(0);
    m_progress->setFormat(tr("press Space when done"));
  }
  m_instruction->setText(instr);
  m_statusFrame->setStyleSheet(QStringLiteral("QFrame { %1 border-radius:8px; }").arg(statusStyle(status)));
  m_statusLabel->setText(statusWord(status));
  m_still->setText(tr("no live data"));
  m_next->setEnabled(true);
  m_pause->setText(tr("Pause  [Esc]"));
}

void SessionWizard::plotSessionSteps() {
  std::vector<Eigen::Vector3d> gyrDeg(m_rec.n());
  for (std::size_t i = 0; i < gyrDeg.size(); ++i) gyrDeg[i] = m_rec.gyr_rad_s[i] * core::math::kDegPerRad;
  m_resultPlot->clearBands();
  m_resultPlot->setData(m_rec.t_s, gyrDeg, 1.0, {QStringLiteral("x"), QStringLiteral("y"), QStringLiteral("z")});
  const auto& markers = stepMarkers();
  const bool labels = markers.size() <= 12;  // more labels than that overlap
  for (const auto& m : markers) {
    if (!m.start || !m.end || m.status != proto::EngineStepStatus::Done || *m.end > m_rec.n() || *m.end <= *m.start)
      continue;
    const QColor c = m.kind == proto::StepKind::Rotation ? QColor(255, 183, 77, 110) : QColor(129, 199, 132, 110);
    m_resultPlot->addBand(m_rec.t_s[*m.start], m_rec.t_s[*m.end - 1], labels ? q(m.step_id) : QString(), c);
  }
  m_resultPlot->showAll();
}

void SessionWizard::resetLiveViews() {
  const QStringList xyz = {QStringLiteral("x"), QStringLiteral("y"), QStringLiteral("z")};
  m_accPlot->setData({}, {}, 1.0, xyz);
  m_gyrPlot->setData({}, {}, 1.0, xyz);
  m_oriPlot->setData({}, {}, 1.0, {tr("roll"), tr("pitch"), tr("yaw")});
  m_live.reset();
  m_liveQ.reset();
  m_liveT = -1.0;
  m_liveCalWarned = false;
  m_view->setGhost(std::nullopt);
}

core::Recording SessionWizard::liveData(const core::Recording& chunk) {
  if (!m_applyCal) return chunk;
  auto c = cal::applyCalibration(chunk, *m_applyCal);
  if (c) return std::move(*c);
  if (!m_liveCalWarned) {
    m_liveCalWarned = true;
    showMessage(tr("The chosen calibration cannot be applied to the live data (%1); showing it uncalibrated.")
                    .arg(q(c.error().message)),
                true);
  }
  return chunk;
}

void SessionWizard::updateLiveEstimate(const core::Recording& live) {
  if (live.n() == 0 || !m_engine) return;
  const auto& steps = m_engine->protocol().steps;
  std::vector<double> t;
  std::vector<Eigen::Vector3d> euler;
  t.reserve(live.n() / 4 + 1);
  euler.reserve(live.n() / 4 + 1);
  const double dt0 = m_rec.rate_hz > 0 ? 1.0 / m_rec.rate_hz : 0.01;
  for (std::size_t i = 0; i < live.n(); ++i) {
    const double dt = m_liveT >= 0.0 ? live.t_s[i] - m_liveT : dt0;
    m_liveT = live.t_s[i];
    if (!m_live) {
      // Heading is not observable without a magnetometer: the estimate starts at the first
      // step's setting, tilted so that it agrees with the first measured gravity direction.
      core::math::Quat q0 = steps.empty() ? core::math::Quat::Identity() : steps.front().expected_q_ES;
      if (live.acc_m_s2[i].allFinite() && live.acc_m_s2[i].norm() > 0)
        q0 = core::math::rotationBetween(q0 * live.acc_m_s2[i], Eigen::Vector3d::UnitZ()) * q0;
      m_live = std::make_unique<core::filters::Vqf>(core::filters::VqfParams{}, dt0, q0.normalized());
    }
    m_live->update(live.gyr_rad_s[i], live.acc_m_s2[i], dt > 0 ? dt : dt0);
    if (i % 4 == 0 || i + 1 == live.n()) {
      const auto e = core::math::toEulerZyxDeg(m_live->q_ES());
      t.push_back(live.t_s[i]);
      euler.emplace_back(e.roll_deg, e.pitch_deg, e.yaw_deg);
    }
  }
  m_liveQ = m_live->q_ES();
  m_oriPlot->appendData(t, euler, 1.0, 15.0);
  if (!m_ghostClock.isValid() || m_ghostClock.elapsed() > 200) {  // the 3D view at 5 Hz at most
    m_ghostClock.restart();
    m_view->setGhost(m_liveQ);
  }
}

const std::vector<proto::StepMarker>& SessionWizard::stepMarkers() const {
  static const std::vector<proto::StepMarker> none;
  if (m_timed) return m_alignment ? m_alignment->markers : none;
  return m_engine ? m_engine->markers() : none;
}

bool SessionWizard::importRecording(const QString& path) {
  m_lastError.clear();
  if (!m_timed || !m_running) {
    fail(tr("Import: no session that records internally is running."));
    return false;
  }
  if (!m_timed->finished()) {
    fail(tr("Import: step %1 of %2 is not done yet.").arg(m_timed->step() + 1).arg(m_timed->protocol().steps.size()));
    return false;
  }
  if (path.trimmed().isEmpty()) {
    fail(tr("Import: choose the sensor's recording first."));
    return false;
  }
  auto rec = core::io::loadRecording(path.toStdString());
  if (!rec) {
    fail(tr("Import: %1").arg(q(rec.error().message)));
    return false;
  }
  auto a = proto::alignStepLog(m_timed->protocol(), m_timed->steps(), *rec);
  if (!a) {
    fail(tr("Import: %1").arg(q(a.error().message)));
    return false;
  }
  core::Recording samples = storable(*rec);
  if (m_writer) {
    if (auto r = m_writer->setValue("imported_recording", path.toStdString()); !r) m_lastError = q(r.error().message);
    if (auto r = m_writer->appendSamples(samples); !r) {
      fail(tr("Import: storing the samples in the session: %1").arg(q(r.error().message)));
      return false;
    }
  }
  m_rec = std::move(samples);
  m_alignment = std::move(*a);
  const auto& al = *m_alignment;
  m_alignmentText =
      tr("Step log aligned to %1: %2 of %3 steps placed on matching data, agreement %4 %, %5.\n")
          .arg(QFileInfo(path).fileName())
          .arg(al.refined)
          .arg(al.refined + al.unrefined)
          .arg(100.0 * al.score, 0, 'f', 0)
          .arg(al.from_timestamps ? tr("sensor clock %1 s off the computer's").arg(al.correction_s, 0, 'f', 2)
                                  : tr("no time stamps in the file, found by searching it"));
  for (const auto& w : al.warnings) m_alignmentText += tr("Warning: %1\n").arg(q(w));
  if (m_writer) {
    for (const auto& m : al.markers) {
      ses::StepRecord r;
      r.step_index = static_cast<int>(m.step);
      r.step_id = m.step_id;
      r.repetition = m.repetition;
      r.status = m.status == proto::EngineStepStatus::Skipped ? ses::StepStatus::kSkipped : ses::StepStatus::kDone;
      if (m.start && m.end) {
        r.start_sample = *m.start;
        r.end_sample = *m.end;
        r.start_t_s = m.t0_s;
        r.end_t_s = m.t1_s;
      }
      r.note = "aligned to the imported recording" + (m.note.empty() ? std::string() : ": " + m.note);
      if (auto w = m_writer->logStep(r); !w) m_lastError = q(w.error().message);
    }
    (void)m_writer->addNote(m_alignmentText.toStdString());
  }
  m_importBox->setVisible(false);
  finish();
  return m_calResult.has_value() || m_evalResult.has_value();
}

bool SessionWizard::startSource(std::size_t skipSamples) {
  const double v = m_source->currentData().toDouble();
  SampleSource* src = nullptr;
  m_manualBox->setVisible(v == 0.0);
  if (v >= 0.0) {
    core::Result<proto::SimulatedStream> stream =
        v == 0.0 ? proto::SimulatedStream::manual(m_sim)
                 : proto::SimulatedStream::autoOperator(m_engine->protocol(), m_sim, {}, m_reps->value());
    if (!stream) {
      fail(q(stream.error().message));
      return false;
    }
    if (skipSamples > 0) (void)stream->nextSamples(skipSamples);  // the operator continues from there
    if (v > 0.0) stream->setSpeed(m_speed);
    src = new SimulatorSource(std::move(*stream), 20, this);
  } else {
    DeviceProfile profile;
    if (!m_profile->text().isEmpty()) {
      auto pr = loadDeviceProfile(m_profile->text());
      if (!pr) {
        fail(q(pr.error().message));
        return false;
      }
      profile = *pr;
    }
    if (v == -1.0) {
      profile.baud = m_baud->value();
      src = new SerialSource(m_serialPort->text(), profile, this);
    } else {
      src = new UdpSource(static_cast<quint16>(m_udpPort->value()), profile, QHostAddress::Any, this);
    }
  }
  m_sourceObj = src;
  connect(src, &SampleSource::samplesArrived, this, [this](const SampleChunk& c) { onSamples(c); });
  connect(src, &SampleSource::error, this, [this](const QString& m) { fail(m); });
  connect(src, &SampleSource::stalled, this, [this](double silent_s) {
    if (!m_engine) return;
    m_engine->dataTimeout(silent_s);
    if (m_writer) (void)m_writer->flush();
    handleEvents();
    refreshStepView();
  });
  if (!src->start()) {
    fail(tr("the data source did not start: %1").arg(src->status()));
    return false;
  }
  return true;
}

void SessionWizard::onSamples(const core::Recording& chunkIn) {
  if (!m_running || !m_engine || !m_writer || chunkIn.n() == 0) return;
  core::Recording chunk = storable(chunkIn);
  // A resumed live source restarts its clock: shift it after the samples already stored.
  if (m_rec.n() > 0 && chunk.t_s.front() + m_timeOffset_s <= m_rec.t_s.back()) {
    const double dt = m_rec.rate_hz > 0.0 ? 1.0 / m_rec.rate_hz : 0.01;
    m_timeOffset_s = m_rec.t_s.back() + dt - chunk.t_s.front();
  }
  if (m_timeOffset_s != 0.0)
    for (double& t : chunk.t_s) t += m_timeOffset_s;
  if (auto r = m_writer->appendSamples(chunk); !r) fail(q(r.error().message));
  appendRecording(m_rec, chunk);
  // The session stores the data as it came; the engine, the plots and the live estimate see
  // it calibrated when a calibration was chosen.
  const core::Recording live = liveData(chunk);
  if (auto r = m_engine->push(live); !r) fail(q(r.error().message));
  handleEvents();
  std::vector<Eigen::Vector3d> gyrDeg(live.gyr_rad_s.size());
  for (std::size_t i = 0; i < gyrDeg.size(); ++i) gyrDeg[i] = live.gyr_rad_s[i] * core::math::kDegPerRad;
  m_accPlot->appendData(live.t_s, live.acc_m_s2, 1.0, 15.0);
  m_gyrPlot->appendData(live.t_s, gyrDeg, 1.0, 15.0);
  updateLiveEstimate(live);
  refreshStepView();
  if (m_engine->finished()) finish();
}

void SessionWizard::handleEvents() {
  if (!m_engine) return;
  const auto events = m_engine->takeEvents();
  if (events.empty()) return;
  if (m_writer)
    if (auto r = proto::logEngineEvents(*m_writer, *m_engine, events); !r) m_lastError = q(r.error().message);
  bool rebuild = false;
  for (const auto& e : events) {
    using K = proto::EngineEventKind;
    switch (e.kind) {
      case K::HoldRestarted:
      case K::WrongPose:
      case K::RotationIncomplete:
      case K::WrongSense:
      case K::WrongAxis:
        showMessage(q(e.message), true);
        break;
      case K::Paused:
        showMessage(q(e.message), true);
        break;
      case K::StepStatus:
        rebuild = true;
        if (e.status == proto::EngineStepStatus::Done || e.status == proto::EngineStepStatus::Skipped)
          showMessage(q(e.message), false);
        break;
      case K::RepetitionStarted:
      case K::Resumed:
      case K::RotationStarted:
        showMessage(q(e.message), false);
        rebuild = true;
        break;
      case K::SpanFinal:
      case K::Finished:
        break;
    }
  }
  if (rebuild) rebuildStepList();
}

void SessionWizard::rebuildStepList() {
  if (m_timed) {
    const auto& p = m_timed->protocol();
    const int rep = m_timed->repetition();
    m_stepList->clear();
    for (std::size_t i = 0; i < p.steps.size(); ++i) {
      proto::EngineStepStatus s = proto::EngineStepStatus::Pending;
      QString tip;
      for (const auto& t : m_timed->steps())
        if (t.step == i && t.repetition == rep) {
          s = t.skipped ? proto::EngineStepStatus::Skipped : proto::EngineStepStatus::Done;
          tip = q(t.note);
        }
      const bool current = !m_timed->finished() && i == m_timed->step();
      if (current) s = m_timed->holding() ? proto::EngineStepStatus::Settling : proto::EngineStepStatus::Active;
      auto* item = new QListWidgetItem(QStringLiteral("%1%2. %3  —  %4")
                                           .arg(current ? QStringLiteral("▶ ") : QString())
                                           .arg(i + 1)
                                           .arg(q(p.steps[i].id), statusWord(s).toLower()));
      item->setBackground(statusColor(s));
      if (!tip.isEmpty()) item->setToolTip(tip);
      if (current) {
        QFont f = item->font();
        f.setBold(true);
        item->setFont(f);
      }
      m_stepList->addItem(item);
      if (current) m_stepList->scrollToItem(item);
    }
    return;
  }
  if (!m_engine) return;
  const auto& p = m_engine->protocol();
  const auto pr = m_engine->progress();
  m_stepList->clear();
  for (std::size_t i = 0; i < p.steps.size(); ++i) {
    const auto* mk = m_engine->marker(i, pr.repetition);
    proto::EngineStepStatus s = mk ? mk->status : proto::EngineStepStatus::Pending;
    if (i == pr.step && !pr.finished) s = pr.status;
    auto* item = new QListWidgetItem(QStringLiteral("%1. %2  —  %3").arg(i + 1).arg(q(p.steps[i].id), statusWord(s).toLower()));
    item->setBackground(statusColor(s));
    if (mk && !mk->note.empty()) item->setToolTip(q(mk->note));
    m_stepList->addItem(item);
  }
  if (pr.step < p.steps.size()) {  // the current step: bold, framed by its own colour, in view
    auto* item = m_stepList->item(static_cast<int>(pr.step));
    QFont f = item->font();
    f.setBold(true);
    item->setFont(f);
    item->setText(QStringLiteral("▶ ") + item->text());
    m_stepList->scrollToItem(item);
  }
}

void SessionWizard::refreshStepView() {
  if (m_timed) {
    refreshTimedView();
    return;
  }
  if (!m_engine) return;
  const auto pr = m_engine->progress();
  const auto& p = m_engine->protocol();
  m_repLabel->setText(tr("Repetition %1 of %2").arg(std::min(pr.repetition + 1, pr.repetitions)).arg(pr.repetitions));
  if (pr.finished || pr.step >= p.steps.size()) {
    m_stepTitle->setText(tr("All steps done"));
    return;
  }
  const auto& st = p.steps[pr.step];
  showStepTarget(p, pr.step);
  QString instr = q(st.instruction);
  if (st.kind == proto::StepKind::Rotation && st.joint)
    instr += tr("<br><b>Turn the %1 by %2°.</b>").arg(q(core::gimbal::jointName(*st.joint))).arg(st.angle_deg, 0, 'f', 0);
  if (st.kind == proto::StepKind::Static) instr += tr("<br><b>Hold still for %1 s.</b>").arg(st.hold_s, 0, 'f', 0);
  m_instruction->setText(instr);
  m_statusFrame->setStyleSheet(QStringLiteral("QFrame { %1 border-radius:8px; }").arg(statusStyle(pr.status)));
  m_statusLabel->setText(pr.paused ? tr("PAUSED") : statusWord(pr.status));
  m_still->setText(pr.still ? tr("● still") : tr("○ moving"));
  if (st.kind == proto::StepKind::Static) {
    m_progress->setFormat(tr("hold: %1 s left").arg(pr.hold_remaining_s, 0, 'f', 1));
  } else if (st.kind == proto::StepKind::Rotation) {
    // Shown in the sense of the requested turn: "turned 120° of 360°".
    const double sense = pr.target_deg < 0.0 ? -1.0 : 1.0;
    m_progress->setFormat(tr("turned %1° of %2°").arg(sense * pr.angle_deg, 0, 'f', 0).arg(std::abs(pr.target_deg), 0, 'f', 0));
  } else {
    m_progress->setFormat(tr("move the gimbal, then press Next"));
  }
  m_progress->setValue(static_cast<int>(std::lround(std::clamp(pr.fraction, 0.0, 1.0) * 1000.0)));
  const bool moveStep = st.kind == proto::StepKind::Move;
  m_next->setEnabled(moveStep || pr.status == proto::EngineStepStatus::Done);
  m_pause->setText(pr.paused ? tr("Resume  [Esc]") : tr("Pause  [Esc]"));
}

bool SessionWizard::next() {
  if (m_timed && m_running) {
    if (m_timed->finished()) return importRecording(m_importPath->text());
    auto r = m_timed->mark(now());
    afterTimedAction(r);
    return r.has_value();
  }
  if (!m_engine || !m_running) return false;
  auto r = m_engine->next();
  if (!r) showMessage(q(r.error().message), false);
  handleEvents();
  refreshStepView();
  if (m_engine->finished()) finish();
  return r.has_value();
}

void SessionWizard::redo() {
  if (m_timed && m_running) {
    m_timed->redo(now());
    showMessage(tr("Step %1 starts again.").arg(m_timed->step() + 1), false);
    afterTimedAction({});
    return;
  }
  if (!m_engine || !m_running) return;
  m_engine->redo();
  handleEvents();
  rebuildStepList();
  refreshStepView();
}

bool SessionWizard::skip(const QString& reason) {
  if (m_timed && m_running) {
    auto r = m_timed->skip(reason.trimmed().toStdString(), now());
    afterTimedAction(r);
    return r.has_value();
  }
  if (!m_engine || !m_running) return false;
  auto r = m_engine->skip(reason.toStdString());
  if (!r) showMessage(q(r.error().message), true);
  handleEvents();
  rebuildStepList();
  refreshStepView();
  if (m_engine->finished()) finish();
  return r.has_value();
}

void SessionWizard::togglePause() {
  if (m_timed && m_running) {
    // Without live data a pause interrupts the current attempt; it starts over on resume.
    if (m_tick->isActive()) {
      m_tick->stop();
      m_timed->redo(now());
      m_statusLabel->setText(tr("PAUSED"));
      m_pause->setText(tr("Resume  [Esc]"));
      showMessage(tr("Paused. The current step starts over when you resume."), false);
    } else if (!m_timed->finished()) {
      m_timed->redo(now());
      m_tick->start();
      afterTimedAction({});
    }
    return;
  }
  if (!m_engine || !m_running) return;
  if (m_engine->progress().paused)
    m_engine->resume();
  else
    m_engine->pause();
  if (m_writer) (void)m_writer->flush();
  handleEvents();
  refreshStepView();
}

void SessionWizard::keyPressEvent(QKeyEvent* e) {
  if (m_stack->currentIndex() == 1) {
    switch (e->key()) {
      case Qt::Key_Space:
      case Qt::Key_Return:
      case Qt::Key_Enter: next(); return;
      case Qt::Key_R: redo(); return;
      case Qt::Key_Escape: togglePause(); return;
      default: break;
    }
  }
  QWidget::keyPressEvent(e);
}

void SessionWizard::showEvent(QShowEvent* e) {
  QWidget::showEvent(e);
  if (m_resumeOffered || m_running) return;
  m_resumeOffered = true;
  if (qEnvironmentVariableIsSet("GIMBALLAB_NO_RESUME_PROMPT")) return;
  offerResume(true);
}

QString SessionWizard::offerResume(bool ask) {
  m_lastError.clear();
  const auto last = ses::findLastIncompleteSession(sessionDir().toStdString());
  if (!last || !*last) return {};
  const auto& s = **last;
  const QString path = q(s.path);
  if (ask) {
    const QString where = s.last_step ? tr("step %1 (%2) of repetition %3")
                                            .arg(s.last_step->step_index + 1)
                                            .arg(q(s.last_step->step_id))
                                            .arg(s.last_step->repetition + 1)
                                      : tr("the first step");
    const auto answer = QMessageBox::question(
        this, tr("Resume session"),
        tr("The session %1 (%2, sensor %3) was not finished; it stopped at %4 after %5 samples.\nResume it?")
            .arg(QFileInfo(path).fileName(), q(s.meta.protocol), q(s.meta.sensor_id), where)
            .arg(s.n_samples));
    if (answer != QMessageBox::Yes) return path;
  }
  resumeSession(path);
  return path;
}

bool SessionWizard::resumeSession(const QString& path) {
  m_lastError.clear();
  core::Recording stored;
  ses::SessionMeta meta;
  std::vector<ses::StepRecord> logged;
  {
    auto reader = ses::SessionReader::open(path.toStdString());
    if (!reader) {
      fail(q(reader.error().message));
      return false;
    }
    meta = reader->meta();
    logged = reader->steps();
    auto rec = reader->recording();
    if (!rec) {
      fail(q(rec.error().message));
      return false;
    }
    stored = std::move(*rec);
  }
  if (!setProtocol(q(meta.protocol))) {
    fail(tr("%1: protocol '%2' is not known").arg(path, q(meta.protocol)));
    return false;
  }
  m_sensor->setText(q(meta.sensor_id));
  m_operator->setText(q(meta.operator_name));
  if (auto it = meta.values.find("repetitions"); it != meta.values.end()) m_reps->setValue(std::atoi(it->second.c_str()));
  if (auto it = meta.values.find("source_index"); it != meta.values.end()) {
    const int i = std::atoi(it->second.c_str());
    if (i >= 0 && i < m_source->count()) m_source->setCurrentIndex(i);
  }
  if (auto it = meta.values.find("speed"); it != meta.values.end()) {
    const double sp = std::atof(it->second.c_str());
    if (sp > 0.0) m_speed = sp;
  }
  if (auto it = meta.values.find("sim_imu"); it != meta.values.end()) {
    // The simulated sensor and gimbal of the interrupted session (older files: the current ones).
    const auto value = [&](const char* k) { return meta.values.count(k) ? meta.values.at(k) : std::string(); };
    core::gimbal::SimulationParams sim = m_sim;
    const auto imuJson = nlohmann::json::parse(it->second, nullptr, false);
    const auto gimbalJson = nlohmann::json::parse(value("sim_gimbal"), nullptr, false);
    auto imu = core::gimbal::ImuErrors::fromJson(imuJson, path.toStdString() + ": sim_imu");
    auto gim = core::gimbal::GimbalErrors::fromJson(gimbalJson, path.toStdString() + ": sim_gimbal");
    if (!imu || !gim) {
      fail(q(!imu ? imu.error().message : gim.error().message));
      return false;
    }
    sim.imu = *imu;
    sim.gimbal = *gim;
    if (const double r = std::atof(value("sim_rate_hz").c_str()); r > 0) sim.rate_hz = r;
    if (const double g = std::atof(value("sim_gravity_m_s2").c_str()); g > 0) sim.gravity_m_s2 = g;
    if (!value("sim_seed").empty()) sim.seed = std::strtoull(value("sim_seed").c_str(), nullptr, 10);
    if (!value("sim_sensor_id").empty()) sim.sensor_id = value("sim_sensor_id");
    m_sim = sim;
  }
  m_applyCal.reset();
  if (auto it = meta.values.find("calibration_applied"); it != meta.values.end())
    if (auto c = cal::readCalibrationFile(it->second)) m_applyCal = c->info;
  const auto p = proto::findProtocol(meta.protocol);
  if (!p) {
    fail(q(p.error().message));
    return false;
  }
  ses::SessionWriterParams wp;
  if (m_source->currentData().toDouble() >= 0.0) wp.durability = ses::Durability::kNormal;
  auto w = ses::SessionWriter::openForResume(path.toStdString(), wp);
  if (!w) {
    fail(q(w.error().message));
    return false;
  }
  m_writer.emplace(std::move(*w));
  m_sessionPath = path;
  proto::EngineParams ep;
  ep.repetitions = m_reps->value();
  m_engine = std::make_unique<proto::SessionEngine>(*p, ep);
  m_timed.reset();
  m_alignment.reset();
  m_alignmentText.clear();
  m_importBox->setVisible(false);
  if (auto it = meta.values.find("source_kind"); it != meta.values.end() && it->second == "internal") {
    // Step times only: the log is rebuilt from the step records written as the steps were done.
    m_source->setCurrentIndex(5);
    m_timed = std::make_unique<proto::TimedStepLog>(proto::rebuildTimedStepLog(
        *p, m_reps->value(), std::atof(meta.values["log_started_unix_s"].c_str()), logged));
    if (!m_timed->finished()) m_timed->redo(now());  // the interrupted step starts over
    m_rec = core::Recording{};
    m_calResult.reset();
    m_evalResult.reset();
    m_savedCalPath.clear();
    (void)m_writer->addNote("session resumed");
    m_accPlot->setVisible(false);
    m_gyrPlot->setVisible(false);
    m_manualBox->setVisible(false);
    m_viewStep.reset();
    rebuildStepList();
    m_stack->setCurrentIndex(1);
    setFocus();
    m_running = true;
    if (m_timed->finished())
      showImport();
    else
      m_tick->start();
    refreshTimedView();
    return true;
  }
  m_accPlot->setVisible(true);
  m_gyrPlot->setVisible(true);
  // Replaying the stored samples brings the engine to where it stood; its events are already
  // in the step log.
  core::Recording replay = storable(stored);
  replay.metadata.clear();
  replay.warnings.clear();
  if (replay.n() > 0) (void)m_engine->push(liveData(replay));
  (void)m_engine->takeEvents();
  m_rec = replay;
  if (m_rec.rate_hz <= 0.0) m_rec.rate_hz = meta.rate_hz;
  m_timeOffset_s = 0.0;
  m_calResult.reset();
  m_evalResult.reset();
  m_savedCalPath.clear();
  (void)m_writer->addNote("session resumed", m_rec.n() > 0 ? std::optional<double>(m_rec.t_s.back()) : std::nullopt);
  resetLiveViews();
  m_viewStep.reset();
  rebuildStepList();
  m_stack->setCurrentIndex(1);
  setFocus();
  if (!startSource(stored.n())) return false;
  m_running = true;
  refreshStepView();
  showMessage(tr("Session resumed at %1").arg(q(m_engine->progress().text)), false);
  return true;
}

void SessionWizard::abandonForTest() {
  m_running = false;
  if (m_sourceObj) {
    m_sourceObj->stop();
    m_sourceObj->deleteLater();
  }
  m_writer.reset();  // commits what is buffered, leaves the session open
  m_stack->setCurrentIndex(0);
}

void SessionWizard::finish() {
  if (!m_running) return;
  m_running = false;
  if (m_sourceObj) {
    m_sourceObj->stop();
    m_sourceObj->deleteLater();
  }
  m_engine->endOfData();
  handleEvents();
  rebuildStepList();
  QString summary;
  const auto& p = m_engine->protocol();
  bool ok = true;
  m_resultTable->clear();
  m_resultTable->setRowCount(0);
  m_resultTable->setColumnCount(0);
  m_resultTable->setVisible(p.method != "ferraris");
  if (p.method == "ferraris") {
    m_resultTitle->setText(tr("Calibration of sensor %1").arg(m_sensor->text()));
    ok = computeCalibration(&summary);
  } else if (p.purpose == "evaluation" || p.method.rfind("construction", 0) == 0) {
    m_resultTitle->setText(tr("Evaluation: %1").arg(q(p.title)));
    ok = computeEvaluation(&summary);
  } else {
    summary = tr("Session recorded.");
  }
  if (m_writer) {
    if (auto r = m_writer->close(); !r) {
      ok = false;
      summary += tr("\nSession file: %1").arg(q(r.error().message));
    }
    m_writer.reset();
  }
  summary = m_alignmentText + summary;
  plotSessionSteps();
  if (!ok) m_lastError = summary;
  m_resultText->setPlainText(summary + tr("\n\nSession file: %1").arg(m_sessionPath));
  m_stack->setCurrentIndex(2);
  emit finished(ok);
}

bool SessionWizard::computeCalibration(QString* summary) {
  const auto& p = m_engine->protocol();
  cal::FerrarisSections sections;
  QString how;
  auto j = m_timed ? proto::imucalSectionsFromMarkers(
                        p, stepMarkers(), 0,
                        static_cast<std::size_t>(std::lround(m_engine->params().section_settle_s * m_rec.rate_hz)))
                  : m_engine->imucalSections(0, m_rec.rate_hz);
  std::optional<cal::FerrarisSections> fromEngine;
  if (j) {
    if (auto s = cal::sectionsFromJson(*j, "session engine")) fromEngine = *s;
  }
  if (fromEngine) {
    sections = *fromEngine;
    how = m_timed ? tr("sections of the logged steps aligned to the recording") : tr("sections from the guided steps");
  } else {
    cal::AutoSectionParams ap;
    ap.expected_turn_deg = std::abs(p.expected_angle_deg);
    auto a = cal::autoSections(m_rec, ap);
    if (!a) {
      *summary = tr("No calibration: %1; automatic sections: %2")
                     .arg(j ? QString() : q(j.error().message), q(a.error().message));
      return false;
    }
    sections = a->sections;
    how = tr("sections detected automatically (%1)").arg(j ? QString() : q(j.error().message));
  }
  cal::FerrarisParams fp;
  fp.expected_angle_deg = p.expected_angle_deg;
  fp.rate_hz = m_rec.rate_hz;
  fp.comment = "guided session " + QFileInfo(m_sessionPath).fileName().toStdString();
  auto r = cal::computeFerraris(m_rec, sections, fp);
  if (!r) {
    *summary = tr("Calibration failed: %1").arg(q(r.error().message));
    return false;
  }
  m_calResult = *r;
  const auto& c = r->info;
  auto vec = [](const Eigen::Vector3d& v, int prec) {
    return QStringLiteral("(%1, %2, %3)").arg(v.x(), 0, 'f', prec).arg(v.y(), 0, 'f', prec).arg(v.z(), 0, 'f', prec);
  };
  QString s;
  s += tr("Computed from %1.\n").arg(how);
  s += tr("Accelerometer bias b_a: %1 %2\n").arg(vec(c.b_a, 4), q(c.from_acc_unit.value_or(c.acc_unit)));
  s += tr("Accelerometer scale diag(K_a): %1\n").arg(vec(c.K_a.diagonal(), 5));
  s += tr("Gyroscope bias b_g: %1 %2\n").arg(vec(c.b_g, 4), q(c.from_gyr_unit.value_or(c.gyr_unit)));
  s += tr("Gyroscope scale diag(K_g): %1\n").arg(vec(c.K_g.diagonal(), 5));
  s += tr("Non-orthogonality R_a: %1 deg, R_g: %2 deg\n")
           .arg(r->quality.R_a_non_orthogonality_deg.xy, 0, 'f', 3)
           .arg(r->quality.R_g_non_orthogonality_deg.xy, 0, 'f', 3);
  s += tr("Confidence: %1\n").arg(r->quality.confidence, 0, 'f', 2);
  for (const auto& w : r->warnings) s += tr("Warning: %1\n").arg(q(w));
  const auto json = cal::calibrationToJsonString(c);
  bool ok = true;
  if (json && m_writer) {
    if (auto a = m_writer->addResult({"calibration", "ferraris", *json, {}}); !a) {
      s += tr("Not stored in the session: %1\n").arg(q(a.error().message));
      ok = false;
    }
  }
  const QString sensor = m_sensor->text().trimmed().toLower();
  if (!sensor.isEmpty() && !m_storeRoot->text().isEmpty()) {
    const cal::CalibrationStore store(m_storeRoot->text().toStdString());
    const auto now = std::chrono::time_point_cast<std::chrono::seconds>(std::chrono::system_clock::now());
    auto saved = store.save(c, sensor.toStdString(), now);
    if (saved) {
      m_savedCalPath = q(*saved);
      s += tr("Saved to the calibration store: %1\n").arg(m_savedCalPath);
    } else {
      s += tr("Not saved to the store: %1\n").arg(q(saved.error().message));
      ok = false;
    }
  } else {
    s += tr("No sensor id: not saved to the calibration store.\n");
  }
  *summary = s;
  return ok;
}

bool SessionWizard::computeEvaluation(QString* summary) {
  const auto& p = m_engine->protocol();
  const int reps = m_timed ? m_timed->repetitions() : m_engine->progress().repetitions;
  std::vector<ev::EvaluationInput> inputs;
  for (int r = 0; r < reps; ++r) {
    const auto range = proto::repetitionRange(stepMarkers(), r);
    if (!range || range->second > m_rec.n()) continue;
    ev::EvaluationInput in;
    in.recording = m_rec.slice(range->first, range->second);
    in.sensor = m_sensor->text().isEmpty() ? std::string("sensor") : m_sensor->text().toStdString();
    in.repetition = r + 1;
    inputs.push_back(std::move(in));
  }
  if (inputs.empty()) {
    *summary = tr("No complete repetition to evaluate.");
    return false;
  }
  ev::EvaluationOptions o;
  o.calibration = m_applyCal;
  auto res = ev::evaluate(inputs, p, o);
  if (!res) {
    *summary = tr("Evaluation failed: %1").arg(q(res.error().message));
    return false;
  }
  m_evalResult = *res;
  QString s = tr("%1 repetition(s) evaluated.\n").arg(inputs.size());
  if (p.method == "steps18")
    s += tr("Errors: each step's measured rotation between consecutive static orientations, as Euler angles, "
            "minus the %1° step; RMSE over the steps, mean over the repetitions.\n").arg(18);
  else if (p.method == "defined-steps")
    s += tr("Errors: rotation from each step's expected orientation to the estimate, as Euler angles; RMSE over "
            "the steps, mean over the repetitions.\n");
  for (const auto& d : res->diagnostics) s += q(d) + QLatin1Char('\n');
  // The table of what was measured: thesis layout for evaluations, the construction metrics
  // of thesis 4.1 for the construction checks.
  QStringList headers;
  std::vector<QStringList> rows;
  const auto num = [](double v, int prec) { return QString::number(v, 'f', prec); };
  if (!res->z_turns.empty()) {
    headers = {tr("Sensor"), tr("Repetition"), tr("Inner turns: mean acc_z (g)"), tr("STD (g)"),
               tr("Bearing turns: mean acc_z (g)"), tr("STD (g)")};
    for (const auto& z : res->z_turns)
      rows.push_back({q(z.sensor), QString::number(z.repetition), num(z.inner_mean_g, 4), num(z.inner_std_g, 4),
                      num(z.bearing_mean_g, 4), num(z.bearing_std_g, 4)});
    s += tr("Construction check Z (thesis 4.1): STD of acc_z about 0.005 g (inner) and 0.015 g (bearing) "
            "on the thesis' gimbal.\n");
  } else if (!res->y_axis.empty()) {
    headers = {tr("Sensor"), tr("Repetition"), tr("Filter"), tr("max |q_x|"), tr("max |q_z|")};
    for (const auto& y : res->y_axis)
      rows.push_back({q(y.sensor), QString::number(y.repetition), q(y.filter), num(y.max_abs_qx, 4), num(y.max_abs_qz, 4)});
    s += tr("Construction check Y (thesis 4.1): ideally only q_w and q_y change; the thesis' gimbal reached "
            "0.029 (q_x) and 0.023 (q_z).\n");
  } else {
    headers = {tr("Sensor"), tr("Filter"), tr("Repetitions"), tr("Steps"), tr("RMSE roll (deg)"),
               tr("RMSE pitch (deg)"), tr("Worst |error| (deg)")};
    for (const auto& t : res->table)
      rows.push_back({q(t.sensor), q(t.filter), QString::number(t.n_repetitions), QString::number(t.n_steps),
                      num(t.roll.rmse_mean_deg, 3), num(t.pitch.rmse_mean_deg, 3), num(t.angle.max_abs_deg, 3)});
  }
  m_resultTable->setColumnCount(static_cast<int>(headers.size()));
  m_resultTable->setHorizontalHeaderLabels(headers);
  m_resultTable->setRowCount(static_cast<int>(rows.size()));
  for (int row = 0; row < static_cast<int>(rows.size()); ++row)
    for (int c = 0; c < rows[static_cast<std::size_t>(row)].size(); ++c)
      m_resultTable->setItem(row, c, new QTableWidgetItem(rows[static_cast<std::size_t>(row)][c]));
  m_resultTable->horizontalHeader()->setSectionResizeMode(QHeaderView::Stretch);
  bool ok = true;
  if (m_writer) {
    if (auto a = m_writer->addResult({"evaluation", p.name, core::jsonText(ev::resultToJson(*res)), {}}); !a) {
      s += tr("Not stored in the session: %1\n").arg(q(a.error().message));
      ok = false;
    }
  }
  *summary = s;
  return ok;
}

}  // namespace gimballab::ui
