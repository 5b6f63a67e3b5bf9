/// \file bootstrap.cpp
/// Bias-corrected expanded percentile bootstrap over repetitions and paired filter comparisons
/// (bootstrap.hpp).
#include "core/evaluation/bootstrap.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <random>

namespace gimballab::core::evaluation {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// What tableRmse needs of a matrix, precomputed once: the squared errors (Steps) or the RMSE
/// of each repetition (Repetitions).
struct Prepared {
  Aggregation mode = Aggregation::Steps;
  std::size_t reps = 0, steps = 0;
  std::vector<std::vector<double>> sq;  // e^2, Steps
  std::vector<double> rep_rmse;         // Repetitions

  Prepared(const std::vector<std::vector<double>>& e, Aggregation m) : mode(m), reps(e.size()) {
    steps = e.empty() ? 0 : e.front().size();
    for (const auto& row : e) steps = std::min(steps, row.size());
    if (mode == Aggregation::Steps) {
      sq.assign(reps, std::vector<double>(steps));
      for (std::size_t r = 0; r < reps; ++r)
        for (std::size_t s = 0; s < steps; ++s) sq[r][s] = e[r][s] * e[r][s];
    } else {
      rep_rmse.assign(reps, 0.0);
      for (std::size_t r = 0; r < reps; ++r) {
        double a = 0.0;
        for (std::size_t s = 0; s < steps; ++s) a += e[r][s] * e[r][s];
        rep_rmse[r] = steps > 0 ? std::sqrt(a / static_cast<double>(steps)) : 0.0;
      }
    }
  }

  /// The table's RMSE of the repetitions `draw` (indices, with repeats).
  double stat(const std::vector<std::size_t>& draw, std::vector<double>& scratch) const {
    if (draw.empty() || steps == 0) return 0.0;
    const double n = static_cast<double>(draw.size());
    if (mode == Aggregation::Repetitions) {
      double a = 0.0;
      for (const std::size_t r : draw) a += rep_rmse[r];
      return a / n;
    }
    scratch.assign(steps, 0.0);
    for (const std::size_t r : draw)
      for (std::size_t s = 0; s < steps; ++s) scratch[s] += sq[r][s];
    double a = 0.0;
    for (std::size_t s = 0; s < steps; ++s) a += std::sqrt(scratch[s] / n);
    return a / static_cast<double>(steps);
  }
};

/// The statistic of all repetitions, once each.
double allOf(const Prepared& prep, std::vector<double>& scratch) {
  std::vector<std::size_t> all(prep.reps);
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = i;
  return prep.stat(all, scratch);
}

/// Linear-interpolation quantile of sorted values (type 7).
double quantile(const std::vector<double>& sorted, double p) {
  if (sorted.empty()) return kNaN;
  p = std::clamp(p, 0.0, 1.0);
  const double h = p * static_cast<double>(sorted.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(h));
  const std::size_t hi = std::min(lo + 1, sorted.size() - 1);
  return sorted[lo] + (h - static_cast<double>(lo)) * (sorted[hi] - sorted[lo]);
}

/// Standard normal distribution function.
double normalCdf(double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); }

/// Its inverse, by bisection (to 1e-12; p in (0, 1)).
double normalQuantile(double p) {
  double lo = -40.0, hi = 40.0;
  for (int k = 0; k < 200 && hi - lo > 1e-12; ++k) {
    const double mid = 0.5 * (lo + hi);
    (normalCdf(mid) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

/// Student t distribution function with an integer number of degrees of freedom nu >= 1, in
/// closed form (the finite series for odd and even nu).
double studentCdf(double t, int nu) {
  const double th = std::atan(t / std::sqrt(static_cast<double>(nu)));
  const double c = std::cos(th), s = std::sin(th);
  double a = 0.0;  // P(|T| < |t|)
  if (nu % 2 == 1) {
    double term = c, sum = 0.0;
    if (nu > 1) {
      sum = term;
      for (int k = 3; k <= nu - 2; k += 2) {
        term *= c * c * static_cast<double>(k - 1) / static_cast<double>(k);
        sum += term;
      }
    }
    a = 2.0 / std::numbers::pi * (th + s * sum);
  } else {
    double term = 1.0, sum = 1.0;
    for (int k = 2; k <= nu - 2; k += 2) {
      term *= c * c * static_cast<double>(k - 1) / static_cast<double>(k);
      sum += term;
    }
    a = s * sum;
  }
  return 0.5 + 0.5 * std::copysign(std::abs(a), t);
}

/// Upper quantile t_{p, nu} (P(T <= t) = p, p > 0.5), by bisection.
double studentQuantile(double p, int nu) {
  double lo = 0.0, hi = 1.0;
  while (studentCdf(hi, nu) < p && hi < 1e12) hi *= 2.0;
  for (int k = 0; k < 200 && hi - lo > 1e-12 * hi; ++k) {
    const double mid = 0.5 * (lo + hi);
    (studentCdf(mid, nu) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

/// The bias-corrected, expanded percentile interval of the resampled values `v` around the
/// estimate `est` from n repetitions (bootstrap.hpp): with q_p the p-quantile of v,
/// z = Phi^-1((1 + level) / 2), k = sqrt(n / (n - 1)) * t_{(1 + level) / 2, n - 1} / z and the
/// bootstrap bias b = mean(v) - est,
///   interval = est - 2 b + k * (q_{(1 - level) / 2} - q_0.5, q_{(1 + level) / 2} - q_0.5).
Interval correctedPercentile(std::vector<double> v, double est, std::size_t n, double level_pct) {
  if (v.empty() || n < 2 || !std::isfinite(est)) return {};
  std::sort(v.begin(), v.end());
  double mean = 0.0;
  for (const double x : v) mean += x;
  mean /= static_cast<double>(v.size());
  const double p = 0.5 + level_pct / 200.0;
  const double nn = static_cast<double>(n);
  const double k =
      std::sqrt(nn / (nn - 1.0)) * studentQuantile(p, static_cast<int>(n) - 1) / normalQuantile(p);
  const double centre = est - 2.0 * (mean - est);
  const double median = quantile(v, 0.5);
  return {centre + k * (quantile(v, 1.0 - p) - median), centre + k * (quantile(v, p) - median)};
}

/// Resampled statistics of one or two matrices from the same draws; fn(draw) gives the value,
/// `est` the estimate from all repetitions.
template <class Fn>
Interval resample(std::size_t reps, const BootstrapParams& p, uint64_t seed, double est, Fn fn) {
  if (reps < 2) return {};
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<std::size_t> pick(0, reps - 1);
  std::vector<std::size_t> draw(reps);
  std::vector<double> values;
  values.reserve(static_cast<std::size_t>(p.n_resamples));
  for (int b = 0; b < p.n_resamples; ++b) {
    for (auto& d : draw) d = pick(rng);
    values.push_back(fn(draw));
  }
  return correctedPercentile(std::move(values), est, reps, p.level_pct);
}

/// Seed of a sensor's resampling stream: the same for all filters of the sensor, so that the
/// rows of one sensor and their comparisons rest on the same draws.
uint64_t sensorSeed(uint64_t seed, std::size_t sensor_index) {
  return seed * 0x9E3779B97F4A7C15ULL + 0xD1B54A32D192ED03ULL * (sensor_index + 1);
}

/// The error matrices e[r][s] (roll, pitch, angle) of one sensor x filter from r.steps,
/// repetitions in increasing order; `reps` receives their numbers.
struct Matrices {
  std::vector<int> reps;
  std::vector<std::vector<double>> roll, pitch, angle;
};
Matrices matricesOf(const EvaluationResult& r, const std::string& sensor,
                    const std::string& filter) {
  std::map<int, std::map<int, StepErrorDeg>> by_rep;
  for (const auto& s : r.steps)
    if (s.sensor == sensor && s.filter == filter) by_rep[s.repetition][s.step] = s.error;
  Matrices m;
  for (const auto& [rep, steps] : by_rep) {
    m.reps.push_back(rep);
    auto& er = m.roll.emplace_back();
    auto& ep = m.pitch.emplace_back();
    auto& ea = m.angle.emplace_back();
    for (const auto& [step, e] : steps) {
      er.push_back(e.roll_err_deg);
      ep.push_back(e.pitch_err_deg);
      ea.push_back(e.angle_err_deg);
    }
  }
  return m;
}

nlohmann::json numOrNull(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json();
}

void putInterval(nlohmann::json& j, const std::string& stem, const Interval& i) {
  j[stem + "_ci_lo_deg"] = numOrNull(i.lo_deg);
  j[stem + "_ci_hi_deg"] = numOrNull(i.hi_deg);
}

PairedComparison compare(const Matrices& a, const Matrices& b, const std::string& sensor,
                         const std::string& fa, const std::string& fb, Aggregation mode,
                         const BootstrapParams& p, uint64_t seed) {
  PairedComparison c;
  c.sensor = sensor;
  c.filter_a = fa;
  c.filter_b = fb;
  c.n_repetitions = static_cast<int>(a.reps.size());
  c.roll_diff_deg = tableRmse(a.roll, mode) - tableRmse(b.roll, mode);
  c.pitch_diff_deg = tableRmse(a.pitch, mode) - tableRmse(b.pitch, mode);
  c.angle_diff_deg = tableRmse(a.angle, mode) - tableRmse(b.angle, mode);
  c.roll = bootstrapRmseDifference(a.roll, b.roll, mode, p, seed);
  c.pitch = bootstrapRmseDifference(a.pitch, b.pitch, mode, p, seed);
  c.angle = bootstrapRmseDifference(a.angle, b.angle, mode, p, seed);
  return c;
}

}  // namespace

std::vector<std::string> BootstrapParams::validate() const {
  std::vector<std::string> p;
  if (!(level_pct > 0.0 && level_pct < 100.0))
    p.push_back("the confidence level must be between 0 and 100 %, not " +
                formatFixed(level_pct, 2));
  if (n_resamples < 100)
    p.push_back("at least 100 bootstrap resamples are needed, not " + std::to_string(n_resamples));
  return p;
}

double tableRmse(const std::vector<std::vector<double>>& e, Aggregation mode) {
  const Prepared prep(e, mode);
  std::vector<double> scratch;
  return allOf(prep, scratch);
}

Interval bootstrapRmse(const std::vector<std::vector<double>>& e, Aggregation mode,
                       const BootstrapParams& params, uint64_t seed) {
  const Prepared prep(e, mode);
  std::vector<double> scratch;
  return resample(prep.reps, params, seed, allOf(prep, scratch),
                  [&](const std::vector<std::size_t>& d) { return prep.stat(d, scratch); });
}

Interval bootstrapRmseDifference(const std::vector<std::vector<double>>& a,
                                 const std::vector<std::vector<double>>& b, Aggregation mode,
                                 const BootstrapParams& params, uint64_t seed) {
  if (a.size() != b.size()) return {};
  const Prepared pa(a, mode), pb(b, mode);
  std::vector<double> scratch;
  const double est = allOf(pa, scratch) - allOf(pb, scratch);
  return resample(pa.reps, params, seed, est, [&](const std::vector<std::size_t>& d) {
    return pa.stat(d, scratch) - pb.stat(d, scratch);
  });
}

Result<EvaluationIntervals> bootstrapEvaluation(const EvaluationResult& r,
                                                const BootstrapParams& params) {
  if (const auto p = params.validate(); !p.empty())
    return fail(ErrorKind::Usage, "bootstrap: " + p.front(), Where{{}, std::nullopt, "bootstrap"});
  EvaluationIntervals ci;
  ci.params = params;
  ci.aggregation = r.aggregation;
  auto sensorIndex = [&](const std::string& s) {
    const auto it = std::find(r.sensors.begin(), r.sensors.end(), s);
    return static_cast<std::size_t>(it - r.sensors.begin());
  };
  for (const auto& row : r.table) {
    const Matrices m = matricesOf(r, row.sensor, row.filter);
    const uint64_t seed = sensorSeed(params.seed, sensorIndex(row.sensor));
    RowIntervals ri;
    ri.sensor = row.sensor;
    ri.filter = row.filter;
    ri.n_repetitions = static_cast<int>(m.reps.size());
    ri.roll = bootstrapRmse(m.roll, r.aggregation, params, seed);
    ri.pitch = bootstrapRmse(m.pitch, r.aggregation, params, seed);
    ri.angle = bootstrapRmse(m.angle, r.aggregation, params, seed);
    ci.rows.push_back(std::move(ri));
  }
  for (const auto& sensor : r.sensors)
    for (std::size_t i = 0; i < r.filters.size(); ++i)
      for (std::size_t k = i + 1; k < r.filters.size(); ++k) {
        const Matrices a = matricesOf(r, sensor, r.filters[i]);
        const Matrices b = matricesOf(r, sensor, r.filters[k]);
        if (a.reps.empty() || a.reps != b.reps) continue;
        ci.comparisons.push_back(compare(a, b, sensor, r.filters[i], r.filters[k], r.aggregation,
                                         params, sensorSeed(params.seed, sensorIndex(sensor))));
      }
  return ci;
}

Result<PairedComparison> compareFilters(const EvaluationResult& r, const std::string& sensor,
                                        const std::string& a, const std::string& b,
                                        const BootstrapParams& params) {
  if (const auto p = params.validate(); !p.empty())
    return fail(ErrorKind::Usage, "bootstrap: " + p.front(), Where{{}, std::nullopt, "bootstrap"});
  const auto it = std::find(r.sensors.begin(), r.sensors.end(), sensor);
  if (it == r.sensors.end())
    return fail(ErrorKind::Usage, "paired comparison: no sensor '" + sensor + "' in the result",
                Where{{}, std::nullopt, "sensor"});
  const Matrices ma = matricesOf(r, sensor, a);
  const Matrices mb = matricesOf(r, sensor, b);
  for (const auto& [m, name] : {std::pair{&ma, &a}, std::pair{&mb, &b}})
    if (m->reps.empty())
      return fail(ErrorKind::Usage,
                  "paired comparison: filter '" + *name + "' has no step errors for sensor '" +
                      sensor + "'",
                  Where{{}, std::nullopt, "filter"});
  if (ma.reps != mb.reps)
    return fail(ErrorKind::Usage,
                "paired comparison: filters '" + a + "' and '" + b +
                    "' were not evaluated on the same repetitions of '" + sensor + "'",
                Where{{}, std::nullopt, "filter"});
  return compare(ma, mb, sensor, a, b, r.aggregation, params,
                 sensorSeed(params.seed, static_cast<std::size_t>(it - r.sensors.begin())));
}

nlohmann::json intervalsJson(const EvaluationIntervals& ci) {
  nlohmann::json j;
  j["level_pct"] = ci.params.level_pct;
  j["n_resamples"] = ci.params.n_resamples;
  j["seed"] = ci.params.seed;
  j["method"] = "bias-corrected expanded percentile bootstrap over repetitions";
  j["aggregation"] = aggregationName(ci.aggregation);
  nlohmann::json rows = nlohmann::json::array();
  for (const auto& r : ci.rows) {
    nlohmann::json o = {
        {"sensor", r.sensor}, {"filter", r.filter}, {"n_repetitions", r.n_repetitions}};
    putInterval(o, "rmse_roll", r.roll);
    putInterval(o, "rmse_pitch", r.pitch);
    putInterval(o, "rmse_angle", r.angle);
    rows.push_back(std::move(o));
  }
  j["rows"] = rows;
  nlohmann::json cmp = nlohmann::json::array();
  for (const auto& c : ci.comparisons) {
    nlohmann::json o = {{"sensor", c.sensor},
                        {"filter_a", c.filter_a},
                        {"filter_b", c.filter_b},
                        {"n_repetitions", c.n_repetitions},
                        {"rmse_roll_diff_deg", numOrNull(c.roll_diff_deg)},
                        {"rmse_pitch_diff_deg", numOrNull(c.pitch_diff_deg)},
                        {"rmse_angle_diff_deg", numOrNull(c.angle_diff_deg)}};
    putInterval(o, "rmse_roll_diff", c.roll);
    putInterval(o, "rmse_pitch_diff", c.pitch);
    putInterval(o, "rmse_angle_diff", c.angle);
    cmp.push_back(std::move(o));
  }
  j["comparisons"] = cmp;
  return j;
}

Result<EvaluationIntervals> intervalsFromJson(const nlohmann::json& j) {
  if (!j.is_object() || !j.contains("rows") || !j["rows"].is_array())
    return fail(ErrorKind::Format, "confidence_intervals: not an object with 'rows'",
                Where{{}, std::nullopt, "confidence_intervals"});
  auto num = [](const nlohmann::json& o, const std::string& key) {
    return o.contains(key) && o[key].is_number() ? o[key].get<double>() : kNaN;
  };
  auto interval = [&](const nlohmann::json& o, const std::string& stem) {
    return Interval{num(o, stem + "_ci_lo_deg"), num(o, stem + "_ci_hi_deg")};
  };
  EvaluationIntervals ci;
  ci.params.level_pct = j.value("level_pct", 95.0);
  ci.params.n_resamples = j.value("n_resamples", 2000);
  ci.params.seed = j.value("seed", uint64_t{1});
  if (auto a = aggregationFromName(j.value("aggregation", std::string("steps"))); a)
    ci.aggregation = *a;
  for (const auto& o : j["rows"]) {
    if (!o.is_object()) continue;
    RowIntervals r;
    r.sensor = o.value("sensor", "");
    r.filter = o.value("filter", "");
    r.n_repetitions = o.value("n_repetitions", 0);
    r.roll = interval(o, "rmse_roll");
    r.pitch = interval(o, "rmse_pitch");
    r.angle = interval(o, "rmse_angle");
    ci.rows.push_back(std::move(r));
  }
  if (j.contains("comparisons") && j["comparisons"].is_array())
    for (const auto& o : j["comparisons"]) {
      if (!o.is_object()) continue;
      PairedComparison c;
      c.sensor = o.value("sensor", "");
      c.filter_a = o.value("filter_a", "");
      c.filter_b = o.value("filter_b", "");
      c.n_repetitions = o.value("n_repetitions", 0);
      c.roll_diff_deg = num(o, "rmse_roll_diff_deg");
      c.pitch_diff_deg = num(o, "rmse_pitch_diff_deg");
      c.angle_diff_deg = num(o, "rmse_angle_diff_deg");
      c.roll = interval(o, "rmse_roll_diff");
      c.pitch = interval(o, "rmse_pitch_diff");
      c.angle = interval(o, "rmse_angle_diff");
      ci.comparisons.push_back(std::move(c));
    }
  return ci;
}

void addIntervalsToSummary(nlohmann::json& summary, const EvaluationIntervals& ci) {
  if (summary.contains("tables") && summary["tables"].is_array())
    for (auto& t : summary["tables"])
      for (const auto& r : ci.rows)
        if (t.value("sensor", "") == r.sensor && t.value("filter", "") == r.filter) {
          putInterval(t, "rmse_roll", r.roll);
          putInterval(t, "rmse_pitch", r.pitch);
          putInterval(t, "rmse_angle", r.angle);
        }
  summary["confidence_intervals"] = intervalsJson(ci);
}

}  // namespace gimballab::core::evaluation
