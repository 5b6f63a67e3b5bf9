#include "core/io/nilspod_reader.hpp"
#include "core/json_text.hpp"

#include <algorithm>
#include <bit>
#include <cassert>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>

#include "core/io/file_util.hpp"
#include "core/math/rotation.hpp"

namespace gimballab::core::io {

static_assert(std::endian::native == std::endian::little,
              "the NilsPod decoder assumes a little-endian host");

namespace {

enum Block : int { kGyro = 0, kAcc, kMag, kBaro, kAnalog, kEcg, kPpg, kTemp, kCounter };
constexpr const char* kBlockNames[] = {"gyro",   "acc", "mag", "baro",
                                       "analog", "ecg", "ppg", "temperature"};
// Bits of the current enabled-sensors byte, in block order.
constexpr std::uint8_t kBlockBits[] = {0x02, 0x01, 0x04, 0x08, 0x10, 0x20, 0x40, 0x80};

std::uint32_t le32(const std::uint8_t* p) {
  std::uint32_t v;
  std::memcpy(&v, p, 4);
  return v;
}
std::uint32_t be32(const std::uint8_t* p) {
  return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) |
         std::uint32_t{p[3]};
}
std::int16_t le16s(const std::uint8_t* p) {
  std::int16_t v;
  std::memcpy(&v, p, 2);
  return v;
}
std::uint16_t le16u(const std::uint8_t* p) {
  std::uint16_t v;
  std::memcpy(&v, p, 2);
  return v;
}
std::int32_t le32s(const std::uint8_t* p) {
  std::int32_t v;
  std::memcpy(&v, p, 4);
  return v;
}

std::string hex2(std::uint8_t b) {
  static const char* d = "0123456789abcdef";
  return {d[b >> 4], d[b & 15]};
}

/// ISO 8601 UTC from Unix seconds (proleptic Gregorian, days-from-civil inverse).
std::string isoUtc(double unix_s, bool fraction) {
  const double whole = std::floor(unix_s);
  const auto secs = static_cast<long long>(whole);
  long long days = secs / 86400, rem = secs % 86400;
  if (rem < 0) {
    rem += 86400;
    --days;
  }
  // H. Hinnant's civil_from_days.
  days += 719468;
  const long long era = (days >= 0 ? days : days - 146096) / 146097;
  const long long doe = days - era * 146097;
  const long long yoe = (doe - doe / 1460 + doe / 36524 - doe / 146096) / 365;
  long long y = yoe + era * 400;
  const long long doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
  const long long mp = (5 * doy + 2) / 153;
  const long long d = doy - (153 * mp + 2) / 5 + 1;
  const long long m = mp < 10 ? mp + 3 : mp - 9;
  if (m <= 2) ++y;
  char buf[160];
  if (fraction) {
    const int ms = static_cast<int>(std::lround((unix_s - whole) * 1000.0));
    std::snprintf(buf, sizeof buf, "%04lld-%02lld-%02lldT%02lld:%02lld:%02lld.%03dZ", y, m, d,
                  rem / 3600, (rem / 60) % 60, rem % 60, std::min(ms, 999));
  } else {
    std::snprintf(buf, sizeof buf, "%04lld-%02lld-%02lldT%02lld:%02lld:%02lldZ", y, m, d,
                  rem / 3600, (rem / 60) % 60, rem % 60);
  }
  return buf;
}

bool validRateCode(std::uint8_t c) {
  for (int v : {1, 2, 4, 5, 10, 20, 40, 80, 160})
    if (c == v) return true;
  return false;
}

std::string terminationName(std::uint8_t bits) {
  if (bits & 0x10) return "no memory";
  if (bits & 0x20) return "BLE";
  if (bits & 0x40) return "dock";
  if (bits & 0x80) return "low battery";
  return "unknown";
}

std::string positionName(std::uint8_t p) {
  static const char* names[] = {"undefined",  "left foot",   "right foot", "hip",
                                "left wrist", "right wrist", "chest"};
  if (p < 7) return names[p];
  return "custom (" + std::to_string(p) + ")";
}

std::string syncRoleName(std::uint8_t r) {
  if (r == 0) return "disabled";
  if (r == 1) return "slave";
  if (r == 2) return "master";
  return "unknown (" + std::to_string(r) + ")";
}

int blockSize(int block, int analog_bytes) {
  switch (block) {
    case kGyro:
    case kAcc:
    case kMag:
      return 6;
    case kBaro:
    case kTemp:
      return 2;
    case kAnalog:
      return 3 * analog_bytes;
    case kEcg:
    case kPpg:
      return 4;
    default:
      return 0;
  }
}

/// Fills offsets for the enabled bits; returns the sample size they need.
int layoutOffsets(NilsPodHeader& h) {
  int off = 0;
  for (int b = 0; b < 8; ++b) {
    if (h.enabled_sensor_bits & kBlockBits[b]) {
      h.offsets[static_cast<std::size_t>(b)] = off;
      off += blockSize(b, h.analog_bytes);
    } else {
      h.offsets[static_cast<std::size_t>(b)] = -1;
    }
  }
  h.offsets[kCounter] = off;
  return off + 4;
}

std::string sensorList(const NilsPodHeader& h) {
  std::string s;
  for (const auto& n : h.enabled_sensors) s += (s.empty() ? "" : ", ") + n;
  return s.empty() ? "none" : s;
}

/// Decodes header fields without the consistency checks; errors only for unreadable input.
Result<NilsPodHeader> decodeHeader(std::span<const std::uint8_t> b, const std::string& path) {
  if (b.empty()) return fail(path + ": empty file (0 bytes), not a NilsPod recording");
  NilsPodHeader h;
  h.header_size = b[0];
  if (h.header_size != 52 && h.header_size != 49)
    return fail(path + ": byte 0 (header size) is " + std::to_string(h.header_size) +
                "; a NilsPod header is 52 bytes (49 for firmware 0.11.x)");
  if (b.size() < h.header_size)
    return fail(path + ": " + std::to_string(b.size()) + " bytes, shorter than the " +
                std::to_string(h.header_size) +
                "-byte NilsPod header it announces (truncated file?)");
  const std::size_t hs = h.header_size;
  h.firmware_major = b[hs - 3];
  h.firmware_minor = b[hs - 2];
  h.firmware_patch = b[hs - 1];
  h.version_firmware = std::to_string(h.firmware_major) + "." + std::to_string(h.firmware_minor) +
                       "." + std::to_string(h.firmware_patch);
  h.development_build = h.firmware_major == 255;
  if (h.development_build) {
    h.layout = NilsPodLayout::kV0_18;
  } else if (h.firmware_major != 0) {
    return fail(path + ": firmware version field reads " + h.version_firmware +
                ", not a NilsPod firmware (0.x or development build 255.x)");
  } else if (h.firmware_minor < 11 || (h.firmware_minor == 11 && h.firmware_patch < 2)) {
    return fail(path + ": NilsPod firmware " + h.version_firmware +
                " is not supported (oldest supported: 0.11.2)");
  } else if (h.firmware_minor == 11) {
    h.layout = NilsPodLayout::kV0_11;
  } else if (h.firmware_minor <= 13) {
    h.layout = NilsPodLayout::kV0_12;
  } else if (h.firmware_minor <= 17) {
    h.layout = NilsPodLayout::kV0_14;
  } else {
    h.layout = NilsPodLayout::kV0_18;
  }
  const std::size_t want = h.layout == NilsPodLayout::kV0_11 ? 49 : 52;
  if (hs != want)
    return fail(path + ": header size byte is " + std::to_string(hs) + " but firmware " +
                h.version_firmware + " writes " + std::to_string(want) + "-byte headers");

  h.sample_size = b[1];
  h.enabled_sensors_raw = b[2];
  std::size_t base = 8;
  switch (h.layout) {
    case NilsPodLayout::kV0_11: {
      const std::uint8_t f = b[2];
      h.enabled_sensor_bits = 0x01;  // acc is always on
      if (f & 0x01) h.enabled_sensor_bits |= 0x02;
      if (f & 0x02) h.enabled_sensor_bits |= 0x10;
      if (f & 0x04) h.enabled_sensor_bits |= 0x08;
      if (f & 0x08) h.enabled_sensor_bits |= 0x80;
      h.rate_code = b[3] & 0x0F;
      h.termination_raw = static_cast<std::uint8_t>(b[3] & 0xF0);
      h.sync_role_raw = b[4];
      h.sync_distance_ms = b[5] * 100.0;
      h.sync_group = b[6];
      base = 7;
      h.analog_bytes = 1;
      h.counter_big_endian = true;
      break;
    }
    case NilsPodLayout::kV0_12:
      h.enabled_sensor_bits = b[2];
      h.rate_code = b[3];
      h.termination_raw = b[4];
      h.sync_role_raw = b[5];
      h.sync_distance_ms = b[6] * 100.0;
      h.sync_group = b[7];
      h.analog_bytes = 1;
      break;
    case NilsPodLayout::kV0_14:
    case NilsPodLayout::kV0_18:
      h.enabled_sensor_bits = b[2];
      h.rate_code = b[4];
      h.termination_raw = b[5];
      h.sync_role_raw = b[6];
      h.sync_distance_ms = b[7] * 100.0;
      h.analog_bytes = h.layout == NilsPodLayout::kV0_14 ? 1 : 2;
      break;
  }
  h.acc_range_g = b[base];
  h.gyro_range_dps = b[base + 1] * 125.0;
  h.sensor_position_raw = b[base + 2];
  h.operation_mode = b[base + 3];
  h.custom_meta_data = {b[base + 4], b[base + 5], b[base + 6]};
  h.utc_start = le32(&b[base + 7]);
  h.utc_stop = le32(&b[base + 11]);
  h.n_samples = le32(&b[base + 15]);
  h.sync_index_start = le32(&b[base + 19]);
  h.sync_index_stop = le32(&b[base + 23]);
  const std::size_t mac = base + 27;
  for (int i = 5; i >= 0; --i)
    h.mac_address += hex2(b[mac + static_cast<std::size_t>(i)]) + (i ? ":" : "");
  h.sensor_id = hex2(b[mac + 1]) + hex2(b[mac]);
  for (int i = 4; i >= 0; --i) h.sync_address += hex2(b[base + 33 + static_cast<std::size_t>(i)]);
  h.sync_channel = b[base + 38];
  if (base == 8) h.version_hardware = std::to_string(b[47]) + std::to_string(b[48]);

  h.sampling_rate_hz = h.rate_code ? 1024.0 / h.rate_code : 0.0;
  h.session_termination = terminationName(h.termination_raw);
  h.sync_role = syncRoleName(h.sync_role_raw);
  h.sensor_position = positionName(h.sensor_position_raw);
  h.motion_interrupt_enabled = (h.operation_mode & 0x80) != 0;
  h.dock_mode_enabled = (h.operation_mode & 0x40) != 0;
  h.start_time_utc = isoUtc(h.utc_start, false);
  h.stop_time_utc = isoUtc(h.utc_stop, false);
  for (int blk = 0; blk < 8; ++blk)
    if (h.enabled_sensor_bits & kBlockBits[blk]) h.enabled_sensors.emplace_back(kBlockNames[blk]);
  int need = layoutOffsets(h);
  if (h.development_build && need != h.sample_size && (h.enabled_sensor_bits & 0x10)) {
    // Development builds exist with both analog widths: take the one the sample size shows.
    h.analog_bytes = 1;
    need = layoutOffsets(h);
    if (need != h.sample_size) {
      h.analog_bytes = 2;
      need = layoutOffsets(h);
    }
  }
  return h;
}

std::string rateProblem(const NilsPodHeader& h, const std::string& path) {
  return path + ": rate code " + std::to_string(h.rate_code) +
         " is not a NilsPod rate (1, 2, 4, 5, 10, 20, 40, 80, 160 -> 1024 / code Hz)";
}

/// Consistency checks shared by reading and recognition (empty = fine).
std::string headerProblem(const NilsPodHeader& h, const std::string& path, bool strict) {
  int need = 4;
  for (int blk = 0; blk < 8; ++blk)
    if (h.enabled_sensor_bits & kBlockBits[blk]) need += blockSize(blk, h.analog_bytes);
  if (need != h.sample_size)
    return path + ": sample size byte is " + std::to_string(h.sample_size) +
           " but the enabled sensors (" + sensorList(h) + ") and the counter need " +
           std::to_string(need) + " bytes";
  if (!validRateCode(h.rate_code)) return rateProblem(h, path);
  if ((h.enabled_sensor_bits & 0x01) && !(h.acc_range_g > 0)) return path + ": acc range byte is 0";
  if ((h.enabled_sensor_bits & 0x02) && !(h.gyro_range_dps > 0))
    return path + ": gyro range byte is 0";
  if (strict) {
    const double ar = h.acc_range_g, gr = h.gyro_range_dps;
    if ((h.enabled_sensor_bits & 0x01) && ar != 2 && ar != 4 && ar != 8 && ar != 16)
      return path + ": acc range " + std::to_string(static_cast<int>(ar)) +
             " g is not 2, 4, 8 or 16";
    if ((h.enabled_sensor_bits & 0x02) && gr != 125 && gr != 250 && gr != 500 && gr != 1000 &&
        gr != 2000)
      return path + ": gyro range " + std::to_string(static_cast<int>(gr)) +
             " deg/s is not 125 ... 2000";
    if (h.sync_role_raw > 2) return path + ": sync role byte is " + std::to_string(h.sync_role_raw);
  }
  return {};
}

/// Decodes samples into preallocated recording tracks.
class SampleDecoder {
 public:
  SampleDecoder(const NilsPodHeader& h, Recording& rec, std::size_t n) : m_h(h) {
    m_acc_scale = h.acc_range_g * math::kGravity_m_s2 / 32768.0;
    // deg/s = raw * range / 32768 is exact in binary; dividing by deg-per-rad (as the CSV
    // reader does for deg/s columns) makes a .bin and its deg/s CSV export decode identically.
    m_gyr_scale_dps = h.gyro_range_dps / 32768.0;
    reserveLarge(rec.t_s, n);  // filled in order by analyseCounter
    sized(rec.acc_m_s2, n);
    sized(rec.gyr_rad_s, n);
    m_counter = &rec.counter;
    reserveLarge(rec.counter, n);
    m_acc = rec.acc_m_s2.data();
    m_gyr = rec.gyr_rad_s.data();
    if (h.offsets[kMag] >= 0) {
      sized(rec.mag_uT, n);
      m_mag = rec.mag_uT.data();
    }
    if (h.offsets[kBaro] >= 0) m_baro = track(rec, "baro", n);
    if (h.offsets[kAnalog] >= 0)
      for (int k = 0; k < 3; ++k) m_analog[k] = track(rec, "analog_" + std::to_string(k), n);
    if (h.offsets[kEcg] >= 0) m_ecg = track(rec, "ecg", n);
    if (h.offsets[kPpg] >= 0) m_ppg = track(rec, "ppg", n);
    if (h.offsets[kTemp] >= 0) m_temp = track(rec, "temp", n);
  }

  /// Decodes `count` samples starting at `p` into indices [first, first + count).
  void decode(const std::uint8_t* p, std::size_t count, std::size_t first) const {
    const std::size_t ss = m_h.sample_size;
    const int og = m_h.offsets[kGyro], oa = m_h.offsets[kAcc], om = m_h.offsets[kMag],
              ob = m_h.offsets[kBaro], oan = m_h.offsets[kAnalog], oe = m_h.offsets[kEcg],
              op = m_h.offsets[kPpg], ot = m_h.offsets[kTemp], oc = m_h.offsets[kCounter];
    const bool be = m_h.counter_big_endian, an16 = m_h.analog_bytes == 2;
    constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
    for (std::size_t k = 0; k < count; ++k, p += ss) {
      const std::size_t i = first + k;
      if (og >= 0)
        m_gyr[i] =
            Eigen::Vector3d(le16s(p + og) * m_gyr_scale_dps, le16s(p + og + 2) * m_gyr_scale_dps,
                            le16s(p + og + 4) * m_gyr_scale_dps) /
            math::kDegPerRad;
      else
        m_gyr[i] = Eigen::Vector3d(kNaN, kNaN, kNaN);
      if (oa >= 0)
        m_acc[i] = Eigen::Vector3d(le16s(p + oa) * m_acc_scale, le16s(p + oa + 2) * m_acc_scale,
                                   le16s(p + oa + 4) * m_acc_scale);
      else
        m_acc[i] = Eigen::Vector3d(kNaN, kNaN, kNaN);
      if (om >= 0) m_mag[i] = Eigen::Vector3d(le16s(p + om), le16s(p + om + 2), le16s(p + om + 4));
      if (ob >= 0) m_baro->push_back((le16s(p + ob) + 101325.0) / 100.0);
      if (oan >= 0) {
        for (int c = 0; c < 3; ++c)
          m_analog[c]->push_back(an16 ? static_cast<double>(le16u(p + oan + 2 * c))
                                      : static_cast<double>(p[oan + c]));
      }
      if (oe >= 0) m_ecg->push_back(le32s(p + oe));
      if (op >= 0) m_ppg->push_back(le32s(p + op));
      if (ot >= 0) m_temp->push_back(le16s(p + ot) / 512.0 + 23.0);
      m_counter->push_back(be ? be32(p + oc) : le32(p + oc));
    }
  }

 private:
  template <class T>
  static void sized(std::vector<T>& v, std::size_t n) {
    reserveLarge(v, n);
    v.resize(n);
  }
  static std::vector<double>* track(Recording& rec, const std::string& name, std::size_t n) {
    auto& v = rec.extra[name];
    reserveLarge(v, n);  // filled by push_back: no zero-fill pass
    return &v;
  }

  const NilsPodHeader& m_h;
  double m_acc_scale = 0, m_gyr_scale_dps = 0;
  Eigen::Vector3d *m_acc = nullptr, *m_gyr = nullptr, *m_mag = nullptr;
  std::vector<std::uint32_t>* m_counter = nullptr;
  std::vector<double>*m_baro = nullptr, *m_ecg = nullptr, *m_ppg = nullptr, *m_temp = nullptr;
  std::vector<double>* m_analog[3] = {nullptr, nullptr, nullptr};
};

void truncateTracks(Recording& rec, std::size_t n) {
  rec.acc_m_s2.resize(n);
  rec.gyr_rad_s.resize(n);
  rec.counter.resize(n);
  if (!rec.mag_uT.empty()) rec.mag_uT.resize(n);
  for (auto& [k, v] : rec.extra) v.resize(n);
}

std::string hex32(std::uint32_t v) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "0x%08x", v);
  return buf;
}

/// Checks the counter, fills t_s, and reports jumps (lost samples) and corrupted values.
void analyseCounter(const NilsPodHeader& h, Recording& rec, const std::string& path) {
  const std::size_t n = rec.counter.size();
  if (n == 0) return;
  const auto& c = rec.counter;
  const double fs = h.sampling_rate_hz;
  // Longest plausible gap: one hour of samples.
  const auto max_gap = static_cast<std::int64_t>(3600.0 * fs);
  auto cv = [&](std::size_t i) { return static_cast<std::int64_t>(c[i]); };
  auto confirmed = [&](std::size_t j) { return j + 1 >= n || c[j + 1] == c[j] + 1; };

  std::int64_t ref_val = cv(0);
  std::size_t ref_idx = 0;
  std::size_t start = 1;
  if (n >= 3 && c[1] != c[0] + 1 && c[2] == c[1] + 1) {
    // The first value itself is off: anchor on sample 1.
    ref_val = cv(1) - 1;
    rec.warnings.push_back(
        {WarningKind::Timing,
         path + ": counter of sample 0 (" + hex32(c[0]) +
             ") does not fit the following samples; its time is taken as one sample before sample 1",
         {path, 0, "counter"}});
  }
  const std::int64_t c0 = ref_val;
  rec.t_s.clear();
  // Times are produced strictly in sample order.
  auto setT = [&rec](std::size_t idx, double t) {
    assert(idx == rec.t_s.size());
    (void)idx;
    rec.t_s.push_back(t);
  };
  setT(0, 0.0);
  struct Jump {
    std::size_t index;
    std::int64_t lost;
    std::uint32_t from, to;
  };
  std::vector<Jump> jumps;
  std::int64_t lost_total = 0;
  std::size_t corrupted_total = 0, corrupted_runs = 0;
  std::vector<Warning> corrupt_msgs, repeat_msgs;
  std::size_t repeated_total = 0;
  std::size_t i = start;
  while (i < n) {
    const std::int64_t expected = ref_val + static_cast<std::int64_t>(i - ref_idx);
    const std::int64_t ci = cv(i);
    if (ci == expected) {
      setT(i, static_cast<double>(ci - c0) / fs);
      ref_val = ci;
      ref_idx = i;
      ++i;
      continue;
    }
    if (ci > expected && ci - expected <= max_gap && confirmed(i)) {
      jumps.push_back({i, ci - expected, c[i - 1], c[i]});
      lost_total += ci - expected;
      setT(i, static_cast<double>(ci - c0) / fs);
      ref_val = ci;
      ref_idx = i;
      ++i;
      continue;
    }
    // A repeated or out-of-order value followed by the value after the last good one: one
    // sample that takes no step of the counter (NilsPodLib keeps it; its time_counter repeats
    // there). It keeps the last good sample's time, and the sequence goes on after it.
    if (ci < expected && ci <= ref_val && (i + 1 >= n || cv(i + 1) == ref_val + 1)) {
      setT(i, static_cast<double>(ref_val - c0) / fs);
      if (repeat_msgs.size() < 10)
        repeat_msgs.push_back(
            {WarningKind::Timing,
             path + ": counter value " + std::to_string(c[i]) + " at sample " + std::to_string(i) +
                 (ci == ref_val ? " repeats the one before it" : " is out of order (after " + std::to_string(ref_val) + ")") +
                 ": one sample, kept, with the time of the sample before it (no time passes there); the counter goes on at sample " + std::to_string(i + 1),
             {path, i, "counter"}});
      ++repeated_total;
      ref_idx = i;
      ++i;
      continue;
    }
    // A run of values that do not continue the sequence: find where it resumes.
    std::size_t j = i + 1;
    for (; j < n; ++j) {
      const std::int64_t e = ref_val + static_cast<std::int64_t>(j - ref_idx);
      const std::int64_t cj = cv(j);
      if (cj >= e && cj - e <= max_gap && confirmed(j)) break;
    }
    for (std::size_t k = i; k < j; ++k)
      setT(k, static_cast<double>(ref_val + static_cast<std::int64_t>(k - ref_idx) - c0) / fs);
    ++corrupted_runs;
    corrupted_total += j - i;
    std::string vals;
    std::vector<std::uint32_t> shown;
    for (std::size_t k = i; k < j && shown.size() < 3; ++k)
      if (std::find(shown.begin(), shown.end(), c[k]) == shown.end()) shown.push_back(c[k]);
    for (auto v : shown) vals += (vals.empty() ? "" : ", ") + hex32(v);
    std::string msg =
        path + ": counter values do not continue the sequence at samples " + std::to_string(i) +
        "-" + std::to_string(j - 1) + " (" + std::to_string(j - i) + " samples, values " + vals +
        "): corrupted data; their times are interpolated and their sensor values are unreliable";
    if (j < n) {
      const std::int64_t e = ref_val + static_cast<std::int64_t>(j - ref_idx);
      const std::int64_t lost = cv(j) - e;
      msg += lost == 0 ? "; the counter resumes as expected at sample " + std::to_string(j) +
                             " (no samples lost)"
                       : "; the counter resumes at sample " + std::to_string(j) + " with " +
                             std::to_string(lost) + " samples lost";
      if (lost > 0) {
        jumps.push_back({j, lost, c[j - 1], c[j]});
        lost_total += lost;
      }
      setT(j, static_cast<double>(cv(j) - c0) / fs);
      ref_val = cv(j);
      ref_idx = j;
    } else {
      msg += "; the counter never recovers before the end of the file";
    }
    if (corrupt_msgs.size() < 10)
      corrupt_msgs.push_back({WarningKind::SamplesLost, std::move(msg), {path, i, "counter"}});
    i = j + 1;
  }
  for (auto& m : repeat_msgs) rec.warnings.push_back(std::move(m));
  if (repeated_total > repeat_msgs.size())
    rec.warnings.push_back({WarningKind::Timing,
                            path + ": " + std::to_string(repeated_total - repeat_msgs.size()) +
                                " more repeated or out-of-order counter values",
                            {path, std::nullopt, "counter"}});
  for (auto& m : corrupt_msgs) rec.warnings.push_back(std::move(m));
  if (corrupted_runs > corrupt_msgs.size())
    rec.warnings.push_back({WarningKind::SamplesLost,
                            path + ": " + std::to_string(corrupted_runs - corrupt_msgs.size()) +
                                " more runs of corrupted counter values",
                            {path, std::nullopt, "counter"}});
  const std::size_t kShown = 20;
  for (std::size_t k = 0; k < jumps.size() && k < kShown; ++k) {
    const auto& jmp = jumps[k];
    rec.warnings.push_back({WarningKind::SamplesLost,
                            path + ": counter jump " + std::to_string(jmp.from) + " -> " +
                                std::to_string(jmp.to) + ": " + std::to_string(jmp.lost) +
                                " samples lost between samples " + std::to_string(jmp.index - 1) +
                                " and " + std::to_string(jmp.index),
                            {path, jmp.index, "counter"}});
  }
  if (jumps.size() > kShown)
    rec.warnings.push_back({WarningKind::SamplesLost,
                            path + ": " + std::to_string(jumps.size() - kShown) +
                                " more counter jumps; " + std::to_string(lost_total) +
                                " samples lost in total",
                            {path, std::nullopt, "counter"}});
  nlohmann::json jj = nlohmann::json::array();
  for (const auto& jmp : jumps) jj.push_back({{"index", jmp.index}, {"lost", jmp.lost}});
  rec.metadata["counter_jumps"] = jsonText(jj);
  rec.metadata["lost_samples"] = std::to_string(lost_total);
  rec.metadata["corrupted_counter_samples"] = std::to_string(corrupted_total);
  rec.metadata["repeated_counter_samples"] = std::to_string(repeated_total);
}

/// Shortest round-trip text, '.' decimal whatever the C locale.
std::string fmtNumber(double v) {
  char buf[40];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

void fillMetadata(const NilsPodHeader& h, Recording& rec) {
  auto& m = rec.metadata;
  m["firmware"] = h.version_firmware;
  m["hardware_version"] = h.version_hardware;
  m["sensor_id"] = h.sensor_id;
  m["mac_address"] = h.mac_address;
  m["start_time_utc"] = h.start_time_utc;
  m["stop_time_utc"] = h.stop_time_utc;
  m["acc_range_g"] = fmtNumber(h.acc_range_g);
  m["gyro_range_dps"] = fmtNumber(h.gyro_range_dps);
  m["sampling_rate_hz"] = fmtNumber(h.sampling_rate_hz);
  m["enabled_sensors"] = sensorList(h);
  m["header_n_samples"] = std::to_string(h.n_samples);
  m["header_size"] = std::to_string(h.header_size);
  m["sample_size"] = std::to_string(h.sample_size);
  m["session_termination"] = h.session_termination;
  m["sync_role"] = h.sync_role;
  m["sync_distance_ms"] = fmtNumber(h.sync_distance_ms);
  if (h.sync_group >= 0) m["sync_group"] = std::to_string(h.sync_group);
  m["sync_channel"] = std::to_string(h.sync_channel);
  m["sync_address"] = h.sync_address;
  m["sync_index_start"] = std::to_string(h.sync_index_start);
  m["sync_index_stop"] = std::to_string(h.sync_index_stop);
  m["sensor_position"] = h.sensor_position;
  m["motion_interrupt_enabled"] = h.motion_interrupt_enabled ? "true" : "false";
  m["dock_mode_enabled"] = h.dock_mode_enabled ? "true" : "false";
  m["custom_meta_data"] = std::to_string(h.custom_meta_data[0]) + "," +
                          std::to_string(h.custom_meta_data[1]) + "," +
                          std::to_string(h.custom_meta_data[2]);
  if (h.offsets[kMag] >= 0) m["mag_unit"] = "a.u. (raw counts)";
  if (h.offsets[kAnalog] >= 0) m["analog_unit"] = "a.u. (raw counts)";
}

/// Everything after decoding: sample-count checks, counter, metadata.
void finish(const NilsPodHeader& h, Recording& rec, std::size_t n_complete, std::size_t trailing,
            const std::string& path) {
  rec.format = "nilspod";
  rec.source_path = path;
  rec.sensor_id = h.sensor_id;
  rec.rate_hz = h.sampling_rate_hz;
  rec.start_time_utc = h.start_time_utc;
  fillMetadata(h, rec);
  std::size_t n = n_complete;
  if (trailing > 0)
    rec.warnings.push_back({WarningKind::Truncated,
                            path + ": file ends in a partial sample (" + std::to_string(trailing) +
                                " of " + std::to_string(h.sample_size) +
                                " bytes); the partial sample is ignored",
                            {path, n}});
  if (h.n_samples == 0 && n > 0) {
    rec.warnings.push_back({WarningKind::Metadata,
                            path + ": header sample count is 0 (session not closed properly?); all " +
                                std::to_string(n) + " complete samples are kept",
                            {path, std::nullopt, "n_samples"}});
  } else if (n < h.n_samples) {
    rec.warnings.push_back({WarningKind::Truncated,
                            path + ": header says " + std::to_string(h.n_samples) +
                                " samples, the file holds " + std::to_string(n) +
                                " complete samples (" + std::to_string(h.n_samples - n) +
                                " missing)",
                            {path, n, "n_samples"}});
  } else if (const std::uint64_t body = static_cast<std::uint64_t>(n) * h.sample_size + trailing,
                                  announced = static_cast<std::uint64_t>(h.n_samples) * h.sample_size;
             (body > announced ? body - announced : announced - body) > 2048u / h.sample_size) {
    // NilsPodLib reads every complete sample when the data differ from the header's count by
    // more than 2048 // sample_size bytes (nilspodlib/utils.py, read_binary_uint8: a
    // CorruptedPackageWarning), so does this reader.
    rec.warnings.push_back({WarningKind::Metadata,
                            path + ": header says " + std::to_string(h.n_samples) +
                                " samples, the file holds " + std::to_string(n) +
                                " complete samples; too far apart for unsent flash pages, so all " +
                                std::to_string(n) + " are kept (as NilsPodLib reads them)",
                            {path, std::min<std::size_t>(n, h.n_samples), "n_samples"}});
  } else if (n > h.n_samples) {
    // Within that margin NilsPodLib keeps the header's count (the rest of the last flash page
    // is not part of the recording); the samples left out are named.
    const std::size_t k = h.n_samples;
    std::size_t continuing = 0;
    while (k + continuing < n && rec.counter[k + continuing] == rec.counter[k + continuing - 1] + 1) ++continuing;
    std::string what = continuing == n - k ? "they continue the counter"
                       : continuing == 0   ? "they do not continue the counter (" +
                                                 std::to_string(rec.counter[k - 1]) + " -> " +
                                                 std::to_string(rec.counter[k]) + ")"
                                           : "the first " + std::to_string(continuing) + " continue the counter";
    rec.warnings.push_back({WarningKind::Metadata,
                            path + ": header says " + std::to_string(k) + " samples, the file holds " +
                                std::to_string(n) + "; the " + std::to_string(n - k) + " samples after sample " +
                                std::to_string(k - 1) + " are left out, as NilsPodLib leaves them (" + what + ")",
                            {path, k, "n_samples"}});
    n = k;
    truncateTracks(rec, n);
  }
  if (h.offsets[kGyro] < 0)
    rec.warnings.push_back({WarningKind::NonFinite,
                            path + ": gyroscope not enabled in this recording (gyr is NaN)",
                            {path, std::nullopt, "gyr"}});
  if (h.offsets[kAcc] < 0)
    rec.warnings.push_back({WarningKind::NonFinite,
                            path + ": accelerometer not enabled in this recording (acc is NaN)",
                            {path, std::nullopt, "acc"}});
  analyseCounter(h, rec, path);
  if (n > 0) {
    const double midnight = std::floor(h.utc_start / 86400.0) * 86400.0;
    const double first = midnight + rec.counter[0] / h.sampling_rate_hz;
    rec.metadata["first_sample_time"] = isoUtc(first, true);
    rec.first_sample_unix_s = first;  // places a step log on the recording (step_log_alignment.hpp)
  }
}

Result<NilsPodHeader> checkedHeader(std::span<const std::uint8_t> bytes, const std::string& path) {
  auto h = decodeHeader(bytes, path);
  if (!h) return h;
  // A rate code that is no NilsPod rate is a Rate error, any other inconsistency Format.
  if (!validRateCode(h->rate_code)) return fail(ErrorKind::Rate, rateProblem(*h, path), {path, {}, "rate_code"});
  if (std::string p = headerProblem(*h, path, false); !p.empty()) return fail(ErrorKind::Format, p, {path});
  return h;
}

struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};

Result<void> needSamples(const NilsPodHeader& h, std::size_t n, std::uint64_t body,
                         const std::string& path) {
  if (n > 0) return {};
  return fail(path + ": no complete sample after the " + std::to_string(h.header_size) +
              "-byte header (" + std::to_string(body) + " bytes of " +
              std::to_string(h.sample_size) + "-byte samples; header says " +
              std::to_string(h.n_samples) + " samples): truncated file");
}

}  // namespace

Result<NilsPodHeader> readNilsPodHeader(std::span<const std::uint8_t> bytes,
                                        const std::string& path) {
  auto h = checkedHeader(bytes, path);
  if (!h) return std::unexpected(contentErrorOf(h.error(), path));
  return h;
}

std::string nilsPodImplausibility(std::span<const std::uint8_t> first_bytes) {
  auto h = decodeHeader(first_bytes, "header");
  if (!h) return h.error().message.substr(8);
  std::string p = headerProblem(*h, "header", true);
  return p.empty() ? p : p.substr(8);
}

namespace {
Result<Recording> readBufferUntyped(std::span<const std::uint8_t> bytes, const std::string& path) {
  auto h = checkedHeader(bytes, path);
  if (!h) return std::unexpected(h.error());
  const std::size_t body = bytes.size() - h->header_size;
  const std::size_t n = body / h->sample_size, trailing = body % h->sample_size;
  if (auto ok = needSamples(*h, n, body, path); !ok) return std::unexpected(ok.error());
  Recording rec;
  SampleDecoder dec(*h, rec, n);
  dec.decode(bytes.data() + h->header_size, n, 0);
  finish(*h, rec, n, trailing, path);
  return rec;
}

Result<Recording> readFileUntyped(const std::string& path, const ProgressFn& progress) {
  auto size = fileSize(path);
  if (!size) return std::unexpected(size.error());
  if (auto dense = checkNotSparse(path, *size); !dense) return std::unexpected(dense.error());
  std::unique_ptr<std::FILE, FileCloser> f(std::fopen(path.c_str(), "rb"));
  if (!f)
    return fail(ErrorKind::Io, path + ": cannot open (" + std::string(std::strerror(errno)) + ")",
                {path});
  std::uint8_t head[64];
  const std::size_t got = std::fread(head, 1, sizeof head, f.get());
  auto h = checkedHeader({head, got}, path);
  if (!h) return std::unexpected(h.error());
  const std::uint64_t body = *size - h->header_size;
  const std::size_t ss = h->sample_size;
  const auto n = static_cast<std::size_t>(body / ss);
  const auto trailing = static_cast<std::size_t>(body % ss);
  if (auto ok = needSamples(*h, n, body, path); !ok) return std::unexpected(ok.error());
  Recording rec;
  SampleDecoder dec(*h, rec, n);
  // Stream the samples in blocks of about 1 MiB.
  const std::size_t per_block = std::max<std::size_t>(1, (1u << 20) / ss);
  std::vector<std::uint8_t> block(per_block * ss);
  if (std::fseek(f.get(), h->header_size, SEEK_SET) != 0)
    return fail(path + ": cannot seek past the header");
  std::size_t done = 0;
  if (progress && !progress(0.0)) return fail(ErrorKind::Cancelled, std::string(kCancelledMessage));
  while (done < n) {
    const std::size_t want = std::min(per_block, n - done);
    const std::size_t read = std::fread(block.data(), 1, want * ss, f.get());
    if (read != want * ss)
      return fail(ErrorKind::Io,
                  path + ": read error at sample " + std::to_string(done + read / ss) +
                      " (file changed while reading?)",
                  {path, done + read / ss});
    dec.decode(block.data(), want, done);
    done += want;
    // The last block's 1.0 comes after finish().
    if (progress && done < n &&
        !progress(static_cast<double>(done) / static_cast<double>(n)))
      return fail(ErrorKind::Cancelled, std::string(kCancelledMessage));
  }
  finish(*h, rec, n, trailing, path);
  if (progress && !progress(1.0)) return fail(ErrorKind::Cancelled, std::string(kCancelledMessage));
  return rec;
}
}  // namespace

// The readers' errors carry their kind (Io, Rate, Cancelled; what else is wrong with the
// content is Format) and name the file, as loadRecording's do.
Result<Recording> readNilsPodBuffer(std::span<const std::uint8_t> bytes, const std::string& path) {
  auto rec = readBufferUntyped(bytes, path);
  if (!rec) return std::unexpected(contentErrorOf(rec.error(), path));
  return rec;
}

Result<Recording> readNilsPod(const std::string& path, const ProgressFn& progress) {
  auto rec = readFileUntyped(path, progress);
  if (!rec) return std::unexpected(contentErrorOf(rec.error(), path));
  return rec;
}

}  // namespace gimballab::core::io
