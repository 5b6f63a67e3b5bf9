#pragma once
/// \file recording_loader_service.hpp
/// The one way the GUI opens a recording file: core::io::loadRecording on a worker thread, a
/// progress dialog (0..100 %) that appears when a load takes longer than a second and whose
/// Cancel stops the reader, and the units dialog when the file does not say its units or rate.
///
/// Use:
///   auto* loader = new RecordingLoaderService(this);   // `this`: the widget dialogs belong to
///   loader->load(path, {}, [this](core::Result<core::Recording> r) {
///     if (!r) { if (!core::io::isCancelled(r.error())) show(r.error().message); return; }
///     use(std::move(*r));
///   });
///
/// - `done` is called exactly once per load, on the GUI thread, after load() has returned:
///   with the recording, with the reader's error, or with an error of kind
///   ErrorKind::Cancelled (Cancel in the progress dialog, cancel(), Cancel in the units
///   dialog). A cancelled load never delivers a recording, so a caller that replaces its
///   recording only on success keeps the one it has.
/// - When the reader fails with ErrorKind::Units or ErrorKind::Rate (loadErrorNeedsOptions),
///   the OptionsProvider is asked for the units and rate (default: CalibrationUnitsDialog, filled
///   in from the options given, else a.u. / a.u. / 204.8 Hz) and the file is read again with
///   them; it is asked again only if that read fails the same way and the answer changes.
/// - Loads run one at a time: a load() while another runs waits in a queue (several files
///   added at once load one after the other, each `done` in order).
/// - Destroying the service cancels the running load and waits for the reader to stop; `done`
///   of unfinished loads is then not called.
#include <QObject>
#include <QPointer>
#include <QString>
#include <deque>
#include <functional>
#include <memory>
#include <optional>

#include "core/io/recording_loader.hpp"
#include "core/recording.hpp"
#include "core/result.hpp"

class QProgressDialog;
class QThread;
class QTimer;
class QWidget;

namespace gimballab::ui {

class RecordingLoaderService : public QObject {
  Q_OBJECT
 public:
  /// Receives the finished load (on the GUI thread).
  using Done = std::function<void(core::Result<core::Recording>)>;
  /// Asks for the units and rate a file needs: the file, the reader's message and the options
  /// of the failed read; nullopt = the user cancelled. Tests install one that answers at once.
  using OptionsProvider = std::function<std::optional<core::io::LoadOptions>(
      const QString& path, const QString& why, const core::io::LoadOptions& tried)>;

  /// `dialogParent` owns the service and is the parent of its dialogs (may be null).
  explicit RecordingLoaderService(QWidget* dialogParent = nullptr);
  ~RecordingLoaderService() override;

  /// Loads `path` with `options` (their progress function is replaced by the service's).
  void load(const QString& path, core::io::LoadOptions options, Done done);
  /// Cancels the running load (its `done` gets ErrorKind::Cancelled) and the queued ones.
  void cancel();
  /// True while a load runs or waits.
  bool busy() const { return m_current != nullptr || !m_queue.empty(); }
  /// The file being read (empty when idle).
  QString currentPath() const;

  /// Replaces the units question; an empty function means never ask (the reader's error is
  /// delivered as it is, e.g. for unattended runs).
  void setOptionsProvider(OptionsProvider provider) { m_provider = std::move(provider); }
  /// Milliseconds before the progress dialog shows (default 1000).
  void setProgressDelay(int ms) { m_delayMs = ms; }

 signals:
  /// A read of `path` started (also for the read again with the declared units).
  void loadStarted(const QString& path);
  /// The progress dialog's Cancel was pressed for `path`.
  void cancelRequested(const QString& path);

 private:
  struct Request {
    QString path;
    core::io::LoadOptions options;
    Done done;
    int asked = 0;
  };
  struct Job;
  void startNext();
  void startRead(std::shared_ptr<Request> request);
  void onReadFinished();
  void finish(core::Result<core::Recording> result);

  QPointer<QWidget> m_dialogParent;
  OptionsProvider m_provider;
  int m_delayMs = 1000;
  std::deque<std::shared_ptr<Request>> m_queue;
  std::shared_ptr<Request> m_current;
  std::shared_ptr<Job> m_job;  // the running read (shared with its thread)
  QThread* m_thread = nullptr;
  QTimer* m_poll = nullptr;
  QPointer<QProgressDialog> m_progress;
};

}  // namespace gimballab::ui
