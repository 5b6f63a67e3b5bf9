#pragma once
/// \file manual_dialog.hpp
/// The manual (Help > Manual, F1): the project's documentation, as installed with the program
/// (share/doc/gimballab: README and the docs), rendered from Markdown in a QTextBrowser with the
/// list of chapters beside it. Links between the chapters work; links to the web open in the
/// desktop's browser.
#include <QDialog>
#include <QStringList>

class QListWidget;
class QTextBrowser;

namespace gimballab::ui {

class ManualDialog : public QDialog {
  Q_OBJECT
 public:
  /// Reads the chapters from `folder` (default: core::docsDir()).
  explicit ManualDialog(QWidget* parent = nullptr, const QString& folder = {});
  /// The folder the chapters came from, empty when none was found.
  QString folder() const { return m_folder; }
  /// Chapter titles in the order listed.
  QStringList chapters() const;
  /// Shows the chapter of this file name (e.g. "ARCHITECTURE.md"); false when it is not there.
  bool showChapter(const QString& fileName);
  QTextBrowser* browser() const { return m_browser; }

 private:
  QString m_folder;
  QStringList m_files;
  QListWidget* m_list;
  QTextBrowser* m_browser;
};

}  // namespace gimballab::ui
