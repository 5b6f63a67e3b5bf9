#pragma once
/// \file gimbal_model_page.hpp
/// The Gimbal page: gimbal self-calibration from recordings of the gimbal-identify protocol (or
/// a simulated session of a gimbal with typical construction errors), the table of the
/// estimated parameters with their standard deviations and the ones the data cannot determine,
/// GIMBAL.json for `evaluate --gimbal`, and the estimated gimbal drawn in 3D with its errors
/// exaggerated.
#include <QWidget>
#include <optional>
#include <vector>

#include "core/calibration/calibration_info.hpp"
#include "core/gimbal/gimbal_identification.hpp"
#include "core/recording.hpp"

class QDoubleSpinBox;
class QLabel;
class QPushButton;
class QSpinBox;
class QTableWidget;

namespace gimballab::widgets {
class GimbalView3D;
}

namespace gimballab::ui {

class GimbalModelPage : public QWidget {
  Q_OBJECT
 public:
  explicit GimbalModelPage(QWidget* parent = nullptr);

  /// Loads recordings of the protocol (replacing the current ones); false with lastError().
  bool openRecordings(const QStringList& files);
  /// Uses this sensor calibration for recordings opened afterwards (and re-applies it).
  bool setCalibrationFile(const QString& path);
  /// Simulates one session of the protocol on a gimbal with typical errors drawn from `seed`
  /// and a typical sensor whose exact calibration is applied; the truth is shown beside the
  /// estimate.
  void simulate(unsigned seed);
  /// Runs the estimator on the loaded recordings; false with lastError().
  bool estimate();
  /// Writes GIMBAL.json (gimbal-cal's form); false with lastError().
  bool save(const QString& path);
  /// How much the drawn errors are enlarged. Default 20.
  void setExaggeration(double factor);

  const std::optional<core::gimbal::GimbalIdentification>& result() const { return m_result; }
  QTableWidget* table() const { return m_table; }
  widgets::GimbalView3D* view() const { return m_view; }
  QString lastError() const { return m_error; }

 private:
  void fillTable();
  void updateView();
  void setStatus(const QString& text, bool error = false);

  QPushButton* m_open;
  QPushButton* m_cal;
  QPushButton* m_sim;
  QSpinBox* m_seed;
  QPushButton* m_estimate;
  QPushButton* m_save;
  QDoubleSpinBox* m_exaggeration;
  QLabel* m_status;
  QLabel* m_notes;
  QLabel* m_drawn;
  QTableWidget* m_table;
  widgets::GimbalView3D* m_view;

  std::vector<core::Recording> m_recordings;
  std::optional<core::calibration::CalibrationInfo> m_calibration;
  std::optional<core::gimbal::GimbalErrors> m_truth;            ///< simulated sessions only
  std::optional<core::gimbal::GimbalErrors> m_truthEquivalent;  ///< the truth in the estimate's form
  std::optional<core::gimbal::GimbalIdentification> m_result;
  QString m_error;
};

}  // namespace gimballab::ui
