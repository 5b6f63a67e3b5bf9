#include "ui/wizard_result_page.hpp"

#include <QDir>
#include <QFileInfo>
#include <QHBoxLayout>
#include <QLabel>
#include <QPushButton>
#include <QTableWidget>
#include <QTextEdit>
#include <QVBoxLayout>
#include <algorithm>
#include <qcustomplot.h>

#include "core/calibration/calibration_report.hpp"
#include "core/evaluation/evaluation_tables.hpp"
#include "core/guided/guided_session.hpp"
#include "core/math/rotation.hpp"
#include "ui/report_charts.hpp"
#include "ui/report_export.hpp"
#include "ui/result_table_view.hpp"
#include "widgets/time_series_plot.hpp"

namespace gimballab::ui {

namespace proto = core::protocols;

WizardResultPage::WizardResultPage(QWidget* parent) : QWidget(parent) {
  auto* lay = new QVBoxLayout(this);
  m_title = new QLabel(this);
  m_title->setStyleSheet(QStringLiteral("font-size:20pt; font-weight:bold;"));
  m_text = new QTextEdit(this);
  m_text->setReadOnly(true);
  m_text->setStyleSheet(QStringLiteral("font-size:12pt;"));
  m_table = new QTableWidget(this);
  m_plot = new widgets::TimeSeriesPlot(tr("Gyroscope of the session, with the recorded steps"), tr("deg/s"), this);
  m_plot->setMinimumHeight(220);
  // The grades of a calibration or the error per step of an evaluation: the report's chart.
  m_chart = new QCustomPlot(this);
  m_chart->setMinimumHeight(220);
  m_chart->setVisible(false);
  auto* again = new QPushButton(tr("New session"), this);
  m_reportButton = new QPushButton(tr("Export report…"), this);
  m_reportButton->setToolTip(tr("PDF report of the session: metadata, step log, raw data with the steps, results"));
  m_reportButton->setEnabled(false);
  lay->addWidget(m_title);
  lay->addWidget(m_text, 1);
  lay->addWidget(m_table, 1);
  lay->addWidget(m_chart, 2);
  lay->addWidget(m_plot, 2);
  auto* buttons = new QHBoxLayout;
  buttons->addWidget(again, 1);
  buttons->addWidget(m_reportButton);
  lay->addLayout(buttons);
  connect(again, &QPushButton::clicked, this, &WizardResultPage::newSessionRequested);
  connect(m_reportButton, &QPushButton::clicked, this, [this] {
    if (m_sessionPath.empty()) return;
    const QFileInfo fi(QString::fromStdString(m_sessionPath));
    exportReportDialog(this, m_sessionPath, fi.dir().filePath(fi.completeBaseName() + QStringLiteral("_report.pdf")));
  });
}

QString WizardResultPage::text() const { return m_text->toPlainText(); }

void WizardResultPage::show(const core::guided::GuidedSession& s, const core::guided::GuidedResult& r) {
  const auto& p = s.protocol();
  m_sessionPath = s.path();
  m_reportButton->setEnabled(!m_sessionPath.empty());
  const QString sensor = QString::fromStdString(s.setup().sensor_id);
  if (r.calibration)
    m_title->setText(tr("Calibration of sensor %1").arg(sensor.isEmpty() ? tr("(no id)") : sensor));
  else if (r.evaluation)
    m_title->setText(tr("Evaluation: %1").arg(QString::fromStdString(p.title)));
  else if (r.table)
    m_title->setText(QString::fromStdString(r.table->title));
  else
    m_title->setText(r.ok ? tr("Session recorded") : tr("Session ended without results"));
  std::string notes;
  m_chart->setVisible(false);
  if (r.calibration) {
    showResultTable(m_table, core::calibration::calibrationTable(r.calibration->outcome));
    if (const auto checks = worstCheckPerSection(gradeChecks(r.calibration->outcome)); !checks.empty()) {
      plotGrades(m_chart, checks);
      m_chart->setMinimumHeight(std::clamp(60 + 16 * static_cast<int>(checks.size()), 220, 320));
      m_chart->replot();
      m_chart->setVisible(true);
    }
  } else if (r.evaluation) {
    const auto t = core::evaluation::evaluationTable(*r.evaluation, p);
    showResultTable(m_table, t);
    notes = t.notesText();
    plotStepErrors(m_chart, *r.evaluation);
    m_chart->replot();
    m_chart->setVisible(m_chart->graphCount() > 0);
  } else if (r.table) {
    showResultTable(m_table, *r.table);
    notes = r.table->notesText();
  } else {
    m_table->clear();
    m_table->setRowCount(0);
    m_table->setColumnCount(0);
  }
  m_table->setVisible(r.calibration || r.evaluation || r.table);
  m_text->setPlainText(QString::fromStdString(r.summary + notes) + tr("\nSession file: %1").arg(QString::fromStdString(s.path())));

  // The session's gyro with every done step as a band.
  const auto& rec = s.recording();
  std::vector<Eigen::Vector3d> gyrDeg(rec.n());
  for (std::size_t i = 0; i < gyrDeg.size(); ++i) gyrDeg[i] = rec.gyr_rad_s[i] * core::math::kDegPerRad;
  m_plot->clearBands();
  m_plot->setData(rec.t_s, gyrDeg, 1.0, {QStringLiteral("x"), QStringLiteral("y"), QStringLiteral("z")});
  const auto& markers = s.markers();
  const bool labels = markers.size() <= 12;  // more labels than that overlap
  for (const auto& m : markers) {
    if (!m.start || !m.end || m.status != proto::EngineStepStatus::Done || *m.end > rec.n() || *m.end <= *m.start)
      continue;
    const QColor c = m.kind == proto::StepKind::Rotation ? QColor(255, 183, 77, 110) : QColor(129, 199, 132, 110);
    m_plot->addBand(rec.t_s[*m.start], rec.t_s[*m.end - 1], labels ? QString::fromStdString(m.step_id) : QString(), c);
  }
  m_plot->showAll();
}

}  // namespace gimballab::ui
