#include "ui/log_file.hpp"

#include <QCoreApplication>
#include <QDateTime>
#include <QDir>
#include <QFile>
#include <QFileInfo>
#include <QMetaObject>
#include <QStandardPaths>
#include <QThread>
#include <mutex>

namespace gimballab::ui {

Q_LOGGING_CATEGORY(lcLoad, "gimballab.load")
Q_LOGGING_CATEGORY(lcDevice, "gimballab.device")
Q_LOGGING_CATEGORY(lcSession, "gimballab.session")
Q_LOGGING_CATEGORY(lcApp, "gimballab.app")

namespace {
std::mutex g_mutex;  // guards the file and the last error: messages come from any thread
QtMessageHandler g_previous = nullptr;
QFile* g_file = nullptr;

const char* levelName(QtMsgType type) {
  switch (type) {
    case QtDebugMsg:
      return "debug";
    case QtInfoMsg:
      return "info";
    case QtWarningMsg:
      return "warning";
    case QtCriticalMsg:
      return "error";
    case QtFatalMsg:
      return "fatal";
  }
  return "?";
}
}  // namespace

LogFile* LogFile::instance() {
  static LogFile* log =
      new LogFile;  // lives as long as the process (the handler may outlive main's objects)
  return log;
}

QString LogFile::defaultPath() {
  QString state = qEnvironmentVariable("XDG_STATE_HOME");
  if (state.isEmpty()) state = QDir::home().filePath(QStringLiteral(".local/state"));
  return QDir(state).filePath(QStringLiteral("gimballab/gimballab.log"));
}

bool LogFile::install(const QString& path, QString* error) {
  uninstall();
  QDir().mkpath(QFileInfo(path).absolutePath());
  auto* file = new QFile(path);
  if (!file->open(QIODevice::Append | QIODevice::Text)) {
    if (error) *error = tr("cannot write the log file %1: %2").arg(path, file->errorString());
    delete file;
    return false;
  }
  {
    std::lock_guard lock(g_mutex);
    g_file = file;
    m_path = path;
  }
  g_previous = qInstallMessageHandler(&LogFile::handler);
  m_installed = true;
  return true;
}

void LogFile::uninstall() {
  if (!m_installed) return;
  qInstallMessageHandler(g_previous);
  g_previous = nullptr;
  m_installed = false;
  std::lock_guard lock(g_mutex);
  delete g_file;
  g_file = nullptr;
}

QString LogFile::lastError() const {
  std::lock_guard lock(g_mutex);
  return m_lastError;
}

void LogFile::handler(QtMsgType type, const QMessageLogContext& context, const QString& message) {
  LogFile* self = instance();
  self->write(type, context.category ? context.category : "default", message);
  if (g_previous) g_previous(type, context, message);
}

void LogFile::write(QtMsgType type, const char* category, const QString& message) {
  const QString line = QStringLiteral("%1 %2 %3: %4\n")
                           .arg(QDateTime::currentDateTime().toString(Qt::ISODateWithMs),
                                QLatin1String(levelName(type)), QLatin1String(category), message);
  const bool isError = type == QtWarningMsg || type == QtCriticalMsg || type == QtFatalMsg;
  {
    std::lock_guard lock(g_mutex);
    if (g_file) {
      if (g_file->size() + line.size() > m_maxBytes) rotate();
      if (g_file) {
        g_file->write(line.toUtf8());
        g_file->flush();
      }
    }
    if (isError) m_lastError = message;
  }
  if (isError && QCoreApplication::instance())
    QMetaObject::invokeMethod(
        this, [this, message] { emit errorLogged(message); }, Qt::QueuedConnection);
}

// Called with g_mutex held.
void LogFile::rotate() {
  g_file->close();
  for (int i = m_keep; i >= 1; --i) {
    const QString from = i == 1 ? m_path : m_path + QStringLiteral(".%1").arg(i - 1);
    const QString to = m_path + QStringLiteral(".%1").arg(i);
    QFile::remove(to);
    if (m_keep > 0) QFile::rename(from, to);
  }
  if (m_keep == 0) QFile::remove(m_path);
  if (!g_file->open(QIODevice::Append | QIODevice::Text)) {
    delete g_file;
    g_file = nullptr;
  }
}

}  // namespace gimballab::ui
