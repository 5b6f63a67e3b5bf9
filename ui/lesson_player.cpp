#include "ui/lesson_player.hpp"

#include <qcustomplot.h>
#include <QApplication>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QKeyEvent>
#include <QLabel>
#include <QListWidget>
#include <QPushButton>
#include <QShortcut>
#include <QSlider>
#include <QSplitter>
#include <QStackedWidget>
#include <QTableWidget>
#include <QTextDocumentFragment>
#include <QTimer>
#include <QVBoxLayout>
#include <algorithm>
#include <cmath>
#include <optional>
#include <set>

#include "core/lessons/lesson_experiments.hpp"
#include "core/result_table.hpp"
#include "ui/result_table_view.hpp"
#include "widgets/dial_control.hpp"
#include "widgets/gimbal_view_3d.hpp"

namespace gimballab::ui {

namespace ls = core::lessons;
namespace gb = core::gimbal;

namespace {

QString fmt(double v, int d) { return QString::fromStdString(core::formatFixed(v, d)); }

QString paragraphs(const std::string& text) {
  QString html;
  for (const auto& p :
       QString::fromStdString(text).split(QStringLiteral("\n\n"), Qt::SkipEmptyParts))
    html += QStringLiteral("<p>%1</p>")
                .arg(p.toHtmlEscaped().replace(QLatin1Char('\n'), QStringLiteral("<br>")));
  return html;
}

const QColor kFilterColours[] = {QColor(214, 39, 40), QColor(31, 119, 180), QColor(44, 160, 44),
                                 QColor(148, 103, 189), QColor(255, 127, 14)};

/// The drift replay: 10 Hz error samples shown every 50 ms (twice real time).
constexpr int kDriftFrameMs = 50;
/// The Ferraris tour: each pose or turn stays this long.
constexpr int kPoseFrameMs = 1600;

/// `q_est` with its heading error against `q_true` taken out (the rotation about the vertical),
/// so that a ghost shows the inclination error the plot shows.
core::math::Quat withoutHeadingError(const core::math::Quat& q_est,
                                     const core::math::Quat& q_true) {
  const core::math::Quat err = q_est * q_true.conjugate();
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  const core::math::Quat tilt = core::math::Quat::FromTwoVectors(z, err * z);
  return (tilt * q_true).normalized();
}

}  // namespace

LessonPlayer::LessonPlayer(QWidget* parent) : QWidget(parent) {
  setFocusPolicy(Qt::StrongFocus);
  m_list = new QListWidget(this);
  m_list->setMaximumWidth(260);
  m_list->setWordWrap(true);
  m_list->setHorizontalScrollBarPolicy(Qt::ScrollBarAlwaysOff);
  connect(m_list, &QListWidget::currentRowChanged, this, [this](int row) {
    if (row >= 0 && row != m_lesson) openLesson(row);
  });

  m_lessonTitle = new QLabel(this);
  m_slideTitle = new QLabel(this);
  m_slideTitle->setWordWrap(true);
  m_text = new QLabel(this);
  m_text->setWordWrap(true);
  m_text->setTextFormat(Qt::RichText);
  m_text->setAlignment(Qt::AlignTop | Qt::AlignLeft);
  m_counter = new QLabel(this);
  m_prev = new QPushButton(tr("← Previous"), this);
  m_next = new QPushButton(tr("Next →"), this);
  m_presenterButton = new QPushButton(tr("Presenter mode (F5)"), this);
  m_presenterButton->setCheckable(true);
  for (auto* b : {m_prev, m_next, m_presenterButton}) b->setFocusPolicy(Qt::NoFocus);
  connect(m_prev, &QPushButton::clicked, this, &LessonPlayer::previous);
  connect(m_next, &QPushButton::clicked, this, &LessonPlayer::next);
  connect(m_presenterButton, &QPushButton::toggled, this, &LessonPlayer::setPresenterMode);
  auto* bigger = new QShortcut(QKeySequence::ZoomIn, this);
  connect(bigger, &QShortcut::activated, this, [this] { setFontScale(m_fontScale * 1.15); });
  auto* smaller = new QShortcut(QKeySequence::ZoomOut, this);
  connect(smaller, &QShortcut::activated, this, [this] { setFontScale(m_fontScale / 1.15); });

  m_bearing = new widgets::DialControl(tr("Bearing"), this);
  m_outer = new widgets::DialControl(tr("Outer"), this);
  m_inner = new widgets::DialControl(tr("Inner"), this);
  m_dialBox = new QWidget(this);
  auto* dl = new QHBoxLayout(m_dialBox);
  dl->setContentsMargins(0, 0, 0, 0);
  for (auto* d : {m_bearing, m_outer, m_inner}) {
    dl->addWidget(d);
    connect(d, &widgets::DialControl::valueChanged, this, [this] { updatePose(); });
  }

  m_view = new widgets::GimbalView3D(this);
  m_view->setMinimumHeight(240);
  m_viewText = new QLabel(this);
  m_viewText->setWordWrap(true);
  m_motionTimer = new QTimer(this);
  connect(m_motionTimer, &QTimer::timeout, this, [this] { advanceMotion(); });

  // Experiment panels: 0 none, 1 pose readouts, 2 drift plot, 3 tables.
  m_stack = new QStackedWidget(this);
  m_stack->addWidget(new QWidget(this));
  m_poseText = new QLabel(this);
  m_poseText->setTextFormat(Qt::RichText);
  m_poseText->setWordWrap(true);
  m_poseText->setAlignment(Qt::AlignTop | Qt::AlignLeft);
  m_poseText->setTextInteractionFlags(Qt::TextSelectableByMouse);
  m_stack->addWidget(m_poseText);
  auto* driftPage = new QWidget(this);
  auto* dpl = new QVBoxLayout(driftPage);
  dpl->setContentsMargins(0, 0, 0, 0);
  m_plot = new QCustomPlot(driftPage);
  m_plot->setMinimumHeight(260);
  m_plot->xAxis->setLabel(tr("time (s)"));
  m_plot->yAxis->setLabel(tr("inclination error (°)"));
  m_plot->legend->setVisible(true);
  m_plot->axisRect()->insetLayout()->setInsetAlignment(0, Qt::AlignTop | Qt::AlignLeft);
  m_cursor = new QCPItemStraightLine(m_plot);
  m_cursor->setPen(QPen(QColor(120, 120, 120), 1.0, Qt::DashLine));
  m_cursor->setVisible(false);
  m_plotText = new QLabel(driftPage);
  m_plotText->setWordWrap(true);
  dpl->addWidget(m_plot, 1);
  dpl->addWidget(m_plotText);
  m_stack->addWidget(driftPage);
  auto* tablePage = new QWidget(this);
  auto* tpl = new QVBoxLayout(tablePage);
  tpl->setContentsMargins(0, 0, 0, 0);
  m_table1 = new QTableWidget(tablePage);
  m_table2 = new QTableWidget(tablePage);
  m_tableText = new QLabel(tablePage);
  m_tableText->setWordWrap(true);
  tpl->addWidget(m_table1, 3);
  tpl->addWidget(m_table2, 2);
  tpl->addWidget(m_tableText);
  m_table1->setSelectionBehavior(QAbstractItemView::SelectRows);
  m_table1->setSelectionMode(QAbstractItemView::SingleSelection);
  connect(m_table1, &QTableWidget::cellClicked, this, [this](int row, int) {
    if (m_poses.empty()) return;
    m_motionTimer->stop();  // the pupil picked a step: the tour stops there
    showStepPose(row);
  });
  m_stack->addWidget(tablePage);

  m_sliderBox = new QGroupBox(tr("Experiment settings"), this);
  m_sliderLayout = new QVBoxLayout(m_sliderBox);

  m_runTimer = new QTimer(this);
  m_runTimer->setSingleShot(true);
  m_runTimer->setInterval(250);
  connect(m_runTimer, &QTimer::timeout, this, [this] { runExperiment(); });

  auto* textSide = new QWidget(this);
  auto* tl = new QVBoxLayout(textSide);
  tl->addWidget(m_lessonTitle);
  tl->addWidget(m_slideTitle);
  tl->addWidget(m_text);
  tl->addWidget(m_view, 1);
  tl->addWidget(m_viewText);
  auto* expSide = new QWidget(this);
  auto* el = new QVBoxLayout(expSide);
  el->addWidget(m_dialBox);
  el->addWidget(m_sliderBox);
  el->addWidget(m_stack, 1);
  auto* split = new QSplitter(Qt::Horizontal, this);
  split->addWidget(textSide);
  split->addWidget(expSide);
  split->setStretchFactor(0, 2);
  split->setStretchFactor(1, 3);
  auto* nav = new QHBoxLayout;
  nav->addWidget(m_presenterButton);
  nav->addStretch(1);
  nav->addWidget(m_prev);
  nav->addWidget(m_counter);
  nav->addWidget(m_next);
  auto* main = new QVBoxLayout;
  main->addWidget(split, 1);
  main->addLayout(nav);
  auto* layout = new QHBoxLayout(this);
  layout->addWidget(m_list);
  layout->addLayout(main, 1);
  applyFonts();
}

void LessonPlayer::setLessons(std::vector<ls::Lesson> lessons) {
  m_lessons = std::move(lessons);
  m_list->blockSignals(true);
  m_list->clear();
  for (const auto& l : m_lessons) {
    auto* item = new QListWidgetItem(QString::fromStdString(l.title), m_list);
    item->setToolTip(QString::fromStdString(l.summary));
  }
  m_list->blockSignals(false);
  m_lesson = -1;
  if (!m_lessons.empty()) openLesson(0);
}

void LessonPlayer::openLesson(int index) {
  if (index < 0 || index >= lessonCount()) return;
  m_lesson = index;
  m_slide = 0;
  m_list->blockSignals(true);
  m_list->setCurrentRow(index);
  m_list->blockSignals(false);
  showSlide();
}

int LessonPlayer::slideCount() const {
  return m_lesson >= 0
             ? static_cast<int>(m_lessons[static_cast<std::size_t>(m_lesson)].slides.size())
             : 0;
}

const ls::Slide* LessonPlayer::currentSlide() const {
  if (m_lesson < 0 || m_slide >= slideCount()) return nullptr;
  return &m_lessons[static_cast<std::size_t>(m_lesson)].slides[static_cast<std::size_t>(m_slide)];
}

void LessonPlayer::next() {
  if (m_slide + 1 < slideCount()) {
    ++m_slide;
    showSlide();
  } else if (m_lesson + 1 < lessonCount()) {
    openLesson(m_lesson + 1);
  }
}

void LessonPlayer::previous() {
  if (m_slide > 0) {
    --m_slide;
    showSlide();
  } else if (m_lesson > 0) {
    openLesson(m_lesson - 1);
    m_slide = std::max(0, slideCount() - 1);
    showSlide();
  }
}

void LessonPlayer::keyPressEvent(QKeyEvent* e) {
  switch (e->key()) {
    case Qt::Key_Right:
    case Qt::Key_PageDown:
    case Qt::Key_Space:
      next();
      return;
    case Qt::Key_Left:
    case Qt::Key_PageUp:
    case Qt::Key_Backspace:
      previous();
      return;
    case Qt::Key_F5:
      setPresenterMode(!m_presenter);
      return;
    case Qt::Key_Escape:
      if (m_presenter) {
        setPresenterMode(false);
        return;
      }
      break;
    default:
      break;
  }
  QWidget::keyPressEvent(e);
}

void LessonPlayer::showSlide() {
  const ls::Slide* s = currentSlide();
  if (!s) return;
  const auto& l = m_lessons[static_cast<std::size_t>(m_lesson)];
  m_lessonTitle->setText(QString::fromStdString(l.title));
  m_slideTitle->setText(QString::fromStdString(s->title));
  m_text->setText(paragraphs(s->text));
  m_counter->setText(QStringLiteral("%1 / %2").arg(m_slide + 1).arg(slideCount()));
  m_prev->setEnabled(m_slide > 0 || m_lesson > 0);
  m_next->setEnabled(m_slide + 1 < slideCount() || m_lesson + 1 < lessonCount());
  if (s->gimbal) {
    for (auto [d, v] :
         {std::pair{m_bearing, s->gimbal->bearing_deg}, std::pair{m_outer, s->gimbal->outer_deg},
          std::pair{m_inner, s->gimbal->inner_deg}}) {
      d->blockSignals(true);
      d->setValue(v);
      d->blockSignals(false);
    }
  }
  stopMotion();
  const auto kind = s->experiment ? std::optional(s->experiment->kind) : std::nullopt;
  m_view->setModel(gb::GimbalModel());
  m_view->setGhost(std::nullopt);
  m_view->setShowJointAxes(kind == ls::ExperimentKind::GimbalLock ||
                           kind == ls::ExperimentKind::SensorView);
  m_view->setDials(dials());
  m_viewText->setText(kind == ls::ExperimentKind::GimbalLock
                          ? tr("The joint axes are drawn as lines: red when two of them are "
                               "parallel (gimbal lock).")
                          : QString());
  const bool pose = s->experiment && (s->experiment->kind == ls::ExperimentKind::Representations ||
                                      s->experiment->kind == ls::ExperimentKind::GimbalLock ||
                                      s->experiment->kind == ls::ExperimentKind::SensorView);
  m_dialBox->setVisible(s->gimbal.has_value() || pose);
  m_experimentText.clear();
  if (!s->experiment) {
    m_stack->setCurrentIndex(0);
    m_sliderBox->setVisible(false);
  } else {
    buildSliders(*s->experiment);
    m_sliderBox->setVisible(!m_sliders.empty());
    m_stack->setCurrentIndex(pose ? 1 : (s->experiment->kind == ls::ExperimentKind::Drift ? 2 : 3));
    if (pose)
      updatePose();
    else
      m_runTimer->start();
  }
  fitLabels();
  emit slideChanged(m_lesson, m_slide);
}

void LessonPlayer::buildSliders(const ls::Experiment& x) {
  for (auto* w : m_sliderBox->findChildren<QWidget*>(QString(), Qt::FindDirectChildrenOnly))
    delete w;
  m_sliders.clear();
  m_sliderLabels.clear();
  for (const auto& spec : ls::experimentParams(x.kind)) {
    auto* label = new QLabel(m_sliderBox);
    auto* slider = new QSlider(Qt::Horizontal, m_sliderBox);
    slider->setRange(0, 1000);
    slider->setFocusPolicy(Qt::NoFocus);
    const double v = x.params.count(spec.name) ? x.params.at(spec.name) : spec.def;
    slider->setValue(
        static_cast<int>(std::lround(1000.0 * (v - spec.min) / (spec.max - spec.min))));
    auto update = [label, slider, spec] {
      const double val = spec.min + (spec.max - spec.min) * slider->value() / 1000.0;
      label->setText(QStringLiteral("%1: %2 %3")
                         .arg(QString::fromStdString(spec.title),
                              fmt(val, spec.max - spec.min >= 50 ? 0 : 2),
                              QString::fromStdString(spec.unit)));
    };
    update();
    connect(slider, &QSlider::valueChanged, this, [this, update] {
      update();
      m_runTimer->start();
    });
    m_sliderLayout->addWidget(label);
    m_sliderLayout->addWidget(slider);
    // Children made while the box is up stay hidden unless shown (the next slide's sliders).
    label->show();
    slider->show();
    m_sliders.emplace_back(spec.name, slider);
    m_sliderLabels.push_back(label);
  }
  applyFonts();
}

std::map<std::string, double> LessonPlayer::sliderParams() const {
  std::map<std::string, double> p;
  const ls::Slide* s = currentSlide();
  if (!s || !s->experiment) return p;
  for (const auto& spec : ls::experimentParams(s->experiment->kind))
    for (const auto& [name, slider] : m_sliders)
      if (name == spec.name) p[name] = spec.min + (spec.max - spec.min) * slider->value() / 1000.0;
  if (p.count("repetitions")) p["repetitions"] = std::round(p["repetitions"]);
  return p;
}

gb::DialAngles LessonPlayer::dials() const {
  return {m_bearing->value(), m_outer->value(), m_inner->value()};
}

void LessonPlayer::updatePose() {
  const auto d = dials();
  m_view->setDials(d);
  const ls::Slide* s = currentSlide();
  if (!s || !s->experiment) return;
  const auto r = ls::poseReadout(d);
  const auto kind = s->experiment->kind;
  QString h;
  const auto& q = r.q_ES.w() < 0 ? core::math::Quat(-r.q_ES.coeffs()) : r.q_ES;
  auto table = [](const QString& head, const QString& body) {
    return QStringLiteral("<h3>%1</h3>%2").arg(head, body);
  };
  if (kind == ls::ExperimentKind::Representations) {
    h += table(tr("Quaternion q_ES"),
               QStringLiteral("<p><tt>w %1 &nbsp; x %2 &nbsp; y %3 &nbsp; z %4</tt></p>")
                   .arg(fmt(q.w(), 4), fmt(q.x(), 4), fmt(q.y(), 4), fmt(q.z(), 4)));
    QString m = QStringLiteral("<table cellspacing='6'>");
    for (int i = 0; i < 3; ++i) {
      m += QStringLiteral("<tr>");
      for (int k = 0; k < 3; ++k)
        m += QStringLiteral("<td align='right'><tt>%1</tt></td>").arg(fmt(r.R_ES(i, k), 3));
      m += QStringLiteral("</tr>");
    }
    h += table(tr("Rotation matrix R_ES (columns: X_S, Y_S, Z_S in E)"),
               m + QStringLiteral("</table>"));
    h += table(
        tr("Euler ZYX"),
        QStringLiteral("<p><tt>yaw %1° &nbsp; pitch %2° &nbsp; roll %3°</tt></p>")
            .arg(fmt(r.euler.yaw_deg, 1), fmt(r.euler.pitch_deg, 1), fmt(r.euler.roll_deg, 1)));
  } else if (kind == ls::ExperimentKind::GimbalLock) {
    const bool locked = r.lock_margin_deg < 1.0, singular = r.euler_margin_deg < 1.0;
    h += table(tr("Gimbal (mechanism)"),
               tr("<p>Angle between the inner and the bearing axes: <b>%1°</b>%2</p>")
                   .arg(fmt(r.lock_margin_deg, 1),
                        locked ? tr(" — <span style='color:#c62828'>gimbal lock: bearing and inner "
                                    "turn about the same axis</span>")
                               : QString()));
    h += table(tr("Euler angles (numbers)"),
               tr("<p>pitch %1°, distance from the singularity: <b>%2°</b>%3</p><p><tt>yaw %4° "
                  "&nbsp; roll %5°</tt></p>")
                   .arg(fmt(r.euler.pitch_deg, 1), fmt(r.euler_margin_deg, 1),
                        singular ? tr(" — <span style='color:#c62828'>Euler singularity: only yaw "
                                      "- roll is defined</span>")
                                 : QString(),
                        fmt(r.euler.yaw_deg, 1), fmt(r.euler.roll_deg, 1)));
  } else {
    h +=
        table(tr("Accelerometer at rest (m/s²)"),
              QStringLiteral("<p><tt>x %1 &nbsp; y %2 &nbsp; z %3</tt></p>")
                      .arg(fmt(r.acc_m_s2.x(), 2), fmt(r.acc_m_s2.y(), 2), fmt(r.acc_m_s2.z(), 2)) +
                  tr("<p>tilt of Z_S from the vertical: %1°, axis up: %2. The heading (bearing) "
                     "does not change "
                     "these numbers.</p>")
                      .arg(fmt(r.tilt_deg, 1), QString::fromStdString(r.up)));
    QString g;
    for (auto [joint, name] :
         {std::pair{gb::Joint::Bearing, tr("bearing")}, std::pair{gb::Joint::Outer, tr("outer")},
          std::pair{gb::Joint::Inner, tr("inner")}}) {
      const auto w = ls::gyroReading(d, joint, 30.0);
      g += tr("<p>%1 turning at 30°/s: <tt>x %2 &nbsp; y %3 &nbsp; z %4</tt> °/s</p>")
               .arg(name, fmt(w.x(), 1), fmt(w.y(), 1), fmt(w.z(), 1));
    }
    h += table(tr("Gyroscope while one joint turns"), g);
  }
  m_poseText->setText(h);
  m_experimentText = QTextDocumentFragment::fromHtml(h).toPlainText();
}

core::Result<void> LessonPlayer::runExperiment() {
  auto r = runExperimentNow();
  fitLabels();
  return r;
}

core::Result<void> LessonPlayer::runExperimentNow() {
  m_runTimer->stop();
  const ls::Slide* s = currentSlide();
  if (!s || !s->experiment) return {};
  const auto params = sliderParams();
  switch (s->experiment->kind) {
    case ls::ExperimentKind::Representations:
    case ls::ExperimentKind::GimbalLock:
    case ls::ExperimentKind::SensorView:
      updatePose();
      return {};
    case ls::ExperimentKind::Drift: {
      QApplication::setOverrideCursor(Qt::WaitCursor);
      auto run = ls::runDrift(params);
      QApplication::restoreOverrideCursor();
      if (!run) {
        m_plotText->setText(QString::fromStdString(run.error().message));
        return std::unexpected(run.error());
      }
      m_plot->clearGraphs();
      QVector<double> t(run->t_s.begin(), run->t_s.end());
      double ymax = 1.0;
      QStringList finals;
      for (std::size_t k = 0; k < run->filters.size(); ++k) {
        const auto& name = run->filters[k];
        const auto& e = run->error_deg.at(name);
        auto* g = m_plot->addGraph();
        QPen pen(kFilterColours[k % 5]);
        pen.setWidthF(2.0);
        g->setPen(pen);
        g->setName(QString::fromStdString(name));
        g->setData(t, QVector<double>(e.begin(), e.end()), true);
        for (double v : e) ymax = std::max(ymax, v);
        finals << QStringLiteral("%1 %2°").arg(QString::fromStdString(name),
                                               fmt(run->final_deg.at(name), 2));
      }
      m_plot->xAxis->setRange(0, t.isEmpty() ? 1.0 : t.back());
      m_plot->yAxis->setRange(0, ymax * 1.1);
      m_experimentText =
          tr("Inclination error at the end: %1").arg(finals.join(QStringLiteral(", ")));
      m_plotText->setText(m_experimentText);
      m_drift = std::move(*run);
      m_viewText->setText(tr(
          "Replayed at twice real time (the dashed line in the plot); the ghosts are the filters' "
          "estimates in their plot colours, heading error left out as in the plot."));
      m_motionFrame = -1;
      advanceMotion();
      m_plot->replot();
      m_motionTimer->start(kDriftFrameMs);
      return {};
    }
    case ls::ExperimentKind::Ferraris: {
      QApplication::setOverrideCursor(Qt::WaitCursor);
      auto run = ls::runFerraris(params);
      QApplication::restoreOverrideCursor();
      if (!run) {
        m_tableText->setText(QString::fromStdString(run.error().message));
        return std::unexpected(run.error());
      }
      showResultTable(m_table1, run->readings);
      showResultTable(m_table2, run->recovered);
      m_table2->setVisible(true);
      m_poses = run->poses;
      m_viewText->setText(
          tr("The gimbal tours the session's poses and turns with the table; click a row to stop "
             "there."));
      m_motionFrame = -1;
      advanceMotion();
      m_motionTimer->start(kPoseFrameMs);
      m_experimentText =
          QString::fromStdString(core::plainText(run->readings) + core::plainText(run->recovered));
      m_tableText->setText(
          QString::fromStdString(run->readings.notesText() + run->recovered.notesText()).trimmed());
      return {};
    }
    case ls::ExperimentKind::Steps: {
      QApplication::setOverrideCursor(Qt::WaitCursor);
      auto run = ls::runSteps(params);
      QApplication::restoreOverrideCursor();
      if (!run) {
        m_tableText->setText(QString::fromStdString(run.error().message));
        return std::unexpected(run.error());
      }
      showResultTable(m_table1, run->table);
      m_table2->setVisible(false);
      {
        // The gimbal with the run's construction errors, enlarged to be seen, and a ghost where
        // the ideal gimbal would hold the sensor.
        const gb::GimbalModel drawn(ls::scaledErrors(run->gimbal, kDrawnErrorScale));
        m_view->setModel(drawn);
        const bool errors = params.count("gimbal_error") && params.at("gimbal_error") > 0.0;
        m_view->setGhost(errors ? std::optional(gb::GimbalModel().q_ES(dials())) : std::nullopt);
        m_viewText->setText(
            errors ? tr("The gimbal with its construction errors drawn %1x enlarged; the ghost is "
                        "where an ideal gimbal holds the sensor at the same dials.")
                         .arg(kDrawnErrorScale)
                   : tr("An ideal gimbal: the sensor is where the dials say."));
      }
      m_experimentText = QString::fromStdString(core::plainText(run->table));
      m_tableText->setText(QString::fromStdString(run->table.notesText()).trimmed());
      return {};
    }
  }
  return {};
}

QString LessonPlayer::experimentText() const { return m_experimentText; }

void LessonPlayer::resizeEvent(QResizeEvent* e) {
  QWidget::resizeEvent(e);
  fitLabels();
}

void LessonPlayer::fitLabels() {
  // Word-wrapped labels under a stretching view or table get squeezed below their text's height
  // by the layout: each keeps the height its text needs at its width (none when empty).
  for (QLabel* l : {m_viewText, m_plotText, m_tableText}) {
    l->setVisible(!l->text().isEmpty());
    l->setMinimumHeight(l->text().isEmpty() ? 0 : l->heightForWidth(std::max(200, l->width())));
  }
}

void LessonPlayer::stopMotion() {
  m_motionTimer->stop();
  m_motionFrame = -1;
  m_drift = {};
  m_poses.clear();
  m_cursor->setVisible(false);
  m_view->setGhosts({});
  m_view->setRotationArrow(std::nullopt);
  m_view->setHighlight(std::nullopt);
}

bool LessonPlayer::advanceMotion() {
  if (!m_drift.dials.empty()) {
    const std::size_t n = m_drift.dials.size();
    m_motionFrame = m_motionFrame + 1 >= static_cast<int>(n) ? 0 : m_motionFrame + 1;
    showDriftFrame(static_cast<std::size_t>(m_motionFrame));
    return true;
  }
  if (!m_poses.empty()) {
    m_motionFrame = m_motionFrame + 1 >= static_cast<int>(m_poses.size()) ? 0 : m_motionFrame + 1;
    showStepPose(m_motionFrame);
    return true;
  }
  return false;
}

void LessonPlayer::showDriftFrame(std::size_t i) {
  if (i >= m_drift.dials.size()) return;
  m_view->setDials(m_drift.dials[i]);
  std::vector<widgets::GhostPose> ghosts;
  for (std::size_t k = 0; k < m_drift.filters.size(); ++k) {
    const auto it = m_drift.q_ES.find(m_drift.filters[k]);
    if (it == m_drift.q_ES.end() || i >= it->second.size() || i >= m_drift.true_q_ES.size())
      continue;
    const QColor c = kFilterColours[k % 5];
    ghosts.push_back({withoutHeadingError(it->second[i], m_drift.true_q_ES[i]), c.redF(),
                      c.greenF(), c.blueF()});
  }
  m_view->setGhosts(ghosts);
  if (i < m_drift.t_s.size()) {
    m_cursor->point1->setCoords(m_drift.t_s[i], 0.0);
    m_cursor->point2->setCoords(m_drift.t_s[i], 1.0);
    m_cursor->setVisible(true);
  }
  m_plot->replot(QCustomPlot::rpQueuedReplot);
}

void LessonPlayer::showStepPose(int row) {
  if (row < 0 || row >= static_cast<int>(m_poses.size())) return;
  m_motionFrame = row;
  const auto& p = m_poses[static_cast<std::size_t>(row)];
  for (auto [d, v] :
       {std::pair{m_bearing, p.dials.bearing_deg}, std::pair{m_outer, p.dials.outer_deg},
        std::pair{m_inner, p.dials.inner_deg}}) {
    d->blockSignals(true);
    d->setValue(v);
    d->blockSignals(false);
  }
  m_view->setDials(p.dials);
  m_view->setHighlight(p.joint);
  m_view->setRotationArrow(p.joint, p.angle_deg);
  m_table1->blockSignals(true);
  m_table1->selectRow(row);
  m_table1->blockSignals(false);
}

void LessonPlayer::setPresenterMode(bool on) {
  m_presenter = on;
  m_presenterButton->blockSignals(true);
  m_presenterButton->setChecked(on);
  m_presenterButton->blockSignals(false);
  m_list->setVisible(!on);
  if (QWidget* w = window()) {
    if (on)
      w->showFullScreen();
    else if (w->isFullScreen())
      w->showNormal();
  }
  if (on && m_fontScale < 1.6) m_fontScale = 1.6;
  if (!on) m_fontScale = 1.0;
  applyFonts();
}

void LessonPlayer::setFontScale(double scale) {
  m_fontScale = std::clamp(scale, 0.6, 4.0);
  applyFonts();
}

void LessonPlayer::applyFonts() {
  const double base =
      QApplication::font().pointSizeF() > 0 ? QApplication::font().pointSizeF() : 10.0;
  auto set = [&](QWidget* w, double factor, bool bold = false) {
    QFont f = w->font();
    f.setPointSizeF(base * factor * m_fontScale);
    f.setBold(bold);
    w->setFont(f);
  };
  set(m_lessonTitle, 1.1);
  set(m_slideTitle, 1.8, true);
  set(m_text, 1.3);
  set(m_poseText, 1.15);
  set(m_plotText, 1.1);
  set(m_tableText, 1.0);
  set(m_counter, 1.1);
  for (auto* l : m_sliderLabels) set(l, 1.0);
  const int dial =
      static_cast<int>(120 * (m_presenter ? 1.8 : 1.0) * std::max(1.0, m_fontScale / 1.6));
  for (auto* d : {m_bearing, m_outer, m_inner}) d->setMinimumSize(dial, dial + 40);
  QFont pf = m_plot->font();
  pf.setPointSizeF(base * m_fontScale);
  m_plot->xAxis->setLabelFont(pf);
  m_plot->yAxis->setLabelFont(pf);
  m_plot->xAxis->setTickLabelFont(pf);
  m_plot->yAxis->setTickLabelFont(pf);
  m_plot->legend->setFont(pf);
  fitLabels();
}

}  // namespace gimballab::ui
