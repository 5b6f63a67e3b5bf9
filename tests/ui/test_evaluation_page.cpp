// The evaluation workspace runs the thesis-style evaluation on simulated sessions and reads
// recording files through the loader service (asynchronously, in the order given, a file that is
// no recording named in a warning); its step charts are the report's; its choices (protocol,
// calibration, filters and their parameters, ...) come back in the next page made.
#include <qcustomplot.h>
#include <QDir>
#include <QComboBox>
#include <QLineEdit>
#include <QMessageBox>
#include <QSettings>
#include <QSignalSpy>
#include <QTableWidget>
#include <QTemporaryDir>
#include <QThread>
#include <QTimer>
#include <QtTest>

#include "core/evaluation/evaluation_tables.hpp"
#include "core/filters/filter_registry.hpp"
#include "test_paths.hpp"
#include "ui/evaluation_page.hpp"
#include "ui/recording_loader_service.hpp"
#include "ui/report_charts.hpp"
#include "widgets/vtk_gl_widget.hpp"

using gimballab::ui::EvaluationPage;

namespace {
void maybeScreenshot(QWidget& w, const QString& name) {
  const QByteArray dir = qgetenv("GIMBALLAB_SCREENSHOT_DIR");
  if (!dir.isEmpty()) w.grab().save(QDir(QString::fromLocal8Bit(dir)).filePath(name));
}

QString dataFile(const char* rel) { return QString::fromStdString(gimballab::test::testData(rel)); }

// Two NilsPod recordings of different sensors; the first is the larger (slower to read), so a
// page that added whichever finished first would list them the wrong way round.
const char* kLargerBin = "nilspod/12_0_legacy_sample/NilsPodX-7FAD_20190430_0933.bin";
const char* kSmallerBin = "nilspod/14_1_legacy_sample/NilsPodX-4BFA_20190611_1348.bin";

/// Watches for message boxes: records the text of each one that opens and closes it.
class MessageBoxCloser {
 public:
  MessageBoxCloser() {
    m_timer.setInterval(20);
    QObject::connect(&m_timer, &QTimer::timeout, [this] {
      if (auto* box = qobject_cast<QMessageBox*>(QApplication::activeModalWidget())) {
        texts << box->text();
        box->done(QMessageBox::Ok);
      }
    });
    m_timer.start();
  }
  QStringList texts;

 private:
  QTimer m_timer;
};
}  // namespace

class TestEvaluationPage : public QObject {
  Q_OBJECT
 private slots:
  // Each test starts from the app's defaults: nothing remembered by an earlier one.
  void init() { QSettings().clear(); }

  void evaluatesSimulatedRepetitions() {
    EvaluationPage page;
    page.resize(1400, 850);
    page.show();
    QVERIFY(page.setProtocol("steps18-pitch"));
    page.addSimulated(2, 3);
    QCOMPARE(page.recordingCount(), 6);
    QSignalSpy done(&page, &EvaluationPage::finished);
    page.run();
    QTRY_COMPARE_WITH_TIMEOUT(done.count(), 1, 60000);
    QVERIFY2(done.first().first().toBool(), qPrintable(page.lastError()));
    const auto& r = *page.result();
    QCOMPARE(static_cast<int>(r.table.size()), 2 * 3);  // 2 sensors x gyro, madgwick, mahony
    QCOMPARE(page.resultTable()->rowCount(), 6);
    // Madgwick and Mahony beat plain gyro integration on pitch, for both sensors.
    for (const auto& sensor : r.sensors) {
      double gyro = 0, madgwick = 0, mahony = 0;
      for (const auto& row : r.table) {
        if (row.sensor != sensor) continue;
        if (row.filter == "gyro") gyro = row.pitch.rmse_mean_deg;
        if (row.filter == "madgwick") madgwick = row.pitch.rmse_mean_deg;
        if (row.filter == "mahony") mahony = row.pitch.rmse_mean_deg;
        QCOMPARE(row.n_repetitions, 3);
        QCOMPARE(static_cast<int>(row.pitch.per_step_rmse_deg.size()), 20);
      }
      QVERIFY(madgwick < 0.5);
      QVERIFY(mahony < 0.5);
      QVERIFY2(gyro > madgwick, qPrintable(QString("gyro %1 vs madgwick %2").arg(gyro).arg(madgwick)));
    }
    // The table is core's evaluation table of the result (thesis layout), cell for cell.
    const auto core = gimballab::core::evaluation::evaluationTable(r);
    QCOMPARE(page.shownTable().rows, core.rows);
    QCOMPARE(page.resultTable()->columnCount(), 9);
    QCOMPARE(page.resultTable()->horizontalHeaderItem(8)->text(), QStringLiteral("Worst |error| (deg)"));
    QCOMPARE(page.resultTable()->item(1, 6)->text(), QString::fromStdString(core.rows[1][6]));
    QVERIFY(page.shownTable().notes.front() == "6 repetition(s) evaluated.");
    // Copy gives a header plus one line per row; export writes the three files.
    QCOMPARE(page.tableText().count('\n'), 7);
    QVERIFY(page.tableText().startsWith("Sensor\tFilter\tRepetitions\tSteps\t"));
    QTemporaryDir dir;
    QCOMPARE(page.exportCsv(dir.path()), QString());
    for (const char* f : {"summary.csv", "steps.csv", "summary.json"}) QVERIFY(QFile::exists(dir.filePath(f)));
    QFile summary(dir.filePath("summary.csv"));
    QVERIFY(summary.open(QIODevice::ReadOnly));
    QVERIFY(summary.readLine().startsWith("sensor,filter,rmse_roll_deg,rmse_pitch_deg,std_roll_deg,std_pitch_deg,n_repetitions"));
    summary.seek(0);
    QCOMPARE(summary.readAll().toStdString(), gimballab::core::evaluation::summaryCsv(r));
    QFile json(dir.filePath("summary.json"));
    QVERIFY(json.open(QIODevice::ReadOnly));
    const auto summaryJson = nlohmann::json::parse(json.readAll().toStdString());
    QCOMPARE(summaryJson["files"].size(), std::size_t{6});
    QCOMPARE(summaryJson["inputs"][3]["sensor"].get<std::string>(), std::string("Sensor 2"));
    maybeScreenshot(page, "evaluation-page.png");

    // The step charts are the report's chart (plotStepErrors), one per axis: same lines, same
    // names, same values.
    for (auto [plot, axis, title] :
         {std::tuple{page.rollPlot(), gimballab::ui::StepAxis::Roll, "Roll error per step"},
          std::tuple{page.pitchPlot(), gimballab::ui::StepAxis::Pitch, "Pitch error per step"}}) {
      QCustomPlot reference;
      gimballab::ui::plotStepErrors(&reference, r, {}, axis);
      QCOMPARE(plot->graphCount(), static_cast<int>(r.table.size()));
      QCOMPARE(plot->graphCount(), reference.graphCount());
      for (int g = 0; g < plot->graphCount(); ++g) {
        QCOMPARE(plot->graph(g)->name(), reference.graph(g)->name());
        QCOMPARE(plot->graph(g)->pen().style(), reference.graph(g)->pen().style());
        const auto& want = axis == gimballab::ui::StepAxis::Roll ? r.table[static_cast<std::size_t>(g)].roll.per_step_rmse_deg
                                                                 : r.table[static_cast<std::size_t>(g)].pitch.per_step_rmse_deg;
        QCOMPARE(plot->graph(g)->dataCount(), static_cast<int>(want.size()));
        for (int i = 0; i < plot->graph(g)->dataCount(); ++i) {
          QCOMPARE(plot->graph(g)->data()->at(i)->key, static_cast<double>(i + 1));
          QCOMPARE(plot->graph(g)->data()->at(i)->value, want[static_cast<std::size_t>(i)]);
        }
      }
      QString shownTitle;
      for (QCPLayoutElement* el : plot->plotLayout()->elements(true))
        if (auto* t = qobject_cast<QCPTextElement*>(el)) shownTitle = t->text();
      QVERIFY2(shownTitle.startsWith(QLatin1String(title)), qPrintable(shownTitle));
      QCOMPARE(plot->yAxis->range().lower, 0.0);
    }

    // Changing a parameter recomputes by itself.
    page.setFilterParam("madgwick", "beta", 0.05);
    QTRY_COMPARE_WITH_TIMEOUT(done.count(), 2, 60000);
    QVERIFY(done.last().first().toBool());
  }

  void addsFilesThroughTheLoaderInTheOrderGiven() {
    GIMBALLAB_QSKIP_WITHOUT_TEST_DATA(kLargerBin, kSmallerBin);
    EvaluationPage page;
    page.loader()->setOptionsProvider({});  // NilsPod files say their units: never ask
    QSignalSpy added(&page, &EvaluationPage::fileAdded);
    QSignalSpy reads(page.loader(), &gimballab::ui::RecordingLoaderService::loadStarted);
    page.addFiles({dataFile(kLargerBin), dataFile(kSmallerBin)});
    QCOMPARE(page.recordingCount(), 0);  // addFiles returned before a file was read
    QVERIFY(page.loader()->busy());
    QTRY_COMPARE_WITH_TIMEOUT(added.count(), 2, 30000);
    QVERIFY(added.at(0).at(1).toBool());
    QVERIFY(added.at(1).at(1).toBool());
    QCOMPARE(reads.count(), 2);
    QCOMPARE(page.recordingCount(), 2);
    QTableWidget* inputs = page.inputTable();
    QCOMPARE(inputs->rowCount(), 2);
    QCOMPARE(inputs->item(0, 0)->text(), QStringLiteral("NilsPodX-7FAD_20190430_0933.bin"));
    QCOMPARE(inputs->item(1, 0)->text(), QStringLiteral("NilsPodX-4BFA_20190611_1348.bin"));
    // Each under its own sensor, first repetition.
    QVERIFY(inputs->item(0, 1)->text() != inputs->item(1, 1)->text());
    QCOMPARE(inputs->item(0, 2)->text(), QStringLiteral("1"));
    QCOMPARE(inputs->item(1, 2)->text(), QStringLiteral("1"));
    page.resize(1400, 850);
    maybeScreenshot(page, "evaluation-page-files.png");
  }

  void aFileThatIsNoRecordingIsNamedAndAddsNothing() {
    QTemporaryDir dir;
    const QString notes = dir.filePath(QStringLiteral("notes.txt"));
    QFile f(notes);
    QVERIFY(f.open(QIODevice::WriteOnly));
    f.write("gimbal lab notes\nnothing measured here\n");
    f.close();
    EvaluationPage page;
    page.loader()->setOptionsProvider({});
    MessageBoxCloser closer;
    QSignalSpy added(&page, &EvaluationPage::fileAdded);
    page.addFiles({notes});
    QTRY_COMPARE_WITH_TIMEOUT(added.count(), 1, 30000);
    QCOMPARE(added.first().at(0).toString(), notes);
    QVERIFY(!added.first().at(1).toBool());
    QCOMPARE(page.recordingCount(), 0);
    QCOMPARE(closer.texts.size(), 1);
    QVERIFY2(closer.texts.first().contains(notes), qPrintable(closer.texts.first()));
    QVERIFY2(closer.texts.first().contains(QLatin1String("not a recognised recording")), qPrintable(closer.texts.first()));
  }

  void remembersItsChoicesInTheNextPage() {
    QTemporaryDir dir;
    const QString cal = dir.filePath(QStringLiteral("cal.json"));
    {
      QFile f(cal);
      QVERIFY(f.open(QIODevice::WriteOnly));
      f.write("{}");
    }
    QString defaultProtocol;
    {
      EvaluationPage page;
      // The defaults of a first start.
      defaultProtocol = page.protocolName();
      QVERIFY(defaultProtocol != QStringLiteral("defined-steps-roll"));
      QVERIFY(page.filterEnabled(QStringLiteral("gyro")));
      QVERIFY(!page.filterEnabled(QStringLiteral("vqf")));
      QCOMPARE(page.filterParam(QStringLiteral("madgwick"), QStringLiteral("beta")),
               gimballab::core::filters::findFilter("madgwick")->params.front().default_value);
      QVERIFY(page.setProtocol(QStringLiteral("defined-steps-roll")));
      page.setFilterEnabled(QStringLiteral("gyro"), false);
      page.setFilterEnabled(QStringLiteral("vqf"), true);
      page.setFilterParam(QStringLiteral("madgwick"), QStringLiteral("beta"), 0.0421);
      page.setFilterParam(QStringLiteral("mahony"), QStringLiteral("kp"), 0.75);
      for (auto [name, data] : {std::pair{"ciLevel", QVariant(95.0)}}) {
        auto* box = page.findChild<QComboBox*>(QLatin1String(name));
        QVERIFY(box);
        box->setCurrentIndex(box->findData(data));
      }
      auto* calPath = page.findChild<QLineEdit*>(QStringLiteral("calibrationPath"));
      QVERIFY(calPath);
      calPath->setText(cal);
    }
    EvaluationPage next;
    QCOMPARE(next.protocolName(), QStringLiteral("defined-steps-roll"));
    QVERIFY(!next.filterEnabled(QStringLiteral("gyro")));
    QVERIFY(next.filterEnabled(QStringLiteral("vqf")));
    QVERIFY(next.filterEnabled(QStringLiteral("madgwick")));
    QCOMPARE(next.filterParam(QStringLiteral("madgwick"), QStringLiteral("beta")), 0.0421);
    QCOMPARE(next.filterParam(QStringLiteral("mahony"), QStringLiteral("kp")), 0.75);
    QCOMPARE(next.findChild<QComboBox*>(QStringLiteral("ciLevel"))->currentData().toDouble(), 95.0);
    QCOMPARE(next.findChild<QLineEdit*>(QStringLiteral("calibrationPath"))->text(), cal);

    // A calibration file that has gone, a parameter out of its range and an unknown protocol
    // are not brought back: the page starts with the defaults there.
    QVERIFY(QFile::remove(cal));
    QSettings s;
    s.setValue(QStringLiteral("pages/evaluation/filters/madgwick/beta"), 7.5);  // range 0 .. 1
    s.setValue(QStringLiteral("pages/evaluation/protocol"), QStringLiteral("no-such-protocol"));
    EvaluationPage third;
    QCOMPARE(third.findChild<QLineEdit*>(QStringLiteral("calibrationPath"))->text(), QString());
    QCOMPARE(third.filterParam(QStringLiteral("madgwick"), QStringLiteral("beta")),
             gimballab::core::filters::findFilter("madgwick")->params.front().default_value);
    QCOMPARE(third.protocolName(), defaultProtocol);
    QCOMPARE(third.filterParam(QStringLiteral("mahony"), QStringLiteral("kp")), 0.75);
  }

  void aFreshStartHasTheDefaults() {
    // init() cleared what the test before stored: nothing leaks from one test into the next.
    EvaluationPage page;
    QVERIFY(page.filterEnabled(QStringLiteral("gyro")));
    QVERIFY(!page.filterEnabled(QStringLiteral("vqf")));
    QCOMPARE(page.findChild<QComboBox*>(QStringLiteral("ciLevel"))->currentData().toDouble(), 0.0);
  }

  void explainsWhatIsMissing() {
    EvaluationPage page;
    QSignalSpy done(&page, &EvaluationPage::finished);
    page.run();
    QCOMPARE(done.count(), 1);
    QVERIFY(page.lastError().contains("no recordings"));
    // Wrong protocol for the data: a clear count mismatch.
    QVERIFY(page.setProtocol("defined-steps-pitch"));
    page.addSimulated(1, 1);
    QVERIFY(page.setProtocol("steps18-pitch"));
    page.run();
    QTRY_COMPARE_WITH_TIMEOUT(done.count(), 2, 60000);
    QVERIFY(!done.last().first().toBool());
    QVERIFY2(!page.lastError().isEmpty(), "no message for a protocol that does not fit");
  }
};

int main(int argc, char** argv) {
  // Remembered choices go to a folder of this run, never to the user's settings.
  QTemporaryDir home;
  qputenv("XDG_CONFIG_HOME", home.filePath(QStringLiteral("config")).toUtf8());
  gimballab::widgets::VtkGlWidget::setDefaultSurfaceFormat();
  QApplication app(argc, argv);
  QCoreApplication::setOrganizationName(QStringLiteral("GimbalLab"));
  QCoreApplication::setApplicationName(QStringLiteral("GimbalLabEvaluationTest"));
  TestEvaluationPage t;
  return QTest::qExec(&t, argc, argv);
}

#include "test_evaluation_page.moc"
