#include "ui/manual_dialog.hpp"

#include <QDesktopServices>
#include <QDialogButtonBox>
#include <QDir>
#include <QFile>
#include <QFileInfo>
#include <QHBoxLayout>
#include <QListWidget>
#include <QSplitter>
#include <QTextBrowser>
#include <QTextStream>
#include <QUrl>
#include <QVBoxLayout>

#include "core/resource_paths.hpp"

namespace gimballab::ui {

namespace {
/// The first "# Title" line of a Markdown file, else its name.
QString titleOf(const QString& path) {
  QFile f(path);
  if (f.open(QIODevice::ReadOnly | QIODevice::Text)) {
    QTextStream in(&f);
    for (int i = 0; i < 20 && !in.atEnd(); ++i) {
      const QString line = in.readLine().trimmed();
      if (line.startsWith(QLatin1String("# "))) return line.mid(2).trimmed();
    }
  }
  return QFileInfo(path).completeBaseName();
}
}  // namespace

ManualDialog::ManualDialog(QWidget* parent, const QString& folder) : QDialog(parent) {
  setWindowTitle(tr("GimbalLab manual"));
  m_folder = folder;
  if (m_folder.isEmpty())
    if (const auto d = core::docsDir()) m_folder = QString::fromStdString(*d);
  m_list = new QListWidget(this);
  m_browser = new QTextBrowser(this);
  m_browser->setOpenLinks(false);
  auto* split = new QSplitter(this);
  split->addWidget(m_list);
  split->addWidget(m_browser);
  split->setStretchFactor(1, 1);
  split->setSizes({220, 780});
  auto* buttons = new QDialogButtonBox(QDialogButtonBox::Close, this);
  connect(buttons, &QDialogButtonBox::rejected, this, &QDialog::reject);
  auto* layout = new QVBoxLayout(this);
  layout->addWidget(split, 1);
  layout->addWidget(buttons);
  resize(1000, 720);

  if (!m_folder.isEmpty()) {
    QDir dir(m_folder);
    // README first (the overview), then the docs in a reading order, then any others.
    const QStringList order = {QStringLiteral("README.md"),     QStringLiteral("DOMAIN.md"),
                               QStringLiteral("CLI.md"),        QStringLiteral("FORMATS.md"),
                               QStringLiteral("ALGORITHMS.md"), QStringLiteral("ARCHITECTURE.md"),
                               QStringLiteral("STYLE.md")};
    QStringList files = dir.entryList({QStringLiteral("*.md")}, QDir::Files, QDir::Name);
    for (const QString& f : order)
      if (files.removeAll(f)) m_files.append(f);
    m_files.append(files);
    m_browser->setSearchPaths({m_folder});
    for (const QString& f : m_files) m_list->addItem(titleOf(dir.filePath(f)));
  }
  connect(m_list, &QListWidget::currentRowChanged, this, [this](int row) {
    if (row < 0 || row >= m_files.size()) return;
    QFile f(QDir(m_folder).filePath(m_files[row]));
    if (!f.open(QIODevice::ReadOnly | QIODevice::Text)) {
      m_browser->setPlainText(tr("Cannot read %1: %2").arg(f.fileName(), f.errorString()));
      return;
    }
    m_browser->setMarkdown(QString::fromUtf8(f.readAll()));
  });
  connect(m_browser, &QTextBrowser::anchorClicked, this, [this](const QUrl& url) {
    if (!url.scheme().isEmpty() && url.scheme() != QLatin1String("file")) {
      QDesktopServices::openUrl(url);
      return;
    }
    const QString name = QFileInfo(url.path()).fileName();
    if (!showChapter(name) && url.path().isEmpty() && url.hasFragment())
      m_browser->scrollToAnchor(url.fragment());
  });
  if (m_files.isEmpty())
    m_browser->setPlainText(
        tr("The manual was not found. It is installed with GimbalLab in "
           "share/doc/gimballab."));
  else
    m_list->setCurrentRow(0);
}

QStringList ManualDialog::chapters() const {
  QStringList out;
  for (int i = 0; i < m_list->count(); ++i) out.append(m_list->item(i)->text());
  return out;
}

bool ManualDialog::showChapter(const QString& fileName) {
  const int row = static_cast<int>(m_files.indexOf(fileName));
  if (row < 0) return false;
  m_list->setCurrentRow(row);
  return true;
}

}  // namespace gimballab::ui
