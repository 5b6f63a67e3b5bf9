// NaN and Inf samples of a recording reach the user of gimballab-cli: `info` lists them in
// its warnings, `orient` prints them on stderr and still writes its series (exit 0).
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cli_run.hpp"
#include "test_paths.hpp"

namespace {
using gimballab::test::CliRun;

CliRun run(const std::string& args) { return gimballab::test::runCli(args); }

/// 200 samples at 100 Hz, at rest; gyr_y is NaN at 17 and 18 and +Inf at 150, acc_z is -Inf
/// at 60.
std::string writeCsv() {
  const std::string path = gimballab::test::tempPath("cli_nonfinite", "nan_inf.csv");
  std::ofstream f(path, std::ios::binary);
  f << "t_s,acc_x_m_s2,acc_y_m_s2,acc_z_m_s2,gyr_x_rad_s,gyr_y_rad_s,gyr_z_rad_s\n";
  for (int i = 0; i < 200; ++i) {
    const char* gy = (i == 17 || i == 18) ? "nan" : i == 150 ? "inf" : "0";
    const char* az = i == 60 ? "-inf" : "9.81";
    f << i * 0.01 << ",0,0," << az << ",0," << gy << ",0\n";
  }
  return path;
}
}  // namespace

TEST(CliNonFinite, InfoListsThemPerChannel) {
  const std::string csv = writeCsv();
  CliRun r = run("info '" + csv + "' --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  std::vector<std::string> w = j.at("warnings").get<std::vector<std::string>>();
  ASSERT_EQ(w.size(), 2u) << r.out;
  EXPECT_EQ(w[0],
            csv + ": channel acc_z has 1 of 200 samples not finite (1 Inf), first at sample 60");
  EXPECT_EQ(
      w[1],
      csv + ": channel gyr_y has 3 of 200 samples not finite (2 NaN, 1 Inf), first at sample 17");
  // The same warnings with kind and location.
  const auto& d = j.at("warning_details");
  ASSERT_EQ(d.size(), 2u) << r.out;
  EXPECT_EQ(d[0].at("kind"), "non_finite");
  EXPECT_EQ(d[0].at("message"), w[0]);
  EXPECT_EQ(d[0].at("file"), csv);
  EXPECT_EQ(d[0].at("field"), "acc_z");
  EXPECT_EQ(d[0].at("line"), 60);
  EXPECT_EQ(d[1].at("kind"), "non_finite");
  EXPECT_EQ(d[1].at("field"), "gyr_y");
  EXPECT_EQ(d[1].at("line"), 17);

  r = run("info '" + csv + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("warning: " + w[1]), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("warnings:       none"), std::string::npos) << r.out;
  std::filesystem::remove(csv);
}

TEST(CliNonFinite, OrientWarnsOnStderrAndSucceeds) {
  const std::string csv = writeCsv();
  const std::string out = gimballab::test::tempPath("cli_nonfinite", "orient.csv");
  for (const char* json : {"", " --json"}) {
    const CliRun r = run("orient '" + csv + "' --filter madgwick --out '" + out + "'" + json);
    EXPECT_EQ(r.code, 0) << r.err;
    EXPECT_NE(
        r.err.find(
            "warning: " + csv +
            ": channel gyr_y has 3 of 200 samples not finite (2 NaN, 1 Inf), first at sample 17"),
        std::string::npos)
        << json << "\n"
        << r.err;
    EXPECT_NE(r.err.find("warning: " + csv + ": channel acc_z"), std::string::npos) << r.err;
    EXPECT_EQ(r.err.find("error"), std::string::npos) << r.err;
    EXPECT_TRUE(std::filesystem::exists(out));
  }
  std::filesystem::remove(out);
  std::filesystem::remove(csv);
}

TEST(CliNonFinite, AFiniteRecordingHasNoSuchWarning) {
  GIMBALLAB_SKIP_WITHOUT_TEST_DATA("nilspod/18_0_sample/NilsPodX-6F13_20210109_162824.bin");
  const CliRun r =
      run("info '" +
          gimballab::test::testData("nilspod/18_0_sample/NilsPodX-6F13_20210109_162824.bin") +
          "' --json");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.out.find("not finite"), std::string::npos) << r.out;
}
