#include "ui/result_table_view.hpp"

#include <QHeaderView>
#include <QTableWidget>

#include "core/result_table.hpp"

namespace gimballab::ui {

void showResultTable(QTableWidget* w, const core::ResultTable& t) {
  w->clear();
  w->setColumnCount(static_cast<int>(t.headers.size()));
  QStringList headers;
  for (const auto& h : t.headers) headers << QString::fromStdString(h);
  w->setHorizontalHeaderLabels(headers);
  for (std::size_t c = 0; c < t.keys.size() && c < t.headers.size(); ++c)
    w->horizontalHeaderItem(static_cast<int>(c))->setToolTip(QString::fromStdString(t.keys[c]));
  w->setRowCount(static_cast<int>(t.rows.size()));
  for (std::size_t r = 0; r < t.rows.size(); ++r)
    for (std::size_t c = 0; c < t.rows[r].size(); ++c) {
      auto* item = new QTableWidgetItem(QString::fromStdString(t.rows[r][c]));
      if (t.isNumber(r, c)) item->setTextAlignment(Qt::AlignRight | Qt::AlignVCenter);
      item->setFlags(item->flags() & ~Qt::ItemIsEditable);
      w->setItem(static_cast<int>(r), static_cast<int>(c), item);
    }
  w->horizontalHeader()->setSectionResizeMode(QHeaderView::ResizeToContents);
  w->horizontalHeader()->setStretchLastSection(true);
}

}  // namespace gimballab::ui
