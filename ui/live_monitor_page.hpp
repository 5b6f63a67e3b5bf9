#pragma once
/// \file live_monitor_page.hpp
/// The live monitor: any source (simulator, serial, UDP, a recording played back, a NilsPod
/// over Bluetooth LE) without a protocol. Accelerometer and gyroscope plots, the timing of the
/// device clock (rate against the nominal one, jitter, drops: core/io/stream_statistics.hpp),
/// the live orientation from VQF (core filter registry), recording to a session file with the
/// operator's markers, and "open in replay" once stopped. Plots and the 3D view are redrawn at
/// most 30 times a second, however fast the samples come.
#include <QString>
#include <QWidget>
#include <memory>
#include <optional>

#include "core/filters/filter_registry.hpp"
#include "core/io/stream_statistics.hpp"
#include "core/math/rotation.hpp"
#include "core/recording.hpp"

class QComboBox;
class QLabel;
class QLineEdit;
class QPushButton;
class QTimer;

namespace gimballab::core::session {
class SessionWriter;
}
namespace gimballab::widgets {
class TimeSeriesPlot;
}

namespace gimballab::ui {

class StreamSource;
class OrientationView;

class LiveMonitorPage : public QWidget {
  Q_OBJECT
 public:
  /// Longest redraw rate of plots and 3D view, per second.
  static constexpr int kMaxFps = 30;

  explicit LiveMonitorPage(QWidget* parent = nullptr);
  ~LiveMonitorPage() override;

  /// Connects a source by its spec ("simulator", "udp:5005", "serial:/dev/ttyUSB0",
  /// "replay:FILE", "ble:ADDRESS"; core::guided::SourceSettings::fromSpec). False with
  /// lastError() naming the problem.
  bool connectSource(const QString& spec);
  void disconnectSource();
  bool connected() const;
  /// Device profile for serial / UDP ("" = generic, g and deg/s at 100 Hz).
  void setDeviceProfile(const QString& path);
  /// Simulator speed (sample time per wall time).
  void setSimulatorSpeed(double speed) { m_speed = speed; }
  /// Folder of the recorded session files.
  void setSessionDir(const QString& dir);
  QString sessionDir() const;

  /// Starts recording the samples that arrive into a new session file; false (lastError())
  /// when it cannot be created or no source is connected.
  bool startRecording();
  /// A marker at the time of the last sample (stored as a note with its time).
  bool addMarker(const QString& text);
  /// Stops recording and closes the file; returns its path (empty if none was recording).
  QString stopRecording();
  bool recording() const;
  /// The last file recorded.
  QString lastRecording() const { return m_lastPath; }

  const core::io::StreamStatistics& statistics() const { return m_stats; }
  QString statisticsText() const;
  std::optional<core::math::Quat> orientation() const;
  std::size_t samplesReceived() const { return m_received; }
  std::size_t samplesRecorded() const { return m_recorded; }
  /// Redraws so far (plots and 3D view together).
  int redraws() const { return m_redraws; }
  QString lastError() const { return m_lastError; }

 signals:
  /// The operator asked to open the file just recorded in the replay workspace.
  void openInReplay(const QString& path);

 private:
  void onSamples(const core::Recording& chunk);
  void redraw();
  void updateButtons();
  void fail(const QString& msg);

  QComboBox* m_spec;
  QComboBox* m_profile;
  QPushButton* m_connect;
  QPushButton* m_record;
  QLineEdit* m_markerText;
  QPushButton* m_marker;
  QPushButton* m_openReplay;
  QLabel* m_status;
  QLabel* m_statsLabel;
  widgets::TimeSeriesPlot* m_accPlot;
  widgets::TimeSeriesPlot* m_gyrPlot;
  OrientationView* m_view;
  QTimer* m_frame;
  StreamSource* m_source = nullptr;
  std::unique_ptr<core::filters::OrientationFilter> m_filter;
  std::unique_ptr<core::session::SessionWriter> m_writer;
  core::io::StreamStatistics m_stats;
  core::Recording m_pending;  // samples not drawn yet
  std::optional<double> m_lastT;
  double m_speed = 1.0;
  QString m_sessionDir, m_profilePath, m_lastPath, m_lastError, m_specText;
  std::size_t m_received = 0, m_recorded = 0;
  int m_redraws = 0;
  bool m_dirty = false;
};

/// The sensor's orientation drawn as a box with its axes (x red, y green, z blue) in a fixed
/// perspective, Earth's z up; no OpenGL.
class OrientationView : public QWidget {
  Q_OBJECT
 public:
  explicit OrientationView(QWidget* parent = nullptr);
  void setOrientation(const core::math::Quat& q_ES);
  QSize sizeHint() const override { return {320, 320}; }

 protected:
  void paintEvent(QPaintEvent* e) override;

 private:
  core::math::Quat m_q = core::math::Quat::Identity();
};

}  // namespace gimballab::ui
