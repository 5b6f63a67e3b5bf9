#include "ui/wizard_setup_page.hpp"

#include <QComboBox>
#include <QDir>
#include <QDoubleSpinBox>
#include <QFormLayout>
#include <QHBoxLayout>
#include <QLabel>
#include <QLineEdit>
#include <QPushButton>
#include <QSerialPortInfo>
#include <QSettings>
#include <QSpinBox>
#include <QVBoxLayout>
#include <algorithm>

#include "core/calibration/calibration_store.hpp"
#include "core/guided/source_factory.hpp"
#include "core/io/live_stream.hpp"
#include "core/io/nilspod_ble_transport.hpp"
#include "ui/theme.hpp"
#include "core/protocols/protocol.hpp"

namespace gimballab::ui {

namespace {
namespace gd = core::guided;
namespace cal = core::calibration;
QString q(const std::string& s) { return QString::fromStdString(s); }
}  // namespace

WizardSetupPage::WizardSetupPage(QWidget* parent) : QWidget(parent) {
  m_sim.imu = core::gimbal::ImuErrors::none();
  auto* outer = new QVBoxLayout(this);
  outer->addWidget(new QLabel(tr("<h1>Guided session</h1>"), this));
  auto* form = m_form = new QFormLayout;
  QSettings settings;
  m_sensor = new QLineEdit(settings.value(QStringLiteral("session/sensor")).toString(), this);
  m_sensor->setPlaceholderText(tr("e.g. NilsPodX-6F13"));
  m_sensorProblem = new QLabel(this);
  m_sensorProblem->setStyleSheet(
      QStringLiteral("color:%1;").arg(Theme::instance()->statusColour(Theme::Status::Error).name()));
  m_sensorProblem->setVisible(false);
  m_operator = new QLineEdit(settings.value(QStringLiteral("session/operator")).toString(), this);
  m_protocol = new QComboBox(this);
  for (const auto& p : core::protocols::loadAllProtocols())
    m_protocol->addItem(QStringLiteral("%1 — %2").arg(q(p.name), q(p.title)), q(p.name));
  m_protocolInfo = new QLabel(this);
  m_protocolInfo->setWordWrap(true);
  m_reps = new QSpinBox(this);
  m_reps->setRange(1, 999);
  m_source = new QComboBox(this);
  m_source->addItem(tr("Simulator, automatic operator"), static_cast<int>(gd::SourceKind::Simulator));
  m_source->addItem(tr("Simulator, driven by hand through dials"), static_cast<int>(gd::SourceKind::SimulatorManual));
  m_source->addItem(tr("Serial port"), static_cast<int>(gd::SourceKind::Serial));
  m_source->addItem(tr("UDP port"), static_cast<int>(gd::SourceKind::Udp));
  m_source->addItem(tr("Recording played back as if live"), static_cast<int>(gd::SourceKind::Replay));
  m_source->addItem(tr("Sensor records internally (import its file afterwards)"), static_cast<int>(gd::SourceKind::Internal));
  m_source->addItem(tr("NilsPod over Bluetooth LE"), static_cast<int>(gd::SourceKind::Ble));
  m_bleAddress = new QComboBox(this);
  m_bleAddress->setEditable(true);
  m_bleAddress->setMinimumContentsLength(30);
  m_bleAddress->lineEdit()->setPlaceholderText(tr("the sensor's address, e.g. C4:9E:8A:12:6F:13"));
  auto* scanBle = new QPushButton(tr("Scan"), this);
  scanBle->setToolTip(tr("Look for NilsPods nearby (a few seconds)"));
  m_bleRow = new QWidget(this);
  auto* bleLay = new QHBoxLayout(m_bleRow);
  bleLay->setContentsMargins(0, 0, 0, 0);
  bleLay->addWidget(m_bleAddress, 1);
  bleLay->addWidget(scanBle);
  m_bleStatus = new QLabel(core::io::nilspod_ble::transportAvailable()
                               ? tr("The sensor's configuration (rate, ranges) is read from it when the session starts.")
                               : tr("Bluetooth LE is not available in this build (Qt Bluetooth missing)."),
                           this);
  m_bleStatus->setWordWrap(true);
  connect(scanBle, &QPushButton::clicked, this, [this] { scanBluetooth(); });
  m_speed = new QDoubleSpinBox(this);
  m_speed->setRange(0.1, 1000.0);
  m_speed->setDecimals(1);
  m_speed->setValue(1.0);
  m_speed->setSuffix(QStringLiteral("×"));
  m_serialPort = new QLineEdit(QStringLiteral("/dev/ttyUSB0"), this);
  m_serialPort->setToolTip(tr("The port's device file; pick one from the list or type a path"));
  m_ports = new QComboBox(this);
  m_ports->setMinimumContentsLength(36);
  m_ports->setSizeAdjustPolicy(QComboBox::AdjustToMinimumContentsLengthWithIcon);
  auto* refreshPorts = new QPushButton(tr("Refresh"), this);
  refreshPorts->setToolTip(tr("List the serial ports again (after plugging a device in)"));
  m_portRow = new QWidget(this);
  auto* portLay = new QHBoxLayout(m_portRow);
  portLay->setContentsMargins(0, 0, 0, 0);
  portLay->addWidget(m_ports, 2);
  portLay->addWidget(refreshPorts);
  portLay->addWidget(m_serialPort, 1);
  m_portHint = new QLabel(this);
  m_portHint->setWordWrap(true);
  m_portHint->setTextInteractionFlags(Qt::TextSelectableByMouse);
  m_portHint->setStyleSheet(
      QStringLiteral("color:%1;").arg(Theme::instance()->statusColour(Theme::Status::Error).name()));
  m_portHint->setVisible(false);
  m_baud = new QSpinBox(this);
  m_baud->setRange(0, 4000000);
  m_baud->setSpecialValueText(tr("as the device profile"));
  m_baud->setValue(0);
  m_profile = new QComboBox(this);
  m_profile->addItem(tr("generic (g, deg/s, 100 Hz)"), QString());
  for (const auto& e : gd::listDeviceProfiles()) {
    m_profile->addItem(e.problem.empty() ? q(e.name) : tr("%1 (unusable: %2)").arg(q(e.name), q(e.problem)), q(e.path));
    m_profile->setItemData(m_profile->count() - 1, q(e.path), Qt::ToolTipRole);
  }
  m_udpPort = new QSpinBox(this);
  m_udpPort->setRange(1, 65535);
  m_udpPort->setValue(5005);
  m_replayFile = new QLineEdit(this);
  m_replayFile->setPlaceholderText(tr("NilsPod .bin, CSV or session file (SI units)"));
  m_calibration = new QComboBox(this);
  m_sessionDir = new QLineEdit(
      settings.value(QStringLiteral("session/dir"), QDir::home().filePath(QStringLiteral("GimbalLab/sessions"))).toString(),
      this);
  m_storeRoot = new QLineEdit(settings
                                  .value(QStringLiteral("calibration/storeRoot"),
                                         QDir::home().filePath(QStringLiteral("GimbalLab/calibrations")))
                                  .toString(),
                              this);
  form->addRow(tr("Sensor id"), m_sensor);
  form->addRow(QString(), m_sensorProblem);
  form->addRow(tr("Operator"), m_operator);
  form->addRow(tr("Protocol"), m_protocol);
  form->addRow(QString(), m_protocolInfo);
  form->addRow(tr("Repetitions"), m_reps);
  form->addRow(tr("Data source"), m_source);
  form->addRow(tr("Simulator speed"), m_speed);
  form->addRow(tr("Serial port"), m_portRow);
  form->addRow(QString(), m_portHint);
  form->addRow(tr("Baud rate"), m_baud);
  form->addRow(tr("Device profile"), m_profile);
  form->addRow(tr("UDP port"), m_udpPort);
  form->addRow(tr("Recording to play back"), m_replayFile);
  form->addRow(tr("Sensor (Bluetooth LE)"), m_bleRow);
  form->addRow(QString(), m_bleStatus);
  form->addRow(tr("Calibration to apply"), m_calibration);
  form->addRow(tr("Calibration store"), m_storeRoot);
  form->addRow(tr("Session folder"), m_sessionDir);
  auto* formBox = new QWidget(this);
  formBox->setLayout(form);
  formBox->setMaximumWidth(1100);
  outer->addWidget(formBox);
  auto* start = new QPushButton(tr("Start session"), this);
  start->setStyleSheet(QStringLiteral("font-size:16pt; padding:10px;"));
  auto* resume = new QPushButton(tr("Resume last interrupted session…"), this);
  auto* row = new QHBoxLayout;
  row->addWidget(start);
  row->addWidget(resume);
  row->addStretch();
  outer->addLayout(row);
  outer->addStretch();
  setStyleSheet(QStringLiteral("QLabel, QLineEdit, QComboBox, QSpinBox, QDoubleSpinBox { font-size:12pt; }"));

  connect(m_protocol, &QComboBox::currentIndexChanged, this, [this] {
    const auto p = core::protocols::findProtocol(protocolName().toStdString());
    if (!p) return;
    m_protocolInfo->setText(q(p->description));
    m_reps->setValue(std::max(1, p->repetitions));
  });
  emit m_protocol->currentIndexChanged(m_protocol->currentIndex());
  connect(m_source, &QComboBox::currentIndexChanged, this, [this] { updateSourceFields(); });
  connect(refreshPorts, &QPushButton::clicked, this, [this] { refreshSerialPorts(); });
  connect(m_ports, &QComboBox::activated, this, [this](int i) {
    const QString path = m_ports->itemData(i).toString();
    if (!path.isEmpty()) m_serialPort->setText(path);
  });
  connect(m_serialPort, &QLineEdit::textChanged, this, [this] { updatePortHint(); });
  connect(m_sensor, &QLineEdit::textChanged, this, [this] {
    const auto why = cal::sensorIdProblem(m_sensor->text().trimmed().toStdString());
    const bool bad = !m_sensor->text().trimmed().isEmpty() && !why.empty();
    m_sensorProblem->setText(bad ? q(why) : QString());
    m_sensorProblem->setVisible(bad);
  });
  connect(m_sensor, &QLineEdit::editingFinished, this, [this] { reloadCalibrations(); });
  connect(m_storeRoot, &QLineEdit::editingFinished, this, [this] { reloadCalibrations(); });
  connect(start, &QPushButton::clicked, this, &WizardSetupPage::startRequested);
  connect(resume, &QPushButton::clicked, this, &WizardSetupPage::resumeRequested);
  refreshSerialPorts();
  updateSourceFields();
  reloadCalibrations();
}

int WizardSetupPage::refreshSerialPorts() {
  const QString current = m_serialPort->text().trimmed();
  m_ports->clear();
  const auto ports = QSerialPortInfo::availablePorts();
  if (ports.isEmpty()) m_ports->addItem(tr("no serial port found — plug the device in and press Refresh"), QString());
  for (const auto& p : ports) {
    QStringList about;
    if (!p.description().isEmpty()) about << p.description();
    if (!p.manufacturer().isEmpty() && !p.description().contains(p.manufacturer())) about << p.manufacturer();
    if (!p.serialNumber().isEmpty()) about << tr("serial number %1").arg(p.serialNumber());
    const QString text = about.isEmpty() ? p.portName() : QStringLiteral("%1 — %2").arg(p.portName(), about.join(QStringLiteral(", ")));
    m_ports->addItem(text, p.systemLocation());
    m_ports->setItemData(m_ports->count() - 1, p.systemLocation(), Qt::ToolTipRole);
  }
  const int i = m_ports->findData(current);
  if (i >= 0) m_ports->setCurrentIndex(i);
  updatePortHint();
  return static_cast<int>(ports.size());
}

void WizardSetupPage::updatePortHint() {
  std::string path = m_serialPort->text().trimmed().toStdString();
  if (!path.empty() && path.front() != '/') path = "/dev/" + path;
  const std::string hint = path.empty() ? std::string() : core::io::serialPermissionHint(path);
  m_portHint->setText(hint.empty() ? QString() : tr("Cannot use this port: %1.").arg(q(hint)));
  m_portHint->setVisible(!hint.empty() && sourceKind() == gd::SourceKind::Serial);
}

QString WizardSetupPage::serialPortHint() const { return m_portHint->text(); }

int WizardSetupPage::scanBluetooth(double timeout_s) {
  auto transport = core::io::nilspod_ble::makeTransport();
  if (!transport) {
    m_bleStatus->setText(tr("Bluetooth LE is not available in this build (Qt Bluetooth missing)."));
    return 0;
  }
  m_bleStatus->setText(tr("Scanning …"));
  auto found = transport->scan(timeout_s);
  if (!found) {
    m_bleStatus->setText(q(found.error().message));
    return 0;
  }
  const QString typed = m_bleAddress->currentText();
  m_bleAddress->clear();
  int n = 0;
  for (const auto& a : *found) {
    // NilsPods advertise as "NilsPodX-XXXX"; others are listed after them.
    const QString name = a.name.empty() ? tr("(no name)") : q(a.name);
    m_bleAddress->addItem(tr("%1 — %2 (%3 dBm)").arg(name, q(a.address)).arg(a.rssi), q(a.address));
    ++n;
  }
  if (n == 0) m_bleAddress->setEditText(typed);
  m_bleStatus->setText(n > 0 ? tr("%n device(s) found.", nullptr, n) : tr("No Bluetooth LE device found: is the sensor switched on and near?"));
  return n;
}

gd::SourceKind WizardSetupPage::sourceKind() const {
  return static_cast<gd::SourceKind>(m_source->currentData().toInt());
}

void WizardSetupPage::updateSourceFields() {
  // Only the fields of the chosen source are shown.
  const auto k = sourceKind();
  const bool device = k == gd::SourceKind::Serial || k == gd::SourceKind::Udp;
  m_form->setRowVisible(m_speed, k == gd::SourceKind::Simulator || k == gd::SourceKind::Replay);
  m_form->setRowVisible(m_portRow, k == gd::SourceKind::Serial);
  m_form->setRowVisible(m_portHint, k == gd::SourceKind::Serial && !m_portHint->text().isEmpty());
  m_form->setRowVisible(m_baud, k == gd::SourceKind::Serial);
  m_form->setRowVisible(m_profile, device);
  m_form->setRowVisible(m_udpPort, k == gd::SourceKind::Udp);
  m_form->setRowVisible(m_replayFile, k == gd::SourceKind::Replay);
  // A sensor that records internally can have its logging started and stopped over Bluetooth LE too.
  const bool ble = k == gd::SourceKind::Ble || k == gd::SourceKind::Internal;
  m_form->setRowVisible(m_bleRow, ble);
  m_form->setRowVisible(m_bleStatus, ble);
  const QString bleTip =
      k == gd::SourceKind::Internal
          ? tr("The session starts and stops the sensor's logging over Bluetooth LE. Leave the address empty "
               "to start and stop the recording on the sensor by hand.")
          : tr("The sensor's Bluetooth LE address; its samples are streamed live.");
  if (auto* label = m_form->labelForField(m_bleRow)) label->setToolTip(bleTip);
  m_bleAddress->lineEdit()->setPlaceholderText(
      k == gd::SourceKind::Internal ? tr("empty: the recording is started on the sensor by hand")
                                    : tr("the sensor's address, e.g. C4:9E:8A:12:6F:13"));
  m_bleRow->setToolTip(bleTip);
  m_bleAddress->setToolTip(bleTip);
}

void WizardSetupPage::reloadCalibrations() {
  m_calibration->clear();
  m_calibration->addItem(tr("none (data as it comes)"), QString());
  const QString id = m_sensor->text().trimmed();
  if (id.isEmpty() || m_storeRoot->text().isEmpty()) return;
  const cal::CalibrationStore store(m_storeRoot->text().toStdString());
  const auto list = store.list(id.toStdString());
  if (!list) return;
  for (const auto& c : *list)
    m_calibration->addItem(tr("%1 (%2)").arg(q(cal::formatCalTime(c.time)), q(std::string(cal::calTypeName(c.cal_type)))),
                           q(c.path));
  // Propose the newest one (the list is in time order).
  if (m_calibration->count() > 1) m_calibration->setCurrentIndex(m_calibration->count() - 1);
}

gd::GuidedSessionSetup WizardSetupPage::setup() const {
  gd::GuidedSessionSetup s;
  s.sensor_id = m_sensor->text().trimmed().toStdString();
  s.operator_name = m_operator->text().trimmed().toStdString();
  s.protocol = protocolName().toStdString();
  s.repetitions = m_reps->value();
  s.source.kind = sourceKind();
  s.source.speed = m_speed->value();
  s.source.serial_port = m_serialPort->text().trimmed().toStdString();
  s.source.baud = m_baud->value();
  s.source.udp_port = m_udpPort->value();
  s.source.replay_file = m_replayFile->text().trimmed().toStdString();
  if (s.source.kind == gd::SourceKind::Ble || s.source.kind == gd::SourceKind::Internal) {
    // Only the kinds that show the address get it. A listed sensor carries its address as data; a
    // typed one is the text.
    const int i = m_bleAddress->currentIndex();
    const QString listed = i >= 0 && m_bleAddress->itemText(i) == m_bleAddress->currentText() ? m_bleAddress->itemData(i).toString() : QString();
    s.source.ble_address = (listed.isEmpty() ? m_bleAddress->currentText() : listed).trimmed().toStdString();
  }
  s.source.device_profile = m_profile->currentData().toString().toStdString();
  s.calibration_path = m_calibration->currentData().toString().toStdString();
  s.simulation = m_sim;
  s.session_dir = sessionDir().toStdString();
  s.store_root = calibrationStoreRoot().toStdString();
  return s;
}

void WizardSetupPage::setSetup(const gd::GuidedSessionSetup& s) {
  setProtocol(q(s.protocol));
  m_sensor->setText(q(s.sensor_id));
  m_operator->setText(q(s.operator_name));
  if (s.repetitions > 0) m_reps->setValue(s.repetitions);
  setSource(s.source);
  m_sim = s.simulation;
  if (!s.session_dir.empty()) m_sessionDir->setText(q(s.session_dir));
  if (!s.store_root.empty()) m_storeRoot->setText(q(s.store_root));
  reloadCalibrations();
  const int c = m_calibration->findData(q(s.calibration_path));
  m_calibration->setCurrentIndex(c >= 0 ? c : 0);
}

bool WizardSetupPage::setProtocol(const QString& name) {
  const int i = m_protocol->findData(name);
  if (i < 0) return false;
  m_protocol->setCurrentIndex(i);
  return true;
}
QString WizardSetupPage::protocolName() const { return m_protocol->currentData().toString(); }
void WizardSetupPage::setSensorId(const QString& id) {
  m_sensor->setText(id);
  reloadCalibrations();
}
void WizardSetupPage::setOperatorName(const QString& name) { m_operator->setText(name); }
void WizardSetupPage::setRepetitions(int n) { m_reps->setValue(n); }
void WizardSetupPage::setSessionDir(const QString& dir) { m_sessionDir->setText(dir); }
QString WizardSetupPage::sessionDir() const { return m_sessionDir->text(); }
void WizardSetupPage::setCalibrationStoreRoot(const QString& root) {
  m_storeRoot->setText(root);
  reloadCalibrations();
}
QString WizardSetupPage::calibrationStoreRoot() const { return m_storeRoot->text(); }

void WizardSetupPage::setSource(const gd::SourceSettings& source) {
  m_source->setCurrentIndex(std::max(0, m_source->findData(static_cast<int>(source.kind))));
  if (source.speed > 0.0) m_speed->setValue(source.speed);
  if (!source.serial_port.empty()) m_serialPort->setText(q(source.serial_port));
  m_baud->setValue(source.baud);
  if (source.udp_port > 0) m_udpPort->setValue(source.udp_port);
  if (!source.replay_file.empty()) m_replayFile->setText(q(source.replay_file));
  if (!source.ble_address.empty()) m_bleAddress->setEditText(q(source.ble_address));
  if (!source.device_profile.empty()) {
    int i = m_profile->findData(q(source.device_profile));
    if (i < 0) {
      m_profile->addItem(q(source.device_profile), q(source.device_profile));
      i = m_profile->count() - 1;
    }
    m_profile->setCurrentIndex(i);
  }
  updateSourceFields();
}

void WizardSetupPage::remember() const {
  QSettings s;
  s.setValue(QStringLiteral("session/sensor"), m_sensor->text().trimmed());
  s.setValue(QStringLiteral("session/operator"), m_operator->text());
  s.setValue(QStringLiteral("session/dir"), sessionDir());
}

}  // namespace gimballab::ui
