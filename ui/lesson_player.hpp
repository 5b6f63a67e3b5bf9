#pragma once
/// \file lesson_player.hpp
/// Teach mode: plays the lessons of resources/lessons (core/lessons/lesson.hpp) slide by slide,
/// with next / previous keys (Right, Page Down, Space / Left, Page Up), the slide's gimbal
/// setting on three large dials and its live experiment beside the text: the representations
/// of q_ES, the gimbal lock against the Euler singularity, what the accelerometer and the
/// gyroscope read, the drift of the filters on a simulated sensor with bias and noise sliders,
/// a Ferraris calibration with injected errors, and the 18 deg method against defined steps on
/// a gimbal with construction errors (core/lessons/lesson_experiments.hpp).
/// Under the slide's text the app's 3D gimbal stands at the slide's setting and follows the
/// dials; the experiments move it: the drift run replays its hand motion with each filter's
/// estimate as a ghost in its plot colour, the Ferraris run tours its poses and turns (the row
/// of the readings table beside it), the steps run draws the gimbal with its construction
/// errors (enlarged) beside the ideal sensor pose.
/// Presenter mode: full screen, larger text (font scale) and larger dials; F5 toggles it,
/// Ctrl+plus / Ctrl+minus scale the text.
#include <QWidget>
#include <map>
#include <vector>

#include "core/lessons/lesson.hpp"
#include "core/lessons/lesson_experiments.hpp"
#include "core/result.hpp"

class QCPItemStraightLine;
class QCustomPlot;
class QLabel;
class QListWidget;
class QPushButton;
class QSlider;
class QStackedWidget;
class QTableWidget;
class QTimer;
class QVBoxLayout;

namespace gimballab::widgets {
class DialControl;
class GimbalView3D;
}  // namespace gimballab::widgets

namespace gimballab::ui {

class LessonPlayer : public QWidget {
  Q_OBJECT
 public:
  explicit LessonPlayer(QWidget* parent = nullptr);

  /// The lessons to offer (in course order); opens the first.
  void setLessons(std::vector<core::lessons::Lesson> lessons);
  int lessonCount() const { return static_cast<int>(m_lessons.size()); }
  void openLesson(int index);
  int lessonIndex() const { return m_lesson; }
  int slideIndex() const { return m_slide; }
  int slideCount() const;
  const core::lessons::Slide* currentSlide() const;

  void next();
  void previous();

  /// Runs the current slide's experiment now with the sliders' values (the player also runs it
  /// shortly after a slide opens or a slider moves). Ok when the slide has none.
  core::Result<void> runExperiment();
  /// What the experiment shows now, as text (readouts, final errors, table rows).
  QString experimentText() const;

  void setPresenterMode(bool on);
  bool presenterMode() const { return m_presenter; }
  void setFontScale(double scale);
  double fontScale() const { return m_fontScale; }
  /// The current dials.
  core::gimbal::DialAngles dials() const;
  /// The 3D gimbal beside the slide.
  widgets::GimbalView3D* gimbalView() const { return m_view; }
  /// How the construction errors of the steps experiment are enlarged in the 3D view.
  static constexpr double kDrawnErrorScale = 10.0;
  /// Shows the next frame of the running experiment's motion (what its timer does): the drift
  /// run's next sample (looping), or the Ferraris run's next pose or turn. False when the slide
  /// has no motion.
  bool advanceMotion();
  /// The frame shown (drift: error sample; Ferraris: row of the readings table); -1 for none.
  int motionFrame() const { return m_motionFrame; }

 signals:
  void slideChanged(int lesson, int slide);

 protected:
  void keyPressEvent(QKeyEvent* e) override;
  void resizeEvent(QResizeEvent* e) override;

 private:
  void showSlide();
  void updatePose();
  void applyFonts();
  std::map<std::string, double> sliderParams() const;
  void buildSliders(const core::lessons::Experiment& x);
  core::Result<void> runExperimentNow();
  void fitLabels();
  void stopMotion();
  void showDriftFrame(std::size_t i);
  void showStepPose(int row);

  std::vector<core::lessons::Lesson> m_lessons;
  int m_lesson = -1;
  int m_slide = 0;
  bool m_presenter = false;
  double m_fontScale = 1.0;

  QListWidget* m_list;
  QLabel* m_lessonTitle;
  QLabel* m_slideTitle;
  QLabel* m_text;
  QLabel* m_counter;
  QPushButton* m_prev;
  QPushButton* m_next;
  QPushButton* m_presenterButton;
  widgets::DialControl* m_bearing;
  widgets::DialControl* m_outer;
  widgets::DialControl* m_inner;
  QWidget* m_dialBox;
  QStackedWidget* m_stack;
  QLabel* m_poseText;  // representations / lock / sensor view
  QWidget* m_sliderBox;
  QVBoxLayout* m_sliderLayout;
  std::vector<std::pair<std::string, QSlider*>> m_sliders;
  std::vector<QLabel*> m_sliderLabels;
  QCustomPlot* m_plot;  // drift
  QLabel* m_plotText;
  QTableWidget* m_table1;  // ferraris readings / steps table
  QTableWidget* m_table2;  // ferraris recovered
  QLabel* m_tableText;
  QTimer* m_runTimer;
  widgets::GimbalView3D* m_view;
  QLabel* m_viewText;
  QTimer* m_motionTimer;
  int m_motionFrame = -1;
  core::lessons::DriftRun m_drift;               // the drift run replayed in 3D
  std::vector<core::lessons::StepPose> m_poses;  // the Ferraris run's steps
  QCPItemStraightLine* m_cursor;
  QString m_experimentText;
};

}  // namespace gimballab::ui
