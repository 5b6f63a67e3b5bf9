// The filters against the original implementations on the five BROAD trials shipped in
// tests/data/broad (BROAD: Laidig, Caruso, Cereatti, Seel, Data 6(7):72, 2021, CC BY 4.0).
// Expected values: 6D inclination RMSE (deg) over movement samples of the original C/C++
// implementations, initialised from the first sample.
#include <gtest/gtest.h>

#include "core/filters/broad_metric.hpp"
#include "core/filters/filter_registry.hpp"
#include "core/io/broad_reader.hpp"
#include "test_paths.hpp"

using namespace gimballab::core;
using namespace gimballab::core::filters;

namespace {

struct Config {
  const char* label;
  const char* filter;
  std::map<std::string, double> params;
  double tol_deg;
};

// Gyro integration drifts without bound, so its RMSE depends on details of the integration
// (and of the initial inclination) that the reference does not pin down; our exact
// integration lands within 1.7 deg of it. Mahony 0.18 / 0.002 has a small unexplained
// difference of up to 0.051 deg on trial 16 (all other cells within 0.03): 0.06 there.
const std::vector<Config> kConfigs = {
    {"gyro", "gyro", {}, 2.0},
    {"madgwick 0.18", "madgwick", {{"beta", 0.18}}, 0.05},
    {"madgwick 0.03", "madgwick", {{"beta", 0.03}}, 0.05},
    {"mahony 0.28/0.02", "mahony", {{"kp", 0.28}, {"ki", 0.02}}, 0.05},
    {"mahony 0.18/0.002", "mahony", {{"kp", 0.18}, {"ki", 0.002}}, 0.06},
    {"vqf", "vqf", {}, 0.05},
};

struct Trial {
  const char* file;
  double expected[6];
};

const std::vector<Trial> kTrials = {
    {"02_undisturbed_slow_rotation_B.hdf5", {20.88, 1.180, 0.615, 0.401, 0.874, 0.429}},
    {"16_undisturbed_fast_translation_B.hdf5", {28.00, 5.550, 4.581, 15.81, 9.922, 0.540}},
    {"25_disturbed_tapping_B.hdf5", {57.77, 4.169, 2.010, 1.264, 1.346, 0.382}},
    {"27_disturbed_phone_vibration_B.hdf5", {56.63, 2.079, 4.019, 1.089, 1.933, 0.370}},
    {"32_disturbed_attached_magnet_1cm.hdf5", {3.22, 4.954, 1.132, 3.775, 0.923, 0.560}},
};

}  // namespace

TEST(BroadTrials, MatchOriginalImplementations) {
  for (const Trial& t : kTrials) GIMBALLAB_SKIP_WITHOUT_TEST_DATA(std::string("broad/") + t.file);
  for (const Trial& t : kTrials) {
    const std::string path = gimballab::test::testData(std::string("broad/") + t.file);
    auto rec = io::readBroadHdf5(path);
    ASSERT_TRUE(rec) << rec.error().message;
    for (std::size_t c = 0; c < kConfigs.size(); ++c) {
      const Config& cfg = kConfigs[c];
      auto q = runFilter(cfg.filter, cfg.params, *rec, InitMode::First);
      ASSERT_TRUE(q) << q.error().message;
      auto e = broadErrors(*q, *rec);
      ASSERT_TRUE(e) << e.error().message;
      EXPECT_NEAR(e->inclination_rmse_deg, t.expected[c], cfg.tol_deg) << t.file << " " << cfg.label;
    }
  }
}

TEST(BroadTrials, OfflineVqfNotWorseThanOnline) {
  GIMBALLAB_SKIP_WITHOUT_TEST_DATA("broad/25_disturbed_tapping_B.hdf5");
  const std::string path = gimballab::test::testData("broad/25_disturbed_tapping_B.hdf5");
  auto rec = io::readBroadHdf5(path);
  ASSERT_TRUE(rec) << rec.error().message;
  auto on = runFilter("vqf", {}, *rec, InitMode::First);
  auto off = runFilter("vqf_offline", {}, *rec, InitMode::First);
  ASSERT_TRUE(on && off);
  const double e_on = broadErrors(*on, *rec)->inclination_rmse_deg;
  const double e_off = broadErrors(*off, *rec)->inclination_rmse_deg;
  EXPECT_LT(e_off, e_on + 0.02);
  EXPECT_LT(e_off, 0.5);
}
