#pragma once
/// \file bootstrap.hpp
/// Uncertainty of the evaluation tables: seeded bootstrap confidence intervals over the
/// repetitions (Efron & Tibshirani, "An Introduction to the Bootstrap", 1993, ch. 10 and 13) for
/// every RMSE of a table row, and a paired comparison of two filters of one sensor (the
/// difference of their RMSEs with its interval, the repetitions resampled jointly so that what
/// both filters share - the same recordings - cancels).
///
/// A resample draws n repetitions with replacement from the n at hand (all steps of a drawn
/// repetition go together) and recomputes the table's RMSE in the table's own aggregation
/// (aggregation.hpp). The interval is a bias-corrected, expanded percentile interval of the
/// resampled RMSEs v: with the estimate e from all repetitions, the bootstrap bias
/// b = mean(v) - e, the level's quantiles q_lo, q_hi of v ((1 - level) / 2, (1 + level) / 2),
/// the median q_0.5 and z = Phi^-1((1 + level) / 2),
///   k = sqrt(n / (n - 1)) * t_{(1 + level) / 2, n - 1} / z,
///   interval = e - 2 b + k * (q_lo - q_0.5, q_hi - q_0.5).
/// - The expansion k widens the percentile interval about its median, keeping its shape: the
///   resamples spread as the n repetitions at hand do (variance (n - 1) / n too small) and from
///   few repetitions the spread itself is uncertain (Student t instead of normal quantiles;
///   the idea of Hesterberg's expanded percentile interval, 2015, applied as a scale rather than
///   as quantile levels, which for 5 repetitions would lie beyond the resamples' own range).
///   k = 1.58 for 5 repetitions, 1.10 for 20, at 95 %.
/// - The bias correction: the steps aggregation's per-step RMSE over few repetitions is biased
///   low (E sqrt(x) < sqrt(E x), about -5 % for 5 repetitions of normal errors) and the bias does
///   not shrink with the number of steps while the interval does. The resamples show the same
///   bias again (their mean lies below e), but only part of it (about 60 % for 5 repetitions,
///   80 % for 20); the interval is therefore centred on e - 2 b. For a mean (repetitions
///   aggregation, differences of it) b is only resampling noise.
/// Coverage of a nominal 95 % interval over 400 seeds (tests/core/evaluation/test_bootstrap.cpp,
/// docs/ALGORITHMS.md): a normal model with a repetition effect 0.925 to 0.958 for 5 and 20
/// repetitions in both aggregations; the simulator's pitch errors with Madgwick 0.940 to 0.950;
/// its geodesic angle errors, right-skewed over the repetitions, 0.838 (steps) and 0.915
/// (repetitions) from 5 repetitions, 0.922 and 0.935 from 20. (The plain percentile interval
/// covered 0.57 to 0.84 from 5 repetitions.) The tables say how many repetitions went in.
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/evaluation/aggregation.hpp"
#include "core/evaluation/evaluation.hpp"
#include "core/result.hpp"
#include "core/result_table.hpp"

namespace gimballab::core::evaluation {

/// Settings of the bootstrap.
struct BootstrapParams {
  double level_pct = 95.0;  ///< confidence level, %, in (0, 100). Default 95 (`--ci 95`)
  int n_resamples = 2000;   ///< resamples, at least 100. Default 2000 (`--bootstrap N`)
  uint64_t seed = 1;        ///< seed of the resampling. Default 1 (`--seed S`)

  /// Problems: level outside (0, 100), fewer than 100 resamples.
  std::vector<std::string> validate() const;
};

/// A confidence interval, deg (NaN when it cannot be computed: fewer than 2 repetitions).
struct Interval {
  double lo_deg = std::numeric_limits<double>::quiet_NaN();
  double hi_deg = std::numeric_limits<double>::quiet_NaN();
};

/// The table's RMSE of one error matrix e[r][s] (deg): aggregateErrors(e, mode).rmse_mean_deg.
double tableRmse(const std::vector<std::vector<double>>& e, Aggregation mode);

/// Bias-corrected expanded percentile interval (above) of tableRmse over repetitions resampled
/// with replacement, drawn from `seed` (the same seed draws the same repetitions for any matrix
/// of as many rows). Fewer than 2 rows give NaN.
Interval bootstrapRmse(const std::vector<std::vector<double>>& e, Aggregation mode,
                       const BootstrapParams& params, uint64_t seed);

/// The same interval of tableRmse(a) - tableRmse(b) over repetitions resampled jointly (the
/// same draw for both; a and b must have the same shape).
Interval bootstrapRmseDifference(const std::vector<std::vector<double>>& a,
                                 const std::vector<std::vector<double>>& b, Aggregation mode,
                                 const BootstrapParams& params, uint64_t seed);

/// The intervals of one table row (sensor x filter).
struct RowIntervals {
  std::string sensor;     ///< sensor label
  std::string filter;     ///< filter name
  int n_repetitions = 0;  ///< repetitions resampled
  Interval roll;          ///< of rmse_roll_deg
  Interval pitch;         ///< of rmse_pitch_deg
  Interval angle;         ///< of rmse_angle_deg (geodesic angle)
};

/// Paired comparison of two filters on the same repetitions of one sensor: RMSE(a) - RMSE(b),
/// deg, negative when a is better, with its intervals.
struct PairedComparison {
  std::string sensor;           ///< sensor label
  std::string filter_a;         ///< first filter
  std::string filter_b;         ///< second filter
  int n_repetitions = 0;        ///< repetitions resampled jointly
  double roll_diff_deg = 0.0;   ///< rmse_roll(a) - rmse_roll(b)
  double pitch_diff_deg = 0.0;  ///< rmse_pitch(a) - rmse_pitch(b)
  double angle_diff_deg = 0.0;  ///< rmse_angle(a) - rmse_angle(b)
  Interval roll, pitch, angle;  ///< intervals of the differences
};

/// The intervals of every RMSE of an evaluation's table and the paired comparison of every pair
/// of filters of each sensor (in filter order).
struct EvaluationIntervals {
  BootstrapParams params;                        ///< settings used
  Aggregation aggregation = Aggregation::Steps;  ///< aggregation of the resampled RMSEs
  std::vector<RowIntervals> rows;             ///< one per EvaluationResult::table row, same order
  std::vector<PairedComparison> comparisons;  ///< per sensor, filter pairs (i < j)
};

/// Bootstrap of an evaluation result's tables (the step errors in r.steps). A result without
/// step errors (construction checks) has no rows. Errors: bad params (Usage).
Result<EvaluationIntervals> bootstrapEvaluation(const EvaluationResult& r,
                                                const BootstrapParams& params);

/// The paired comparison of filters a and b of `sensor`. Errors: an unknown sensor or filter,
/// or a and b on different repetitions (Usage).
Result<PairedComparison> compareFilters(const EvaluationResult& r, const std::string& sensor,
                                        const std::string& a, const std::string& b,
                                        const BootstrapParams& params);

/// JSON of the intervals: {"level_pct", "n_resamples", "seed", "method", "aggregation",
/// "rows": [{"sensor", "filter", "n_repetitions", "rmse_roll_ci_lo_deg", "rmse_roll_ci_hi_deg",
/// "rmse_pitch_ci_lo_deg", ..., "rmse_angle_ci_hi_deg"}], "comparisons": [{"sensor",
/// "filter_a", "filter_b", "n_repetitions", "rmse_roll_diff_deg", "rmse_roll_diff_ci_lo_deg",
/// ...}]}; NaN is null.
nlohmann::json intervalsJson(const EvaluationIntervals& ci);

/// The intervals back from intervalsJson's form (summary.json's "confidence_intervals"), for
/// a result read from its folder (the report). Errors: not an object of that form (Format).
Result<EvaluationIntervals> intervalsFromJson(const nlohmann::json& j);

/// Adds the intervals to a summary.json object (summaryJson): the interval keys to each entry of
/// "tables" of the same sensor and filter, and "confidence_intervals" (intervalsJson).
void addIntervalsToSummary(nlohmann::json& summary, const EvaluationIntervals& ci);

}  // namespace gimballab::core::evaluation
