#pragma once
/// \file report_layout.hpp
/// A paged document for the PDF report, laid out by hand on QPdfWriter's painter: headings
/// that stay with what follows them, tables that fit the text width (smaller text, then
/// wrapped cells) and continue on the next page under their repeated header, charts drawn as
/// vectors from QCustomPlot, a contents list with page numbers, a running header and a
/// "k / N" footer on every page.
#include <QString>
#include <QStringList>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/result.hpp"
#include "core/result_table.hpp"
#include "ui/report_charts.hpp"

class QCustomPlot;
class QPdfWriter;

namespace gimballab::core::evaluation {
struct EvaluationResult;
}

namespace gimballab::ui {

/// The tables of one stored evaluation for the report, in order: the thesis table (core
/// evaluationTable, titled with its protocol when the protocol is known) - when the summary
/// holds bootstrap intervals ("confidence_intervals" of `evaluate --ci`) with every RMSE's
/// interval, followed by the paired comparison of its filters (comparisonTable; none for a
/// single filter). Intervals that do not read back leave the plain table and a note naming the
/// problem in `notes`.
std::vector<core::ResultTable> evaluationReportTables(const core::evaluation::EvaluationResult& r,
                                                      const nlohmann::json& summary,
                                                      std::vector<std::string>* notes = nullptr);

class ReportDocument {
 public:
  /// `title` is the running header's left side on every page but the first.
  explicit ReportDocument(QString title);

  /// The first page's title and summary lines (large, then normal text).
  void titleBlock(const QString& title, const QStringList& summary);
  /// Where the contents list goes (every heading added with `in_contents`, with its page).
  void contents();
  /// A heading (level 1 or 2); never the last thing on a page.
  void heading(int level, const QString& text, bool in_contents = true);
  /// Word-wrapped text; `note` draws it smaller and grey.
  void paragraph(const QString& text, bool note = false);
  /// A result table: its title as caption, the header, the rows (numbers right-aligned), then
  /// its notes.
  void table(const core::ResultTable& t);
  /// A chart `height_pt` high across the text width; `build` fills the plot.
  void chart(std::function<void(QCustomPlot*, const ChartStyle&)> build, double height_pt);
  /// Preformatted text (JSON) in a small monospace font; may continue on the next page.
  void monospace(const QString& text);
  void pageBreak();

  /// Lays the document out and writes it to `writer`; returns the number of pages.
  core::Result<int> write(QPdfWriter& writer, const std::string& where);

 private:
  struct Block {
    enum class Kind { Title, Contents, Heading, Paragraph, Table, Chart, Mono, Break };
    Kind kind = Kind::Paragraph;
    QString text;
    QStringList lines;
    int level = 1;
    bool flag = false;  // in contents / note
    core::ResultTable table;
    std::function<void(QCustomPlot*, const ChartStyle&)> build;
    double height_pt = 0;
  };
  static Block block(Block::Kind kind);
  QString m_title;
  std::vector<Block> m_blocks;
};

}  // namespace gimballab::ui
