#include "ui/app_settings.hpp"

#include <QDir>
#include <QFileDialog>
#include <QFileInfo>
#include <QMainWindow>
#include <QSettings>
#include <QSplitter>
#include <QTabWidget>

namespace gimballab::ui::settings {

namespace {
const QString kRecent = QStringLiteral("recentFiles");
const QString kFolders = QStringLiteral("dialogs/%1/folder");
const QString kGeometry = QStringLiteral("window/geometry");
const QString kState = QStringLiteral("window/state");
const QString kSplitters = QStringLiteral("window/splitters/%1");
const QString kTheme = QStringLiteral("view/theme");
const QString kFontScale = QStringLiteral("view/fontScale");
const QString kSource = QStringLiteral("session/source");
const QString kProfile = QStringLiteral("session/deviceProfile");
const QString kPage = QStringLiteral("pages/%1/%2");

/// Each splitter under the window with a stable key: the object name of the tab page it
/// sits in (else its tab's position) and its place in that page's splitter list.
QList<QPair<QString, QSplitter*>> splitters(const QMainWindow* window) {
  QList<QPair<QString, QSplitter*>> out;
  const auto* tabs = qobject_cast<const QTabWidget*>(window->centralWidget());
  if (!tabs) {
    int i = 0;
    for (QSplitter* s : window->findChildren<QSplitter*>())
      out.append({QStringLiteral("window-%1").arg(i++), s});
    return out;
  }
  for (int t = 0; t < tabs->count(); ++t) {
    QWidget* page = tabs->widget(t);
    const QString name = page->objectName().isEmpty()
                             ? QString::fromLatin1(page->metaObject()->className())
                             : page->objectName();
    int i = 0;
    for (QSplitter* s : page->findChildren<QSplitter*>())
      out.append({QStringLiteral("%1-%2").arg(name).arg(i++).replace(QLatin1String("::"),
                                                                     QLatin1String("-")),
                  s});
  }
  return out;
}
}  // namespace

int maxRecent() { return 8; }

QStringList recentFiles() {
  QSettings s;
  const QStringList stored = s.value(kRecent).toStringList();
  QStringList kept;
  for (const QString& f : stored)
    if (QFileInfo::exists(f) && !kept.contains(f)) kept.append(f);
  if (kept != stored) s.setValue(kRecent, kept);
  return kept;
}

void addRecentFile(const QString& path) {
  const QString abs = QFileInfo(path).absoluteFilePath();
  QStringList recent = recentFiles();
  recent.removeAll(abs);
  recent.prepend(abs);
  while (recent.size() > maxRecent()) recent.removeLast();
  QSettings().setValue(kRecent, recent);
}

QString lastFolder(const QString& dialog) {
  const QString dir = QSettings().value(kFolders.arg(dialog)).toString();
  return !dir.isEmpty() && QFileInfo(dir).isDir() ? dir : QDir::homePath();
}

void rememberFolder(const QString& dialog, const QString& path) {
  if (path.isEmpty()) return;
  const QFileInfo info(path);
  QSettings().setValue(kFolders.arg(dialog),
                       info.isDir() ? info.absoluteFilePath() : info.absolutePath());
}

QString openFileName(QWidget* parent, const QString& dialog, const QString& caption,
                     const QString& filter) {
  const QString path = QFileDialog::getOpenFileName(parent, caption, lastFolder(dialog), filter);
  rememberFolder(dialog, path);
  return path;
}

QString saveFileName(QWidget* parent, const QString& dialog, const QString& caption,
                     const QString& filter, const QString& suggestedName) {
  const QString start = suggestedName.isEmpty() ? lastFolder(dialog)
                                                : QDir(lastFolder(dialog)).filePath(suggestedName);
  const QString path = QFileDialog::getSaveFileName(parent, caption, start, filter);
  rememberFolder(dialog, path);
  return path;
}

QStringList openFileNames(QWidget* parent, const QString& dialog, const QString& caption,
                          const QString& filter) {
  const QStringList paths = QFileDialog::getOpenFileNames(parent, caption, lastFolder(dialog), filter);
  if (!paths.isEmpty()) rememberFolder(dialog, paths.first());
  return paths;
}

QString existingFolder(QWidget* parent, const QString& dialog, const QString& caption) {
  const QString path = QFileDialog::getExistingDirectory(parent, caption, lastFolder(dialog));
  rememberFolder(dialog, path);
  return path;
}

void saveWindow(const QMainWindow* window) {
  QSettings s;
  s.setValue(kGeometry, window->saveGeometry());
  s.setValue(kState, window->saveState());
  for (const auto& [key, splitter] : splitters(window))
    s.setValue(kSplitters.arg(key), splitter->saveState());
}

void restoreWindow(QMainWindow* window) {
  QSettings s;
  if (s.contains(kGeometry)) window->restoreGeometry(s.value(kGeometry).toByteArray());
  if (s.contains(kState)) window->restoreState(s.value(kState).toByteArray());
  for (const auto& [key, splitter] : splitters(window)) {
    const QByteArray state = s.value(kSplitters.arg(key)).toByteArray();
    if (!state.isEmpty()) splitter->restoreState(state);
  }
}

QString theme() { return QSettings().value(kTheme, QStringLiteral("system")).toString(); }
void setTheme(const QString& name) { QSettings().setValue(kTheme, name); }
double fontScale() {
  bool ok = false;
  const double v = QSettings().value(kFontScale, 1.0).toDouble(&ok);
  return ok && v > 0 ? v : 1.0;
}
void setFontScale(double scale) { QSettings().setValue(kFontScale, scale); }

QString lastSource() { return QSettings().value(kSource).toString(); }
void setLastSource(const QString& spec) { QSettings().setValue(kSource, spec); }
QString lastDeviceProfile() { return QSettings().value(kProfile).toString(); }
void setLastDeviceProfile(const QString& path) { QSettings().setValue(kProfile, path); }

QVariant pageValue(const QString& page, const QString& key, const QVariant& fallback) {
  return QSettings().value(kPage.arg(page, key), fallback);
}
void setPageValue(const QString& page, const QString& key, const QVariant& value) {
  QSettings().setValue(kPage.arg(page, key), value);
}
bool hasPageValue(const QString& page, const QString& key) {
  return QSettings().contains(kPage.arg(page, key));
}

}  // namespace gimballab::ui::settings
