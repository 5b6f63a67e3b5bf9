#pragma once
/// \file interactive_gimbal_page.hpp
/// Teaching mode: the 3D gimbal with three dials, readouts of q_ES, Euler ZYX and the
/// simulated accelerometer / gyroscope, and an explanation of gimbal lock.
#include <QElapsedTimer>
#include <QTimer>
#include <QWidget>

#include "core/gimbal/gimbal_model.hpp"

class QLabel;
class QCheckBox;

namespace gimballab::widgets {
class GimbalView3D;
class DialControl;
}  // namespace gimballab::widgets

namespace gimballab::ui {

class InteractiveGimbalPage : public QWidget {
  Q_OBJECT
 public:
  explicit InteractiveGimbalPage(QWidget* parent = nullptr);
  /// Sets the target dial readings; the drawn gimbal turns there at a hand-like speed.
  void setDials(const core::gimbal::DialAngles& d, bool animate = true);
  /// Dials as currently drawn.
  core::gimbal::DialAngles shownDials() const { return m_shown; }
  widgets::GimbalView3D* view() const { return m_view; }
  widgets::DialControl* dial(core::gimbal::Joint j) const;
  /// The explanation of gimbal lock for the shown dials (also shown on the page).
  QString lockText() const;

 private:
  void onTargetChanged();
  void tick();
  void updateReadouts(const core::math::Vec3& gyr_S_rad_s);

  widgets::GimbalView3D* m_view;
  widgets::DialControl* m_bearing;
  widgets::DialControl* m_outer;
  widgets::DialControl* m_inner;
  QCheckBox* m_free;
  QLabel* m_quat;
  QLabel* m_euler;
  QLabel* m_acc;
  QLabel* m_gyr;
  QLabel* m_lock;
  QLabel* m_up;
  core::gimbal::GimbalModel m_model;
  core::gimbal::DialAngles m_target, m_shown;
  QTimer m_timer;
  QElapsedTimer m_clock;
  qint64 m_lastMs = 0;
};

}  // namespace gimballab::ui
