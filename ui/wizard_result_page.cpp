#include "ui/wizard_result_page.hpp"

#include <QLabel>
#include <QPushButton>
#include <QTableWidget>
#include <QTextEdit>
#include <QVBoxLayout>

#include "core/calibration/calibration_report.hpp"
#include "core/evaluation/evaluation_tables.hpp"
#include "core/guided/guided_session.hpp"
#include "core/math/rotation.hpp"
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
  auto* again = new QPushButton(tr("New session"), this);
  lay->addWidget(m_title);
  lay->addWidget(m_text, 1);
  lay->addWidget(m_table, 1);
  lay->addWidget(m_plot, 2);
  lay->addWidget(again);
  connect(again, &QPushButton::clicked, this, &WizardResultPage::newSessionRequested);
}

QString WizardResultPage::text() const { return m_text->toPlainText(); }

void WizardResultPage::show(const core::guided::GuidedSession& s, const core::guided::GuidedResult& r) {
  const auto& p = s.protocol();
  const QString sensor = QString::fromStdString(s.setup().sensor_id);
  if (r.calibration)
    m_title->setText(tr("Calibration of sensor %1").arg(sensor.isEmpty() ? tr("(no id)") : sensor));
  else if (r.evaluation)
    m_title->setText(tr("Evaluation: %1").arg(QString::fromStdString(p.title)));
  else
    m_title->setText(r.ok ? tr("Session recorded") : tr("Session ended without results"));
  std::string notes;
  if (r.calibration) {
    showResultTable(m_table, core::calibration::calibrationTable(r.calibration->outcome));
  } else if (r.evaluation) {
    const auto t = core::evaluation::evaluationTable(*r.evaluation, p);
    showResultTable(m_table, t);
    notes = t.notesText();
  } else {
    m_table->clear();
    m_table->setRowCount(0);
    m_table->setColumnCount(0);
  }
  m_table->setVisible(r.calibration || r.evaluation);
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
