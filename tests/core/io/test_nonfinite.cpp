// NaN and Inf samples are reported per channel by every load, with file, channel, count and
// the first sample index; reference NaN (BROAD) and disabled NilsPod sensors are not.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <limits>

#include "core/io/recording_loader.hpp"
#include "test_paths.hpp"

using namespace gimballab::core;
using namespace gimballab::core::io;

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

std::vector<Warning> containing(const std::vector<Warning>& all, const std::string& part) {
  std::vector<Warning> out;
  for (const auto& w : all)
    if (w.message.find(part) != std::string::npos) out.push_back(w);
  return out;
}

Recording steady(std::size_t n) {
  Recording r;
  for (std::size_t i = 0; i < n; ++i) {
    r.t_s.push_back(0.01 * static_cast<double>(i));
    r.acc_m_s2.emplace_back(0.0, 0.0, 9.81);
    r.gyr_rad_s.emplace_back(0.0, 0.0, 0.0);
  }
  r.rate_hz = 100.0;
  r.format = "csv";
  r.source_path = "steady.csv";
  return r;
}
}  // namespace

TEST(NonFiniteSamples, OneWarningPerChannelWithCountAndFirstIndex) {
  Recording r = steady(10);
  r.gyr_rad_s[3].y() = kNaN;
  r.gyr_rad_s[7].y() = kInf;
  r.gyr_rad_s[8].y() = -kInf;
  r.acc_m_s2[5].x() = kNaN;
  const auto w = nonFiniteSampleWarnings(r);
  ASSERT_EQ(w.size(), 2u);
  EXPECT_EQ(w[0].kind, WarningKind::NonFinite);
  EXPECT_EQ(w[0].where.field, "acc_x");
  EXPECT_EQ(w[0].where.line, 5u);
  EXPECT_EQ(w[0].where.file, "steady.csv");
  EXPECT_EQ(w[0].message,
            "steady.csv: channel acc_x has 1 of 10 samples not finite (1 NaN), first at sample 5");
  EXPECT_EQ(w[1].where.field, "gyr_y");
  EXPECT_EQ(w[1].where.line, 3u);
  EXPECT_EQ(
      w[1].message,
      "steady.csv: channel gyr_y has 3 of 10 samples not finite (1 NaN, 2 Inf), first at sample 3");
}

TEST(NonFiniteSamples, FiniteDataAndEmptyRecordingsHaveNone) {
  EXPECT_TRUE(nonFiniteSampleWarnings(steady(50)).empty());
  EXPECT_TRUE(nonFiniteSampleWarnings(Recording{}).empty());
}

TEST(NonFiniteSamples, MagIsCheckedWhenPresent) {
  Recording r = steady(4);
  r.mag_uT.assign(4, Eigen::Vector3d(20, 0, -40));
  r.mag_uT[2].z() = kInf;
  const auto w = nonFiniteSampleWarnings(r);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_EQ(w[0].where.field, "mag_z");
  EXPECT_EQ(w[0].where.line, 2u);
}

TEST(NonFiniteSamples, AnAllNaNSensorIsReportedExceptADisabledNilsPodSensor) {
  Recording r = steady(6);
  for (auto& g : r.gyr_rad_s) g.setConstant(kNaN);
  EXPECT_EQ(nonFiniteSampleWarnings(r).size(), 3u);  // gyr_x, gyr_y, gyr_z
  r.format = "nilspod";                              // its reader reports "gyroscope not enabled"
  EXPECT_TRUE(nonFiniteSampleWarnings(r).empty());
  r.gyr_rad_s[0].x() = 0.0;  // partly NaN: a real problem, reported for NilsPod as well
  EXPECT_EQ(nonFiniteSampleWarnings(r).size(), 3u);
}

// The bug: a CSV with NaN and Inf loaded without a word.
TEST(NonFiniteSamples, LoadingACsvReportsThemInWarnings) {
  const std::string path = gimballab::test::tempPath("nonfinite", "nan_inf.csv");
  {
    std::ofstream f(path, std::ios::binary);
    f << "t_s,acc_x_m_s2,acc_y_m_s2,acc_z_m_s2,gyr_x_rad_s,gyr_y_rad_s,gyr_z_rad_s\n";
    for (int i = 0; i < 20; ++i) {
      const std::string gx = i == 4 ? "nan" : i == 9 ? "inf" : "0.01";
      const std::string az = i == 12 ? "NaN" : "9.81";
      f << 0.01 * i << ",0,0," << az << "," << gx << ",0,0\n";
    }
  }
  auto rec = loadRecording(path);
  ASSERT_TRUE(rec.has_value()) << rec.error().message;
  const auto gx = containing(rec->warnings, "channel gyr_x");
  ASSERT_EQ(gx.size(), 1u);
  EXPECT_NE(gx[0].message.find(path), std::string::npos) << gx[0].message;
  EXPECT_NE(gx[0].message.find("2 of 20 samples not finite (1 NaN, 1 Inf), first at sample 4"),
            std::string::npos)
      << gx[0].message;
  EXPECT_EQ(gx[0].kind, WarningKind::NonFinite);
  EXPECT_EQ(gx[0].where.file, path);
  EXPECT_EQ(gx[0].where.field, "gyr_x");
  EXPECT_EQ(gx[0].where.line, 4u);
  const auto az = containing(rec->warnings, "channel acc_z");
  ASSERT_EQ(az.size(), 1u);
  EXPECT_NE(az[0].message.find("1 of 20 samples not finite (1 NaN), first at sample 12"),
            std::string::npos)
      << az[0].message;
  EXPECT_EQ(az[0].kind, WarningKind::NonFinite);
  EXPECT_EQ(az[0].where.field, "acc_z");
  EXPECT_EQ(az[0].where.line, 12u);
  // Nothing else is wrong with the file: every warning is one of these two.
  EXPECT_EQ(rec->warnings.size(), 2u);
  EXPECT_TRUE(containing(rec->warnings, "channel gyr_y").empty());
  std::filesystem::remove(path);
}

TEST(NonFiniteSamples, RealFilesOfEveryReaderHaveNoneAndBroadReferenceNaNIsNotOne) {
  GIMBALLAB_SKIP_WITHOUT_TEST_DATA("nilspod/18_0_sample/NilsPodX-6F13_20210109_162824.bin",
                                   "nilspod/14_1_legacy_sample/NilsPodX-4BFA_20190611_1348.bin",
                                   "broad/25_disturbed_tapping_B.hdf5",
                                   "imucal/annotated_session.csv");
  using gimballab::test::testData;
  for (const char* rel : {"nilspod/18_0_sample/NilsPodX-6F13_20210109_162824.bin",
                          "nilspod/14_1_legacy_sample/NilsPodX-4BFA_20190611_1348.bin",
                          "broad/25_disturbed_tapping_B.hdf5", "imucal/annotated_session.csv"}) {
    LoadOptions o;
    if (std::string(rel).find("imucal") != std::string::npos) o = *parseFromUnits("a.u.,a.u.");
    if (std::string(rel).find("imucal") != std::string::npos) o.rate_hz = 204.8;
    auto rec = loadRecording(testData(rel), o);
    ASSERT_TRUE(rec.has_value()) << rel << ": " << rec.error().message;
    EXPECT_TRUE(containing(rec->warnings, "not finite").empty()) << rel;
  }
  auto broad = loadRecording(testData("broad/25_disturbed_tapping_B.hdf5"));
  ASSERT_TRUE(broad.has_value());
  EXPECT_TRUE(std::any_of(broad->ref_q_ES.begin(), broad->ref_q_ES.end(),
                          [](const Eigen::Quaterniond& q) { return std::isnan(q.w()); }))
      << "the trial was expected to have occluded reference rows";
}
