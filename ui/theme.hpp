#pragma once
/// \file theme.hpp
/// Light, dark or the desktop's own colours for the whole application: the widget palette
/// (Fusion style for light and dark), every QCustomPlot (background, axes, grid, legend, titles
/// and dark line or text items such as cursors and band labels), the 3D views' background, and
/// the status colours (ok / warning / error) for pages to use. Plots and 3D views created later
/// are themed when they are first shown (an event filter on the application), so pages need no
/// code for it. Also the font scale of the application.
#include <QColor>
#include <QFont>
#include <QObject>
#include <QPalette>
#include <QString>

class QCustomPlot;
class QWidget;

namespace gimballab::widgets {
class VtkGlWidget;
}

namespace gimballab::ui {

enum class ThemeChoice { System, Light, Dark };

/// "system", "light", "dark" (settings and menus), and back (unknown text: System).
QString themeName(ThemeChoice c);
ThemeChoice themeFromName(const QString& name);

class Theme : public QObject {
  Q_OBJECT
 public:
  /// The application's theme (created on first use, after the QApplication).
  static Theme* instance();

  /// Applies a choice: System keeps the desktop's palette and style, Light and Dark set
  /// Fusion with their palettes. Every existing plot and 3D view is recoloured.
  void apply(ThemeChoice choice);
  ThemeChoice choice() const { return m_choice; }
  /// True when the colours in force are dark (the dark choice, or a dark desktop palette).
  bool isDark() const;

  /// Scales the application font (1 = the desktop's size; clamped to 0.6 .. 2.5).
  void setFontScale(double scale);
  double fontScale() const { return m_fontScale; }

  static QPalette lightPalette();
  static QPalette darkPalette();

  enum class Status { Ok, Warning, Error };
  /// Colour of a status text or marker, readable on the current window colour.
  QColor statusColour(Status s) const;
  /// Secondary text (names beside values, hints): between the window's text and its
  /// background, with a contrast of at least 4.5 : 1 on the window colour.
  QColor mutedTextColour() const;
  /// Shows `w`'s text in mutedTextColour(), now and after every change of the theme.
  void setMuted(QWidget* w) const;
  /// Contrast ratio of two colours (WCAG 2 relative luminance, 1 .. 21).
  static double contrast(const QColor& a, const QColor& b);

  /// Colours one plot / one 3D view with the current palette (done for every plot and view by
  /// the theme; public for widgets drawn off-screen, e.g. the report's charts).
  void applyTo(QCustomPlot* plot) const;
  void applyTo(widgets::VtkGlWidget* view) const;

 signals:
  void changed();

 protected:
  bool eventFilter(QObject* watched, QEvent* event) override;

 private:
  explicit Theme(QObject* parent);
  void applyEverywhere();
  ThemeChoice m_choice = ThemeChoice::System;
  QPalette m_systemPalette;
  QString m_systemStyle;
  QFont m_baseFont;
  double m_fontScale = 1.0;
  bool m_applying = false;
};

}  // namespace gimballab::ui
