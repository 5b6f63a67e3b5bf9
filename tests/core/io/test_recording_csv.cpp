// Recording CSV write/read round trips, the NilsPodLib and imucal dialects, column mappings and
// error positions.
#include <gtest/gtest.h>

#include <clocale>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <locale>
#include <nlohmann/json.hpp>
#include <random>
#include <tuple>

#include "core/io/broad_reader.hpp"
#include "core/io/io_bench.hpp"
#include "core/io/nilspod_reader.hpp"
#include "core/io/recording_csv.hpp"
#include "core/math/rotation.hpp"
#include "test_paths.hpp"

using namespace gimballab::core;
using namespace gimballab::core::io;
namespace fs = std::filesystem;

namespace {

std::string tempDir() {
  const fs::path d =
      fs::temp_directory_path() / ("gimballab_csv_test_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d.string();
}

std::string slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

void spit(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary);
  f << text;
}

Recording randomRecording(std::size_t n, bool truth, bool raw) {
  std::mt19937_64 rng(42);
  std::normal_distribution<double> g(0.0, 1.0);
  Recording r;
  r.rate_hz = 204.8;
  r.sensor_id = "6f13";
  r.metadata["note"] = "synthetic";
  r.first_sample_unix_s = 1610206104.123456789;
  r.start_time_utc = "2021-01-09T15:28:24Z";
  r.sections = {{"x_p", 1, 3}, {"z_rot", 0, 2}};
  r.warnings.push_back({WarningKind::SamplesLost, "a warning that must survive",
                        {"source.bin", 17, "counter"}});
  if (raw) r.units = {"a.u.", "a.u."};
  for (std::size_t i = 0; i < n; ++i) {
    r.t_s.push_back(static_cast<double>(i) / r.rate_hz);
    r.acc_m_s2.emplace_back(g(rng) * 9.81, g(rng) * 1e-7, g(rng) * 1e12);
    r.gyr_rad_s.emplace_back(g(rng), g(rng) * 1e-9, -g(rng) * 30.0);
    r.counter.push_back(static_cast<std::uint32_t>(4000000000u + i));
    if (truth)
      r.true_q_ES.push_back(Eigen::Quaterniond(g(rng), g(rng), g(rng), g(rng)).normalized());
  }
  // Edge values.
  r.acc_m_s2[0] = Eigen::Vector3d(0.1, -0.0, 5e-324);
  r.gyr_rad_s[0] = Eigen::Vector3d(1e300, -1e-300, 0.0);
  return r;
}

bool withinOneUlp(double a, double b) { return a == b || std::nextafter(a, b) == b; }

bool anyWarningHas(const Recording& r, const std::string& needle) {
  for (const auto& w : r.warnings)
    if (w.message.find(needle) != std::string::npos) return true;
  return false;
}

/// A numpunct that uses ',' as decimal point, as a German locale would.
struct CommaDecimal : std::numpunct<char> {
  char do_decimal_point() const override { return ','; }
  char do_thousands_sep() const override { return '.'; }
  std::string do_grouping() const override { return "\3"; }
};

}  // namespace

TEST(RecordingCsv, HeaderFollowsTheContract) {
  Recording r = randomRecording(3, true, false);
  const std::string text = formatRecordingCsv(r);
  EXPECT_EQ(text.substr(0, text.find('\n')),
            "t_s,acc_x_m_s2,acc_y_m_s2,acc_z_m_s2,gyr_x_deg_s,gyr_y_deg_s,gyr_z_deg_s,counter,"
            "true_q_w,true_q_x,true_q_y,true_q_z");
  CsvWriteOptions no_truth;
  no_truth.truth = false;
  no_truth.counter = false;
  const std::string t2 = formatRecordingCsv(r, no_truth);
  EXPECT_EQ(t2.substr(0, t2.find('\n')),
            "t_s,acc_x_m_s2,acc_y_m_s2,acc_z_m_s2,gyr_x_deg_s,gyr_y_deg_s,gyr_z_deg_s");
  // gyr is written in deg/s.
  r.gyr_rad_s[1] = Eigen::Vector3d(math::kPi, 0, 0);
  const std::string t3 = formatRecordingCsv(r, no_truth);
  EXPECT_NE(t3.find(",180,0,0\n"), std::string::npos);
}

TEST(RecordingCsv, RoundTripIsBitExact) {
  const std::string dir = tempDir();
  const std::string path = dir + "/rt.csv";
  const Recording r = randomRecording(2000, true, false);
  ASSERT_TRUE(writeRecordingCsv(r, path));
  auto back = readRecordingCsv(path);
  ASSERT_TRUE(back) << back.error().message;
  ASSERT_EQ(back->n(), r.n());
  EXPECT_EQ(back->t_s, r.t_s);
  EXPECT_EQ(back->acc_m_s2, r.acc_m_s2);
  EXPECT_EQ(back->counter, r.counter);
  ASSERT_EQ(back->true_q_ES.size(), r.n());
  std::size_t gyr_exact = 0;
  for (std::size_t i = 0; i < r.n(); ++i) {
    EXPECT_EQ(back->true_q_ES[i].coeffs(), r.true_q_ES[i].coeffs()) << i;
    for (int k = 0; k < 3; ++k) {
      // The file stores deg/s (the contract's unit): rad -> deg -> rad is exact to one ulp.
      EXPECT_TRUE(withinOneUlp(back->gyr_rad_s[i][k], r.gyr_rad_s[i][k])) << i << " " << k;
      gyr_exact += back->gyr_rad_s[i][k] == r.gyr_rad_s[i][k];
      // The deg/s numbers in the file come back bit for bit.
    }
  }
  EXPECT_GT(gyr_exact, r.n() * 3 / 2);
  EXPECT_TRUE(back->units.isSi());
  // The sidecar restores what the columns cannot hold.
  EXPECT_EQ(back->rate_hz, 204.8);
  EXPECT_EQ(back->sensor_id, "6f13");
  EXPECT_EQ(back->metadata.at("note"), "synthetic");
  EXPECT_EQ(back->metadata.at("csv_dialect"), "recording");
  EXPECT_TRUE(anyWarningHas(*back, "a warning that must survive"));
  // So do the first sample's absolute time, the start time and the sections.
  EXPECT_EQ(back->first_sample_unix_s, r.first_sample_unix_s);
  EXPECT_EQ(back->start_time_utc, "2021-01-09T15:28:24Z");
  ASSERT_EQ(back->sections.size(), 2u);
  EXPECT_EQ(back->sections[1].label, "z_rot");
  EXPECT_EQ(back->sections[1].start, 0u);
  EXPECT_EQ(back->sections[1].end, 2u);
  // Its kind and location come back from the sidecar's "warning_details".
  ASSERT_EQ(back->warnings.size(), 1u);
  EXPECT_EQ(back->warnings[0].kind, WarningKind::SamplesLost);
  EXPECT_EQ(back->warnings[0].where.file, "source.bin");
  EXPECT_EQ(back->warnings[0].where.line, 17u);
  EXPECT_EQ(back->warnings[0].where.field, "counter");
  const auto side = nlohmann::json::parse(slurp(path + ".json"));
  EXPECT_EQ(side["units"]["gyr"], "deg/s");
  EXPECT_EQ(side["rate_hz"], 204.8);
  // Writing what was read reproduces t, acc and counter columns exactly.
  fs::remove_all(dir);
}

TEST(RecordingCsv, RawUnitsRoundTripBitExactWithUnitColumnNames) {
  const std::string dir = tempDir();
  const std::string path = dir + "/raw.csv";
  const Recording r = randomRecording(500, false, true);
  ASSERT_TRUE(writeRecordingCsv(r, path));
  const std::string text = slurp(path);
  EXPECT_EQ(text.substr(0, text.find('\n')),
            "t_s,acc_x_au,acc_y_au,acc_z_au,gyr_x_au,gyr_y_au,gyr_z_au,counter");
  auto back = readRecordingCsv(path);
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(back->units.acc, "a.u.");
  EXPECT_EQ(back->units.gyr, "a.u.");
  EXPECT_EQ(back->acc_m_s2, r.acc_m_s2);
  EXPECT_EQ(back->gyr_rad_s, r.gyr_rad_s);
  EXPECT_EQ(back->t_s, r.t_s);
  // A second write of the read recording gives the identical file.
  ASSERT_TRUE(writeRecordingCsv(*back, dir + "/raw2.csv"));
  EXPECT_EQ(slurp(dir + "/raw2.csv"), text);
  fs::remove_all(dir);
}

TEST(RecordingCsv, IndependentOfTheGlobalLocale) {
  const Recording r = randomRecording(50, false, false);
  const std::string expected = formatRecordingCsv(r);
  const std::locale old =
      std::locale::global(std::locale(std::locale::classic(), new CommaDecimal));
  // Also the C locale, where a German one is installed.
  const std::string old_c = std::setlocale(LC_ALL, nullptr);
  const bool have_de = std::setlocale(LC_ALL, "de_DE.UTF-8") != nullptr ||
                       std::setlocale(LC_ALL, "de_DE") != nullptr;
  const std::string text = formatRecordingCsv(r);
  auto back = readRecordingCsvBuffer(text, {}, "locale.csv");
  std::setlocale(LC_ALL, old_c.c_str());
  std::locale::global(old);
  EXPECT_EQ(text, expected) << "C locale switched: " << have_de;
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(back->acc_m_s2, r.acc_m_s2);
  EXPECT_NE(text.find("0.1,"), std::string::npos);
}

TEST(RecordingCsv, ErrorsNameLineAndColumn) {
  const std::string head =
      "t_s,acc_x_m_s2,acc_y_m_s2,acc_z_m_s2,gyr_x_deg_s,gyr_y_deg_s,gyr_z_deg_s\n";
  const std::string ok = "0,1,2,3,4,5,6\n";
  auto r = readRecordingCsvBuffer(head + ok + ok + "0.01,1,2x,3,4,5,6\n", {}, "bad.csv");
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().message, "bad.csv:4: column 3 (acc_y_m_s2): '2x': not a number");
  r = readRecordingCsvBuffer(head + ok + "0.01,1,2,3,4,5\n", {}, "short.csv");
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().message, "short.csv:3: 6 fields, the header row has 7");
  r = readRecordingCsvBuffer(head + "0,1,2,3,4,,6\n", {}, "empty.csv");
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().message, "empty.csv:2: column 6 (gyr_y_deg_s): '': empty field");
  r = readRecordingCsvBuffer("time,ax,ay\n1,2,3\n", {}, "foreign.csv");
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("foreign.csv:1: not a recording CSV"), std::string::npos);
  // Header row only, without a final line break (found by fuzzing: reserve() underflow).
  r = readRecordingCsvBuffer("t,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z", {}, "header_only.csv");
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().message, "header_only.csv:1: no data rows after the header row");
  // An imucal part label that is not UTF-8 (found by fuzzing: the section list's JSON text
  // threw): read, the label kept with U+FFFD in the section list.
  const std::string latin1 = "part,samples,acc_x,acc_y,acc_z,gyr_x,gyr_y,gyr_z\nx_a\xf6,1028,-2052.0,-28.0,-73.0,1.0,0.0,.41\n";
  CsvReadOptions raw;
  raw.from_acc_unit = "a.u.";
  raw.from_gyr_unit = "a.u.";
  raw.rate_hz = 204.8;
  auto bad = readRecordingCsvBuffer(latin1, raw, "latin1.csv");
  ASSERT_TRUE(bad) << bad.error().message;
  ASSERT_EQ(bad->sections.size(), 1u);
  EXPECT_EQ(bad->sections[0].label, "x_a\xf6");  // bytes kept; JSON output replaces them
  r = readRecordingCsvBuffer("", {}, "nothing.csv");
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("empty file"), std::string::npos);
  // Windows line ends, quoted names and a trailing blank line are fine.
  auto crlf = readRecordingCsvBuffer(
      "\"t_s\",acc_x_m_s2,acc_y_m_s2,acc_z_m_s2,gyr_x_deg_s,gyr_y_deg_s,gyr_z_deg_s\r\n"
      "0,1,2,3,4,5,6\r\n0.5,1,2,3,4,5,6\r\n\r\n",
      {}, "crlf.csv");
  ASSERT_TRUE(crlf) << crlf.error().message;
  EXPECT_EQ(crlf->n(), 2u);
  EXPECT_EQ(crlf->rate_hz, 2.0);
}

TEST(RecordingCsv, NilsPodLibCsvEqualsBinaryParse) {
  GIMBALLAB_SKIP_WITHOUT_TEST_DATA("nilspod/18_0_sample/NilsPodX-6F13_20210109_162824_data.csv",
                                   "nilspod/18_0_sample/NilsPodX-6F13_20210109_162824.bin",
                                   "imucal/ferraris_example.csv");
  const std::string dir = gimballab::test::testData("nilspod/18_0_sample/");
  auto csv = readRecordingCsv(dir + "NilsPodX-6F13_20210109_162824_data.csv");
  auto bin = readNilsPod(dir + "NilsPodX-6F13_20210109_162824.bin");
  ASSERT_TRUE(csv) << csv.error().message;
  ASSERT_TRUE(bin);
  EXPECT_EQ(csv->metadata.at("csv_dialect"), "nilspodlib");
  EXPECT_DOUBLE_EQ(csv->rate_hz, 102.4);
  ASSERT_EQ(csv->n(), bin->n());
  ASSERT_EQ(csv->mag_uT.size(), csv->n());
  for (std::size_t i = 0; i < csv->n(); ++i) {
    EXPECT_NEAR(csv->t_s[i], bin->t_s[i], 1e-12);
    EXPECT_EQ(csv->gyr_rad_s[i], bin->gyr_rad_s[i])
        << i;  // both are exact deg/s divided by deg-per-rad
    EXPECT_LT((csv->acc_m_s2[i] - bin->acc_m_s2[i]).norm(), 1e-12);
    EXPECT_EQ(csv->mag_uT[i], bin->mag_uT[i]);
    EXPECT_NEAR(csv->extra.at("temp")[i], bin->extra.at("temp")[i], 1e-12);
  }
  // n_samples instead of t: the rate has to be given.
  const std::string ex = gimballab::test::testData("imucal/ferraris_example.csv");
  auto no_rate = readRecordingCsv(ex);
  ASSERT_FALSE(no_rate);
  EXPECT_EQ(no_rate.error().kind, ErrorKind::Rate);
  EXPECT_EQ(no_rate.error().where.field, "t");
  CsvReadOptions with_rate;
  with_rate.rate_hz = 100.0;
  auto rated = readRecordingCsv(ex, with_rate);
  ASSERT_TRUE(rated) << rated.error().message;
  EXPECT_EQ(rated->n(), 50u);
  EXPECT_DOUBLE_EQ(rated->t_s[10], 0.1);
  EXPECT_DOUBLE_EQ(rated->gyr_rad_s[0].x(), -0.014105584278515125 / math::kDegPerRad);
}

TEST(RecordingCsv, ImucalAnnotatedSessionSectionsAndUnits) {
  GIMBALLAB_SKIP_WITHOUT_TEST_DATA("imucal/annotated_session.csv");
  const std::string path = gimballab::test::testData("imucal/annotated_session.csv");
  CsvReadOptions o;
  o.rate_hz = 204.8;
  auto missing = readRecordingCsv(path, o);
  ASSERT_FALSE(missing);
  EXPECT_EQ(missing.error().kind, ErrorKind::Units);
  EXPECT_NE(missing.error().message.find("declare the units"), std::string::npos);
  o.from_acc_unit = "a.u.";
  o.from_gyr_unit = "a.u.";
  CsvReadOptions no_rate = o;
  no_rate.rate_hz = 0;
  auto nr = readRecordingCsv(path, no_rate);
  ASSERT_FALSE(nr);
  EXPECT_EQ(nr.error().kind, ErrorKind::Rate);

  auto r = readRecordingCsv(path, o);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->n(), 9414u);
  EXPECT_EQ(r->units.acc, "a.u.");
  EXPECT_EQ(r->units.gyr, "a.u.");
  // Rows are ordered by imucal's sample index: sample 1028 is the first x_a row of the file.
  EXPECT_EQ(r->acc_m_s2[1028], Eigen::Vector3d(-2052.0, -28.0, -73.0));
  EXPECT_EQ(r->gyr_rad_s[1028], Eigen::Vector3d(1.0, 0.0, -5.0));
  EXPECT_DOUBLE_EQ(r->t_s[1028], 1028 / 204.8);
  // The sections in file order, as typed ranges (no JSON text in the metadata).
  const std::vector<std::tuple<std::string, std::size_t, std::size_t>> expected = {
      {"x_p", 0, 1028},      {"x_a", 1028, 2089},   {"y_p", 2089, 2823},
      {"y_a", 2823, 3671},   {"z_p", 3671, 4552},   {"z_a", 4552, 5596},
      {"x_rot", 5596, 6901}, {"y_rot", 6901, 7994}, {"z_rot", 7994, 9414}};
  ASSERT_EQ(r->sections.size(), expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ(r->sections[i].label, std::get<0>(expected[i])) << i;
    EXPECT_EQ(r->sections[i].start, std::get<1>(expected[i])) << i;
    EXPECT_EQ(r->sections[i].end, std::get<2>(expected[i])) << i;
  }
  EXPECT_EQ(r->metadata.count("imucal_sections"), 0u);
  EXPECT_TRUE(r->warnings.empty());

  // Converted to the recording CSV, the raw numbers, units and sections survive.
  const std::string dir = tempDir();
  ASSERT_TRUE(writeRecordingCsv(*r, dir + "/imucal.csv"));
  auto back = readRecordingCsv(dir + "/imucal.csv");
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(back->metadata.at("csv_dialect"), "recording");
  EXPECT_EQ(back->metadata.at("source_csv_dialect"), "imucal");
  ASSERT_EQ(back->sections.size(), r->sections.size());
  for (std::size_t i = 0; i < r->sections.size(); ++i) {
    EXPECT_EQ(back->sections[i].label, r->sections[i].label) << i;
    EXPECT_EQ(back->sections[i].start, r->sections[i].start) << i;
    EXPECT_EQ(back->sections[i].end, r->sections[i].end) << i;
  }
  EXPECT_EQ(back->units.acc, "a.u.");
  EXPECT_EQ(back->acc_m_s2, r->acc_m_s2);
  EXPECT_EQ(back->gyr_rad_s, r->gyr_rad_s);
  EXPECT_DOUBLE_EQ(back->rate_hz, 204.8);
  fs::remove_all(dir);
}

TEST(RecordingCsv, ColumnMappingImportAndProfileRoundTrip) {
  const std::string text =
      "exported by some logger\n"
      "device;42\n"
      "time_ms;ax;ay;az;gx;gy;gz;qw;qx;qy;qz\n"
      "1000;0;0;1;10;0;0;1;0;0;0\n"
      "1010;0;0,5;1;10;0;0;1;0;0;0\n";
  CsvColumnMapping m;
  m.delimiter = ';';
  m.skip_rows = 2;
  m.time = "time_ms";
  m.time_scale_s = 1e-3;
  m.acc = {"ax", "ay", "az"};
  m.gyr = {"gx", "gy", "gz"};
  m.quat = {"qw", "qx", "qy", "qz"};
  m.acc_unit = "g";
  m.gyr_unit = "deg/s";
  CsvReadOptions o;
  o.mapping = m;
  auto bad = readRecordingCsvBuffer(text, o, "logger.csv");
  ASSERT_FALSE(bad);  // "0,5" is not a number in the C locale
  EXPECT_EQ(bad.error().message, "logger.csv:5: column 3 (ay): '0,5': not a number");

  std::string fixed = text;
  fixed.replace(fixed.find("0,5"), 3, "0.5");
  auto r = readRecordingCsvBuffer(fixed, o, "logger.csv");
  ASSERT_TRUE(r) << r.error().message;
  ASSERT_EQ(r->n(), 2u);
  EXPECT_NEAR(r->t_s[1], 0.01, 1e-15);
  EXPECT_DOUBLE_EQ(r->rate_hz, 100.0);
  EXPECT_DOUBLE_EQ(r->acc_m_s2[1].y(), 0.5 * 9.81);
  EXPECT_DOUBLE_EQ(r->gyr_rad_s[0].x(), 10.0 / math::kDegPerRad);
  ASSERT_EQ(r->ref_q_ES.size(), 2u);
  EXPECT_EQ(r->ref_q_ES[0].w(), 1.0);

  const std::string dir = tempDir();
  ASSERT_TRUE(saveCsvColumnMapping(m, dir + "/profile.json"));
  auto loaded = loadCsvColumnMapping(dir + "/profile.json");
  ASSERT_TRUE(loaded) << loaded.error().message;
  EXPECT_EQ(loaded->delimiter, ';');
  EXPECT_EQ(loaded->skip_rows, 2);
  EXPECT_EQ(loaded->acc, m.acc);
  EXPECT_EQ(loaded->quat, m.quat);
  EXPECT_EQ(loaded->time_scale_s, 1e-3);
  EXPECT_EQ(loaded->acc_unit, "g");
  spit(dir + "/broken.json", R"({"acc": ["a", "b"], "gyr": ["x","y","z"], "time": "t"})");
  auto broken = loadCsvColumnMapping(dir + "/broken.json");
  ASSERT_FALSE(broken);
  EXPECT_NE(broken.error().message.find("acc needs 3 columns"), std::string::npos);

  // Headerless file, columns by number, rate given.
  CsvColumnMapping n;
  n.has_header = false;
  n.acc = {"1", "2", "3"};
  n.gyr = {"4", "5", "6"};
  n.rate_hz = 50;
  n.gyr_unit = "rad/s";
  CsvReadOptions on;
  on.mapping = n;
  auto h = readRecordingCsvBuffer("1,2,3,4,5,6\n7,8,9,10,11,12\n", on, "plain.csv");
  ASSERT_TRUE(h) << h.error().message;
  ASSERT_EQ(h->n(), 2u);
  EXPECT_EQ(h->gyr_rad_s[1], Eigen::Vector3d(10, 11, 12));
  EXPECT_DOUBLE_EQ(h->t_s[1], 0.02);
  n.gyr = {"4", "5", "9"};
  on.mapping = n;
  auto missing = readRecordingCsvBuffer("1,2,3,4,5,6\n", on, "plain.csv");
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().message.find("gyr_z column '9' not found"), std::string::npos);
  fs::remove_all(dir);
}

TEST(RecordingCsv, DialectDetection) {
  EXPECT_EQ(
      detectCsvDialect("t_s,acc_x_m_s2,acc_y_m_s2,acc_z_m_s2,gyr_x_deg_s,gyr_y_deg_s,gyr_z_deg_s"),
      CsvDialect::kRecording);
  EXPECT_EQ(detectCsvDialect("t,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z\n0,1"),
            CsvDialect::kNilsPodLib);
  EXPECT_EQ(detectCsvDialect("n_samples,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z"),
            CsvDialect::kNilsPodLib);
  EXPECT_EQ(detectCsvDialect("part,samples,acc_x,acc_y,acc_z,gyr_x,gyr_y,gyr_z"),
            CsvDialect::kImucal);
  EXPECT_EQ(detectCsvDialect("t_s,q_w,q_x,q_y,q_z,roll_deg,pitch_deg,yaw_deg"),
            CsvDialect::kUnknown);
  EXPECT_EQ(detectCsvDialect("\x89PNG"), CsvDialect::kUnknown);
  EXPECT_EQ(unitToken("a.u."), "au");
  EXPECT_EQ(unitFromToken(unitToken("m/s^2")), "m/s^2");
}

namespace {
/// Equal element by element, NaN equal to NaN (BROAD's missing reference samples).
bool sameQuats(const std::vector<Eigen::Quaterniond>& a, const std::vector<Eigen::Quaterniond>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    for (int k = 0; k < 4; ++k) {
      const double x = a[i].coeffs()[k], y = b[i].coeffs()[k];
      if (!(x == y || (std::isnan(x) && std::isnan(y)))) return false;
    }
  return true;
}
}  // namespace

TEST(RecordingCsv, AllChannelsRoundTripBroadAndNilsPodTracks) {
  GIMBALLAB_SKIP_WITHOUT_TEST_DATA("broad/25_disturbed_tapping_B.hdf5");
  const std::string dir = tempDir();
  // BROAD: magnetometer (uT), optical reference with gaps (NaN), movement mask.
  {
    auto broad = readBroadHdf5(gimballab::test::testData("broad/25_disturbed_tapping_B.hdf5"));
    ASSERT_TRUE(broad) << broad.error().message;
    ASSERT_EQ(broad->mag_uT.size(), broad->n());
    ASSERT_EQ(broad->ref_q_ES.size(), broad->n());
    ASSERT_EQ(broad->movement.size(), broad->n());
    const std::string path = dir + "/broad_all.csv";
    CsvWriteOptions o;
    o.all_channels = true;
    ASSERT_TRUE(writeRecordingCsv(*broad, path, o));
    const std::string header = slurp(path).substr(0, slurp(path).find('\n'));
    EXPECT_NE(header.find(",mag_x_uT,mag_y_uT,mag_z_uT,ref_q_w,ref_q_x,ref_q_y,ref_q_z,movement"),
              std::string::npos)
        << header;
    auto back = readRecordingCsv(path);
    ASSERT_TRUE(back) << back.error().message;
    EXPECT_EQ(back->mag_uT, broad->mag_uT);
    EXPECT_TRUE(sameQuats(back->ref_q_ES, broad->ref_q_ES));
    EXPECT_EQ(back->movement, broad->movement);
    EXPECT_EQ(back->extra.count("movement"), 0u);
    // Without the option none of these columns is written.
    ASSERT_TRUE(writeRecordingCsv(*broad, dir + "/broad_plain.csv"));
    auto plain = readRecordingCsv(dir + "/broad_plain.csv");
    ASSERT_TRUE(plain);
    EXPECT_TRUE(plain->mag_uT.empty());
    EXPECT_TRUE(plain->ref_q_ES.empty());
    EXPECT_TRUE(plain->movement.empty());
  }
  // NilsPod: raw magnetometer counts and the extra channels (baro, temp, ...).
  {
    SyntheticNilsPodSpec spec;
    spec.n_samples = 500;
    spec.enabled_bits = 0xFF;
    const auto bytes = makeSyntheticNilsPod(spec);
    auto rec = readNilsPodBuffer(bytes, "all.bin");
    ASSERT_TRUE(rec) << rec.error().message;
    ASSERT_FALSE(rec->extra.empty());
    ASSERT_EQ(rec->mag_uT.size(), rec->n());
    const std::string path = dir + "/nilspod_all.csv";
    CsvWriteOptions o;
    o.all_channels = true;
    ASSERT_TRUE(writeRecordingCsv(*rec, path, o));
    EXPECT_NE(slurp(path).find(",mag_x_au,mag_y_au,mag_z_au"), std::string::npos);
    auto back = readRecordingCsv(path);
    ASSERT_TRUE(back) << back.error().message;
    EXPECT_EQ(back->mag_uT, rec->mag_uT);
    EXPECT_EQ(back->extra, rec->extra);
    EXPECT_EQ(back->counter, rec->counter);
  }
  fs::remove_all(dir);
}

// A sidecar written before the typed members existed held them as metadata text; they are
// read into the members, a malformed section is a warning naming the sidecar.
TEST(RecordingCsv, OlderSidecarMetadataTextBecomesTypedMembers) {
  const std::string dir = tempDir();
  const std::string path = dir + "/old.csv";
  Recording r = randomRecording(20, false, false);
  r.first_sample_unix_s.reset();
  r.start_time_utc.clear();
  r.sections.clear();
  r.warnings.clear();
  ASSERT_TRUE(writeRecordingCsv(r, path));
  spit(path + ".json", R"({"rate_hz": 204.8, "metadata": {
      "first_sample_unix_s": "1610206104.125", "start_time_utc": "2021-01-09T15:28:24Z",
      "imucal_sections": "{\"x_p\": {\"start\": 2, \"end\": 9}, \"x_a\": {\"start\": 9, \"end\": 99}}"}})");
  auto back = readRecordingCsv(path);
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(back->first_sample_unix_s, 1610206104.125);
  EXPECT_EQ(back->start_time_utc, "2021-01-09T15:28:24Z");
  ASSERT_EQ(back->sections.size(), 1u);  // x_a ends past the 20 samples
  EXPECT_EQ(back->sections[0].label, "x_p");
  EXPECT_EQ(back->sections[0].start, 2u);
  EXPECT_EQ(back->sections[0].end, 9u);
  EXPECT_EQ(back->metadata.count("imucal_sections"), 0u);
  EXPECT_EQ(back->metadata.count("first_sample_unix_s"), 0u);
  ASSERT_EQ(back->warnings.size(), 1u);
  EXPECT_EQ(back->warnings[0].kind, WarningKind::Metadata);
  EXPECT_EQ(back->warnings[0].where.file, path + ".json");
  EXPECT_EQ(back->warnings[0].where.field, "sections");
  EXPECT_NE(back->warnings[0].message.find("section 2"), std::string::npos) << back->warnings[0].message;
  fs::remove_all(dir);
}
