#pragma once
/// \file wizard_result_page.hpp
/// The last page of the guided-session wizard: what the session computed (calibration with
/// its grades, or the evaluation / construction-check table), the summary text, and the
/// session's gyro with every recorded step drawn as a band.
#include <QWidget>
#include <string>

class QCustomPlot;
class QLabel;
class QPushButton;
class QTableWidget;
class QTextEdit;

namespace gimballab::core::guided {
class GuidedSession;
struct GuidedResult;
}  // namespace gimballab::core::guided
namespace gimballab::widgets {
class TimeSeriesPlot;
}

namespace gimballab::ui {

class WizardResultPage : public QWidget {
  Q_OBJECT
 public:
  explicit WizardResultPage(QWidget* parent = nullptr);
  /// Shows the result of the finished session `s`.
  void show(const core::guided::GuidedSession& s, const core::guided::GuidedResult& r);
  QTableWidget* table() const { return m_table; }
  /// "Export report…": the PDF report of the session file (ui/report_export.hpp).
  QPushButton* reportButton() const { return m_reportButton; }
  QString text() const;

 signals:
  void newSessionRequested();

 private:
  QLabel* m_title;
  QTextEdit* m_text;
  QTableWidget* m_table;
  widgets::TimeSeriesPlot* m_plot;
  QCustomPlot* m_chart;  // grades or error per step (ui/report_charts.hpp, as in the report)
  QPushButton* m_reportButton;
  std::string m_sessionPath;  // of the session shown
};

}  // namespace gimballab::ui
