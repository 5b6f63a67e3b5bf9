// libFuzzer target: the BROAD HDF5 reader must return a Result for any bytes, never crash, and
// hand out recordings whose tracks have the same length.
//
// The bytes are written to a scratch file (fuzz_scratch.hpp; the reader opens files). With the
// environment variable GIMBALLAB_FUZZ_WRITE_SEED=<path> set, the target instead writes a small
// valid trial (64 samples of every dataset, the sampling_rate attribute) to <path> and exits;
// run_fuzz.sh seeds its corpus that way. The HDF5 library itself is not instrumented, and its
// caches are reported as leaks at exit, so leak detection is off for this target.
#include <hdf5.h>

#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

#include "core/io/broad_reader.hpp"
#include "fuzz_scratch.hpp"

// HDF5 is not instrumented, and its metadata cache tries to allocate whatever size a corrupt
// object header claims (hundreds of GB), then handles the failed allocation as an error: in the
// product malloc returns null for such sizes and the reader reports the file. Here too, instead
// of the sanitizer's abort; memory really used stays bounded by libFuzzer's -rss_limit_mb.
extern "C" const char* __asan_default_options() { return "detect_leaks=0:allocator_may_return_null=1"; }

namespace {

int writeSeed(const std::string& path) {
  constexpr hsize_t n = 64;
  std::vector<double> v3(3 * n, 0.5), v4(4 * n, 0.5);
  std::vector<std::uint8_t> mov(n, 1);
  const hid_t f = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (f < 0) return 1;
  for (const char* name : {"imu_acc", "imu_gyr", "imu_mag", "opt_quat", "opt_pos"}) {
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
  const double rate = 286.0;
  const hid_t a = H5Acreate2(f, "sampling_rate", H5T_IEEE_F64LE, s, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(a, H5T_NATIVE_DOUBLE, &rate);
  H5Aclose(a);
  H5Sclose(s);
  return H5Fclose(f) < 0 ? 1 : 0;
}

gimballab::fuzz::ScratchFile g_scratch;

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  gimballab::fuzz::exitIfSeedRequested(writeSeed);
  g_scratch = gimballab::fuzz::ScratchFile(".hdf5");
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  g_scratch.write(data, size);
  auto rec = gimballab::core::io::readBroadHdf5(g_scratch.path());
  if (rec && !rec->checkConsistent().empty()) std::abort();
  return 0;
}
