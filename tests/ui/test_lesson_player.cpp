// Teach mode: the lesson player steps through every slide of every shipped lesson with the
// keys and runs each experiment headless; presenter mode scales the text and the dials; the
// kiosk demo plays one simulated guided session to its results and report. With
// GIMBALLAB_SCREENSHOT_DIR set, two lessons are saved as PNG.
#include <QApplication>
#include <QDir>
#include <QSignalSpy>
#include <QTest>
#include <filesystem>
#include <set>

#include "core/lessons/lesson.hpp"
#include "test_paths.hpp"
#include "ui/lesson_kiosk.hpp"
#include "ui/lesson_player.hpp"
#include "ui/session_wizard.hpp"

namespace fs = std::filesystem;
namespace ls = gimballab::core::lessons;
using gimballab::ui::LessonPlayer;

class TestLessonPlayer : public QObject {
  Q_OBJECT

 private:
  static void shoot(QWidget* w, const QString& name) {
    const QByteArray dir = qgetenv("GIMBALLAB_SCREENSHOT_DIR");
    if (dir.isEmpty()) return;
    QVERIFY(w->grab().save(QDir(QString::fromUtf8(dir)).filePath(name)));
  }

 private slots:
  void everySlideOfEveryLessonPlays() {
    auto set = ls::loadLessons(gimballab::test::resources("lessons"));
    QVERIFY(set.errors.empty());
    QCOMPARE(set.lessons.size(), std::size_t{6});
    std::size_t slides = 0;
    for (const auto& l : set.lessons) slides += l.slides.size();
    LessonPlayer player;
    player.resize(1400, 900);
    player.setLessons(set.lessons);
    player.show();
    QVERIFY(QTest::qWaitForWindowExposed(&player));
    QCOMPARE(player.lessonIndex(), 0);
    std::size_t seen = 0;
    std::set<ls::ExperimentKind> ran;
    for (;;) {
      ++seen;
      const auto* s = player.currentSlide();
      QVERIFY(s);
      if (s->gimbal) {
        QCOMPARE(player.dials().outer_deg, s->gimbal->outer_deg);
        QCOMPARE(player.dials().inner_deg, s->gimbal->inner_deg);
      }
      if (s->experiment) {
        auto r = player.runExperiment();
        QVERIFY2(r.has_value(), r ? "" : r.error().message.c_str());
        QVERIFY2(!player.experimentText().isEmpty(), s->title.c_str());
        ran.insert(s->experiment->kind);
      }
      const int lesson = player.lessonIndex(), slide = player.slideIndex();
      QTest::keyClick(&player, Qt::Key_Right);
      if (player.lessonIndex() == lesson && player.slideIndex() == slide) break;  // the last slide
    }
    QCOMPARE(seen, slides);
    QCOMPARE(ran.size(), std::size_t{6});
    QCOMPARE(player.lessonIndex(), 5);
    // Back one slide with the key, and across a lesson boundary.
    QTest::keyClick(&player, Qt::Key_Left);
    QCOMPARE(player.slideIndex(), player.slideCount() - 2);
    player.openLesson(1);
    QTest::keyClick(&player, Qt::Key_PageUp);
    QCOMPARE(player.lessonIndex(), 0);
    QCOMPARE(player.slideIndex(), player.slideCount() - 1);
  }

  void experimentsShowWhatTheLessonsSay() {
    auto set = ls::loadLessons(gimballab::test::resources("lessons"));
    LessonPlayer player;
    player.resize(1400, 900);
    player.setLessons(set.lessons);
    player.show();
    QVERIFY(QTest::qWaitForWindowExposed(&player));
    // Gimbal lock lesson, first slide: outer 0 deg, locked.
    player.openLesson(1);
    QVERIFY(player.runExperiment().has_value());
    QVERIFY2(player.experimentText().contains(QStringLiteral("gimbal lock")), qPrintable(player.experimentText()));
    QTest::keyClick(&player, Qt::Key_Right);
    QTest::keyClick(&player, Qt::Key_Right);  // the Euler singularity slide: outer 90, pitch -90
    QVERIFY(player.runExperiment().has_value());
    QVERIFY2(player.experimentText().contains(QStringLiteral("Euler singularity")), qPrintable(player.experimentText()));
    QVERIFY(!player.experimentText().contains(QStringLiteral("gimbal lock:")));
    // Drift lesson: the gyro's error is the largest.
    player.openLesson(3);
    QVERIFY(player.runExperiment().has_value());
    QVERIFY2(player.experimentText().contains(QStringLiteral("gyro")), qPrintable(player.experimentText()));
    shoot(&player, QStringLiteral("lesson_drift.png"));
    player.openLesson(0);
    QVERIFY(player.runExperiment().has_value());
    QVERIFY(player.experimentText().contains(QStringLiteral("w 1.0000")));
    shoot(&player, QStringLiteral("lesson_frames.png"));
    player.openLesson(4);
    QTest::keyClick(&player, Qt::Key_Right);
    QTest::keyClick(&player, Qt::Key_Right);
    QTest::keyClick(&player, Qt::Key_Right);
    QVERIFY(player.runExperiment().has_value());
    QVERIFY(player.experimentText().contains(QStringLiteral("calibrated")));
    shoot(&player, QStringLiteral("lesson_ferraris.png"));
  }

  void presenterModeScalesTextAndDials() {
    auto set = ls::loadLessons(gimballab::test::resources("lessons"));
    LessonPlayer player;
    player.setLessons(set.lessons);
    player.show();
    const double before = player.font().pointSizeF();
    QTest::keyClick(&player, Qt::Key_F5);
    QVERIFY(player.presenterMode());
    QVERIFY(player.window()->isFullScreen());
    QVERIFY(player.fontScale() >= 1.6);
    player.setFontScale(2.5);
    QCOMPARE(player.fontScale(), 2.5);
    QTest::keyClick(&player, Qt::Key_Escape);
    QVERIFY(!player.presenterMode());
    QCOMPARE(player.fontScale(), 1.0);
    QCOMPARE(player.font().pointSizeF(), before);
  }

  void kioskDemoCompletesOneLoop() {
    const fs::path dir = gimballab::test::tempPath("kiosk", "out");
    fs::remove_all(dir);
    gimballab::ui::KioskOptions o;
    o.speed = 40.0;
    o.pause_ms = 0;
    o.loops = 1;
    o.out_dir = QString::fromStdString(dir.string());
    gimballab::ui::KioskDemo kiosk(o);
    kiosk.resize(1280, 800);
    kiosk.show();
    QSignalSpy done(&kiosk, &gimballab::ui::KioskDemo::allDone);
    QSignalSpy loop(&kiosk, &gimballab::ui::KioskDemo::loopFinished);
    kiosk.start();
    QVERIFY(done.wait(120000));
    QCOMPARE(loop.count(), 1);
    QVERIFY2(loop.at(0).at(1).toBool(), qPrintable(kiosk.banner()));
    QCOMPARE(kiosk.loopsDone(), 1);
    QVERIFY(fs::exists(kiosk.lastReport().toStdString()));
    QVERIFY(kiosk.lastReportPages() >= 3);
    QVERIFY(kiosk.banner().contains(QStringLiteral("report")));
    QVERIFY(kiosk.wizard()->calibrationResult() != nullptr);
    shoot(&kiosk, QStringLiteral("kiosk_results.png"));
    fs::remove_all(dir);
  }
};

int main(int argc, char** argv) {
  QApplication app(argc, argv);
  TestLessonPlayer t;
  return QTest::qExec(&t, argc, argv);
}

#include "test_lesson_player.moc"
