#pragma once
/// \file dial_control.hpp
/// One gimbal dial: a round knob and a spin box in degrees, snapping to the 18 deg detents
/// unless free mode is on.
#include <QWidget>

class QDial;
class QDoubleSpinBox;
class QLabel;

namespace gimballab::widgets {

class DialControl : public QWidget {
  Q_OBJECT
 public:
  DialControl(const QString& title, QWidget* parent = nullptr);
  /// Current angle, degrees in [0, 360).
  double value() const { return m_value; }
  /// Sets the angle (snapped unless free); emits valueChanged if it changed.
  void setValue(double angle_deg);
  /// Free mode: any angle (0.1 deg steps); otherwise multiples of 18 deg.
  void setFreeMode(bool free);
  bool freeMode() const { return m_free; }
  /// Steps one detent (18 deg) up or down.
  void stepDetent(int direction);

 signals:
  void valueChanged(double angle_deg);

 private:
  double m_value = 0.0;
  bool m_free = false;
  bool m_updating = false;
  QDial* m_dial;
  QDoubleSpinBox* m_spin;
  QLabel* m_title;
};

}  // namespace gimballab::widgets
