#include "core/io/io_bench.hpp"

#include <chrono>
#include <cmath>
#include <cstring>

#include "core/io/nilspod_reader.hpp"
#include "core/io/recording_csv.hpp"

namespace gimballab::core::io {

namespace {
void put32le(std::uint8_t* p, std::uint32_t v) { std::memcpy(p, &v, 4); }
void put16le(std::uint8_t* p, std::uint16_t v) { std::memcpy(p, &v, 2); }
}  // namespace

std::int32_t syntheticNilsPodRaw(std::size_t i, int channel, bool unsigned_byte) {
  const auto v =
      static_cast<std::int32_t>((i * 37 + static_cast<std::size_t>(channel) * 101) % 4001) - 2000;
  if (unsigned_byte) return (v + 2000) % 256;
  return v;
}

std::vector<std::uint8_t> makeSyntheticNilsPod(const SyntheticNilsPodSpec& s) {
  const bool v11 = s.firmware_major == 0 && s.firmware_minor == 11;
  const bool v12 = s.firmware_major == 0 && (s.firmware_minor == 12 || s.firmware_minor == 13);
  const int analog_bytes =
      s.analog_bytes ? s.analog_bytes : (s.firmware_major == 0 && s.firmware_minor < 18 ? 1 : 2);
  // Sample layout in block order gyro, acc, mag, baro, analog, ecg, ppg, temperature.
  static const std::uint8_t kBits[] = {0x02, 0x01, 0x04, 0x08, 0x10, 0x20, 0x40, 0x80};
  int sample_size = 4;
  for (int b = 0; b < 8; ++b) {
    if (!(s.enabled_bits & kBits[b])) continue;
    static const int kSize[] = {6, 6, 6, 2, 0, 4, 4, 2};
    sample_size += b == 4 ? 3 * analog_bytes : kSize[b];
  }
  const std::size_t hs = v11 ? 49 : 52;
  std::vector<std::uint8_t> out(hs + s.n_samples * static_cast<std::size_t>(sample_size), 0);
  std::uint8_t* h = out.data();
  h[0] = static_cast<std::uint8_t>(hs);
  h[1] = static_cast<std::uint8_t>(sample_size);
  std::size_t base = 8;
  if (v11) {
    std::uint8_t f = 0;
    if (s.enabled_bits & 0x02) f |= 0x01;
    if (s.enabled_bits & 0x10) f |= 0x02;
    if (s.enabled_bits & 0x08) f |= 0x04;
    if (s.enabled_bits & 0x80) f |= 0x08;
    h[2] = f;
    h[3] = static_cast<std::uint8_t>((s.rate_code & 0x0F) | 0x20);
    h[4] = 2;  // master
    h[5] = 3;
    h[6] = 1;
    base = 7;
  } else if (v12) {
    h[2] = s.enabled_bits;
    h[3] = s.rate_code;
    h[4] = 0x20;
    h[5] = 2;
    h[6] = 3;
    h[7] = 1;
  } else {
    h[2] = s.enabled_bits;
    h[4] = s.rate_code;
    h[5] = 0x20;
    h[6] = 2;
    h[7] = 3;
  }
  h[base] = s.acc_range_g;
  h[base + 1] = s.gyro_range_code;
  h[base + 3] = 0x80;
  put32le(h + base + 7, 1610206104u);
  put32le(h + base + 11, 1610206111u);
  put32le(h + base + 15,
          static_cast<std::uint32_t>(s.header_n_samples ? s.header_n_samples : s.n_samples));
  const std::uint8_t mac[6] = {0x13, 0x6f, 0x04, 0x51, 0x88, 0x6a};
  std::memcpy(h + base + 27, mac, 6);
  h[base + 38] = 27;
  if (!v11) {
    h[47] = 2;
    h[48] = 2;
  }
  h[hs - 3] = static_cast<std::uint8_t>(s.firmware_major);
  h[hs - 2] = static_cast<std::uint8_t>(s.firmware_minor);
  h[hs - 1] = static_cast<std::uint8_t>(s.firmware_patch);
  for (std::size_t i = 0; i < s.n_samples; ++i) {
    std::uint8_t* p = out.data() + hs + i * static_cast<std::size_t>(sample_size);
    int ch = 0;
    for (int b = 0; b < 8; ++b) {
      if (!(s.enabled_bits & kBits[b])) continue;
      const int comps = (b <= 2 || b == 4) ? 3 : 1;
      for (int k = 0; k < comps; ++k, ++ch) {
        if (b == 4 && analog_bytes == 1) {
          *p++ = static_cast<std::uint8_t>(syntheticNilsPodRaw(i, ch, true));
        } else if (b == 5 || b == 6) {
          put32le(p, static_cast<std::uint32_t>(syntheticNilsPodRaw(i, ch) * 1000));
          p += 4;
        } else if (b == 4) {
          put16le(p, static_cast<std::uint16_t>(syntheticNilsPodRaw(i, ch) + 2000));
          p += 2;
        } else {
          put16le(
              p, static_cast<std::uint16_t>(static_cast<std::int16_t>(syntheticNilsPodRaw(i, ch))));
          p += 2;
        }
      }
    }
    const std::uint32_t c = s.counter_start + static_cast<std::uint32_t>(i);
    if (v11) {
      p[0] = static_cast<std::uint8_t>(c >> 24);
      p[1] = static_cast<std::uint8_t>(c >> 16);
      p[2] = static_cast<std::uint8_t>(c >> 8);
      p[3] = static_cast<std::uint8_t>(c);
    } else {
      put32le(p, c);
    }
  }
  return out;
}

nlohmann::json measureParserSpeed() {
  using Clock = std::chrono::steady_clock;
  auto seconds = [](Clock::time_point a, Clock::time_point b) {
    return std::chrono::duration<double>(b - a).count();
  };
  nlohmann::json out;
  {
    SyntheticNilsPodSpec spec;
    spec.n_samples = 1'500'000;  // 24 MB of 16-byte samples
    const auto buf = makeSyntheticNilsPod(spec);
    double best = 1e30;
    for (int run = 0; run < 3; ++run) {
      const auto t0 = Clock::now();
      auto rec = readNilsPodBuffer(buf, "synthetic.bin");
      const auto t1 = Clock::now();
      if (!rec || rec->n() != spec.n_samples)
        return {{"error", "synthetic NilsPod buffer did not parse"}};
      best = std::min(best, seconds(t0, t1));
    }
    out["nilspod"] = {{"mb_per_s", static_cast<double>(buf.size()) / 1e6 / best},
                      {"bytes", buf.size()}};
  }
  {
    Recording rec;
    const std::size_t n = 200'000;
    rec.rate_hz = 204.8;
    rec.t_s.resize(n);
    rec.acc_m_s2.resize(n);
    rec.gyr_rad_s.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      const double x = static_cast<double>(i);
      rec.t_s[i] = x / rec.rate_hz;
      rec.acc_m_s2[i] =
          Eigen::Vector3d(std::sin(x * 1e-3), 9.81 * std::cos(x * 1e-4), 0.1 * std::sin(x));
      rec.gyr_rad_s[i] =
          Eigen::Vector3d(0.01 * std::cos(x * 1e-2), -0.5 * std::sin(x * 3e-3), 1e-3 * x / 1e5);
    }
    const std::string text = formatRecordingCsv(rec);
    double best = 1e30;
    for (int run = 0; run < 3; ++run) {
      const auto t0 = Clock::now();
      auto back = readRecordingCsvBuffer(text, {}, "synthetic.csv");
      const auto t1 = Clock::now();
      if (!back || back->n() != n) return {{"error", "synthetic CSV did not parse"}};
      best = std::min(best, seconds(t0, t1));
    }
    out["csv"] = {{"mb_per_s", static_cast<double>(text.size()) / 1e6 / best},
                  {"bytes", text.size()}};
  }
  return out;
}

}  // namespace gimballab::core::io
