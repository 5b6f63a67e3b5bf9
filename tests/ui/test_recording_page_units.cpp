// The Recording page says the units its plots show, and the file's own units where they
// differ: a NilsPod file is drawn in m/s² and °/s (from raw counts), never "m/s^2, rad/s".
#include <QtTest>

#include "core/io/recording_loader.hpp"
#include "test_paths.hpp"
#include "ui/recording_page.hpp"
#include "widgets/time_series_plot.hpp"

#include <qcustomplot.h>

using gimballab::test::sharedData;
using gimballab::ui::RecordingPage;

namespace {
std::shared_ptr<const gimballab::core::Recording> load(const std::string& rel) {
  auto rec = gimballab::core::io::loadRecording(sharedData(rel));
  if (!rec) qFatal("%s", rec.error().message.c_str());
  return std::make_shared<const gimballab::core::Recording>(std::move(*rec));
}
}  // namespace

class TestRecordingPageUnits : public QObject {
  Q_OBJECT
 private slots:
  void nilsPodShowsTheUnitsOfItsPlots() {
    RecordingPage page;
    page.setRecording(load("nilspod/18_0_sample/NilsPodX-6F13_20210109_162824.bin"));
    const QString text = page.summaryText();
    QVERIFY2(text.contains(QStringLiteral("acc m/s² · gyr °/s · mag raw")), qPrintable(text));
    QVERIFY2(text.contains(QStringLiteral("raw counts; factory scaling to m/s² and °/s applied")),
             qPrintable(text));
    QVERIFY2(!text.contains(QStringLiteral("rad/s")), qPrintable(text));
    // The plot's axis says the same unit as the summary.
    QCOMPARE(page.gyrPlot()->plot()->yAxis->label(), QStringLiteral("gyr (°/s)"));
    QCOMPARE(page.accPlot()->plot()->yAxis->label(), QStringLiteral("acc (m/s²)"));
  }

  void broadNamesItsFileUnitsSeparately() {
    RecordingPage page;
    page.setRecording(load("broad/02_undisturbed_slow_rotation_B.hdf5"));
    const QString text = page.summaryText();
    QVERIFY2(text.contains(QStringLiteral("Units shownacc m/s² · gyr °/s · mag µT")),
             qPrintable(text));
    QVERIFY2(text.contains(QStringLiteral("Units in fileacc m/s² · gyr rad/s · mag µT")),
             qPrintable(text));
  }

  void rawUnitsAreShownAsTheyAreWithoutAFileLine() {
    gimballab::core::Recording r;
    r.t_s = {0.0, 0.01};
    r.acc_m_s2 = {Eigen::Vector3d(1, 2, 3), Eigen::Vector3d(1, 2, 3)};
    r.gyr_rad_s = r.acc_m_s2;
    r.units.acc = "a.u.";
    r.units.gyr = "a.u.";
    r.format = "csv";
    QCOMPARE(RecordingPage::shownUnits(r), QStringLiteral("acc a.u. · gyr a.u."));
    QVERIFY(RecordingPage::fileUnits(r).isEmpty());
    // Raw acc with gyr in rad/s: the plot draws gyr in °/s, and says so.
    r.units.gyr = "rad/s";
    QCOMPARE(RecordingPage::shownUnits(r), QStringLiteral("acc a.u. · gyr °/s"));
    QCOMPARE(RecordingPage::fileUnits(r), QStringLiteral("acc a.u. · gyr rad/s"));
    RecordingPage page;
    page.setRecording(std::make_shared<const gimballab::core::Recording>(r));
    QCOMPARE(page.gyrPlot()->plot()->yAxis->label(), QStringLiteral("gyr (°/s)"));
  }
};

QTEST_MAIN(TestRecordingPageUnits)
#include "test_recording_page_units.moc"
