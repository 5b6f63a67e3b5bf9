// `gimballab-cli session run` and `session resume` as scripts and kiosks use them: the JSON
// contract, a session killed half-way and resumed, a live device over UDP whose time stamps
// say 102.4 Hz behind a 100 Hz profile, and the usage errors.
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "core/gimbal/imu_simulator.hpp"
#include "core/math/rotation.hpp"
#include "core/protocols/protocol.hpp"
#include "core/protocols/protocol_simulator.hpp"
#include "cli_run.hpp"
#include "test_paths.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

using gimballab::test::CliRun;
using gimballab::test::cliPath;

/// Runs the CLI through the shell with `args`; stdout and stderr apart.
CliRun run(const std::string& args, const std::string& prefix = {}) {
  return gimballab::test::runCli(args, prefix);
}

struct Dir {
  fs::path path;
  explicit Dir(const std::string& name) : path(gimballab::test::tempPath("cli_session", name)) {
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~Dir() { fs::remove_all(path); }
  std::string flags() const {
    return "--session-dir '" + (path / "sessions").string() + "' --store '" + (path / "store").string() + "'";
  }
};

json parse(const CliRun& r) {
  auto j = json::parse(r.out, nullptr, false);
  EXPECT_FALSE(j.is_discarded()) << r.out << "\nstderr: " << r.err;
  return j;
}

/// The stored calibration's b_a / b_g against the simulated sensor's.
void expectNearTruth(const json& out) {
  ASSERT_TRUE(out.at("calibration").is_string()) << out.dump(2);
  std::ifstream f(out.at("calibration").get<std::string>());
  const json cal = json::parse(f, nullptr, false);
  ASSERT_FALSE(cal.is_discarded());
  const json& truth = out.at("simulated_imu");
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(cal.at("b_a")[i].get<double>(), truth.at("b_a")[i].get<double>(), 0.02) << "b_a " << i;
    EXPECT_NEAR(cal.at("b_g")[i].get<double>(), truth.at("b_g")[i].get<double>(), 0.05) << "b_g " << i;
    EXPECT_NEAR(cal.at("K_g")[i][i].get<double>(), truth.at("K_g")[i][i].get<double>(), 3e-3) << "K_g " << i;
  }
}

TEST(CliSession, RunFinishesAFerrarisSessionAndStoresItsCalibration) {
  Dir d("run");
  const CliRun r = run("session run --protocol ferraris-gimbal --source simulator --sim-imu typical --speed 50 --json "
                    "--sensor NilsPodX-6F13 " + d.flags());
  ASSERT_EQ(r.code, 0) << r.err;
  const json out = parse(r);
  for (const char* key : {"session", "state", "steps", "calibration", "evaluation", "measured_rate_hz", "dropped_samples",
                          "simulated_imu", "simulated_gimbal"})
    EXPECT_TRUE(out.contains(key)) << key;
  EXPECT_EQ(out.at("state"), "finished");
  EXPECT_TRUE(out.at("evaluation").is_null());
  EXPECT_NEAR(out.at("measured_rate_hz").get<double>(), 204.8, 1e-6);
  EXPECT_EQ(out.at("dropped_samples"), 0);
  EXPECT_TRUE(fs::exists(out.at("session").get<std::string>()));
  ASSERT_EQ(out.at("steps").size(), 9u);
  for (const auto& s : out.at("steps")) {
    for (const char* key : {"id", "status", "start_s", "end_s"}) EXPECT_TRUE(s.contains(key)) << key;
    EXPECT_EQ(s.at("status"), "done") << s.dump();
    EXPECT_LT(s.at("start_s").get<double>(), s.at("end_s").get<double>()) << s.dump();
  }
  // The store's folder is the sensor id in lower case.
  EXPECT_NE(out.at("calibration").get<std::string>().find("/nilspodx-6f13/"), std::string::npos);
  expectNearTruth(out);
}

TEST(CliSession, SessionKilledHalfWayIsFinishedByResume) {
  Dir d("resume");
  // SIGKILL after 1.2 s of a 95 s session at 20x (about a quarter of it).
  const CliRun killed = run("session run --protocol ferraris-gimbal --sim-imu typical --seed 4 --speed 20 --quiet " + d.flags(),
                         "timeout -s KILL 1.2 ");
  EXPECT_NE(killed.code, 0);
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(d.path / "sessions"))
    if (e.path().extension() == ".gimbal") files.push_back(e.path());
  ASSERT_EQ(files.size(), 1u);
  const CliRun resumed = run("session resume '" + files[0].string() + "' --speed 50 --json");
  ASSERT_EQ(resumed.code, 0) << resumed.err;
  const json out = parse(resumed);
  EXPECT_EQ(out.at("state"), "finished");
  EXPECT_EQ(out.at("session"), files[0].string());
  EXPECT_EQ(out.at("simulated_imu"), gimballab::core::gimbal::ImuErrors::typical(4).toJson());
  expectNearTruth(out);
  // Finished: nothing more to resume, said on stderr with exit 1.
  const CliRun again = run("session resume '" + files[0].string() + "'");
  EXPECT_EQ(again.code, 1);
  EXPECT_NE(again.err.find("nothing to resume"), std::string::npos) << again.err;
}

TEST(CliSession, TimeLimitLeavesTheSessionResumable) {
  Dir d("timeout");
  const CliRun r = run("session run --protocol steps18-pitch --speed 5 --timeout-s 1 --json " + d.flags());
  EXPECT_EQ(r.code, 1);
  const json out = parse(r);
  EXPECT_EQ(out.at("state"), "interrupted");
  EXPECT_NE(r.err.find("session resume"), std::string::npos) << r.err;
  const CliRun resumed = run("session resume '" + out.at("session").get<std::string>() + "' --speed 400 --json");
  ASSERT_EQ(resumed.code, 0) << resumed.err;
  const json fin = parse(resumed);
  ASSERT_TRUE(fin.at("evaluation").is_object());
  EXPECT_FALSE(fin.at("evaluation").at("tables").empty());
  for (const auto& t : fin.at("evaluation").at("tables")) {
    if (t.at("filter") == "gyro") {
      EXPECT_LT(t.at("rmse_pitch_deg").get<double>(), 0.01) << t.dump();
    }
  }
}

TEST(CliSession, UdpDeviceTimeStampsGiveTheRateAndTheGyroScale) {
  // A 102.4 Hz sensor sending the device lines (g, deg/s) to a generic 100 Hz profile, with
  // 5 samples dropped on the way.
  Dir d("udp");
  int probe = socket(AF_INET, SOCK_DGRAM, 0);
  ASSERT_GE(probe, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(bind(probe, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
  socklen_t len = sizeof a;
  getsockname(probe, reinterpret_cast<sockaddr*>(&a), &len);
  const int port = ntohs(a.sin_port);
  close(probe);

  auto sp = gimballab::core::gimbal::SimulationParams{};
  sp.rate_hz = 102.4;
  sp.imu = gimballab::core::gimbal::ImuErrors::typical(12);
  auto p = gimballab::core::protocols::findProtocol("ferraris-gimbal");
  ASSERT_TRUE(p.has_value());
  const auto sim = gimballab::core::protocols::simulateProtocol(*p, sp);

  const std::string outFile = (d.path / "out.json").string();
  const std::string cmd = "'" + cliPath() + "' session run --protocol ferraris-gimbal --source udp:" + std::to_string(port) +
                          " --timeout-s 120 --json --quiet " + d.flags() + " > '" + outFile + "' 2>&1";
  std::thread runner([&] { (void)std::system(cmd.c_str()); });
  std::this_thread::sleep_for(std::chrono::milliseconds(600));  // the CLI binds its port
  int s = socket(AF_INET, SOCK_DGRAM, 0);
  ASSERT_GE(s, 0);
  const std::size_t n = sim.recording.n();
  std::string lines;
  char buf[256];
  std::size_t dropped = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (i >= 3000 && i < 3005) {  // lost on the way
      ++dropped;
      continue;
    }
    const auto& acc = sim.recording.acc_m_s2[i];
    const auto& w = sim.recording.gyr_rad_s[i];
    std::snprintf(buf, sizeof buf, "%.3f,%.6f,%.6f,%.6f,%.5f,%.5f,%.5f\n", sim.recording.t_s[i] * 1000.0,
                  acc.x() / 9.81, acc.y() / 9.81, acc.z() / 9.81, w.x() * gimballab::core::math::kDegPerRad,
                  w.y() * gimballab::core::math::kDegPerRad, w.z() * gimballab::core::math::kDegPerRad);
    lines += buf;
    if (lines.size() > 1200 || i + 1 == n) {
      sendto(s, lines.data(), lines.size(), 0, reinterpret_cast<sockaddr*>(&a), sizeof a);
      lines.clear();
      std::this_thread::sleep_for(std::chrono::microseconds(1500));
    }
  }
  close(s);
  runner.join();
  std::ifstream f(outFile);
  std::stringstream text;
  text << f.rdbuf();
  const json out = json::parse(text.str(), nullptr, false);
  ASSERT_FALSE(out.is_discarded()) << text.str();
  ASSERT_EQ(out.at("state"), "finished") << text.str();
  EXPECT_NEAR(out.at("measured_rate_hz").get<double>(), 102.4, 0.01);
  EXPECT_EQ(out.at("dropped_samples").get<std::size_t>(), dropped);
  ASSERT_TRUE(out.at("calibration").is_string());
  std::ifstream cf(out.at("calibration").get<std::string>());
  const json cal = json::parse(cf, nullptr, false);
  for (int i = 0; i < 3; ++i)
    EXPECT_NEAR(cal.at("K_g")[i][i].get<double>(), sp.imu.K_g(i, i), 3e-3) << "K_g " << i << " (2.4 % off = nominal rate)";
}

TEST(CliSession, ARecordingPlayedBackAsIfLiveRunsTheSession) {
  // A recording made elsewhere (here: a simulated Ferraris session in the recording CSV),
  // played back at 100x: the steps are found in it as in live data.
  Dir d("replay");
  const std::string csv = (d.path / "ferraris.csv").string();
  const CliRun sim = run("simulate --protocol ferraris-gimbal --imu-errors typical --seed 21 --json --out '" + csv + "'");
  ASSERT_EQ(sim.code, 0) << sim.err;
  const json truth = parse(sim);
  const CliRun r = run("session run --protocol ferraris-gimbal --source 'replay:" + csv + "' --speed 100 --json " + d.flags());
  ASSERT_EQ(r.code, 0) << r.err << r.out;
  json out = parse(r);
  EXPECT_EQ(out.at("state"), "finished");
  EXPECT_FALSE(out.contains("simulated_imu"));
  const json imu = truth.contains("imu_errors") ? truth.at("imu_errors") : truth.at("imu");
  out["simulated_imu"] = imu;
  expectNearTruth(out);
  // A file that is not there is named.
  const CliRun missing = run("session run --protocol ferraris-gimbal --source replay:/nonexistent/x.bin " + d.flags());
  EXPECT_EQ(missing.code, 1);
  EXPECT_NE(missing.err.find("/nonexistent/x.bin"), std::string::npos) << missing.err;
}

TEST(CliSession, UsageAndFileErrorsSayWhatIsWrong) {
  Dir d("usage");
  const CliRun noProtocol = run("session run " + d.flags());
  EXPECT_EQ(noProtocol.code, 2);
  const CliRun badSource = run("session run --protocol ferraris-gimbal --source bluetooth " + d.flags());
  EXPECT_EQ(badSource.code, 2);
  EXPECT_NE(badSource.err.find("bluetooth"), std::string::npos) << badSource.err;
  const CliRun badSensor = run("session run --protocol ferraris-gimbal --sensor 'a b' " + d.flags());
  EXPECT_EQ(badSensor.code, 2);
  EXPECT_NE(badSensor.err.find("sensor id 'a b'"), std::string::npos) << badSensor.err;
  const CliRun badProtocol = run("session run --protocol nope " + d.flags());
  EXPECT_EQ(badProtocol.code, 2);
  EXPECT_NE(badProtocol.err.find("nope"), std::string::npos) << badProtocol.err;
  const CliRun missing = run("session resume '" + (d.path / "none.gimbal").string() + "'");
  EXPECT_EQ(missing.code, 1);
  EXPECT_NE(missing.err.find("none.gimbal"), std::string::npos) << missing.err;
  const CliRun internal = run("session run --protocol ferraris-gimbal --source internal " + d.flags());
  EXPECT_EQ(internal.code, 2);
  EXPECT_NE(internal.err.find("operator"), std::string::npos) << internal.err;
  EXPECT_FALSE(fs::exists(d.path / "sessions") && !fs::is_empty(d.path / "sessions"));  // nothing was created
}

}  // namespace
