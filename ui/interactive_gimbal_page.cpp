#include "ui/interactive_gimbal_page.hpp"

#include <QCheckBox>
#include <QGridLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QLabel>
#include <QPushButton>
#include <QVBoxLayout>
#include <cmath>

#include "ui/theme.hpp"
#include "widgets/dial_control.hpp"
#include "widgets/gimbal_view_3d.hpp"

namespace gimballab::ui {

using core::gimbal::DialAngles;
using core::gimbal::Joint;
using core::math::Quat;
using core::math::Vec3;

namespace {
/// How fast the drawn gimbal follows a dial change, deg/s (about a hand turning a knob).
constexpr double kFollowSpeed_deg_s = 240.0;

QLabel* readout(QWidget* parent) {
  auto* l = new QLabel(parent);
  QFont f(QStringLiteral("DejaVu Sans Mono"));
  f.setStyleHint(QFont::Monospace);
  f.setPointSize(10);
  l->setFont(f);
  l->setTextInteractionFlags(Qt::TextSelectableByMouse);
  return l;
}

double approach(double shown, double target, double maxStep) {
  // Dials wrap at 360: move the short way round.
  double diff = std::fmod(target - shown, 360.0);
  if (diff > 180.0) diff -= 360.0;
  if (diff < -180.0) diff += 360.0;
  if (std::abs(diff) <= maxStep) return target;
  return shown + std::copysign(maxStep, diff);
}
}  // namespace

InteractiveGimbalPage::InteractiveGimbalPage(QWidget* parent) : QWidget(parent) {
  m_view = new widgets::GimbalView3D(this);
  m_bearing = new widgets::DialControl(tr("Bearing"), this);
  m_outer = new widgets::DialControl(tr("Outer device"), this);
  m_inner = new widgets::DialControl(tr("Inner device"), this);
  m_free = new QCheckBox(tr("Free angles (no 18° detents)"), this);
  auto* zero = new QPushButton(tr("Zero position"), this);
  auto* ninety = new QPushButton(tr("90° position"), this);

  auto* dials = new QGroupBox(tr("Dials"), this);
  auto* dialLayout = new QGridLayout(dials);
  dialLayout->addWidget(m_bearing, 0, 0);
  dialLayout->addWidget(m_outer, 0, 1);
  dialLayout->addWidget(m_inner, 0, 2);
  dialLayout->addWidget(m_free, 1, 0, 1, 3);
  auto* presets = new QHBoxLayout;
  presets->addWidget(zero);
  presets->addWidget(ninety);
  presets->addStretch(1);
  dialLayout->addLayout(presets, 2, 0, 1, 3);

  m_quat = readout(this);
  m_euler = readout(this);
  m_acc = readout(this);
  m_gyr = readout(this);
  m_up = readout(this);
  auto* values = new QGroupBox(tr("Sensor"), this);
  auto* valueLayout = new QGridLayout(values);
  int row = 0;
  for (auto [name, label] : {std::pair{tr("q_ES (w, x, y, z)"), m_quat}, std::pair{tr("Euler ZYX"), m_euler},
                             std::pair{tr("Accelerometer"), m_acc}, std::pair{tr("Gyroscope"), m_gyr},
                             std::pair{tr("Axis up"), m_up}}) {
    auto* n = new QLabel(name, values);
    Theme::instance()->setMuted(n);
    valueLayout->addWidget(n, row, 0, Qt::AlignTop);
    valueLayout->addWidget(label, row, 1);
    ++row;
  }
  m_lock = new QLabel(this);
  m_lock->setWordWrap(true);
  m_lock->setMinimumHeight(80);
  m_lock->setAlignment(Qt::AlignTop | Qt::AlignLeft);
  auto* lockBox = new QGroupBox(tr("Gimbal lock"), this);
  auto* lockLayout = new QVBoxLayout(lockBox);
  lockLayout->addWidget(m_lock);

  auto* side = new QVBoxLayout;
  side->addWidget(dials);
  side->addWidget(values);
  side->addWidget(lockBox);
  side->addStretch(1);
  auto* sideWidget = new QWidget(this);
  sideWidget->setLayout(side);
  sideWidget->setMinimumWidth(440);
  sideWidget->setMaximumWidth(520);
  auto* layout = new QHBoxLayout(this);
  layout->addWidget(m_view, 3);
  layout->addWidget(sideWidget, 2);

  for (auto* d : {m_bearing, m_outer, m_inner})
    connect(d, &widgets::DialControl::valueChanged, this, &InteractiveGimbalPage::onTargetChanged);
  connect(m_free, &QCheckBox::toggled, this, [this](bool on) {
    for (auto* d : {m_bearing, m_outer, m_inner}) d->setFreeMode(on);
  });
  connect(zero, &QPushButton::clicked, this, [this] { setDials({0, 0, 0}); });
  connect(ninety, &QPushButton::clicked, this, [this] { setDials({0, 90, 0}); });
  m_timer.setInterval(16);
  connect(&m_timer, &QTimer::timeout, this, &InteractiveGimbalPage::tick);
  m_clock.start();
  updateReadouts(Vec3::Zero());
  m_view->setDials(m_shown);
  // The lock note's colours are the theme's status colours.
  connect(Theme::instance(), &Theme::changed, this, [this] { m_lock->setText(lockText()); });
}

widgets::DialControl* InteractiveGimbalPage::dial(Joint j) const {
  return j == Joint::Bearing ? m_bearing : j == Joint::Outer ? m_outer : m_inner;
}

void InteractiveGimbalPage::setDials(const DialAngles& d, bool animate) {
  m_bearing->setValue(d.bearing_deg);
  m_outer->setValue(d.outer_deg);
  m_inner->setValue(d.inner_deg);
  onTargetChanged();
  if (!animate) {
    m_shown = m_target;
    m_view->setDials(m_shown);
    updateReadouts(Vec3::Zero());
  }
}

void InteractiveGimbalPage::onTargetChanged() {
  m_target = {m_bearing->value(), m_outer->value(), m_inner->value()};
  m_lastMs = m_clock.elapsed();
  if (!m_timer.isActive()) m_timer.start();
}

void InteractiveGimbalPage::tick() {
  const qint64 now = m_clock.elapsed();
  const double dt = std::max(1e-3, static_cast<double>(now - m_lastMs) / 1000.0);
  m_lastMs = now;
  const double step = kFollowSpeed_deg_s * dt;
  const DialAngles before = m_shown;
  m_shown.bearing_deg = approach(m_shown.bearing_deg, m_target.bearing_deg, step);
  m_shown.outer_deg = approach(m_shown.outer_deg, m_target.outer_deg, step);
  m_shown.inner_deg = approach(m_shown.inner_deg, m_target.inner_deg, step);
  // The simulated gyroscope reads the rate between the two drawn poses, in the sensor frame.
  const Quat q0 = m_model.q_ES(before), q1 = m_model.q_ES(m_shown);
  const Vec3 gyr = core::math::quatLog(q0.conjugate() * q1) / dt;
  m_view->setDials(m_shown);
  updateReadouts(gyr);
  if (m_shown == m_target && gyr.norm() == 0.0) m_timer.stop();
}

QString InteractiveGimbalPage::lockText() const {
  const Theme* theme = Theme::instance();
  const QString error = theme->statusColour(Theme::Status::Error).name();
  const QString warning = theme->statusColour(Theme::Status::Warning).name();
  const double margin = m_model.lockMargin_deg(m_shown);
  if (margin < 0.5)
    return tr("<b style='color:%2'>Gimbal lock.</b> The outer device is at %1°: the inner axis "
              "(Z<sub>S</sub>) is vertical and parallel to the bearing axis, so bearing and inner device "
              "turn the sensor about the same axis and one degree of freedom is lost.")
        .arg(m_shown.outer_deg, 0, 'f', 0)
        .arg(error);
  if (margin < 30.0)
    return tr("<b style='color:%2'>Near gimbal lock.</b> Inner and bearing axes are %1° apart; at 0° "
              "(outer at 0° or 180°) one degree of freedom is lost.")
        .arg(margin, 0, 'f', 1)
        .arg(warning);
  QString s = tr("All three axes are independent (inner and bearing axes %1° apart; 90° is best, reached "
                 "at outer 90°).")
                  .arg(margin, 0, 'f', 1);
  const auto e = core::math::toEulerZyxDeg(m_model.q_ES(m_shown));
  if (std::abs(std::abs(e.pitch_deg) - 90.0) < 10.0)
    s += tr("<br><b style='color:%2'>Euler singularity:</b> pitch is %1°; near ±90° the ZYX angles "
            "cannot separate roll from yaw (the gimbal itself is fine here).")
             .arg(e.pitch_deg, 0, 'f', 1)
             .arg(warning);
  return s;
}

void InteractiveGimbalPage::updateReadouts(const Vec3& gyr_S_rad_s) {
  const Quat q = m_model.q_ES(m_shown);
  const Quat qp = core::math::positiveW(q);
  m_quat->setText(QStringLiteral("%1 %2 %3 %4")
                      .arg(qp.w(), 7, 'f', 4).arg(qp.x(), 7, 'f', 4).arg(qp.y(), 7, 'f', 4).arg(qp.z(), 7, 'f', 4));
  const auto e = core::math::toEulerZyxDeg(q);
  m_euler->setText(tr("roll %1°  pitch %2°  yaw %3°")
                       .arg(e.roll_deg, 0, 'f', 1).arg(e.pitch_deg, 0, 'f', 1).arg(e.yaw_deg, 0, 'f', 1));
  const Vec3 acc_g = q.conjugate() * Vec3::UnitZ();
  m_acc->setText(QStringLiteral("x %1  y %2  z %3 g").arg(acc_g.x(), 6, 'f', 3).arg(acc_g.y(), 6, 'f', 3).arg(acc_g.z(), 6, 'f', 3));
  m_acc->setToolTip(tr("Specific force of an ideal accelerometer at rest, in g"));
  const Vec3 g = gyr_S_rad_s * core::math::kDegPerRad;
  m_gyr->setText(QStringLiteral("x %1  y %2  z %3 °/s").arg(g.x(), 7, 'f', 1).arg(g.y(), 7, 'f', 1).arg(g.z(), 7, 'f', 1));
  const auto up = core::gimbal::axisUp(q);
  m_up->setText(tr("%1_S (%2° from vertical)").arg(QString::fromStdString(up.axis)).arg(up.off_vertical_deg, 0, 'f', 1));
  m_lock->setText(lockText());
}

}  // namespace gimballab::ui
