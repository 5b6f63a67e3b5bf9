#include "core/evaluation/aggregation.hpp"

#include <algorithm>
#include <cmath>

namespace gimballab::core::evaluation {

const char* aggregationName(Aggregation a) {
  return a == Aggregation::Steps ? "steps" : "repetitions";
}

Result<Aggregation> aggregationFromName(const std::string& name) {
  if (name == "steps") return Aggregation::Steps;
  if (name == "repetitions") return Aggregation::Repetitions;
  return fail("aggregation '" + name + "': expected steps or repetitions");
}

double sampleStd(const std::vector<double>& v) {
  if (v.size() < 2) return 0.0;
  double m = 0.0;
  for (double x : v) m += x;
  m /= static_cast<double>(v.size());
  double s = 0.0;
  for (double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / static_cast<double>(v.size() - 1));
}

ErrorStats aggregateErrors(const std::vector<std::vector<double>>& e, Aggregation mode) {
  ErrorStats st;
  if (e.empty() || e.front().empty()) return st;
  const std::size_t nr = e.size(), ns = e.front().size();
  st.per_step_rmse_deg.assign(ns, 0.0);
  std::vector<double> rep_rmse(nr, 0.0), all;
  all.reserve(nr * ns);
  for (std::size_t r = 0; r < nr; ++r)
    for (std::size_t s = 0; s < ns && s < e[r].size(); ++s) {
      const double x = e[r][s];
      st.per_step_rmse_deg[s] += x * x;
      rep_rmse[r] += x * x;
      all.push_back(x);
    }
  for (double& v : st.per_step_rmse_deg) v = std::sqrt(v / static_cast<double>(nr));
  for (double& v : rep_rmse) v = std::sqrt(v / static_cast<double>(ns));
  const std::vector<double>& rm = mode == Aggregation::Steps ? st.per_step_rmse_deg : rep_rmse;
  for (double v : rm) st.rmse_mean_deg += v;
  st.rmse_mean_deg /= static_cast<double>(rm.size());
  st.rmse_std_deg = sampleStd(rm);
  for (double x : all) {
    st.mae_deg += std::abs(x);
    st.mean_deg += x;
    st.max_abs_deg = std::max(st.max_abs_deg, std::abs(x));
  }
  st.mae_deg /= static_cast<double>(all.size());
  st.mean_deg /= static_cast<double>(all.size());
  st.std_deg = sampleStd(all);
  return st;
}

}  // namespace gimballab::core::evaluation
