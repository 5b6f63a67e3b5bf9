// End-to-end tests of `gimballab-cli calibrate` and `apply-cal` (docs/CLI.md: flags, exit
// codes 0 / 1 / 2, one-line `error:` messages, JSON keys).
#include <gtest/gtest.h>

#include <unistd.h>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "core/calibration/calibration_info.hpp"
#include "core/io/recording_csv.hpp"
#include "test_paths.hpp"

using namespace gimballab::core;
namespace fs = std::filesystem;

namespace {

struct CliRun {
  int rc = -1;
  std::string out, err;
};

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

class CliCalibrate : public ::testing::Test {
 protected:
  fs::path dir = fs::temp_directory_path() / ("gimballab_cli_cal_" + std::to_string(::getpid()));
  void SetUp() override { fs::create_directories(dir); }
  void TearDown() override { fs::remove_all(dir); }

  CliRun cli(const std::string& args) {
    const fs::path o = dir / "stdout.txt", e = dir / "stderr.txt";
    const std::string cmd = std::string("'") + GIMBALLAB_CLI + "' " + args + " > '" + o.string() +
                            "' 2> '" + e.string() + "'";
    CliRun r;
    const int status = std::system(cmd.c_str());
    r.rc = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.out = slurp(o);
    r.err = slurp(e);
    return r;
  }
  std::string path(const std::string& name) const { return (dir / name).string(); }
  static std::string data(const std::string& rel) {
    return "'" + gimballab::test::testData(rel) + "'";
  }
};

double maxRelDev(const calibration::CalibrationInfo& a, const calibration::CalibrationInfo& b) {
  double m = 0.0;
  const auto f = [&](const auto& x, const auto& y) {
    for (Eigen::Index i = 0; i < x.size(); ++i)
      if (x.data()[i] != y.data()[i])
        m = std::max(m, std::abs(x.data()[i] - y.data()[i]) / std::abs(y.data()[i]));
  };
  f(a.K_a, b.K_a), f(a.R_a, b.R_a), f(a.b_a, b.b_a), f(a.K_g, b.K_g), f(a.R_g, b.R_g),
      f(a.K_ga, b.K_ga), f(a.b_g, b.b_g);
  return m;
}

}  // namespace

TEST_F(CliCalibrate, AnnotatedImucalSessionReproducesExampleCalibration) {
  GIMBALLAB_SKIP_WITHOUT_TEST_DATA("imucal/annotated_session.csv", "imucal/example_cal.json");
  const CliRun r = cli("calibrate " + data("imucal/annotated_session.csv") + " --out '" +
                       path("cal.json") + "' --from-units a.u.,a.u. --rate-hz 204.8 --json");
  ASSERT_EQ(r.rc, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["sections_source"], "annotated");
  EXPECT_EQ(j["sections"].size(), 9u);
  EXPECT_EQ(j["sections"]["y_a"]["start"], 2823);
  EXPECT_EQ(j["sections"]["y_a"]["end"], 3671);
  EXPECT_EQ(j["quality"]["static"].size(), 6u);
  EXPECT_EQ(j["quality"]["rotations"].size(), 3u);
  EXPECT_TRUE(j["quality"]["reversed_rotation"].get<bool>());
  EXPECT_EQ(j["expected_angle_deg"], -360.0);
  bool reversed = false;
  for (const auto& w : j["warnings"])
    reversed |= w.get<std::string>().find("reversed rotation") != std::string::npos;
  EXPECT_TRUE(reversed);

  const auto got = calibration::readCalibrationFile(path("cal.json"));
  const auto want =
      calibration::readCalibrationFile(gimballab::test::testData("imucal/example_cal.json"));
  ASSERT_TRUE(got.has_value()) << got.error().message;
  ASSERT_TRUE(want.has_value());
  EXPECT_EQ(got->format_version, "2.0.0");
  EXPECT_LT(maxRelDev(got->info, want->info), 1e-9);
}

TEST_F(CliCalibrate, SectionSourcesAndUsageErrors) {
  GIMBALLAB_SKIP_WITHOUT_TEST_DATA("imucal/annotated_session.csv", "imucal/example_cal.json");
  const std::string in =
      data("imucal/annotated_session.csv") + " --from-units a.u.,a.u. --rate-hz 204.8";
  CliRun r = cli("calibrate " + in + " --out '" + path("auto.json") + "' --auto --json");
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["sections_source"], "auto");

  std::ofstream(path("sections.json"))
      << R"({"x_p": {"start": 0, "end": 1028}, "x_a": {"start": 1028, "end": 2089},
    "y_p": {"start": 2089, "end": 2823}, "y_a": {"start": 2823, "end": 3671}, "z_p": {"start": 3671, "end": 4552},
    "z_a": {"start": 4552, "end": 5596}, "x_rot": {"start": 5596, "end": 6901}, "y_rot": {"start": 6901, "end": 7994},
    "z_rot": {"start": 7994, "end": 9414}})";
  r = cli("calibrate " + in + " --out '" + path("file.json") + "' --sections '" +
          path("sections.json") + "' --expected-angle 360 --json");
  ASSERT_EQ(r.rc, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["sections_source"], "file");
  EXPECT_FALSE(j["quality"]["reversed_rotation"].get<bool>());  // the turns were counter-clockwise
  EXPECT_GT(j["calibration"]["R_g"][0][0].get<double>(), 0.99);

  // Change against the annotated-section calibration: the auto sections differ only slightly.
  r = cli("calibrate " + in + " --out '" + path("auto2.json") + "' --auto --previous " +
          data("imucal/example_cal.json") + " --json");
  ASSERT_EQ(r.rc, 0) << r.err;
  const auto change = nlohmann::json::parse(r.out)["change_vs_previous"];
  ASSERT_TRUE(change.is_object());
  for (int i = 0; i < 3; ++i) {
    EXPECT_LT(change["R_a_column_angle_deg"][i].get<double>(), 0.02);
    EXPECT_LT(change["R_g_column_angle_deg"][i].get<double>(), 0.05);
  }

  r = cli("calibrate " + in + " --out '" + path("x.json") + "' --auto --sections '" +
          path("sections.json") + "'");
  EXPECT_EQ(r.rc, 2);
  r = cli("calibrate " + in + " --out '" + path("x.json") + "' --type magic");
  EXPECT_EQ(r.rc, 2);
  r = cli("calibrate " + in + " --out '" + path("x.json") + "' --expected-angle 0");
  EXPECT_EQ(r.rc, 2);
  EXPECT_EQ(r.err.rfind("error: ", 0), 0u);
  r = cli("calibrate " + in + " --out '" + path("t.json") + "' --type turntable --json");
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["expected_angle_deg"], -720.0);
  EXPECT_EQ(nlohmann::json::parse(r.out)["cal_type"], "Turntable");
}

TEST_F(CliCalibrate, NoCalibrationSessionFailsNamingMissingSections) {
  GIMBALLAB_SKIP_WITHOUT_TEST_DATA("nilspod/12_0_legacy_sample/NilsPodX-7FAD_20190430_0933.bin");
  const CliRun r =
      cli("calibrate " + data("nilspod/12_0_legacy_sample/NilsPodX-7FAD_20190430_0933.bin") +
          " --out '" + path("c.json") + "'");
  EXPECT_EQ(r.rc, 1);
  EXPECT_EQ(r.err.rfind("error: ", 0), 0u);
  EXPECT_NE(r.err.find("missing position x_p"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1);
  EXPECT_FALSE(fs::exists(path("c.json")));
}

TEST_F(CliCalibrate, ApplyCalAndUnitCheck) {
  GIMBALLAB_SKIP_WITHOUT_TEST_DATA("imucal/annotated_session.csv", "imucal/example_cal.json");
  CliRun r = cli("apply-cal " + data("imucal/annotated_session.csv") +
                 " --from-units a.u.,a.u. --rate-hz 204.8 --cal " +
                 data("imucal/example_cal.json") + " --out '" + path("calibrated.csv") + "'");
  ASSERT_EQ(r.rc, 0) << r.err;
  const auto rec = io::readRecordingCsv(path("calibrated.csv"));
  ASSERT_TRUE(rec.has_value()) << rec.error().message;
  EXPECT_EQ(rec->n(), 9414u);
  EXPECT_TRUE(rec->units.isSi());
  // sample 4000 lies in z_p: +Z up, at rest
  EXPECT_NEAR(rec->acc_m_s2[4000].z(), 9.81, 0.1);
  EXPECT_LT(rec->gyr_rad_s[4000].norm(), 0.05);

  // The calibrated file is in m/s^2 / deg/s; the calibration wants a.u.: refused, naming both.
  r = cli("apply-cal '" + path("calibrated.csv") + "' --cal " + data("imucal/example_cal.json") +
          " --out '" + path("twice.csv") + "'");
  EXPECT_EQ(r.rc, 1);
  EXPECT_NE(r.err.find("'a.u.'"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("'m/s^2'"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(path("twice.csv")));

  r = cli("apply-cal " + data("imucal/annotated_session.csv") +
          " --from-units a.u.,a.u. --rate-hz 204.8 --cal '" + path("none.json") + "' --out '" +
          path("x.csv") + "'");
  EXPECT_EQ(r.rc, 1);
  EXPECT_NE(r.err.find("none.json"), std::string::npos);
}

TEST_F(CliCalibrate, SimulatedSessionEndToEnd) {
  CliRun r = cli("simulate --protocol ferraris-cube --imu-errors typical --seed 4 --truth --out '" +
                 path("s.csv") + "' --json");
  ASSERT_EQ(r.rc, 0) << r.err;
  const auto truth = nlohmann::json::parse(r.out)["imu_errors"];
  r = cli("calibrate '" + path("s.csv") + "' --protocol ferraris-cube --out '" + path("c.json") +
          "' --json");
  ASSERT_EQ(r.rc, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["sections_source"], "auto");
  EXPECT_EQ(j["from_acc_unit"], "m/s^2");
  EXPECT_EQ(j["from_gyr_unit"], "deg/s");
  const auto& c = j["calibration"];
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(c["K_a"][i][i].get<double>() / truth["K_a"][i][i].get<double>(), 1.0, 1e-3);
    EXPECT_NEAR(c["K_g"][i][i].get<double>() / truth["K_g"][i][i].get<double>(), 1.0, 1e-3);
    EXPECT_NEAR(c["b_a"][i].get<double>(), truth["b_a"][i].get<double>(), 0.01);
    EXPECT_NEAR(c["b_g"][i].get<double>(), truth["b_g"][i].get<double>(), 0.05);
  }
  r = cli("apply-cal '" + path("s.csv") + "' --cal '" + path("c.json") + "' --out '" +
          path("cal.csv") + "' --json");
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["n_samples"],
            nlohmann::json::parse(slurp(dir / "s.csv.json"))["n_samples"]);
}
