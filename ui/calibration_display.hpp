#pragma once
/// \file calibration_display.hpp
/// How the calibration workspace shows a grade, a unit and a number: the colours and symbol of
/// pass / warn / fail (the same in the section list, the results panel, the verdict and the
/// sensor history), the unit text of the plots and the fixed-decimal numbers.
#include <QColor>
#include <QString>
#include <cstddef>
#include <string>

#include "core/calibration/calibration_grades.hpp"

namespace gimballab::ui {

/// The look of a grade: background, text colour and a symbol, so that the grade does not rest
/// on colour alone.
struct GradeStyle {
  QColor bg;
  QColor fg;
  const char* symbol;
};

/// Pass green "✓", warn amber "!", fail red "✗".
GradeStyle gradeStyle(core::calibration::Grade g);

/// A style sheet painting a label in the colours of `g` (rounded corners).
QString gradeStyleSheet(core::calibration::Grade g);

/// "pass", "warn" or "fail", translated.
QString gradeLabel(core::calibration::Grade g);

/// The unit `unit` as shown ("m/s^2" as "m/s²", "deg/s" as "°/s", else as it is).
QString unitText(const std::string& unit);

/// Colour of section `index` (kFerrarisLabels order; bands and list): one hue per sensor axis,
/// as the curves (x red, y green, z blue); the "+ up" position strong, the "- up" position
/// light, the turn about the axis dark.
QColor sectionColour(std::size_t index);

/// `v` with `decimals` fixed decimals and a '.' (core::formatFixed: "0.000", never "-0.000").
QString fixedText(double v, int decimals);

}  // namespace gimballab::ui
