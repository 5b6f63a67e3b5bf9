#pragma once
// Test-side reader of imucal's annotated session CSV (part,samples,acc_x..gyr_z; raw LSB), kept
// independent of core/io so the calibration tests have their own oracle for the sections.
// Rows are put in time order by the `samples` column; sections are the runs of `part`.
#include <algorithm>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "core/calibration/ferraris_sections.hpp"
#include "core/recording.hpp"

namespace gimballab::test {

struct AnnotatedSession {
  core::Recording rec;
  core::calibration::FerrarisSections sections;
  bool ok = false;
};

inline AnnotatedSession readAnnotatedSession(const std::string& path, double rate_hz = 204.8) {
  AnnotatedSession out;
  std::ifstream in(path);
  if (!in) return out;
  std::string line;
  std::getline(in, line);
  struct Row {
    std::string part;
    long sample;
    double v[6];
  };
  std::vector<Row> rows;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    std::stringstream ss(line);
    Row r;
    std::string cell;
    std::getline(ss, r.part, ',');
    std::getline(ss, cell, ',');
    r.sample = std::stol(cell);
    for (double& v : r.v) {
      std::getline(ss, cell, ',');
      v = std::stod(cell);
    }
    rows.push_back(r);
  }
  std::stable_sort(rows.begin(), rows.end(),
                   [](const Row& a, const Row& b) { return a.sample < b.sample; });
  out.rec.units = {"a.u.", "a.u."};
  out.rec.rate_hz = rate_hz;
  out.rec.format = "csv";
  out.rec.source_path = path;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    out.rec.t_s.push_back(static_cast<double>(i) / rate_hz);
    out.rec.acc_m_s2.emplace_back(rows[i].v[0], rows[i].v[1], rows[i].v[2]);
    out.rec.gyr_rad_s.emplace_back(rows[i].v[3], rows[i].v[4], rows[i].v[5]);
  }
  std::size_t start = 0;
  for (std::size_t i = 1; i <= rows.size(); ++i) {
    if (i == rows.size() || rows[i].part != rows[start].part) {
      out.sections.set(rows[start].part, {start, i});
      start = i;
    }
  }
  out.ok = !rows.empty();
  return out;
}

}  // namespace gimballab::test
