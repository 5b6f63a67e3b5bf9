// The 3D view draws the device a protocol names: the gimbal, the calibration cube on a table,
// or the cube on a turntable (GimbalView3D::setApparatus).
#include <QImage>
#include <QMap>
#include <QtTest>
#include <set>

#include "core/protocols/protocol.hpp"
#include "widgets/gimbal_view_3d.hpp"

namespace {
/// Number of distinct colours (coarsely quantised): a blank render has very few.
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
      if (std::abs(qRed(p) - qRed(q)) + std::abs(qGreen(p) - qGreen(q)) +
              std::abs(qBlue(p) - qBlue(q)) >
          30)
        ++changed;
    }
  return static_cast<double>(changed) / total;
}
}  // namespace

class TestGimbalViewApparatus : public QObject {
  Q_OBJECT
 private slots:
  // Protocols without the gimbal draw their own device: the cube (on a table) or the cube on a
  // turntable, posed at each step's expected orientation. Each picture is a real render that
  // differs from the gimbal's and from the other device's.
  void cubeAndTurntableProtocolsDrawTheirDevice() {
    using gimballab::widgets::Apparatus;
    using gimballab::widgets::GimbalView3D;
    QCOMPARE(GimbalView3D::apparatusFromName("cube"), Apparatus::Cube);
    QCOMPARE(GimbalView3D::apparatusFromName("turntable"), Apparatus::Turntable);
    QCOMPARE(GimbalView3D::apparatusFromName("gimbal"), Apparatus::Gimbal);
    QCOMPARE(GimbalView3D::apparatusFromName("something else"), Apparatus::Gimbal);

    GimbalView3D view;
    view.resize(600, 600);
    view.show();
    QVERIFY(QTest::qWaitForWindowExposed(&view));
    QCOMPARE(view.apparatus(), Apparatus::Gimbal);
    const QByteArray shots = qgetenv("GIMBALLAB_SCREENSHOT_DIR");
    QMap<QString, QImage> first;  // protocol -> picture of its first step
    for (const char* name : {"ferraris-gimbal", "ferraris-cube", "ferraris-turntable"}) {
      const auto p = gimballab::core::protocols::findProtocol(name);
      QVERIFY2(p.has_value(), name);
      view.setApparatus(p->device);
      QCOMPARE(view.apparatus(), GimbalView3D::apparatusFromName(p->device));
      QImage previous;
      for (const auto& st : p->steps) {
        view.setDials(st.dials);
        view.setHighlight(st.joint);
        view.setRotationArrow(
            st.kind == gimballab::core::protocols::StepKind::Rotation ? st.joint : std::nullopt,
            st.angle_deg);
        QTest::qWait(50);
        const QImage img = view.grabFramebuffer();
        QVERIFY2(distinctColours(img) > 40,
                 qPrintable(QStringLiteral("%1 %2 looks blank").arg(name, st.id.c_str())));
        // Each face-up setting of the cube is a different picture (it follows the step's q_ES).
        if (!previous.isNull() && p->device != "gimbal")
          QVERIFY2(
              changedFraction(previous, img) > 0.01,
              qPrintable(
                  QStringLiteral("%1 %2 looks like the step before").arg(name, st.id.c_str())));
        previous = img;
        if (!first.contains(QLatin1String(name))) first[QLatin1String(name)] = img;
        if (!shots.isEmpty())
          img.save(QStringLiteral("%1/apparatus-%2-%3.png")
                       .arg(QString::fromLocal8Bit(shots), QLatin1String(name),
                            QString::fromStdString(st.id)));
      }
    }
    // Same dials (+X up), three devices, three pictures.
    const double cubeVsGimbal = changedFraction(first["ferraris-gimbal"], first["ferraris-cube"]);
    const double turntableVsGimbal =
        changedFraction(first["ferraris-gimbal"], first["ferraris-turntable"]);
    const double cubeVsTurntable =
        changedFraction(first["ferraris-cube"], first["ferraris-turntable"]);
    QVERIFY2(cubeVsGimbal > 0.05, qPrintable(QString::number(cubeVsGimbal)));
    QVERIFY2(turntableVsGimbal > 0.05, qPrintable(QString::number(turntableVsGimbal)));
    QVERIFY2(cubeVsTurntable > 0.03, qPrintable(QString::number(cubeVsTurntable)));
    // Back to the gimbal: the gimbal's picture again.
    const auto g = gimballab::core::protocols::findProtocol("ferraris-gimbal");
    view.setApparatus(Apparatus::Gimbal);
    view.setDials(g->steps.front().dials);
    view.setHighlight(g->steps.front().joint);
    view.setRotationArrow(std::nullopt);
    QTest::qWait(50);
    QVERIFY(changedFraction(first["ferraris-gimbal"], view.grabFramebuffer()) < 0.01);
  }
};

int main(int argc, char** argv) {
  gimballab::widgets::VtkGlWidget::setDefaultSurfaceFormat();
  QApplication app(argc, argv);
  TestGimbalViewApparatus t;
  return QTest::qExec(&t, argc, argv);
}

#include "test_gimbal_view_apparatus.moc"
