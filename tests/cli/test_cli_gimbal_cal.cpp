// `gimbal-cal` and `evaluate --gimbal` as scripts use them: a simulated gimbal-identify session
// of a gimbal with typical construction errors, the gimbal model's JSON keys, and the corrected
// reference on a defined-steps session of the same gimbal.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <sys/wait.h>
#include <unistd.h>

#include "cli_run.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

using gimballab::test::CliRun;
using gimballab::test::lastStderr;

CliRun run(const std::string& args) { return gimballab::test::runCli(args); }

std::string q(const fs::path& p) { return "'" + p.string() + "'"; }

// rmse of `column` in the first data row of summary.csv.
double summaryValue(const fs::path& csv, const std::string& column) {
  std::ifstream f(csv);
  std::string header, row;
  std::getline(f, header);
  std::getline(f, row);
  auto split = [](const std::string& s) {
    std::vector<std::string> out;
    std::stringstream ss(s);
    std::string cell;
    while (std::getline(ss, cell, ',')) out.push_back(cell);
    return out;
  };
  const auto h = split(header), v = split(row);
  for (std::size_t i = 0; i < h.size() && i < v.size(); ++i)
    if (h[i] == column) return std::stod(v[i]);
  ADD_FAILURE() << column << " not in " << csv;
  return 0.0;
}

class CliGimbalCal : public ::testing::Test {
 protected:
  void SetUp() override {
    dir = fs::temp_directory_path() / ("gimballab_gimbal_cal_" + std::to_string(::getpid()));
    fs::create_directories(dir);
  }
  void TearDown() override {
    fs::remove_all(dir);
  }
  fs::path dir;
};

TEST_F(CliGimbalCal, EstimatesTheGimbalAndCorrectsTheEvaluationReference) {
  const fs::path id = dir / "identify.csv", gimbal = dir / "gimbal.json", truth = dir / "truth.json";
  CliRun r = run("simulate --protocol gimbal-identify --seed 4 --imu-errors none --gimbal-errors typical --json --out " + q(id));
  ASSERT_EQ(r.code, 0) << lastStderr();
  const json sim = json::parse(r.out);
  ASSERT_TRUE(sim.contains("gimbal_errors"));
  std::ofstream(truth) << sim.at("gimbal_errors").dump(2);

  r = run("gimbal-cal " + q(id) + " --out " + q(gimbal) + " --json");
  ASSERT_EQ(r.code, 0) << lastStderr();
  const json j = json::parse(r.out);
  ASSERT_TRUE(j.contains("gimbal_errors") && j.contains("gimbal_errors_std") && j.contains("not_identifiable"));
  // The keys of simulate's gimbal_errors, in both objects.
  for (const auto& [key, value] : sim.at("gimbal_errors").items()) {
    EXPECT_TRUE(j.at("gimbal_errors").contains(key)) << key;
    EXPECT_TRUE(j.at("gimbal_errors_std").contains(key)) << key;
  }
  EXPECT_EQ(j.at("gimbal_errors").size(), sim.at("gimbal_errors").size());
  std::vector<std::string> ni = j.at("not_identifiable").get<std::vector<std::string>>();
  std::sort(ni.begin(), ni.end());
  EXPECT_EQ(ni, (std::vector<std::string>{"bearing_wobble_deg", "bearing_wobble_phase_deg", "bearing_zero_deg",
                                          "inner_zero_deg", "outer_tilt_z_deg", "outer_zero_deg"}));
  for (const auto& key : ni) {
    EXPECT_TRUE(j.at("gimbal_errors_std").at(key).is_null()) << key;
    EXPECT_EQ(j.at("gimbal_errors").at(key).get<double>(), 0.0) << key;
  }
  for (const auto& [key, sd] : j.at("gimbal_errors_std").items()) {
    if (!sd.is_null()) {
      EXPECT_TRUE(sd.get<double>() > 0.0 && sd.get<double>() < 0.05) << key;
    }
  }
  ASSERT_TRUE(fs::exists(gimbal));
  EXPECT_EQ(json::parse(std::ifstream(gimbal)).at("gimbal_errors"), j.at("gimbal_errors"));

  // A defined-steps session of the same gimbal with an ideal sensor.
  const fs::path steps = dir / "steps.csv";
  r = run("simulate --protocol defined-steps-pitch --seed 4 --imu-errors none --gimbal-errors " + q(truth) + " --out " + q(steps));
  ASSERT_EQ(r.code, 0) << lastStderr();
  r = run("evaluate " + q(steps) + " --protocol defined-steps-pitch --filters madgwick --out " + q(dir / "nominal"));
  ASSERT_EQ(r.code, 0) << lastStderr();
  r = run("evaluate " + q(steps) + " --protocol defined-steps-pitch --filters madgwick --gimbal " + q(gimbal) +
          " --out " + q(dir / "corrected"));
  ASSERT_EQ(r.code, 0) << lastStderr();
  const double nominal = summaryValue(dir / "nominal" / "summary.csv", "rmse_pitch_deg");
  const double corrected = summaryValue(dir / "corrected" / "summary.csv", "rmse_pitch_deg");
  EXPECT_GT(nominal, 5.0 * corrected) << nominal << " vs " << corrected;
  EXPECT_LT(corrected, 0.05);
}

TEST_F(CliGimbalCal, WrongRecordingAndMissingModelAreOneErrorLine) {
  const fs::path rec = dir / "steps.csv";
  ASSERT_EQ(run("simulate --protocol steps18-pitch --imu-errors none --out " + q(rec)).code, 0) << lastStderr();
  CliRun r = run("gimbal-cal " + q(rec));
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(lastStderr().rfind("error: ", 0), 0u) << lastStderr();
  EXPECT_NE(lastStderr().find("static sections"), std::string::npos) << lastStderr();
  r = run("gimbal-cal " + q(rec) + " --protocol no-such-protocol");
  EXPECT_EQ(r.code, 2);
  r = run("evaluate " + q(rec) + " --protocol steps18-pitch --gimbal " + q(dir / "missing.json") + " --out " + q(dir / "e"));
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(lastStderr().find("missing.json"), std::string::npos) << lastStderr();
}

}  // namespace
