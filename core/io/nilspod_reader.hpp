#pragma once
/// \file nilspod_reader.hpp
/// Reader of NilsPod binary recordings (`.bin`, docs/FORMATS.md "NilsPod binary recording"): a
/// header (52 bytes, 49 for firmware 0.11.x) then fixed-size samples with only the enabled
/// sensors, in the order gyro, acc, mag, baro, analog, ecg, ppg, temperature, counter.
/// Factory scaling: acc [m/s^2] = raw * range_g * 9.81 / 32768, gyro [deg/s] = raw * range_dps
/// / 32768 (stored as rad/s), baro [mbar] = (raw + 101325) / 100, temperature [deg C] =
/// raw / 512 + 23; mag, analog, ecg and ppg stay raw. Time: t_s = (counter - counter[0]) / fs.
/// Supported firmware: 0.11.2 and newer (layouts 0.11.x, 0.12-0.13, 0.14-0.17, 0.18+) and
/// development builds (major 255).
#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "core/io/load_progress.hpp"
#include "core/recording.hpp"
#include "core/result.hpp"

namespace gimballab::core::io {

/// Header layouts of the NilsPod firmware generations.
enum class NilsPodLayout {
  kV0_11,  ///< 0.11.2 - 0.11.x: 49 bytes, old sensor flags, rate+termination in one byte,
           ///< big-endian counter
  kV0_12,  ///< 0.12.x - 0.13.x: 52 bytes, rate code at byte 3, sync group at byte 7
  kV0_14,  ///< 0.14.x - 0.17.x: current header, analog as 3 x uint8
  kV0_18,  ///< 0.18 and newer (and development builds): analog as 3 x uint16
};

/// Every field of a NilsPod header, decoded (names follow NilsPodLib's header where it has one).
struct NilsPodHeader {
  std::uint8_t header_size = 0;                  ///< bytes, including byte 0 (52, or 49 for 0.11.x)
  std::uint8_t sample_size = 0;                  ///< bytes per sample, counter included
  NilsPodLayout layout = NilsPodLayout::kV0_18;  ///< header / sample layout generation
  int firmware_major = 0, firmware_minor = 0, firmware_patch = 0;  ///< firmware version parts
  std::string version_firmware;    ///< "major.minor.patch", e.g. "0.14.1" (255 = development build)
  bool development_build = false;  ///< firmware major 255
  std::string version_hardware;    ///< two digits, e.g. "22"; empty for 0.11.x (not stored)

  std::uint8_t enabled_sensors_raw = 0;  ///< byte 2 as stored (old flag meaning for 0.11.x)
  std::uint8_t enabled_sensor_bits =
      0;  ///< in the current meaning: 0x01 acc, 0x02 gyro, 0x04 mag,
          ///< 0x08 baro, 0x10 analog, 0x20 ecg, 0x40 ppg, 0x80 temperature
  std::vector<std::string> enabled_sensors;  ///< in sample order: "gyro", "acc", "mag", "baro",
                                             ///< "analog", "ecg", "ppg", "temperature"
  int analog_bytes = 2;                      ///< bytes per analog channel (1 before 0.18, else 2)

  std::uint8_t rate_code = 0;     ///< fs = 1024 / rate_code
  double sampling_rate_hz = 0.0;  ///< Hz
  std::uint8_t termination_raw =
      0;  ///< termination bits (0x10 no memory, 0x20 BLE, 0x40 dock, 0x80 low battery)
  std::string session_termination;     ///< "no memory", "BLE", "dock", "low battery" or "unknown"
  std::uint8_t sync_role_raw = 0;      ///< 0 disabled, 1 slave, 2 master
  std::string sync_role;               ///< "disabled", "slave", "master" or "unknown (N)"
  double sync_distance_ms = 0.0;       ///< ms (byte value x 100)
  int sync_group = -1;                 ///< sync group byte (0.11.x and 0.12-0.13 only), else -1
  std::uint8_t sync_channel = 0;       ///< radio channel
  std::string sync_address;            ///< 5 bytes, reversed hex ("19efbeadde")
  std::uint32_t sync_index_start = 0;  ///< sample index where sync started
  std::uint32_t sync_index_stop = 0;   ///< sample index where sync stopped

  double acc_range_g = 0.0;               ///< +- g
  double gyro_range_dps = 0.0;            ///< +- deg/s (byte x 125)
  std::uint8_t sensor_position_raw = 0;   ///< position code
  std::string sensor_position;            ///< "undefined", "left foot", ..., "chest", "custom (N)"
  std::uint8_t operation_mode = 0;        ///< raw byte: 0x80 motion interrupt, 0x40 dock mode
  bool motion_interrupt_enabled = false;  ///< operation_mode & 0x80
  bool dock_mode_enabled = false;         ///< operation_mode & 0x40
  std::array<std::uint8_t, 3> custom_meta_data{};  ///< three user bytes

  std::uint32_t utc_start = 0;      ///< Unix seconds of the sensor clock at start
  std::uint32_t utc_stop = 0;       ///< Unix seconds at stop
  std::string start_time_utc;       ///< utc_start as ISO 8601 "YYYY-MM-DDTHH:MM:SSZ"
  std::string stop_time_utc;        ///< utc_stop as ISO 8601
  std::uint32_t n_samples = 0;      ///< sample count written by the firmware
  std::string mac_address;          ///< "6a:88:51:04:6f:13" (reversed byte order)
  std::string sensor_id;            ///< last two MAC bytes as hex, e.g. "6f13"
  bool counter_big_endian = false;  ///< 0.11.x stores the counter big-endian

  /// Byte offset of each enabled block inside a sample, -1 if disabled (gyro, acc, mag, baro,
  /// analog, ecg, ppg, temperature, counter).
  std::array<int, 9> offsets{-1, -1, -1, -1, -1, -1, -1, -1, -1};
};

/// Decodes and checks a header from the first bytes of a file (at least header_size bytes).
/// Errors: fewer bytes than a header, implausible header size, firmware < 0.11.2
/// (unsupported), sample size that does not match the enabled sensors, bad rate code.
Result<NilsPodHeader> readNilsPodHeader(std::span<const std::uint8_t> bytes,
                                        const std::string& path_for_messages);

/// Reads a NilsPod file (streamed in 1 MiB blocks: memory = decoded arrays + a constant).
/// acc in m/s^2, gyr in rad/s, counter track, t_s from the counter, mag in mag_uT (raw
/// counts), extra channels "baro" (mbar), "analog_0".."analog_2", "ecg", "ppg", "temp"
/// (deg C); metadata (firmware, sensor_id, start_time_utc, acc_range_g, gyro_range_dps, ...);
/// warnings for sample-count mismatch, partial trailing sample, counter jumps (with the sample
/// indices where samples were lost) and corrupted counter values.
/// `progress` (optional) is called after every block with the fraction of samples decoded and
/// with 1.0 at the end; returning false stops the read with the Error "cancelled".
Result<Recording> readNilsPod(const std::string& path, const ProgressFn& progress = {});

/// Same as readNilsPod from a buffer holding a whole file.
Result<Recording> readNilsPodBuffer(std::span<const std::uint8_t> bytes,
                                    const std::string& path_for_messages);

/// Why the bytes are not a plausible NilsPod header ("" = plausible). Cheap; used to recognise
/// files by content.
std::string nilsPodImplausibility(std::span<const std::uint8_t> first_bytes);

}  // namespace gimballab::core::io
