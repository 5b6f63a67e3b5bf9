// `filters` and `tune` as scripts use them: the registry listing of the contract, and the grid
// search whose BROAD curve must pass through what `broad` gives at each grid value.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>
#include <algorithm>
#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/evaluation/tuning.hpp"
#include "core/filters/broad_metric.hpp"
#include "core/filters/filter_registry.hpp"
#include "core/io/broad_reader.hpp"
#include "cli_run.hpp"
#include "test_paths.hpp"

using nlohmann::json;

namespace {

using gimballab::test::CliRun;

CliRun run(const std::string& args) { return gimballab::test::runCli(args); }

const char* const kTrials[] = {"02_undisturbed_slow_rotation_B.hdf5",
                               "16_undisturbed_fast_translation_B.hdf5",
                               "25_disturbed_tapping_B.hdf5", "27_disturbed_phone_vibration_B.hdf5",
                               "32_disturbed_attached_magnet_1cm.hdf5"};

std::string trialArgs() {
  std::string s;
  for (const char* t : kTrials)
    s += " '" + gimballab::test::testData(std::string("broad/") + t) + "'";
  return s;
}

std::string exact(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

}  // namespace

TEST(CliFilters, JsonListsTheRegistryWithRanges) {
  const CliRun r = run("filters --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(r.out);
  ASSERT_TRUE(j["filters"].is_array());
  const auto& reg = gimballab::core::filters::listFilters();
  ASSERT_EQ(j["filters"].size(), reg.size());
  for (std::size_t i = 0; i < reg.size(); ++i) {
    const json& f = j["filters"][i];
    EXPECT_EQ(f["name"], reg[i].name);
    EXPECT_TRUE(f["title"].is_string() && !f["title"].get<std::string>().empty()) << f.dump();
    ASSERT_EQ(f["params"].size(), reg[i].params.size()) << reg[i].name;
    for (const json& p : f["params"])
      for (const char* k : {"name", "unit", "default", "min", "max"})
        EXPECT_TRUE(p.contains(k)) << k << p.dump();
  }
  // The thesis defaults and the ranges the registry gives them.
  const json& mw = j["filters"][1];
  EXPECT_EQ(mw["name"], "madgwick");
  EXPECT_EQ(mw["title"], "Madgwick");
  EXPECT_EQ(mw["params"][0]["name"], "beta");
  EXPECT_EQ(mw["params"][0]["unit"], "rad/s");
  EXPECT_DOUBLE_EQ(mw["params"][0]["default"].get<double>(), 0.18);
  EXPECT_DOUBLE_EQ(mw["params"][0]["min"].get<double>(), 0.0);
  EXPECT_DOUBLE_EQ(mw["params"][0]["max"].get<double>(), 1.0);
  const json& mh = j["filters"][2];
  EXPECT_EQ(mh["name"], "mahony");
  EXPECT_EQ(mh["params"][0]["name"], "kp");
  EXPECT_DOUBLE_EQ(mh["params"][0]["default"].get<double>(), 0.28);
  EXPECT_EQ(mh["params"][1]["name"], "ki");
  EXPECT_EQ(mh["params"][1]["unit"], "1/s^2");
  EXPECT_DOUBLE_EQ(mh["params"][1]["default"].get<double>(), 0.02);
  // Every default lies in its range.
  for (const json& f : j["filters"])
    for (const json& p : f["params"]) {
      if (p["min"].is_number()) {
        EXPECT_LE(p["min"].get<double>(), p["default"].get<double>()) << p.dump();
      }
      if (p["max"].is_number()) {
        EXPECT_GE(p["max"].get<double>(), p["default"].get<double>()) << p.dump();
      }
    }
}

TEST(CliFilters, TextNamesEveryFilter) {
  const CliRun r = run("filters");
  ASSERT_EQ(r.code, 0) << r.err;
  for (const auto& f : gimballab::core::filters::listFilters())
    EXPECT_NE(r.out.find(f.name), std::string::npos) << f.name;
  EXPECT_NE(r.out.find("beta"), std::string::npos);
}

TEST(TuneAxis, ValuesAreInclusiveAndExactAtTheEnds) {
  using gimballab::core::evaluation::TuneAxis;
  const auto lin = TuneAxis{"beta", 0.01, 0.05, 5, false}.values();
  ASSERT_EQ(lin.size(), 5u);
  EXPECT_EQ(lin.front(), 0.01);
  EXPECT_EQ(lin.back(), 0.05);
  EXPECT_NEAR(lin[2], 0.03, 1e-15);
  const auto lg = TuneAxis{"beta", 0.001, 1.0, 4, true}.values();
  ASSERT_EQ(lg.size(), 4u);
  EXPECT_EQ(lg.front(), 0.001);
  EXPECT_NEAR(lg[1], 0.01, 1e-15);
  EXPECT_NEAR(lg[2], 0.1, 1e-14);
  EXPECT_EQ(lg.back(), 1.0);
  EXPECT_EQ((TuneAxis{"beta", 0.2, 0.4, 1, false}.values()), std::vector<double>{0.2});
  EXPECT_TRUE((TuneAxis{"beta", 0.2, 0.4, 0, false}.values().empty()));
}

TEST(CliTune, MadgwickCurveEqualsBroadAtEveryGridValue) {
  for (const char* t : kTrials) GIMBALLAB_SKIP_WITHOUT_TEST_DATA(std::string("broad/") + t);
  const CliRun r = run("tune --json --filter madgwick --param beta=0.02:0.1:3" + trialArgs());
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["filter"], "madgwick");
  EXPECT_EQ(j["metric"], "broad");
  ASSERT_EQ(j["grid"].size(), 3u);
  double best = 1e9;
  for (const json& g : j["grid"]) {
    const double beta = g["params"]["beta"].get<double>();
    const CliRun b =
        run("broad --json --filter madgwick --param beta=" + exact(beta) + trialArgs());
    ASSERT_EQ(b.code, 0) << b.err;
    const json bj = json::parse(b.out);
    EXPECT_NEAR(g["mean_rmse_deg"].get<double>(), bj["mean_inclination_rmse_deg"].get<double>(),
                1e-9)
        << beta;
    for (std::size_t i = 0; i < 5; ++i)
      EXPECT_NEAR(g["rmse_deg"][i].get<double>(),
                  bj["trials"][i]["inclination_rmse_deg"].get<double>(), 1e-9);
    best = std::min(best, g["mean_rmse_deg"].get<double>());
  }
  EXPECT_DOUBLE_EQ(j["grid"][0]["params"]["beta"].get<double>(), 0.02);
  EXPECT_DOUBLE_EQ(j["grid"][1]["params"]["beta"].get<double>(), 0.06);
  EXPECT_DOUBLE_EQ(j["grid"][2]["params"]["beta"].get<double>(), 0.1);
  EXPECT_DOUBLE_EQ(j["best"]["mean_rmse_deg"].get<double>(), best);
  // On these five trials the mean error of Madgwick from BROAD's start is smallest near
  // beta 0.06 (3.360, 1.925, 2.342 deg at 0.02, 0.06, 0.1).
  EXPECT_DOUBLE_EQ(j["best"]["params"]["beta"].get<double>(), 0.06);
  EXPECT_NEAR(j["best"]["mean_rmse_deg"].get<double>(), 1.925, 0.001);
}

TEST(CliTune, TwoAxesAreRowMajorAndTextIsATable) {
  GIMBALLAB_SKIP_WITHOUT_TEST_DATA("broad/02_undisturbed_slow_rotation_B.hdf5");
  const std::string trial =
      " '" + gimballab::test::testData("broad/02_undisturbed_slow_rotation_B.hdf5") + "'";
  const CliRun r =
      run("tune --json --filter mahony --param kp=0.1:0.3:2 --param ki=0.001:0.01:2 --log" + trial);
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(r.out);
  ASSERT_EQ(j["grid"].size(), 4u);
  EXPECT_DOUBLE_EQ(j["grid"][1]["params"]["kp"].get<double>(), 0.1);
  EXPECT_DOUBLE_EQ(j["grid"][1]["params"]["ki"].get<double>(), 0.01);
  EXPECT_DOUBLE_EQ(j["grid"][2]["params"]["kp"].get<double>(), 0.3);
  EXPECT_DOUBLE_EQ(j["grid"][2]["params"]["ki"].get<double>(), 0.001);
  const CliRun t = run("tune --filter mahony --param kp=0.1:0.3:2 --param ki=0.001:0.01:2" + trial);
  ASSERT_EQ(t.code, 0) << t.err;
  EXPECT_NE(t.out.find("best: "), std::string::npos) << t.out;
  EXPECT_NE(t.out.find("kp\\ki"), std::string::npos) << t.out;
}

TEST(CliTune, UsageErrorsExitTwoWithOneErrorLine) {
  const std::string trial =
      " '" + gimballab::test::testData("broad/02_undisturbed_slow_rotation_B.hdf5") + "'";
  for (const std::string args :
       {"--filter madgwick --param beta=0.1:0.2", "--filter madgwick --param beta=0.1:x:3",
        "--filter madgwick --param beta=0.1:0.2:0", "--filter madgwick --param beta=0.1:0.2:2.5",
        "--filter madgwick --param gamma=0.1:0.2:3", "--filter nosuch --param beta=0.1:0.2:3",
        "--filter madgwick --param beta=-1:0.2:3", "--filter madgwick --param beta=0:0.2:3 --log",
        "--filter mahony --param kp=0.1:0.2:2 --param kp=0.3:0.4:2",
        "--filter madgwick --param beta=0.1:0.2:3 --metric best",
        "--filter madgwick --param beta=0.1:0.2:3 --metric thesis"}) {
    const CliRun r = run("tune " + args + trial);
    EXPECT_EQ(r.code, 2) << args << "\n" << r.out << r.err;
    EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << args << ": " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << args << ": " << r.err;
  }
  const CliRun u = run("tune --filter madgwick --param gamma=0.1:0.2:3" + trial);
  EXPECT_NE(u.err.find("gamma"), std::string::npos) << u.err;
  const CliRun m = run("tune --filter madgwick --param beta=0.1:0.2:3 /nonexistent/file.hdf5");
  EXPECT_EQ(m.code, 1) << m.err;
}

TEST(CliTune, ThesisMetricIsTheEvaluationsRmseOverTheSteps) {
  // Two simulated 18 deg sessions (two sensors): each grid point's error per recording equals
  // `evaluate --aggregate repetitions` (RMSE over the steps of the evaluated angle, pitch).
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("gimballab_tune_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::string files;
  for (const char* id : {"simA", "simB"}) {
    const fs::path f = dir / (std::string(id) + ".csv");
    const CliRun s =
        run("simulate --protocol steps18-pitch --imu-errors typical --seed " +
            std::to_string(id[3] - 'A' + 4) + " --sensor-id " + id + " --out '" + f.string() + "'");
    ASSERT_EQ(s.code, 0) << s.err;
    files += " '" + f.string() + "'";
  }
  const CliRun r =
      run("tune --json --metric thesis --protocol steps18-pitch --filter madgwick --param "
          "beta=0.05:0.2:2" +
          files);
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["metric"], "thesis");
  ASSERT_EQ(j["grid"].size(), 2u);
  for (const json& g : j["grid"]) {
    const fs::path out = dir / "eval";
    const CliRun e = run("evaluate" + files +
                         " --protocol steps18-pitch --filters madgwick --aggregate repetitions " +
                         "--param madgwick.beta=" + exact(g["params"]["beta"].get<double>()) +
                         " --json --out '" + out.string() + "'");
    ASSERT_EQ(e.code, 0) << e.err;
    std::ifstream csv(out / "summary.csv");
    std::string line;
    std::getline(csv, line);  // sensor,filter,rmse_roll_deg,rmse_pitch_deg,...
    for (std::size_t i = 0; i < 2; ++i) {
      ASSERT_TRUE(std::getline(csv, line));
      std::stringstream cells(line);
      std::string sensor, filter, roll, pitch;
      std::getline(cells, sensor, ',');
      std::getline(cells, filter, ',');
      std::getline(cells, roll, ',');
      std::getline(cells, pitch, ',');
      EXPECT_EQ(sensor, i == 0 ? "simA" : "simB");
      EXPECT_NEAR(g["rmse_deg"][i].get<double>(), std::stod(pitch), 1e-12) << line;
    }
    EXPECT_NEAR(g["mean_rmse_deg"].get<double>(),
                0.5 * (g["rmse_deg"][0].get<double>() + g["rmse_deg"][1].get<double>()), 1e-15);
  }
  // A construction check has no evaluated angle: usage error.
  EXPECT_EQ(run("tune --metric thesis --protocol construction-check-z --filter madgwick --param "
                "beta=0.05:0.2:2" +
                files)
                .code,
            2);
  fs::remove_all(dir);
}

TEST(TuneFilter, ReportsProgressAndCancels) {
  using namespace gimballab::core;
  GIMBALLAB_SKIP_WITHOUT_TEST_DATA("broad/02_undisturbed_slow_rotation_B.hdf5");
  auto rec =
      io::readBroadHdf5(gimballab::test::testData("broad/02_undisturbed_slow_rotation_B.hdf5"));
  ASSERT_TRUE(rec) << rec.error().message;
  const std::vector<Recording> inputs = {*rec, *rec};
  evaluation::TuneRequest q;
  q.filter = "mahony";
  q.base_params = {{"ki", 0.002}};
  q.axes = {{"kp", 0.1, 0.3, 3, false}};
  q.metric = "broad";
  std::size_t last_done = 0, total = 0;
  auto r = evaluation::tuneFilter(q, inputs, [&](std::size_t done, std::size_t n) {
    last_done = std::max(last_done, done);
    total = n;
    return true;
  });
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(total, 6u);
  EXPECT_EQ(last_done, 6u);
  ASSERT_EQ(r->grid.size(), 3u);
  for (const auto& p : r->grid) {
    ASSERT_EQ(p.rmse_deg.size(), 2u);
    EXPECT_EQ(p.rmse_deg[0], p.rmse_deg[1]);  // the same trial twice
    EXPECT_EQ(p.params.size(), 1u);           // the axis only, not the fixed ki
  }
  // The middle point is the filter run from BROAD's start, scored by the BROAD metric.
  auto direct = filters::runFilter("mahony", {{"kp", 0.2}, {"ki", 0.002}}, *rec,
                                   filters::InitMode::BroadFirst);
  ASSERT_TRUE(direct);
  EXPECT_EQ(r->grid[1].params.at("kp"), 0.2);
  EXPECT_EQ(r->grid[1].rmse_deg[0], filters::broadErrors(*direct, *rec)->inclination_rmse_deg);
  EXPECT_EQ(r->best, static_cast<std::size_t>(std::min_element(r->grid.begin(), r->grid.end(),
                                                               [](const auto& a, const auto& b) {
                                                                 return a.mean_rmse_deg <
                                                                        b.mean_rmse_deg;
                                                               }) -
                                              r->grid.begin()));
  // Cancelled by the progress callback, and by the flag.
  auto c = evaluation::tuneFilter(q, inputs, [](std::size_t, std::size_t) { return false; });
  ASSERT_FALSE(c);
  EXPECT_EQ(c.error().kind, ErrorKind::Cancelled);
  std::atomic<bool> stop{true};
  auto d = evaluation::tuneFilter(q, inputs, {}, &stop);
  ASSERT_FALSE(d);
  EXPECT_EQ(d.error().kind, ErrorKind::Cancelled);
  // A recording without the BROAD reference cannot be scored by the BROAD metric.
  Recording bare = *rec;
  bare.ref_q_ES.clear();
  auto e = evaluation::tuneFilter(q, {bare});
  ASSERT_FALSE(e);
  EXPECT_EQ(e.error().kind, ErrorKind::Format);
}
