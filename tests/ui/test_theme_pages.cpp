// The pages read well in the light and the dark theme: every text on the interactive gimbal
// page, the recording page, the evaluation page and the guided session (setup and a running
// step) has at least 3 : 1 contrast on its background (names in the theme's muted colour,
// notes in its status colours), and their plots and 3D views take the theme's background.
// With GIMBALLAB_SCREENSHOT_DIR set, each page is saved there in both themes.
#include <qcustomplot.h>
#include <vtkRenderer.h>
#include <QApplication>
#include <QDir>
#include <QLabel>
#include <QListWidget>
#include <QPainter>
#include <QStyle>
#include <QStyleOptionButton>
#include <QRegularExpression>
#include <QSettings>
#include <QSignalSpy>
#include <QTabWidget>
#include <QTemporaryDir>
#include <QTest>

#include "core/protocols/protocol.hpp"
#include "core/protocols/protocol_simulator.hpp"
#include "ui/evaluation_page.hpp"
#include "ui/interactive_gimbal_page.hpp"
#include "ui/recording_page.hpp"
#include "ui/session_wizard.hpp"
#include "ui/theme.hpp"
#include "widgets/gimbal_view_3d.hpp"
#include "widgets/time_series_plot.hpp"
#include "widgets/vtk_gl_widget.hpp"

using namespace gimballab;

namespace {

/// WCAG's minimum for large or bold text and for marks.
constexpr double kMinContrast = 3.0;

QString themeLabel(ui::ThemeChoice c) { return ui::themeName(c); }

void maybeScreenshot(QWidget& w, const QString& name) {
  const QByteArray dir = qgetenv("GIMBALLAB_SCREENSHOT_DIR");
  if (!dir.isEmpty()) w.grab().save(QDir(QString::fromLocal8Bit(dir)).filePath(name));
}

/// The first opaque colour a style sheet gives for `re`, else an invalid colour.
QColor cssColour(const QString& css, const QRegularExpression& re) {
  auto it = re.globalMatch(css);
  while (it.hasNext()) {
    const QColor c = QColor::fromString(it.next().captured(1));
    if (c.isValid() && c.alpha() == 255) return c;
  }
  return {};
}

const QRegularExpression& foregroundRule() {
  static const QRegularExpression re(QStringLiteral("(?<![-\\w])color\\s*:\\s*(#[0-9a-fA-F]{3,6}|[a-z]+)"));
  return re;
}
const QRegularExpression& backgroundRule() {
  static const QRegularExpression re(QStringLiteral("background(?:-color)?\\s*:\\s*(#[0-9a-fA-F]{3,6}|[a-z]+)"));
  return re;
}

/// What a label's text is drawn on: the first opaque background a style sheet of the label or
/// of a widget around it (up to `page`) sets, else the window colour.
QColor backgroundOf(const QLabel* l, const QWidget* page) {
  for (const QWidget* w = l; w; w = w->parentWidget()) {
    if (const QColor c = cssColour(w->styleSheet(), backgroundRule()); c.isValid()) return c;
    if (w == page) break;
  }
  return QApplication::palette().color(QPalette::Window);
}

/// The colours a label's text is drawn in: the colours its rich text names (`color:#rrggbb`),
/// and its base colour: the first style sheet `color:` of the label or around it, else its
/// palette's window text.
QList<QColor> textColours(const QLabel* l, const QWidget* page) {
  QList<QColor> out;
  auto it = foregroundRule().globalMatch(l->text());
  while (it.hasNext())
    if (const QColor c = QColor::fromString(it.next().captured(1)); c.isValid()) out.append(c);
  QColor base;
  for (const QWidget* w = l; w && !base.isValid(); w = w->parentWidget()) {
    base = cssColour(w->styleSheet(), foregroundRule());
    if (w == page) break;
  }
  out.append(base.isValid() ? base : l->palette().color(QPalette::WindowText));
  return out;
}

/// Every shown label of `page` (and every list row with a colour of its own) reads at least
/// kMinContrast : 1 on what it is drawn on.
/// Returns the failures, one line each.
QStringList badContrast(const QWidget& page) {
  QStringList bad;
  for (const QLabel* l : page.findChildren<QLabel*>()) {
    if (!l->isVisibleTo(&page) || l->text().trimmed().isEmpty()) continue;
    const QColor bg = backgroundOf(l, &page);
    for (const QColor& c : textColours(l, &page)) {
      const double k = ui::Theme::contrast(c, bg);
      if (k < kMinContrast)
        bad << QStringLiteral("%1 on %2 (%3 : 1): %4")
                   .arg(c.name(), bg.name())
                   .arg(k, 0, 'f', 2)
                   .arg(l->text().left(60));
    }
  }
  // List rows painted in a colour of their own (the wizard's step list) read on it too.
  for (const QListWidget* list : page.findChildren<QListWidget*>()) {
    if (!list->isVisibleTo(&page)) continue;
    for (int i = 0; i < list->count(); ++i) {
      const QListWidgetItem* it = list->item(i);
      if (it->background().style() == Qt::NoBrush) continue;
      const QColor fg = it->foreground().style() == Qt::NoBrush ? list->palette().color(QPalette::Text)
                                                                : it->foreground().color();
      const double k = ui::Theme::contrast(fg, it->background().color());
      if (k < kMinContrast)
        bad << QStringLiteral("list row %1 on %2 (%3 : 1): %4")
                   .arg(fg.name(), it->background().color().name())
                   .arg(k, 0, 'f', 2)
                   .arg(it->text().left(60));
    }
  }
  return bad;
}

/// The plot's background and tick labels follow the theme.
void checkPlot(QCustomPlot* plot, bool dark) {
  plot->replot();
  const QColor bg(plot->toPixmap(200, 120).toImage().pixel(3, 3));
  if (dark)
    QVERIFY2(bg.lightness() < 80, qPrintable(bg.name()));
  else
    QVERIFY2(bg.lightness() > 200, qPrintable(bg.name()));
  QVERIFY(ui::Theme::contrast(plot->xAxis->tickLabelColor(), bg) >= 4.5);
  QVERIFY(ui::Theme::contrast(plot->yAxis->labelColor(), bg) >= 4.5);
}

/// The two themes as a test's data rows.
void addThemes() {
  QTest::addColumn<int>("choice");
  QTest::newRow("light") << static_cast<int>(ui::ThemeChoice::Light);
  QTest::newRow("dark") << static_cast<int>(ui::ThemeChoice::Dark);
}

}  // namespace

class TestThemePages : public QObject {
  Q_OBJECT
 private slots:
  void init() { QSettings().clear(); }
  void cleanup() { ui::Theme::instance()->apply(ui::ThemeChoice::Light); }

  void mutedAndStatusColoursRead() {
    ui::Theme* theme = ui::Theme::instance();
    for (const auto c : {ui::ThemeChoice::Light, ui::ThemeChoice::Dark}) {
      theme->apply(c);
      const QColor window = QApplication::palette().color(QPalette::Window);
      const QColor muted = theme->mutedTextColour();
      QVERIFY(ui::Theme::contrast(muted, window) >= 4.5);
      // Muted is lighter than the text on light, darker on dark: a real second level.
      QVERIFY(muted != QApplication::palette().color(QPalette::WindowText));
      for (const auto s : {ui::Theme::Status::Ok, ui::Theme::Status::Warning, ui::Theme::Status::Error})
        QVERIFY2(ui::Theme::contrast(theme->statusColour(s), window) >= kMinContrast, qPrintable(themeLabel(c)));
    }
    // An unchecked box on the base colour (a filter in the evaluation page's tree) shows its
    // outline in both themes.
    for (const auto c : {ui::ThemeChoice::Light, ui::ThemeChoice::Dark}) {
      theme->apply(c);
      const QColor base = QApplication::palette().color(QPalette::Base);
      QImage img(24, 24, QImage::Format_ARGB32);
      img.fill(base);
      {
        QPainter painter(&img);
        QStyleOptionButton box;
        box.rect = QRect(4, 4, 16, 16);
        box.state = QStyle::State_Enabled | QStyle::State_Off;
        box.palette = QApplication::palette();
        QApplication::style()->drawPrimitive(QStyle::PE_IndicatorCheckBox, &box, &painter);
      }
      double best = 1.0;
      for (int y = 0; y < img.height(); ++y)
        for (int x = 0; x < img.width(); ++x) best = std::max(best, ui::Theme::contrast(img.pixelColor(x, y), base));
      QVERIFY2(best >= 1.8, qPrintable(QStringLiteral("%1: outline %2 : 1").arg(themeLabel(c)).arg(best)));
    }
    QCOMPARE(ui::Theme::contrast(Qt::black, Qt::white), 21.0);
    QCOMPARE(ui::Theme::contrast(Qt::white, Qt::white), 1.0);
  }

  void interactiveGimbalPage_data() { addThemes(); }
  void interactiveGimbalPage() {
    QFETCH(int, choice);
    const auto c = static_cast<ui::ThemeChoice>(choice);
    ui::Theme::instance()->apply(ui::ThemeChoice::Light);
    ui::InteractiveGimbalPage page;
    page.resize(1300, 800);
    page.show();
    QVERIFY(QTest::qWaitForWindowExposed(&page));
    page.setDials({0, 0, 0}, false);  // outer at 0: gimbal lock, the note in the error colour
    // Switched while shown: the names and the note follow.
    ui::Theme::instance()->apply(c);
    QTest::qWait(50);
    const QStringList bad = badContrast(page);
    QVERIFY2(bad.isEmpty(), qPrintable(bad.join(QLatin1Char('\n'))));
    bool errorColour = false;
    for (const QLabel* l : page.findChildren<QLabel*>())
      errorColour = errorColour || l->text().contains(
                                       ui::Theme::instance()->statusColour(ui::Theme::Status::Error).name());
    QVERIFY2(errorColour, "the gimbal lock note is in the theme's error colour");
    double bg[3];
    page.view()->renderer()->GetBackground(bg);
    if (c == ui::ThemeChoice::Dark)
      QVERIFY(bg[0] < 0.3 && bg[1] < 0.3 && bg[2] < 0.3);
    else
      QVERIFY(bg[0] > 0.9);
    maybeScreenshot(page, QStringLiteral("theme-gimbal-%1.png").arg(themeLabel(c)));
  }

  void recordingPage_data() { addThemes(); }
  void recordingPage() {
    QFETCH(int, choice);
    const auto c = static_cast<ui::ThemeChoice>(choice);
    ui::Theme::instance()->apply(ui::ThemeChoice::Light);
    const auto p = core::protocols::findProtocol("steps18-pitch");
    QVERIFY(p.has_value());
    core::gimbal::SimulationParams params;
    params.sensor_id = "sim-sensor";
    auto sim = core::protocols::simulateProtocol(*p, params);
    sim.recording.source_path = "steps18-pitch-simulated.csv";
    ui::RecordingPage page;
    page.resize(1300, 800);
    page.setRecording(std::make_shared<const core::Recording>(std::move(sim.recording)));
    page.show();
    QVERIFY(QTest::qWaitForWindowExposed(&page));
    ui::Theme::instance()->apply(c);
    QTest::qWait(50);
    const QStringList bad = badContrast(page);
    QVERIFY2(bad.isEmpty(), qPrintable(bad.join(QLatin1Char('\n'))));
    QVERIFY(page.summaryText().contains(QLatin1String("sim-sensor")));
    checkPlot(page.accPlot()->plot(), c == ui::ThemeChoice::Dark);
    maybeScreenshot(page, QStringLiteral("theme-recording-%1.png").arg(themeLabel(c)));
  }

  void evaluationPage_data() { addThemes(); }
  void evaluationPage() {
    QFETCH(int, choice);
    const auto c = static_cast<ui::ThemeChoice>(choice);
    ui::Theme::instance()->apply(c);
    ui::EvaluationPage page;
    page.resize(1400, 850);
    page.show();
    QVERIFY(QTest::qWaitForWindowExposed(&page));
    QVERIFY(page.setProtocol(QStringLiteral("steps18-pitch")));
    page.addSimulated(1, 2);
    QSignalSpy done(&page, &ui::EvaluationPage::finished);
    page.run();
    QTRY_COMPARE_WITH_TIMEOUT(done.count(), 1, 60000);
    QVERIFY2(done.first().first().toBool(), qPrintable(page.lastError()));
    auto* tabs = page.findChild<QTabWidget*>();
    QVERIFY(tabs);
    tabs->setCurrentIndex(1);  // the per-step errors
    QTest::qWait(50);
    const QStringList bad = badContrast(page);
    QVERIFY2(bad.isEmpty(), qPrintable(bad.join(QLatin1Char('\n'))));
    checkPlot(page.pitchPlot(), c == ui::ThemeChoice::Dark);
    checkPlot(page.rollPlot(), c == ui::ThemeChoice::Dark);
    maybeScreenshot(page, QStringLiteral("theme-evaluation-%1.png").arg(themeLabel(c)));
    // An error in the theme's error colour.
    page.setFilterEnabled(QStringLiteral("gyro"), false);
    page.setFilterEnabled(QStringLiteral("madgwick"), false);
    page.setFilterEnabled(QStringLiteral("mahony"), false);
    page.run();
    QTRY_COMPARE(done.count(), 2);
    QVERIFY(!done.last().first().toBool());
    const QStringList badError = badContrast(page);
    QVERIFY2(badError.isEmpty(), qPrintable(badError.join(QLatin1Char('\n'))));
  }

  void sessionWizard_data() { addThemes(); }
  void sessionWizard() {
    QFETCH(int, choice);
    const auto c = static_cast<ui::ThemeChoice>(choice);
    ui::Theme::instance()->apply(c);
    QTemporaryDir dir;
    ui::SessionWizard w;
    w.setSessionDir(dir.filePath(QStringLiteral("sessions")));
    w.setCalibrationStoreRoot(dir.filePath(QStringLiteral("store")));
    w.setSensorId(QStringLiteral("NilsPodX-6F13"));
    w.setOperatorName(QStringLiteral("tester"));
    w.setResumePrompt(false);
    w.resize(1500, 950);
    w.show();
    QVERIFY(QTest::qWaitForWindowExposed(&w));
    QStringList bad = badContrast(w);
    QVERIFY2(bad.isEmpty(), qPrintable(bad.join(QLatin1Char('\n'))));
    maybeScreenshot(w, QStringLiteral("theme-wizard-setup-%1.png").arg(themeLabel(c)));
    // A running step (simulated operator), with the rate line.
    QVERIFY(w.setProtocol(QStringLiteral("ferraris-gimbal")));
    w.setRepetitions(1);
    w.setSource(core::guided::SourceKind::Simulator, 1.0);
    QVERIFY2(w.start(), qPrintable(w.lastError()));
    QTRY_VERIFY_WITH_TIMEOUT(!w.rateText().isEmpty(), 10000);
    QTest::qWait(300);
    bad = badContrast(w);
    QVERIFY2(bad.isEmpty(), qPrintable(bad.join(QLatin1Char('\n'))));
    maybeScreenshot(w, QStringLiteral("theme-wizard-step-%1.png").arg(themeLabel(c)));
  }
};

int main(int argc, char** argv) {
  // Settings go to a folder of this run, never to the user's.
  QTemporaryDir home;
  qputenv("XDG_CONFIG_HOME", home.filePath(QStringLiteral("config")).toUtf8());
  qputenv("XDG_STATE_HOME", home.filePath(QStringLiteral("state")).toUtf8());
  widgets::VtkGlWidget::setDefaultSurfaceFormat();
  QApplication app(argc, argv);
  QCoreApplication::setOrganizationName(QStringLiteral("GimbalLab"));
  QCoreApplication::setApplicationName(QStringLiteral("GimbalLabThemeTest"));
  TestThemePages t;
  return QTest::qExec(&t, argc, argv);
}

#include "test_theme_pages.moc"
