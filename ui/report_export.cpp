#include "ui/report_export.hpp"

#include <QAbstractItemView>
#include <QApplication>
#include <QClipboard>
#include <QContextMenuEvent>
#include <QDir>
#include <QFileDialog>
#include <QFileInfo>
#include <QMenu>
#include <QMessageBox>
#include <QPointer>
#include <QStandardPaths>
#include <QSvgGenerator>
#include <qcustomplot.h>

#include "core/atomic_file.hpp"

namespace gimballab::ui {

namespace cal = core::calibration;
namespace ev = core::evaluation;

QString exportReportDialog(QWidget* parent, const ReportInputs& inputs, const QString& suggested) {
  QString start = suggested;
  if (start.isEmpty())
    start = QDir(QStandardPaths::writableLocation(QStandardPaths::DocumentsLocation)).filePath(QStringLiteral("report.pdf"));
  QString file = QFileDialog::getSaveFileName(parent, QObject::tr("Export report"), start, QObject::tr("PDF (*.pdf)"));
  if (file.isEmpty()) return {};
  if (QFileInfo(file).suffix().isEmpty()) file += QStringLiteral(".pdf");
  const auto written = writeReportPdf(inputs, file.toStdString());
  if (!written) {
    QMessageBox::warning(parent, QObject::tr("Export report"),
                         QObject::tr("The report was not written: %1").arg(QString::fromStdString(written.error().message)));
    return {};
  }
  QMessageBox::information(parent, QObject::tr("Export report"),
                           QObject::tr("Report written to %1 (%2 pages).").arg(file).arg(written->pages));
  return file;
}

QString exportReportDialog(QWidget* parent, const std::string& session_or_dir, const QString& suggested) {
  auto inputs = collectReportInputs(session_or_dir);
  if (!inputs) {
    QMessageBox::warning(parent, QObject::tr("Export report"),
                         QObject::tr("Nothing to report: %1").arg(QString::fromStdString(inputs.error().message)));
    return {};
  }
  return exportReportDialog(parent, *inputs, suggested);
}

ReportInputs calibrationReportInputs(const cal::CalibrationOutcome& c, const std::string& name,
                                     const core::Recording* recording) {
  ReportInputs in;
  in.title = "GimbalLab calibration report";
  in.source = recording && !recording->source_path.empty() ? recording->source_path : name;
  ReportInputs::Calibration k;
  k.name = name;
  k.info = c.result.info;
  if (c.graded) k.quality = cal::qualityToJson(c.result, c.grades);
  in.calibrations.push_back(std::move(k));
  if (!c.origin_description.empty()) in.notes.push_back("Sections: " + c.origin_description);
  if (recording && recording->n() > 0) {
    ReportInputs::RawData raw;
    raw.name = recording->source_path.empty() ? name : recording->source_path;
    raw.recording = *recording;
    auto at = [&](std::size_t i) { return recording->t_s[std::min(i, recording->t_s.size() - 1)]; };
    for (const auto& s : c.result.quality.statics)
      raw.bands.push_back({at(s.range.start), at(s.range.end), s.label, TimeBand::Kind::Static});
    for (const auto& s : c.result.quality.rotations)
      raw.bands.push_back({at(s.range.start), at(s.range.end), s.label, TimeBand::Kind::Rotation});
    in.raw.push_back(std::move(raw));
  }
  return in;
}

ReportInputs evaluationReportInputs(const ev::EvaluationResult& r, const std::string& name) {
  ReportInputs in;
  in.title = "GimbalLab evaluation report";
  in.source = name;
  in.evaluations.push_back({name, ev::resultToJson(r)});
  return in;
}

core::Result<void> savePlot(QCustomPlot* plot, const QString& file) {
  const QString suffix = QFileInfo(file).suffix().toLower();
  const std::string where = file.toStdString();
  if (suffix != QLatin1String("png") && suffix != QLatin1String("pdf") && suffix != QLatin1String("svg"))
    return core::fail(core::ErrorKind::Usage, where + ": give a file ending in .png, .svg or .pdf", {where});
  // Drawn into a temporary file beside the target, renamed when complete (core/atomic_file).
  return core::writeFileAtomicVia(where, [&](const std::string& temp_path) -> core::Result<void> {
  const QString temp = QString::fromStdString(temp_path);
  bool ok = false;
  if (suffix == QLatin1String("png")) {
    ok = plot->savePng(temp, 0, 0, 2.0);
  } else if (suffix == QLatin1String("pdf")) {
    ok = plot->savePdf(temp);
  } else {
    QSvgGenerator svg;
    svg.setFileName(temp);
    svg.setSize(plot->size());
    svg.setViewBox(QRect(QPoint(0, 0), plot->size()));
    svg.setTitle(QStringLiteral("GimbalLab plot"));
    QCPPainter painter;
    ok = painter.begin(&svg);
    if (ok) {
      painter.setMode(QCPPainter::pmVectorized);
      painter.setMode(QCPPainter::pmNoCaching);
      plot->toPainter(&painter, plot->width(), plot->height());
      painter.end();
    }
  }
  if (!ok || !QFileInfo::exists(temp))
    return core::fail(core::ErrorKind::Io, where + ": the plot was not written", {where});
  return {};
  });
}

core::ResultTable tableFromModel(const QAbstractItemModel* model) {
  core::ResultTable t;
  if (!model) return t;
  const int rows = model->rowCount(), cols = model->columnCount();
  for (int c = 0; c < cols; ++c) {
    QString h = model->headerData(c, Qt::Horizontal, Qt::DisplayRole).toString();
    t.headers.push_back((h.isEmpty() ? QStringLiteral("column %1").arg(c + 1) : h.simplified()).toStdString());
  }
  for (int r = 0; r < rows; ++r) {
    std::vector<core::Cell> cells;
    for (int c = 0; c < cols; ++c) {
      const QString text = model->data(model->index(r, c), Qt::DisplayRole).toString();
      bool isNum = false;
      const double v = text.trimmed().toDouble(&isNum);
      core::Cell cell = core::Cell::label(text.toStdString());
      if (isNum) cell.value = v;
      cells.push_back(std::move(cell));
    }
    t.addRow(std::move(cells));
  }
  return t;
}

namespace {

/// Shows the export menu for plots and tables that have no context menu of their own.
class ExportMenus : public QObject {
 public:
  using QObject::QObject;

 protected:
  bool eventFilter(QObject* watched, QEvent* event) override {
    if (event->type() != QEvent::ContextMenu) return false;
    auto* w = qobject_cast<QWidget*>(watched);
    if (!w) return false;
    const QPoint at = static_cast<QContextMenuEvent*>(event)->globalPos();
    if (auto* plot = qobject_cast<QCustomPlot*>(w); plot && plot->contextMenuPolicy() == Qt::DefaultContextMenu) {
      plotMenu(plot, at);
      return true;
    }
    auto* view = qobject_cast<QAbstractItemView*>(w->parentWidget());
    if (view && view->viewport() == w && view->contextMenuPolicy() == Qt::DefaultContextMenu && view->model() &&
        view->model()->columnCount() > 0) {
      tableMenu(view, at);
      return true;
    }
    return false;
  }

 private:
  static void plotMenu(QCustomPlot* plot, const QPoint& at) {
    QMenu menu(plot);
    QPointer<QCustomPlot> guard(plot);
    for (const auto& [label, suffix] : {std::pair{QObject::tr("Save plot as PNG…"), QStringLiteral("png")},
                                        std::pair{QObject::tr("Save plot as SVG…"), QStringLiteral("svg")},
                                        std::pair{QObject::tr("Save plot as PDF…"), QStringLiteral("pdf")}}) {
      const QString sfx = suffix;
      QObject::connect(menu.addAction(label), &QAction::triggered, plot, [guard, sfx] {
        if (!guard) return;
        QString file = QFileDialog::getSaveFileName(guard, QObject::tr("Save plot"), QStringLiteral("plot.") + sfx,
                                                    sfx.toUpper() + QStringLiteral(" (*.") + sfx + QStringLiteral(")"));
        if (file.isEmpty() || !guard) return;
        if (QFileInfo(file).suffix().isEmpty()) file += QStringLiteral(".") + sfx;
        if (auto r = savePlot(guard, file); !r)
          QMessageBox::warning(guard, QObject::tr("Save plot"), QString::fromStdString(r.error().message));
      });
    }
    menu.exec(at);
  }
  static void tableMenu(QAbstractItemView* view, const QPoint& at) {
    QMenu menu(view);
    QPointer<QAbstractItemView> guard(view);
    QObject::connect(menu.addAction(QObject::tr("Copy table")), &QAction::triggered, view, [guard] {
      if (guard) QApplication::clipboard()->setText(QString::fromStdString(core::tsvText(tableFromModel(guard->model()))));
    });
    QObject::connect(menu.addAction(QObject::tr("Save table as CSV…")), &QAction::triggered, view, [guard] {
      if (!guard) return;
      QString file = QFileDialog::getSaveFileName(guard, QObject::tr("Save table"), QStringLiteral("table.csv"),
                                                  QObject::tr("CSV (*.csv)"));
      if (file.isEmpty() || !guard) return;
      if (QFileInfo(file).suffix().isEmpty()) file += QStringLiteral(".csv");
      if (auto r = core::writeCsv(tableFromModel(guard->model()), file.toStdString()); !r)
        QMessageBox::warning(guard, QObject::tr("Save table"), QString::fromStdString(r.error().message));
    });
    menu.exec(at);
  }
};

}  // namespace

void installExportMenus(QApplication* app) {
  static QPointer<QObject> installed;
  if (!app || installed) return;
  installed = new ExportMenus(app);
  app->installEventFilter(installed);
}

}  // namespace gimballab::ui
