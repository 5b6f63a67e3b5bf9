/// \file allan.cpp
/// Overlapping Allan deviation and the noise figures of its slopes (allan.hpp).
#include "core/evaluation/allan.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "core/math/rotation.hpp"

namespace gimballab::core::evaluation {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kSqrtS_per_SqrtH = 60.0;  // sqrt(3600 s / h)
constexpr double kS_per_H = 3600.0;

const char* const kKeys[6] = {"acc_x_m_s2",  "acc_y_m_s2",  "acc_z_m_s2",
                              "gyr_x_deg_s", "gyr_y_deg_s", "gyr_z_deg_s"};

/// Local log-log slope at each point (central differences, one-sided at the ends).
std::vector<double> localSlopes(const std::vector<double>& taus, const std::vector<double>& adev) {
  const std::size_t n = taus.size();
  std::vector<double> s(n, kNaN);
  if (n < 2) return s;
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t a = i == 0 ? 0 : i - 1;
    const std::size_t b = i + 1 == n ? n - 1 : i + 1;
    if (!(adev[a] > 0.0) || !(adev[b] > 0.0)) continue;
    s[i] = std::log(adev[b] / adev[a]) / std::log(taus[b] / taus[a]);
  }
  return s;
}

/// The longest run of consecutive indices in [first, n) whose slope is within tol of `target`
/// (the earliest of equal runs); {0, 0} when there is none.
std::pair<std::size_t, std::size_t> longestRun(const std::vector<double>& slopes, double target,
                                               double tol, std::size_t first) {
  std::pair<std::size_t, std::size_t> best{0, 0};
  std::size_t start = first;
  for (std::size_t i = first; i <= slopes.size(); ++i) {
    const bool in = i < slopes.size() && std::abs(slopes[i] - target) <= tol;
    if (in) continue;
    if (i - start > best.second - best.first) best = {start, i};
    start = i + 1;
  }
  return best;
}

/// Weighted mean of log(adev_i * f(tau_i)) over [lo, hi), weights n / m ~ 1 / tau (the
/// variance of log adev falls with the number of windows), back to linear.
template <class F>
double lineValue(const std::vector<double>& taus, const std::vector<double>& adev, std::size_t lo,
                 std::size_t hi, F f) {
  double sw = 0.0, s = 0.0;
  for (std::size_t i = lo; i < hi; ++i) {
    const double w = 1.0 / taus[i];
    sw += w;
    s += w * std::log(adev[i] * f(taus[i]));
  }
  return sw > 0.0 ? std::exp(s / sw) : kNaN;
}

Where at(const Recording& rec, std::string field) {
  return Where{rec.source_path, std::nullopt, std::move(field)};
}

std::string num(double v) { return formatFixed(v, 1); }

}  // namespace

std::vector<std::string> AllanParams::validate() const {
  std::vector<std::string> p;
  auto positive = [&](double v, const char* name) {
    if (!(v > 0.0) || !std::isfinite(v)) p.push_back(std::string(name) + " must be positive");
  };
  positive(min_windows, "min_windows");
  positive(min_duration_s, "min_duration_s");
  positive(slope_tolerance, "slope_tolerance");
  positive(still_window_s, "still_window_s");
  positive(still_gyr_dps, "still_gyr_dps");
  positive(still_acc_m_s2, "still_acc_m_s2");
  if (min_windows < 2.0) p.push_back("min_windows must be at least 2");
  return p;
}

std::vector<double> overlappingAllanDeviation(const std::vector<double>& y,
                                              const std::vector<std::size_t>& m) {
  const std::size_t n = y.size();
  // Cumulative sums of the samples minus their mean (keeps the differences exact for channels
  // with a large offset such as gravity).
  const double mean = n > 0 ? std::accumulate(y.begin(), y.end(), 0.0) / static_cast<double>(n) : 0.0;
  std::vector<double> c(n + 1, 0.0);
  for (std::size_t i = 0; i < n; ++i) c[i + 1] = c[i] + (y[i] - mean);
  std::vector<double> out;
  out.reserve(m.size());
  for (const std::size_t mm : m) {
    if (mm == 0 || 2 * mm + 1 > n) {
      out.push_back(kNaN);
      continue;
    }
    // ybar_{k+m} - ybar_k = (c[k+2m] - 2 c[k+m] + c[k]) / m, k = 0 .. n - 2m.
    const std::size_t terms = n - 2 * mm + 1;
    double sum = 0.0;
    for (std::size_t k = 0; k < terms; ++k) {
      const double d = (c[k + 2 * mm] - 2.0 * c[k + mm] + c[k]) / static_cast<double>(mm);
      sum += d * d;
    }
    out.push_back(std::sqrt(sum / (2.0 * static_cast<double>(terms))));
  }
  return out;
}

std::vector<std::size_t> octaveClusterSizes(std::size_t n, double min_windows) {
  std::vector<std::size_t> m;
  for (std::size_t k = 1; 2 * k < n && static_cast<double>(n) / static_cast<double>(k) >= min_windows;
       k *= 2)
    m.push_back(k);
  return m;
}

AllanChannel allanFigures(std::string key, std::string unit, const std::vector<double>& taus,
                          std::vector<double> adev, double tol) {
  AllanChannel ch;
  ch.key = std::move(key);
  ch.unit = std::move(unit);
  ch.adev = std::move(adev);
  ch.white = ch.bias_instability = ch.rate_random_walk = kNaN;
  const std::size_t n = std::min(taus.size(), ch.adev.size());
  if (n == 0) return ch;
  const std::vector<double> slopes = localSlopes(taus, ch.adev);

  // White noise: the longest stretch of slope -1/2, else the point nearest that slope.
  auto [wlo, whi] = longestRun(slopes, -0.5, tol, 0);
  if (whi > wlo) {
    ch.white_on_line = true;
  } else {
    std::size_t best = 0;
    for (std::size_t i = 1; i < n; ++i)
      if (std::abs(slopes[i] + 0.5) < std::abs(slopes[best] + 0.5) || std::isnan(slopes[best]))
        best = i;
    wlo = best;
    whi = best + 1;
  }
  ch.white = lineValue(taus, ch.adev, wlo, whi, [](double t) { return std::sqrt(t); });
  ch.white_tau_lo_s = taus[wlo];
  ch.white_tau_hi_s = taus[whi - 1];

  // Bias instability: the minimum of the curve.
  std::size_t imin = 0;
  for (std::size_t i = 1; i < n; ++i)
    if (ch.adev[i] < ch.adev[imin]) imin = i;
  ch.bias_instability = ch.adev[imin] / kBiasInstabilityFactor;
  ch.bias_instability_tau_s = taus[imin];

  // Rate random walk: the rising part after the minimum (local slope at least 1/4) where the
  // white noise is less than half the variance; the white part is taken off before reading
  // K^2 = 3 (sigma^2 - N^2 / tau) / tau, so that the few long taus need not lie on the +1/2
  // line alone. Weighted as lineValue (by the number of windows).
  double sw = 0.0, s = 0.0;
  for (std::size_t i = imin + 1; i < n; ++i) {
    const double var = ch.adev[i] * ch.adev[i];
    const double rest = var - ch.white * ch.white / taus[i];
    if (!(slopes[i] >= 0.25) || !(rest > 0.5 * var)) continue;
    const double w = 1.0 / taus[i];
    sw += w;
    s += w * 0.5 * std::log(3.0 * rest / taus[i]);
    if (ch.rrw_tau_lo_s == 0.0) ch.rrw_tau_lo_s = taus[i];
    ch.rrw_tau_hi_s = taus[i];
  }
  if (sw > 0.0) ch.rate_random_walk = std::exp(s / sw);
  return ch;
}

Result<AllanResult> allanAnalysis(const Recording& rec, const AllanParams& params,
                                  std::optional<double> from_s, std::optional<double> to_s) {
  const std::string& file = rec.source_path.empty() ? std::string("recording") : rec.source_path;
  if (const auto p = params.validate(); !p.empty())
    return fail(ErrorKind::Usage, "Allan analysis: " + p.front());
  if (rec.units.acc != "m/s^2" || rec.units.gyr != "rad/s")
    return fail(ErrorKind::Units,
                file + ": the noise analysis needs calibrated or factory-scaled data (acc m/s^2, "
                       "gyr rad/s); the file is in " +
                    rec.units.acc + ", " + rec.units.gyr,
                at(rec, "units"));
  const std::size_t n_all = rec.n();
  if (n_all < 2 || rec.t_s.size() != n_all)
    return fail(ErrorKind::Format, file + ": too few samples (" + std::to_string(n_all) +
                                       ") for a noise analysis",
                at(rec, "n_samples"));
  double rate_hz = rec.rate_hz;
  if (!(rate_hz > 0.0)) {
    const double span = rec.t_s.back() - rec.t_s.front();
    if (span > 0.0) rate_hz = static_cast<double>(n_all - 1) / span;
  }
  if (!(rate_hz > 0.0) || !std::isfinite(rate_hz))
    return fail(ErrorKind::Rate, file + ": the sampling rate is unknown", at(rec, "rate_hz"));

  const double t_first = rec.t_s.front();
  const double t_end = rec.t_s.back() + 1.0 / rate_hz;
  const double from = from_s.value_or(t_first);
  const double to = to_s.value_or(t_end);
  if (!std::isfinite(from) || !std::isfinite(to))
    return fail(ErrorKind::Usage, file + ": the span limits must be finite numbers",
                at(rec, !std::isfinite(from) ? "from_s" : "to_s"));
  if (from >= to)
    return fail(ErrorKind::Usage,
                file + ": the span starts at " + num(from) + " s, not before its end " + num(to) +
                    " s",
                at(rec, "from_s"));
  if (from < t_first - 1e-9 || from >= t_end)
    return fail(ErrorKind::Usage,
                file + ": the span start " + num(from) + " s is outside the recording (" +
                    num(t_first) + " to " + num(t_end) + " s)",
                at(rec, "from_s"));
  if (to > t_end + 1e-9)
    return fail(ErrorKind::Usage,
                file + ": the span end " + num(to) + " s is past the recording's end (" +
                    num(t_end) + " s)",
                at(rec, "to_s"));
  const std::size_t i0 = static_cast<std::size_t>(
      std::lower_bound(rec.t_s.begin(), rec.t_s.end(), from) - rec.t_s.begin());
  const std::size_t i1 = static_cast<std::size_t>(
      std::lower_bound(rec.t_s.begin(), rec.t_s.end(), to) - rec.t_s.begin());
  const std::size_t n = i1 > i0 ? i1 - i0 : 0;
  const double duration = static_cast<double>(n) / rate_hz;
  if (duration < params.min_duration_s || octaveClusterSizes(n, params.min_windows).size() < 3)
    return fail(ErrorKind::Usage,
                file + ": " + num(duration) + " s (" + std::to_string(n) +
                    " samples) is too short for an Allan deviation; it needs at least " +
                    num(params.min_duration_s) + " s of a static recording",
                at(rec, "duration"));

  AllanResult r;
  r.file = rec.source_path;
  r.rate_hz = rate_hz;
  r.n_samples = n;
  r.from_s = from;
  r.to_s = to;
  const std::vector<std::size_t> m = octaveClusterSizes(n, params.min_windows);
  for (const std::size_t k : m) r.taus_s.push_back(static_cast<double>(k) / rate_hz);

  const std::size_t window = std::max<std::size_t>(
      1, static_cast<std::size_t>(std::llround(params.still_window_s * rate_hz)));
  for (int c = 0; c < 6; ++c) {
    const bool gyr = c >= 3;
    const int axis = c % 3;
    std::vector<double> y(n);
    for (std::size_t i = 0; i < n; ++i) {
      const double v = gyr ? rec.gyr_rad_s[i0 + i](axis) * math::kDegPerRad
                           : rec.acc_m_s2[i0 + i](axis);
      if (!std::isfinite(v))
        return fail(ErrorKind::Format,
                    file + ": sample " + std::to_string(i0 + i) + " of " + kKeys[c] +
                        " is not a finite number",
                    Where{rec.source_path, i0 + i, kKeys[c]});
      y[i] = v;
    }
    // Stillness: the spread of the windowed means.
    if (n >= 2 * window) {
      std::vector<double> means;
      for (std::size_t a = 0; a + window <= n; a += window)
        means.push_back(std::accumulate(y.begin() + static_cast<std::ptrdiff_t>(a),
                                        y.begin() + static_cast<std::ptrdiff_t>(a + window), 0.0) /
                        static_cast<double>(window));
      const auto [lo, hi] = std::minmax_element(means.begin(), means.end());
      const double limit = gyr ? params.still_gyr_dps : params.still_acc_m_s2;
      if (*hi - *lo > limit) {
        const auto at_max = static_cast<std::size_t>(
            (std::abs(*hi - means.front()) > std::abs(*lo - means.front()) ? hi : lo) -
            means.begin());
        const double t_at = rec.t_s[i0 + at_max * window];
        r.warnings.emplace_back(
            WarningKind::Other,
            file + ": " + kKeys[c] + " is not static: its " + num(params.still_window_s) +
                " s mean moves by " + formatFixed(*hi - *lo, 3) + (gyr ? " deg/s" : " m/s^2") +
                " (limit " + formatFixed(limit, 3) + ", near " + num(t_at) +
                " s); the Allan deviation of a moving sensor is not its noise",
            Where{rec.source_path, i0 + at_max * window, kKeys[c]});
      }
    }
    r.channels[static_cast<std::size_t>(c)] =
        allanFigures(kKeys[c], gyr ? "deg/s" : "m/s^2", r.taus_s, overlappingAllanDeviation(y, m),
                     params.slope_tolerance);
    const auto& ch = r.channels[static_cast<std::size_t>(c)];
    if (!ch.white_on_line)
      r.warnings.emplace_back(WarningKind::Other,
                              file + ": " + kKeys[c] +
                                  " has no stretch of slope -1/2; its random walk is read at " +
                                  formatFixed(ch.white_tau_lo_s, 3) + " s",
                              Where{rec.source_path, std::nullopt, kKeys[c]});
    if (ch.bias_instability_tau_s >= r.taus_s.back())
      r.warnings.emplace_back(WarningKind::Other,
                              file + ": " + kKeys[c] +
                                  " still falls at the longest tau (" +
                                  formatFixed(r.taus_s.back(), 1) +
                                  " s); its bias instability is an upper bound (record longer)",
                              Where{rec.source_path, std::nullopt, kKeys[c]});
  }
  return r;
}

nlohmann::json allanJson(const AllanResult& r) {
  auto numOrNull = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
  nlohmann::json adev = nlohmann::json::object();
  for (const auto& ch : r.channels) {
    nlohmann::json a = nlohmann::json::array();
    for (const double v : ch.adev) a.push_back(numOrNull(v));
    adev[ch.key] = a;
  }
  auto triple = [&](int first, auto fn) {
    nlohmann::json a = nlohmann::json::array();
    for (int k = 0; k < 3; ++k) a.push_back(numOrNull(fn(r.channels[static_cast<std::size_t>(first + k)])));
    return a;
  };
  nlohmann::json j;
  j["file"] = r.file;
  j["rate_hz"] = r.rate_hz;
  j["n_samples"] = r.n_samples;
  j["from_s"] = r.from_s;
  j["to_s"] = r.to_s;
  j["taus_s"] = r.taus_s;
  j["adev"] = adev;
  j["gyr_arw_deg_rt_h"] = triple(3, [](const AllanChannel& c) { return c.white * kSqrtS_per_SqrtH; });
  j["gyr_bias_instability_deg_h"] =
      triple(3, [](const AllanChannel& c) { return c.bias_instability * kS_per_H; });
  j["gyr_bias_instability_tau_s"] =
      triple(3, [](const AllanChannel& c) { return c.bias_instability_tau_s; });
  j["gyr_rrw_deg_h_rt_h"] = triple(
      3, [](const AllanChannel& c) { return c.rate_random_walk * kS_per_H * kSqrtS_per_SqrtH; });
  j["acc_vrw_m_s_rt_h"] = triple(0, [](const AllanChannel& c) { return c.white * kSqrtS_per_SqrtH; });
  j["acc_bias_instability_m_s2"] = triple(0, [](const AllanChannel& c) { return c.bias_instability; });
  j["acc_bias_instability_tau_s"] =
      triple(0, [](const AllanChannel& c) { return c.bias_instability_tau_s; });
  j["acc_rrw_m_s2_rt_h"] =
      triple(0, [](const AllanChannel& c) { return c.rate_random_walk * kSqrtS_per_SqrtH; });
  j["bias_instability_factor"] = kBiasInstabilityFactor;
  nlohmann::json w = nlohmann::json::array();
  for (const auto& x : r.warnings) w.push_back(x.message);
  j["warnings"] = w;
  return j;
}

ResultTable allanTable(const AllanResult& r) {
  ResultTable t;
  t.title = "Noise figures from the Allan deviation";
  t.headers = {"Channel",
               "Random walk",
               "Unit",
               "Bias instability",
               "Unit",
               "At tau (s)",
               "Rate random walk",
               "Unit"};
  t.keys = {"channel",          "random_walk", "random_walk_unit", "bias_instability",
            "bias_instability_unit", "bias_instability_tau_s", "rate_random_walk",
            "rate_random_walk_unit"};
  for (const auto& ch : r.channels) {
    const bool gyr = ch.unit == "deg/s";
    const double rw = ch.white * kSqrtS_per_SqrtH;
    const double bi = gyr ? ch.bias_instability * kS_per_H : ch.bias_instability;
    const double rrw = gyr ? ch.rate_random_walk * kS_per_H * kSqrtS_per_SqrtH
                           : ch.rate_random_walk * kSqrtS_per_SqrtH;
    t.addRow({Cell::label(ch.key), Cell::number(rw, gyr ? 4 : 5),
              Cell::label(gyr ? "deg/sqrt(h)" : "m/s/sqrt(h)"), Cell::number(bi, gyr ? 3 : 6),
              Cell::label(gyr ? "deg/h" : "m/s^2"), Cell::number(ch.bias_instability_tau_s, 2),
              std::isfinite(rrw) ? Cell::number(rrw, gyr ? 3 : 6) : Cell::label("not seen"),
              Cell::label(gyr ? "deg/h/sqrt(h)" : "m/s^2/sqrt(h)")});
  }
  t.notes.push_back(std::to_string(r.n_samples) + " samples at " + formatFixed(r.rate_hz, 2) +
                    " Hz from " + formatFixed(r.from_s, 1) + " s to " + formatFixed(r.to_s, 1) +
                    " s; overlapping Allan deviation at " + std::to_string(r.taus_s.size()) +
                    " octave-spaced taus.");
  t.notes.push_back(
      "Random walk (ARW for gyr, VRW for acc): the slope -1/2 line of the curve at tau = 1 s.");
  t.notes.push_back("Bias instability: the minimum of the curve divided by 0.664 (flicker "
                    "bias: sigma_min = sqrt(2 ln 2 / pi) B).");
  t.notes.push_back(
      "Rate random walk: the slope +1/2 line at tau = 3 s; 'not seen' when the recording is "
      "too short for the bias walk to show.");
  // The warnings are not notes: the CLI prints them on stderr and the page in its status line.
  return t;
}

}  // namespace gimballab::core::evaluation
