#include "ui/theme.hpp"

#include <qcustomplot.h>
#include <vtkActor2DCollection.h>
#include <vtkRenderer.h>
#include <vtkTextActor.h>
#include <vtkTextProperty.h>
#include <QApplication>
#include <QEvent>
#include <QProxyStyle>
#include <QStyle>
#include <QStyleOption>
#include <QStyleFactory>
#include <QWidget>
#include <algorithm>
#include <array>
#include <cmath>
#include <map>

#include "widgets/vtk_gl_widget.hpp"

namespace gimballab::ui {

namespace {

constexpr const char* kOriginal = "gimballabThemeOriginal";  // the colour a page gave, per key
constexpr const char* kApplied = "gimballabThemeApplied";    // the colour the theme put there
constexpr const char* kHooked = "gimballabThemeHooked";
constexpr const char* kMuted = "gimballabThemeMuted";  // the widget's text is secondary

/// sRGB channel to linear light (WCAG 2).
double linear(double c) { return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4); }
double luminance(const QColor& c) {
  return 0.2126 * linear(c.redF()) + 0.7152 * linear(c.greenF()) + 0.0722 * linear(c.blueF());
}

QColor mix(const QColor& a, const QColor& b, double t) {
  return QColor::fromRgbF(static_cast<float>(a.redF() + (b.redF() - a.redF()) * t),
                          static_cast<float>(a.greenF() + (b.greenF() - a.greenF()) * t),
                          static_cast<float>(a.blueF() + (b.blueF() - a.blueF()) * t));
}

bool paletteIsDark(const QPalette& p) { return p.color(QPalette::Window).lightness() < 128; }

/// The colour to show for `original` (a colour chosen for a light background): in a dark theme
/// dark colours get the lightness mirrored (black text turns light grey, a dark red a light
/// red); light and middle colours stay.
QColor forTheme(const QColor& original, bool dark) {
  if (!dark || !original.isValid() || original.lightness() >= 110) return original;
  QColor c = original.toHsl();
  c.setHsl(c.hslHue(), c.hslSaturation(), 255 - c.lightness(), c.alpha());
  return c;
}

/// Recolours one colour slot of a plot's item: remembers the page's own colour (also when the
/// page set a new one since the theme last touched it) and sets the themed one.
template <typename Get, typename Set>
void recolour(QObject* holder, const char* key, bool dark, Get get, Set set) {
  const QByteArray orig = QByteArray(kOriginal) + key, applied = QByteArray(kApplied) + key;
  const QColor current = get();
  const QVariant last = holder->property(applied.constData());
  if (!last.isValid() || last.value<QColor>() != current)
    holder->setProperty(orig.constData(), current);
  const QColor themed = forTheme(holder->property(orig.constData()).value<QColor>(), dark);
  holder->setProperty(applied.constData(), themed);
  if (themed != current) set(themed);
}

QPen withColour(QPen pen, const QColor& c) {
  pen.setColor(c);
  return pen;
}

/// Fusion for the dark theme: Fusion outlines check boxes and radio buttons with the window
/// colour darkened, which vanishes on a dark base (the unchecked boxes of a tree or table were
/// invisible); here the outline is drawn from a light grey instead.
class DarkFusionStyle : public QProxyStyle {
 public:
  DarkFusionStyle() : QProxyStyle(QStyleFactory::create(QStringLiteral("Fusion"))) {}
  void drawPrimitive(PrimitiveElement pe, const QStyleOption* opt, QPainter* p, const QWidget* w) const override {
    if (pe == PE_IndicatorCheckBox || pe == PE_IndicatorRadioButton) {
      if (const auto* button = qstyleoption_cast<const QStyleOptionButton*>(opt)) {
        QStyleOptionButton o(*button);
        o.palette.setColor(QPalette::Window, QColor(160, 164, 172));  // Fusion's outline: this, darker
        QProxyStyle::drawPrimitive(pe, &o, p, w);
        return;
      }
    }
    QProxyStyle::drawPrimitive(pe, opt, p, w);
  }
};

std::map<const void*, std::array<double, 3>>& textActorColours() {
  static std::map<const void*, std::array<double, 3>> colours;
  return colours;
}

}  // namespace

QString themeName(ThemeChoice c) {
  switch (c) {
    case ThemeChoice::Light:
      return QStringLiteral("light");
    case ThemeChoice::Dark:
      return QStringLiteral("dark");
    case ThemeChoice::System:
      break;
  }
  return QStringLiteral("system");
}

ThemeChoice themeFromName(const QString& name) {
  if (name == QLatin1String("light")) return ThemeChoice::Light;
  if (name == QLatin1String("dark")) return ThemeChoice::Dark;
  return ThemeChoice::System;
}

Theme* Theme::instance() {
  static Theme* theme = new Theme(qApp);
  return theme;
}

Theme::Theme(QObject* parent) : QObject(parent) {
  m_systemPalette = QApplication::palette();
  m_systemStyle = QApplication::style() ? QApplication::style()->name() : QString();
  m_baseFont = QApplication::font();
  qApp->installEventFilter(this);
}

QPalette Theme::lightPalette() {
  QStyle* fusion = QStyleFactory::create(QStringLiteral("Fusion"));
  QPalette p = fusion ? fusion->standardPalette() : QPalette();
  delete fusion;
  p.setColor(QPalette::Highlight, QColor(48, 110, 190));
  p.setColor(QPalette::HighlightedText, Qt::white);
  p.setColor(QPalette::Link, QColor(30, 90, 170));
  return p;
}

QPalette Theme::darkPalette() {
  QPalette p;
  const QColor window(45, 47, 51), base(32, 34, 37), text(222, 224, 228), button(55, 58, 63);
  p.setColor(QPalette::Window, window);
  p.setColor(QPalette::WindowText, text);
  p.setColor(QPalette::Base, base);
  p.setColor(QPalette::AlternateBase, QColor(40, 42, 46));
  p.setColor(QPalette::ToolTipBase, QColor(60, 63, 68));
  p.setColor(QPalette::ToolTipText, text);
  p.setColor(QPalette::PlaceholderText, QColor(140, 143, 150));
  p.setColor(QPalette::Text, text);
  p.setColor(QPalette::Button, button);
  p.setColor(QPalette::ButtonText, text);
  p.setColor(QPalette::BrightText, QColor(255, 110, 110));
  p.setColor(QPalette::Light, QColor(75, 78, 84));
  p.setColor(QPalette::Midlight, QColor(62, 65, 70));
  p.setColor(QPalette::Mid, QColor(38, 40, 43));
  p.setColor(QPalette::Dark, QColor(25, 26, 28));
  p.setColor(QPalette::Shadow, QColor(10, 10, 10));
  p.setColor(QPalette::Highlight, QColor(66, 130, 218));
  p.setColor(QPalette::HighlightedText, Qt::white);
  p.setColor(QPalette::Link, QColor(110, 170, 250));
  p.setColor(QPalette::LinkVisited, QColor(170, 140, 240));
  for (auto role : {QPalette::WindowText, QPalette::Text, QPalette::ButtonText})
    p.setColor(QPalette::Disabled, role, QColor(120, 123, 130));
  p.setColor(QPalette::Disabled, QPalette::Base, window);
  p.setColor(QPalette::Disabled, QPalette::Button, window);
  return p;
}

bool Theme::isDark() const {
  if (m_choice == ThemeChoice::Dark) return true;
  if (m_choice == ThemeChoice::Light) return false;
  return paletteIsDark(QApplication::palette());
}

void Theme::apply(ThemeChoice choice) {
  m_choice = choice;
  m_applying = true;
  switch (choice) {
    case ThemeChoice::System:
      if (!m_systemStyle.isEmpty()) QApplication::setStyle(m_systemStyle);
      QApplication::setPalette(m_systemPalette);
      break;
    case ThemeChoice::Light:
      QApplication::setStyle(QStringLiteral("Fusion"));
      QApplication::setPalette(lightPalette());
      break;
    case ThemeChoice::Dark:
      QApplication::setStyle(new DarkFusionStyle);
      QApplication::setPalette(darkPalette());
      break;
  }
  m_applying = false;
  applyEverywhere();
  emit changed();
}

void Theme::setFontScale(double scale) {
  m_fontScale = std::clamp(scale, 0.6, 2.5);
  QFont f = m_baseFont;
  if (m_baseFont.pointSizeF() > 0)
    f.setPointSizeF(m_baseFont.pointSizeF() * m_fontScale);
  else
    f.setPixelSize(std::max(6, static_cast<int>(m_baseFont.pixelSize() * m_fontScale + 0.5)));
  QApplication::setFont(f);
  emit changed();
}

QColor Theme::statusColour(Status s) const {
  const bool dark = isDark();
  switch (s) {
    case Status::Ok:
      return dark ? QColor(110, 210, 130) : QColor(20, 130, 50);
    case Status::Warning:
      return dark ? QColor(240, 200, 90) : QColor(170, 110, 0);
    case Status::Error:
      return dark ? QColor(255, 120, 110) : QColor(190, 30, 30);
  }
  return {};
}

double Theme::contrast(const QColor& a, const QColor& b) {
  const double la = luminance(a), lb = luminance(b);
  return (std::max(la, lb) + 0.05) / (std::min(la, lb) + 0.05);
}

QColor Theme::mutedTextColour() const {
  const QPalette pal = QApplication::palette();
  const QColor text = pal.color(QPalette::WindowText), window = pal.color(QPalette::Window);
  // As far towards the background as 4.5 : 1 allows, at most 40 % of the way.
  for (double t = 0.40; t > 0.0; t -= 0.05)
    if (const QColor c = mix(text, window, t); contrast(c, window) >= 4.5) return c;
  return text;
}

void Theme::setMuted(QWidget* w) const {
  if (!w) return;
  w->setProperty(kMuted, true);
  QPalette p = w->palette();
  const QColor c = mutedTextColour();
  p.setColor(QPalette::WindowText, c);
  p.setColor(QPalette::Text, c);
  w->setPalette(p);
}

void Theme::applyTo(QCustomPlot* plot) const {
  if (!plot) return;
  const QPalette pal = QApplication::palette();
  const bool dark = isDark();
  const QColor base = pal.color(QPalette::Base), text = pal.color(QPalette::Text);
  const QColor grid = dark ? QColor(78, 81, 87) : QColor(200, 200, 200);
  const QColor subGrid = dark ? QColor(58, 60, 65) : QColor(225, 225, 225);
  plot->setBackground(base);
  for (QCPAxisRect* rect : plot->axisRects()) {
    for (QCPAxis* axis : rect->axes()) {
      axis->setBasePen(withColour(axis->basePen(), text));
      axis->setTickPen(withColour(axis->tickPen(), text));
      axis->setSubTickPen(withColour(axis->subTickPen(), text));
      axis->setTickLabelColor(text);
      axis->setLabelColor(text);
      axis->grid()->setPen(withColour(axis->grid()->pen(), grid));
      axis->grid()->setSubGridPen(withColour(axis->grid()->subGridPen(), subGrid));
      axis->grid()->setZeroLinePen(withColour(axis->grid()->zeroLinePen(), grid));
    }
  }
  if (QCPLegend* legend = plot->legend) {
    QColor fill = base;
    fill.setAlpha(210);
    legend->setBrush(fill);
    legend->setBorderPen(withColour(legend->borderPen(), dark ? grid : QColor(Qt::black)));
    legend->setTextColor(text);
    for (int i = 0; i < legend->itemCount(); ++i)
      if (QCPAbstractLegendItem* item = legend->item(i)) item->setTextColor(text);
  }
  for (QCPLayoutElement* el : plot->plotLayout()->elements(true))
    if (auto* title = qobject_cast<QCPTextElement*>(el))
      recolour(
          title, "text", dark, [title] { return title->textColor(); },
          [title](const QColor& c) { title->setTextColor(c); });
  for (int i = 0; i < plot->itemCount(); ++i) {
    QCPAbstractItem* item = plot->item(i);
    if (auto* t = qobject_cast<QCPItemText*>(item)) {
      recolour(
          t, "text", dark, [t] { return t->color(); }, [t](const QColor& c) { t->setColor(c); });
    } else if (auto* line = qobject_cast<QCPItemStraightLine*>(item)) {
      recolour(
          line, "pen", dark, [line] { return line->pen().color(); },
          [line](const QColor& c) { line->setPen(withColour(line->pen(), c)); });
    } else if (auto* seg = qobject_cast<QCPItemLine*>(item)) {
      recolour(
          seg, "pen", dark, [seg] { return seg->pen().color(); },
          [seg](const QColor& c) { seg->setPen(withColour(seg->pen(), c)); });
    }
  }
  for (int i = 0; i < plot->plottableCount(); ++i) {
    QCPAbstractPlottable* p = plot->plottable(i);
    recolour(
        p, "pen", dark, [p] { return p->pen().color(); },
        [p](const QColor& c) { p->setPen(withColour(p->pen(), c)); });
  }
}

void Theme::applyTo(widgets::VtkGlWidget* view) const {
  vtkRenderer* ren = view ? view->renderer() : nullptr;
  if (!ren) return;
  const bool dark = isDark();
  if (dark) {
    ren->SetBackground(0.19, 0.20, 0.23);
    ren->SetBackground2(0.09, 0.10, 0.12);
  } else {
    ren->SetBackground(0.97, 0.97, 0.98);
    ren->SetBackground2(0.80, 0.84, 0.90);
  }
  vtkActor2DCollection* actors = ren->GetActors2D();
  actors->InitTraversal();
  auto& originals = textActorColours();
  while (vtkActor2D* a = actors->GetNextActor2D()) {
    auto* t = vtkTextActor::SafeDownCast(a);
    if (!t) continue;
    double* c = t->GetTextProperty()->GetColor();
    auto it = originals.find(t);
    if (it == originals.end())
      it = originals.emplace(t, std::array<double, 3>{c[0], c[1], c[2]}).first;
    const auto& o = it->second;
    const QColor themed =
        forTheme(QColor::fromRgbF(static_cast<float>(o[0]), static_cast<float>(o[1]),
                                  static_cast<float>(o[2])),
                 dark);
    t->GetTextProperty()->SetColor(themed.redF(), themed.greenF(), themed.blueF());
  }
  view->update();
}

void Theme::applyEverywhere() {
  for (QWidget* w : QApplication::allWidgets()) {
    if (auto* plot = qobject_cast<QCustomPlot*>(w)) {
      applyTo(plot);
      plot->replot(QCustomPlot::rpQueuedReplot);
    } else if (auto* view = qobject_cast<widgets::VtkGlWidget*>(w)) {
      applyTo(view);
    } else if (w->property(kMuted).toBool()) {
      setMuted(w);
    }
  }
}

bool Theme::eventFilter(QObject* watched, QEvent* event) {
  if (event->type() == QEvent::Polish) {
    if (auto* plot = qobject_cast<QCustomPlot*>(watched)) {
      applyTo(plot);
      if (!plot->property(kHooked).toBool()) {
        plot->setProperty(kHooked, true);
        // Pages recolour and add items whenever their data change: themed before each draw.
        connect(plot, &QCustomPlot::beforeReplot, this, [this, plot] { applyTo(plot); });
      }
    } else if (auto* view = qobject_cast<widgets::VtkGlWidget*>(watched)) {
      applyTo(view);
    }
  } else if (event->type() == QEvent::ApplicationPaletteChange && watched == qApp && !m_applying &&
             m_choice == ThemeChoice::System) {
    // The desktop changed its colours while the app follows them.
    m_systemPalette = QApplication::palette();
    applyEverywhere();
    emit changed();
  }
  return QObject::eventFilter(watched, event);
}

}  // namespace gimballab::ui
