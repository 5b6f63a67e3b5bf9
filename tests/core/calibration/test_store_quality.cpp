#include <gtest/gtest.h>

#include <unistd.h>
#include <filesystem>
#include <fstream>

#include "core/calibration/calibration_quality.hpp"
#include "core/calibration/calibration_store.hpp"
#include "core/math/rotation.hpp"

using namespace gimballab::core;
using namespace gimballab::core::calibration;
namespace fs = std::filesystem;

namespace {

CalTime at(int y, unsigned mo, unsigned d, int h, int mi) {
  return CalTime{std::chrono::sys_days{std::chrono::year{y} / mo / d}} + std::chrono::hours{h} +
         std::chrono::minutes{mi};
}

CalibrationInfo cal(double k) {
  CalibrationInfo c;
  c.from_acc_unit = "a.u.";
  c.from_gyr_unit = "a.u.";
  c.K_a = Eigen::Vector3d(k, 208.0, 214.0).asDiagonal();
  return c;
}

struct TempDir {
  fs::path path = fs::temp_directory_path() / ("gimballab_store_" + std::to_string(::getpid()));
  TempDir() { fs::remove_all(path); }
  ~TempDir() { fs::remove_all(path); }
};

}  // namespace

TEST(CalibrationStore, TimeFormatRoundTrip) {
  const CalTime t = at(2019, 6, 11, 13, 48);
  EXPECT_EQ(formatCalTime(t), "2019-06-11_13-48");
  EXPECT_EQ(*parseCalTime("2019-06-11_13-48"), t);
  EXPECT_EQ(*parseCalTime("2019-06-11T13:48:00Z"), t);
  EXPECT_EQ(*parseCalTime("2019-06-11T13:48:30.25Z"), t + std::chrono::seconds{30});
  EXPECT_FALSE(parseCalTime("2019-13-11_13-48").has_value());
  EXPECT_FALSE(parseCalTime("2019-06-11_1348").has_value());
  EXPECT_FALSE(parseCalTime("yesterday").has_value());
}

TEST(CalibrationStore, SavesListsAndFindsClosest) {
  TempDir dir;
  const CalibrationStore store(dir.path.string());
  const auto p1 = store.save(cal(201.0), "4BFA", at(2019, 6, 1, 9, 0));
  ASSERT_TRUE(p1.has_value()) << p1.error().message;
  EXPECT_EQ(*p1, (dir.path / "4bfa" / "Ferraris" / "4bfa_2019-06-01_09-00.json").string());
  CalibrationInfo turntable = cal(202.0);
  turntable.cal_type = CalType::Turntable;
  ASSERT_TRUE(store.save(turntable, "4bfa", at(2019, 6, 10, 12, 30)).has_value());
  ASSERT_TRUE(store.save(cal(203.0), "4bfa", at(2019, 6, 20, 8, 15)).has_value());
  ASSERT_TRUE(store.save(cal(300.0), "6f13", at(2019, 6, 11, 0, 0)).has_value());
  // a stray file that only looks like a calibration
  fs::create_directories(dir.path / "4bfa" / "other");
  std::ofstream(dir.path / "4bfa" / "other" / "4bfa_2019-06-12_00-00.json") << "{not json";
  std::ofstream(dir.path / "4bfa" / "notes.json") << "{}";

  std::vector<std::string> skipped;
  const auto all = store.list("4BFA", std::nullopt, &skipped);
  ASSERT_TRUE(all.has_value());
  ASSERT_EQ(all->size(), 3u);
  EXPECT_EQ(skipped.size(), 1u);
  EXPECT_EQ((*all)[0].time, at(2019, 6, 1, 9, 0));
  EXPECT_EQ((*all)[1].cal_type, CalType::Turntable);
  EXPECT_EQ(store.list("4bfa", CalType::Ferraris)->size(), 2u);

  const CalTime rec_time = at(2019, 6, 11, 13, 48);
  EXPECT_EQ(store.closest("4bfa", rec_time)->time, at(2019, 6, 10, 12, 30));
  EXPECT_EQ(store.closest("4bfa", rec_time, CalSearch::Closest, CalType::Ferraris)->time,
            at(2019, 6, 20, 8, 15));
  EXPECT_EQ(store.closest("4bfa", rec_time, CalSearch::After)->time, at(2019, 6, 20, 8, 15));
  EXPECT_EQ(store.closest("4bfa", rec_time, CalSearch::Before, CalType::Ferraris)->time,
            at(2019, 6, 1, 9, 0));
  // tie: the earlier one
  EXPECT_EQ(store.closest("4bfa", at(2019, 6, 15, 10, 22) + std::chrono::seconds{30})->time,
            at(2019, 6, 10, 12, 30));
  EXPECT_EQ(store.closest("4bfa", at(2019, 6, 15, 10, 22) + std::chrono::seconds{31})->time,
            at(2019, 6, 20, 8, 15));
  const auto none = store.closest("4bfa", at(2019, 5, 1, 0, 0), CalSearch::Before);
  ASSERT_FALSE(none.has_value());
  EXPECT_NE(none.error().message.find("'4bfa'"), std::string::npos);
  EXPECT_FALSE(store.closest("abcd", rec_time).has_value());
  // Ids name a folder: '/', spaces and a leading '-' are refused by name; NilsPod names
  // with '-' and '_' are taken (in lower case).
  for (const char* bad : {"4b/fa", "4b fa", "-4bfa", ""}) {
    auto refused = store.save(cal(1.0), bad, rec_time);
    ASSERT_FALSE(refused.has_value()) << bad;
    EXPECT_EQ(refused.error().kind, ErrorKind::Usage) << bad;
    EXPECT_NE(refused.error().message.find("sensor id"), std::string::npos) << refused.error().message;
  }
  auto hyphen = store.save(cal(1.0), "NilsPodX-6F13", rec_time);
  ASSERT_TRUE(hyphen.has_value()) << hyphen.error().message;
  EXPECT_NE(hyphen->find("nilspodx-6f13"), std::string::npos);
  auto listed = store.list("NILSPODX-6f13");
  ASSERT_TRUE(listed.has_value());
  EXPECT_EQ(listed->size(), 1u);

  Recording rec;
  rec.sensor_id = "4BFA";
  rec.first_sample_unix_s = 1560260892.5;  // 2019-06-11T13:48:12.5Z
  const auto c = store.closestForRecording(rec);
  ASSERT_TRUE(c.has_value()) << c.error().message;
  EXPECT_EQ(c->time, at(2019, 6, 10, 12, 30));
  // Without the first sample's time, the start time (a NilsPod header's) is used.
  rec.first_sample_unix_s.reset();
  rec.start_time_utc = "2019-06-11T13:48:12Z";
  const auto s = store.closestForRecording(rec);
  ASSERT_TRUE(s.has_value()) << s.error().message;
  EXPECT_EQ(s->time, at(2019, 6, 10, 12, 30));
  rec.start_time_utc.clear();
  rec.metadata["first_sample_time"] = "2019-06-11T13:48:12.5Z";  // display text is not read
  EXPECT_FALSE(store.closestForRecording(rec).has_value());
}

TEST(CalibrationQuality, NonOrthogonalityAndColumnAngles) {
  EXPECT_DOUBLE_EQ(columnNonOrthogonalityDeg(Eigen::Matrix3d::Identity()).xy, 0.0);
  // y column leaning 1 deg towards x
  Eigen::Matrix3d m = Eigen::Matrix3d::Identity();
  const double a = 1.0 * math::kRadPerDeg;
  m.col(1) = Eigen::Vector3d(std::sin(a), std::cos(a), 0.0);
  const auto no = columnNonOrthogonalityDeg(m);
  EXPECT_NEAR(no.xy, 1.0, 1e-12);
  EXPECT_NEAR(no.xz, 0.0, 1e-12);
  EXPECT_NEAR(no.yz, 0.0, 1e-12);
  const Eigen::Vector3d ang = columnAnglesDeg(m, Eigen::Matrix3d::Identity());
  EXPECT_NEAR(ang(0), 0.0, 1e-12);
  EXPECT_NEAR(ang(1), 1.0, 1e-12);
  // tiny angles stay accurate
  Eigen::Matrix3d t = Eigen::Matrix3d::Identity();
  t.col(2) = Eigen::Vector3d(1e-9, 0.0, 1.0);
  EXPECT_NEAR(columnAnglesDeg(t, Eigen::Matrix3d::Identity())(2), 1e-9 * math::kDegPerRad, 1e-18);
}

TEST(CalibrationQuality, ChangeAndRepeatability) {
  CalibrationInfo before = cal(200.0), now = cal(202.0);
  const double a = 0.5 * math::kRadPerDeg;
  now.R_a.col(0) = Eigen::Vector3d(std::cos(a), std::sin(a), 0.0);
  now.R_g.col(2) = Eigen::Vector3d(0.0, std::sin(2 * a), std::cos(2 * a));
  now.b_g << 1.0, 0.0, -1.0;
  const auto c = compareCalibrations(now, before);
  ASSERT_TRUE(c.has_value());
  EXPECT_NEAR(c->R_a_column_angle_deg(0), 0.5, 1e-12);
  EXPECT_NEAR(c->R_a_column_angle_deg(1), 0.0, 1e-12);
  EXPECT_NEAR(c->R_g_column_angle_deg(2), 1.0, 1e-12);
  EXPECT_NEAR(c->K_a_relative(0), 0.01, 1e-15);
  EXPECT_EQ(c->b_g_change, Eigen::Vector3d(1.0, 0.0, -1.0));
  CalibrationInfo other_units = now;
  other_units.from_acc_unit = "m/s^2";
  EXPECT_FALSE(compareCalibrations(other_units, before).has_value());

  const std::vector<CalibrationInfo> cals = {cal(200.0), cal(202.0), cal(204.0)};
  const auto r = calibrationRepeatability(cals);
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->n, 3u);
  EXPECT_NEAR(r->mean.K_a(0, 0), 202.0, 1e-12);
  EXPECT_NEAR(r->K_a_std(0, 0), 2.0, 1e-12);  // sample STD (N-1)
  EXPECT_EQ(r->K_a_std(1, 1), 0.0);
  EXPECT_FALSE(calibrationRepeatability(std::vector<CalibrationInfo>{cal(1.0)}).has_value());

  const std::vector<CalibrationInfo> tilted = {now, now};
  const auto mae = columnAngleMae(tilted, before);
  ASSERT_TRUE(mae.has_value());
  EXPECT_NEAR(mae->R_a_deg(0), 0.5, 1e-12);
  EXPECT_NEAR(mae->R_g_deg(2), 1.0, 1e-12);
}
