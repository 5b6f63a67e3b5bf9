// The export menus every plot and table of the app gets (ui/report_export.hpp): a plot saved as
// PNG, SVG and PDF, a wrong suffix refused with its name, a table view read back for "Copy
// table" / "Save table as CSV", and the right-click menus themselves.
#include <QApplication>
#include <QContextMenuEvent>
#include <QFile>
#include <QMenu>
#include <QTableWidget>
#include <QTest>
#include <QTimer>
#include <filesystem>
#include <qcustomplot.h>

#include "core/result_table.hpp"
#include "test_paths.hpp"
#include "ui/report_export.hpp"

namespace fs = std::filesystem;

class TestReportExport : public QObject {
  Q_OBJECT

 private:
  /// The action texts of the menu the widget opens on a right click.
  static QStringList menuOf(QWidget* target) {
    QStringList texts;
    QTimer::singleShot(200, [&texts] {
      if (auto* m = qobject_cast<QMenu*>(QApplication::activePopupWidget())) {
        for (auto* a : m->actions()) texts << a->text();
        m->close();
      }
    });
    QContextMenuEvent e(QContextMenuEvent::Mouse, QPoint(10, 10), target->mapToGlobal(QPoint(10, 10)));
    QApplication::sendEvent(target, &e);
    QTest::qWait(300);  // the timer has fired either way before `texts` goes
    return texts;
  }

 private slots:
  void savesAPlotInEachFormat() {
    const fs::path dir = gimballab::test::tempPath("report_export", "plots");
    fs::remove_all(dir);
    fs::create_directories(dir);
    QCustomPlot plot;
    plot.resize(400, 300);
    plot.addGraph()->setData({0, 1, 2}, {0, 1, 4});
    plot.xAxis->setLabel(QStringLiteral("time (s)"));
    plot.rescaleAxes();
    for (const char* name : {"p.png", "p.svg", "p.pdf"}) {
      const QString file = QString::fromStdString((dir / name).string());
      auto r = gimballab::ui::savePlot(&plot, file);
      QVERIFY2(r.has_value(), r ? "" : r.error().message.c_str());
      QVERIFY(fs::file_size(dir / name) > 500);
    }
    QFile svg(QString::fromStdString((dir / "p.svg").string()));
    QVERIFY(svg.open(QIODevice::ReadOnly));
    const QByteArray text = svg.readAll();
    QVERIFY(text.contains("<svg"));
    QVERIFY(text.contains("time (s)"));  // text stays text: a vector drawing
    QFile pdf(QString::fromStdString((dir / "p.pdf").string()));
    QVERIFY(pdf.open(QIODevice::ReadOnly));
    QVERIFY(pdf.read(4) == "%PDF");
    auto bad = gimballab::ui::savePlot(&plot, QString::fromStdString((dir / "p.bmp").string()));
    QVERIFY(!bad.has_value());
    QVERIFY(bad.error().kind == gimballab::core::ErrorKind::Usage);
    QVERIFY(bad.error().message.find("p.bmp") != std::string::npos);
    fs::remove_all(dir);
  }

  void readsATableViewBack() {
    QTableWidget w(2, 2);
    w.setHorizontalHeaderLabels({QStringLiteral("filter"), QStringLiteral("RMSE (deg)")});
    w.setItem(0, 0, new QTableWidgetItem(QStringLiteral("madgwick")));
    w.setItem(0, 1, new QTableWidgetItem(QStringLiteral("0.613")));
    w.setItem(1, 0, new QTableWidgetItem(QStringLiteral("gyro, drifting")));
    w.setItem(1, 1, new QTableWidgetItem(QStringLiteral("3.843")));
    const auto t = gimballab::ui::tableFromModel(w.model());
    QCOMPARE(t.headers.size(), std::size_t{2});
    QVERIFY(t.isNumber(0, 1));
    QVERIFY(!t.isNumber(0, 0));
    QCOMPARE(QString::fromStdString(gimballab::core::tsvText(t)),
             QStringLiteral("filter\tRMSE (deg)\nmadgwick\t0.613\ngyro, drifting\t3.843\n"));
    QCOMPARE(QString::fromStdString(gimballab::core::csvText(t)),
             QStringLiteral("filter,RMSE (deg)\nmadgwick,0.613\n\"gyro, drifting\",3.843\n"));
  }

  void rightClickMenusOnPlotsAndTables() {
    gimballab::ui::installExportMenus(qApp);
    QCustomPlot plot;
    plot.resize(300, 200);
    plot.show();
    QTableWidget table(1, 1);
    table.setItem(0, 0, new QTableWidgetItem(QStringLiteral("1.000")));
    table.show();
    QVERIFY(QTest::qWaitForWindowExposed(&plot));
    QVERIFY(QTest::qWaitForWindowExposed(&table));
    QCOMPARE(menuOf(&plot), (QStringList{QStringLiteral("Save plot as PNG…"), QStringLiteral("Save plot as SVG…"),
                                          QStringLiteral("Save plot as PDF…")}));
    QCOMPARE(menuOf(table.viewport()), (QStringList{QStringLiteral("Copy table"), QStringLiteral("Save table as CSV…")}));
    // A widget with a menu of its own keeps it.
    plot.setContextMenuPolicy(Qt::CustomContextMenu);
    QVERIFY(menuOf(&plot).isEmpty());
  }
};

int main(int argc, char** argv) {
  QApplication app(argc, argv);
  TestReportExport t;
  return QTest::qExec(&t, argc, argv);
}

#include "test_report_export.moc"
