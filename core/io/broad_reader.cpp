#include "core/io/broad_reader.hpp"
#include "core/io/file_util.hpp"

#include <hdf5.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <vector>

namespace gimballab::core::io {

namespace {

/// Closes an HDF5 handle with the matching H5*close function.
class Handle {
 public:
  Handle(hid_t id, herr_t (*closer)(hid_t)) : m_id(id), m_close(closer) {}
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  ~Handle() {
    if (m_id >= 0) m_close(m_id);
  }
  hid_t get() const { return m_id; }
  bool ok() const { return m_id >= 0; }

 private:
  hid_t m_id;
  herr_t (*m_close)(hid_t);
};

void silenceHdf5() {
  // HDF5 prints an error stack to stderr on every failed call; messages go through Result.
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
}

/// A corrupt file can also claim an element type or a chunk far larger than its data; HDF5
/// then allocates that much while reading. Refuses a stored element over 16 bytes and a chunk
/// over `bound` bytes.
Result<void> checkStorage(hid_t ds, const char* name, double bound, const std::string& path,
                          double points) {
  Handle type(H5Dget_type(ds), H5Tclose);
  const std::size_t element = type.ok() ? H5Tget_size(type.get()) : 0;
  if (element == 0 || element > 16)
    return fail(ErrorKind::Format,
                path + ": dataset '" + std::string(name) + "' has an element size of " + std::to_string(element) +
                    " bytes",
                {path, std::nullopt, name});
  Handle plist(H5Dget_create_plist(ds), H5Pclose);
  const H5D_layout_t layout = plist.ok() ? H5Pget_layout(plist.get()) : H5D_LAYOUT_ERROR;
  // Contiguous and compact data are stored whole: less than the extent needs is a damaged
  // dataset (HDF5 would read past what it holds).
  if ((layout == H5D_CONTIGUOUS || layout == H5D_COMPACT) &&
      static_cast<double>(H5Dget_storage_size(ds)) < points * static_cast<double>(element))
    return fail(ErrorKind::Format,
                path + ": dataset '" + std::string(name) + "' stores less data than its size claims",
                {path, std::nullopt, name});
  if (layout == H5D_LAYOUT_ERROR)
    return fail(ErrorKind::Format, path + ": dataset '" + std::string(name) + "' has no readable layout",
                {path, std::nullopt, name});
  if (layout == H5D_CHUNKED) {
    hsize_t chunk[H5S_MAX_RANK] = {};
    const int n = H5Pget_chunk(plist.get(), H5S_MAX_RANK, chunk);
    double bytes = static_cast<double>(element);
    for (int k = 0; k < n; ++k) bytes *= static_cast<double>(chunk[k]);
    if (n < 0 || bytes > bound)
      return fail(ErrorKind::Format,
                  path + ": dataset '" + std::string(name) + "' has chunks larger than the file can hold",
                  {path, std::nullopt, name});
  }
  return {};
}

/// Reads a 2D (rows, cols) or 1D dataset as doubles, row-major.
Result<std::vector<double>> readMatrix(hid_t file, const char* name, std::size_t cols,
                                       std::size_t& rows, const std::string& path) {
  if (H5Lexists(file, name, H5P_DEFAULT) <= 0)
    return fail(path + ": dataset '" + std::string(name) + "' is missing");
  Handle ds(H5Dopen2(file, name, H5P_DEFAULT), H5Dclose);
  if (!ds.ok()) return fail(path + ": cannot open dataset '" + std::string(name) + "'");
  Handle space(H5Dget_space(ds.get()), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(space.get());
  hsize_t dims[2] = {0, 0};
  if (rank < 1 || rank > 2)
    return fail(path + ": dataset '" + std::string(name) + "' has rank " + std::to_string(rank));
  H5Sget_simple_extent_dims(space.get(), dims, nullptr);
  const std::size_t c = rank == 1 ? 1 : static_cast<std::size_t>(dims[1]);
  if (c != cols)
    return fail(path + ": dataset '" + std::string(name) + "' has " + std::to_string(c) +
                " columns, expected " + std::to_string(cols));
  rows = static_cast<std::size_t>(dims[0]);
  // A corrupt dataspace can claim any size: allocate no more than the file could hold (its
  // size, allowing for compression up to 64 : 1).
  std::error_code ec;
  const auto file_bytes = std::filesystem::file_size(path, ec);
  const double bound = 64.0 * static_cast<double>(ec ? 0 : file_bytes) + 1048576.0;
  if (static_cast<double>(dims[0]) * static_cast<double>(c) * 8.0 > bound)
    return fail(ErrorKind::Format,
                path + ": dataset '" + std::string(name) + "' claims " + std::to_string(dims[0]) +
                    " rows, more than the file can hold",
                {path, std::nullopt, name});
  if (auto ok = checkStorage(ds.get(), name, bound, path, static_cast<double>(dims[0]) * static_cast<double>(c)); !ok)
    return std::unexpected(ok.error());
  std::vector<double> v(rows * cols);
  if (!v.empty() &&
      H5Dread(ds.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) < 0)
    return fail(path + ": cannot read dataset '" + std::string(name) + "' as numbers");
  return v;
}

/// Reads a 1D mask dataset (h5py stores bool as an 8-bit enum, which HDF5 does not convert to
/// a number; read the raw bytes then).
Result<std::vector<std::uint8_t>> readMask(hid_t file, const char* name, std::size_t& rows,
                                           const std::string& path) {
  if (H5Lexists(file, name, H5P_DEFAULT) <= 0)
    return fail(path + ": dataset '" + std::string(name) + "' is missing");
  Handle ds(H5Dopen2(file, name, H5P_DEFAULT), H5Dclose);
  if (!ds.ok()) return fail(path + ": cannot open dataset '" + std::string(name) + "'");
  Handle type(H5Dget_type(ds.get()), H5Tclose);
  const H5T_class_t cls = H5Tget_class(type.get());
  if (cls != H5T_ENUM && cls != H5T_INTEGER) {
    auto m = readMatrix(file, name, 1, rows, path);
    if (!m) return std::unexpected(m.error());
    std::vector<std::uint8_t> out(m->size());
    for (std::size_t i = 0; i < out.size(); ++i) out[i] = (*m)[i] != 0.0 ? 1 : 0;
    return out;
  }
  Handle space(H5Dget_space(ds.get()), H5Sclose);
  const hssize_t npts = H5Sget_simple_extent_npoints(space.get());
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank != 1 || npts < 0)
    return fail(path + ": dataset '" + std::string(name) + "' is not a 1D mask");
  rows = static_cast<std::size_t>(npts);
  Handle native(H5Tget_native_type(type.get(), H5T_DIR_ASCEND), H5Tclose);
  const std::size_t size = H5Tget_size(native.get());
  if (size == 0 || size > 8)
    return fail(path + ": dataset '" + std::string(name) + "' has an unsupported element size");
  std::error_code ec;
  const auto file_bytes = std::filesystem::file_size(path, ec);
  if (static_cast<double>(rows) * static_cast<double>(size) >
      64.0 * static_cast<double>(ec ? 0 : file_bytes) + 1048576.0)
    return fail(ErrorKind::Format,
                path + ": dataset '" + std::string(name) + "' claims " + std::to_string(rows) +
                    " entries, more than the file can hold",
                {path, std::nullopt, name});
  if (auto ok = checkStorage(ds.get(), name, 64.0 * static_cast<double>(ec ? 0 : file_bytes) + 1048576.0, path,
                             static_cast<double>(rows));
      !ok)
    return std::unexpected(ok.error());
  std::vector<unsigned char> raw(rows * size);
  if (rows > 0 && H5Dread(ds.get(), native.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, raw.data()) < 0)
    return fail(path + ": cannot read dataset '" + std::string(name) + "'");
  std::vector<std::uint8_t> out(rows);
  for (std::size_t i = 0; i < rows; ++i) {
    bool any = false;
    for (std::size_t b = 0; b < size; ++b) any = any || raw[i * size + b] != 0;
    out[i] = any ? 1 : 0;
  }
  return out;
}

Result<double> readScalarAttr(hid_t file, const char* name, const std::string& path) {
  if (H5Aexists(file, name) <= 0)
    return fail(path + ": root attribute '" + std::string(name) + "' is missing");
  Handle a(H5Aopen(file, name, H5P_DEFAULT), H5Aclose);
  if (!a.ok()) return fail(path + ": cannot open attribute '" + std::string(name) + "'");
  Handle space(H5Aget_space(a.get()), H5Sclose);
  if (H5Sget_simple_extent_npoints(space.get()) != 1)
    return fail(path + ": attribute '" + std::string(name) + "' is not a single number");
  double v = 0;
  if (H5Aread(a.get(), H5T_NATIVE_DOUBLE, &v) < 0)
    return fail(path + ": attribute '" + std::string(name) + "' is not a number");
  return v;
}

/// A string attribute (fixed or variable length); empty if absent or not text.
std::string readStringAttr(hid_t file, const char* name) {
  if (H5Aexists(file, name) <= 0) return {};
  Handle a(H5Aopen(file, name, H5P_DEFAULT), H5Aclose);
  if (!a.ok()) return {};
  Handle type(H5Aget_type(a.get()), H5Tclose);
  if (H5Tget_class(type.get()) != H5T_STRING) return {};
  Handle space(H5Aget_space(a.get()), H5Sclose);
  if (H5Sget_simple_extent_npoints(space.get()) != 1) return {};
  if (H5Tis_variable_str(type.get()) > 0) {
    Handle mem(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(mem.get(), H5T_VARIABLE);
    H5Tset_cset(mem.get(), H5Tget_cset(type.get()));
    char* s = nullptr;
    if (H5Aread(a.get(), mem.get(), &s) < 0 || s == nullptr) return {};
    std::string out(s);
    H5free_memory(s);
    return out;
  }
  const std::size_t size = H5Tget_size(type.get());
  std::string out(size, '\0');
  Handle mem(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(mem.get(), size);
  if (H5Aread(a.get(), mem.get(), out.data()) < 0) return {};
  out.resize(std::strlen(out.c_str()));
  return out;
}

}  // namespace

bool hasHdf5Signature(const std::string& b) {
  static const char kSig[8] = {'\x89', 'H', 'D', 'F', '\r', '\n', '\x1a', '\n'};
  return b.size() >= 8 && std::memcmp(b.data(), kSig, 8) == 0;
}

namespace {
Result<Recording> readUntyped(const std::string& path) {
  silenceHdf5();
  if (H5Fis_hdf5(path.c_str()) <= 0) return fail(path + ": not an HDF5 file (or not readable)");
  Handle file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (!file.ok()) return fail(path + ": cannot open as HDF5");
  std::size_t n = 0, rows = 0;
  auto gyr = readMatrix(file.get(), "imu_gyr", 3, n, path);
  if (!gyr) return std::unexpected(gyr.error());
  auto checkRows = [&](const char* name) -> Result<void> {
    if (rows != n)
      return fail(path + ": dataset '" + std::string(name) + "' has " + std::to_string(rows) +
                  " rows, imu_gyr has " + std::to_string(n));
    return {};
  };
  auto acc = readMatrix(file.get(), "imu_acc", 3, rows, path);
  if (!acc) return std::unexpected(acc.error());
  if (auto r = checkRows("imu_acc"); !r) return std::unexpected(r.error());
  auto mag = readMatrix(file.get(), "imu_mag", 3, rows, path);
  if (!mag) return std::unexpected(mag.error());
  if (auto r = checkRows("imu_mag"); !r) return std::unexpected(r.error());
  auto quat = readMatrix(file.get(), "opt_quat", 4, rows, path);
  if (!quat) return std::unexpected(quat.error());
  if (auto r = checkRows("opt_quat"); !r) return std::unexpected(r.error());
  auto mov = readMask(file.get(), "movement", rows, path);
  if (!mov) return std::unexpected(mov.error());
  if (auto r = checkRows("movement"); !r) return std::unexpected(r.error());
  auto rate = readScalarAttr(file.get(), "sampling_rate", path);
  if (!rate) return std::unexpected(rate.error());
  if (!(*rate > 0) || !std::isfinite(*rate))
    return fail(ErrorKind::Rate,
                path + ": attribute 'sampling_rate' is " + std::to_string(*rate) + ", need a positive rate",
                {path, {}, "sampling_rate"});

  Recording rec;
  rec.format = "hdf5-broad";
  rec.source_path = path;
  rec.rate_hz = *rate;
  rec.t_s.resize(n);
  rec.acc_m_s2.resize(n);
  rec.gyr_rad_s.resize(n);
  rec.mag_uT.resize(n);
  rec.ref_q_ES.resize(n);
  rec.movement.resize(n);
  std::size_t nan_rows = 0;
  for (std::size_t i = 0; i < n; ++i) {
    rec.t_s[i] = static_cast<double>(i) / *rate;
    rec.gyr_rad_s[i] = Eigen::Vector3d((*gyr)[3 * i], (*gyr)[3 * i + 1], (*gyr)[3 * i + 2]);
    rec.acc_m_s2[i] = Eigen::Vector3d((*acc)[3 * i], (*acc)[3 * i + 1], (*acc)[3 * i + 2]);
    rec.mag_uT[i] = Eigen::Vector3d((*mag)[3 * i], (*mag)[3 * i + 1], (*mag)[3 * i + 2]);
    const double* q = quat->data() + 4 * i;
    rec.ref_q_ES[i] = Eigen::Quaterniond(q[0], q[1], q[2], q[3]);
    if (std::isnan(q[0]) || std::isnan(q[1]) || std::isnan(q[2]) || std::isnan(q[3])) ++nan_rows;
    rec.movement[i] = (*mov)[i];
  }
  // Optional optical position.
  if (H5Lexists(file.get(), "opt_pos", H5P_DEFAULT) > 0) {
    auto pos = readMatrix(file.get(), "opt_pos", 3, rows, path);
    if (pos && rows == n) {
      const char* names[3] = {"pos_x_m", "pos_y_m", "pos_z_m"};
      for (int k = 0; k < 3; ++k) {
        auto& v = rec.extra[names[k]];
        v.resize(n);
        for (std::size_t i = 0; i < n; ++i) v[i] = (*pos)[3 * i + static_cast<std::size_t>(k)];
      }
    } else {
      rec.warnings.push_back({WarningKind::Metadata,
                              pos ? path + ": dataset 'opt_pos' has a different length; ignored"
                                  : pos.error().message,
                              {path, std::nullopt, "opt_pos"}});
    }
  }
  rec.metadata["info"] = readStringAttr(file.get(), "info");
  rec.metadata["reference"] = "opt_quat (optical, IMU to ENU)";
  rec.metadata["reference_nan_rows"] = std::to_string(nan_rows);
  rec.metadata["attribution"] =
      "BROAD: D. Laidig, M. Caruso, A. Cereatti, T. Seel, Data 6(7):72, 2021, "
      "doi:10.3390/data6070072 (CC BY 4.0)";
  return rec;
}
}  // namespace

// Errors carry their kind (Rate for the sampling rate; what else is wrong with the content is
// Format) and name the file, as loadRecording's do.
Result<Recording> readBroadHdf5(const std::string& path) {
  auto rec = readUntyped(path);
  if (!rec) return std::unexpected(contentErrorOf(rec.error(), path));
  return rec;
}

}  // namespace gimballab::core::io
