#include "ui/report_layout.hpp"

#include <QFontMetricsF>
#include <QPageLayout>
#include <QPdfWriter>
#include <QTextOption>
#include <algorithm>
#include <cmath>
#include <memory>
#include <qcustomplot.h>

#include "core/evaluation/bootstrap.hpp"
#include "core/evaluation/evaluation_tables.hpp"
#include "core/protocols/protocol.hpp"
#include "ui/report_charts.hpp"

namespace gimballab::ui {

std::vector<core::ResultTable> evaluationReportTables(const core::evaluation::EvaluationResult& r,
                                                      const nlohmann::json& summary,
                                                      std::vector<std::string>* notes) {
  namespace ev = core::evaluation;
  const auto protocol = core::protocols::findProtocol(r.protocol);
  if (summary.is_object() && summary.contains("confidence_intervals")) {
    auto ci = ev::intervalsFromJson(summary["confidence_intervals"]);
    if (ci) {
      std::vector<core::ResultTable> out;
      out.push_back(protocol ? ev::evaluationTable(r, *protocol, *ci)
                             : ev::evaluationTable(r, *ci));
      if (!ci->comparisons.empty()) out.push_back(ev::comparisonTable(*ci));
      return out;
    }
    if (notes) notes->push_back("the confidence intervals were left out: " + ci.error().message);
  }
  return {protocol ? ev::evaluationTable(r, *protocol) : ev::evaluationTable(r)};
}

namespace {

QFont font(double pt, bool bold = false, bool mono = false) {
  QFont f(mono ? QStringLiteral("DejaVu Sans Mono") : QStringLiteral("DejaVu Sans"));
  f.setPointSizeF(pt);
  f.setBold(bold);
  // No ligatures: "fi" stays two letters, so the PDF's text reads back (and searches) as written.
  f.setStyleStrategy(QFont::PreferNoShaping);
  return f;
}

constexpr double kBodyPt = 9.0;
constexpr double kNotePt = 7.5;
constexpr double kMonoPt = 6.5;
constexpr double kTablePt = 8.0;
constexpr double kTableMinPt = 6.0;

/// Column widths, fonts and row heights of a table laid out for a given width.
struct TableGeometry {
  QFont cell, head, caption;
  std::vector<double> col;
  double header_h = 0, caption_h = 0, cont_h = 0;
  std::vector<double> row_h;
  bool wrap = false;
};

}  // namespace

ReportDocument::ReportDocument(QString title) : m_title(std::move(title)) {}

ReportDocument::Block ReportDocument::block(Block::Kind kind) {
  Block b;
  b.kind = kind;
  return b;
}

void ReportDocument::titleBlock(const QString& title, const QStringList& summary) {
  Block b;
  b.kind = Block::Kind::Title;
  b.text = title;
  b.lines = summary;
  m_blocks.push_back(std::move(b));
}
void ReportDocument::contents() { m_blocks.push_back(block(Block::Kind::Contents)); }
void ReportDocument::heading(int level, const QString& text, bool in_contents) {
  Block b;
  b.kind = Block::Kind::Heading;
  b.level = level;
  b.text = text;
  b.flag = in_contents;
  m_blocks.push_back(std::move(b));
}
void ReportDocument::paragraph(const QString& text, bool note) {
  Block b;
  b.kind = Block::Kind::Paragraph;
  b.text = text;
  b.flag = note;
  m_blocks.push_back(std::move(b));
}
void ReportDocument::table(const core::ResultTable& t) {
  Block b;
  b.kind = Block::Kind::Table;
  b.table = t;
  m_blocks.push_back(std::move(b));
  for (const auto& n : t.notes) paragraph(QString::fromStdString(n), true);
}
void ReportDocument::chart(std::function<void(QCustomPlot*, const ChartStyle&)> build, double height_pt) {
  Block b;
  b.kind = Block::Kind::Chart;
  b.build = std::move(build);
  b.height_pt = height_pt;
  m_blocks.push_back(std::move(b));
}
void ReportDocument::monospace(const QString& text) {
  Block b;
  b.kind = Block::Kind::Mono;
  b.lines = text.split(QLatin1Char('\n'));
  while (!b.lines.isEmpty() && b.lines.back().isEmpty()) b.lines.pop_back();
  m_blocks.push_back(std::move(b));
}
void ReportDocument::pageBreak() { m_blocks.push_back(block(Block::Kind::Break)); }

core::Result<int> ReportDocument::write(QPdfWriter& writer, const std::string& where) {
  QCPPainter painter;
  if (!painter.begin(&writer))
    return core::fail(core::ErrorKind::Io, where + ": cannot write the PDF (folder missing or not writable?)",
                      {where});
  const double u = writer.resolution() / 72.0;  // device pixels per point
  const QSizeF paint = writer.pageLayout().paintRectPixels(writer.resolution()).size();
  const double header_h = 20 * u, footer_h = 20 * u;
  const QRectF body(0, header_h, paint.width(), paint.height() - header_h - footer_h);
  const double W = body.width();
  const double gap = 6 * u;
  auto fm = [&](const QFont& f) { return QFontMetricsF(f, &writer); };
  auto textHeight = [&](const QFont& f, const QString& s, double width) {
    return fm(f).boundingRect(QRectF(0, 0, width, 1e9), Qt::TextWordWrap, s).height();
  };
  const double pad = 2.5 * u;

  // Tables: natural widths; smaller text until it fits; then wrapped cells.
  auto tableGeometry = [&](const core::ResultTable& t) {
    TableGeometry g;
    const std::size_t nc = t.headers.size();
    auto widths = [&](const QFont& cf, const QFont& hf, std::vector<double>& nat, std::vector<double>& minw) {
      nat.assign(nc, 0.0);
      minw.assign(nc, 0.0);
      for (std::size_t c = 0; c < nc; ++c) {
        const QString h = QString::fromStdString(t.headers[c]);
        nat[c] = fm(hf).horizontalAdvance(h);
        for (const auto& word : h.split(QLatin1Char(' '), Qt::SkipEmptyParts))
          minw[c] = std::max(minw[c], fm(hf).horizontalAdvance(word));
        for (std::size_t r = 0; r < t.rows.size(); ++r) {
          if (c >= t.rows[r].size()) continue;
          const double w = fm(cf).horizontalAdvance(QString::fromStdString(t.rows[r][c]));
          nat[c] = std::max(nat[c], w);
          minw[c] = std::max(minw[c], t.isNumber(r, c) ? w : std::min(w, 60 * u));
        }
        nat[c] += 2 * pad;
        minw[c] += 2 * pad;
      }
    };
    std::vector<double> nat, minw;
    double pt = kTablePt;
    for (;; pt -= 0.5) {
      g.cell = font(pt);
      g.head = font(pt, true);
      widths(g.cell, g.head, nat, minw);
      double sum = 0, summin = 0;
      for (std::size_t c = 0; c < nc; ++c) sum += nat[c], summin += minw[c];
      if (sum <= W) {
        g.col = nat;
        break;
      }
      if (summin <= W && pt <= kTableMinPt + 1.0) {
        // Wrap headers (and long text cells): give each column its minimum, share the rest.
        g.col = minw;
        const double extra = W - summin;
        double want = 0;
        for (std::size_t c = 0; c < nc; ++c) want += nat[c] - minw[c];
        for (std::size_t c = 0; c < nc; ++c) g.col[c] += want > 0 ? extra * (nat[c] - minw[c]) / want : 0;
        g.wrap = true;
        break;
      }
      if (pt <= kTableMinPt) {
        // Still too wide: scale every column down and let the cells wrap anywhere.
        g.col = minw;
        for (auto& w : g.col) w *= W / summin;
        g.wrap = true;
        break;
      }
    }
    g.caption = font(kTablePt + 0.5, true);
    g.caption_h = t.title.empty() ? 0 : textHeight(g.caption, QString::fromStdString(t.title), W) + 2 * u;
    g.cont_h = fm(font(kNotePt)).height() + 2 * u;
    const auto flags = Qt::TextWordWrap | Qt::TextWrapAnywhere;
    for (std::size_t c = 0; c < nc; ++c)
      g.header_h = std::max(g.header_h, fm(g.head).boundingRect(QRectF(0, 0, g.col[c] - 2 * pad, 1e9),
                                                                 Qt::TextWordWrap, QString::fromStdString(t.headers[c])).height());
    g.header_h += 2 * pad;
    for (const auto& row : t.rows) {
      double h = fm(g.cell).height();
      if (g.wrap)
        for (std::size_t c = 0; c < nc && c < row.size(); ++c)
          h = std::max(h, fm(g.cell).boundingRect(QRectF(0, 0, g.col[c] - 2 * pad, 1e9), flags,
                                                  QString::fromStdString(row[c])).height());
      g.row_h.push_back(h + 2 * pad);
    }
    return g;
  };

  // Heights.
  std::vector<TableGeometry> geo(m_blocks.size());
  std::vector<double> height(m_blocks.size(), 0.0);
  int contents_entries = 0;
  for (const auto& b : m_blocks)
    if (b.kind == Block::Kind::Heading && b.flag) ++contents_entries;
  const double contents_line = fm(font(kBodyPt)).height() * 1.35;
  const double mono_line = fm(font(kMonoPt, false, true)).height();
  for (std::size_t i = 0; i < m_blocks.size(); ++i) {
    const auto& b = m_blocks[i];
    switch (b.kind) {
      case Block::Kind::Title: {
        double h = textHeight(font(20, true), b.text, W) + 10 * u;
        for (const auto& l : b.lines) h += textHeight(font(10), l, W) + 3 * u;
        height[i] = h + 10 * u;
        break;
      }
      case Block::Kind::Contents:
        height[i] = textHeight(font(13, true), QObject::tr("Contents"), W) + 6 * u + contents_entries * contents_line;
        break;
      case Block::Kind::Heading:
        height[i] = textHeight(font(b.level == 1 ? 14 : 11, true), b.text, W) + (b.level == 1 ? 10 : 6) * u;
        break;
      case Block::Kind::Paragraph:
        height[i] = textHeight(font(b.flag ? kNotePt : kBodyPt), b.text, W) + 3 * u;
        break;
      case Block::Kind::Table: geo[i] = tableGeometry(b.table); break;
      case Block::Kind::Chart: height[i] = b.height_pt * u; break;
      case Block::Kind::Mono: height[i] = mono_line * static_cast<double>(b.lines.size()); break;
      case Block::Kind::Break: break;
    }
  }
  // The least of block i that must share a page with a heading before it.
  std::function<double(std::size_t)> minStart = [&](std::size_t i) -> double {
    if (i >= m_blocks.size()) return 0.0;
    const auto& b = m_blocks[i];
    switch (b.kind) {
      case Block::Kind::Heading: return height[i] + minStart(i + 1);
      case Block::Kind::Paragraph:
        return height[i] + (i > 0 && m_blocks[i - 1].kind == Block::Kind::Heading ? minStart(i + 1) : 0.0);
      case Block::Kind::Table: {
        const auto& g = geo[i];
        double h = g.caption_h + g.header_h;
        for (std::size_t r = 0; r < std::min<std::size_t>(3, g.row_h.size()); ++r) h += g.row_h[r];
        return h;
      }
      case Block::Kind::Mono: return mono_line * std::min<double>(6, static_cast<double>(b.lines.size()));
      case Block::Kind::Break: return 0.0;
      default: return height[i];
    }
  };

  struct Piece {
    std::size_t block;
    int page;
    double y, h;
    std::size_t from = 0, to = 0;  // table rows / mono lines
    bool first = true;
  };
  std::vector<Piece> pieces;
  int page = 0;
  double y = body.top();
  const double bottom = body.bottom();
  auto newPage = [&] {
    ++page;
    y = body.top();
  };
  for (std::size_t i = 0; i < m_blocks.size(); ++i) {
    const auto& b = m_blocks[i];
    if (b.kind == Block::Kind::Break) {
      if (y > body.top()) newPage();
      continue;
    }
    if (b.kind == Block::Kind::Table) {
      const auto& g = geo[i];
      std::size_t r = 0;
      bool first = true;
      const std::size_t n = g.row_h.size();
      for (;;) {
        const double head = (first ? g.caption_h : g.cont_h) + g.header_h;
        std::size_t r1 = r;
        double used = 0;
        while (r1 < n && y + head + used + g.row_h[r1] <= bottom) used += g.row_h[r1++];
        const std::size_t need = first ? std::min<std::size_t>(3, n - r) : std::min<std::size_t>(1, n - r);
        if ((r1 - r < need || y + head > bottom) && y > body.top()) {
          newPage();
          continue;
        }
        if (r1 == r && r < n) used += g.row_h[r1++];  // a row taller than a page
        pieces.push_back({i, page, y, head + used, r, r1, first});
        y += head + used;
        r = r1;
        first = false;
        if (r >= n) break;
        newPage();
      }
      y += gap;
      continue;
    }
    if (b.kind == Block::Kind::Mono) {
      std::size_t l = 0;
      const std::size_t n = static_cast<std::size_t>(b.lines.size());
      bool first = true;
      while (l < n) {
        std::size_t fit = static_cast<std::size_t>(std::max(0.0, std::floor((bottom - y) / mono_line)));
        if (fit < std::min<std::size_t>(6, n - l) && y > body.top()) {
          newPage();
          continue;
        }
        fit = std::max<std::size_t>(fit, 1);
        const std::size_t l1 = std::min(n, l + fit);
        pieces.push_back({i, page, y, mono_line * static_cast<double>(l1 - l), l, l1, first});
        y += mono_line * static_cast<double>(l1 - l);
        l = l1;
        first = false;
        if (l < n) newPage();
      }
      y += gap;
      continue;
    }
    double need = height[i];
    if (b.kind == Block::Kind::Heading) need += minStart(i + 1);
    // A paragraph right under a heading introduces what follows: it stays with it too.
    if (b.kind == Block::Kind::Paragraph && i > 0 && m_blocks[i - 1].kind == Block::Kind::Heading)
      need += minStart(i + 1);
    if (y + need > bottom && y > body.top()) newPage();
    // A level-1 heading in the lower quarter starts a new page (keeps sections together).
    if (b.kind == Block::Kind::Heading && b.level == 1 && y > body.top() + 0.75 * body.height()) newPage();
    pieces.push_back({i, page, y, height[i]});
    y += height[i] + (b.kind == Block::Kind::Chart ? gap : 0.0);
  }
  const int pages = page + 1;

  // Contents entries and each page's running section title.
  struct Entry {
    QString text;
    int level, page;
  };
  std::vector<Entry> entries;
  std::vector<QString> section(static_cast<std::size_t>(pages));
  {
    // A page is headed by the section it starts in, or by the one opening at its top.
    QString current;
    int p = 0;
    bool top = true;
    for (const auto& pc : pieces) {
      const auto& b = m_blocks[pc.block];
      while (p < pc.page) {
        section[static_cast<std::size_t>(++p)] = current;
        top = true;
      }
      if (b.kind == Block::Kind::Heading) {
        if (b.flag) entries.push_back({b.text, b.level, pc.page});
        if (b.level == 1) {
          current = b.text;
          if (top) section[static_cast<std::size_t>(pc.page)] = current;
        }
      }
      top = false;
    }
    while (p + 1 < pages) section[static_cast<std::size_t>(++p)] = current;
  }

  // Painting.
  std::unique_ptr<QCustomPlot> plot;
  const QColor ink(20, 20, 20), grey(90, 90, 90), rule(150, 150, 150);
  int painted = -1;
  auto startPage = [&](int p) {
    while (painted < p) {
      if (painted >= 0) writer.newPage();
      ++painted;
      painter.setPen(QPen(rule, 0.5 * u));
      if (painted > 0) {
        painter.setFont(font(7.5));
        painter.setPen(grey);
        const QRectF hr(0, 0, W, header_h - 6 * u);
        painter.drawText(hr, Qt::AlignLeft | Qt::AlignBottom, m_title);
        painter.drawText(hr, Qt::AlignRight | Qt::AlignBottom,
                         fm(font(7.5)).elidedText(section[static_cast<std::size_t>(painted)], Qt::ElideRight, W * 0.55));
        painter.setPen(QPen(rule, 0.5 * u));
        painter.drawLine(QPointF(0, header_h - 4 * u), QPointF(W, header_h - 4 * u));
      }
      painter.setPen(QPen(rule, 0.5 * u));
      painter.drawLine(QPointF(0, body.bottom() + 4 * u), QPointF(W, body.bottom() + 4 * u));
      painter.setFont(font(8));
      painter.setPen(grey);
      {
        // "k / N", drawn word by word with a clear gap so that text extraction keeps the spaces.
        const QStringList words = {QString::number(painted + 1), QStringLiteral("/"), QString::number(pages)};
        const QFontMetricsF m = fm(font(8));
        const double space = m.horizontalAdvance(QLatin1Char(' ')) * 1.6;
        double width = 2 * space;
        for (const auto& w : words) width += m.horizontalAdvance(w);
        double x = (W - width) / 2;
        for (const auto& w : words) {
          painter.drawText(QRectF(x, body.bottom() + 6 * u, m.horizontalAdvance(w) + 1, footer_h - 6 * u),
                           Qt::AlignLeft | Qt::AlignTop, w);
          x += m.horizontalAdvance(w) + space;
        }
      }
    }
  };
  for (const auto& pc : pieces) {
    startPage(pc.page);
    const auto& b = m_blocks[pc.block];
    double y0 = pc.y;
    switch (b.kind) {
      case Block::Kind::Title: {
        painter.setPen(QColor(31, 58, 95));
        painter.setFont(font(20, true));
        const double th = textHeight(font(20, true), b.text, W);
        painter.drawText(QRectF(0, y0, W, th), Qt::TextWordWrap, b.text);
        y0 += th + 10 * u;
        painter.setPen(ink);
        painter.setFont(font(10));
        for (const auto& l : b.lines) {
          const double h = textHeight(font(10), l, W);
          painter.drawText(QRectF(0, y0, W, h), Qt::TextWordWrap, l);
          y0 += h + 3 * u;
        }
        break;
      }
      case Block::Kind::Contents: {
        painter.setPen(QColor(31, 58, 95));
        painter.setFont(font(13, true));
        const double th = textHeight(font(13, true), QObject::tr("Contents"), W);
        painter.drawText(QRectF(0, y0, W, th), QObject::tr("Contents"));
        y0 += th + 6 * u;
        for (const auto& e : entries) {
          const QFont f = font(kBodyPt, e.level == 1);
          painter.setFont(f);
          painter.setPen(ink);
          const double indent = e.level == 1 ? 0 : 14 * u;
          const QString num = QString::number(e.page + 1);
          const double nw = fm(f).horizontalAdvance(num);
          const QString text = fm(f).elidedText(e.text, Qt::ElideRight, W - indent - nw - 30 * u);
          const QRectF line(indent, y0, W - indent, contents_line);
          painter.drawText(line, Qt::AlignLeft | Qt::AlignVCenter, text);
          painter.drawText(line, Qt::AlignRight | Qt::AlignVCenter, num);
          painter.setPen(QPen(rule, 0.4 * u, Qt::DotLine));
          const double tx = indent + fm(f).horizontalAdvance(text) + 4 * u;
          painter.drawLine(QPointF(tx, y0 + contents_line * 0.7), QPointF(W - nw - 4 * u, y0 + contents_line * 0.7));
          y0 += contents_line;
        }
        break;
      }
      case Block::Kind::Heading: {
        const QFont f = font(b.level == 1 ? 14 : 11, true);
        painter.setFont(f);
        painter.setPen(QColor(31, 58, 95));
        const double top = (b.level == 1 ? 6 : 4) * u;
        painter.drawText(QRectF(0, y0 + top, W, pc.h - top), Qt::TextWordWrap, b.text);
        break;
      }
      case Block::Kind::Paragraph:
        painter.setFont(font(b.flag ? kNotePt : kBodyPt));
        painter.setPen(b.flag ? grey : ink);
        painter.drawText(QRectF(0, y0, W, pc.h), Qt::TextWordWrap, b.text);
        break;
      case Block::Kind::Chart: {
        // A fresh plot for each chart: nothing of the one before carries over.
        plot = std::make_unique<QCustomPlot>();
        plot->setAttribute(Qt::WA_DontShowOnScreen);
        ChartStyle style;
        style.paper = true;
        b.build(plot.get(), style);
        renderPlot(plot.get(), &painter, QRectF(0, y0, W, pc.h), QSizeF(W / u, pc.h / u));
        break;
      }
      case Block::Kind::Mono:
        painter.setFont(font(kMonoPt, false, true));
        painter.setPen(ink);
        for (std::size_t l = pc.from; l < pc.to; ++l) {
          painter.drawText(QRectF(0, y0, W, mono_line), Qt::AlignLeft | Qt::AlignVCenter,
                           b.lines[static_cast<int>(l)]);
          y0 += mono_line;
        }
        break;
      case Block::Kind::Table: {
        const auto& t = b.table;
        const auto& g = geo[pc.block];
        if (pc.first) {
          if (!t.title.empty()) {
            painter.setFont(g.caption);
            painter.setPen(ink);
            painter.drawText(QRectF(0, y0, W, g.caption_h), Qt::TextWordWrap, QString::fromStdString(t.title));
          }
          y0 += g.caption_h;
        } else {
          painter.setFont(font(kNotePt));
          painter.setPen(grey);
          painter.drawText(QRectF(0, y0, W, g.cont_h), Qt::AlignLeft | Qt::AlignVCenter,
                           QObject::tr("%1 (continued)").arg(QString::fromStdString(t.title)));
          y0 += g.cont_h;
        }
        double tw = 0;
        for (double w : g.col) tw += w;
        // Header.
        painter.fillRect(QRectF(0, y0, tw, g.header_h), QColor(232, 238, 245));
        painter.setFont(g.head);
        painter.setPen(ink);
        double x = 0;
        for (std::size_t c = 0; c < t.headers.size(); ++c) {
          painter.drawText(QRectF(x + pad, y0 + pad, g.col[c] - 2 * pad, g.header_h - 2 * pad),
                           Qt::TextWordWrap | Qt::AlignBottom | Qt::AlignLeft, QString::fromStdString(t.headers[c]));
          x += g.col[c];
        }
        const double table_top = y0;
        y0 += g.header_h;
        painter.setFont(g.cell);
        for (std::size_t r = pc.from; r < pc.to; ++r) {
          if ((r - pc.from) % 2 == 1) painter.fillRect(QRectF(0, y0, tw, g.row_h[r]), QColor(246, 247, 249));
          x = 0;
          painter.setPen(ink);
          for (std::size_t c = 0; c < t.headers.size(); ++c) {
            const QString s = c < t.rows[r].size() ? QString::fromStdString(t.rows[r][c]) : QString();
            const int align = (t.isNumber(r, c) ? Qt::AlignRight : Qt::AlignLeft) | Qt::AlignVCenter;
            painter.drawText(QRectF(x + pad, y0, g.col[c] - 2 * pad, g.row_h[r]),
                             align | (g.wrap ? (Qt::TextWordWrap | Qt::TextWrapAnywhere) : 0), s);
            x += g.col[c];
          }
          y0 += g.row_h[r];
        }
        painter.setPen(QPen(rule, 0.4 * u));
        painter.drawLine(QPointF(0, table_top), QPointF(tw, table_top));
        painter.drawLine(QPointF(0, table_top + g.header_h), QPointF(tw, table_top + g.header_h));
        painter.drawLine(QPointF(0, y0), QPointF(tw, y0));
        x = 0;
        for (std::size_t c = 0; c <= t.headers.size(); ++c) {
          painter.drawLine(QPointF(x, table_top), QPointF(x, y0));
          if (c < g.col.size()) x += g.col[c];
        }
        break;
      }
      case Block::Kind::Break: break;
    }
  }
  startPage(pages - 1);
  painter.end();
  return pages;
}

}  // namespace gimballab::ui
