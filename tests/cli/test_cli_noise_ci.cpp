// gimballab-cli end to end: `simulate --protocol static-hold --hold-s`, `noise` (JSON keys of the
// contract, the figures against the simulated truth, bad spans, a moving recording) and
// `evaluate --ci` (the interval columns of summary.csv, summary.json, usage errors).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cli_run.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

using gimballab::test::CliRun;

fs::path dir() {
  static const fs::path d = [] {
    fs::path p = fs::temp_directory_path() / ("gimballab_cli_noise_" + std::to_string(::getpid()));
    fs::create_directories(p);
    return p;
  }();
  return d;
}

CliRun run(const std::string& args) { return gimballab::test::runCli(args); }

std::string q(const fs::path& p) { return "'" + p.string() + "'"; }

std::vector<std::string> splitCsv(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream s(line);
  std::string f;
  while (std::getline(s, f, ',')) out.push_back(f);
  return out;
}

class CliNoise : public ::testing::Test {
 protected:
  static void TearDownTestSuite() { fs::remove_all(dir()); }
};

}  // namespace

TEST_F(CliNoise, StaticHoldAndItsNoiseFigures) {
  // White noise and bias walks only (no quantisation), 5 min at 200 Hz.
  const fs::path imu = dir() / "noise_only.json";
  std::ofstream(imu) << R"({"acc_noise_ug_rtHz": 180, "gyr_noise_dps_rtHz": 0.007,
    "gyr_bias_walk_dps_rts": 2e-4, "acc_bias_walk_m_s2_rts": 1e-4, "quantise": false})";
  const fs::path csv = dir() / "hold.csv";
  CliRun r = run("simulate --protocol static-hold --hold-s 300 --rate-hz 200 --seed 5 --imu-errors " +
                 q(imu) + " --out " + q(csv) + " --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const json sim = json::parse(r.out);
  EXPECT_GE(sim["duration_s"].get<double>(), 300.0);
  EXPECT_LT(sim["duration_s"].get<double>(), 303.0);
  EXPECT_EQ(sim["imu_errors"]["acc_bias_walk_m_s2_rts"].get<double>(), 1e-4);

  r = run("noise " + q(csv) + " --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(r.out);
  for (const char* k : {"taus_s", "adev", "gyr_arw_deg_rt_h", "gyr_bias_instability_deg_h",
                        "acc_vrw_m_s_rt_h", "acc_bias_instability_m_s2", "gyr_rrw_deg_h_rt_h",
                        "acc_rrw_m_s2_rt_h"})
    EXPECT_TRUE(j.contains(k)) << k;
  for (const char* k : {"acc_x_m_s2", "acc_y_m_s2", "acc_z_m_s2", "gyr_x_deg_s", "gyr_y_deg_s",
                        "gyr_z_deg_s"})
    EXPECT_EQ(j["adev"][k].size(), j["taus_s"].size()) << k;
  EXPECT_NEAR(j["taus_s"][0].get<double>(), 0.005, 1e-12);
  // Truth: one-sided densities over the Nyquist band, N = d / sqrt(2) (see test_allan.cpp).
  const double arw = 0.007 / std::sqrt(2.0) * 60.0;
  const double vrw = 180e-6 * 9.81 / std::sqrt(2.0) * 60.0;
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(j["gyr_arw_deg_rt_h"][k].get<double>() / arw, 1.0, 0.05);
    EXPECT_NEAR(j["acc_vrw_m_s_rt_h"][k].get<double>() / vrw, 1.0, 0.05);
    EXPECT_GT(j["gyr_bias_instability_deg_h"][k].get<double>(), 0.0);
  }

  // Human text: the curves and the figures table.
  r = run("noise " + q(csv) + " --from-s 20 --to-s 280");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("gyr_z_deg_s"), std::string::npos);
  EXPECT_NE(r.out.find("deg/sqrt(h)"), std::string::npos);
  EXPECT_NE(r.out.find("Bias instability"), std::string::npos);

  // Bad spans: usage (2) naming the flag; too short a span: failure (1).
  r = run("noise " + q(csv) + " --from-s 200 --to-s 100");
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(r.err.rfind("error: --from-s", 0), 0u) << r.err;
  r = run("noise " + q(csv) + " --to-s 9999");
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(r.err.rfind("error: --to-s", 0), 0u) << r.err;
  r = run("noise " + q(csv) + " --from-s 10 --to-s 13");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("too short"), std::string::npos) << r.err;
  r = run("noise " + q(dir() / "missing.csv"));
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(r.err.rfind("error: ", 0), 0u);

  r = run("simulate --protocol static-hold --hold-s -5 --out " + q(dir() / "x.csv"));
  EXPECT_EQ(r.code, 2);
}

TEST_F(CliNoise, MovingRecordingIsWarnedAboutByChannel) {
  const fs::path csv = dir() / "steps.csv";
  ASSERT_EQ(run("simulate --protocol steps18-pitch --imu-errors none --seed 2 --out " + q(csv)).code, 0);
  const CliRun r = run("noise " + q(csv));
  ASSERT_EQ(r.code, 0) << r.err;
  // The outer device turns the sensor about Y_S: gyr_y moves, gyr_x does not.
  EXPECT_NE(r.err.find("warning: "), std::string::npos);
  EXPECT_NE(r.err.find("gyr_y_deg_s is not static"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("gyr_x_deg_s is not static"), std::string::npos) << r.err;
}

TEST_F(CliNoise, EvaluateWithBootstrapIntervals) {
  std::string files;
  for (int rep = 1; rep <= 4; ++rep) {
    const fs::path csv = dir() / ("rep" + std::to_string(rep) + ".csv");
    ASSERT_EQ(run("simulate --protocol steps18-pitch --seed " + std::to_string(20 + rep) +
                  " --imu-errors typical --sensor-id simA --out " + q(csv))
                  .code,
              0);
    files += q(csv) + " ";
  }
  const fs::path out = dir() / "eval";
  CliRun r = run("evaluate " + files + "--protocol steps18-pitch --filters gyro,madgwick --ci 95 " +
                 "--bootstrap 500 --seed 3 --out " + q(out) + " --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(r.out);
  ASSERT_TRUE(j.contains("confidence_intervals"));
  EXPECT_EQ(j["confidence_intervals"]["n_resamples"].get<int>(), 500);
  EXPECT_EQ(j["confidence_intervals"]["comparisons"].size(), 1u);
  for (const auto& t : j["tables"]) {
    EXPECT_LE(t["rmse_pitch_ci_lo_deg"].get<double>(), t["rmse_pitch_deg"].get<double>());
    EXPECT_GE(t["rmse_pitch_ci_hi_deg"].get<double>(), t["rmse_pitch_deg"].get<double>());
  }
  std::ifstream f(out / "summary.csv");
  std::string header, row;
  std::getline(f, header);
  EXPECT_EQ(header,
            "sensor,filter,rmse_roll_deg,rmse_pitch_deg,std_roll_deg,std_pitch_deg,n_repetitions,"
            "rmse_roll_ci_lo_deg,rmse_roll_ci_hi_deg,rmse_pitch_ci_lo_deg,rmse_pitch_ci_hi_deg");
  int rows = 0;
  while (std::getline(f, row)) {
    const auto c = splitCsv(row);
    ASSERT_EQ(c.size(), 11u) << row;
    EXPECT_LE(std::stod(c[7]), std::stod(c[2]));
    EXPECT_GE(std::stod(c[8]), std::stod(c[2]));
    EXPECT_LE(std::stod(c[9]), std::stod(c[3]));
    EXPECT_GE(std::stod(c[10]), std::stod(c[3]));
    ++rows;
  }
  EXPECT_EQ(rows, 2);
  const json written = json::parse(std::ifstream(out / "summary.json"));
  EXPECT_TRUE(written.contains("confidence_intervals"));

  // The same seed gives the same intervals; the text shows the paired comparison.
  r = run("evaluate " + files + "--protocol steps18-pitch --filters gyro,madgwick --ci 95 " +
          "--bootstrap 500 --seed 3 --out " + q(dir() / "eval2"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("Paired comparison"), std::string::npos);
  std::ifstream a(out / "summary.csv"), b(dir() / "eval2" / "summary.csv");
  std::stringstream sa, sb;
  sa << a.rdbuf();
  sb << b.rdbuf();
  EXPECT_EQ(sa.str(), sb.str());

  // Without --ci the columns of the contract stay as they were.
  ASSERT_EQ(run("evaluate " + files + "--protocol steps18-pitch --filters gyro --out " + q(dir() / "eval3")).code, 0);
  std::ifstream plain(dir() / "eval3" / "summary.csv");
  std::getline(plain, header);
  EXPECT_EQ(header, "sensor,filter,rmse_roll_deg,rmse_pitch_deg,std_roll_deg,std_pitch_deg,n_repetitions");

  r = run("evaluate " + files + "--protocol steps18-pitch --ci 100 --out " + q(dir() / "eval4"));
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(r.err.rfind("error: --ci", 0), 0u) << r.err;
  r = run("evaluate " + files + "--protocol steps18-pitch --ci 95 --bootstrap 5 --out " + q(dir() / "eval4"));
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(r.err.rfind("error: --bootstrap", 0), 0u) << r.err;
}
