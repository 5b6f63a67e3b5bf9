#pragma once
/// \file io_bench.hpp
/// In-process parser throughput (used by `gimballab-cli bench`) and the synthetic NilsPod
/// files it runs on (also used by the tests as known-answer input).
#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <vector>

namespace gimballab::core::io {

/// What a synthetic NilsPod file looks like.
struct SyntheticNilsPodSpec {
  std::size_t n_samples = 1000;  ///< complete samples written. Default: 1000
  std::uint8_t enabled_bits =
      0x03;                 ///< current sensor bits (0x01 acc, 0x02 gyro, ...). Default: acc+gyro
  int firmware_major = 0;   ///< 0, or 255 for a development build. Default: 0
  int firmware_minor = 18;  ///< 11 (49-byte header), 12, 14, 18, ... Default: 18
  int firmware_patch = 0;   ///< Default: 0
  std::uint8_t rate_code = 5;          ///< fs = 1024 / rate_code (5 -> 204.8 Hz). Default: 5
  std::uint8_t acc_range_g = 16;       ///< Default: 16
  std::uint8_t gyro_range_code = 16;   ///< x 125 deg/s. Default: 16 (2000 deg/s)
  std::uint32_t counter_start = 1000;  ///< counter of sample 0 (then +1 per sample). Default: 1000
  std::uint32_t header_n_samples = 0;  ///< sample count in the header; 0 = n_samples. Default: 0
  int analog_bytes = 0;  ///< 0 = as the firmware writes it (1 before 0.18, else 2). Default: 0
};

/// Raw value of channel `channel` (0-based position among all int16/uint16/uint8/int32
/// channels of a sample, in sample order) of sample `i` in a synthetic file: a deterministic
/// pattern in [-2000, 2000] (non-negative and < 256 for analog channels of 1 byte).
std::int32_t syntheticNilsPodRaw(std::size_t i, int channel, bool unsigned_byte = false);

/// A whole synthetic NilsPod file (header + samples) following docs/FORMATS.md, "NilsPod binary
/// recording".
std::vector<std::uint8_t> makeSyntheticNilsPod(const SyntheticNilsPodSpec& spec);

/// Measures the NilsPod and CSV readers on synthetic data in memory (about 24 MB each, about
/// one second in total): {"nilspod": {"mb_per_s": ..}, "csv": {"mb_per_s": ..}} with
/// MB = 1e6 bytes of input, best of a few runs on one thread.
nlohmann::json measureParserSpeed();

}  // namespace gimballab::core::io
