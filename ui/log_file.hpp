#pragma once
/// \file log_file.hpp
/// The application's log file: every Qt message (qDebug / qInfo / qWarning / qCritical, with
/// the categories below) goes to $XDG_STATE_HOME/gimballab/gimballab.log (default
/// ~/.local/state/gimballab), one line per message with time, level and category, and on to
/// stderr as before. The file is rotated by size: past maxBytes it becomes gimballab.log.1
/// (older ones .2, .3; the oldest is dropped). Warnings and errors are kept as the last error
/// for the status bar.
#include <QLoggingCategory>
#include <QObject>
#include <QString>

namespace gimballab::ui {

Q_DECLARE_LOGGING_CATEGORY(lcLoad)     ///< gimballab.load: recordings opened, failed, cancelled
Q_DECLARE_LOGGING_CATEGORY(lcDevice)   ///< gimballab.device: live sources started, stopped, failing
Q_DECLARE_LOGGING_CATEGORY(lcSession)  ///< gimballab.session: guided session steps and results
Q_DECLARE_LOGGING_CATEGORY(lcApp)      ///< gimballab.app: start, settings, theme, exports

class LogFile : public QObject {
  Q_OBJECT
 public:
  /// The log of this process (created on first use; not installed until install()).
  static LogFile* instance();
  /// The default file: $XDG_STATE_HOME/gimballab/gimballab.log, else
  /// ~/.local/state/gimballab/gimballab.log.
  static QString defaultPath();
  /// Starts writing to `path` (creating its folder) and installs the message handler. Returns
  /// false with the reason in `error` when the file cannot be opened (messages then go to
  /// stderr only).
  bool install(const QString& path = defaultPath(), QString* error = nullptr);
  /// Stops writing and puts the previous message handler back.
  void uninstall();
  QString path() const { return m_path; }
  /// Size past which the file is rotated (default 1 MiB).
  void setMaxBytes(qint64 bytes) { m_maxBytes = bytes; }
  /// Rotated files kept besides the current one (default 3).
  void setKeep(int n) { m_keep = n; }
  /// The last warning, critical or fatal message, empty when none.
  QString lastError() const;

 signals:
  /// A warning or worse was logged (emitted in the GUI thread).
  void errorLogged(const QString& message);

 private:
  LogFile() = default;
  static void handler(QtMsgType type, const QMessageLogContext& context, const QString& message);
  void write(QtMsgType type, const char* category, const QString& message);
  void rotate();
  QString m_path;
  qint64 m_maxBytes = 1 << 20;
  int m_keep = 3;
  QString m_lastError;
  bool m_installed = false;
};

}  // namespace gimballab::ui
