#pragma once
/// \file start_page.hpp
/// The first page of the app: the four jobs it is opened for (calibrate a sensor, evaluate
/// filters, open a recording, teach), the interrupted session to resume, the recent files and
/// the sensors of the calibration store with their last calibration and its grade. It only
/// shows and asks; the main window does what is asked (signals).
#include <QStringList>
#include <QWidget>

class QLabel;
class QListWidget;
class QPushButton;
class QTableWidget;

namespace gimballab::ui {

class StartPage : public QWidget {
  Q_OBJECT
 public:
  explicit StartPage(QWidget* parent = nullptr);

  /// Fills the page: the newest interrupted session in `session_dir`, the `recent` files (most
  /// recent first) and the sensors of the calibration store at `store_root`.
  void refresh(const QString& session_dir, const QString& store_root, const QStringList& recent);

  /// The interrupted session offered (empty when none).
  QString resumePath() const { return m_resumePath; }
  /// The line about it.
  QString resumeText() const;
  QListWidget* recentList() const { return m_recent; }
  /// One row per sensor: id, last calibration (time and type), grade, calibrations.
  QTableWidget* sensorTable() const { return m_sensors; }
  QPushButton* jobButton(int index) const;  ///< 0 calibrate, 1 evaluate, 2 open, 3 teach

 signals:
  void calibrateRequested();
  void evaluateRequested();
  void openRequested();
  void teachRequested();
  void resumeRequested(const QString& path);
  void openFileRequested(const QString& path);
  void sensorRequested(const QString& sensor_id);

 private:
  QPushButton* m_jobs[4] = {nullptr, nullptr, nullptr, nullptr};
  QLabel* m_resume = nullptr;
  QPushButton* m_resumeButton = nullptr;
  QListWidget* m_recent = nullptr;
  QTableWidget* m_sensors = nullptr;
  QLabel* m_storeLine = nullptr;
  QString m_resumePath;
};

}  // namespace gimballab::ui
