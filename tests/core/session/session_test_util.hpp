#pragma once
// Shared helpers of the session store tests: a scratch directory per test and a known,
// deterministic sample sequence (sample i is a pure function of i, so any process can check
// any stored sample bit for bit).
#include "core/recording.hpp"
#include "core/session/session_types.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <string>

namespace gimballab::test {

/// A fresh, empty directory for the current test, removed afterwards.
class ScratchDir {
 public:
  ScratchDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = std::string(info->test_suite_name()) + "_" + info->name();
    for (char& c : name)
      if (c == '/') c = '_';
    m_path = std::filesystem::temp_directory_path() /
             ("gimballab_session_" + std::to_string(::getpid()) + "_" + name);
    std::filesystem::remove_all(m_path);
    std::filesystem::create_directories(m_path);
  }
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(m_path, ec);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  /// Path of `name` inside the directory.
  std::string file(const std::string& name) const { return (m_path / name).string(); }
  std::string dir() const { return m_path.string(); }

 private:
  std::filesystem::path m_path;
};

/// SplitMix64: a fixed pseudo-random function of the index.
inline std::uint64_t mix(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}
/// A value in [-range, range) derived from (i, channel) with integer arithmetic only.
inline double knownValue(std::size_t i, int channel, double range) {
  const std::uint64_t bits = mix(i * 16 + static_cast<std::uint64_t>(channel));
  return (static_cast<double>(bits >> 11) * 0x1p-53 * 2.0 - 1.0) * range;
}

/// Sample i of the known sequence at `rate_hz`, with counter, ground truth and magnetometer.
inline core::session::Sample knownSample(std::size_t i, double rate_hz) {
  core::session::Sample s;
  s.t_s = static_cast<double>(i) / rate_hz;
  s.acc_m_s2 = {knownValue(i, 0, 20.0), knownValue(i, 1, 20.0), knownValue(i, 2, 20.0)};
  s.gyr_rad_s = {knownValue(i, 3, 5.0), knownValue(i, 4, 5.0), knownValue(i, 5, 5.0)};
  s.counter = static_cast<std::uint32_t>(mix(i * 16 + 6));
  s.true_q_ES = Eigen::Quaterniond(knownValue(i, 7, 1.0), knownValue(i, 8, 1.0),
                                   knownValue(i, 9, 1.0), knownValue(i, 10, 1.0));
  s.mag_uT =
      Eigen::Vector3d(knownValue(i, 11, 50.0), knownValue(i, 12, 50.0), knownValue(i, 13, 50.0));
  return s;
}

/// Samples [first, first + n) of the known sequence as a Recording chunk; the optional tracks
/// are included as requested.
inline core::Recording knownChunk(std::size_t first, std::size_t n, double rate_hz,
                                  bool with_optional = true) {
  core::Recording r;
  r.rate_hz = rate_hz;
  for (std::size_t i = first; i < first + n; ++i) {
    const auto s = knownSample(i, rate_hz);
    r.t_s.push_back(s.t_s);
    r.acc_m_s2.push_back(s.acc_m_s2);
    r.gyr_rad_s.push_back(s.gyr_rad_s);
    if (with_optional) {
      r.counter.push_back(*s.counter);
      r.true_q_ES.push_back(*s.true_q_ES);
      r.mag_uT.push_back(*s.mag_uT);
    }
  }
  return r;
}

/// Bitwise equality of doubles (NaN-safe, distinguishes -0.0).
inline bool sameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }
inline bool sameBits(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return sameBits(a.x(), b.x()) && sameBits(a.y(), b.y()) && sameBits(a.z(), b.z());
}
inline bool sameBits(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return sameBits(a.w(), b.w()) && sameBits(a.x(), b.x()) && sameBits(a.y(), b.y()) &&
         sameBits(a.z(), b.z());
}

/// Index of the first sample of `rec` in [begin, end) that differs from the known sequence
/// (counting from `offset`), or end if all match.
inline std::size_t firstMismatch(const core::Recording& rec, std::size_t begin, std::size_t end,
                                 double rate_hz, bool with_optional = true) {
  for (std::size_t i = begin; i < end; ++i) {
    const auto s = knownSample(i, rate_hz);
    bool ok = sameBits(rec.t_s[i], s.t_s) && sameBits(rec.acc_m_s2[i], s.acc_m_s2) &&
              sameBits(rec.gyr_rad_s[i], s.gyr_rad_s);
    if (with_optional)
      ok = ok && rec.counter[i] == *s.counter && sameBits(rec.true_q_ES[i], *s.true_q_ES) &&
           sameBits(rec.mag_uT[i], *s.mag_uT);
    if (!ok) return i;
  }
  return end;
}

}  // namespace gimballab::test
