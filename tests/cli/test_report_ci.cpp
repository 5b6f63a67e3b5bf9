// The confidence intervals in the PDF report: an evaluation made with `evaluate --ci 95`
// (four simulated repetitions, two filters) is reported with `report`; the report's evaluation
// table carries every RMSE's interval and the paired comparison of the filters follows it, and
// pdftotext finds each of those numbers, as summary.json holds them, in the PDF's text. An
// evaluation without intervals keeps the plain table.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "cli_run.hpp"
#include "core/result_table.hpp"
#include "test_paths.hpp"
#include "ui/report_writer.hpp"

namespace fs = std::filesystem;
using gimballab::test::CliRun;
using nlohmann::json;

namespace {

std::string q(const fs::path& p) { return gimballab::test::shellQuoted(p); }

CliRun cli(const std::string& args) {
  return gimballab::test::runShell(q(gimballab::test::cliPath()) + " " + args);
}

struct Dir {
  fs::path path;
  Dir() : path(gimballab::test::tempPath("report_ci", "case")) {
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~Dir() { fs::remove_all(path); }
};

/// The report's table whose keys include `key`, or nullptr.
const gimballab::core::ResultTable* tableWithKey(
    const std::vector<gimballab::core::ResultTable>& ts, const std::string& key) {
  for (const auto& t : ts)
    if (std::find(t.keys.begin(), t.keys.end(), key) != t.keys.end()) return &t;
  return nullptr;
}

std::size_t column(const gimballab::core::ResultTable& t, const std::string& key) {
  return static_cast<std::size_t>(std::find(t.keys.begin(), t.keys.end(), key) - t.keys.begin());
}

}  // namespace

TEST(ReportIntervals, EveryIntervalAndThePairedComparisonAreInThePdf) {
  if (gimballab::test::runShell("command -v pdftotext >/dev/null").code != 0)
    GTEST_SKIP() << "pdftotext (poppler-utils) is not installed";
  Dir d;
  std::string files;
  for (int rep = 1; rep <= 4; ++rep) {
    const fs::path csv = d.path / ("rep" + std::to_string(rep) + ".csv");
    ASSERT_EQ(cli("simulate --protocol steps18-pitch --seed " + std::to_string(40 + rep) +
                  " --imu-errors typical --sensor-id simA --out " + q(csv))
                  .code,
              0);
    files += q(csv) + " ";
  }
  const fs::path with = d.path / "with_ci", without = d.path / "without_ci";
  CliRun r = cli("evaluate " + files + "--protocol steps18-pitch --filters gyro,madgwick --ci 95 " +
                 "--bootstrap 500 --seed 3 --out " + q(with));
  ASSERT_EQ(r.code, 0) << r.err;
  r = cli("evaluate " + files + "--protocol steps18-pitch --filters gyro,madgwick --out " +
          q(without));
  ASSERT_EQ(r.code, 0) << r.err;

  // The report's tables: the intervals and the comparison with intervals, none without.
  const auto in = gimballab::ui::collectReportInputs(with.string());
  ASSERT_TRUE(in.has_value()) << in.error().message;
  const auto tables = gimballab::ui::reportTables(*in);
  const auto* main = tableWithKey(tables, "rmse_pitch_ci_lo_deg");
  const auto* cmp = tableWithKey(tables, "rmse_pitch_diff_ci_lo_deg");
  ASSERT_NE(main, nullptr);
  ASSERT_NE(cmp, nullptr);
  ASSERT_EQ(main->rows.size(), 2u);
  ASSERT_EQ(cmp->rows.size(), 1u);
  const auto plain = gimballab::ui::collectReportInputs(without.string());
  ASSERT_TRUE(plain.has_value()) << plain.error().message;
  const auto plain_tables = gimballab::ui::reportTables(*plain);
  EXPECT_EQ(tableWithKey(plain_tables, "rmse_pitch_ci_lo_deg"), nullptr);
  EXPECT_EQ(tableWithKey(plain_tables, "rmse_pitch_diff_ci_lo_deg"), nullptr);
  EXPECT_NE(tableWithKey(plain_tables, "rmse_pitch_deg"), nullptr);

  // The numbers are summary.json's.
  const json s = json::parse(std::ifstream(with / "summary.json"));
  const json& ci = s.at("confidence_intervals");
  std::vector<std::string> expected;
  for (const auto& row : ci.at("rows"))
    for (const char* k : {"rmse_roll_ci_lo_deg", "rmse_roll_ci_hi_deg", "rmse_pitch_ci_lo_deg",
                          "rmse_pitch_ci_hi_deg"})
      expected.push_back(gimballab::core::formatFixed(row.at(k).get<double>(), 3));
  const json& c = ci.at("comparisons").at(0);
  for (const char* k :
       {"rmse_roll_diff_deg", "rmse_roll_diff_ci_lo_deg", "rmse_roll_diff_ci_hi_deg",
        "rmse_pitch_diff_deg", "rmse_pitch_diff_ci_lo_deg", "rmse_pitch_diff_ci_hi_deg"}) {
    const std::string v = gimballab::core::formatFixed(c.at(k).get<double>(), 3);
    EXPECT_EQ(cmp->rows[0][column(*cmp, k)], v) << k;
    expected.push_back(v);
  }
  for (std::size_t i = 0; i < 2; ++i)
    EXPECT_EQ(main->rows[i][column(*main, "rmse_pitch_ci_hi_deg")],
              gimballab::core::formatFixed(
                  ci.at("rows").at(i).at("rmse_pitch_ci_hi_deg").get<double>(), 3));

  // ... and in the PDF's text.
  const fs::path pdf = d.path / "report.pdf";
  r = cli("report " + q(with) + " --out " + q(pdf));
  ASSERT_EQ(r.code, 0) << r.err;
  const CliRun text = gimballab::test::runShell("pdftotext -layout " + q(pdf) + " -");
  ASSERT_EQ(text.code, 0) << text.err;
  EXPECT_NE(text.out.find("Paired comparison of the filters"), std::string::npos);
  EXPECT_NE(text.out.find("bias-corrected expanded percentile bootstrap"), std::string::npos);
  for (const auto& v : expected) EXPECT_NE(text.out.find(v), std::string::npos) << v;
}
