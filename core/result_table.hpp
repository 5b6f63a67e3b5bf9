#pragma once
/// \file result_table.hpp
/// One table model for every result GimbalLab shows or writes (evaluation tables, per-step
/// errors, calibrations): a title, column headers, rows of display text with the numbers
/// behind them, and notes that say what the numbers are. The wizard, the workspaces, the CLI
/// and the report render the same table; CSV files are written from it by one writer.
///
/// Display text uses fixed decimals (3 for angles in deg, 4 for g and quaternion parts) and a
/// '.' decimal point whatever the locale; the numbers are kept as doubles so that CSV files
/// carry full precision (shortest text that reads back to the same double).
///
/// It lives at the root of core, beside Recording, because every module that produces results
/// (calibration, evaluation) builds one.
#include <charconv>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "core/result.hpp"

namespace gimballab::core {

/// One cell: the text shown and, for numbers, the value (NaN for text cells).
struct Cell {
  std::string text;
  double value = std::numeric_limits<double>::quiet_NaN();

  /// A text cell.
  static Cell label(std::string s) { return Cell{std::move(s)}; }
  /// A number shown with `decimals` fixed decimals.
  static Cell number(double v, int decimals);
  /// A whole number (counts, step and repetition numbers).
  static Cell integer(long long v) { return Cell{std::to_string(v), static_cast<double>(v)}; }
};

/// A result table.
struct ResultTable {
  std::string title;                           ///< what the table is, one line
  std::vector<std::string> headers;            ///< column headers for display, with units
  std::vector<std::string> keys;               ///< CSV column names; empty: the headers
  std::vector<std::vector<std::string>> rows;  ///< display text, one entry per column
  std::vector<std::vector<double>> values;     ///< same shape; NaN for text cells
  std::vector<std::string> notes;              ///< lines saying what the numbers are

  /// Appends a row (padded with empty text cells to the number of headers).
  void addRow(std::vector<Cell> cells) {
    while (cells.size() < headers.size()) cells.emplace_back();
    std::vector<std::string> text;
    std::vector<double> nums;
    text.reserve(cells.size());
    nums.reserve(cells.size());
    for (auto& c : cells) {
      text.push_back(std::move(c.text));
      nums.push_back(c.value);
    }
    rows.push_back(std::move(text));
    values.push_back(std::move(nums));
  }
  /// True when cell (row, col) holds a number.
  bool isNumber(std::size_t row, std::size_t col) const {
    return row < values.size() && col < values[row].size() && !std::isnan(values[row][col]);
  }
  /// The notes joined by newlines (each line ends with '\n'), as the wizard shows them.
  std::string notesText() const {
    std::string s;
    for (const auto& n : notes) s += n + '\n';
    return s;
  }
};

/// `v` with `decimals` fixed decimals and a '.' decimal point ("-0.000" is written "0.000";
/// "nan", "inf", "-inf" for non-finite values).
inline std::string formatFixed(double v, int decimals) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[512];  // fixed notation of the largest doubles needs 309 digits
  const auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::fixed, decimals);
  if (r.ec != std::errc()) return "nan";
  std::string s(buf, r.ptr);
  if (s.front() == '-' && s.find_first_not_of("-0.") == std::string::npos) s.erase(0, 1);
  return s;
}

inline Cell Cell::number(double v, int decimals) { return Cell{formatFixed(v, decimals), v}; }
/// The shortest text that reads back to `v` exactly, '.' decimal point ("nan", "inf" for
/// non-finite values).
std::string formatShortest(double v);

/// The table as CSV (RFC 4180 quoting: fields with a comma, a quote, CR or LF are quoted,
/// quotes doubled; LF line ends): the header line (keys, else headers), then one line per row
/// with numbers at full precision and text as shown.
std::string csvText(const ResultTable& t);
/// One CSV field, quoted when needed.
std::string csvField(const std::string& s);

/// The table as tab-separated text (header line, then the display text of each row), what a
/// "Copy" puts on the clipboard.
std::string tsvText(const ResultTable& t);

/// The table as aligned plain text for a terminal: the title, the headers, the rows (numbers
/// right-aligned) and the notes.
std::string plainText(const ResultTable& t);

/// Writes `text` to `path` atomically: writeFileAtomic (core/atomic_file.hpp), the one writer
/// of whole files. On error (ErrorKind::Io, naming the path) no temporary file is left and an
/// existing file at `path` is unchanged.
Result<void> writeTextFileAtomic(const std::string& path, const std::string& text);

/// Writes csvText(t) to `path` atomically (see writeTextFileAtomic).
Result<void> writeCsv(const ResultTable& t, const std::string& path);

}  // namespace gimballab::core
