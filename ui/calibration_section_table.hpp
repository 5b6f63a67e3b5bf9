#pragma once
/// \file calibration_section_table.hpp
/// The section list of the calibration workspace: one row for each of the nine Ferraris
/// sections (kFerrarisLabels order) with its position, start, end and length (s; Start and End
/// can be typed into), its review status and, once computed, its graded quality. The page owns
/// the sections; the list shows them and reports what the user chose or typed.
#include <QTableWidget>
#include <array>
#include <cstddef>
#include <functional>
#include <optional>
#include <utility>

#include "core/calibration/calibration_report.hpp"

namespace gimballab::ui {

class CalibrationSectionTable : public QTableWidget {
  Q_OBJECT
 public:
  explicit CalibrationSectionTable(QWidget* parent = nullptr);

  /// What the list shows.
  struct Content {
    const core::calibration::FerrarisSections* sections = nullptr;
    std::array<bool, 9> accepted{};  ///< sections marked as reviewed
    /// Samples in the recording; nullopt without one (no times, no range check).
    std::optional<std::size_t> samples;
    /// Start and end (s) of a section that has a range; called only with a recording.
    std::function<std::pair<double, double>(int index)> times;
    /// The computed result and its grades (quality column), or null.
    const core::calibration::FerrarisResult* result = nullptr;
    const core::calibration::CalibrationGrades* grades = nullptr;
  };
  /// Fills the nine rows; keeps the selected row. Emits nothing.
  void showContent(const Content& c);
  /// Shows the times of section `index` while its band is dragged (t0_s, t1_s in s).
  void showTimes(int index, double t0_s, double t1_s);
  /// Selects the row of section `index` (-1: none) without emitting sectionChosen.
  void selectSection(int index);

 signals:
  /// The user moved to the row of section `index`.
  void sectionChosen(int index);
  /// The user typed `t_s` (s) into the Start (`start`) or End cell of section `index`.
  void timeTyped(int index, bool start, double t_s);
  /// The user typed `text`, which is not a time in seconds, into a Start or End cell.
  void timeRejected(const QString& text);

 private:
  bool m_filling = false;  // true while the rows are filled or selected by the page
  int m_selected = -1;     // as the page last selected it
};

}  // namespace gimballab::ui
