#pragma once
/// \file result_table_view.hpp
/// A core::ResultTable (the one result model of docs/ARCHITECTURE.md) in a
/// QTableWidget: headers, display text, numbers right-aligned, the CSV key as tool tip.
class QTableWidget;

namespace gimballab::core {
struct ResultTable;
}

namespace gimballab::ui {

/// Replaces the contents of `w` with `t`.
void showResultTable(QTableWidget* w, const core::ResultTable& t);

}  // namespace gimballab::ui
