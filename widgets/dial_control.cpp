#include "widgets/dial_control.hpp"

#include <QDial>
#include <QDoubleSpinBox>
#include <QLabel>
#include <QVBoxLayout>
#include <cmath>

#include "core/gimbal/gimbal_model.hpp"

namespace gimballab::widgets {

namespace {
double wrap360(double a) {
  double w = std::fmod(a, 360.0);
  if (w < 0) w += 360.0;
  if (w >= 360.0 - 1e-9) w = 0.0;
  return w;
}
}  // namespace

DialControl::DialControl(const QString& title, QWidget* parent) : QWidget(parent) {
  auto* layout = new QVBoxLayout(this);
  layout->setContentsMargins(4, 4, 4, 4);
  m_title = new QLabel(title, this);
  m_title->setAlignment(Qt::AlignCenter);
  QFont f = m_title->font();
  f.setBold(true);
  m_title->setFont(f);
  m_dial = new QDial(this);
  m_dial->setRange(0, 3599);  // tenths of a degree
  m_dial->setWrapping(true);
  m_dial->setNotchesVisible(true);
  m_dial->setNotchTarget(18.0);
  m_dial->setSingleStep(180);
  m_dial->setPageStep(180);
  m_dial->setMinimumSize(90, 90);
  m_dial->setAccessibleName(title + " dial");
  m_spin = new QDoubleSpinBox(this);
  m_spin->setRange(0.0, 359.9);
  m_spin->setWrapping(true);
  m_spin->setSuffix(QStringLiteral(" °"));
  m_spin->setDecimals(1);
  m_spin->setSingleStep(core::gimbal::kDetent_deg);
  m_spin->setAlignment(Qt::AlignRight);
  m_spin->setAccessibleName(title + " angle in degrees");
  layout->addWidget(m_title);
  layout->addWidget(m_dial, 1);
  layout->addWidget(m_spin);
  // The knob's zero is at the bottom in Qt; turning it clockwise increases the value, as the
  // gimbal's dials do.
  connect(m_dial, &QDial::valueChanged, this, [this](int v) {
    if (!m_updating) setValue(wrap360(v / 10.0 + 180.0));
  });
  connect(m_spin, &QDoubleSpinBox::valueChanged, this, [this](double v) {
    if (!m_updating) setValue(v);
  });
  setValue(0.0);
}

void DialControl::setValue(double angle_deg) {
  double v = wrap360(angle_deg);
  if (!m_free) v = wrap360(core::gimbal::snapToDetent(v));
  const bool changed = std::abs(v - m_value) > 1e-9;
  m_value = v;
  m_updating = true;
  m_dial->setValue(static_cast<int>(std::lround(wrap360(v - 180.0) * 10.0)) % 3600);
  m_spin->setValue(v);
  m_updating = false;
  if (changed) emit valueChanged(m_value);
}

void DialControl::setFreeMode(bool free) {
  m_free = free;
  m_spin->setSingleStep(free ? 0.1 : core::gimbal::kDetent_deg);
  if (!free) setValue(m_value);
}

void DialControl::stepDetent(int direction) { setValue(m_value + direction * core::gimbal::kDetent_deg); }

}  // namespace gimballab::widgets
