#include "ui/report_writer.hpp"

#include <QAbstractTextDocumentLayout>
#include <QDateTime>
#include <QFile>
#include <QImage>
#include <QPageLayout>
#include <QPageSize>
#include <QPainter>
#include <QPainterPath>
#include <QPdfWriter>
#include <QTextDocument>
#include <QUrl>
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "core/calibration/calibration_report.hpp"
#include "core/evaluation/evaluation.hpp"
#include "core/evaluation/evaluation_tables.hpp"
#include "core/result_table.hpp"
#include "core/protocols/protocol.hpp"
#include "core/session/session_reader.hpp"

namespace gimballab::ui {

namespace fs = std::filesystem;
namespace cal = core::calibration;
namespace ev = core::evaluation;
using nlohmann::json;

namespace {

bool isSqlite(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  char head[16] = {};
  f.read(head, 16);
  return f.gcount() == 16 && std::string(head, 15) == "SQLite format 3";
}

bool looksLikeCalibration(const json& j) {
  return j.is_object() && j.contains("K_a") && j.contains("R_g") && j.contains("b_g");
}
bool looksLikeEvaluation(const json& j) {
  return j.is_object() && j.contains("tables") && j.contains("protocol");
}

QString esc(const std::string& s) { return QString::fromStdString(s).toHtmlEscaped(); }

QString num(double v, int decimals = 4) { return QString::number(v, 'f', decimals); }

QString matrixHtml(const char* name, const Eigen::Matrix3d& m, int decimals) {
  QString h = QStringLiteral("<table class='m'><tr><td class='mn' rowspan='3'>%1&nbsp;=</td>").arg(QString::fromLatin1(name));
  for (int r = 0; r < 3; ++r) {
    if (r > 0) h += QStringLiteral("<tr>");
    for (int c = 0; c < 3; ++c) h += QStringLiteral("<td class='num'>%1</td>").arg(num(m(r, c), decimals));
    h += QStringLiteral("</tr>");
  }
  return h + QStringLiteral("</table>");
}

/// A result table as an HTML table (numbers right-aligned) followed by its notes.
QString tableHtml(const core::ResultTable& t) {
  QString h = QStringLiteral("<table class='t'><tr>");
  for (const auto& head : t.headers) h += QStringLiteral("<th>%1</th>").arg(esc(head));
  h += QStringLiteral("</tr>");
  for (std::size_t r = 0; r < t.rows.size(); ++r) {
    h += QStringLiteral("<tr>");
    for (std::size_t c = 0; c < t.rows[r].size(); ++c)
      h += QStringLiteral("<td%1>%2</td>")
               .arg(t.isNumber(r, c) ? QStringLiteral(" class='num'") : QString(),
                    esc(t.rows[r][c]));
    h += QStringLiteral("</tr>");
  }
  h += QStringLiteral("</table>");
  for (const auto& n : t.notes) h += QStringLiteral("<p class='note'>%1</p>").arg(esc(n));
  return h;
}

/// The calibration with its grades: from its stored quality figures when there are some.
cal::CalibrationOutcome outcomeOf(const ReportInputs::Calibration& c,
                                  std::vector<std::string>& notes) {
  if (c.quality.is_object()) {
    cal::FerrarisResult r;
    r.info = c.info;
    if (auto q = cal::qualityFromJson(c.quality, c.name + " quality", r); q)
      return cal::makeCalibrationOutcome(std::move(r), cal::SectionOrigin::Given, {});
    else
      notes.push_back(q.error().message);
  }
  return cal::ungradedOutcome(c.info);
}

/// The evaluation table of a stored summary, with its protocol's title when the protocol is known.
core::ResultTable evaluationTableOf(const ev::EvaluationResult& r) {
  if (auto p = core::protocols::findProtocol(r.protocol)) return ev::evaluationTable(r, *p);
  return ev::evaluationTable(r);
}

/// A simple line chart of per-step RMSE series (one line per sensor x filter).
QImage stepChart(const std::vector<ev::TableRow>& rows, bool roll, const QString& title) {
  const int w = 1400, h = 560, left = 110, right = 330, top = 60, bottom = 80;
  QImage img(w, h, QImage::Format_RGB32);
  img.fill(Qt::white);
  QPainter p(&img);
  p.setRenderHint(QPainter::Antialiasing);
  QFont f(QStringLiteral("DejaVu Sans"), 16);
  p.setFont(f);
  const auto series = [roll](const ev::TableRow& row) -> const std::vector<double>& {
    return roll ? row.roll.per_step_rmse_deg : row.pitch.per_step_rmse_deg;
  };
  double ymax = 0;
  std::size_t nmax = 0;
  for (const auto& row : rows) {
    for (double v : series(row)) ymax = std::max(ymax, v);
    nmax = std::max(nmax, series(row).size());
  }
  if (ymax <= 0) ymax = 1;
  ymax *= 1.1;
  const QRect plot(left, top, w - left - right, h - top - bottom);
  p.setPen(QPen(QColor(200, 200, 200), 1));
  for (int k = 0; k <= 5; ++k) {
    const int y = plot.bottom() - k * plot.height() / 5;
    p.drawLine(plot.left(), y, plot.right(), y);
    p.setPen(Qt::black);
    p.drawText(QRect(0, y - 12, left - 10, 24), Qt::AlignRight | Qt::AlignVCenter, QString::number(ymax * k / 5, 'f', 2));
    p.setPen(QPen(QColor(200, 200, 200), 1));
  }
  p.setPen(QPen(Qt::black, 2));
  p.drawRect(plot);
  p.drawText(QRect(0, 5, w, 40), Qt::AlignHCenter, title);
  p.drawText(QRect(plot.left(), plot.bottom() + 40, plot.width(), 30), Qt::AlignHCenter, QObject::tr("step"));
  p.save();
  p.translate(25, plot.center().y());
  p.rotate(-90);
  p.drawText(QRect(-200, -15, 400, 30), Qt::AlignHCenter, QObject::tr("RMSE (°)"));
  p.restore();
  const QColor colours[] = {QColor(214, 39, 40), QColor(31, 119, 180), QColor(44, 160, 44), QColor(255, 127, 14),
                            QColor(148, 103, 189), QColor(140, 86, 75)};
  auto xAt = [&](std::size_t i) {
    return plot.left() + (nmax <= 1 ? plot.width() / 2.0 : static_cast<double>(i) * plot.width() / static_cast<double>(nmax - 1));
  };
  for (std::size_t i = 0; i < nmax; i += std::max<std::size_t>(1, nmax / 10))
    p.drawText(QRectF(xAt(i) - 30, plot.bottom() + 5, 60, 30), Qt::AlignHCenter, QString::number(i + 1));
  int idx = 0;
  std::set<std::string> filters;
  for (const auto& row : rows) {
    const auto& v = series(row);
    if (v.empty()) continue;
    const auto fi =
        static_cast<std::size_t>(std::distance(filters.begin(), filters.insert(row.filter).first));
    QPen pen(colours[fi % 6], 3);
    if (row.sensor != rows.front().sensor) pen.setStyle(Qt::DashLine);
    p.setPen(pen);
    QPainterPath path;
    for (std::size_t i = 0; i < v.size(); ++i) {
      const QPointF pt(xAt(i), plot.bottom() - v[i] / ymax * plot.height());
      if (i == 0) path.moveTo(pt);
      else path.lineTo(pt);
    }
    p.drawPath(path);
    p.drawLine(plot.right() + 20, top + 20 + idx * 34, plot.right() + 70, top + 20 + idx * 34);
    p.setPen(Qt::black);
    p.drawText(plot.right() + 80, top + 28 + idx * 34,
               QString::fromStdString(row.sensor + " · " + row.filter));
    ++idx;
  }
  return img;
}

}  // namespace

core::Result<ReportInputs> collectReportInputs(const std::string& src) {
  ReportInputs in;
  in.source = src;
  std::error_code ec;
  if (!fs::exists(src, ec)) return core::fail(src + ": no such file or folder");
  if (fs::is_regular_file(src, ec)) {
    if (!isSqlite(src)) return core::fail(src + ": not a session file (expected a *.gimbal session or a folder of results)");
    auto reader = core::session::SessionReader::open(src);
    if (!reader) return std::unexpected(reader.error());
    const auto& meta = reader->meta();
    in.title = "GimbalLab session report";
    in.notes.push_back("Session " + fs::path(src).filename().string() + ", sensor " + meta.sensor_id + ", operator " +
                       meta.operator_name + ", protocol " + meta.protocol);
    for (const auto& r : reader->results()) {
      json j;
      try {
        j = json::parse(r.json);
      } catch (const std::exception&) {
        in.notes.push_back("result '" + r.name + "' is not valid JSON; left out");
        continue;
      }
      if (r.kind == "calibration" || looksLikeCalibration(j)) {
        const json cal = j.contains("calibration") ? j.at("calibration") : j;
        auto c = core::calibration::calibrationFromJson(cal, src + " result " + r.name);
        if (!c) {
          in.notes.push_back(c.error().message);
          continue;
        }
        in.calibrations.push_back({r.name, c->info, j.contains("quality") ? j.at("quality") : json()});
      } else if (r.kind == "evaluation" || looksLikeEvaluation(j)) {
        if (auto e = ev::resultFromJson(j, src + " result " + r.name); e)
          in.evaluations.push_back({r.name, j});
        else
          in.notes.push_back(e.error().message + "; left out");
      }
    }
    for (const auto& n : reader->notes()) in.notes.push_back("Note: " + n.text);
  } else {
    std::vector<fs::path> files;
    for (auto it = fs::recursive_directory_iterator(src, ec); it != fs::recursive_directory_iterator(); it.increment(ec)) {
      if (ec) break;
      if (it->is_regular_file() && it->path().extension() == ".json") files.push_back(it->path());
    }
    std::sort(files.begin(), files.end());
    for (const auto& f : files) {
      std::ifstream s(f);
      json j;
      try {
        s >> j;
      } catch (const std::exception&) {
        continue;  // not JSON: not ours
      }
      const std::string rel = fs::relative(f, src, ec).string();
      if (looksLikeCalibration(j)) {
        auto c = core::calibration::calibrationFromJson(j, f.string());
        if (!c) {
          in.notes.push_back(c.error().message);
          continue;
        }
        json quality;
        fs::path q = f;
        q.replace_extension(".quality.json");
        if (fs::exists(q, ec)) {
          std::ifstream qs(q);
          try {
            qs >> quality;
          } catch (const std::exception&) {
            quality = json();
            in.notes.push_back(
                q.string() +
                ": not valid JSON; the calibration is shown without its quality figures");
          }
        }
        in.calibrations.push_back({rel, c->info, quality});
      } else if (looksLikeEvaluation(j)) {
        if (auto e = ev::resultFromJson(j, f.string()); e)
          in.evaluations.push_back({rel, j});
        else
          in.notes.push_back(e.error().message + "; left out");
      }
    }
  }
  if (in.calibrations.empty() && in.evaluations.empty())
    return core::fail(src + ": no calibration or evaluation results found (expected imucal calibration JSON or "
                            "summary.json files)");
  return in;
}

core::Result<void> writeReportPdf(const ReportInputs& in, const std::string& pdf_path) {
  QTextDocument doc;
  doc.setDefaultStyleSheet(QStringLiteral(
      "body { font-family: 'DejaVu Sans'; font-size: 9pt; } h1 { font-size: 18pt; color: #1f3a5f; } "
      "h2 { font-size: 13pt; color: #1f3a5f; margin-top: 18px; } h3 { font-size: 10pt; } "
      "table.t { border-collapse: collapse; } table.t td, table.t th { border: 1px solid #999; padding: 3px 6px; } "
      "table.t th { background: #e8eef5; } td.num { text-align: right; font-family: 'DejaVu Sans Mono'; } "
      "table.m td { padding: 1px 6px; } td.mn { font-weight: bold; vertical-align: middle; } .note { color: #555; }"));
  QString html = QStringLiteral("<h1>%1</h1>").arg(esc(in.title));
  html += QStringLiteral("<p class='note'>Source: %1<br>Created %2 UTC by GimbalLab %3</p>")
              .arg(esc(in.source), QDateTime::currentDateTimeUtc().toString(Qt::ISODate), QStringLiteral(GIMBALLAB_VERSION));
  for (const auto& n : in.notes) html += QStringLiteral("<p class='note'>%1</p>").arg(esc(n));

  if (!in.calibrations.empty()) html += QStringLiteral("<h2>Calibrations</h2>");
  for (const auto& c : in.calibrations) {
    const auto& i = c.info;
    html += QStringLiteral("<h3>%1</h3><p class='note'>%2 calibration, from %3 / %4 to %5 / %6%7</p>")
                .arg(esc(c.name), esc(std::string(core::calibration::calTypeName(i.cal_type))),
                     esc(i.from_acc_unit.value_or("?")), esc(i.from_gyr_unit.value_or("?")), esc(i.acc_unit),
                     esc(i.gyr_unit), i.comment ? QStringLiteral(", ") + esc(*i.comment) : QString());
    html += QStringLiteral("<table><tr><td>") + matrixHtml("K_a", i.K_a, 5) + QStringLiteral("</td><td>") +
            matrixHtml("R_a", i.R_a, 5) + QStringLiteral("</td></tr><tr><td>") + matrixHtml("K_g", i.K_g, 5) +
            QStringLiteral("</td><td>") + matrixHtml("R_g", i.R_g, 5) + QStringLiteral("</td></tr><tr><td>") +
            matrixHtml("K_ga", i.K_ga, 6) + QStringLiteral("</td><td></td></tr></table>");
    std::vector<std::string> problems;
    const cal::CalibrationOutcome outcome = outcomeOf(c, problems);
    for (const auto& n : problems) html += QStringLiteral("<p class='note'>%1</p>").arg(esc(n));
    html += tableHtml(cal::calibrationTable(outcome));
    if (outcome.graded && !outcome.result.quality.statics.empty())
      html += tableHtml(cal::sectionQualityTable(outcome));
  }

  int chart = 0;
  if (!in.evaluations.empty()) html += QStringLiteral("<h2>Orientation evaluations</h2>");
  for (const auto& e : in.evaluations) {
    auto r = ev::resultFromJson(e.summary, e.name);
    if (!r) {
      html += QStringLiteral("<h3>%1</h3><p class='note'>%2</p>")
                  .arg(esc(e.name), esc(r.error().message));
      continue;
    }
    const core::ResultTable table = evaluationTableOf(*r);
    html += QStringLiteral("<h3>%1 (%2)</h3>").arg(esc(table.title), esc(e.name));
    html += tableHtml(table);
    bool series = false;
    for (const auto& row : r->table) series = series || !row.pitch.per_step_rmse_deg.empty();
    if (series) {
      const bool roll = r->axis == "roll";
      const QImage img =
          stepChart(r->table, roll,
                    QObject::tr("%1 error per step, RMSE over repetitions")
                        .arg(roll ? QStringLiteral("Roll") : QStringLiteral("Pitch")));
      const QUrl url(QStringLiteral("chart%1.png").arg(chart++));
      doc.addResource(QTextDocument::ImageResource, url, img);
      html += QStringLiteral("<p><img src='%1' width='620'></p>").arg(url.toString());
    }
  }
  doc.setHtml(html);

  QPdfWriter writer(QString::fromStdString(pdf_path));
  writer.setPageSize(QPageSize(QPageSize::A4));
  writer.setPageMargins(QMarginsF(15, 15, 15, 15), QPageLayout::Millimeter);
  writer.setResolution(300);
  writer.setTitle(QString::fromStdString(in.title));
  writer.setCreator(QStringLiteral("GimbalLab " GIMBALLAB_VERSION));
  for (const auto& c : in.calibrations) {
    auto text = core::calibration::calibrationToJsonString(c.info);
    if (text) writer.addFileAttachment(QString::fromStdString(fs::path(c.name).filename().string()),
                                       QByteArray::fromStdString(*text), QStringLiteral("application/json"));
  }
  QPainter painter;
  if (!painter.begin(&writer)) return core::fail(pdf_path + ": cannot write the PDF (folder missing or not writable?)");
  doc.documentLayout()->setPaintDevice(&writer);
  doc.setPageSize(writer.pageLayout().paintRectPixels(writer.resolution()).size());
  painter.end();
  doc.print(&writer);
  if (!QFile::exists(QString::fromStdString(pdf_path))) return core::fail(pdf_path + ": the PDF was not written");
  return {};
}

core::Result<void> writeReportCsv(const ReportInputs& in, const std::string& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec)
    return core::fail(core::ErrorKind::Io, dir + ": cannot create folder (" + ec.message() + ")",
                      {dir});
  core::ResultTable entries;
  entries.title = "Calibration matrices and biases, one row per entry";
  entries.headers = entries.keys = {"calibration", "matrix", "row", "col", "value"};
  for (const auto& c : in.calibrations) {
    const auto& i = c.info;
    const std::pair<const char*, const Eigen::Matrix3d*> ms[] = {
        {"K_a", &i.K_a}, {"R_a", &i.R_a}, {"K_g", &i.K_g}, {"R_g", &i.R_g}, {"K_ga", &i.K_ga}};
    for (const auto& [name, m] : ms)
      for (int r = 0; r < 3; ++r)
        for (int k = 0; k < 3; ++k)
          entries.addRow({core::Cell::label(c.name), core::Cell::label(name), core::Cell::integer(r),
                          core::Cell::integer(k), core::Cell::number((*m)(r, k), 6)});
    for (const auto& [name, v] : {std::pair{"b_a", &i.b_a}, std::pair{"b_g", &i.b_g}})
      for (int r = 0; r < 3; ++r)
        entries.addRow({core::Cell::label(c.name), core::Cell::label(name), core::Cell::integer(r),
                        core::Cell::integer(0), core::Cell::number((*v)(r), 6)});
  }
  if (auto w = core::writeCsv(entries, (fs::path(dir) / "calibrations.csv").string()); !w) return w;
  std::set<std::string> written;
  for (const auto& e : in.evaluations) {
    auto r = ev::resultFromJson(e.summary, e.name);
    if (!r) return std::unexpected(r.error());
    std::string stem = r->protocol.empty() ? std::string("evaluation") : r->protocol;
    for (char& ch : stem)
      if (ch == '/' || ch == '\\') ch = '_';
    std::string name = stem + "_summary.csv";
    for (int k = 2; !written.insert(name).second; ++k)
      name = stem + "_" + std::to_string(k) + "_summary.csv";
    if (auto w = core::writeCsv(ev::summaryTable(*r), (fs::path(dir) / name).string()); !w) return w;
  }
  return {};
}

}  // namespace gimballab::ui
