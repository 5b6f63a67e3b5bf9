// The legend of a time-series plot lists only named channels that have data: an empty plot
// shows no legend (QCustomPlot's default "Graph 1 / 2 / 3" never appears).
#include <qcustomplot.h>
#include <QtTest>

#include "widgets/time_series_plot.hpp"

using gimballab::widgets::TimeSeriesPlot;

namespace {
std::vector<Eigen::Vector3d> ramp(std::size_t n) {
  std::vector<Eigen::Vector3d> v;
  for (std::size_t i = 0; i < n; ++i)
    v.emplace_back(static_cast<double>(i), -static_cast<double>(i), 1.0);
  return v;
}
std::vector<double> times(std::size_t n) {
  std::vector<double> t;
  for (std::size_t i = 0; i < n; ++i) t.push_back(0.01 * static_cast<double>(i));
  return t;
}
}  // namespace

class TestTimeSeriesPlot : public QObject {
  Q_OBJECT
 private slots:
  void emptyPlotHasNoLegendEntries() {
    TimeSeriesPlot plot(QStringLiteral("Gyroscope"), QStringLiteral("gyr (°/s)"));
    plot.resize(500, 300);
    plot.show();
    QVERIFY(QTest::qWaitForWindowExposed(&plot));
    QVERIFY(plot.legendEntries().isEmpty());
    QVERIFY(!plot.plot()->legend->visible());
    for (int k = 0; k < plot.plot()->graphCount(); ++k)
      QVERIFY2(!plot.plot()->graph(k)->name().startsWith(QLatin1String("Graph")),
               qPrintable(plot.plot()->graph(k)->name()));
  }

  void dataShowsNamedEntriesAndClearingHidesThem() {
    TimeSeriesPlot plot(QStringLiteral("Gyroscope"), QStringLiteral("gyr"));
    plot.setData(times(20), ramp(20), 1.0,
                 {QStringLiteral("gyr_x"), QStringLiteral("gyr_y"), QStringLiteral("gyr_z")});
    QCOMPARE(plot.legendEntries(), (QStringList{QStringLiteral("gyr_x"), QStringLiteral("gyr_y"),
                                                QStringLiteral("gyr_z")}));
    QVERIFY(plot.plot()->legend->visible());
    plot.clear();
    QVERIFY(plot.legendEntries().isEmpty());
    plot.setData({}, {}, 1.0);
    QVERIFY(plot.legendEntries().isEmpty());
  }

  // The legend sits beside the title, above the axes: it hides no data (it was drawn in the
  // top right corner of the axes, over the curves and the section bands).
  void legendHidesNoData() {
    // Wide: beside the title; narrow (the wizard's orientation plot): on a row of its own, so
    // that neither the title nor the curves are covered.
    for (const int width : {520, 300}) {
      TimeSeriesPlot plot(QStringLiteral("Estimated orientation (live, Euler ZYX)"), QStringLiteral("deg"));
      plot.resize(width, 260);
      plot.setData(times(200), ramp(200), 1.0, {QStringLiteral("roll"), QStringLiteral("pitch"), QStringLiteral("yaw")});
      plot.show();
      QVERIFY(QTest::qWaitForWindowExposed(&plot));
      plot.plot()->replot();
      const QRect legend = plot.plot()->legend->outerRect(), axes = plot.plot()->axisRect()->rect();
      QRect title;
      for (QCPLayoutElement* el : plot.plot()->plotLayout()->elements(true))
        if (auto* t = qobject_cast<QCPTextElement*>(el)) title = t->outerRect();
      QVERIFY(plot.plot()->legend->visible());
      QVERIFY(legend.width() > 0 && legend.height() > 0);
      const QString where = QStringLiteral("width %1: legend %2,%3 %4x%5, axes %6,%7 %8x%9")
                                .arg(width).arg(legend.x()).arg(legend.y()).arg(legend.width()).arg(legend.height())
                                .arg(axes.x()).arg(axes.y()).arg(axes.width()).arg(axes.height());
      QVERIFY2(!legend.intersects(axes), qPrintable(where));
      QVERIFY2(!legend.intersects(title), qPrintable(where));
      QVERIFY(legend.right() <= plot.plot()->width());
      const int need = QFontMetrics(QFont(plot.font().family(), 10, QFont::Bold))
                           .horizontalAdvance(QStringLiteral("Estimated orientation (live, Euler ZYX)"));
      QVERIFY2(title.width() >= need, qPrintable(QStringLiteral("title %1 px for %2 px of text").arg(title.width()).arg(need)));
    }
  }

  void unnamedChannelsHaveNoEntry() {
    TimeSeriesPlot plot(QStringLiteral("Magnetometer"), QStringLiteral("mag"));
    plot.setData(times(5), ramp(5), 1.0, {QStringLiteral("mag_x")});
    QCOMPARE(plot.legendEntries(), QStringList{QStringLiteral("mag_x")});
    plot.setData(times(5), ramp(5), 1.0, {});
    QVERIFY(plot.legendEntries().isEmpty());
    // Names come back in channel order.
    plot.setData(times(5), ramp(5), 1.0, {QString(), QStringLiteral("b"), QStringLiteral("c")});
    QCOMPARE(plot.legendEntries(), (QStringList{QStringLiteral("b"), QStringLiteral("c")}));
    plot.setData(times(5), ramp(5), 1.0,
                 {QStringLiteral("a"), QStringLiteral("b"), QStringLiteral("c")});
    QCOMPARE(plot.legendEntries(),
             (QStringList{QStringLiteral("a"), QStringLiteral("b"), QStringLiteral("c")}));
  }

  void liveDataGetsItsEntriesWithTheFirstSamples() {
    TimeSeriesPlot plot(QStringLiteral("Accelerometer"), QStringLiteral("m/s²"));
    QVERIFY(plot.legendEntries().isEmpty());
    plot.appendData(times(3), ramp(3), 1.0, 20.0);
    QCOMPARE(plot.legendEntries(),
             (QStringList{QStringLiteral("x"), QStringLiteral("y"), QStringLiteral("z")}));
  }
};

QTEST_MAIN(TestTimeSeriesPlot)
#include "test_time_series_plot.moc"
