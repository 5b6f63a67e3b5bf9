// gimballab-cli as scripts use it: names, flags, exit codes, JSON keys and CSV columns of the
// command-line contract.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <sys/wait.h>
#include <unistd.h>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/io/recording_csv.hpp"
#include "core/session/session_writer.hpp"
#include "protocols/protocol_test_util.hpp"
#include "test_paths.hpp"
#include "cli_run.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {
using gimballab::test::CliRun;
using gimballab::test::lastStderr;

CliRun run(const std::string& args) { return gimballab::test::runCli(args); }

std::string firstLine(const fs::path& p) {
  std::ifstream f(p);
  std::string line;
  std::getline(f, line);
  return line;
}

class CliContract : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir = fs::temp_directory_path() / ("gimballab_cli_" + std::to_string(::getpid()));
    fs::create_directories(dir);
  }
  static void TearDownTestSuite() { fs::remove_all(dir); }
  static fs::path dir;
};
fs::path CliContract::dir;

std::string q(const fs::path& p) { return "'" + p.string() + "'"; }
}  // namespace

TEST_F(CliContract, EveryCommandAnswersHelp) {
  for (const char* c : {"info", "convert", "simulate", "protocols", "calibrate", "apply-cal", "orient", "evaluate",
                        "broad", "bench", "report", "demo", "align"}) {
    const CliRun r = run(std::string(c) + " --help");
    EXPECT_EQ(r.code, 0) << c << ": " << lastStderr();
    EXPECT_FALSE(r.out.empty()) << c;
  }
}

TEST_F(CliContract, BadUsageExitsWith2AndOneErrorLine) {
  CliRun r = run("simulate --out x.csv");  // --protocol missing
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(lastStderr().rfind("error: ", 0), 0u) << lastStderr();
  r = run("no-such-command");
  EXPECT_EQ(r.code, 2);
}

TEST_F(CliContract, FailuresExitWith1NamingTheFile) {
  const fs::path junk = dir / "junk.bin";
  std::ofstream(junk) << "definitely not a recording\n";
  const CliRun r = run("info " + q(junk));
  EXPECT_EQ(r.code, 1);
  const std::string err = lastStderr();
  EXPECT_EQ(err.rfind("error: ", 0), 0u) << err;
  EXPECT_NE(err.find("junk.bin"), std::string::npos) << err;
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
}

TEST_F(CliContract, InfoJsonOnRealNilsPod) {
  GIMBALLAB_SKIP_WITHOUT_TEST_DATA("nilspod/14_1_legacy_sample/NilsPodX-4BFA_20190611_1348.bin");
  const CliRun r = run("info --json " + q(gimballab::test::testData("nilspod/14_1_legacy_sample/NilsPodX-4BFA_20190611_1348.bin")));
  ASSERT_EQ(r.code, 0) << lastStderr();
  const json j = json::parse(r.out);
  for (const char* k : {"format", "n_samples", "sampling_rate_hz", "duration_s", "sensors", "firmware", "sensor_id",
                        "acc_range_g", "gyro_range_dps", "start_time_utc", "warnings"})
    EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_EQ(j["format"], "nilspod");
  EXPECT_EQ(j["firmware"], "0.14.1");
  EXPECT_EQ(j["sensor_id"], "4bfa");
  EXPECT_DOUBLE_EQ(j["sampling_rate_hz"].get<double>(), 204.8);
}

TEST_F(CliContract, SimulateCalibrateApplyOrientEvaluate) {
  // A Ferraris session with typical IMU errors: auto sections, calibration, application.
  const fs::path s = dir / "ferraris.csv", cal = dir / "cal.json", applied = dir / "applied.csv";
  CliRun r = run("simulate --protocol ferraris-gimbal --imu-errors typical --seed 3 --truth --json --out " + q(s));
  ASSERT_EQ(r.code, 0) << lastStderr();
  const json truth = json::parse(r.out);
  EXPECT_TRUE(truth.contains("imu_errors"));
  EXPECT_EQ(firstLine(s).rfind("t_s,acc_x_m_s2,acc_y_m_s2,acc_z_m_s2,gyr_x_deg_s,gyr_y_deg_s,gyr_z_deg_s", 0), 0u);
  EXPECT_NE(firstLine(s).find("true_q_w,true_q_x,true_q_y,true_q_z"), std::string::npos);

  r = run("calibrate " + q(s) + " --auto --json --out " + q(cal));
  ASSERT_EQ(r.code, 0) << lastStderr();
  const json cj = json::parse(r.out);
  EXPECT_TRUE(cj.contains("sections"));
  std::ifstream cf(cal);
  const json calJson = json::parse(cf);
  // imucal keys in imucal's order.
  std::ifstream cf2(cal);
  std::vector<std::string> keys;
  const nlohmann::ordered_json ordered = nlohmann::ordered_json::parse(cf2);
  for (auto it = ordered.begin(); it != ordered.end(); ++it) keys.push_back(it.key());
  EXPECT_EQ(keys, (std::vector<std::string>{"acc_unit", "gyr_unit", "from_acc_unit", "from_gyr_unit", "comment", "K_a", "R_a",
                                            "b_a", "K_g", "R_g", "K_ga", "b_g", "cal_type", "_format_version"}));
  EXPECT_TRUE(calJson.contains("K_a") && calJson.contains("b_g") && calJson.contains("_format_version"));
  // Recovered acc bias close to the truth (typical errors: up to 0.6 m/s^2).
  for (int i = 0; i < 3; ++i)
    EXPECT_NEAR(calJson["b_a"][i].get<double>(), truth["imu_errors"]["b_a"][i].get<double>(), 0.01);

  r = run("apply-cal " + q(s) + " --cal " + q(cal) + " --out " + q(applied));
  ASSERT_EQ(r.code, 0) << lastStderr();
  EXPECT_EQ(firstLine(applied).rfind("t_s,acc_x_m_s2", 0), 0u);

  const fs::path orient = dir / "orient.csv";
  r = run("orient " + q(applied) + " --filter madgwick --param beta=0.1 --out " + q(orient));
  ASSERT_EQ(r.code, 0) << lastStderr();
  EXPECT_EQ(firstLine(orient), "t_s,q_w,q_x,q_y,q_z,roll_deg,pitch_deg,yaw_deg");
  r = run("orient " + q(applied) + " --filter nosuchfilter --out " + q(orient));
  EXPECT_NE(r.code, 0);
  EXPECT_NE(lastStderr().find("nosuchfilter"), std::string::npos);

  // Two repetitions of the 18 deg method, evaluated.
  std::string files;
  for (int rep = 1; rep <= 2; ++rep) {
    const fs::path f = dir / ("steps18_" + std::to_string(rep) + ".csv");
    r = run("simulate --protocol steps18-pitch --imu-errors none --seed " + std::to_string(rep) + " --sensor-id simA --out " + q(f));
    ASSERT_EQ(r.code, 0) << lastStderr();
    files += q(f) + " ";
  }
  const fs::path out = dir / "eval";
  r = run("evaluate " + files + "--protocol steps18-pitch --filters gyro,madgwick,mahony --out " + q(out));
  ASSERT_EQ(r.code, 0) << lastStderr();
  EXPECT_EQ(firstLine(out / "steps.csv"), "sensor,repetition,filter,step,expected_deg,roll_err_deg,pitch_err_deg,angle_err_deg");
  EXPECT_EQ(firstLine(out / "summary.csv"), "sensor,filter,rmse_roll_deg,rmse_pitch_deg,std_roll_deg,std_pitch_deg,n_repetitions");
  std::ifstream sj(out / "summary.json");
  const json summary = json::parse(sj);
  ASSERT_TRUE(summary.contains("tables"));
  // Ideal IMU and gimbal: gyro integration and Mahony within 0.01 deg. Madgwick's normalised
  // gradient step (beta dt per sample) keeps it in a limit cycle about the truth, about 0.02 deg
  // RMSE at beta 0.18 and 204.8 Hz.
  for (const auto& row : summary["tables"]) {
    const double bound = row["filter"] == "madgwick" ? 0.05 : 0.01;
    EXPECT_LT(row["rmse_pitch_deg"].get<double>(), bound) << row.dump();
  }
}

TEST_F(CliContract, BroadJson) {
  GIMBALLAB_SKIP_WITHOUT_TEST_DATA("broad/02_undisturbed_slow_rotation_B.hdf5");
  const CliRun r = run("broad --json --filter madgwick --param beta=0.18 " +
                    q(gimballab::test::testData("broad/02_undisturbed_slow_rotation_B.hdf5")));
  ASSERT_EQ(r.code, 0) << lastStderr();
  const json j = json::parse(r.out);
  ASSERT_EQ(j["trials"].size(), 1u);
  for (const char* k : {"file", "n_samples", "inclination_rmse_deg"}) EXPECT_TRUE(j["trials"][0].contains(k)) << k;
  EXPECT_NEAR(j["mean_inclination_rmse_deg"].get<double>(), 1.180, 0.05);
}

TEST_F(CliContract, BenchJson) {
  const CliRun r = run("bench --json --samples 20000");
  ASSERT_EQ(r.code, 0) << lastStderr();
  const json j = json::parse(r.out);
  for (const char* f : {"gyro", "madgwick", "mahony"}) {
    ASSERT_TRUE(j["filters"].contains(f)) << f;
    EXPECT_GT(j["filters"][f]["ns_per_update"].get<double>(), 0.0);
  }
  EXPECT_TRUE(j["parsers"].contains("nilspod"));
  EXPECT_TRUE(j["parsers"].contains("csv"));
}

TEST_F(CliContract, DemoWritesCalibrationTablesAndReport) {
  const fs::path out = dir / "demo";
  const CliRun r = run("demo --repetitions 2 --json --out " + q(out));
  ASSERT_EQ(r.code, 0) << lastStderr();
  const json j = json::parse(r.out);
  ASSERT_EQ(j["sensors"].size(), 2u);
  for (const auto& s : j["sensors"]) {
    EXPECT_TRUE(fs::exists(s["calibration"].get<std::string>()));
    EXPECT_LT(s["recovery"]["max_acc_bias_error_m_s2"].get<double>(), 0.01);
    EXPECT_LT(s["recovery"]["max_scale_error_pct"].get<double>(), 0.1);
  }
  for (const char* p : {"steps18-pitch", "steps18-roll", "defined-steps-pitch", "defined-steps-roll"})
    EXPECT_TRUE(fs::exists(out / p / "summary.csv")) << p;
#ifdef __linux__
  if (!j["report"].is_null()) {
    EXPECT_TRUE(fs::exists(out / "report.pdf"));
    std::ifstream pdf(out / "report.pdf", std::ios::binary);
    char head[5] = {};
    pdf.read(head, 4);
    EXPECT_EQ(std::string(head), "%PDF");
    // The report command on the same folder works on its own too.
    const CliRun rep = run("report " + q(out) + " --out " + q(dir / "again.pdf"));
    EXPECT_EQ(rep.code, 0) << lastStderr();
    EXPECT_TRUE(fs::exists(dir / "again.pdf"));
  }
#endif
}

// "Sensor records internally" in batch: a guided session's step times (computer clock) are
// placed on the sensor's file, whose clock is 2.5 s off, and its imucal sections calibrate it.
TEST_F(CliContract, AlignPlacesALoggedSessionOnTheSensorsRecording) {
  namespace cp = gimballab::core::protocols;
  const auto p = gimballab::test::loadBundledProtocol("ferraris-gimbal");
  const auto sp = gimballab::test::realisticSimulation(7);
  const auto sim = cp::simulateProtocol(p, sp);
  const double clock0 = 1.8e9 + 77.0;
  auto rec = sim.recording;
  rec.first_sample_unix_s = clock0 + 2.5;  // kept by the CSV's sidecar
  const fs::path csv = dir / "internal_sensor.csv";
  ASSERT_TRUE(gimballab::core::io::writeRecordingCsv(rec, csv.string()).has_value());
  const auto log = gimballab::test::operatorLog(p, sim, clock0, 7);
  const fs::path session = dir / "internal.gimbal";
  {
    gimballab::core::session::SessionMeta meta;
    meta.sensor_id = "s7";
    meta.protocol = p.name;
    meta.values["source_kind"] = "internal";
    meta.values["repetitions"] = "1";
    meta.values["log_started_unix_s"] = std::to_string(log.front().shown_s);
    auto w = gimballab::core::session::SessionWriter::create(session.string(), meta);
    ASSERT_TRUE(w.has_value()) << w.error().message;
    for (const auto& t : log) ASSERT_TRUE(w->logStep(cp::toStepRecord(t)).has_value());
    ASSERT_TRUE(w->close().has_value());
  }
  const fs::path sections = dir / "internal_sections.json";
  const CliRun r = run("align " + q(session) + " " + q(csv) + " --json --sections-out " + q(sections));
  ASSERT_EQ(r.code, 0) << lastStderr();
  const json j = json::parse(r.out);
  for (const char* k : {"protocol", "from_timestamps", "clock_to_recording_s", "correction_s", "score", "refined",
                        "unrefined", "steps", "warnings", "imucal_sections"})
    EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_TRUE(j["from_timestamps"].get<bool>());
  EXPECT_NEAR(j["correction_s"].get<double>(), 2.5, 0.3);
  EXPECT_EQ(j["refined"].get<int>(), 9);
  ASSERT_EQ(j["steps"].size(), 9u);
  EXPECT_EQ(j["imucal_sections"].size(), 9u);
  // The sections calibrate the sensor.
  const fs::path cal = dir / "internal_cal.json";
  const CliRun c = run("calibrate " + q(csv) + " --sections " + q(sections) + " --out " + q(cal) + " --json");
  ASSERT_EQ(c.code, 0) << lastStderr();
  const json cj = json::parse(std::ifstream(cal));
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(cj["b_a"][i].get<double>(), sp.imu.b_a[i], 0.02) << i;
  // The text form names the steps; a session with live data is refused by name.
  const CliRun t = run("align " + q(session) + " " + q(csv));
  EXPECT_EQ(t.code, 0);
  EXPECT_NE(t.out.find("z_rot"), std::string::npos);
  const fs::path live = dir / "live.gimbal";
  {
    gimballab::core::session::SessionMeta meta;
    meta.protocol = p.name;
    ASSERT_TRUE(gimballab::core::session::SessionWriter::create(live.string(), meta).has_value());
  }
  const CliRun bad = run("align " + q(live) + " " + q(csv));
  EXPECT_EQ(bad.code, 1);
  EXPECT_NE(lastStderr().find("not a session of a sensor that records internally"), std::string::npos) << lastStderr();
}
