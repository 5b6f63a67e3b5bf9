// Progress reporting and cancellation of loadRecording (NilsPod, CSV, HDF5).
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <vector>

#include "core/io/io_bench.hpp"
#include "core/io/load_progress.hpp"
#include "core/io/recording_csv.hpp"
#include "core/io/recording_loader.hpp"
#include "test_paths.hpp"

using namespace gimballab::core;
using namespace gimballab::core::io;
namespace fs = std::filesystem;

namespace {

std::string temp(const std::string& name) { return gimballab::test::tempPath("progress", name); }

/// A synthetic NilsPod file of `n` acc+gyro samples (16 bytes each) on disk.
std::string writeNilsPod(std::size_t n) {
  SyntheticNilsPodSpec spec;
  spec.n_samples = n;
  const auto bytes = makeSyntheticNilsPod(spec);
  const std::string path = temp("big.bin");
  std::ofstream(path, std::ios::binary)
      .write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  return path;
}

/// A recording CSV of `n` samples at 100 Hz on disk (no sidecar).
std::string writeCsv(std::size_t n) {
  Recording r;
  r.rate_hz = 100.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) / 100.0;
    r.t_s.push_back(t);
    r.acc_m_s2.emplace_back(std::sin(t), std::cos(t), 9.81 + 0.001 * static_cast<double>(i % 7));
    r.gyr_rad_s.emplace_back(0.1 * std::sin(3 * t), -0.2, 0.0125 * static_cast<double>(i % 11));
  }
  const std::string path = temp("big.csv");
  CsvWriteOptions o;
  o.sidecar = false;
  EXPECT_TRUE(writeRecordingCsv(r, path, o).has_value());
  return path;
}

/// Checks the reported fractions: at least `min_calls`, within [0, 1], non-decreasing,
/// starting at 0 and ending with exactly one 1.0.
void expectWellFormed(const std::vector<double>& f, std::size_t min_calls) {
  ASSERT_GE(f.size(), min_calls);
  EXPECT_EQ(f.front(), 0.0);
  EXPECT_EQ(f.back(), 1.0);
  for (std::size_t i = 0; i < f.size(); ++i) {
    EXPECT_GE(f[i], 0.0) << i;
    EXPECT_LE(f[i], 1.0) << i;
    if (i > 0) {
      EXPECT_GE(f[i], f[i - 1]) << i;
    }
    if (i + 1 < f.size()) {
      EXPECT_LT(f[i], 1.0) << i;
    }
  }
}

}  // namespace

TEST(LoadProgress, NilsPodReportsAboutEveryMiBAndReachesOne) {
  const std::size_t n = 400000;  // 6.4 MB of samples
  const std::string path = writeNilsPod(n);
  std::vector<double> fractions;
  LoadOptions o;
  o.progress = [&](double f) {
    fractions.push_back(f);
    return true;
  };
  auto rec = loadRecording(path, o);
  ASSERT_TRUE(rec.has_value()) << rec.error().message;
  EXPECT_EQ(rec->t_s.size(), n);
  // 0, one per full 1 MiB block except the last (6 of 7 blocks), 1.0.
  expectWellFormed(fractions, 7);
  EXPECT_EQ(fractions.size(), 8u);
  auto plain = loadRecording(path);
  ASSERT_TRUE(plain.has_value());
  EXPECT_EQ(plain->acc_m_s2, rec->acc_m_s2);
  fs::remove(path);
}

TEST(LoadProgress, NilsPodCancelledHalfwayReturnsCancelled) {
  const std::string path = writeNilsPod(400000);
  int calls_after_cancel = 0;
  bool cancelled = false;
  LoadOptions o;
  o.progress = [&](double f) {
    if (cancelled) ++calls_after_cancel;
    if (f >= 0.5) cancelled = true;
    return !cancelled;
  };
  auto rec = loadRecording(path, o);
  ASSERT_FALSE(rec.has_value());
  EXPECT_TRUE(isCancelled(rec.error())) << rec.error().message;
  EXPECT_EQ(rec.error().message, "cancelled");
  EXPECT_TRUE(cancelled);
  EXPECT_EQ(calls_after_cancel, 0);
  fs::remove(path);
}

TEST(LoadProgress, CsvReportsAboutEveryMiBAndReachesOne) {
  const std::size_t n = 60000;
  const std::string path = writeCsv(n);
  const auto bytes = fs::file_size(path);
  ASSERT_GT(bytes, 4u << 20);
  std::vector<double> fractions;
  LoadOptions o;
  o.progress = [&](double f) {
    fractions.push_back(f);
    return true;
  };
  auto rec = loadRecording(path, o);
  ASSERT_TRUE(rec.has_value()) << rec.error().message;
  EXPECT_EQ(rec->t_s.size(), n);
  // One call per MiB of text (the first line of each MiB), plus 0 and 1.
  const auto mib = static_cast<std::size_t>(bytes >> 20);
  expectWellFormed(fractions, mib + 1);
  EXPECT_LE(fractions.size(), mib + 3);
  fs::remove(path);
}

TEST(LoadProgress, CsvCancelledReturnsCancelledWithoutRecording) {
  const std::string path = writeCsv(60000);
  double last = -1;
  LoadOptions o;
  o.progress = [&](double f) {
    last = f;
    return f < 0.3;
  };
  auto rec = loadRecording(path, o);
  ASSERT_FALSE(rec.has_value());
  EXPECT_TRUE(isCancelled(rec.error())) << rec.error().message;
  EXPECT_GE(last, 0.3);
  EXPECT_LT(last, 1.0);
  fs::remove(path);
}

TEST(LoadProgress, Hdf5ReportsStartAndEndAndCanBeCancelledAtStart) {
  GIMBALLAB_SKIP_WITHOUT_TEST_DATA("broad/25_disturbed_tapping_B.hdf5");
  const std::string path = gimballab::test::testData("broad/25_disturbed_tapping_B.hdf5");
  std::vector<double> fractions;
  LoadOptions o;
  o.progress = [&](double f) {
    fractions.push_back(f);
    return true;
  };
  auto rec = loadRecording(path, o);
  ASSERT_TRUE(rec.has_value()) << rec.error().message;
  EXPECT_EQ(fractions, (std::vector<double>{0.0, 1.0}));

  o.progress = [](double) { return false; };
  auto cancelled = loadRecording(path, o);
  ASSERT_FALSE(cancelled.has_value());
  EXPECT_TRUE(isCancelled(cancelled.error()));
}

TEST(LoadProgress, ReadErrorsAreNotReportedAsCancelled) {
  const std::string path = temp("header_only.csv");
  std::ofstream(path) << "t_s,acc_x_m_s2,acc_y_m_s2,acc_z_m_s2,gyr_x_rad_s,gyr_y_rad_s,gyr_z_rad_s\n";
  std::vector<double> fractions;
  LoadOptions o;
  o.progress = [&](double f) {
    fractions.push_back(f);
    return true;
  };
  auto rec = loadRecording(path, o);
  ASSERT_FALSE(rec.has_value());
  EXPECT_FALSE(isCancelled(rec.error()));
  EXPECT_NE(rec.error().message.find("no data rows"), std::string::npos) << rec.error().message;
  EXPECT_TRUE(fractions.empty() || fractions.back() < 1.0);
  fs::remove(path);
}
