// The readers called directly (not through loadRecording) give typed errors that name the
// file: a rate that is no rate is Rate, units that are not declared Units, any other problem
// of the content Format, a file that cannot be read Io.
#include <gtest/gtest.h>
#include <hdf5.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "core/io/broad_reader.hpp"
#include "core/io/nilspod_reader.hpp"
#include "core/io/recording_csv.hpp"
#include "test_paths.hpp"

namespace {

using namespace gimballab::core;
using namespace gimballab::core::io;

const std::string kNilsPod = "nilspod/18_0_sample/NilsPodX-6F13_20210109_162824.bin";

std::vector<std::uint8_t> bytesOf(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void writeBytes(const std::string& path, const std::vector<std::uint8_t>& b) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

void writeText(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
}

/// A BROAD trial of 8 samples with every dataset and the given sampling_rate attribute;
/// without `with_acc` the accelerometer dataset is left out.
void writeBroad(const std::string& path, double rate, bool with_acc = true) {
  constexpr hsize_t n = 8;
  std::vector<double> v3(3 * n, 0.5), v4(4 * n, 0.5);
  std::vector<std::uint8_t> mov(n, 1);
  const hid_t f = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  for (const char* name : {"imu_acc", "imu_gyr", "imu_mag", "opt_quat"}) {
    if (!with_acc && std::string(name) == "imu_acc") continue;
    const bool quat = std::string(name) == "opt_quat";
    const hsize_t dims[2] = {n, quat ? hsize_t{4} : hsize_t{3}};
    const hid_t s = H5Screate_simple(2, dims, nullptr);
    const hid_t d = H5Dcreate2(f, name, H5T_IEEE_F64LE, s, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, quat ? v4.data() : v3.data());
    H5Dclose(d);
    H5Sclose(s);
  }
  const hsize_t dims[1] = {n};
  hid_t s = H5Screate_simple(1, dims, nullptr);
  const hid_t d = H5Dcreate2(f, "movement", H5T_STD_U8LE, s, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  H5Dwrite(d, H5T_NATIVE_UINT8, H5S_ALL, H5S_ALL, H5P_DEFAULT, mov.data());
  H5Dclose(d);
  H5Sclose(s);
  s = H5Screate(H5S_SCALAR);
  const hid_t a = H5Acreate2(f, "sampling_rate", H5T_IEEE_F64LE, s, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(a, H5T_NATIVE_DOUBLE, &rate);
  H5Aclose(a);
  H5Sclose(s);
  H5Fclose(f);
}

TEST(ReaderErrorKinds, NilsPod) {
  GIMBALLAB_SKIP_WITHOUT_TEST_DATA(kNilsPod);
  const std::vector<std::uint8_t> good = bytesOf(gimballab::test::testData(kNilsPod));
  ASSERT_GT(good.size(), 64u);
  ASSERT_TRUE(readNilsPodBuffer(good, "x.bin").has_value());
  const std::string path = gimballab::test::tempPath("reader_kinds", "nilspod.bin");

  // Firmware 0.18: byte 4 is the rate code; 3 is none of NilsPod's rates.
  std::vector<std::uint8_t> rate = good;
  rate[4] = 3;
  auto r = readNilsPodBuffer(rate, "x.bin");
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().kind, ErrorKind::Rate) << r.error().message;
  EXPECT_EQ(r.error().where.file, "x.bin");
  EXPECT_EQ(r.error().where.field, "rate_code");
  auto h = readNilsPodHeader(rate, "x.bin");
  ASSERT_FALSE(h);
  EXPECT_EQ(h.error().kind, ErrorKind::Rate);
  writeBytes(path, rate);
  auto f = readNilsPod(path);
  ASSERT_FALSE(f);
  EXPECT_EQ(f.error().kind, ErrorKind::Rate);
  EXPECT_EQ(f.error().where.file, path);

  // The header alone (no complete sample), a sample size that does not fit the sensors, an
  // empty file: Format, naming the file.
  const std::vector<std::uint8_t> header(good.begin(), good.begin() + good[0]);
  std::vector<std::uint8_t> size = good;
  size[1] = static_cast<std::uint8_t>(size[1] + 1);
  for (const auto& bad : {header, size, std::vector<std::uint8_t>{}}) {
    auto b = readNilsPodBuffer(bad, "x.bin");
    ASSERT_FALSE(b);
    EXPECT_EQ(b.error().kind, ErrorKind::Format) << b.error().message;
    EXPECT_EQ(b.error().where.file, "x.bin") << b.error().message;
    writeBytes(path, bad);
    auto fb = readNilsPod(path);
    ASSERT_FALSE(fb);
    EXPECT_EQ(fb.error().kind, ErrorKind::Format) << fb.error().message;
    EXPECT_EQ(fb.error().where.file, path) << fb.error().message;
  }
  std::filesystem::remove(path);
  auto missing = readNilsPod(path);
  ASSERT_FALSE(missing);
  EXPECT_EQ(missing.error().kind, ErrorKind::Io) << missing.error().message;
}

TEST(ReaderErrorKinds, BroadHdf5) {
  const std::string path = gimballab::test::tempPath("reader_kinds", "broad.hdf5");
  writeBroad(path, 286.0);
  ASSERT_TRUE(readBroadHdf5(path).has_value());
  for (double rate : {0.0, -100.0}) {
    writeBroad(path, rate);
    auto r = readBroadHdf5(path);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().kind, ErrorKind::Rate) << r.error().message;
    EXPECT_EQ(r.error().where.file, path);
    EXPECT_EQ(r.error().where.field, "sampling_rate");
  }
  writeBroad(path, 286.0, false);
  auto missing = readBroadHdf5(path);
  ASSERT_FALSE(missing);
  EXPECT_EQ(missing.error().kind, ErrorKind::Format) << missing.error().message;
  EXPECT_EQ(missing.error().where.file, path);
  writeText(path, "imu_acc,imu_gyr\n1,2\n");
  auto text = readBroadHdf5(path);
  ASSERT_FALSE(text);
  EXPECT_EQ(text.error().kind, ErrorKind::Format) << text.error().message;
  EXPECT_EQ(text.error().where.file, path);
  std::filesystem::remove(path);
}

TEST(ReaderErrorKinds, RecordingCsv) {
  const std::string path = gimballab::test::tempPath("reader_kinds", "rec.csv");
  const std::string head = "t,acc_x,acc_y,acc_z,gyr_x,gyr_y,gyr_z\n";
  writeText(path, head + "0,0,0,9.81,0,0,0\n0.01,0,0,9.81,0,0,0\n");
  ASSERT_TRUE(readRecordingCsv(path).has_value());
  // A short row, a number that is none, no data rows, an empty file: Format, naming the file.
  for (const std::string& text : {head + "0,0,0,9.81,0,0,0\n0.01,0,0\n", head + "0,0,0,9.81,0,zero,0\n", head,
                                  std::string()}) {
    writeText(path, text);
    auto r = readRecordingCsv(path);
    ASSERT_FALSE(r) << text;
    EXPECT_EQ(r.error().kind, ErrorKind::Format) << r.error().message;
    EXPECT_EQ(r.error().where.file, path) << r.error().message;
    auto b = readRecordingCsvBuffer(text, {}, "buffer.csv");
    ASSERT_FALSE(b) << text;
    EXPECT_EQ(b.error().kind, ErrorKind::Format) << b.error().message;
    EXPECT_EQ(b.error().where.file, "buffer.csv") << b.error().message;
  }
  std::filesystem::remove(path);
  auto missing = readRecordingCsv(path);
  ASSERT_FALSE(missing);
  EXPECT_EQ(missing.error().kind, ErrorKind::Io) << missing.error().message;
}

}  // namespace
