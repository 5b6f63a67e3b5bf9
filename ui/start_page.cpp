#include "ui/start_page.hpp"

#include <QFileInfo>
#include <QGridLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QLabel>
#include <QListWidget>
#include <QPushButton>
#include <QTableWidget>
#include <QVBoxLayout>

#include "core/calibration/calibration_info.hpp"
#include "core/calibration/calibration_store.hpp"
#include "core/session/session_scan.hpp"
#include "ui/theme.hpp"

namespace gimballab::ui {

namespace cal = gimballab::core::calibration;

namespace {
QString q(const std::string& s) { return QString::fromStdString(s); }
}  // namespace

StartPage::StartPage(QWidget* parent) : QWidget(parent) {
  auto* lay = new QVBoxLayout(this);
  lay->setContentsMargins(24, 18, 24, 18);
  lay->setSpacing(14);
  auto* title = new QLabel(tr("<h2>GimbalLab</h2>What would you like to do?"), this);
  lay->addWidget(title);

  // The four jobs, as large buttons with a line each on what follows.
  auto* jobs = new QGridLayout;
  jobs->setSpacing(12);
  struct Job {
    QString title, text;
  };
  const Job list[4] = {
      {tr("Calibrate a sensor"), tr("A guided Ferraris session on the gimbal: six positions and three turns, step by step")},
      {tr("Evaluate filters"), tr("Orientation errors of gyro integration, Madgwick, Mahony, VQF, ... on evaluation sessions")},
      {tr("Open a recording"), tr("A NilsPod file, a CSV, a BROAD trial or a session file: inspect, replay, calibrate")},
      {tr("Teach"), tr("Lessons with an interactive gimbal, no hardware needed")},
  };
  for (int k = 0; k < 4; ++k) {
    auto* b = new QPushButton(QStringLiteral("%1\n%2").arg(list[k].title, list[k].text), this);
    b->setObjectName(QStringLiteral("startJob%1").arg(k));
    b->setMinimumHeight(72);
    b->setStyleSheet(QStringLiteral("QPushButton { text-align: left; padding: 10px 14px; font-size: 11pt; }"));
    m_jobs[k] = b;
    jobs->addWidget(b, k / 2, k % 2);
  }
  connect(m_jobs[0], &QPushButton::clicked, this, &StartPage::calibrateRequested);
  connect(m_jobs[1], &QPushButton::clicked, this, &StartPage::evaluateRequested);
  connect(m_jobs[2], &QPushButton::clicked, this, &StartPage::openRequested);
  connect(m_jobs[3], &QPushButton::clicked, this, &StartPage::teachRequested);
  lay->addLayout(jobs);

  // The interrupted session.
  auto* resumeRow = new QHBoxLayout;
  m_resume = new QLabel(this);
  m_resume->setObjectName(QStringLiteral("startResumeLine"));
  m_resume->setWordWrap(true);
  m_resumeButton = new QPushButton(tr("Resume"), this);
  m_resumeButton->setObjectName(QStringLiteral("startResume"));
  connect(m_resumeButton, &QPushButton::clicked, this, [this] {
    if (!m_resumePath.isEmpty()) emit resumeRequested(m_resumePath);
  });
  resumeRow->addWidget(m_resume, 1);
  resumeRow->addWidget(m_resumeButton);
  lay->addLayout(resumeRow);

  auto* lower = new QHBoxLayout;
  lower->setSpacing(14);
  auto* recentBox = new QGroupBox(tr("Recent files"), this);
  auto* rl = new QVBoxLayout(recentBox);
  m_recent = new QListWidget(recentBox);
  m_recent->setObjectName(QStringLiteral("startRecent"));
  rl->addWidget(m_recent);
  connect(m_recent, &QListWidget::itemActivated, this,
          [this](QListWidgetItem* it) { emit openFileRequested(it->data(Qt::UserRole).toString()); });
  lower->addWidget(recentBox, 2);

  auto* sensorBox = new QGroupBox(tr("Sensors in the calibration store"), this);
  auto* sl = new QVBoxLayout(sensorBox);
  m_storeLine = new QLabel(sensorBox);
  m_storeLine->setWordWrap(true);
  sl->addWidget(m_storeLine);
  m_sensors = new QTableWidget(0, 4, sensorBox);
  m_sensors->setObjectName(QStringLiteral("startSensors"));
  m_sensors->setHorizontalHeaderLabels({tr("Sensor"), tr("Last calibration (UTC)"), tr("Grade"), tr("Calibrations")});
  m_sensors->verticalHeader()->setVisible(false);
  m_sensors->setEditTriggers(QAbstractItemView::NoEditTriggers);
  m_sensors->setSelectionBehavior(QAbstractItemView::SelectRows);
  m_sensors->horizontalHeader()->setSectionResizeMode(QHeaderView::ResizeToContents);
  m_sensors->horizontalHeader()->setStretchLastSection(true);
  connect(m_sensors, &QTableWidget::cellActivated, this, [this](int row, int) {
    if (auto* it = m_sensors->item(row, 0)) emit sensorRequested(it->text());
  });
  sl->addWidget(m_sensors);
  lower->addWidget(sensorBox, 3);
  lay->addLayout(lower, 1);
}

QPushButton* StartPage::jobButton(int index) const { return index >= 0 && index < 4 ? m_jobs[index] : nullptr; }

QString StartPage::resumeText() const { return m_resume->text(); }

void StartPage::refresh(const QString& session_dir, const QString& store_root, const QStringList& recent) {
  // The newest interrupted session.
  m_resumePath.clear();
  QString resume = tr("No interrupted session in %1.").arg(session_dir);
  if (auto last = core::session::findLastIncompleteSession(session_dir.toStdString()); last && *last) {
    const auto& s = **last;
    m_resumePath = q(s.path);
    QString where;
    if (s.last_step) where = tr(", stopped at step %1").arg(q(s.last_step->step_id));
    resume = tr("Interrupted session: <b>%1</b> (%2, sensor %3, started %4%5, %6 samples).")
                 .arg(QFileInfo(m_resumePath).fileName().toHtmlEscaped(), q(s.meta.protocol).toHtmlEscaped(),
                      q(s.meta.sensor_id.empty() ? std::string("unnamed") : s.meta.sensor_id).toHtmlEscaped(),
                      q(s.meta.created_utc).toHtmlEscaped(), where.toHtmlEscaped())
                 .arg(s.n_samples);
  } else if (!last) {
    resume = tr("Cannot look for interrupted sessions: %1").arg(q(last.error().message)).toHtmlEscaped();
  }
  m_resume->setText(resume);
  m_resumeButton->setVisible(!m_resumePath.isEmpty());

  m_recent->clear();
  for (const QString& f : recent) {
    auto* it = new QListWidgetItem(QStringLiteral("%1   —   %2").arg(QFileInfo(f).fileName(), QFileInfo(f).absolutePath()));
    it->setData(Qt::UserRole, f);
    it->setToolTip(f);
    m_recent->addItem(it);
  }
  if (recent.isEmpty()) {
    auto* it = new QListWidgetItem(tr("No recent files yet: File > Open recording, or drop a file on the window."));
    it->setFlags(Qt::NoItemFlags);
    m_recent->addItem(it);
  }

  // The sensors of the store: the last calibration of each and its grade.
  const cal::CalibrationStore store(store_root.toStdString());
  const auto ids = store.sensors();
  m_storeLine->setText(ids.empty() ? tr("No calibrations in %1 yet.").arg(store_root) : tr("Store: %1").arg(store_root));
  m_sensors->setRowCount(static_cast<int>(ids.size()));
  for (int r = 0; r < static_cast<int>(ids.size()); ++r) {
    const auto all = store.list(ids[static_cast<std::size_t>(r)]);
    const auto& last = all->back();
    const std::string grade = cal::storedGrade(last.path);
    const QString when = q(cal::formatCalTime(last.time)).replace(QLatin1Char('_'), QLatin1Char(' ')) + QStringLiteral(" (") +
                         QString::fromUtf8(cal::calTypeName(last.cal_type).data(), static_cast<qsizetype>(cal::calTypeName(last.cal_type).size())) + QStringLiteral(")");
    auto* id = new QTableWidgetItem(q(ids[static_cast<std::size_t>(r)]));
    auto* t = new QTableWidgetItem(when);
    t->setToolTip(q(last.path));
    auto* g = new QTableWidgetItem(grade.empty() ? tr("not graded") : q(grade));
    if (!grade.empty()) {
      const auto status = grade == "pass"   ? Theme::Status::Ok
                          : grade == "warn" ? Theme::Status::Warning
                                            : Theme::Status::Error;
      g->setForeground(Theme::instance()->statusColour(status));
    } else {
      g->setForeground(Theme::instance()->mutedTextColour());
    }
    m_sensors->setItem(r, 0, id);
    m_sensors->setItem(r, 1, t);
    m_sensors->setItem(r, 2, g);
    m_sensors->setItem(r, 3, new QTableWidgetItem(QString::number(all->size())));
  }
}

}  // namespace gimballab::ui
