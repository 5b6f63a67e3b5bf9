// Everyday habits of the app: remembered state (window, splitters, dialog folders, theme, font
// scale, source), recent files with missing ones pruned, the log file (categories, last error,
// rotation), the theme reaching plots and 3D views, the manual from the docs, and the menus.
#include <qcustomplot.h>
#include <vtkRenderer.h>
#include <QApplication>
#include <QDir>
#include <QFile>
#include <QMenuBar>
#include <QSettings>
#include <QSignalSpy>
#include <QSplitter>
#include <QTabWidget>
#include <QTemporaryDir>
#include <QTest>
#include <QTextBrowser>
#include <QToolButton>
#include <numeric>

#include "ui/app_settings.hpp"
#include "ui/log_file.hpp"
#include "ui/main_window.hpp"
#include "ui/manual_dialog.hpp"
#include "ui/theme.hpp"
#include "widgets/gimbal_view_3d.hpp"
#include "widgets/time_series_plot.hpp"
#include "widgets/vtk_gl_widget.hpp"

using namespace gimballab;

namespace {
QStringList menuTitles(QMainWindow& w) {
  QStringList out;
  for (QAction* a : w.menuBar()->actions()) out.append(a->text().remove(QLatin1Char('&')));
  return out;
}
QAction* findAction(QMenu* menu, const QString& text) {
  for (QAction* a : menu->actions()) {
    if (a->text().remove(QLatin1Char('&')).startsWith(text)) return a;
    if (a->menu())
      if (QAction* sub = findAction(a->menu(), text)) return sub;
  }
  return nullptr;
}
QAction* findAction(QMainWindow& w, const QString& text) {
  for (QAction* top : w.menuBar()->actions())
    if (top->menu())
      if (QAction* a = findAction(top->menu(), text)) return a;
  return nullptr;
}
}  // namespace

class TestAppHabits : public QObject {
  Q_OBJECT
 private slots:
  void init() { QSettings().clear(); }

  void windowAndSplittersRoundTrip() {
    ui::StartOptions opts;
    opts.quiet_errors = true;
    QList<int> sizes;
    QString splitterPage;
    QSize size;
    {
      ui::MainWindow w(opts);
      w.show();
      QVERIFY(QTest::qWaitForWindowExposed(&w));
      size = w.size().expandedTo(w.minimumSizeHint()) + QSize(37, 23);  // not a default size
      w.resize(size);
      QTest::qWait(50);
      QCOMPARE(w.size(), size);
      // The first splitter of any tab: give it sizes of our own.
      QSplitter* split = nullptr;
      for (int t = 0; t < w.tabs()->count() && !split; ++t) {
        split = w.tabs()->widget(t)->findChild<QSplitter*>();
        splitterPage = w.tabs()->tabText(t);
      }
      if (split) {
        QList<int> s = split->sizes();
        const int total = std::accumulate(s.begin(), s.end(), 0);
        if (s.size() >= 2 && total > 100) {
          s[0] = total / 4;
          s[1] = total - s[0] - (s.size() > 2 ? std::accumulate(s.begin() + 2, s.end(), 0) : 0);
          split->setSizes(s);
          sizes = split->sizes();
        }
      }
      w.close();  // saves
    }
    ui::MainWindow again(opts);
    again.show();
    QVERIFY(QTest::qWaitForWindowExposed(&again));
    QCOMPARE(again.size(), size);
    if (!sizes.isEmpty()) {
      QSplitter* split = nullptr;
      for (int t = 0; t < again.tabs()->count() && !split; ++t)
        split = again.tabs()->widget(t)->findChild<QSplitter*>();
      QVERIFY(split);
      QCOMPARE(split->sizes().first(), sizes.first());
    }
  }

  void dialogFoldersThemeSourceRoundTrip() {
    QTemporaryDir dir;
    QVERIFY(dir.isValid());
    const QString file = dir.filePath(QStringLiteral("a.csv"));
    QFile(file).open(QIODevice::WriteOnly);
    QCOMPARE(ui::settings::lastFolder(QStringLiteral("open-recording")), QDir::homePath());
    ui::settings::rememberFolder(QStringLiteral("open-recording"), file);
    ui::settings::rememberFolder(QStringLiteral("export-view"), QDir::tempPath());
    QCOMPARE(ui::settings::lastFolder(QStringLiteral("open-recording")),
             QFileInfo(file).absolutePath());
    QCOMPARE(ui::settings::lastFolder(QStringLiteral("export-view")),
             QFileInfo(QDir::tempPath()).absoluteFilePath());
    ui::settings::setTheme(QStringLiteral("dark"));
    ui::settings::setFontScale(1.25);
    ui::settings::setLastSource(QStringLiteral("udp:9000"));
    ui::settings::setLastDeviceProfile(QStringLiteral("/x/profile.json"));
    QSettings().sync();
    QCOMPARE(ui::settings::theme(), QStringLiteral("dark"));
    QCOMPARE(ui::settings::fontScale(), 1.25);
    QCOMPARE(ui::settings::lastSource(), QStringLiteral("udp:9000"));
    QCOMPARE(ui::settings::lastDeviceProfile(), QStringLiteral("/x/profile.json"));
    // A folder that went away falls back to home.
    dir.remove();
    QCOMPARE(ui::settings::lastFolder(QStringLiteral("open-recording")), QDir::homePath());
  }

  void recentFilesPruneMissing() {
    QTemporaryDir dir;
    const QString a = dir.filePath(QStringLiteral("a.csv")),
                  b = dir.filePath(QStringLiteral("b.csv"));
    QFile(a).open(QIODevice::WriteOnly);
    QFile(b).open(QIODevice::WriteOnly);
    ui::settings::addRecentFile(a);
    ui::settings::addRecentFile(b);
    ui::settings::addRecentFile(a);  // moves to the front, no duplicate
    QCOMPARE(ui::settings::recentFiles(), (QStringList{a, b}));
    QFile::remove(b);
    QCOMPARE(ui::settings::recentFiles(), QStringList{a});
    QCOMPARE(QSettings().value(QStringLiteral("recentFiles")).toStringList(),
             QStringList{a});  // stored pruned
    for (int i = 0; i < 12; ++i) {
      const QString f = dir.filePath(QStringLiteral("f%1.csv").arg(i));
      QFile(f).open(QIODevice::WriteOnly);
      ui::settings::addRecentFile(f);
    }
    QCOMPARE(ui::settings::recentFiles().size(), ui::settings::maxRecent());
    // The window's menu lists only files that exist.
    ui::StartOptions opts;
    ui::MainWindow w(opts);
    QFile::remove(dir.filePath(QStringLiteral("f11.csv")));
    QAction* recent = findAction(w, QStringLiteral("Open recent"));
    QVERIFY(recent && recent->menu());
    emit recent->menu()->aboutToShow();
    QStringList shown;
    for (QAction* act : recent->menu()->actions()) shown.append(act->text());
    QCOMPARE(shown.size(), ui::settings::maxRecent() - 1);
    QVERIFY(!shown.contains(dir.filePath(QStringLiteral("f11.csv"))));
  }

  void logFileWrittenAndRotated() {
    QTemporaryDir dir;
    const QString path = dir.filePath(QStringLiteral("state/gimballab/gimballab.log"));
    ui::LogFile* log = ui::LogFile::instance();
    QString error;
    QVERIFY2(log->install(path, &error), qPrintable(error));
    QSignalSpy errors(log, &ui::LogFile::errorLogged);
    qCInfo(ui::lcLoad) << "opened recording.bin";
    qCInfo(ui::lcDevice) << "serial source started";
    qCInfo(ui::lcSession) << "step x_p done";
    qCWarning(ui::lcLoad) << "cannot open broken.bin";
    QTRY_COMPARE(errors.count(), 1);
    QCOMPARE(log->lastError(), QStringLiteral("cannot open broken.bin"));
    QFile f(path);
    QVERIFY(f.open(QIODevice::ReadOnly));
    const QString text = QString::fromUtf8(f.readAll());
    f.close();
    QVERIFY2(text.contains(QLatin1String("info gimballab.load: opened recording.bin")),
             qPrintable(text));
    QVERIFY(text.contains(QLatin1String("gimballab.device: serial source started")));
    QVERIFY(text.contains(QLatin1String("gimballab.session: step x_p done")));
    QVERIFY(text.contains(QLatin1String("warning gimballab.load: cannot open broken.bin")));
    // Rotation by size: the old lines move to .1, the current file stays small.
    log->setMaxBytes(400);
    for (int i = 0; i < 20; ++i) qCInfo(ui::lcApp) << "line" << i;
    QVERIFY(QFile::exists(path + QStringLiteral(".1")));
    QVERIFY(QFileInfo(path).size() <= 400);
    QVERIFY(!QFile::exists(path + QStringLiteral(".4")));  // three kept
    log->uninstall();
    log->setMaxBytes(1 << 20);
    // The window's status bar shows the last error logged.
    ui::StartOptions opts;
    ui::MainWindow w(opts);
    QVERIFY(log->install(path, &error));
    qCWarning(ui::lcDevice) << "serial port /dev/ttyX went away";
    QTRY_VERIFY(w.errorButton()->isVisibleTo(&w));
    QVERIFY(w.errorButton()->text().contains(QLatin1String("went away")));
    log->uninstall();
  }

  void themeReachesPlotsAndViews() {
    widgets::TimeSeriesPlot plot(QStringLiteral("acc"), QStringLiteral("acc (m/s²)"));
    plot.setData({0.0, 1.0, 2.0}, {{0, 0, 1}, {0, 1, 0}, {1, 0, 0}});
    plot.setCursor(1.0);
    widgets::GimbalView3D view;
    plot.resize(500, 300);
    view.resize(300, 300);
    plot.show();
    view.show();
    QVERIFY(QTest::qWaitForWindowExposed(&plot));
    ui::Theme* theme = ui::Theme::instance();
    theme->apply(ui::ThemeChoice::Dark);
    QVERIFY(theme->isDark());
    QCustomPlot* p = plot.plot();
    p->replot();
    QVERIFY2(QColor(p->toPixmap(200, 100).toImage().pixel(2, 2)).lightness() < 80,
             "dark plot background");
    QVERIFY(p->xAxis->tickLabelColor().lightness() > 180);
    QVERIFY(p->yAxis->labelColor().lightness() > 180);
    double bg[3];
    view.renderer()->GetBackground(bg);
    QVERIFY(bg[0] < 0.3 && bg[1] < 0.3 && bg[2] < 0.3);
    // A plot made while dark is dark when first shown.
    widgets::TimeSeriesPlot later(QStringLiteral("gyr"), QStringLiteral("gyr (°/s)"));
    later.show();
    QVERIFY(QTest::qWaitForWindowExposed(&later));
    QVERIFY(later.plot()->xAxis->tickLabelColor().lightness() > 180);
    QVERIFY(theme->statusColour(ui::Theme::Status::Error).lightness() > 140);
    const QImage darkShot = plot.grab().toImage();
    theme->apply(ui::ThemeChoice::Light);
    QVERIFY(!theme->isDark());
    QVERIFY(p->xAxis->tickLabelColor().lightness() < 60);
    view.renderer()->GetBackground(bg);
    QVERIFY(bg[0] > 0.9);
    const QImage lightShot = plot.grab().toImage();
    const QPoint mid(lightShot.width() / 2, lightShot.height() / 2);
    QVERIFY(QColor(darkShot.pixel(mid)).lightness() < QColor(lightShot.pixel(mid)).lightness());
    if (const QByteArray dirName = qgetenv("GIMBALLAB_SCREENSHOT_DIR"); !dirName.isEmpty()) {
      darkShot.save(
          QDir(QString::fromLocal8Bit(dirName)).filePath(QStringLiteral("plot-dark.png")));
      lightShot.save(
          QDir(QString::fromLocal8Bit(dirName)).filePath(QStringLiteral("plot-light.png")));
    }
    theme->setFontScale(1.5);
    QCOMPARE(theme->fontScale(), 1.5);
    theme->setFontScale(1.0);
  }

  void manualFromTheDocs() {
    // A build-tree binary reads the source's docs (an installed one share/doc/gimballab).
    ui::ManualDialog dlg(nullptr);
    QVERIFY2(!dlg.folder().isEmpty(), "docs folder not found");
    QVERIFY(dlg.chapters().size() >= 3);
    QVERIFY(dlg.showChapter(QStringLiteral("ARCHITECTURE.md")));
    QVERIFY(dlg.browser()->toPlainText().contains(QLatin1String("core")));
    QVERIFY(!dlg.showChapter(QStringLiteral("NO-SUCH.md")));
  }

  void menusAndHelp() {
    ui::StartOptions opts;
    ui::MainWindow w(opts);
    const QStringList titles = menuTitles(w);
    for (const char* m : {"File", "Edit", "View", "Help"})
      QVERIFY2(titles.contains(QLatin1String(m)), m);
    QAction* manual = findAction(w, QStringLiteral("Manual"));
    QVERIFY(manual);
    QCOMPARE(manual->shortcut(), QKeySequence(QKeySequence::HelpContents));
    QVERIFY(findAction(w, QStringLiteral("Export view as image")));
    QVERIFY(findAction(w, QStringLiteral("Undo")));
    QVERIFY(findAction(w, QStringLiteral("Copy")));
    QVERIFY(findAction(w, QStringLiteral("Dark")));
    QVERIFY(findAction(w, QStringLiteral("Larger text")));
    QVERIFY(findAction(w, QStringLiteral("About GimbalLab")));
    QTemporaryDir dir;
    const QString png = dir.filePath(QStringLiteral("view.png"));
    w.show();
    QVERIFY(QTest::qWaitForWindowExposed(&w));
    QVERIFY(w.exportViewImage(png));
    QVERIFY(QImage(png).width() > 100);
    QVERIFY(!w.exportViewImage(dir.filePath(QStringLiteral("no/such/folder/view.png"))));
  }
};

int main(int argc, char** argv) {
  // Settings and state go to a folder of this run, never to the user's.
  QTemporaryDir home;
  qputenv("XDG_CONFIG_HOME", home.filePath(QStringLiteral("config")).toUtf8());
  qputenv("XDG_STATE_HOME", home.filePath(QStringLiteral("state")).toUtf8());
  widgets::VtkGlWidget::setDefaultSurfaceFormat();
  QApplication app(argc, argv);
  QCoreApplication::setOrganizationName(QStringLiteral("GimbalLab"));
  QCoreApplication::setApplicationName(QStringLiteral("GimbalLabTest"));
  TestAppHabits t;
  return QTest::qExec(&t, argc, argv);
}

#include "test_app_habits.moc"
