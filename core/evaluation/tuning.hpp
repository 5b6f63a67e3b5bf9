#pragma once
/// \file tuning.hpp
/// Parameter tuning as the BROAD paper does it (Laidig et al., Data 6(7):72, 2021, section 4:
/// a grid search over a filter's parameters, each setting scored by its mean error over the
/// trials): a grid over one or two parameters of a filter, the error of every grid point on
/// every input recording, and the best point.
///
/// Metrics:
/// - "broad": the BROAD metric exactly as the `broad` command computes it (filters::runFilter
///   with the request's init, then filters::broadErrors): the inclination RMSE of each trial,
///   mean over the trials. Inputs need a reference (ref_q_ES) and a movement mask.
/// - "thesis": the evaluation of evaluation.hpp with the request's protocol (rest detector,
///   each recording its own sensor): for each recording the RMSE over the protocol's steps of
///   the error of the protocol's evaluated angle (roll or pitch), i.e. the table's RMSE with
///   Aggregation::Repetitions of that recording alone; mean over the recordings.
///
/// Grid points run in parallel on up to two std::threads (BROAD metric; the thesis metric's
/// evaluation spreads its own runs over the threads); results do not depend on the threads.
#include <atomic>
#include <cstddef>
#include <map>
#include <string>
#include <vector>

#include "core/filters/filter_common.hpp"
#include "core/recording.hpp"
#include "core/result.hpp"

namespace gimballab::core::evaluation {

using filters::ProgressFn;

/// One axis of the grid: `n` values of parameter `param` from `lo` to `hi` inclusive, evenly
/// spaced (or evenly spaced in log when `log`; then lo and hi must be > 0).
struct TuneAxis {
  std::string param;  ///< registry parameter name, e.g. "beta"
  double lo = 0, hi = 0;
  int n = 0;
  bool log = false;
  /// The n values, lo first and hi last (exactly), n = 1 gives {lo}; empty for n < 1.
  std::vector<double> values() const;
};

/// One grid point and its errors.
struct TunePoint {
  std::map<std::string, double> params;  ///< all axis parameters (base parameters not repeated)
  double mean_rmse_deg = 0;              ///< mean of rmse_deg
  std::vector<double> rmse_deg;          ///< per input recording, in input order
};

/// What to tune.
struct TuneRequest {
  std::string filter;                         ///< registry name
  std::map<std::string, double> base_params;  ///< fixed parameters (others keep defaults)
  std::vector<TuneAxis> axes;                 ///< 1 or 2, distinct parameters
  std::string metric;                         ///< "broad" | "thesis"
  std::string protocol;                       ///< protocol name (thesis metric)
  filters::InitMode init = filters::InitMode::BroadFirst;  ///< initial orientation
};

/// The grid and its best point.
struct TuneResult {
  std::string filter, metric;
  std::vector<TuneAxis> axes;
  /// Row-major over the axes: the last axis varies fastest (grid[i * n1 + j] for two axes).
  std::vector<TunePoint> grid;
  std::size_t best = 0;  ///< index into grid of the smallest mean_rmse_deg (first of equals)
};

/// Checks a request without running it: filter, axes (1 or 2, distinct registry parameters not
/// also in base_params, n >= 1, finite bounds, log bounds > 0, every grid value accepted by the
/// filter), metric and protocol. Errors are ErrorKind::Usage and name the axis or parameter.
Result<void> checkTuneRequest(const TuneRequest& request);

/// Runs the grid. `progress` gets (runs done, runs total) with one run per grid point and
/// input, and cancels when it returns false; `cancel` set to true cancels as well (the
/// current runs stop within a few thousand samples). Errors: those of checkTuneRequest, inputs
/// missing what the metric needs (naming the recording), ErrorKind::Cancelled.
Result<TuneResult> tuneFilter(const TuneRequest& request, const std::vector<Recording>& inputs,
                              const ProgressFn& progress = {},
                              const std::atomic<bool>* cancel = nullptr);

}  // namespace gimballab::core::evaluation
