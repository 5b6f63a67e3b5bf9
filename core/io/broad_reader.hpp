#pragma once
/// \file broad_reader.hpp
/// Reader of BROAD benchmark trials (Laidig et al., "BROAD - A Benchmark for Robust Inertial
/// Orientation Estimation", Data 6(7):72, 2021). HDF5 layout (docs/FORMATS.md, "BROAD trials
/// (HDF5)"): datasets imu_gyr (N,3) rad/s, imu_acc (N,3) m/s^2, imu_mag (N,3) uT, opt_quat (N,4)
/// w,x,y,z (IMU frame to ENU, NaN rows where the optical markers were occluded), opt_pos (N,3) m,
/// movement (N,) bool; root attributes sampling_rate (Hz) and info (text).
#include <string>

#include "core/recording.hpp"
#include "core/result.hpp"

namespace gimballab::core::io {

/// Reads one BROAD trial: gyr_rad_s, acc_m_s2, mag_uT, ref_q_ES (= opt_quat, NaN rows kept as
/// NaN quaternions), movement, opt_pos as extra channels pos_x_m / pos_y_m / pos_z_m,
/// rate_hz from the sampling_rate attribute, t_s = i / rate_hz, the info attribute in
/// metadata["info"]. A missing required dataset or attribute is an Error naming it.
/// HDF5's own error printing is switched off.
Result<Recording> readBroadHdf5(const std::string& path);

/// True if the bytes start with the HDF5 signature (\x89HDF\r\n\x1a\n).
bool hasHdf5Signature(const std::string& first_bytes);

}  // namespace gimballab::core::io
