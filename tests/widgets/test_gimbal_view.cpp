// The 3D gimbal view renders a real picture, and turning a dial changes it.
#include <QImage>
#include <QSignalSpy>
#include <QtTest>
#include <set>

#include "core/protocols/protocol.hpp"
#include "ui/interactive_gimbal_page.hpp"
#include "widgets/dial_control.hpp"
#include "widgets/gimbal_view_3d.hpp"

using gimballab::core::gimbal::Joint;

namespace {
/// Number of distinct colours (coarsely quantised) in an image: a blank or single-colour
/// render has very few.
int distinctColours(const QImage& img) {
  std::set<int> colours;
  for (int y = 0; y < img.height(); y += 3)
    for (int x = 0; x < img.width(); x += 3) {
      const QRgb c = img.pixel(x, y);
      colours.insert(((qRed(c) >> 4) << 8) | ((qGreen(c) >> 4) << 4) | (qBlue(c) >> 4));
    }
  return static_cast<int>(colours.size());
}
/// Fraction of pixels that differ by more than a small threshold.
double changedFraction(const QImage& a, const QImage& b) {
  if (a.size() != b.size()) return 1.0;
  int changed = 0, total = 0;
  for (int y = 0; y < a.height(); y += 2)
    for (int x = 0; x < a.width(); x += 2) {
      const QRgb p = a.pixel(x, y), q = b.pixel(x, y);
      ++total;
      if (std::abs(qRed(p) - qRed(q)) + std::abs(qGreen(p) - qGreen(q)) + std::abs(qBlue(p) - qBlue(q)) > 30) ++changed;
    }
  return static_cast<double>(changed) / total;
}
}  // namespace

class TestGimbalView : public QObject {
  Q_OBJECT
 private slots:
  void rendersAndFollowsTheDials() {
    gimballab::ui::InteractiveGimbalPage page;
    page.resize(1100, 700);
    page.show();
    QVERIFY(QTest::qWaitForWindowExposed(&page));
    page.setDials({0, 0, 0}, false);
    QTest::qWait(200);
    const QImage zero = page.view()->grabFramebuffer();
    QVERIFY(!zero.isNull());
    QVERIFY2(distinctColours(zero) > 40, "the 3D view looks blank");
    // Not transparent: alpha forced to opaque.
    QCOMPARE(qAlpha(zero.pixel(zero.width() / 2, zero.height() / 2)), 255);

    // Turn the outer dial through its control, as a user would (snaps to detents).
    page.dial(Joint::Outer)->setValue(88.0);
    QCOMPARE(page.dial(Joint::Outer)->value(), 90.0);
    QTRY_COMPARE_WITH_TIMEOUT(page.shownDials().outer_deg, 90.0, 3000);
    QTest::qWait(100);
    const QImage ninety = page.view()->grabFramebuffer();
    const double changed = changedFraction(zero, ninety);
    QVERIFY2(changed > 0.02, qPrintable(QString("only %1 of the picture changed").arg(changed)));
    // The words follow the dials: no gimbal lock at 90 deg, lock at 0 deg.
    QVERIFY(page.lockText().contains("independent"));
    page.setDials({0, 180, 0}, false);
    QVERIFY(page.lockText().contains("Gimbal lock"));
  }

  // The caption stays inside a narrow view (the wizard's and the replay's): it was one long
  // line that was cut off at the right edge ("dashed: join").
  void captionFitsANarrowView() {
    using gimballab::widgets::Apparatus;
    for (const Apparatus a : {Apparatus::Gimbal, Apparatus::Turntable, Apparatus::Cube}) {
      gimballab::widgets::GimbalView3D view;
      view.setApparatus(a);
      view.setShowJointAxes(true);
      view.resize(420, 360);
      view.show();
      QVERIFY(QTest::qWaitForWindowExposed(&view));
      const QImage img = view.grabFramebuffer();
      QVERIFY(!img.isNull());
      const QRect r = view.captionRect();
      QVERIFY2(!r.isEmpty(), qPrintable(view.captionText()));
      QVERIFY2(r.left() >= 0 && r.right() < img.width() && r.top() >= 0 && r.bottom() < img.height(),
               qPrintable(QStringLiteral("caption %1,%2 %3x%4 in a %5x%6 picture: %7")
                              .arg(r.x()).arg(r.y()).arg(r.width()).arg(r.height()).arg(img.width()).arg(img.height())
                              .arg(view.captionText())));
    }
  }

  // The arrow of a rotation step turns the way the protocol's rotation goes: right-handed about
  // q_ES * axis_S times the sign of the expected angle, for every turn of every calibration
  // protocol; and it is drawn.
  void rotationArrowShowsTheSenseOfTheTurn() {
    gimballab::widgets::GimbalView3D view;
    view.resize(600, 600);
    view.show();
    QVERIFY(QTest::qWaitForWindowExposed(&view));
    int checked = 0;
    for (const char* name : {"ferraris-gimbal", "construction-check-z", "construction-check-y"}) {
      const auto p = gimballab::core::protocols::findProtocol(name);
      QVERIFY2(p.has_value(), name);
      for (const auto& st : p->steps) {
        if (st.kind != gimballab::core::protocols::StepKind::Rotation || !st.joint) continue;
        view.setDials(st.dials);
        view.setRotationArrow(std::nullopt);
        QVERIFY(!view.rotationArrowAxis().has_value());
        QTest::qWait(50);
        const QImage without = view.grabFramebuffer();
        view.setRotationArrow(st.joint, st.angle_deg);
        QVERIFY(view.rotationArrowAxis().has_value());
        const Eigen::Vector3d expected =
            (st.expected_q_ES * st.rotation_axis_S) * (st.rotation_angle_deg < 0 ? -1.0 : 1.0);
        const double dot = view.rotationArrowAxis()->dot(expected.normalized());
        QVERIFY2(dot > 0.99, qPrintable(QStringLiteral("%1 %2: arrow axis . expected = %3")
                                            .arg(QLatin1String(name), QString::fromStdString(st.id))
                                            .arg(dot)));
        QTest::qWait(50);
        const QImage with = view.grabFramebuffer();
        QVERIFY2(changedFraction(without, with) > 0.003, "the arrow is not drawn");
        if (const QByteArray dir = qgetenv("GIMBALLAB_SCREENSHOT_DIR"); !dir.isEmpty())
          with.save(QStringLiteral("%1/rotation-arrow-%2-%3.png")
                        .arg(QString::fromLocal8Bit(dir), QLatin1String(name), QString::fromStdString(st.id)));
        ++checked;
      }
    }
    QVERIFY(checked >= 5);
  }

  void dialSnapsToDetentsUnlessFree() {
    gimballab::widgets::DialControl d("Outer");
    QSignalSpy spy(&d, &gimballab::widgets::DialControl::valueChanged);
    d.setValue(100.0);
    QCOMPARE(d.value(), 108.0);
    d.setValue(370.0);
    QCOMPARE(d.value(), 18.0);
    d.setFreeMode(true);
    d.setValue(33.3);
    QCOMPARE(d.value(), 33.3);
    d.stepDetent(-1);
    QCOMPARE(d.value(), 15.3);
    QCOMPARE(spy.count(), 4);
  }
};

int main(int argc, char** argv) {
  gimballab::widgets::VtkGlWidget::setDefaultSurfaceFormat();
  QApplication app(argc, argv);
  TestGimbalView t;
  return QTest::qExec(&t, argc, argv);
}

#include "test_gimbal_view.moc"
