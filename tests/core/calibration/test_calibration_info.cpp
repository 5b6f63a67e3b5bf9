#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/calibration/calibration_info.hpp"
#include "core/math/rotation.hpp"
#include "test_paths.hpp"

using namespace gimballab::core;
using namespace gimballab::core::calibration;

namespace {

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string tempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          ("gimballab_cal_" + std::to_string(::getpid()) + "_" + name))
      .string();
}

/// A calibration with every field distinct, for round trips and application tests.
CalibrationInfo sampleCalibration() {
  CalibrationInfo c;
  c.from_acc_unit = "m/s^2";
  c.from_gyr_unit = "deg/s";
  c.comment = "bench sensor";
  c.K_a = Eigen::Vector3d(1.012, 0.994, 1.003).asDiagonal();
  c.R_a << 1.0, 0.004, -0.011, -0.008, 0.9999, 0.006, 0.013, -0.002, 0.9998;
  c.R_a.rowwise().normalize();
  c.b_a << 0.31, -0.12, 0.45;
  c.K_g = Eigen::Vector3d(0.981, 1.022, 1.008).asDiagonal();
  c.R_g << 0.9999, -0.007, 0.003, 0.009, 1.0, -0.012, -0.004, 0.015, 0.9999;
  c.R_g.rowwise().normalize();
  c.K_ga << 5e-4, -2e-4, 1e-4, 3e-4, -6e-4, 2e-4, -1e-4, 4e-4, 5e-4;
  c.b_g << 0.42, -0.33, 0.18;
  return c;
}

}  // namespace

TEST(CalibrationInfo, ReadsImucalExampleFileFormat20) {
  GIMBALLAB_SKIP_WITHOUT_TEST_DATA("imucal/example_cal.json");
  const auto r = readCalibrationFile(gimballab::test::testData("imucal/example_cal.json"));
  ASSERT_TRUE(r.has_value()) << r.error().message;
  // The real file says "2.0" (imucal 2.0.x via distutils), not the "2.0.0" that imucal >= 2.1
  // writes (docs/FORMATS.md, "Calibration info JSON").
  EXPECT_EQ(r->format_version, "2.0");
  EXPECT_EQ(r->format_major, 2);
  EXPECT_TRUE(r->notices.empty());
  const CalibrationInfo& c = r->info;
  EXPECT_EQ(c.acc_unit, "m/s^2");
  EXPECT_EQ(c.gyr_unit, "deg/s");
  EXPECT_EQ(c.from_acc_unit, "a.u.");
  EXPECT_EQ(c.from_gyr_unit, "a.u.");
  EXPECT_FALSE(c.comment.has_value());
  EXPECT_EQ(c.cal_type, CalType::Ferraris);
  EXPECT_EQ(c.K_a(0, 0), 208.54567263762615);
  EXPECT_EQ(c.R_g(2, 1), 0.0365074524847183);
  EXPECT_EQ(c.b_g(2), -3.6511794138670477);
  EXPECT_EQ(c.K_ga(0, 1), -0.016134632407810497);
}

TEST(CalibrationInfo, WritesExactlyWhatImucalWrites) {
  // imucal >= 2.1 writes the same layout with "_format_version": "2.0.0"; everything else of the
  // example file must come out byte for byte (key order, indent 4, numbers, null, no final
  // newline).
  GIMBALLAB_SKIP_WITHOUT_TEST_DATA("imucal/example_cal.json");
  const std::string path = gimballab::test::testData("imucal/example_cal.json");
  const auto r = readCalibrationFile(path);
  ASSERT_TRUE(r.has_value()) << r.error().message;
  const auto text = calibrationToJsonString(r->info);
  ASSERT_TRUE(text.has_value());
  std::string expected = slurp(path);
  const std::string old_version = "\"_format_version\": \"2.0\"";
  const auto at = expected.find(old_version);
  ASSERT_NE(at, std::string::npos);
  expected.replace(at, old_version.size(), "\"_format_version\": \"2.0.0\"");
  EXPECT_EQ(*text, expected);
}

TEST(CalibrationInfo, KeyOrderIsImucals) {
  const auto j = calibrationToJson(sampleCalibration());
  std::vector<std::string> keys;
  for (const auto& [k, v] : j.items()) keys.push_back(k);
  const std::vector<std::string> expected = {"acc_unit",      "gyr_unit",
                                             "from_acc_unit", "from_gyr_unit",
                                             "comment",       "K_a",
                                             "R_a",           "b_a",
                                             "K_g",           "R_g",
                                             "K_ga",          "b_g",
                                             "cal_type",      "_format_version"};
  EXPECT_EQ(keys, expected);
  EXPECT_EQ(j["_format_version"], "2.0.0");
  EXPECT_EQ(j["R_a"][1][2], sampleCalibration().R_a(1, 2));  // row-major
}

TEST(CalibrationInfo, FileRoundTripIsBitExact) {
  CalibrationInfo c = sampleCalibration();
  c.cal_type = CalType::Turntable;
  c.b_g(1) = 1.0 / 3.0;
  c.K_ga(2, 2) = 1e-17;
  const std::string path = tempPath("roundtrip.json");
  ASSERT_TRUE(writeCalibrationFile(c, path).has_value());
  const auto r = readCalibrationFile(path);
  std::filesystem::remove(path);
  ASSERT_TRUE(r.has_value()) << r.error().message;
  const CalibrationInfo& b = r->info;
  EXPECT_EQ(r->format_version, "2.0.0");
  EXPECT_EQ(b.cal_type, CalType::Turntable);
  EXPECT_EQ(b.comment, c.comment);
  EXPECT_EQ(b.K_a, c.K_a);
  EXPECT_EQ(b.R_a, c.R_a);
  EXPECT_EQ(b.b_a, c.b_a);
  EXPECT_EQ(b.K_g, c.K_g);
  EXPECT_EQ(b.R_g, c.R_g);
  EXPECT_EQ(b.K_ga, c.K_ga);
  EXPECT_EQ(b.b_g, c.b_g);
}

TEST(CalibrationInfo, Format1IsConvertedWithNotice) {
  // 2019-era layout: no _format_version, "gyro_unit", no from-units, keys in another order.
  const auto j =
      nlohmann::json::parse(R"({"K_a": [[200.0, 0.0, 0.0], [0.0, 201.0, 0.0], [0.0, 0.0, 202.0]],
    "R_a": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], "b_a": [10.0, -20.0, 5.0],
    "K_g": [[16.0, 0.0, 0.0], [0.0, 16.5, 0.0], [0.0, 0.0, 17.0]],
    "R_g": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
    "K_ga": [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]], "b_g": [-1.0, 2.0, 3.0],
    "cal_type": "Ferraris", "acc_unit": "m/s^2", "gyro_unit": "deg/s"})");
  const auto r = calibrationFromJson(j, "old.json");
  ASSERT_TRUE(r.has_value()) << r.error().message;
  EXPECT_EQ(r->format_major, 1);
  ASSERT_EQ(r->notices.size(), 1u);
  EXPECT_NE(r->notices[0].find("format 1"), std::string::npos);
  EXPECT_EQ(r->info.gyr_unit, "deg/s");
  EXPECT_FALSE(r->info.from_acc_unit.has_value());
  EXPECT_EQ(r->info.K_g(1, 1), 16.5);
  // Written back as format 2.0.0 with null from-units.
  const auto out = calibrationToJson(r->info);
  EXPECT_TRUE(out["from_acc_unit"].is_null());
  EXPECT_EQ(out["_format_version"], "2.0.0");

  // Applying it needs an explicit decision about the units.
  Recording rec;
  rec.t_s = {0.0};
  rec.acc_m_s2 = {{210.0, -20.0, 5.0}};
  rec.gyr_rad_s = {{15.0, 2.0, 3.0}};
  rec.units = {"a.u.", "a.u."};
  const auto refused = applyCalibration(rec, r->info);
  ASSERT_FALSE(refused.has_value());
  EXPECT_NE(refused.error().message.find("from_acc_unit"), std::string::npos);
  const auto applied =
      applyCalibration(rec, r->info, ApplyOptions{.allow_unknown_from_units = true});
  ASSERT_TRUE(applied.has_value()) << applied.error().message;
  EXPECT_NEAR(applied->acc_m_s2[0].x(), 1.0, 1e-12);
  EXPECT_NEAR(applied->gyr_rad_s[0].x(), 1.0 * math::kRadPerDeg, 1e-12);
}

TEST(CalibrationInfo, RejectsNewerMajorAndBrokenFields) {
  auto j = nlohmann::json::parse(calibrationToJson(sampleCalibration()).dump());
  j["_format_version"] = "3.0.0";
  auto r = calibrationFromJson(j, "future.json");
  ASSERT_FALSE(r.has_value());
  EXPECT_NE(r.error().message.find("future.json"), std::string::npos);
  EXPECT_NE(r.error().message.find("3.0.0"), std::string::npos);
  EXPECT_NE(r.error().message.find("newer"), std::string::npos);

  // a newer minor version of format 2 is read, with a notice
  j["_format_version"] = "2.1.0";
  r = calibrationFromJson(j, "minor.json");
  ASSERT_TRUE(r.has_value()) << r.error().message;
  ASSERT_EQ(r->notices.size(), 1u);
  EXPECT_NE(r->notices[0].find("2.1.0"), std::string::npos);

  j["_format_version"] = "2.0.0";
  j.erase("K_ga");
  r = calibrationFromJson(j, "c.json");
  ASSERT_FALSE(r.has_value());
  EXPECT_NE(r.error().message.find("'K_ga' is missing"), std::string::npos);

  j = nlohmann::json::parse(calibrationToJson(sampleCalibration()).dump());
  j["R_a"][2] = {1.0, 2.0};
  r = calibrationFromJson(j, "c.json");
  ASSERT_FALSE(r.has_value());
  EXPECT_NE(r.error().message.find("'R_a'"), std::string::npos);

  j = nlohmann::json::parse(calibrationToJson(sampleCalibration()).dump());
  j["cal_type"] = "Magic";
  r = calibrationFromJson(j, "c.json");
  ASSERT_FALSE(r.has_value());
  EXPECT_NE(r.error().message.find("Magic"), std::string::npos);

  j = nlohmann::json::parse(calibrationToJson(sampleCalibration()).dump());
  j["K_a"] = {{0, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  r = calibrationFromJson(j, "c.json");
  ASSERT_FALSE(r.has_value());
  EXPECT_NE(r.error().message.find("K_a is singular"), std::string::npos);

  EXPECT_FALSE(readCalibrationFile("/nonexistent/cal.json").has_value());
}

TEST(CalibrationInfo, NonFiniteCalibrationIsNotWritten) {
  CalibrationInfo c = sampleCalibration();
  c.b_a(0) = std::numeric_limits<double>::quiet_NaN();
  const auto t = calibrationToJsonString(c);
  ASSERT_FALSE(t.has_value());
  EXPECT_NE(t.error().message.find("b_a"), std::string::npos);
}

TEST(ApplyCalibration, InvertsTheSensorModel) {
  // raw = K R x + b for acc; raw = K R w + K_ga acc + b for gyr (deg/s); the recording holds
  // factory-scaled SI data (gyr in rad/s), the calibration applies to m/s^2 and deg/s.
  const CalibrationInfo c = sampleCalibration();
  Recording rec;
  rec.units = {"m/s^2", "rad/s"};
  rec.rate_hz = 100.0;
  std::vector<Eigen::Vector3d> acc_true, gyr_true_dps;
  for (int i = 0; i < 50; ++i) {
    const double t = i * 0.01;
    acc_true.emplace_back(9.81 * std::sin(t), 0.3 * i - 4.0, 9.81 * std::cos(t));
    gyr_true_dps.emplace_back(30.0 * std::cos(3 * t), -12.0 + i, 400.0 * std::sin(t));
    rec.t_s.push_back(t);
    rec.acc_m_s2.push_back(c.K_a * c.R_a * acc_true.back() + c.b_a);
    const Eigen::Vector3d raw_dps =
        c.K_g * c.R_g * gyr_true_dps.back() + c.K_ga * acc_true.back() + c.b_g;
    rec.gyr_rad_s.push_back(raw_dps * math::kRadPerDeg);
  }
  const auto out = applyCalibration(rec, c);
  ASSERT_TRUE(out.has_value()) << out.error().message;
  EXPECT_EQ(out->units.acc, "m/s^2");
  EXPECT_EQ(out->units.gyr, "rad/s");
  for (std::size_t i = 0; i < rec.n(); ++i) {
    EXPECT_LT((out->acc_m_s2[i] - acc_true[i]).norm(), 1e-12);
    EXPECT_LT((out->gyr_rad_s[i] * math::kDegPerRad - gyr_true_dps[i]).norm(), 1e-10);
    EXPECT_LT((c.calibrateAcc(rec.acc_m_s2[i]) - acc_true[i]).norm(), 1e-12);
  }
}

TEST(ApplyCalibration, RefusesOtherUnitsNamingBoth) {
  const CalibrationInfo c = sampleCalibration();  // from m/s^2, deg/s
  Recording rec;
  rec.t_s = {0.0};
  rec.acc_m_s2 = {{0.0, 0.0, 2048.0}};
  rec.gyr_rad_s = {{0.0, 0.0, 0.0}};
  rec.units = {"a.u.", "a.u."};
  auto r = applyCalibration(rec, c);
  ASSERT_FALSE(r.has_value());
  EXPECT_NE(r.error().message.find("'m/s^2'"), std::string::npos);
  EXPECT_NE(r.error().message.find("'a.u.'"), std::string::npos);

  rec.units = {"m/s^2", "a.u."};
  r = applyCalibration(rec, c);
  ASSERT_FALSE(r.has_value());
  EXPECT_NE(r.error().message.find("'deg/s'"), std::string::npos);
  EXPECT_NE(r.error().message.find("'a.u.'"), std::string::npos);

  rec.units = {"m/s^2", "rad/s"};
  EXPECT_TRUE(applyCalibration(rec, c).has_value());
}

TEST(ApplyCalibration, ExampleCalibrationOnRawRestSampleGivesGravity) {
  GIMBALLAB_SKIP_WITHOUT_TEST_DATA("imucal/example_cal.json");
  const auto r = readCalibrationFile(gimballab::test::testData("imucal/example_cal.json"));
  ASSERT_TRUE(r.has_value());
  Recording rec;
  rec.t_s = {0.0};
  rec.acc_m_s2 = {{-21.0, -28.0, 2080.0}};  // first z_p sample of the annotated session
  rec.gyr_rad_s = {{0.0, -9.0, -7.0}};
  rec.units = {"a.u.", "a.u."};
  const auto out = applyCalibration(rec, r->info);
  ASSERT_TRUE(out.has_value()) << out.error().message;
  EXPECT_NEAR(out->acc_m_s2[0].norm(), 9.81, 0.1);
  EXPECT_GT(out->acc_m_s2[0].z(), 9.6);
  EXPECT_LT(out->gyr_rad_s[0].norm() * math::kDegPerRad, 1.0);  // at rest: below 1 deg/s
}
