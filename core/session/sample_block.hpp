#pragma once
/// \file sample_block.hpp
/// Internal: the compact storage of samples in a session file. One row of table sample_block
/// holds one block of consecutive samples (one commit of the writer); each track is a BLOB of
/// little-endian values, independent of the host byte order:
///   t_s     n doubles (IEEE 754 binary64), s
///   acc     n x (x, y, z) doubles, session acc unit
///   gyr     n x (x, y, z) doubles, session gyr unit
///   counter n uint32 (optional track)
///   true_q  n x (w, x, y, z) doubles, Hamilton, scalar first, q_ES (optional track)
///   mag     n x (x, y, z) doubles (optional track)
/// Values are stored bit-exactly (also NaN payloads and signed zeros).
#include "core/recording.hpp"
#include "core/result.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace gimballab::core::session::detail {

/// Which optional tracks a session stores; fixed by the first sample of a session.
struct TrackSet {
  bool counter = false;  ///< device counter present
  bool true_q = false;   ///< ground-truth quaternion present
  bool mag = false;      ///< magnetometer present
  bool operator==(const TrackSet&) const = default;
};

/// Samples of one block, already encoded.
class SampleBlock {
 public:
  /// Number of samples.
  std::size_t size() const { return m_n; }
  bool empty() const { return m_n == 0; }
  double tFirst_s() const { return m_t_first; }  ///< time of the first sample, s
  double tLast_s() const { return m_t_last; }    ///< time of the last sample, s

  /// Appends one sample; the optional pointers are used when the track set has the track.
  void append(double t_s, const Eigen::Vector3d& acc, const Eigen::Vector3d& gyr,
              const TrackSet& tracks, std::uint32_t counter, const Eigen::Quaterniond* true_q,
              const Eigen::Vector3d* mag);

  const std::vector<unsigned char>& t() const { return m_t; }              ///< encoded times
  const std::vector<unsigned char>& acc() const { return m_acc; }          ///< encoded acc
  const std::vector<unsigned char>& gyr() const { return m_gyr; }          ///< encoded gyr
  const std::vector<unsigned char>& counter() const { return m_counter; }  ///< encoded counter
  const std::vector<unsigned char>& trueQ() const { return m_true_q; }     ///< encoded q_ES
  const std::vector<unsigned char>& mag() const { return m_mag; }          ///< encoded mag

 private:
  std::size_t m_n = 0;
  double m_t_first = 0.0;
  double m_t_last = 0.0;
  std::vector<unsigned char> m_t, m_acc, m_gyr, m_counter, m_true_q, m_mag;
};

/// Encoded tracks of one stored block, as read from the file (spans into the row).
struct StoredBlock {
  std::size_t first_index = 0;  ///< index of the first sample in the session
  std::size_t n = 0;            ///< samples in the block
  std::span<const unsigned char> t, acc, gyr;
  std::span<const unsigned char> counter, true_q, mag;  ///< empty span = track absent (NULL)
  bool has_counter = false, has_true_q = false, has_mag = false;  ///< column was not NULL
};

/// Appends the samples of `block` to `out`, checking blob sizes against n and the optional
/// tracks against `tracks`. `where` prefixes error messages ("file: read samples").
Result<void> decodeBlock(const StoredBlock& block, const TrackSet& tracks, Recording& out,
                         const std::string& where);

}  // namespace gimballab::core::session::detail
