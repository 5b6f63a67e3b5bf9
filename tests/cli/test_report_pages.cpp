// The PDF report as a reader sees it: `report --json` on a simulated lab day (`demo`) and on a
// simulated guided session (`session run`), every page rendered with pdftoppm and read back
// with pdftotext: no page is blank, nothing is drawn into the page margins, every page has its
// "k / N" footer and every number of every table the report holds is in the PDF's text.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <sstream>

#include "cli_run.hpp"
#include "test_paths.hpp"
#include "ui/report_writer.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

using gimballab::test::cliPath;
using Shell = gimballab::test::CliRun;

Shell sh(const std::string& cmd) { return gimballab::test::runShell(cmd); }

std::string q(const fs::path& p) { return "'" + p.string() + "'"; }

struct Dir {
  fs::path path;
  explicit Dir(const std::string& name) : path(gimballab::test::tempPath("report_pages", name)) {
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~Dir() { fs::remove_all(path); }
};

/// A greyscale page from pdftoppm -gray (binary PGM).
struct Page {
  int w = 0, h = 0;
  std::vector<unsigned char> px;
  bool ink(int x, int y) const { return px[static_cast<std::size_t>(y) * w + x] < 200; }
  int inkIn(int x0, int y0, int x1, int y1) const {
    int n = 0;
    for (int y = std::max(0, y0); y < std::min(h, y1); ++y)
      for (int x = std::max(0, x0); x < std::min(w, x1); ++x) n += ink(x, y) ? 1 : 0;
    return n;
  }
};

Page readPgm(const fs::path& file) {
  Page p;
  std::ifstream f(file, std::ios::binary);
  std::string magic;
  int maxval = 0;
  f >> magic >> p.w >> p.h >> maxval;
  f.get();
  p.px.resize(static_cast<std::size_t>(p.w) * p.h);
  f.read(reinterpret_cast<char*>(p.px.data()), static_cast<std::streamsize>(p.px.size()));
  EXPECT_EQ(magic, "P5") << file;
  return p;
}

/// Writes the report of `source` with --json and checks its pages; returns the PDF's text.
std::string checkReport(const fs::path& source, const fs::path& dir, const std::set<std::string>& kinds) {
  const fs::path pdf = dir / "report.pdf";
  const Shell r = sh(gimballab::test::shellQuoted(cliPath()) + " report " + q(source) + " --out " + q(pdf) + " --json");
  EXPECT_EQ(r.code, 0) << r.out;
  const json j = json::parse(r.out, nullptr, false);
  EXPECT_FALSE(j.is_discarded()) << r.out;
  if (j.is_discarded()) return {};
  EXPECT_EQ(j.at("pdf"), pdf.string());
  const int pages = j.at("pages").get<int>();
  EXPECT_GE(pages, 2);
  std::set<std::string> seen;
  for (const auto& item : j.at("items")) {
    EXPECT_TRUE(item.contains("kind") && item.contains("source")) << item.dump();
    seen.insert(item.at("kind").get<std::string>());
  }
  EXPECT_EQ(seen, kinds);

  // Every page as a picture at 40 dpi (1 mm = 1.575 px). Margins of the report: 18 mm left and
  // right, 14 mm top, 12 mm bottom; header and footer sit inside them.
  const Shell ppm = sh("pdftoppm -gray -r 40 " + q(pdf) + " " + q(dir / "page"));
  EXPECT_EQ(ppm.code, 0) << "pdftoppm (poppler-utils, see install-deps.sh) is needed";
  const double mm = 40.0 / 25.4;
  for (int k = 1; k <= pages; ++k) {
    char name[32];
    std::snprintf(name, sizeof name, pages >= 10 ? "page-%02d.pgm" : "page-%d.pgm", k);
    const fs::path file = dir / name;
    EXPECT_TRUE(fs::exists(file)) << file;
    if (!fs::exists(file)) continue;
    const Page p = readPgm(file);
    EXPECT_NEAR(p.w, 210 * mm, 2);
    EXPECT_NEAR(p.h, 297 * mm, 2);
    const int left = static_cast<int>(14 * mm), top = static_cast<int>(10 * mm), bottom = static_cast<int>(8 * mm);
    EXPECT_EQ(p.inkIn(0, 0, left, p.h), 0) << "ink in the left margin of page " << k;
    EXPECT_EQ(p.inkIn(p.w - left, 0, p.w, p.h), 0) << "ink in the right margin of page " << k;
    EXPECT_EQ(p.inkIn(0, 0, p.w, top), 0) << "ink above the header of page " << k;
    EXPECT_EQ(p.inkIn(0, p.h - bottom, p.w, p.h), 0) << "ink below the footer of page " << k;
    // The body (between the header rule and the footer rule) holds something.
    const int body = p.inkIn(left, static_cast<int>(22 * mm), p.w - left, p.h - static_cast<int>(21 * mm));
    EXPECT_GT(body, 400) << "page " << k << " is (nearly) blank";
  }

  std::string text;
  for (int k = 1; k <= pages; ++k) {
    const Shell t = sh("pdftotext -f " + std::to_string(k) + " -l " + std::to_string(k) + " " + q(pdf) + " -");
    EXPECT_EQ(t.code, 0);
    EXPECT_NE(t.out.find(std::to_string(k) + " / " + std::to_string(pages)), std::string::npos)
        << "no footer '" << k << " / " << pages << "' on page " << k;
    text += t.out;
  }
  // Every number of every table (the ones with decimals: whole numbers are too short to tell).
  auto inputs = gimballab::ui::collectReportInputs(source.string());
  EXPECT_TRUE(inputs.has_value());
  if (!inputs) return text;
  const auto tables = gimballab::ui::reportTables(*inputs);
  EXPECT_FALSE(tables.empty());
  std::size_t numbers = 0;
  for (const auto& t : tables) {
    EXPECT_NE(text.find(t.title.substr(0, 20)), std::string::npos) << "table '" << t.title << "' not in the PDF";
    for (std::size_t row = 0; row < t.rows.size(); ++row)
      for (std::size_t c = 0; c < t.rows[row].size(); ++c)
        if (t.isNumber(row, c) && t.rows[row][c].find('.') != std::string::npos) {
          ++numbers;
          EXPECT_NE(text.find(t.rows[row][c]), std::string::npos)
              << "'" << t.rows[row][c] << "' (" << t.title << ", row " << row + 1 << ", " << t.headers[c] << ") not in the PDF";
        }
  }
  EXPECT_GT(numbers, 50u);
  return text;
}

}  // namespace

TEST(ReportPages, DemoDay) {
  Dir d("demo");
  const Shell demo = sh(gimballab::test::shellQuoted(cliPath()) + " demo --out " + q(d.path / "day") + " --sensors 2 --repetitions 2 --json 2>/dev/null");
  ASSERT_EQ(demo.code, 0) << demo.out;
  const std::string text = checkReport(d.path / "day", d.path, {"recording", "calibration", "evaluation"});
  // Degrees with 3 decimals in the evaluation tables; the contents list and the appendix.
  EXPECT_TRUE(std::regex_search(text, std::regex(R"(sensor1\s+madgwick\s+2\s+\d+\s+\d+\.\d{3}\s)"))) << text.substr(0, 3000);
  EXPECT_NE(text.find("Contents"), std::string::npos);
  EXPECT_NE(text.find("Appendix: calibration files"), std::string::npos);
  EXPECT_NE(text.find("\"K_a\""), std::string::npos);
}

TEST(ReportPages, GuidedSession) {
  Dir d("session");
  const Shell run = sh(gimballab::test::shellQuoted(cliPath()) + " session run --protocol ferraris-gimbal --source simulator --sim-imu typical --speed 50 "
                     "--sensor NilsPodX-6F13 --operator 'A. Tester' --json --session-dir " + q(d.path / "sessions") +
                     " --store " + q(d.path / "store") + " 2>/dev/null");
  ASSERT_EQ(run.code, 0) << run.out;
  const json out = json::parse(run.out, nullptr, false);
  ASSERT_FALSE(out.is_discarded()) << run.out;
  const fs::path session = out.at("session").get<std::string>();
  const std::string text = checkReport(session, d.path, {"session", "recording", "calibration"});
  for (const char* s : {"A. Tester", "NilsPodX-6F13", "ferraris-gimbal", "Step log", "Device gaps", "Grades:", "x_rot"})
    EXPECT_NE(text.find(s), std::string::npos) << s;
  // The simulated sensor and gimbal (session values holding JSON) are key / value tables, not
  // JSON text: a field per row, vectors as comma-separated numbers, matrices by rows.
  auto inputs = gimballab::ui::collectReportInputs(session.string());
  ASSERT_TRUE(inputs.has_value());
  const auto tables = gimballab::ui::reportTables(*inputs);
  const auto find = [&](const std::string& title) -> const gimballab::core::ResultTable* {
    for (const auto& t : tables)
      if (t.title == title) return &t;
    return nullptr;
  };
  const auto* imu = find("Simulated sensor errors (sim_imu)");
  const auto* gim = find("Simulated gimbal errors (sim_gimbal)");
  ASSERT_NE(imu, nullptr);
  ASSERT_NE(gim, nullptr);
  EXPECT_GE(imu->rows.size(), 10u);
  EXPECT_GE(gim->rows.size(), 10u);
  std::map<std::string, std::string> imuRows;
  for (const auto& r : imu->rows) imuRows[r[0]] = r[1];
  ASSERT_EQ(imuRows.count("b_a"), 1u);
  EXPECT_TRUE(std::regex_match(imuRows["b_a"], std::regex(R"([-0-9.e]+, [-0-9.e]+, [-0-9.e]+)"))) << imuRows["b_a"];
  EXPECT_TRUE(std::regex_match(imuRows["K_a"], std::regex(R"(\[([-0-9.e]+ ){2}[-0-9.e]+(; ([-0-9.e]+ ){2}[-0-9.e]+){2}\])")))
      << imuRows["K_a"];
  EXPECT_EQ(imuRows["acc_unit"], "m/s^2");
  for (const auto& t : tables)
    if (t.title.starts_with("Session ")) {
      for (const auto& r : t.rows) EXPECT_NE(r[1].front(), '{') << r[0] << " = " << r[1];
    }
  EXPECT_NE(text.find("Simulated sensor errors (sim_imu)"), std::string::npos);
  EXPECT_NE(text.find("Simulated gimbal errors (sim_gimbal)"), std::string::npos);
  EXPECT_NE(text.find("gyr_noise_dps_rtHz"), std::string::npos);
  EXPECT_EQ(text.find("\"gyr_noise_dps_rtHz\""), std::string::npos) << "the sensor's errors printed as JSON";
  EXPECT_EQ(text.find("\"bearing_tilt_x_deg\""), std::string::npos) << "the gimbal's errors printed as JSON";
}
