#include "core/evaluation/tuning.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <mutex>
#include <optional>
#include <thread>

#include "core/evaluation/evaluation.hpp"
#include "core/filters/broad_metric.hpp"
#include "core/filters/filter_registry.hpp"
#include "core/protocols/protocol.hpp"

namespace gimballab::core::evaluation {

namespace {

std::string fmt(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

std::string recordingName(const Recording& r, std::size_t i) {
  return r.source_path.empty() ? "recording " + std::to_string(i + 1) : r.source_path;
}

/// Grid point k's parameters: the base parameters with the axis values of k.
std::map<std::string, double> pointParams(const std::vector<TuneAxis>& axes,
                                          const std::vector<std::vector<double>>& values,
                                          std::size_t k, std::map<std::string, double>* axis_only) {
  std::map<std::string, double> p;
  std::size_t rest = k;
  for (std::size_t a = axes.size(); a-- > 0;) {
    const std::size_t n = values[a].size();
    p[axes[a].param] = values[a][rest % n];
    rest /= n;
  }
  if (axis_only) *axis_only = p;
  return p;
}

/// Runs job(k) for k in [0, n) on up to two threads; stops handing out jobs once job returns
/// false.
template <class Job>
void runJobs(std::size_t n, Job&& job) {
  std::atomic<std::size_t> next{0};
  std::atomic<bool> stop{false};
  auto worker = [&] {
    for (std::size_t k; !stop && (k = next++) < n;)
      if (!job(k)) stop = true;
  };
  const unsigned hw = std::max(1u, std::thread::hardware_concurrency());
  const std::size_t workers = std::min<std::size_t>({2, hw, n});
  std::vector<std::jthread> extra;
  for (std::size_t t = 1; t < workers; ++t) extra.emplace_back(worker);
  worker();
}

}  // namespace

std::vector<double> TuneAxis::values() const {
  std::vector<double> v;
  if (n < 1) return v;
  v.reserve(static_cast<std::size_t>(n));
  if (n == 1) return {lo};
  const double d = static_cast<double>(n - 1);
  for (int i = 0; i < n; ++i) {
    const double f = static_cast<double>(i) / d;
    if (i == n - 1)
      v.push_back(hi);
    else if (log)
      v.push_back(std::exp(std::log(lo) + f * (std::log(hi) - std::log(lo))));
    else
      v.push_back(lo + f * (hi - lo));
  }
  v.front() = lo;
  return v;
}

Result<void> checkTuneRequest(const TuneRequest& q) {
  auto usage = [](std::string m) { return fail(ErrorKind::Usage, std::move(m)); };
  const filters::FilterInfo* info = filters::findFilter(q.filter);
  if (!info) {
    auto c = filters::checkFilterParams(q.filter, {});
    return usage(c ? "unknown filter '" + q.filter + "'" : c.error().message);
  }
  if (auto c = filters::checkFilterParams(q.filter, q.base_params); !c)
    return usage(c.error().message);
  if (q.axes.empty() || q.axes.size() > 2)
    return usage("tuning needs 1 or 2 parameter axes, got " + std::to_string(q.axes.size()));
  for (std::size_t a = 0; a < q.axes.size(); ++a) {
    const TuneAxis& ax = q.axes[a];
    const std::string what = "parameter axis '" + ax.param + "'";
    const bool known =
        std::any_of(info->params.begin(), info->params.end(),
                    [&](const filters::FilterParamInfo& p) { return p.name == ax.param; });
    if (!known) {
      std::string names;
      for (const auto& p : info->params) names += (names.empty() ? "" : ", ") + p.name;
      return usage("filter '" + q.filter + "': unknown parameter '" + ax.param +
                   "' (known: " + (names.empty() ? "none" : names) + ")");
    }
    if (a == 1 && q.axes[0].param == ax.param) return usage(what + " is given twice");
    if (q.base_params.count(ax.param)) return usage(what + " is also a fixed parameter");
    if (ax.n < 1)
      return usage(what + ": the number of values must be >= 1, got " + std::to_string(ax.n));
    if (!std::isfinite(ax.lo) || !std::isfinite(ax.hi))
      return usage(what + ": bounds must be finite");
    if (ax.log && !(ax.lo > 0.0 && ax.hi > 0.0))
      return usage(what + ": a log grid needs bounds > 0, got " + fmt(ax.lo) + ":" + fmt(ax.hi));
    for (double v : ax.values()) {
      auto p = q.base_params;
      p[ax.param] = v;
      if (auto c = filters::checkFilterParams(q.filter, p); !c)
        return usage(what + ": " + c.error().message);
    }
  }
  if (q.metric == "thesis") {
    if (q.protocol.empty()) return usage("the thesis metric needs a protocol");
    auto pr = protocols::findProtocol(q.protocol);
    if (!pr) return usage(pr.error().message);
    if (pr->axis != "roll" && pr->axis != "pitch")
      return usage("protocol '" + q.protocol + "' has no evaluated angle (method " + pr->method +
                   "): the thesis metric needs a roll or pitch evaluation protocol");
  } else if (q.metric != "broad") {
    return usage("metric '" + q.metric + "': expected broad or thesis");
  }
  return {};
}

Result<TuneResult> tuneFilter(const TuneRequest& q, const std::vector<Recording>& inputs,
                              const ProgressFn& progress, const std::atomic<bool>* cancel) {
  if (auto c = checkTuneRequest(q); !c) return std::unexpected(c.error());
  if (inputs.empty()) return fail(ErrorKind::Usage, "tuning needs at least one recording");
  const bool broad = q.metric == "broad";
  for (std::size_t i = 0; i < inputs.size(); ++i) {
    const Recording& r = inputs[i];
    if (broad && (r.ref_q_ES.size() != r.n() || r.movement.size() != r.n()))
      return fail(
          ErrorKind::Format,
          recordingName(r, i) + ": no reference orientation and movement mask for the BROAD metric",
          Where(r.source_path));
  }

  TuneResult res;
  res.filter = q.filter;
  res.metric = q.metric;
  res.axes = q.axes;
  std::vector<std::vector<double>> values;
  std::size_t n_points = 1;
  for (const TuneAxis& a : q.axes) {
    values.push_back(a.values());
    n_points *= values.back().size();
  }
  res.grid.resize(n_points);
  const std::size_t n_runs = n_points * inputs.size();

  std::mutex mutex;  // guards `failure`, `done` and the progress callback
  std::optional<Error> failure;
  std::size_t done = 0;
  auto cancelled = [&] { return cancel && cancel->load(); };
  // One finished run; false when the tuning is to stop.
  auto finished = [&](std::size_t runs) {
    std::lock_guard<std::mutex> lock(mutex);
    done += runs;
    if (failure) return false;
    if (cancelled() || (progress && !progress(done, n_runs))) {
      failure = Error("tuning cancelled", ErrorKind::Cancelled);
      return false;
    }
    return true;
  };
  auto setFailure = [&](Error e) {
    std::lock_guard<std::mutex> lock(mutex);
    if (!failure) failure = std::move(e);
    return false;
  };
  // Cancels a running filter between its progress calls.
  const filters::ProgressFn inner = [&](std::size_t, std::size_t) {
    std::lock_guard<std::mutex> lock(mutex);
    return !failure && !cancelled();
  };

  if (broad) {
    runJobs(n_points, [&](std::size_t k) {
      TunePoint& pt = res.grid[k];
      auto params = pointParams(q.axes, values, k, &pt.params);
      for (const auto& [key, v] : q.base_params) params[key] = v;
      for (std::size_t i = 0; i < inputs.size(); ++i) {
        auto est = filters::runFilter(q.filter, params, inputs[i], q.init, inner);
        if (!est) {
          if (cancelled()) return setFailure(Error("tuning cancelled", ErrorKind::Cancelled));
          return setFailure(Error(recordingName(inputs[i], i) + ": " + est.error().message,
                                  est.error().kind, est.error().where));
        }
        auto e = filters::broadErrors(*est, inputs[i]);
        if (!e) return setFailure(e.error());
        pt.rmse_deg.push_back(e->inclination_rmse_deg);
        if (!finished(1)) return false;
      }
      return true;
    });
  } else {
    auto protocol = protocols::findProtocol(q.protocol);
    if (!protocol) return fail(ErrorKind::Usage, protocol.error().message);
    std::vector<EvaluationInput> ev_inputs;
    ev_inputs.reserve(inputs.size());
    for (std::size_t i = 0; i < inputs.size(); ++i)
      ev_inputs.push_back({inputs[i], "recording " + std::to_string(i + 1), 1});
    const bool roll = protocol->axis == "roll";
    runJobs(n_points, [&](std::size_t k) {
      TunePoint& pt = res.grid[k];
      auto params = pointParams(q.axes, values, k, &pt.params);
      for (const auto& [key, v] : q.base_params) params[key] = v;
      EvaluationOptions eo;
      eo.filters = {{q.filter, params}};
      eo.init = q.init;
      eo.threads = 1;
      eo.progress = [&](double, const std::string&) { return inner(0, 0); };
      auto r = evaluate(ev_inputs, *protocol, eo);
      if (!r) {
        if (r.error().kind == ErrorKind::Cancelled || cancelled())
          return setFailure(Error("tuning cancelled", ErrorKind::Cancelled));
        return setFailure(r.error());
      }
      std::vector<double> sum(inputs.size(), 0.0);
      std::vector<std::size_t> count(inputs.size(), 0);
      for (const StepErrorRow& row : r->steps) {
        if (row.input >= inputs.size()) continue;
        const double e = roll ? row.error.roll_err_deg : row.error.pitch_err_deg;
        sum[row.input] += e * e;
        ++count[row.input];
      }
      for (std::size_t i = 0; i < inputs.size(); ++i) {
        if (count[i] == 0)
          return setFailure(Error(
              recordingName(inputs[i], i) + ": no step errors for protocol '" + q.protocol + "'",
              ErrorKind::Protocol, Where(inputs[i].source_path)));
        pt.rmse_deg.push_back(std::sqrt(sum[i] / static_cast<double>(count[i])));
      }
      return finished(inputs.size());
    });
  }
  if (failure) return std::unexpected(*failure);
  if (cancelled()) return fail(ErrorKind::Cancelled, "tuning cancelled");

  double best = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < res.grid.size(); ++k) {
    TunePoint& pt = res.grid[k];
    double s = 0.0;
    for (double v : pt.rmse_deg) s += v;
    pt.mean_rmse_deg = s / static_cast<double>(pt.rmse_deg.size());
    if (pt.mean_rmse_deg < best) {
      best = pt.mean_rmse_deg;
      res.best = k;
    }
  }
  return res;
}

}  // namespace gimballab::core::evaluation
