#include "ui/wizard_step_page.hpp"
#include "ui/app_settings.hpp"

#include <QFileDialog>
#include <QFont>
#include <QFrame>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QInputDialog>
#include <QLabel>
#include <QLineEdit>
#include <QListWidget>
#include <QProgressBar>
#include <QPushButton>
#include <QVBoxLayout>
#include <algorithm>
#include <cmath>

#include "core/filters/vqf.hpp"
#include "core/guided/guided_session.hpp"
#include "widgets/dial_control.hpp"
#include "widgets/gimbal_view_3d.hpp"
#include "widgets/time_series_plot.hpp"

namespace gimballab::ui {

namespace {

namespace proto = core::protocols;
using Status = proto::EngineStepStatus;

QString q(const std::string& s) { return QString::fromStdString(s); }

/// Background / text colour of a step status: red, yellow, green, grey.
QString statusStyle(Status s) {
  switch (s) {
    case Status::Active: return QStringLiteral("background:#c62828; color:white;");
    case Status::Settling: return QStringLiteral("background:#f9a825; color:black;");
    case Status::Done: return QStringLiteral("background:#2e7d32; color:white;");
    case Status::Skipped: return QStringLiteral("background:#6d4c41; color:white;");
    case Status::Redo: return QStringLiteral("background:#ad1457; color:white;");
    case Status::Pending: break;
  }
  return QStringLiteral("background:#9e9e9e; color:white;");
}

QColor statusColor(Status s) {
  switch (s) {
    case Status::Active: return QColor(0xef, 0x9a, 0x9a);
    case Status::Settling: return QColor(0xff, 0xe0, 0x82);
    case Status::Done: return QColor(0xa5, 0xd6, 0xa7);
    case Status::Skipped: return QColor(0xbc, 0xaa, 0xa4);
    case Status::Redo: return QColor(0xf4, 0x8f, 0xb1);
    case Status::Pending: break;
  }
  return QColor(Qt::white);
}

QString statusWord(Status s) {
  switch (s) {
    case Status::Active: return WizardStepPage::tr("NOT YET");
    case Status::Settling: return WizardStepPage::tr("HOLD ON");
    case Status::Done: return WizardStepPage::tr("DONE");
    case Status::Skipped: return WizardStepPage::tr("SKIPPED");
    case Status::Redo: return WizardStepPage::tr("REDO");
    case Status::Pending: break;
  }
  return WizardStepPage::tr("WAITING");
}

QString dialText(const QString& name, double deg) {
  return QStringLiteral("<div style='font-size:15pt'>%1</div><div style='font-size:40pt; font-weight:bold'>%2°</div>")
      .arg(name)
      .arg(deg, 0, 'f', 0);
}

QStringList xyz() { return {QStringLiteral("x"), QStringLiteral("y"), QStringLiteral("z")}; }

}  // namespace

WizardStepPage::WizardStepPage(QWidget* parent) : QWidget(parent) {
  auto* grid = new QHBoxLayout(this);

  // Left: step list.
  auto* left = new QVBoxLayout;
  m_repLabel = new QLabel(this);
  m_repLabel->setStyleSheet(QStringLiteral("font-size:16pt; font-weight:bold;"));
  left->addWidget(m_repLabel);
  m_stepList = new QListWidget(this);
  m_stepList->setStyleSheet(QStringLiteral("font-size:12pt;"));
  m_stepList->setMaximumWidth(300);
  m_stepList->setFocusPolicy(Qt::NoFocus);
  m_stepList->setSelectionMode(QAbstractItemView::NoSelection);
  left->addWidget(m_stepList, 1);
  grid->addLayout(left);

  // Centre: what to do.
  auto* centre = new QVBoxLayout;
  m_stepTitle = new QLabel(this);
  m_stepTitle->setStyleSheet(QStringLiteral("font-size:20pt; font-weight:bold;"));
  centre->addWidget(m_stepTitle);
  auto* dials = new QHBoxLayout;
  for (auto*& d : m_dials) {
    d = new QLabel(this);
    d->setAlignment(Qt::AlignCenter);
    d->setFrameShape(QFrame::StyledPanel);
    d->setMinimumWidth(160);
    dials->addWidget(d);
  }
  centre->addLayout(dials);
  m_instruction = new QLabel(this);
  m_instruction->setWordWrap(true);
  m_instruction->setStyleSheet(QStringLiteral("font-size:18pt;"));
  centre->addWidget(m_instruction);
  m_statusFrame = new QFrame(this);
  auto* sf = new QHBoxLayout(m_statusFrame);
  m_statusLabel = new QLabel(m_statusFrame);
  m_statusLabel->setStyleSheet(QStringLiteral("font-size:28pt; font-weight:bold; background:transparent; color:inherit;"));
  m_still = new QLabel(m_statusFrame);
  m_still->setStyleSheet(QStringLiteral("font-size:16pt; background:transparent;"));
  m_still->setMinimumWidth(220);
  m_still->setAlignment(Qt::AlignRight | Qt::AlignVCenter);
  sf->addWidget(m_statusLabel, 1);
  sf->addWidget(m_still);
  centre->addWidget(m_statusFrame);
  m_progress = new QProgressBar(this);
  m_progress->setRange(0, 1000);
  m_progress->setMinimumHeight(40);
  m_progress->setStyleSheet(QStringLiteral("QProgressBar { font-size:16pt; }"));
  centre->addWidget(m_progress);
  m_messageLabel = new QLabel(this);
  m_messageLabel->setWordWrap(true);
  m_messageLabel->setMinimumHeight(60);
  m_messageLabel->setStyleSheet(QStringLiteral("font-size:15pt;"));
  centre->addWidget(m_messageLabel);
  auto* importBox = new QGroupBox(tr("Import the sensor's recording"), this);
  m_importBox = importBox;
  {
    auto* il = new QHBoxLayout(importBox);
    m_importPath = new QLineEdit(importBox);
    m_importPath->setPlaceholderText(tr("NilsPod .bin, CSV or session file recorded during these steps"));
    auto* browse = new QPushButton(tr("Browse…"), importBox);
    auto* align = new QPushButton(tr("Align and compute"), importBox);
    for (auto* b : {browse, align}) b->setStyleSheet(QStringLiteral("font-size:14pt; padding:6px;"));
    m_importPath->setStyleSheet(QStringLiteral("font-size:13pt;"));
    il->addWidget(m_importPath, 1);
    il->addWidget(browse);
    il->addWidget(align);
    connect(browse, &QPushButton::clicked, this, [this] {
      const QString f = settings::openFileName(this, QStringLiteral("wizard-step-page-sensor-recording"), tr("Sensor recording"), tr("Recordings (*.bin *.csv *.gimbal);;All files (*)"));
      if (!f.isEmpty()) m_importPath->setText(f);
    });
    connect(align, &QPushButton::clicked, this, [this] { emit importRequested(m_importPath->text()); });
    connect(m_importPath, &QLineEdit::returnPressed, this, [this] { emit importRequested(m_importPath->text()); });
  }
  m_importBox->setVisible(false);
  centre->addWidget(m_importBox);
  auto* buttons = new QHBoxLayout;
  m_next = new QPushButton(tr("Next  [Space]"), this);
  auto* redo = new QPushButton(tr("Redo  [R]"), this);
  auto* skip = new QPushButton(tr("Skip…"), this);
  m_pause = new QPushButton(tr("Pause  [Esc]"), this);
  for (auto* b : {m_next, redo, skip, m_pause}) {
    b->setStyleSheet(QStringLiteral("font-size:15pt; padding:8px;"));
    b->setFocusPolicy(Qt::NoFocus);
    buttons->addWidget(b);
  }
  centre->addLayout(buttons);
  m_accPlot = new widgets::TimeSeriesPlot(tr("Accelerometer"), tr("m/s²"), this);
  m_gyrPlot = new widgets::TimeSeriesPlot(tr("Gyroscope"), tr("deg/s"), this);
  m_accPlot->setMinimumHeight(150);
  m_gyrPlot->setMinimumHeight(150);
  centre->addWidget(m_accPlot, 1);
  centre->addWidget(m_gyrPlot, 1);
  grid->addLayout(centre, 3);

  // Right: the device and (hand-driven simulator) the dials.
  auto* right = new QVBoxLayout;
  m_view = new widgets::GimbalView3D(this);
  m_view->setMinimumSize(360, 360);
  right->addWidget(m_view, 1);
  m_oriPlot = new widgets::TimeSeriesPlot(tr("Estimated orientation (live, Euler ZYX)"), tr("deg"), this);
  m_oriPlot->setMinimumHeight(170);
  right->addWidget(m_oriPlot);
  auto* manualBox = new QGroupBox(tr("Simulated gimbal dials"), this);
  m_manualBox = manualBox;
  auto* ml = new QHBoxLayout(manualBox);
  const QString names[3] = {tr("Bearing"), tr("Outer"), tr("Inner")};
  for (int i = 0; i < 3; ++i) {
    m_manualDials[i] = new widgets::DialControl(names[i], manualBox);
    ml->addWidget(m_manualDials[i]);
    connect(m_manualDials[i], &widgets::DialControl::valueChanged, this, [this] {
      core::gimbal::DialAngles d;
      d.bearing_deg = m_manualDials[0]->value();
      d.outer_deg = m_manualDials[1]->value();
      d.inner_deg = m_manualDials[2]->value();
      emit dialsChanged(d);
    });
  }
  right->addWidget(m_manualBox);
  grid->addLayout(right, 2);

  connect(m_next, &QPushButton::clicked, this, &WizardStepPage::nextClicked);
  connect(redo, &QPushButton::clicked, this, &WizardStepPage::redoClicked);
  connect(m_pause, &QPushButton::clicked, this, &WizardStepPage::pauseClicked);
  connect(skip, &QPushButton::clicked, this, [this] {
    bool ok = false;
    const QString reason = QInputDialog::getText(this, tr("Skip step"), tr("Why is this step skipped?"),
                                                 QLineEdit::Normal, QString(), &ok);
    if (ok) emit skipRequested(reason);
  });
}

WizardStepPage::~WizardStepPage() = default;

QString WizardStepPage::importPath() const { return m_importPath->text(); }

void WizardStepPage::begin(const core::guided::GuidedSession& s, bool manualDials) {
  m_accPlot->setData({}, {}, 1.0, xyz());
  m_gyrPlot->setData({}, {}, 1.0, xyz());
  m_oriPlot->setData({}, {}, 1.0, {tr("roll"), tr("pitch"), tr("yaw")});
  m_accPlot->clearBands();
  m_gyrPlot->clearBands();
  m_live.reset();
  m_liveQ.reset();
  m_liveT = -1.0;
  m_view->setGhost(std::nullopt);
  m_view->setApparatus(s.protocol().device);
  m_viewStep.reset();
  const bool live = !s.internal();
  m_accPlot->setVisible(live);
  m_gyrPlot->setVisible(live);
  m_oriPlot->setVisible(live);
  m_manualBox->setVisible(live && manualDials);
  m_importBox->setVisible(false);
  m_messageLabel->clear();
  rebuildStepList(s);
}

void WizardStepPage::showImport(bool on) {
  m_importBox->setVisible(on);
  if (on) m_importPath->setFocus();
}

void WizardStepPage::showMessage(const QString& text, bool alarm) {
  m_messageLabel->setText(text);
  m_messageLabel->setStyleSheet(alarm ? QStringLiteral("font-size:15pt; font-weight:bold; color:white; background:#b71c1c; padding:6px;")
                                      : QStringLiteral("font-size:15pt; padding:6px;"));
}

void WizardStepPage::setStatus(int status, const QString& word) {
  // Applying a style sheet repolishes the frame and its labels: only when the status changes.
  if (status != m_statusShown) {
    m_statusShown = status;
    m_statusFrame->setStyleSheet(
        QStringLiteral("QFrame { %1 border-radius:8px; }").arg(statusStyle(static_cast<Status>(status))));
  }
  m_statusLabel->setText(word);
}

void WizardStepPage::showStepTarget(const proto::Protocol& p, std::size_t index) {
  const auto& st = p.steps[index];
  // The title, the dials (their style sheets are costly) and the 3D view change with the step
  // only, not with every frame.
  if (m_viewStep != index) {
    m_stepTitle->setText(tr("Step %1 of %2 · %3 (%4)")
                             .arg(index + 1)
                             .arg(p.steps.size())
                             .arg(q(st.id), q(proto::stepKindName(st.kind))));
    m_dials[0]->setText(dialText(tr("Bearing"), st.dials.bearing_deg));
    m_dials[1]->setText(dialText(tr("Outer"), st.dials.outer_deg));
    m_dials[2]->setText(dialText(tr("Inner"), st.dials.inner_deg));
    for (int i = 0; i < 3; ++i) {
      const bool turned = st.joint && static_cast<int>(*st.joint) == i;
      m_dials[i]->setStyleSheet(turned ? QStringLiteral("background:#fff59d; color:#212121; border:3px solid #f57f17;") : QString());
    }
    m_viewStep = index;
    m_view->setDials(st.dials);
    m_view->setHighlight(st.joint);
    m_view->setRotationArrow(st.kind == proto::StepKind::Rotation ? st.joint : std::nullopt, st.angle_deg);
  }
}

void WizardStepPage::refresh(const core::guided::GuidedSession& s, double now_s) {
  if (s.internal())
    refreshTimed(s, now_s);
  else
    refreshEngine(s);
}

void WizardStepPage::refreshEngine(const core::guided::GuidedSession& s) {
  const auto* engine = s.engine();
  if (!engine) return;
  const auto pr = engine->progress();
  const auto& p = engine->protocol();
  m_repLabel->setText(tr("Repetition %1 of %2").arg(std::min(pr.repetition + 1, pr.repetitions)).arg(pr.repetitions));
  if (pr.finished || pr.step >= p.steps.size()) {
    m_stepTitle->setText(tr("All steps done"));
    setStatus(static_cast<int>(Status::Done), statusWord(Status::Done));
    m_progress->setValue(1000);
    m_next->setEnabled(false);
    return;
  }
  const auto& st = p.steps[pr.step];
  showStepTarget(p, pr.step);
  QString instr = q(st.instruction);
  if (st.kind == proto::StepKind::Rotation && st.joint)
    instr += tr("<br><b>Turn the %1 by %2°.</b>").arg(q(core::gimbal::jointName(*st.joint))).arg(st.angle_deg, 0, 'f', 0);
  if (st.kind == proto::StepKind::Static) instr += tr("<br><b>Hold still for %1 s.</b>").arg(st.hold_s, 0, 'f', 0);
  m_instruction->setText(instr);
  setStatus(static_cast<int>(pr.status), pr.paused ? tr("PAUSED") : statusWord(pr.status));
  m_still->setText(pr.still ? tr("● still") : tr("○ moving"));
  if (st.kind == proto::StepKind::Static) {
    m_progress->setFormat(tr("hold: %1 s left").arg(pr.hold_remaining_s, 0, 'f', 1));
  } else if (st.kind == proto::StepKind::Rotation) {
    // Shown in the sense of the requested turn: "turned 120° of 360°".
    const double sense = pr.target_deg < 0.0 ? -1.0 : 1.0;
    m_progress->setFormat(tr("turned %1° of %2°").arg(sense * pr.angle_deg, 0, 'f', 0).arg(std::abs(pr.target_deg), 0, 'f', 0));
  } else {
    m_progress->setFormat(tr("move the gimbal, then press Next"));
  }
  m_progress->setValue(static_cast<int>(std::lround(std::clamp(pr.fraction, 0.0, 1.0) * 1000.0)));
  m_next->setEnabled(st.kind == proto::StepKind::Move || pr.status == Status::Done);
  m_pause->setText(pr.paused ? tr("Resume  [Esc]") : tr("Pause  [Esc]"));
}

void WizardStepPage::refreshTimed(const core::guided::GuidedSession& s, double now_s) {
  const auto* log = s.timedLog();
  if (!log) return;
  const auto& p = log->protocol();
  m_repLabel->setText(tr("Repetition %1 of %2").arg(log->repetition() + 1).arg(log->repetitions()));
  m_pause->setText(s.paused() ? tr("Resume  [Esc]") : tr("Pause  [Esc]"));
  if (log->finished()) {
    m_stepTitle->setText(tr("All steps logged: import the sensor's recording"));
    setStatus(static_cast<int>(Status::Done), statusWord(Status::Done));
    m_still->setText(QString());
    m_progress->setValue(1000);
    m_progress->setFormat(tr("waiting for the recording"));
    m_next->setEnabled(false);
    return;
  }
  const auto& st = p.steps[log->step()];
  showStepTarget(p, log->step());
  QString instr = q(st.instruction);
  Status status = Status::Active;
  if (st.kind == proto::StepKind::Static) {
    const double left = log->holdRemaining_s(now_s);
    instr += log->holding() ? tr("<br><b>Hold still: %1 s left.</b>").arg(left, 0, 'f', 0)
                            : tr("<br><b>Set the gimbal, then press Space and hold still for %1 s.</b>").arg(st.hold_s, 0, 'f', 0);
    if (log->holding()) status = Status::Settling;
    const double frac = st.hold_s > 0 ? 1.0 - left / st.hold_s : 1.0;
    m_progress->setValue(static_cast<int>(std::lround(std::clamp(frac, 0.0, 1.0) * 1000.0)));
    m_progress->setFormat(tr("hold: %1 s left").arg(left, 0, 'f', 1));
  } else {
    if (st.kind == proto::StepKind::Rotation && st.joint)
      instr += tr("<br><b>Turn the %1 by %2°, then press Space.</b>").arg(q(core::gimbal::jointName(*st.joint))).arg(st.angle_deg, 0, 'f', 0);
    else
      instr += tr("<br><b>Move the gimbal, then press Space.</b>");
    m_progress->setValue(0);
    m_progress->setFormat(tr("press Space when done"));
  }
  m_instruction->setText(instr);
  setStatus(static_cast<int>(status), s.paused() ? tr("PAUSED") : statusWord(status));
  m_still->setText(tr("no live data"));
  m_next->setEnabled(!s.paused());
}

void WizardStepPage::rebuildStepList(const core::guided::GuidedSession& s) {
  const auto& p = s.protocol();
  m_stepList->clear();
  std::optional<std::size_t> current;
  int rep = 0;
  std::vector<Status> status(p.steps.size(), Status::Pending);
  std::vector<QString> tips(p.steps.size());
  if (const auto* log = s.timedLog()) {
    rep = log->repetition();
    for (const auto& t : log->steps())
      if (t.repetition == rep && t.step < status.size()) {
        status[t.step] = t.skipped ? Status::Skipped : Status::Done;
        tips[t.step] = q(t.note);
      }
    if (!log->finished()) {
      current = log->step();
      status[*current] = log->holding() ? Status::Settling : Status::Active;
    }
  } else if (const auto* engine = s.engine()) {
    const auto pr = engine->progress();
    rep = pr.repetition;
    for (std::size_t i = 0; i < p.steps.size(); ++i) {
      const auto* mk = engine->marker(i, rep);
      if (mk) status[i] = mk->status;
      if (mk && !mk->note.empty()) tips[i] = q(mk->note);
    }
    if (!pr.finished && pr.step < p.steps.size()) {
      current = pr.step;
      status[pr.step] = pr.status;
    }
  }
  for (std::size_t i = 0; i < p.steps.size(); ++i) {
    const bool cur = current == i;
    auto* item = new QListWidgetItem(QStringLiteral("%1%2. %3  —  %4")
                                         .arg(cur ? QStringLiteral("▶ ") : QString())
                                         .arg(i + 1)
                                         .arg(q(p.steps[i].id), statusWord(status[i]).toLower()));
    if (status[i] != Status::Pending) {  // waiting steps keep the theme's colours
      item->setBackground(statusColor(status[i]));
      item->setForeground(QColor(0x21, 0x21, 0x21));  // dark text on the light status colours, in either theme
    }
    if (!tips[i].isEmpty()) item->setToolTip(tips[i]);
    if (cur) {  // the current step: bold, in its own colour, in view
      QFont f = item->font();
      f.setBold(true);
      item->setFont(f);
    }
    m_stepList->addItem(item);
    if (cur) m_stepList->scrollToItem(item);
  }
}

void WizardStepPage::appendLive(const core::Recording& live, const proto::Protocol& protocol) {
  if (live.n() == 0) return;
  // The plots get at most kPlotHz points a second (a 15 s window is about a thousand pixels
  // wide); the estimate sees every sample.
  constexpr double kPlotHz = 200.0;
  std::vector<double> t;
  std::vector<Eigen::Vector3d> euler, acc, gyrDeg;
  const double span_s = live.t_s.back() - live.t_s.front();
  const std::size_t room =
      std::min(live.n(), std::isfinite(span_s) && span_s > 0.0 ? static_cast<std::size_t>(span_s * kPlotHz) + 2 : std::size_t{2});
  t.reserve(room);
  euler.reserve(room);
  acc.reserve(room);
  gyrDeg.reserve(room);
  const double dt0 = live.rate_hz > 0 ? 1.0 / live.rate_hz : 0.01;
  for (std::size_t i = 0; i < live.n(); ++i) {
    const double dt = m_liveT >= 0.0 ? live.t_s[i] - m_liveT : dt0;
    const bool plotted = m_liveT < 0.0 || std::floor(live.t_s[i] * kPlotHz) != std::floor(m_liveT * kPlotHz);
    m_liveT = live.t_s[i];
    if (!m_live) {
      // Heading is not observable without a magnetometer: the estimate starts at the first
      // step's setting, tilted so that it agrees with the first measured gravity direction.
      core::math::Quat q0 = protocol.steps.empty() ? core::math::Quat::Identity() : protocol.steps.front().expected_q_ES;
      if (live.acc_m_s2[i].allFinite() && live.acc_m_s2[i].norm() > 0)
        q0 = core::math::rotationBetween(q0 * live.acc_m_s2[i], Eigen::Vector3d::UnitZ()) * q0;
      m_live = std::make_unique<core::filters::Vqf>(core::filters::VqfParams{}, dt0, q0.normalized());
    }
    m_live->update(live.gyr_rad_s[i], live.acc_m_s2[i], dt > 0 ? dt : dt0);
    if (plotted) {
      const auto e = core::math::toEulerZyxDeg(m_live->q_ES());
      t.push_back(live.t_s[i]);
      euler.emplace_back(e.roll_deg, e.pitch_deg, e.yaw_deg);
      acc.push_back(live.acc_m_s2[i]);
      gyrDeg.push_back(live.gyr_rad_s[i] * core::math::kDegPerRad);
    }
  }
  m_liveQ = m_live->q_ES();
  m_accPlot->appendData(t, acc, 1.0, 15.0);
  m_gyrPlot->appendData(t, gyrDeg, 1.0, 15.0);
  m_oriPlot->appendData(t, euler, 1.0, 15.0);
  if (!m_ghostClock.isValid() || m_ghostClock.elapsed() > 200) {  // the 3D view at 5 Hz at most
    m_ghostClock.restart();
    m_view->setGhost(m_liveQ);
  }
}

}  // namespace gimballab::ui
