#pragma once
/// \file calibration_history_table.hpp
/// The history of one sensor in the calibration workspace: its calibrations in the
/// calibration store, one column each (oldest first, times in UTC), the scale factors and
/// biases, how far each moved against the previous calibration (graded) and, for two or more,
/// their spread (core::calibration::calibrationRepeatability).
#include <QString>
#include <QStringList>
#include <QTableWidget>

namespace gimballab::ui {

class CalibrationHistoryTable : public QTableWidget {
 public:
  explicit CalibrationHistoryTable(QWidget* parent = nullptr);

  /// Shows the calibrations of `sensorId` stored under `storeRoot` (empty table when either
  /// is empty or there are none); the column of the file `highlightPath` is in bold. Returns
  /// one message for each stored file that could not be read (naming it), for the caller to
  /// report.
  QStringList showSensor(const QString& storeRoot, const QString& sensorId,
                         const QString& highlightPath = {});
};

}  // namespace gimballab::ui
