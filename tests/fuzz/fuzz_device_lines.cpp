// libFuzzer target: the device line decoder must take any bytes without crashing, keep every
// track the same length and time never running backwards, count every malformed line it
// reports, and give the same samples and counts however the bytes are split into pieces.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string_view>
#include <vector>

#include "core/io/device_lines.hpp"

namespace {

using gimballab::core::Recording;
using gimballab::core::io::DeviceLineDecoder;
using gimballab::core::io::DeviceProfile;
using gimballab::core::io::MalformedLine;

struct Outcome {
  std::vector<double> t_s;
  std::vector<double> values;  // acc and gyr, x y z each
  std::vector<std::int64_t> malformed_lines;
};

void check(bool ok) {
  if (!ok) std::abort();
}

void collect(const Recording& c, Outcome& out) {
  check(c.checkConsistent().empty());
  check(c.units.isSi() && c.format == "device");
  for (std::size_t i = 0; i < c.n(); ++i) {
    out.t_s.push_back(c.t_s[i]);
    for (int k = 0; k < 3; ++k) out.values.push_back(c.acc_m_s2[i][k]);
    for (int k = 0; k < 3; ++k) out.values.push_back(c.gyr_rad_s[i][k]);
  }
}

void collectMalformed(DeviceLineDecoder& d, Outcome& out) {
  for (const MalformedLine& m : d.takeMalformed()) {
    check(m.line_no >= 1 && m.text.size() <= DeviceLineDecoder::kMaxLine && !m.reason.empty());
    check(out.malformed_lines.empty() || m.line_no > out.malformed_lines.back());
    out.malformed_lines.push_back(m.line_no);
  }
}

void checkDecoder(const DeviceLineDecoder& d, const Outcome& o) {
  check(d.sampleCount() == static_cast<std::int64_t>(o.t_s.size()));
  check(d.malformedCount() == static_cast<std::int64_t>(o.malformed_lines.size()));
  check(std::is_sorted(o.t_s.begin(), o.t_s.end()));
  const double rate = d.measuredRate_hz();
  check(rate >= 0.0 && !std::isnan(rate));
  check(d.droppedSamples() >= 0 && d.gapCount() >= 0 && d.restarts() >= 0);
}

/// Samples with the same bits (NaN never occurs: values are finite numbers times a scale,
/// and an infinite time minus an infinite one cannot arise from finite time stamps).
bool same(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](double x, double y) {
           return x == y || (std::isnan(x) && std::isnan(y));
         });
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  // The first byte picks the profile and how the rest is cut into pieces.
  const std::uint8_t mode = data[0];
  static constexpr std::size_t kPieces[8] = {1, 2, 3, 7, 64, 255, 257, 4096};
  static constexpr double kRates[4] = {100.0, 102.4, 1.0, 1000.0};
  const std::size_t piece = kPieces[mode & 7];
  // Every piece costs a chunk: at most 512 pieces keep the runs fast.
  const std::size_t len = std::min(size - 1, piece * 512);
  const std::string_view bytes(reinterpret_cast<const char*>(data + 1), len);
  const bool datagrams = (mode & 8) != 0;  // flushPartial after every piece, as UDP does
  DeviceProfile p;
  if (mode & 16) {
    p.acc_unit = "m/s^2";
    p.gyr_unit = "rad/s";
  }
  p.acc_scale = 1.0 / 2048.0;
  p.gyr_scale = 1.0 / 16.4;
  p.rate_hz = kRates[(mode >> 5) & 3];
  if (!p.validate().empty()) std::abort();

  // All at once.
  DeviceLineDecoder whole(p);
  Outcome ref;
  collect(whole.feed(bytes), ref);
  collectMalformed(whole, ref);
  checkDecoder(whole, ref);

  // In pieces.
  DeviceLineDecoder cut(p);
  Outcome got;
  for (std::size_t at = 0; at < bytes.size(); at += piece) {
    collect(cut.feed(bytes.substr(at, piece)), got);
    if (datagrams) collect(cut.flushPartial(), got);
    collectMalformed(cut, got);
  }
  checkDecoder(cut, got);
  if (!datagrams) {
    check(same(got.t_s, ref.t_s) && same(got.values, ref.values));
    check(got.malformed_lines == ref.malformed_lines);
    check(cut.restarts() == whole.restarts() && cut.droppedSamples() == whole.droppedSamples());
  }
  // The end of the stream ends its last line.
  Outcome tail;
  collect(whole.flushPartial(), tail);
  collectMalformed(whole, tail);
  check(tail.t_s.size() <= 1 && tail.malformed_lines.size() <= 1);
  return 0;
}
