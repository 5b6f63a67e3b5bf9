#include "ui/calibration_display.hpp"

#include <QObject>

#include "core/result_table.hpp"

namespace gimballab::ui {

using core::calibration::Grade;

GradeStyle gradeStyle(Grade g) {
  switch (g) {
    case Grade::Pass:
      return {QColor(221, 242, 226), QColor(25, 105, 50), "✓"};
    case Grade::Warn:
      return {QColor(255, 238, 190), QColor(125, 82, 0), "!"};
    case Grade::Fail:
      return {QColor(250, 215, 212), QColor(160, 25, 25), "✗"};
  }
  return {Qt::white, Qt::black, "?"};
}

QString gradeStyleSheet(Grade g) {
  const GradeStyle s = gradeStyle(g);
  return QStringLiteral("background:%1; color:%2; border-radius:4px").arg(s.bg.name(), s.fg.name());
}

QString gradeLabel(Grade g) {
  switch (g) {
    case Grade::Pass:
      return QObject::tr("pass");
    case Grade::Warn:
      return QObject::tr("warn");
    case Grade::Fail:
      return QObject::tr("fail");
  }
  return {};
}

QString unitText(const std::string& unit) {
  if (unit == "m/s^2") return QStringLiteral("m/s²");
  if (unit == "deg/s") return QStringLiteral("°/s");
  return QString::fromStdString(unit);
}

QColor sectionColour(std::size_t index) {
  static const QColor kColours[9] = {
      QColor(214, 64, 64),   QColor(240, 150, 140), QColor(60, 150, 70),
      QColor(140, 200, 120), QColor(60, 100, 200),  QColor(130, 170, 235),
      QColor(130, 30, 30),   QColor(25, 95, 40),    QColor(30, 50, 130)};
  return index < 9 ? kColours[index] : QColor(Qt::gray);
}

QString fixedText(double v, int decimals) {
  return QString::fromStdString(core::formatFixed(v, decimals));  // no "-0.000" for a tiny negative
}

}  // namespace gimballab::ui
