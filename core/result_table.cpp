#include "core/result_table.hpp"

#include "core/atomic_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>

namespace gimballab::core {

namespace {

/// Column widths of the display text (headers included).
std::vector<std::size_t> widths(const ResultTable& t) {
  std::size_t n = t.headers.size();
  for (const auto& r : t.rows) n = std::max(n, r.size());
  std::vector<std::size_t> w(n, 0);
  for (std::size_t c = 0; c < t.headers.size(); ++c) w[c] = t.headers[c].size();
  for (const auto& r : t.rows)
    for (std::size_t c = 0; c < r.size(); ++c) w[c] = std::max(w[c], r[c].size());
  return w;
}

}  // namespace

std::string formatShortest(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return r.ec == std::errc() ? std::string(buf, r.ptr) : std::string("nan");
}

std::string csvField(const std::string& s) {
  if (s.find_first_of(",\"\r\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) {
    if (c == '"') q += '"';
    q += c;
  }
  return q + '"';
}

std::string csvText(const ResultTable& t) {
  const auto& head = t.keys.empty() ? t.headers : t.keys;
  std::string s;
  for (std::size_t c = 0; c < head.size(); ++c) s += (c ? "," : "") + csvField(head[c]);
  s += '\n';
  for (std::size_t r = 0; r < t.rows.size(); ++r) {
    for (std::size_t c = 0; c < t.rows[r].size(); ++c) {
      if (c) s += ',';
      s += t.isNumber(r, c) ? formatShortest(t.values[r][c]) : csvField(t.rows[r][c]);
    }
    s += '\n';
  }
  return s;
}

std::string tsvText(const ResultTable& t) {
  const auto clean = [](std::string s) {
    std::replace_if(
        s.begin(), s.end(), [](char c) { return c == '\t' || c == '\n' || c == '\r'; }, ' ');
    return s;
  };
  std::string s;
  for (std::size_t c = 0; c < t.headers.size(); ++c) s += (c ? "\t" : "") + clean(t.headers[c]);
  s += '\n';
  for (const auto& row : t.rows) {
    for (std::size_t c = 0; c < row.size(); ++c) s += (c ? "\t" : "") + clean(row[c]);
    s += '\n';
  }
  return s;
}

std::string plainText(const ResultTable& t) {
  const auto w = widths(t);
  const auto pad = [](const std::string& s, std::size_t width, bool right) {
    const std::string fill(width > s.size() ? width - s.size() : 0, ' ');
    return right ? fill + s : s + fill;
  };
  std::string s;
  if (!t.title.empty()) s += t.title + '\n';
  for (std::size_t c = 0; c < t.headers.size(); ++c) {
    bool right = !t.rows.empty();
    for (std::size_t r = 0; r < t.rows.size(); ++r) right = right && t.isNumber(r, c);
    s += (c ? "  " : "") + pad(t.headers[c], w[c], right);
  }
  s += '\n';
  for (std::size_t r = 0; r < t.rows.size(); ++r) {
    for (std::size_t c = 0; c < t.rows[r].size(); ++c)
      s += (c ? "  " : "") + pad(t.rows[r][c], w[c], t.isNumber(r, c));
    s += '\n';
  }
  for (const auto& n : t.notes) s += n + '\n';
  return s;
}

Result<void> writeTextFileAtomic(const std::string& path, const std::string& text) {
  return writeFileAtomic(path, text);
}

Result<void> writeCsv(const ResultTable& t, const std::string& path) {
  return writeTextFileAtomic(path, csvText(t));
}

}  // namespace gimballab::core
