#include "core/evaluation/static_sections.hpp"

#include "core/sample_timing.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "core/math/moving_mean.hpp"
#include "core/math/stillness.hpp"

namespace gimballab::core::evaluation {

const char* sectionMethodName(SectionMethod m) {
  return m == SectionMethod::Thesis ? "thesis" : "rest";
}

Result<SectionMethod> sectionMethodFromName(const std::string& name) {
  if (name == "thesis") return SectionMethod::Thesis;
  if (name == "rest") return SectionMethod::Rest;
  return fail("section method '" + name + "': expected thesis or rest");
}

std::vector<std::string> ThesisSectionParams::validate() const {
  std::vector<std::string> p;
  if (!(min_peak_distance_s > 0.0) || !std::isfinite(min_peak_distance_s))
    p.push_back("min_peak_distance_s must be a positive number of seconds");
  if (!(smooth_s >= 0.0) || !std::isfinite(smooth_s)) p.push_back("smooth_s must be >= 0 s");
  if (!(noise_factor >= 0.0) || !std::isfinite(noise_factor))
    p.push_back("noise_factor must be >= 0");
  if (!(min_height >= 0.0) || !std::isfinite(min_height)) p.push_back("min_height must be >= 0");
  return p;
}

std::vector<std::string> RestSectionParams::validate() const {
  std::vector<std::string> p;
  if (!(window_s > 0.0) || !std::isfinite(window_s)) p.push_back("window_s must be > 0 s");
  if (!(gyr_threshold_rad_s > 0.0) || !std::isfinite(gyr_threshold_rad_s))
    p.push_back("gyr_threshold_rad_s must be > 0 rad/s");
  if (!(acc_threshold_m_s2 > 0.0) || !std::isfinite(acc_threshold_m_s2))
    p.push_back("acc_threshold_m_s2 must be > 0 m/s^2");
  if (!(min_duration_s >= 0.0) || !std::isfinite(min_duration_s))
    p.push_back("min_duration_s must be >= 0 s");
  if (!(trim_s >= 0.0) || !std::isfinite(trim_s)) p.push_back("trim_s must be >= 0 s");
  return p;
}

namespace {

/// Median of x[a, b) (copy; b > a).
double medianOf(const std::vector<double>& x, std::size_t a, std::size_t b,
                std::vector<double>& scratch) {
  scratch.assign(x.begin() + static_cast<std::ptrdiff_t>(a),
                 x.begin() + static_cast<std::ptrdiff_t>(b));
  const auto mid = scratch.begin() + static_cast<std::ptrdiff_t>(scratch.size() / 2);
  std::nth_element(scratch.begin(), mid, scratch.end());
  return *mid;
}

}  // namespace

ThesisSectionDetection detectSectionsThesis(std::span<const Quat> q_ES, double rate_hz,
                                            const ThesisSectionParams& params,
                                            int protocol_margin) {
  ThesisSectionDetection out;
  const std::size_t n = q_ES.size();
  const int margin_i =
      params.margin_samples >= 0 ? params.margin_samples : std::max(0, protocol_margin);
  out.margin_samples = static_cast<std::size_t>(margin_i);
  if (n < 2 || !(rate_hz > 0.0)) return out;

  // Eq. 3.1: d[k] = w[k] - w[k-1]. The signed differences are averaged over smooth_s (which
  // equals the difference of w across the window divided by its length: the chatter cancels,
  // a rotation does not); |.| afterwards because rotations move w either way.
  std::vector<double> d(n, 0.0);
  for (std::size_t k = 1; k < n; ++k) {
    const double v = q_ES[k].w() - q_ES[k - 1].w();
    d[k] = std::isfinite(v) ? v : 0.0;
  }
  d[0] = d[1];
  // A centred window of smooth_len samples (for an even length one more before than after).
  const auto smooth_len = static_cast<std::size_t>(std::llround(params.smooth_s * rate_hz));
  std::vector<double> s =
      smooth_len <= 1 ? d : math::movingMean(d, smooth_len / 2, smooth_len - smooth_len / 2 - 1);
  for (double& v : s) v = std::abs(v);

  // Local maxima (plateaus: first sample of the plateau).
  std::vector<std::size_t> cand;
  for (std::size_t k = 1; k + 1 < n; ++k)
    if (s[k] > s[k - 1] && s[k] >= s[k + 1] && s[k] > params.min_height) cand.push_back(k);

  // Distance rule as scipy's find_peaks(distance=...): highest first, drop neighbours.
  const auto dist = static_cast<std::size_t>(std::llround(params.min_peak_distance_s * rate_hz));
  std::vector<std::size_t> order(cand.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return s[cand[a]] > s[cand[b]]; });
  std::vector<std::size_t> kept;
  std::vector<char> taken(n, 0);
  for (std::size_t oi : order) {
    const std::size_t p = cand[oi];
    const std::size_t a = p >= dist ? p - dist + 1 : 0;
    const std::size_t b = std::min(n, p + dist);
    bool near = false;
    for (std::size_t k : kept)
      if (k >= a && k < b) {
        near = true;
        break;
      }
    if (near) continue;
    kept.push_back(p);
  }
  std::sort(kept.begin(), kept.end());

  // Height over the local baseline in units of its spread: the hold around a rotation is mostly
  // still, so median and MAD of the window describe the still samples.
  std::vector<double> scratch;
  for (std::size_t p : kept) {
    const std::size_t a = p >= dist ? p - dist : 0;
    const std::size_t b = std::min(n, p + dist + 1);
    const double base = medianOf(s, a, b, scratch);
    for (double& v : scratch) v = std::abs(v - base);
    const auto mid = scratch.begin() + static_cast<std::ptrdiff_t>(scratch.size() / 2);
    std::nth_element(scratch.begin(), mid, scratch.end());
    const double mad = *mid;
    if (s[p] > base + params.noise_factor * mad) out.peaks.push_back(p);
  }

  // Static sections between the peaks (and the recording ends), minus the margins.
  std::vector<std::size_t> bounds;
  bounds.push_back(0);
  for (std::size_t p : out.peaks) bounds.push_back(p);
  bounds.push_back(n);
  for (std::size_t i = 0; i + 1 < bounds.size(); ++i) {
    const std::size_t a = bounds[i] + out.margin_samples;
    const std::size_t b =
        bounds[i + 1] >= out.margin_samples ? bounds[i + 1] - out.margin_samples : 0;
    if (b > a)
      out.sections.push_back({a, b});
    else
      ++out.n_dropped_short;
  }
  return out;
}

std::vector<SampleRange> detectRestSections(const Recording& rec, const RestSectionParams& params) {
  std::vector<SampleRange> out;
  const std::size_t n = std::min(rec.acc_m_s2.size(), rec.gyr_rad_s.size());
  double fs = rec.rate_hz;
  if (!(fs > 0.0) && rec.duration_s() > 0.0)
    fs = static_cast<double>(rec.n() - 1) / rec.duration_s();
  if (n == 0 || !(fs > 0.0)) return out;
  const auto win =
      std::max<std::size_t>(2, static_cast<std::size_t>(std::llround(params.window_s * fs)));

  // The window [k - win + 1, k] decides for its centre c = k - win / 2, so c looks
  // win - 1 - win / 2 samples back and win / 2 ahead; only full windows count.
  const std::size_t before = win - 1 - win / 2, after = win / 2;
  const std::span<const Vec3> acc(rec.acc_m_s2.data(), n), gyr(rec.gyr_rad_s.data(), n);
  const std::vector<math::WindowStillness> w =
      math::slidingStillness(acc, math::gyroNorms(gyr), before, after);
  const math::StillnessLimits limits{params.gyr_threshold_rad_s, params.acc_threshold_m_s2};
  std::vector<char> still(n, 0);
  for (std::size_t c = before; c + after < n; ++c) still[c] = limits.still(w[c]) ? 1 : 0;
  // Extend to the recording ends where the first / last full window was still.
  if (n >= win) {
    if (still[win - 1 - win / 2])
      for (std::size_t k = 0; k < win - 1 - win / 2; ++k) still[k] = 1;
    if (still[n - 1 - win / 2])
      for (std::size_t k = n - win / 2; k < n; ++k) still[k] = 1;
  }

  const auto min_len = static_cast<std::size_t>(std::llround(params.min_duration_s * fs));
  const auto trim = static_cast<std::size_t>(std::llround(params.trim_s * fs));
  // With gaps or irregular steps in the time stamps, the minimum duration and the trims are
  // measured on them (a still run of n samples at 1 / fs each otherwise).
  const std::vector<double> steps = rec.t_s.size() == n ? sampleSteps(rec) : std::vector<double>{};
  std::size_t k = 0;
  while (k < n) {
    if (!still[k]) {
      ++k;
      continue;
    }
    std::size_t e = k;
    while (e < n && still[e]) ++e;
    if (steps.empty()) {
      if (e - k >= min_len && e - k > 2 * trim) out.push_back({k + trim, e - trim});
    } else {
      // Time covered by samples [k, e): each sample's own step (the first one nominal).
      double span = 1.0 / fs;
      for (std::size_t j = k + 1; j < e; ++j) span += steps[j];
      std::size_t a = k, b = e;
      for (double cut = 0.0; a < e && cut + 0.5 / fs < params.trim_s; ++a) cut += a + 1 < e ? steps[a + 1] : 1.0 / fs;
      for (double cut = 0.0; b > a && cut + 0.5 / fs < params.trim_s; --b) cut += steps[b - 1];
      if (span + 0.5 / fs >= params.min_duration_s && b > a) out.push_back({a, b});
    }
    k = e;
  }
  return out;
}

Result<void> checkSectionCount(const std::vector<SampleRange>& found,
                               const protocols::Protocol& protocol, SectionMethod method,
                               const std::string& where) {
  const std::size_t expected = protocol.staticSteps().size();
  if (found.size() == expected) return {};
  return fail(where + ": found " + std::to_string(found.size()) + " static sections (" +
              sectionMethodName(method) + " method), protocol '" + protocol.name + "' expects " +
              std::to_string(expected) +
              " static steps; is it the right protocol for this recording?");
}

}  // namespace gimballab::core::evaluation
