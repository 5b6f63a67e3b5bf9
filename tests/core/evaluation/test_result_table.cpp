// The one result model: CSV quoting, precision and locale independence, atomic writes, the
// evaluation tables of known results, the evaluation folder and its read-back, and the
// calibration outcome (quality JSON, table, text).
#include "core/result_table.hpp"

#include <gtest/gtest.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <locale>
#include <sstream>

#include "core/calibration/calibration_report.hpp"
#include "core/calibration/section_source.hpp"
#include "core/evaluation/evaluation_tables.hpp"
#include "core/json_text.hpp"
#include "eval_test_util.hpp"
#include "test_paths.hpp"

namespace gimballab::test {
namespace {

namespace fs = std::filesystem;
namespace cal = core::calibration;

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

/// A fresh, empty folder of this test process.
fs::path freshDir(const std::string& name) {
  const fs::path d = tempPath("result_table", name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::size_t entries(const fs::path& dir) {
  return static_cast<std::size_t>(
      std::distance(fs::directory_iterator(dir), fs::directory_iterator()));
}

/// German number punctuation: ',' as the decimal point, '.' between thousands.
struct CommaDecimal : std::numpunct<char> {
  char do_decimal_point() const override { return ','; }
  char do_thousands_sep() const override { return '.'; }
  std::string do_grouping() const override { return "\3"; }
};

core::ResultTable sampleTable() {
  core::ResultTable t;
  t.headers = {"Name", "Value (deg)"};
  t.keys = {"name", "value_deg"};
  t.addRow({core::Cell::label("plain"), core::Cell::number(0.1 + 0.2, 3)});
  t.addRow({core::Cell::label("a,b"), core::Cell::number(-1234.5, 3)});
  t.addRow({core::Cell::label("say \"hi\""), core::Cell::integer(7)});
  t.addRow({core::Cell::label("two\nlines"), core::Cell::label("cr\rhere")});
  return t;
}

}  // namespace

TEST(ResultTable, CsvQuotesFieldsAsRfc4180AndKeepsFullPrecision) {
  const core::ResultTable t = sampleTable();
  EXPECT_EQ(core::csvText(t),
            "name,value_deg\n"
            "plain,0.30000000000000004\n"
            "\"a,b\",-1234.5\n"
            "\"say \"\"hi\"\"\",7\n"
            "\"two\nlines\",\"cr\rhere\"\n");
  // The display text has the fixed decimals.
  EXPECT_EQ(t.rows[0][1], "0.300");
  EXPECT_EQ(t.rows[1][1], "-1234.500");
  EXPECT_EQ(t.rows[2][1], "7");
  EXPECT_TRUE(t.isNumber(0, 1));
  EXPECT_FALSE(t.isNumber(0, 0));
  EXPECT_FALSE(t.isNumber(3, 1));
  // Without keys the headers name the columns, quoted when needed.
  core::ResultTable h;
  h.headers = {"a", "b, c"};
  EXPECT_EQ(core::csvText(h), "a,\"b, c\"\n");
}

TEST(ResultTable, NumbersDoNotFollowTheLocale) {
  const std::locale before =
      std::locale::global(std::locale(std::locale::classic(), new CommaDecimal));
  std::ostringstream probe;
  probe << 0.5;
  const std::string streamed = probe.str();
  const core::ResultTable t = sampleTable();
  const std::string csv = core::csvText(t);
  const std::string fixed = core::formatFixed(1234.5678, 2);
  std::locale::global(before);
  ASSERT_EQ(streamed, "0,5");  // the locale is in effect for streams
  EXPECT_EQ(fixed, "1234.57");
  EXPECT_NE(csv.find("plain,0.30000000000000004\n"), std::string::npos) << csv;
  EXPECT_EQ(t.rows[1][1], "-1234.500");
  EXPECT_EQ(core::formatFixed(-0.0004, 3), "0.000");  // no "-0.000"
  EXPECT_EQ(core::formatFixed(std::nan(""), 3), "nan");
}

TEST(ResultTable, TabAndPlainTextCarryTheDisplayText) {
  const core::ResultTable t = sampleTable();
  const std::string tsv = core::tsvText(t);
  EXPECT_EQ(tsv.substr(0, tsv.find('\n')), "Name\tValue (deg)");
  EXPECT_EQ(std::count(tsv.begin(), tsv.end(), '\n'),
            5);  // header + 4 rows (the LF in a cell is blanked)
  EXPECT_NE(tsv.find("plain\t0.300\n"), std::string::npos);
  const std::string text = core::plainText(t);
  EXPECT_NE(text.find("     0.300"), std::string::npos) << text;  // right-aligned to "-1234.500"
}

TEST(ResultTable, WriteCsvReplacesTheFileAtomically) {
  const fs::path dir = freshDir("atomic");
  const fs::path file = dir / "table.csv";
  ASSERT_TRUE(core::writeCsv(sampleTable(), file.string()).has_value());
  EXPECT_EQ(slurp(file), core::csvText(sampleTable()));
  EXPECT_EQ(entries(dir), 1u);  // no temporary file left

  // A folder that does not exist: an Io error naming the file, nothing written.
  const auto missing = core::writeCsv(sampleTable(), (dir / "no" / "such.csv").string());
  ASSERT_FALSE(missing.has_value());
  EXPECT_EQ(missing.error().kind, core::ErrorKind::Io);
  EXPECT_NE(missing.error().message.find("such.csv"), std::string::npos) << missing.error().message;
  EXPECT_EQ(entries(dir), 1u);

  // The write itself fails (file size limit): the old file is kept whole, no temporary left.
  const std::string old = slurp(file);
  core::ResultTable big;
  big.headers = {"x"};
  for (int k = 0; k < 2000; ++k) big.addRow({core::Cell::number(k * 0.001, 3)});
  rlimit saved{};
  ASSERT_EQ(getrlimit(RLIMIT_FSIZE, &saved), 0);
  const auto previous = std::signal(SIGXFSZ, SIG_IGN);
  rlimit small = saved;
  small.rlim_cur = 64;
  ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &small), 0);
  const auto cut = core::writeCsv(big, file.string());
  setrlimit(RLIMIT_FSIZE, &saved);
  std::signal(SIGXFSZ, previous);
  ASSERT_FALSE(cut.has_value());
  EXPECT_EQ(cut.error().kind, core::ErrorKind::Io);
  EXPECT_EQ(slurp(file), old);
  EXPECT_EQ(entries(dir), 1u);

  // A path that is a folder: the rename fails, the folder stays, no temporary left.
  fs::create_directories(dir / "taken.csv");
  const auto taken = core::writeCsv(sampleTable(), (dir / "taken.csv").string());
  ASSERT_FALSE(taken.has_value());
  EXPECT_EQ(taken.error().kind, core::ErrorKind::Io);
  EXPECT_TRUE(fs::is_directory(dir / "taken.csv"));
  EXPECT_EQ(entries(dir), 2u);
  fs::remove_all(dir);
}

TEST(ResultTable, ReadOnlyFolderFailsWithIoAndLeavesNothing) {
  const fs::path dir = freshDir("readonly");
  fs::permissions(dir, fs::perms::owner_read | fs::perms::owner_exec);
  if (::geteuid() == 0) {
    fs::permissions(dir, fs::perms::owner_all);
    fs::remove_all(dir);
    GTEST_SKIP() << "running as root: folder permissions do not stop writes";
  }
  const auto r = core::writeCsv(sampleTable(), (dir / "t.csv").string());
  fs::permissions(dir, fs::perms::owner_all);
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().kind, core::ErrorKind::Io);
  EXPECT_NE(r.error().message.find("t.csv"), std::string::npos);
  EXPECT_EQ(entries(dir), 0u);
  fs::remove_all(dir);
}

// A hand-made result: the thesis layout, the fixed decimals and the notes.
TEST(EvaluationTable, ThesisLayoutOfAKnownResult) {
  ev::EvaluationResult r;
  r.protocol = "steps18-pitch";
  r.method = "steps18";
  r.axis = "pitch";
  r.filters = {"madgwick"};
  r.sensors = {"S, 1"};
  ev::TableRow row;
  row.sensor = "S, 1";
  row.filter = "madgwick";
  row.n_repetitions = 5;
  row.n_steps = 20;
  row.roll.rmse_mean_deg = 0.12345;
  row.roll.rmse_std_deg = 0.0205;
  row.pitch.rmse_mean_deg = 1.9996;
  row.pitch.rmse_std_deg = 0.5;
  row.angle.max_abs_deg = 3.14159;
  row.expected_deg.assign(20, 18.0);
  r.table.push_back(row);
  r.diagnostics = {"calibration applied: none"};
  const core::ResultTable t = ev::evaluationTable(r);
  EXPECT_EQ(t.headers,
            (std::vector<std::string>{"Sensor", "Filter", "Repetitions", "Steps", "RMSE roll (deg)",
                                      "STD roll (deg)", "RMSE pitch (deg)", "STD pitch (deg)",
                                      "Worst |error| (deg)"}));
  ASSERT_EQ(t.rows.size(), 1u);
  EXPECT_EQ(t.rows[0], (std::vector<std::string>{"S, 1", "madgwick", "5", "20", "0.123", "0.021",
                                                 "2.000", "0.500", "3.142"}));
  EXPECT_DOUBLE_EQ(t.values[0][4], 0.12345);
  ASSERT_GE(t.notes.size(), 4u);
  EXPECT_EQ(t.notes[0], "5 repetition(s) evaluated.");
  EXPECT_NE(t.notes[1].find("minus the 18° step"), std::string::npos) << t.notes[1];
  EXPECT_NE(t.notes[2].find("then the mean over the steps"), std::string::npos) << t.notes[2];
  EXPECT_EQ(t.notes.back(), "calibration applied: none");
  EXPECT_EQ(core::csvText(t).substr(0, 14), "sensor,filter,");
  EXPECT_NE(core::csvText(t).find("\n\"S, 1\",madgwick,5,20,0.12345,0.0205,1.9996,0.5,3.14159\n"),
            std::string::npos);

  r.aggregation = ev::Aggregation::Repetitions;
  EXPECT_NE(ev::evaluationTable(r).notes[2].find("then the mean over the repetitions"),
            std::string::npos);
}

// A simulated session evaluated by core: the table holds the result's numbers.
TEST(EvaluationTable, SimulatedSessionsOfEveryMethod) {
  const auto p = protocolNamed("defined-steps-roll");
  std::vector<ev::EvaluationInput> in(2);
  for (int k = 0; k < 2; ++k) {
    in[static_cast<std::size_t>(k)].recording =
        simulate(p, static_cast<uint64_t>(20 + k), false).recording;
    in[static_cast<std::size_t>(k)].sensor = "sim";
    in[static_cast<std::size_t>(k)].repetition = k + 1;
  }
  const auto r = ev::evaluate(in, p, {});
  ASSERT_TRUE(r) << r.error().message;
  const core::ResultTable t = ev::evaluationTable(*r, p);
  EXPECT_EQ(t.title, p.title + " (defined-steps-roll)");
  ASSERT_EQ(t.rows.size(), 3u);
  for (std::size_t k = 0; k < 3; ++k) {
    const auto& row = r->table[k];
    EXPECT_EQ(t.rows[k][0], "sim");
    EXPECT_EQ(t.rows[k][1], row.filter);
    EXPECT_EQ(t.rows[k][2], "2");
    EXPECT_EQ(t.rows[k][3], std::to_string(row.n_steps));
    EXPECT_EQ(t.rows[k][4], core::formatFixed(row.roll.rmse_mean_deg, 3));
    EXPECT_EQ(t.values[k][6], row.pitch.rmse_mean_deg);
    EXPECT_EQ(t.values[k][8], row.angle.max_abs_deg);
  }
  EXPECT_EQ(t.notes[0], "2 repetition(s) evaluated.");
  EXPECT_NE(t.notes[1].find("expected orientation"), std::string::npos);

  const core::ResultTable steps = ev::stepErrorTable(*r);
  EXPECT_EQ(steps.rows.size(), r->steps.size());
  EXPECT_EQ(core::csvText(steps), ev::stepsCsv(*r));

  // Construction check Z: acc_z in g with 4 decimals.
  const auto pz = protocolNamed("construction-check-z");
  std::vector<ev::EvaluationInput> iz(1);
  iz[0].recording = simulate(pz, 5, false).recording;
  iz[0].sensor = "S";
  const auto rz = ev::evaluate(iz, pz, {});
  ASSERT_TRUE(rz) << rz.error().message;
  const core::ResultTable tz = ev::evaluationTable(*rz, pz);
  EXPECT_EQ(tz.headers[2], "Inner turns: mean acc_z (g)");
  ASSERT_EQ(tz.rows.size(), 1u);
  EXPECT_EQ(tz.rows[0][2], "1.0000");  // ideal IMU, sensor flat
  EXPECT_EQ(tz.rows[0][3], "0.0000");
  EXPECT_NE(tz.notes[1].find("0.005 g (inner) and 0.015 g (bearing)"), std::string::npos);

  // Construction check Y: max |q_x|, |q_z| per filter, 4 decimals.
  const auto py = protocolNamed("construction-check-y");
  std::vector<ev::EvaluationInput> iy(1);
  iy[0].recording = simulate(py, 5, false).recording;
  iy[0].sensor = "S";
  ev::EvaluationOptions oy;
  oy.filters = {{"madgwick", {}}};
  const auto ry = ev::evaluate(iy, py, oy);
  ASSERT_TRUE(ry) << ry.error().message;
  const core::ResultTable ty = ev::evaluationTable(*ry, py);
  EXPECT_EQ(ty.headers,
            (std::vector<std::string>{"Sensor", "Repetition", "Filter", "max |q_x|", "max |q_z|"}));
  ASSERT_EQ(ty.rows.size(), 1u);
  EXPECT_EQ(ty.rows[0][2], "madgwick");
  EXPECT_EQ(ty.rows[0][3], "0.0000");
  EXPECT_NE(ty.notes[1].find("0.029 (q_x) and 0.023 (q_z)"), std::string::npos);
}

TEST(EvaluationFolder, ContractFilesAndTheirReadBack) {
  const auto p = protocolNamed("steps18-pitch");
  std::vector<ev::EvaluationInput> in(1);
  in[0].recording = simulate(p, 3, false).recording;
  in[0].recording.source_path = "rec,1.csv";
  in[0].sensor = "a \"quoted\" sensor";
  ev::EvaluationOptions o;
  o.filters = {{"gyro", {}}};
  const auto r = ev::evaluate(in, p, o);
  ASSERT_TRUE(r) << r.error().message;
  const fs::path dir = freshDir("folder") / "out";
  ASSERT_TRUE(ev::writeEvaluationFolder(dir.string(), *r, ev::inputLabels(in)).has_value());
  const std::string steps = slurp(dir / "steps.csv");
  EXPECT_EQ(steps.substr(0, steps.find('\n')),
            "sensor,repetition,filter,step,expected_deg,roll_err_deg,pitch_err_deg,angle_err_deg");
  EXPECT_EQ(std::count(steps.begin(), steps.end(), '\n'), 1 + 20);
  // Full precision: the expected angle of the first step is 18 deg up to the last bits.
  EXPECT_NE(steps.find("\n\"a \"\"quoted\"\" sensor\",1,gyro,1,17.99999"), std::string::npos)
      << steps.substr(0, 300);
  const std::string sum = slurp(dir / "summary.csv");
  EXPECT_EQ(sum.substr(0, sum.find('\n')),
            "sensor,filter,rmse_roll_deg,rmse_pitch_deg,std_roll_deg,std_pitch_deg,n_repetitions");
  const auto j = nlohmann::json::parse(slurp(dir / "summary.json"));
  EXPECT_EQ(j["files"], nlohmann::json::array({"rec,1.csv"}));
  EXPECT_EQ(j["inputs"][0]["sensor"], "a \"quoted\" sensor");
  EXPECT_EQ(j["sections"][0]["file"], "rec,1.csv");
  for (const char* k :
       {"protocol", "method", "axis", "sections_method", "aggregation", "aggregation_description",
        "filters", "sensors", "tables", "per_step", "sections", "diagnostics"})
    EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_EQ(fs::file_size(dir / "steps.csv"), ev::stepsCsv(*r).size());

  // Read back, the same table.
  const auto back = ev::resultFromJson(j, "summary.json");
  ASSERT_TRUE(back) << back.error().message;
  const core::ResultTable a = ev::evaluationTable(*r), b = ev::evaluationTable(*back);
  EXPECT_EQ(a.rows, b.rows);
  EXPECT_EQ(a.title, b.title);
  EXPECT_EQ(b.notes[0], "1 repetition(s) evaluated.");
  EXPECT_EQ(back->table[0].pitch.per_step_rmse_deg, r->table[0].pitch.per_step_rmse_deg);
  EXPECT_EQ(ev::summaryCsv(*back), ev::summaryCsv(*r));

  // Bad summaries name the key.
  auto bad = j;
  bad["tables"][0]["n_steps"] = "twenty";
  const auto e = ev::resultFromJson(bad, "x/summary.json");
  ASSERT_FALSE(e);
  EXPECT_EQ(e.error().kind, core::ErrorKind::Format);
  EXPECT_NE(e.error().message.find("tables[0].n_steps"), std::string::npos) << e.error().message;
  EXPECT_FALSE(ev::resultFromJson(nlohmann::json::array(), "x").has_value());
  fs::remove_all(dir.parent_path());
}

namespace {
/// A simulated Ferraris session (an ideal or a typical sensor), calibrated with `expected`.
core::Result<cal::CalibrationOutcome> simulatedCalibration(double expected_angle_deg,
                                                           bool typical) {
  const auto p = protocolNamed("ferraris-gimbal");
  const auto sim = simulate(p, 4, typical);
  cal::SectionRequest req;
  req.use_annotated = false;
  auto s = cal::chooseSections(sim.recording, req);
  if (!s) return std::unexpected(s.error());
  cal::FerrarisParams fp;
  fp.expected_angle_deg = expected_angle_deg;
  auto r = cal::computeFerraris(sim.recording, s->sections, fp);
  if (!r) return std::unexpected(r.error());
  return cal::makeCalibrationOutcome(std::move(*r), s->origin, s->description);
}
}  // namespace

TEST(CalibrationReport, QualityJsonKeysGradesAndReadBack) {
  const auto c = simulatedCalibration(-360.0, false);
  ASSERT_TRUE(c) << c.error().message;
  const nlohmann::json j = cal::qualityToJson(c->result, c->grades);
  for (const char* k : {"static", "rotations", "R_a_non_orthogonality_deg",
                        "R_g_non_orthogonality_deg", "reversed_rotation", "confidence", "warnings",
                        "expected_angle_deg", "rate_hz", "gravity_m_s2", "grade", "grade_reasons"})
    EXPECT_TRUE(j.contains(k)) << k;
  ASSERT_EQ(j["static"].size(), 6u);
  ASSERT_EQ(j["rotations"].size(), 3u);
  for (const char* k :
       {"label", "start", "end", "n_samples", "acc_mean", "acc_norm_mean", "acc_norm_std_rel",
        "gyr_mean", "gyr_std", "gyr_std_dps", "position_tilt_deg", "acc_cal_norm_m_s2",
        "acc_cal_error_m_s2", "motion", "confidence", "grade", "grade_reasons"})
    EXPECT_TRUE(j["static"][0].contains(k)) << k;
  for (const char* k : {"label", "start", "end", "n_samples", "integral_raw", "angle_raw_deg",
                        "axis", "axis_dominance", "axis_offset_deg", "integral_cal_deg",
                        "angle_cal_deg", "sense_matches", "confidence", "grade", "grade_reasons"})
    EXPECT_TRUE(j["rotations"][0].contains(k)) << k;
  EXPECT_EQ(j["grade"], cal::gradeName(cal::gradeResult(c->result).grade));
  EXPECT_EQ(j["expected_angle_deg"], -360.0);
  // An ideal sensor passes; the text says where the sections came from.
  EXPECT_EQ(j["grade"], "pass") << j["grade_reasons"].dump();
  const std::string text = cal::calibrationSummaryText(*c);
  EXPECT_EQ(text.rfind("Computed from sections detected automatically.\n", 0), 0u) << text;
  EXPECT_NE(text.find("Accelerometer bias b_a: ("), std::string::npos);
  EXPECT_NE(text.find("Grade: pass\n"), std::string::npos) << text;

  // Read back: the same figures, the same grades, the same table.
  cal::FerrarisResult back;
  back.info = c->result.info;
  ASSERT_TRUE(
      cal::qualityFromJson(nlohmann::json::parse(core::jsonText(j)), "q.json", back).has_value());
  ASSERT_EQ(back.quality.statics.size(), 6u);
  EXPECT_EQ(back.quality.statics[2].acc_cal_norm_m_s2,
            c->result.quality.statics[2].acc_cal_norm_m_s2);
  EXPECT_EQ(back.quality.rotations[1].range, c->result.quality.rotations[1].range);
  const auto again = cal::makeCalibrationOutcome(back, c->origin, c->origin_description);
  EXPECT_EQ(cal::calibrationTable(again).rows, cal::calibrationTable(*c).rows);
  EXPECT_EQ(cal::qualityToJson(again.result, again.grades), j);

  // The table: b_a with 4 decimals in the from-unit, grades at the end.
  const auto t = cal::calibrationTable(*c);
  EXPECT_EQ(t.rows[0][0], "Accelerometer bias b_a");
  EXPECT_EQ(t.rows[0][1], core::formatFixed(c->result.info.b_a.x(), 4));
  EXPECT_EQ(t.rows[0][4], "m/s^2");
  EXPECT_EQ(t.rows.back()[0], "Overall");
  EXPECT_EQ(t.rows.back()[5], "pass");
  EXPECT_EQ(cal::sectionQualityTable(*c).rows.size(), 9u);

  // The simulator's typical sensor (seed 4): its misalignment is worth a look, and so is
  // the noise of one hold; each reason names what and where.
  const auto typical = simulatedCalibration(-360.0, true);
  ASSERT_TRUE(typical) << typical.error().message;
  EXPECT_EQ(typical->grades.overall.grade, cal::Grade::Warn);
  const nlohmann::json tj = cal::qualityToJson(typical->result, typical->grades);
  EXPECT_EQ(tj["grade"], "warn");
  bool orth = false;
  for (const auto& why : tj["grade_reasons"])
    orth |= why.get<std::string>().rfind("R_a columns", 0) == 0;
  EXPECT_TRUE(orth) << tj["grade_reasons"].dump();
  const std::string tt = cal::calibrationSummaryText(*typical);
  EXPECT_NE(tt.find("Grade: warn\n  "), std::string::npos) << tt;
}

TEST(CalibrationReport, ReversedTurnsFailWithTheReason) {
  const auto c = simulatedCalibration(+360.0, false);  // the session turned clockwise (-360)
  ASSERT_TRUE(c) << c.error().message;
  const nlohmann::json j = cal::qualityToJson(c->result, c->grades);
  EXPECT_EQ(j["grade"], "fail");
  EXPECT_TRUE(j["reversed_rotation"].get<bool>());
  bool named = false;
  for (const auto& why : j["grade_reasons"])
    named |= why.get<std::string>().find("other way round") != std::string::npos;
  EXPECT_TRUE(named) << j["grade_reasons"].dump();
  EXPECT_NE(cal::calibrationSummaryText(*c).find("Grade: fail\n"), std::string::npos);
  // A calibration alone is not graded.
  const auto bare = cal::ungradedOutcome(c->result.info);
  const auto t = cal::calibrationTable(bare);
  EXPECT_EQ(t.rows.size(), 6u);
  EXPECT_EQ(cal::calibrationSummaryText(bare).find("Grade:"), std::string::npos);
}

TEST(CalibrationReport, OlderQualityFilesAndBadOnes) {
  cal::FerrarisResult r;
  const auto old = nlohmann::json::parse(
      R"({"statics": [{"label": "x_p", "acc_cal_norm_m_s2": 9.81, "gyr_std": 0.1,
    "confidence": 0.9}], "rotations": [{"label": "x_rot", "angle_cal_deg": -360.0, "confidence": 0.8}],
    "warnings": ["w"]})");
  ASSERT_TRUE(cal::qualityFromJson(old, "old.quality.json", r).has_value());
  ASSERT_EQ(r.quality.statics.size(), 1u);
  EXPECT_EQ(r.quality.statics[0].acc_cal_norm_m_s2, 9.81);
  EXPECT_EQ(r.quality.rotations[0].angle_cal_deg, -360.0);
  EXPECT_DOUBLE_EQ(r.quality.confidence, 0.8);
  EXPECT_EQ(r.warnings, std::vector<std::string>{"w"});
  const auto bad = nlohmann::json::parse(R"({"static": [{"label": "x_p", "gyr_std": "quiet"}]})");
  const auto e = cal::qualityFromJson(bad, "bad.quality.json", r);
  ASSERT_FALSE(e.has_value());
  EXPECT_EQ(e.error().kind, core::ErrorKind::Format);
  EXPECT_NE(e.error().message.find("bad.quality.json"), std::string::npos);
  EXPECT_NE(e.error().message.find("gyr_std"), std::string::npos);
}

}  // namespace gimballab::test
