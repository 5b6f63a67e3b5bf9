// BROAD HDF5 trials: sizes, rate, NaN reference rows, and errors for incomplete files.
#include <gtest/gtest.h>
#include <hdf5.h>

#include <cmath>
#include <filesystem>

#include "core/io/broad_reader.hpp"
#include "test_paths.hpp"

using namespace gimballab::core;
using namespace gimballab::core::io;

namespace {
struct Trial {
  const char* name;
  std::size_t n_samples;  ///< golden value (regression)
};
}  // namespace

class BroadTrial : public ::testing::TestWithParam<Trial> {};

TEST_P(BroadTrial, LoadsWithConsistentTracks) {
  const std::string rel = std::string("broad/") + GetParam().name + ".hdf5";
  GIMBALLAB_SKIP_WITHOUT_TEST_DATA(rel);
  const std::string path = gimballab::test::testData(rel);
  auto r = readBroadHdf5(path);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->format, "hdf5-broad");
  EXPECT_EQ(r->checkConsistent(), "");
  // BROAD records at 2000/7 Hz, 2.5 - 3.5 minutes per trial.
  EXPECT_DOUBLE_EQ(r->rate_hz, 2000.0 / 7.0);
  EXPECT_EQ(r->n(), GetParam().n_samples);
  ASSERT_EQ(r->ref_q_ES.size(), r->n());
  ASSERT_EQ(r->mag_uT.size(), r->n());
  ASSERT_EQ(r->movement.size(), r->n());
  EXPECT_DOUBLE_EQ(r->t_s[1000], 1000.0 * 7.0 / 2000.0);
  std::size_t nan_rows = 0, moving = 0;
  for (std::size_t i = 0; i < r->n(); ++i) {
    const auto& q = r->ref_q_ES[i];
    if (std::isnan(q.w())) {
      ++nan_rows;
      EXPECT_TRUE(std::isnan(q.x()) && std::isnan(q.y()) && std::isnan(q.z()));
    } else {
      ASSERT_NEAR(q.norm(), 1.0, 1e-6) << i;
    }
    moving += r->movement[i];
  }
  EXPECT_GT(nan_rows, 0u);  // occluded markers in every one of these trials
  EXPECT_EQ(std::to_string(nan_rows), r->metadata.at("reference_nan_rows"));
  EXPECT_GT(moving, r->n() / 4);
  EXPECT_LT(moving, r->n());
  // A resting sensor in the first samples sees gravity.
  EXPECT_NEAR(r->acc_m_s2[0].norm(), 9.81, 0.3);
  EXPECT_LT(r->gyr_rad_s[0].norm(), 0.1);
  EXPECT_GT(r->mag_uT[0].norm(), 10.0);  // earth field, tens of uT
  EXPECT_LT(r->mag_uT[0].norm(), 200.0);
  EXPECT_FALSE(r->metadata.at("info").empty());
}

INSTANTIATE_TEST_SUITE_P(FiveTrials, BroadTrial,
                         ::testing::Values(Trial{"02_undisturbed_slow_rotation_B", 53240},
                                           Trial{"16_undisturbed_fast_translation_B", 53392},
                                           Trial{"25_disturbed_tapping_B", 56494},
                                           Trial{"27_disturbed_phone_vibration_B", 54952},
                                           Trial{"32_disturbed_attached_magnet_1cm", 47639}),
                         [](const auto& tp) { return std::string(tp.param.name); });

TEST(BroadReader, MissingDatasetIsNamed) {
  const std::string path =
      (std::filesystem::temp_directory_path() / "gimballab_broad_incomplete.hdf5").string();
  {
    const hid_t f = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    ASSERT_GE(f, 0);
    const hsize_t dims[2] = {4, 3};
    const hid_t space = H5Screate_simple(2, dims, nullptr);
    const double data[12] = {0};
    const hid_t ds =
        H5Dcreate2(f, "imu_gyr", H5T_NATIVE_DOUBLE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    H5Dwrite(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, data);
    H5Dclose(ds);
    H5Sclose(space);
    H5Fclose(f);
  }
  auto r = readBroadHdf5(path);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().message, path + ": dataset 'imu_acc' is missing");
  std::filesystem::remove(path);

  GIMBALLAB_SKIP_WITHOUT_TEST_DATA("imucal/example_cal.json");
  auto not_h5 = readBroadHdf5(gimballab::test::testData("imucal/example_cal.json"));
  ASSERT_FALSE(not_h5);
  EXPECT_NE(not_h5.error().message.find("not an HDF5 file"), std::string::npos);
}
