#include "core/calibration/auto_sections.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <sstream>

#include "core/math/moving_mean.hpp"
#include "core/math/rotation.hpp"
#include "core/math/stillness.hpp"

namespace gimballab::core::calibration {

namespace {

std::string fmt(double v, int precision = 1) {
  std::ostringstream os;
  os.setf(std::ios::fixed);
  os.precision(precision);
  os << v;
  return os.str();
}

std::string rangeText(const SampleRange& r) {
  return "samples " + std::to_string(r.start) + "-" + std::to_string(r.end);
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

/// Otsu's threshold of a sample set (maximises the between-class variance of a histogram).
double otsu(const std::vector<double>& x) {
  const auto [lo_it, hi_it] = std::minmax_element(x.begin(), x.end());
  const double lo = *lo_it, hi = *hi_it;
  if (!(hi > lo)) return hi;
  constexpr int kBins = 256;
  std::array<double, kBins> hist{};
  for (double v : x) {
    const int b = std::min(kBins - 1, static_cast<int>((v - lo) / (hi - lo) * kBins));
    hist[static_cast<std::size_t>(b)] += 1.0;
  }
  const double total = static_cast<double>(x.size());
  double sum_all = 0.0;
  for (int b = 0; b < kBins; ++b) sum_all += b * hist[static_cast<std::size_t>(b)];
  double w0 = 0.0, sum0 = 0.0, best = -1.0;
  int best_b = 0;
  for (int b = 0; b < kBins; ++b) {
    w0 += hist[static_cast<std::size_t>(b)];
    sum0 += b * hist[static_cast<std::size_t>(b)];
    const double w1 = total - w0;
    if (w0 == 0.0 || w1 == 0.0) continue;
    const double m0 = sum0 / w0, m1 = (sum_all - sum0) / w1;
    const double between = w0 * w1 * (m0 - m1) * (m0 - m1);
    if (between > best) {
      best = between;
      best_b = b;
    }
  }
  return lo + (best_b + 1.0) * (hi - lo) / kBins;
}

}  // namespace

std::vector<std::string> AutoSectionParams::validate() const {
  std::vector<std::string> p;
  if (!(rate_hz >= 0.0)) p.push_back("rate_hz must be >= 0");
  if (!(window_s > 0.0)) p.push_back("window_s must be > 0");
  if (!(min_rest_s > 0.0)) p.push_back("min_rest_s must be > 0");
  if (!(rest_margin_s >= 0.0) || !(rotation_margin_s >= 0.0)) p.push_back("margins must be >= 0");
  if (!(acc_std_limit > 0.0)) p.push_back("acc_std_limit must be > 0");
  if (!(max_tilt_deg > 0.0 && max_tilt_deg < 45.0)) p.push_back("max_tilt_deg must be in (0, 45)");
  if (!(min_axis_dominance > 0.5 && min_axis_dominance <= 1.0))
    p.push_back("min_axis_dominance must be in (0.5, 1]");
  if (!(expected_turn_deg > 0.0))
    p.push_back("expected_turn_deg must be > 0 (either sense is accepted)");
  if (!(turn_tolerance > 0.0 && turn_tolerance < 1.0))
    p.push_back("turn_tolerance must be in (0, 1)");
  return p;
}

Result<AutoSectionResult> segmentRestMotion(const Recording& rec, const AutoSectionParams& params) {
  if (const auto p = params.validate(); !p.empty())
    return fail("automatic sectioning: " + p.front());
  if (const auto bad = rec.checkConsistent(); !bad.empty())
    return fail("automatic sectioning: recording: " + bad);
  const double fs = params.rate_hz > 0.0 ? params.rate_hz : rec.rate_hz;
  if (!(fs > 0.0))
    return fail("automatic sectioning: the sampling rate is unknown; give it explicitly");
  const std::size_t n = rec.n();
  const auto samples = [&](double s) { return static_cast<std::size_t>(std::llround(s * fs)); };
  const std::string what =
      "automatic sectioning" + (rec.source_path.empty() ? std::string() : " of " + rec.source_path);
  if (n < 2 * std::max<std::size_t>(1, samples(params.min_rest_s)))
    return fail(what + ": recording too short (" + std::to_string(n) +
                " samples) for a Ferraris session");

  for (std::size_t i = 0; i < n; ++i)
    if (!rec.acc_m_s2[i].allFinite() || !rec.gyr_rad_s[i].allFinite())
      return fail(what + ": sample " + std::to_string(i) +
                  " has a non-finite acc or gyr value (sensor not enabled or corrupt data)");
  AutoSectionResult out;
  // Gyro in deg/s when the unit is known, else raw.
  const bool gyr_si = rec.units.gyr == "rad/s";
  const bool gyr_known = gyr_si || rec.units.gyr == "deg/s";
  const double gf = gyr_si ? math::kDegPerRad : 1.0;
  std::vector<Eigen::Vector3d> g(n);
  for (std::size_t i = 0; i < n; ++i) g[i] = rec.gyr_rad_s[i] * gf;

  // Acc in units of the data's own gravity (median |acc|), so raw LSB data work too.
  std::vector<double> norms(n);
  for (std::size_t i = 0; i < n; ++i) norms[i] = rec.acc_m_s2[i].norm();
  const double acc_scale = median(norms);
  if (!(acc_scale > 0.0) || !std::isfinite(acc_scale))
    return fail("automatic sectioning: acc is zero or not finite");
  // The stillness measure of core/math/stillness.hpp over a centred window of 2h + 1 samples:
  // first for the acc STD (its gyro part is measured again below, with the bias removed).
  const std::size_t h = std::max<std::size_t>(1, samples(params.window_s) / 2);
  std::vector<Eigen::Vector3d> acc_g(n);
  for (std::size_t i = 0; i < n; ++i) acc_g[i] = rec.acc_m_s2[i] / acc_scale;
  std::vector<double> acc_std(n);
  {
    const auto w = math::slidingStillness(acc_g, math::gyroNorms(g), h, h);
    for (std::size_t i = 0; i < n; ++i) acc_std[i] = w[i].acc_std;
  }
  std::vector<bool> acc_quiet(n);
  for (std::size_t i = 0; i < n; ++i) acc_quiet[i] = acc_std[i] < params.acc_std_limit;

  // Gyro activity: the same windowed mean of |gyr - bias|, bias first from the acc-quiet
  // samples.
  const auto activity = [&](const Eigen::Vector3d& bias) {
    return math::movingMean(math::gyroNorms(g, bias), h, h);
  };
  Eigen::Vector3d bias;
  {
    std::array<std::vector<double>, 3> comp;
    for (std::size_t i = 0; i < n; ++i)
      if (acc_quiet[i])
        for (int c = 0; c < 3; ++c) comp[static_cast<std::size_t>(c)].push_back(g[i](c));
    if (comp[0].empty())
      for (std::size_t i = 0; i < n; ++i)
        for (int c = 0; c < 3; ++c) comp[static_cast<std::size_t>(c)].push_back(g[i](c));
    for (int c = 0; c < 3; ++c) bias(c) = median(comp[static_cast<std::size_t>(c)]);
  }
  std::vector<bool> rest(n);
  std::vector<double> act;
  double threshold = 0.0;
  for (int pass = 0; pass < 2; ++pass) {
    act = activity(bias);
    const double floor = 1e-9 * (*std::max_element(act.begin(), act.end()) + 1e-300);
    std::vector<double> logs(n);
    for (std::size_t i = 0; i < n; ++i) logs[i] = std::log(act[i] + floor);
    threshold = std::exp(otsu(logs));
    if (gyr_known)
      threshold = std::clamp(threshold, 1.0, 10.0);  // deg/s: rest noise ~0.1, turns ~50
    const math::StillnessLimits limits{threshold, params.acc_std_limit};
    for (std::size_t i = 0; i < n; ++i) rest[i] = limits.still({act[i], acc_std[i], {}});
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    std::size_t cnt = 0;
    for (std::size_t i = 0; i < n; ++i)
      if (rest[i]) {
        sum += g[i];
        ++cnt;
      }
    if (cnt == 0) break;
    bias = sum / static_cast<double>(cnt);
  }
  out.gyr_bias = bias / gf;
  out.gyr_threshold = threshold / gf;

  // Cuts: an abrupt, lasting change of the acc direction between two samples (> 30 deg in one
  // sample, far beyond any real turn) while the gyro is quiet marks a splice of separately
  // recorded pieces, as in imucal's annotated example; segments never span a cut. Shocks during
  // a turn (gyro active) or one-sample spikes are no cuts.
  std::vector<bool> cut(n + 1, false);
  const double cos_cut = std::cos(30.0 * math::kRadPerDeg);
  const auto differ = [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    return a.norm() > 0.5 * acc_scale && b.norm() > 0.5 * acc_scale &&
           a.dot(b) < cos_cut * a.norm() * b.norm();
  };
  constexpr std::size_t kSide = 5;
  for (std::size_t i = kSide; i + kSide <= n; ++i) {
    if (!differ(rec.acc_m_s2[i - 1], rec.acc_m_s2[i]) || act[i - 1] >= threshold ||
        act[i] >= threshold)
      continue;
    Eigen::Vector3d before = Eigen::Vector3d::Zero(), after = Eigen::Vector3d::Zero();
    for (std::size_t k = 0; k < kSide; ++k) {
      before += rec.acc_m_s2[i - 1 - k];
      after += rec.acc_m_s2[i + k];
    }
    if (differ(before / kSide, after / kSide)) cut[i] = true;
  }
  std::size_t n_cuts = 0;
  for (bool c : cut) n_cuts += c ? 1 : 0;
  if (n_cuts > 0 && n_cuts <= 20)
    out.notes.push_back(
        std::to_string(n_cuts) +
        " abrupt jumps of the gravity direction (spliced recording?): segments are split there");

  // Runs; rest runs shorter than min_rest become motion.
  const std::size_t min_rest = std::max<std::size_t>(1, samples(params.min_rest_s));
  std::vector<AutoSegment> segs;
  for (std::size_t i = 0; i < n;) {
    std::size_t j = i + 1;
    while (j < n && rest[j] == rest[i] && !cut[j]) ++j;
    const bool is_rest = rest[i] && (j - i) >= min_rest;
    if (!segs.empty() && !segs.back().rest && !is_rest && !cut[i]) {
      segs.back().range.end = j;
    } else {
      AutoSegment seg;
      seg.range = {i, j};
      seg.rest = is_rest;
      segs.push_back(seg);
    }
    i = j;
  }
  const std::size_t rest_margin = samples(params.rest_margin_s),
                    rot_margin = samples(params.rotation_margin_s);
  for (std::size_t k = 0; k < segs.size(); ++k) {
    AutoSegment& s = segs[k];
    if (s.rest) {
      if (s.range.size() > 2 * rest_margin + min_rest / 2)
        s.range = {s.range.start + rest_margin, s.range.end - rest_margin};
      Eigen::Vector3d m = Eigen::Vector3d::Zero();
      for (std::size_t i = s.range.start; i < s.range.end; ++i) m += rec.acc_m_s2[i];
      s.acc_dir = m.normalized();
    } else {
      std::size_t active = 0;
      for (std::size_t i = s.range.start; i < s.range.end; ++i)
        active += act[i] >= threshold ? 1 : 0;
      s.gyro_active = static_cast<double>(active) / static_cast<double>(s.range.size());
      // Extend into the neighbouring rest (it integrates to ~0) so slow starts and stops of the
      // turn are inside, but never across a cut.
      std::size_t b = s.range.start, e = s.range.end;
      for (std::size_t m = 0; m < rot_margin && b > 0 && !cut[b]; ++m) --b;
      for (std::size_t m = 0; m < rot_margin && e < n && !cut[e]; ++m) ++e;
      s.range = {b, e};
      Eigen::Vector3d w = Eigen::Vector3d::Zero(), m = Eigen::Vector3d::Zero();
      for (std::size_t i = s.range.start; i < s.range.end; ++i) {
        w += g[i] - bias;
        m += rec.acc_m_s2[i];
      }
      s.integral = w / fs;
      s.acc_dir = m.norm() > 0.0 ? Eigen::Vector3d(m.normalized()) : Eigen::Vector3d::Zero();
    }
  }

  // Gyro scale: known unit, or the turns between two different rest positions, whose angle
  // the accelerometer measures (deg per data unit * s).
  if (gyr_known) {
    out.gyr_deg_per_unit = 1.0;
  } else {
    std::vector<double> ratios;
    for (std::size_t k = 1; k + 1 < segs.size(); ++k) {
      // Only real turns: an abrupt change of the acc without gyro activity (a cut in the
      // recording) says nothing about the gyro scale.
      if (segs[k].rest || !segs[k - 1].rest || !segs[k + 1].rest || segs[k].gyro_active < 0.5)
        continue;
      if (cut[segs[k].range.start] || cut[segs[k + 1].range.start]) continue;
      const double theta = math::angleBetween_deg(segs[k - 1].acc_dir, segs[k + 1].acc_dir);
      const double mag = segs[k].integral.norm();
      if (theta > 45.0 && theta < 175.0 && mag > 0.0) ratios.push_back(theta / mag);
    }
    if (!ratios.empty()) {
      out.gyr_deg_per_unit = median(ratios);
      out.notes.push_back("gyro scale estimated from " + std::to_string(ratios.size()) +
                          " turns between positions: " + fmt(1.0 / *out.gyr_deg_per_unit, 3) + " " +
                          rec.units.gyr + " per deg/s");
    } else {
      out.notes.push_back("gyro in '" + rec.units.gyr +
                          "' and no turns between positions to estimate its scale: rotation angles "
                          "are not checked, "
                          "the largest turn about each axis is used");
    }
  }
  if (out.gyr_deg_per_unit)
    for (auto& s : segs)
      if (!s.rest) s.turn_deg = s.integral.norm() * *out.gyr_deg_per_unit;

  out.segments = std::move(segs);
  return out;
}

Result<AutoSectionResult> autoSections(const Recording& rec, const AutoSectionParams& params) {
  auto seg = segmentRestMotion(rec, params);
  if (!seg) return std::unexpected(seg.error());
  AutoSectionResult out = std::move(*seg);
  std::vector<AutoSegment> segs = std::move(out.segments);

  // Static positions.
  std::array<int, 6> chosen_rest;
  chosen_rest.fill(-1);
  std::array<std::vector<int>, 6> rest_candidates;
  const double cos_tilt = std::cos(params.max_tilt_deg * math::kRadPerDeg);
  for (std::size_t k = 0; k < segs.size(); ++k) {
    if (!segs[k].rest) continue;
    Eigen::Index axis = 0;
    segs[k].acc_dir.cwiseAbs().maxCoeff(&axis);
    const double c = segs[k].acc_dir(axis);
    if (std::abs(c) < cos_tilt) {
      out.notes.push_back("rest segment at " + rangeText(segs[k].range) +
                          " matches no position (gravity " +
                          fmt(std::acos(std::min(1.0, std::abs(c))) * math::kDegPerRad) +
                          " deg from the nearest axis)");
      continue;
    }
    rest_candidates[static_cast<std::size_t>(2 * axis + (c > 0 ? 0 : 1))].push_back(
        static_cast<int>(k));
  }
  for (std::size_t p = 0; p < 6; ++p) {
    auto& c = rest_candidates[p];
    if (c.empty()) continue;
    std::sort(c.begin(), c.end(), [&](int a, int b) {
      return segs[static_cast<std::size_t>(a)].range.size() >
             segs[static_cast<std::size_t>(b)].range.size();
    });
    chosen_rest[p] = c[0];
    if (c.size() > 1 &&
        static_cast<double>(segs[static_cast<std::size_t>(c[1])].range.size()) >=
            0.8 * static_cast<double>(segs[static_cast<std::size_t>(c[0])].range.size()))
      out.notes.push_back("ambiguous " + std::string(kFerrarisLabels[p]) + ": " +
                          std::to_string(c.size()) +
                          " rest segments of similar length match, chose " +
                          rangeText(segs[static_cast<std::size_t>(c[0])].range) + " over " +
                          rangeText(segs[static_cast<std::size_t>(c[1])].range));
  }

  // Rotations.
  std::array<int, 3> chosen_rot{-1, -1, -1};
  std::array<std::vector<int>, 3> rot_candidates;
  for (std::size_t k = 0; k < segs.size(); ++k) {
    const AutoSegment& s = segs[k];
    if (s.rest || s.integral.norm() == 0.0) continue;
    Eigen::Index axis = 0;
    s.integral.cwiseAbs().maxCoeff(&axis);
    const double dominance = std::abs(s.integral(axis)) / s.integral.norm();
    if (dominance < params.min_axis_dominance) continue;
    if (s.turn_deg &&
        std::abs(*s.turn_deg / params.expected_turn_deg - 1.0) > params.turn_tolerance)
      continue;
    rot_candidates[static_cast<std::size_t>(axis)].push_back(static_cast<int>(k));
  }
  for (std::size_t a = 0; a < 3; ++a) {
    auto& c = rot_candidates[a];
    if (c.empty()) continue;
    const auto score = [&](int k) {
      const AutoSegment& s = segs[static_cast<std::size_t>(k)];
      return s.turn_deg ? -std::abs(*s.turn_deg - params.expected_turn_deg)
                        : std::abs(s.integral(static_cast<Eigen::Index>(a)));
    };
    std::sort(c.begin(), c.end(), [&](int x, int y) { return score(x) > score(y); });
    chosen_rot[a] = c[0];
    if (c.size() > 1) {
      const AutoSegment& best = segs[static_cast<std::size_t>(c[0])];
      const AutoSegment& next = segs[static_cast<std::size_t>(c[1])];
      const bool close = best.turn_deg
                             ? true
                             : std::abs(next.integral(static_cast<Eigen::Index>(a))) >=
                                   0.8 * std::abs(best.integral(static_cast<Eigen::Index>(a)));
      if (close)
        out.notes.push_back("ambiguous " + std::string(kFerrarisLabels[6 + a]) + ": " +
                            std::to_string(c.size()) + " turns about " +
                            std::string(1, static_cast<char>('x' + a)) + " qualify, chose " +
                            rangeText(best.range) + " over " + rangeText(next.range));
    }
  }
  // Without a gyro scale, a "turn" far smaller than the others is suspicious.
  if (!out.gyr_deg_per_unit) {
    double biggest = 0.0;
    for (std::size_t a = 0; a < 3; ++a)
      if (chosen_rot[a] >= 0)
        biggest = std::max(biggest, std::abs(segs[static_cast<std::size_t>(chosen_rot[a])].integral(
                                        static_cast<Eigen::Index>(a))));
    for (std::size_t a = 0; a < 3; ++a)
      if (chosen_rot[a] >= 0) {
        const double v = std::abs(
            segs[static_cast<std::size_t>(chosen_rot[a])].integral(static_cast<Eigen::Index>(a)));
        if (v < 0.7 * biggest)
          out.notes.push_back(std::string(kFerrarisLabels[6 + a]) +
                              ": this turn integrates to only " + fmt(100.0 * v / biggest, 0) +
                              " % of the largest one: incomplete turn?");
      }
  }

  std::vector<std::string> missing;
  for (std::size_t p = 0; p < 6; ++p) {
    if (chosen_rest[p] < 0) {
      missing.push_back("missing position " + std::string(kFerrarisLabels[p]) + " (" +
                        (p % 2 == 0 ? "+" : "-") + std::string(1, static_cast<char>('X' + p / 2)) +
                        " up)");
      continue;
    }
    AutoSegment& s = segs[static_cast<std::size_t>(chosen_rest[p])];
    s.label = std::string(kFerrarisLabels[p]);
    out.sections.ranges[p] = s.range;
  }
  for (std::size_t a = 0; a < 3; ++a) {
    if (chosen_rot[a] < 0) {
      missing.push_back("missing rotation " + std::string(kFerrarisLabels[6 + a]) +
                        " (no near-full turn about " + std::string(1, static_cast<char>('x' + a)) +
                        ")");
      continue;
    }
    AutoSegment& s = segs[static_cast<std::size_t>(chosen_rot[a])];
    s.label = std::string(kFerrarisLabels[6 + a]);
    out.sections.ranges[6 + a] = s.range;
  }
  std::size_t n_rest = 0;
  for (const auto& s : segs) n_rest += s.rest ? 1 : 0;
  out.segments = std::move(segs);
  if (!missing.empty()) {
    std::string msg = "automatic sectioning";
    if (!rec.source_path.empty()) msg += " of " + rec.source_path;
    msg += ": ";
    for (std::size_t i = 0; i < missing.size(); ++i) msg += (i ? "; " : "") + missing[i];
    msg += " (found " + std::to_string(n_rest) + " rest and " +
           std::to_string(out.segments.size() - n_rest) +
           " motion segments; is this a Ferraris calibration session?)";
    return fail(msg);
  }
  return out;
}

}  // namespace gimballab::core::calibration
