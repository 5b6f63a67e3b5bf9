// Teach mode: the lesson player steps through every slide of every shipped lesson with the
// keys and runs each experiment headless; the 3D gimbal beside a slide stands at its dials,
// follows the dial controls and is moved by the experiments (drift replay with the filters'
// ghosts, the Ferraris tour of poses and turns); presenter mode scales the text and the dials;
// the kiosk demo plays one simulated guided session to its results and then shows its report
// page by page. With GIMBALLAB_SCREENSHOT_DIR set, lessons, the kiosk's results and two spreads
// of its report are saved as PNG.
#include <QApplication>
#include <QDir>
#include <QImage>
#include <QSignalSpy>
#include <QTableWidget>
#include <QTest>
#include <QTimer>
#include <filesystem>
#include <set>
#include <tuple>

#include "core/lessons/lesson.hpp"
#include "test_paths.hpp"
#include "ui/lesson_kiosk.hpp"
#include "ui/lesson_player.hpp"
#include "ui/session_wizard.hpp"
#include "widgets/dial_control.hpp"
#include "widgets/gimbal_view_3d.hpp"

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
  static void saveImage(const QImage& img, const QString& name) {
    const QByteArray dir = qgetenv("GIMBALLAB_SCREENSHOT_DIR");
    if (!dir.isEmpty()) QVERIFY(img.save(QDir(QString::fromUtf8(dir)).filePath(name)));
  }
  /// Share of the pixels that are ink on paper (clearly darker than white).
  static double inkFraction(const QImage& img) {
    const QImage g = img.convertToFormat(QImage::Format_Grayscale8);
    std::size_t ink = 0;
    for (int y = 0; y < g.height(); ++y) {
      const uchar* row = g.constScanLine(y);
      for (int x = 0; x < g.width(); ++x) ink += row[x] < 200 ? 1 : 0;
    }
    return g.isNull() ? 0.0
                      : static_cast<double>(ink) / (static_cast<double>(g.width()) * g.height());
  }
  static double whiteFraction(const QImage& img) {
    const QImage g = img.convertToFormat(QImage::Format_Grayscale8);
    std::size_t white = 0;
    for (int y = 0; y < g.height(); ++y) {
      const uchar* row = g.constScanLine(y);
      for (int x = 0; x < g.width(); ++x) white += row[x] > 245 ? 1 : 0;
    }
    return g.isNull() ? 0.0
                      : static_cast<double>(white) / (static_cast<double>(g.width()) * g.height());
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
        QCOMPARE(player.gimbalView()->dials(), *s->gimbal);  // the 3D gimbal at the slide's setting
      }
      QVERIFY(player.gimbalView()->isVisible());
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
    QVERIFY2(player.experimentText().contains(QStringLiteral("gimbal lock")),
             qPrintable(player.experimentText()));
    shoot(&player, QStringLiteral("lesson_gimbal_lock.png"));
    QTest::keyClick(&player, Qt::Key_Right);
    QTest::keyClick(&player, Qt::Key_Right);  // the Euler singularity slide: outer 90, pitch -90
    QVERIFY(player.runExperiment().has_value());
    QVERIFY2(player.experimentText().contains(QStringLiteral("Euler singularity")),
             qPrintable(player.experimentText()));
    QVERIFY(!player.experimentText().contains(QStringLiteral("gimbal lock:")));
    // Drift lesson: the gyro's error is the largest.
    player.openLesson(3);
    QVERIFY(player.runExperiment().has_value());
    QVERIFY2(player.experimentText().contains(QStringLiteral("gyro")),
             qPrintable(player.experimentText()));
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
    // The steps lesson's last slide: a gimbal with construction errors beside the ideal pose.
    player.openLesson(5);
    QTest::keyClick(&player, Qt::Key_Right);
    QTest::keyClick(&player, Qt::Key_Right);
    QVERIFY(player.runExperiment().has_value());
    QVERIFY(player.experimentText().contains(QStringLiteral("construction errors")));
    shoot(&player, QStringLiteral("lesson_steps.png"));
  }

  void theGimbalFollowsTheDialsAndTheExperiments() {
    namespace gb = gimballab::core::gimbal;
    auto set = ls::loadLessons(gimballab::test::resources("lessons"));
    LessonPlayer player;
    player.resize(1400, 900);
    player.setLessons(set.lessons);
    player.show();
    QVERIFY(QTest::qWaitForWindowExposed(&player));
    // Gimbal lock lesson: the view stands at outer 0; turning the outer dial turns it.
    player.openLesson(1);
    QCOMPARE(player.gimbalView()->dials(), (gb::DialAngles{0, 0, 0}));
    auto dials = player.findChildren<gimballab::widgets::DialControl*>();
    QCOMPARE(dials.size(), 3);
    dials[1]->setValue(36.0);  // the outer dial
    QCOMPARE(player.gimbalView()->dials().outer_deg, 36.0);
    QVERIFY(player.experimentText().contains(QStringLiteral("pitch")));
    QVERIFY2(!player.advanceMotion(), "no motion on a pose slide");
    // Drift: the run replays its hand motion with one ghost per filter, and loops.
    player.openLesson(3);
    QVERIFY(player.runExperiment().has_value());
    QCOMPARE(player.motionFrame(), 0);
    QCOMPARE(player.gimbalView()->ghosts().size(), std::size_t{4});
    const gb::DialAngles start = player.gimbalView()->dials();
    bool moved = false;
    for (int k = 0; k < 150; ++k) {
      QVERIFY(player.advanceMotion());
      moved = moved || !(player.gimbalView()->dials() == start);
    }
    QVERIFY2(moved, "the drift replay turns the gimbal");
    QCOMPARE(player.motionFrame(), 150);
    // By the end the gyro's ghost (the first) has tilted away from the true sensor much further
    // than the corrected filters' ghosts.
    std::vector<gimballab::widgets::GhostPose> last;
    gb::DialAngles lastDials;
    for (;;) {
      last = player.gimbalView()->ghosts();
      lastDials = player.gimbalView()->dials();
      QVERIFY(player.advanceMotion());
      if (player.motionFrame() == 0) break;
    }
    const auto truth = gb::GimbalModel().q_ES(lastDials);
    const double gyro = last[0].q_ES.angularDistance(truth) * 180.0 / M_PI;
    qInfo("drift replay, last frame: gyro ghost %.2f deg off, vqf ghost %.2f deg off", gyro,
          last[3].q_ES.angularDistance(truth) * 180.0 / M_PI);
    QVERIFY(gyro > 1.0);
    for (std::size_t k = 1; k < 4; ++k)
      QVERIFY(last[k].q_ES.angularDistance(truth) * 180.0 / M_PI < gyro / 2.0);
    // Ferraris: the tour goes through the readings' rows, the table follows, turns show the arrow.
    player.openLesson(4);
    QVERIFY(player.runExperiment().has_value());
    auto* table = player.findChildren<QTableWidget*>().front();
    QCOMPARE(table->rowCount(), 9);
    int arrows = 0;
    std::set<std::tuple<double, double, double>> poses;
    for (int k = 0; k < 9; ++k) {
      QCOMPARE(player.motionFrame(), k);
      QCOMPARE(table->currentRow(), k);
      const auto d = player.gimbalView()->dials();
      poses.insert({d.bearing_deg, d.outer_deg, d.inner_deg});
      const bool turn = table->item(k, 1)->text().startsWith(QStringLiteral("turn"));
      QCOMPARE(player.gimbalView()->rotationArrowAxis().has_value(), turn);
      arrows += turn ? 1 : 0;
      player.advanceMotion();
    }
    QCOMPARE(arrows, 3);
    QVERIFY(poses.size() >= 6);
    QCOMPARE(player.motionFrame(), 0);  // looped
    // A click on a row stops the tour there.
    table->setCurrentCell(2, 0);
    emit table->cellClicked(2, 0);
    QCOMPARE(player.motionFrame(), 2);
    QTest::qWait(2000);
    QCOMPARE(player.motionFrame(), 2);
    // Leaving the slide ends its motion.
    player.openLesson(0);
    QCOMPARE(player.motionFrame(), -1);
    QVERIFY(player.gimbalView()->ghosts().empty());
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
    o.results_ms = 400;
    o.page_ms = 300;
    o.pause_ms = 0;
    o.loops = 1;
    o.out_dir = QString::fromStdString(dir.string());
    gimballab::ui::KioskDemo kiosk(o);
    kiosk.resize(1280, 800);
    kiosk.show();
    QSignalSpy done(&kiosk, &gimballab::ui::KioskDemo::allDone);
    QSignalSpy loop(&kiosk, &gimballab::ui::KioskDemo::loopFinished);
    QSignalSpy results(&kiosk, &gimballab::ui::KioskDemo::resultsShown);
    // Each spread of report pages as it is on screen: its paper shows, with ink on it.
    std::vector<std::pair<int, int>> spreads;
    std::vector<double> paper;
    connect(&kiosk, &gimballab::ui::KioskDemo::resultsShown, this, [&] {
      QTimer::singleShot(200, &kiosk, [&] { shoot(&kiosk, QStringLiteral("kiosk_results.png")); });
    });
    connect(&kiosk, &gimballab::ui::KioskDemo::reportPagesDisplayed, this,
            [&](int first, int count) {
              spreads.emplace_back(first, count);
              QVERIFY(kiosk.reportView()->isVisible());
              QVERIFY(!kiosk.wizard()->isVisible());
              const QImage shot = kiosk.grab().toImage();
              paper.push_back(whiteFraction(kiosk.reportView()->grab().toImage()));
              if (first == 0) saveImage(shot, QStringLiteral("kiosk_report_pages_1_2.png"));
              if (first == 2) saveImage(shot, QStringLiteral("kiosk_report_pages_3_4.png"));
            });
    kiosk.start();
    QVERIFY(done.wait(180000));
    QCOMPARE(loop.count(), 1);
    QCOMPARE(results.count(), 1);
    QVERIFY2(loop.at(0).at(1).toBool(), qPrintable(kiosk.banner()));
    QCOMPARE(kiosk.loopsDone(), 1);
    QVERIFY(fs::exists(kiosk.lastReport().toStdString()));
    QVERIFY(kiosk.lastReportPages() >= 3);
    QVERIFY(kiosk.banner().contains(QStringLiteral("report")));
    QVERIFY(kiosk.wizard()->calibrationResult() != nullptr);
    // The report was shown page by page, two at a time, every page of the PDF, none blank.
    QCOMPARE(static_cast<int>(kiosk.reportPageImages().size()), kiosk.lastReportPages());
    QCOMPARE(kiosk.reportPagesShown(), kiosk.lastReportPages());
    QCOMPARE(static_cast<int>(spreads.size()), (kiosk.lastReportPages() + 1) / 2);
    for (std::size_t k = 0; k < spreads.size(); ++k)
      QCOMPARE(spreads[k].first, static_cast<int>(2 * k));
    for (int k = 0; k < kiosk.lastReportPages(); ++k) {
      const QImage& page = kiosk.reportPageImages()[k];
      QVERIFY(page.height() > page.width());  // A4 portrait
      const double ink = inkFraction(page), white = whiteFraction(page);
      qInfo("kiosk report page %d: %dx%d px, ink %.3f, white %.3f", k + 1, page.width(),
            page.height(), ink, white);
      QVERIFY2(ink > 0.003, qPrintable(QStringLiteral("page %1 is blank").arg(k + 1)));
      QVERIFY(white > 0.5);
      if (k < 4) saveImage(page, QStringLiteral("kiosk_report_page_%1.png").arg(k + 1));
    }
    for (double w : paper) QVERIFY2(w > 0.15, "the report view shows its pages' paper");
    fs::remove_all(dir);
  }
};

int main(int argc, char** argv) {
  QApplication app(argc, argv);
  TestLessonPlayer t;
  return QTest::qExec(&t, argc, argv);
}

#include "test_lesson_player.moc"
