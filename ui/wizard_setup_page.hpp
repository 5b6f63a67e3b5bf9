#pragma once
/// \file wizard_setup_page.hpp
/// The first page of the guided-session wizard: sensor, operator, protocol, repetitions, data
/// source (simulator with its speed, hand-driven simulator, serial port, UDP port, sensor
/// records internally; device profile from the bundled and the user's profiles), the
/// calibration to apply (from the sensor's store) and the folders. It only edits a
/// core::guided::GuidedSessionSetup; starting the session is the wizard's job.
#include <QString>
#include <QWidget>

#include "core/guided/guided_setup.hpp"

class QComboBox;
class QFormLayout;
class QDoubleSpinBox;
class QLabel;
class QLineEdit;
class QSpinBox;

namespace gimballab::ui {

class WizardSetupPage : public QWidget {
  Q_OBJECT
 public:
  explicit WizardSetupPage(QWidget* parent = nullptr);

  /// The setup as entered (simulation parameters as set by setSimulation()).
  core::guided::GuidedSessionSetup setup() const;
  /// Shows a setup (a resumed session's, or the command line's).
  void setSetup(const core::guided::GuidedSessionSetup& s);

  bool setProtocol(const QString& name);
  QString protocolName() const;
  void setSensorId(const QString& id);
  void setOperatorName(const QString& name);
  void setRepetitions(int n);
  void setSource(const core::guided::SourceSettings& source);
  void setSimulation(const core::gimbal::SimulationParams& params) { m_sim = params; }
  void setSessionDir(const QString& dir);
  QString sessionDir() const;
  void setCalibrationStoreRoot(const QString& root);
  QString calibrationStoreRoot() const;
  /// Remembers sensor, operator and folders for the next start of the app.
  void remember() const;
  /// Lists the serial ports again (QSerialPortInfo: name, description, serial number); returns
  /// how many were found. Shows the dialout hint for the chosen port when it may not be opened.
  int refreshSerialPorts();
  /// Scans for NilsPods over Bluetooth LE (a few seconds) and lists them; returns how many.
  int scanBluetooth(double timeout_s = 4.0);
  /// The hint shown under the serial port (empty when there is none).
  QString serialPortHint() const;

 signals:
  void startRequested();
  void resumeRequested();

 private:
  void reloadCalibrations();
  void updateSourceFields();
  void updatePortHint();
  core::guided::SourceKind sourceKind() const;

  QFormLayout* m_form;
  QLineEdit* m_sensor;
  QLabel* m_sensorProblem;
  QLineEdit* m_operator;
  QComboBox* m_protocol;
  QLabel* m_protocolInfo;
  QSpinBox* m_reps;
  QComboBox* m_source;
  QDoubleSpinBox* m_speed;
  QLineEdit* m_serialPort;
  QComboBox* m_ports;
  QComboBox* m_bleAddress;
  QWidget* m_bleRow;
  QLabel* m_bleStatus;
  QWidget* m_portRow;
  QLabel* m_portHint;
  QSpinBox* m_baud;
  QComboBox* m_profile;
  QSpinBox* m_udpPort;
  QLineEdit* m_replayFile;
  QComboBox* m_calibration;
  QLineEdit* m_sessionDir;
  QLineEdit* m_storeRoot;
  core::gimbal::SimulationParams m_sim;
};

}  // namespace gimballab::ui
