// The Gimbal page: a simulated gimbal-identify session estimated, the table of the parameters
// with the ones held at 0, GIMBAL.json written, the exaggerated model drawn.
#include <QDir>
#include <QTableWidget>
#include <QTemporaryDir>
#include <QtTest>
#include <fstream>
#include <nlohmann/json.hpp>

#include "core/gimbal/gimbal_identification.hpp"
#include "ui/gimbal_model_page.hpp"
#include "widgets/gimbal_view_3d.hpp"

using gimballab::ui::GimbalModelPage;

class TestGimbalModelPage : public QObject {
  Q_OBJECT
 private slots:
  void simulatedSessionIsEstimatedAndSaved() {
    GimbalModelPage page;
    page.resize(1400, 820);
    page.show();
    page.simulate(3);
    QVERIFY2(page.estimate(), qPrintable(page.lastError()));
    QVERIFY(page.result().has_value());
    QTableWidget* t = page.table();
    QCOMPARE(t->rowCount(), 14);
    int held = 0;
    for (int r = 0; r < t->rowCount(); ++r)
      if (t->item(r, 2)->text() == QStringLiteral("not identifiable")) ++held;
    QCOMPARE(held, 6);
    QVERIFY(!t->isColumnHidden(3));  // the simulated truth is shown
    // Estimate and equivalent truth agree to a few thousandths of a degree.
    for (int r = 0; r < t->rowCount(); ++r) {
      if (t->item(r, 2)->text() == QStringLiteral("not identifiable")) continue;
      const double est = t->item(r, 1)->text().toDouble(), eq = t->item(r, 4)->text().toDouble();
      QVERIFY2(std::abs(est - eq) < 0.01, qPrintable(t->item(r, 0)->text()));
    }
    QTemporaryDir dir;
    const QString path = dir.filePath(QStringLiteral("GIMBAL.json"));
    QVERIFY(page.save(path));
    std::ifstream f(path.toStdString());
    const nlohmann::json j = nlohmann::json::parse(f);
    QVERIFY(j.contains("gimbal_errors") && j.contains("gimbal_errors_std") && j.contains("not_identifiable"));
    QCOMPARE(j.at("not_identifiable").size(), std::size_t(6));
    QVERIFY(gimballab::core::gimbal::gimbalErrorsFromFileJson(j, "GIMBAL.json").has_value());
    page.setExaggeration(30.0);
    QTest::qWait(200);
    const QByteArray shots = qgetenv("GIMBALLAB_SCREENSHOT_DIR");
    if (!shots.isEmpty()) page.grab().save(QDir(QString::fromLocal8Bit(shots)).filePath(QStringLiteral("gimbal_model_page.png")));
  }

  void sensorIsOnThePlatformBeforeAnEstimate() {
    GimbalModelPage page;
    page.resize(1400, 820);
    page.show();
    QVERIFY(QTest::qWaitForWindowExposed(&page));
    QTest::qWait(200);
    auto* view = page.findChild<gimballab::widgets::GimbalView3D*>();
    QVERIFY(view);
    const QByteArray shots = qgetenv("GIMBALLAB_SCREENSHOT_DIR");
    if (!shots.isEmpty()) page.grab().save(QDir(QString::fromLocal8Bit(shots)).filePath(QStringLiteral("gimbal_model_page_empty.png")));
    QVERIFY(view->sensorShown());
    // Seen from the side it sits on (it was hidden behind its platform at these dials).
    QVERIFY2(view->sensorFacingCamera() > 0.3, qPrintable(QString::number(view->sensorFacingCamera())));
    const double aimed = view->sensorFacingCamera();
    view->resetCamera();
    qInfo("facing: aimed %.3f, default camera %.3f", aimed, view->sensorFacingCamera());
  }

  void wrongRecordingIsNamed() {
    GimbalModelPage page;
    QVERIFY(!page.openRecordings({QStringLiteral("/nonexistent/identify.csv")}));
    QVERIFY(page.lastError().contains(QStringLiteral("identify.csv")));
    QVERIFY(!page.save(QStringLiteral("/tmp/never.json")));
  }
};

QTEST_MAIN(TestGimbalModelPage)
#include "test_gimbal_model_page.moc"
