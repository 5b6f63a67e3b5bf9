#include "ui/calibration_units_dialog.hpp"

#include <QComboBox>
#include <QDialogButtonBox>
#include <QDoubleSpinBox>
#include <QFileInfo>
#include <QFormLayout>
#include <QLabel>
#include <QVBoxLayout>

namespace gimballab::ui {

CalibrationUnitsDialog::CalibrationUnitsDialog(const QString& file, const QString& why,
                                               const core::io::LoadOptions& initial, QWidget* parent)
    : QDialog(parent) {
  setWindowTitle(tr("Units of %1").arg(QFileInfo(file).fileName()));
  auto* text = new QLabel(tr("<p><b>%1</b> does not say everything needed to read it: the units of its "
                             "samples or its sampling rate.</p><p style='color:#555'>%2</p>"
                             "<p>Raw sensor counts are <tt>a.u.</tt>; the calibration then maps counts to "
                             "m/s² and °/s.</p>")
                              .arg(QFileInfo(file).fileName().toHtmlEscaped(), why.toHtmlEscaped()),
                          this);
  text->setWordWrap(true);
  m_acc = new QComboBox(this);
  m_acc->setEditable(true);
  m_acc->addItems({QStringLiteral("a.u."), QStringLiteral("m/s^2"), QStringLiteral("g")});
  m_gyr = new QComboBox(this);
  m_gyr->setEditable(true);
  m_gyr->addItems({QStringLiteral("a.u."), QStringLiteral("deg/s"), QStringLiteral("rad/s")});
  if (!initial.from_acc_unit.empty()) m_acc->setCurrentText(QString::fromStdString(initial.from_acc_unit));
  if (!initial.from_gyr_unit.empty()) m_gyr->setCurrentText(QString::fromStdString(initial.from_gyr_unit));
  m_rate = new QDoubleSpinBox(this);
  m_rate->setRange(0.1, 100000.0);
  m_rate->setDecimals(3);
  m_rate->setSuffix(tr(" Hz"));
  m_rate->setValue(initial.rate_hz > 0 ? initial.rate_hz : 204.8);
  auto* form = new QFormLayout;
  form->addRow(tr("Accelerometer unit"), m_acc);
  form->addRow(tr("Gyroscope unit"), m_gyr);
  form->addRow(tr("Sampling rate (if the file has no time column)"), m_rate);
  auto* buttons = new QDialogButtonBox(QDialogButtonBox::Ok | QDialogButtonBox::Cancel, this);
  connect(buttons, &QDialogButtonBox::accepted, this, &QDialog::accept);
  connect(buttons, &QDialogButtonBox::rejected, this, &QDialog::reject);
  auto* layout = new QVBoxLayout(this);
  layout->addWidget(text);
  layout->addLayout(form);
  layout->addWidget(buttons);
}

core::io::LoadOptions CalibrationUnitsDialog::options() const {
  core::io::LoadOptions o;
  o.from_acc_unit = m_acc->currentText().trimmed().toStdString();
  o.from_gyr_unit = m_gyr->currentText().trimmed().toStdString();
  o.rate_hz = m_rate->value();
  return o;
}

bool loadErrorNeedsOptions(const core::Error& error) {
  return error.kind == core::ErrorKind::Units || error.kind == core::ErrorKind::Rate;
}

}  // namespace gimballab::ui
