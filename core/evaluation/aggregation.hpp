#pragma once
/// \file aggregation.hpp
/// Thesis-style tables from per-repetition, per-step errors (DOMAIN.md "How results are
/// computed", step 7; thesis Tables 4.4-4.7 and Fig. 4.4 / C.1).
///
/// With e[r][s] the error of repetition r at step s (deg):
/// - Aggregation::Steps (default, the thesis' per-step plots and tables): per-step
///   RMSE_s = sqrt(mean_r e[r][s]^2); the table shows mean_s RMSE_s and the STD (N-1) of RMSE_s
///   over the steps.
/// - Aggregation::Repetitions (the other reading of the thesis text): RMSE_r over the steps of
///   each repetition, then mean_r and STD (N-1) over the repetitions.
/// Every table carries which one it shows. The per-step series RMSE_s is given in both modes.
#include <string>
#include <vector>

#include "core/result.hpp"

namespace gimballab::core::evaluation {

/// How repetitions and steps are combined into a table entry.
enum class Aggregation {
  Steps,        ///< RMSE over repetitions per step, then mean / STD over steps (thesis plots)
  Repetitions,  ///< RMSE over steps per repetition, then mean / STD over repetitions
};
/// "steps" / "repetitions".
const char* aggregationName(Aggregation a);
/// Inverse of aggregationName; the error names the value and the accepted ones.
Result<Aggregation> aggregationFromName(const std::string& name);

/// Statistics of one error component (roll, pitch or geodesic angle) of one table row, deg.
struct ErrorStats {
  double rmse_mean_deg = 0.0;  ///< mean of the RMSEs (over steps or repetitions, see Aggregation)
  double rmse_std_deg = 0.0;   ///< STD (N-1) of the same RMSEs; 0 for a single entry
  double mae_deg = 0.0;        ///< mean |e| over all repetitions and steps
  double mean_deg = 0.0;       ///< mean signed e over all repetitions and steps (bias)
  double std_deg = 0.0;        ///< STD (N-1) of e over all repetitions and steps
  double max_abs_deg = 0.0;    ///< largest |e|
  std::vector<double> per_step_rmse_deg;  ///< RMSE_s over repetitions, one per step (Fig. 4.4)
};

/// Statistics of a matrix e[r][s] (all rows of equal length; empty gives zeros).
ErrorStats aggregateErrors(const std::vector<std::vector<double>>& e, Aggregation mode);

/// Sample standard deviation (N-1) of v; 0 for fewer than 2 entries.
double sampleStd(const std::vector<double>& v);

}  // namespace gimballab::core::evaluation
