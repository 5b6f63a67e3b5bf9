#include "core/session/sample_block.hpp"

#include <bit>

namespace gimballab::core::session::detail {

namespace {

void putU64(std::vector<unsigned char>& out, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) out.push_back(static_cast<unsigned char>(v >> (8 * i)));
}
void putDouble(std::vector<unsigned char>& out, double v) {
  putU64(out, std::bit_cast<std::uint64_t>(v));
}
void putU32(std::vector<unsigned char>& out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<unsigned char>(v >> (8 * i)));
}
double getDouble(const unsigned char* p) {
  std::uint64_t v = 0;
  for (int i = 7; i >= 0; --i) v = (v << 8) | p[i];
  return std::bit_cast<double>(v);
}
std::uint32_t getU32(const unsigned char* p) {
  return std::uint32_t{p[0]} | (std::uint32_t{p[1]} << 8) | (std::uint32_t{p[2]} << 16) |
         (std::uint32_t{p[3]} << 24);
}

void putVec3(std::vector<unsigned char>& out, const Eigen::Vector3d& v) {
  putDouble(out, v.x());
  putDouble(out, v.y());
  putDouble(out, v.z());
}
Eigen::Vector3d getVec3(const unsigned char* p) {
  return {getDouble(p), getDouble(p + 8), getDouble(p + 16)};
}

Result<void> checkSize(std::span<const unsigned char> blob, std::size_t n, std::size_t per_sample,
                       const char* track, const StoredBlock& b, const std::string& where) {
  if (blob.size() % per_sample == 0 && blob.size() / per_sample == n) return {};
  return fail(where + ": block at sample " + std::to_string(b.first_index) + ": track '" + track +
              "' has " + std::to_string(blob.size()) + " bytes, expected " +
              std::to_string(per_sample) + " bytes per sample for " + std::to_string(n) +
              " samples");
}

Result<void> checkPresence(bool present, bool expected, const char* track, const StoredBlock& b,
                           const std::string& where) {
  if (present == expected) return {};
  return fail(where + ": block at sample " + std::to_string(b.first_index) + ": track '" + track +
              (present ? "' is present but the first block has none"
                       : "' is missing but the first block has it"));
}

}  // namespace

void SampleBlock::append(double t_s, const Eigen::Vector3d& acc, const Eigen::Vector3d& gyr,
                         const TrackSet& tracks, std::uint32_t counter,
                         const Eigen::Quaterniond* true_q, const Eigen::Vector3d* mag) {
  if (m_n == 0) m_t_first = t_s;
  m_t_last = t_s;
  ++m_n;
  putDouble(m_t, t_s);
  putVec3(m_acc, acc);
  putVec3(m_gyr, gyr);
  if (tracks.counter) putU32(m_counter, counter);
  if (tracks.true_q && true_q) {
    putDouble(m_true_q, true_q->w());
    putDouble(m_true_q, true_q->x());
    putDouble(m_true_q, true_q->y());
    putDouble(m_true_q, true_q->z());
  }
  if (tracks.mag && mag) putVec3(m_mag, *mag);
}

Result<void> decodeBlock(const StoredBlock& b, const TrackSet& tracks, Recording& out,
                         const std::string& where) {
  const std::size_t n = b.n;
  if (auto ok = checkSize(b.t, n, 8, "t_s", b, where); !ok) return ok;
  if (auto ok = checkSize(b.acc, n, 24, "acc", b, where); !ok) return ok;
  if (auto ok = checkSize(b.gyr, n, 24, "gyr", b, where); !ok) return ok;
  if (auto ok = checkPresence(b.has_counter, tracks.counter, "counter", b, where); !ok) return ok;
  if (auto ok = checkPresence(b.has_true_q, tracks.true_q, "true_q", b, where); !ok) return ok;
  if (auto ok = checkPresence(b.has_mag, tracks.mag, "mag", b, where); !ok) return ok;
  if (tracks.counter)
    if (auto ok = checkSize(b.counter, n, 4, "counter", b, where); !ok) return ok;
  if (tracks.true_q)
    if (auto ok = checkSize(b.true_q, n, 32, "true_q", b, where); !ok) return ok;
  if (tracks.mag)
    if (auto ok = checkSize(b.mag, n, 24, "mag", b, where); !ok) return ok;

  for (std::size_t i = 0; i < n; ++i) {
    out.t_s.push_back(getDouble(b.t.data() + 8 * i));
    out.acc_m_s2.push_back(getVec3(b.acc.data() + 24 * i));
    out.gyr_rad_s.push_back(getVec3(b.gyr.data() + 24 * i));
    if (tracks.counter) out.counter.push_back(getU32(b.counter.data() + 4 * i));
    if (tracks.true_q) {
      const unsigned char* p = b.true_q.data() + 32 * i;
      out.true_q_ES.emplace_back(getDouble(p), getDouble(p + 8), getDouble(p + 16),
                                 getDouble(p + 24));
    }
    if (tracks.mag) out.mag_uT.push_back(getVec3(b.mag.data() + 24 * i));
  }
  return {};
}

}  // namespace gimballab::core::session::detail
