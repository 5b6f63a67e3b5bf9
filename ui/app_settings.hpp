#pragma once
/// \file app_settings.hpp
/// What the application remembers between runs (QSettings, organisation and application
/// "GimbalLab"): the window's geometry and its splitters, the last folder of each file dialog,
/// the recent files (missing ones pruned), the theme and the font scale, the last live source
/// and device profile, and each page's own choices (pageValue). One place for the keys.
#include <QString>
#include <QStringList>
#include <QVariant>

class QWidget;
class QMainWindow;

namespace gimballab::ui::settings {

/// Most recent first, at most maxRecent(); files that no longer exist are dropped (and the
/// pruned list is stored).
QStringList recentFiles();
void addRecentFile(const QString& path);
int maxRecent();

/// The folder a file dialog of this purpose ("open-recording", "export-view", ...) showed
/// last, else the home folder.
QString lastFolder(const QString& dialog);
/// Remembers the folder of `path` (a file or a folder) for this dialog.
void rememberFolder(const QString& dialog, const QString& path);
/// QFileDialog::getOpenFileName / getSaveFileName starting in the dialog's last folder and
/// remembering the folder chosen. Empty when cancelled.
QString openFileName(QWidget* parent, const QString& dialog, const QString& caption,
                     const QString& filter);
QString saveFileName(QWidget* parent, const QString& dialog, const QString& caption,
                     const QString& filter, const QString& suggestedName = {});

/// Several files (QFileDialog::getOpenFileNames) and a folder (getExistingDirectory), the same way.
QStringList openFileNames(QWidget* parent, const QString& dialog, const QString& caption,
                          const QString& filter);
QString existingFolder(QWidget* parent, const QString& dialog, const QString& caption);

/// Saves / restores the window's geometry and state and the sizes of every splitter inside it
/// (keyed by their order under each tab of the window).
void saveWindow(const QMainWindow* window);
void restoreWindow(QMainWindow* window);

QString theme();
void setTheme(const QString& name);
double fontScale();
void setFontScale(double scale);

/// The last live source (a source spec: simulator, serial:PORT, udp:PORT, replay:FILE, ...)
/// and device profile file chosen for a guided session.
QString lastSource();
void setLastSource(const QString& spec);
QString lastDeviceProfile();
void setLastDeviceProfile(const QString& path);

/// A page's own remembered choices (the evaluation page's protocol, filters and their
/// parameters, ...), stored under "pages/<page>/<key>": the stored value, else `fallback`.
QVariant pageValue(const QString& page, const QString& key, const QVariant& fallback = {});
void setPageValue(const QString& page, const QString& key, const QVariant& value);
bool hasPageValue(const QString& page, const QString& key);

}  // namespace gimballab::ui::settings
