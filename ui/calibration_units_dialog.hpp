#pragma once
/// \file calibration_units_dialog.hpp
/// Small dialog that asks for what a recording file does not carry: the units of its acc and
/// gyr columns (imucal's annotated CSV has raw sensor counts, "a.u.") and, for files without
/// a time column, the sampling rate. FORMATS.md: never guess units silently.
#include <QDialog>

#include "core/io/recording_loader.hpp"

class QComboBox;
class QDoubleSpinBox;
class QLabel;

namespace gimballab::ui {

class CalibrationUnitsDialog : public QDialog {
  Q_OBJECT
 public:
  /// `why` is the loader's message (shown so the user knows what is missing); `initial`
  /// pre-fills the fields (defaults: a.u., a.u., 204.8 Hz, NilsPod's rate).
  CalibrationUnitsDialog(const QString& file, const QString& why, const core::io::LoadOptions& initial,
                         QWidget* parent = nullptr);
  /// The options as entered (units normalised by the loader later).
  core::io::LoadOptions options() const;

 private:
  QComboBox* m_acc;
  QComboBox* m_gyr;
  QDoubleSpinBox* m_rate;
};

/// True when a loader error says that from-units or the sampling rate must be declared
/// (ErrorKind::Units or ErrorKind::Rate); RecordingLoaderService asks this dialog then.
bool loadErrorNeedsOptions(const core::Error& error);

}  // namespace gimballab::ui
