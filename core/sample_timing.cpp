#include "core/sample_timing.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace gimballab::core {

double medianStep(const std::vector<double>& t) {
  std::vector<double> d;
  d.reserve(t.size());
  for (std::size_t i = 1; i < t.size(); ++i) {
    const double s = t[i] - t[i - 1];
    if (s > 0.0 && std::isfinite(s)) d.push_back(s);
  }
  if (d.empty()) return 0.0;
  const auto mid = d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2);
  std::nth_element(d.begin(), mid, d.end());
  return *mid;
}

namespace {

/// The nominal step of `rec` for `rate_hz` (0: the recording's), else its median step.
double nominalStep(const Recording& rec, double rate_hz) {
  const double r = rate_hz > 0.0 && std::isfinite(rate_hz) ? rate_hz : rec.rate_hz;
  if (r > 0.0 && std::isfinite(r)) return 1.0 / r;
  return medianStep(rec.t_s);
}

bool isNominal(double step, double nominal) { return std::abs(step - nominal) <= kStepTolerance * nominal; }

std::string num(double v, int prec) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", prec, v);
  return buf;
}

std::string fileOf(const Recording& rec) { return rec.source_path.empty() ? std::string("recording") : rec.source_path; }

}  // namespace

SampleTiming analyseTiming(const Recording& rec, double rate_hz) {
  SampleTiming out;
  const std::vector<double>& t = rec.t_s;
  const double nominal = nominalStep(rec, rate_hz);
  const double given = rate_hz > 0.0 && std::isfinite(rate_hz) ? rate_hz : rec.rate_hz;
  out.nominal_rate_hz = given > 0.0 && std::isfinite(given) ? given : nominal > 0.0 ? 1.0 / nominal : 0.0;
  out.measured_rate_hz = rateFromTimeStamps(t, kRegularIntervalFactor, 0.0);
  out.steps = t.size() < 2 ? 0 : t.size() - 1;
  if (!(nominal > 0.0)) {
    // No two stamps increase: every step is non-increasing.
    for (std::size_t i = 1; i < t.size(); ++i)
      if (!(t[i] > t[i - 1])) {
        if (out.non_increasing++ == 0) out.first_non_increasing = i;
      }
    out.uniform = out.non_increasing == 0;
    return out;
  }
  // Steps are taken from the latest time so far: after a stamp that goes back, the next one is
  // judged against the time already reached (no phantom gap behind a wrong stamp), and shared
  // with the samples whose stamps did not increase (they took a slot of it).
  double latest = t.empty() ? 0.0 : t[0];
  std::size_t pending = 0;
  for (std::size_t i = 1; i < t.size(); ++i) {
    const double s = t[i] - latest;
    if (!(s > 0.0) || !std::isfinite(s)) {
      out.uniform = false;
      if (out.non_increasing++ == 0) out.first_non_increasing = i;
      ++pending;
      continue;
    }
    latest = t[i];
    const std::size_t shared = pending;
    pending = 0;
    // After samples whose stamps did not increase, a step of one nominal interval (they were
    // extra samples, as a repeated NilsPod counter) or of one per sample (they took a slot)
    // is regular.
    const double per = s / static_cast<double>(shared + 1);
    if (isNominal(per, nominal) || (shared > 0 && isNominal(s, nominal))) continue;
    out.uniform = false;
    if (per > kRegularIntervalFactor * nominal) {
      TimingGap g;
      g.index = i;
      g.start_s = t[i] - s;
      g.span_s = s;
      const double k = std::round(s / nominal) - 1.0 - static_cast<double>(shared);
      g.missing = k > 0.0 ? static_cast<std::size_t>(std::min(k, 1e15)) : 0;
      ++out.gaps;
      out.missing_samples += g.missing;
      if (s > out.longest_gap_s) {
        out.longest_gap_s = s;
        out.longest_gap_index = i;
      }
      out.gap_list.push_back(g);
      continue;
    }
    ++out.irregular_steps;
    if (per < nominal / kRegularIntervalFactor) ++out.short_steps;
  }
  return out;
}

std::vector<Warning> timingWarnings(const Recording& rec, const SampleTiming& tm, std::size_t max_listed,
                                    const std::string& file_name) {
  std::vector<Warning> w;
  const std::string file = file_name.empty() ? fileOf(rec) : file_name;
  const auto tAt = [&](std::size_t i) { return i < rec.t_s.size() ? rec.t_s[i] : 0.0; };
  if (tm.gaps > 0) {
    w.push_back({WarningKind::SamplesLost,
                 file + ": " + std::to_string(tm.gaps) + (tm.gaps == 1 ? " gap" : " gaps") +
                     " in the time stamps, " + std::to_string(tm.missing_samples) +
                     " samples missing at " + num(tm.nominal_rate_hz, 3) + " Hz; longest " +
                     num(tm.longest_gap_s, 4) + " s before sample " + std::to_string(tm.longest_gap_index) +
                     " (t = " + num(tAt(tm.longest_gap_index), 4) + " s); results use the time stamps",
                 {file, tm.longest_gap_index, "t"}});
    for (std::size_t k = 0; k < tm.gap_list.size() && k < max_listed; ++k) {
      const TimingGap& g = tm.gap_list[k];
      w.push_back({WarningKind::SamplesLost,
                   file + ": gap of " + num(g.span_s, 4) + " s (" + std::to_string(g.missing) +
                       (g.missing == 1 ? " sample" : " samples") + " missing) between samples " + std::to_string(g.index - 1) + " and " +
                       std::to_string(g.index) + " (t = " + num(g.start_s, 4) + " s)",
                   {file, g.index, "t"}});
    }
    if (tm.gap_list.size() > max_listed)
      w.push_back({WarningKind::SamplesLost,
                   file + ": " + std::to_string(tm.gap_list.size() - max_listed) + " more gaps",
                   {file, std::nullopt, "t"}});
  }
  if (tm.non_increasing > 0) {
    const std::size_t i = tm.first_non_increasing;
    w.push_back({WarningKind::Timing,
                 file + ": time does not increase at sample " + std::to_string(i) + " (" +
                     num(i > 0 ? tAt(i - 1) : 0.0, 6) + " s -> " + num(tAt(i), 6) + " s)" +
                     (tm.non_increasing > 1 ? "; " + std::to_string(tm.non_increasing) + " such steps in all" : std::string()) +
                     "; no time passes there",
                 {file, i, "t"}});
  }
  if (tm.irregular_steps > 0)
    w.push_back({WarningKind::Timing,
                 file + ": " + std::to_string(tm.irregular_steps) + " of " + std::to_string(tm.steps) +
                     " time steps are off the nominal " + num(tm.nominal_rate_hz, 3) + " Hz by more than " +
                     num(kStepTolerance * 100.0, 1) + " % (" + std::to_string(tm.short_steps) +
                     " shorter than " + num(100.0 / kRegularIntervalFactor, 0) +
                     " % of it; measured rate " + num(tm.measured_rate_hz, 3) +
                     " Hz); results use the time stamps",
                 {file, std::nullopt, "t"}});
  return w;
}

std::string timingSummary(const SampleTiming& tm) {
  std::string s;
  if (tm.uniform) {
    s = "uniform";
  } else {
    s = std::to_string(tm.gaps) + (tm.gaps == 1 ? " gap, " : " gaps, ") + std::to_string(tm.missing_samples) +
        " samples missing";
    if (tm.gaps > 0) s += ", longest " + num(tm.longest_gap_s, 4) + " s before sample " + std::to_string(tm.longest_gap_index);
    if (tm.irregular_steps > 0) s += "; " + std::to_string(tm.irregular_steps) + " irregular steps";
    if (tm.non_increasing > 0) s += "; " + std::to_string(tm.non_increasing) + " non-increasing";
  }
  return s + " (" + num(tm.measured_rate_hz, 3) + " Hz measured)";
}

void addTimingWarnings(Recording& rec, const std::string& file) {
  const SampleTiming tm = analyseTiming(rec);
  if (tm.uniform) return;
  bool lost = false, timing = false;
  for (const Warning& w : rec.warnings) {
    lost = lost || w.kind == WarningKind::SamplesLost;
    timing = timing || w.kind == WarningKind::Timing;
  }
  for (Warning& w : timingWarnings(rec, tm, 5, file)) {
    if (lost && w.kind == WarningKind::SamplesLost) continue;
    if (timing && w.kind == WarningKind::Timing) continue;
    rec.warnings.push_back(std::move(w));
  }
}

std::vector<double> sampleSteps(const Recording& rec, double rate_hz) {
  const std::vector<double>& t = rec.t_s;
  const double nominal = nominalStep(rec, rate_hz);
  if (!(nominal > 0.0) || t.size() < 2) return {};
  std::size_t i = 1;
  for (; i < t.size(); ++i)
    if (!isNominal(t[i] - t[i - 1], nominal)) break;
  if (i == t.size()) return {};
  std::vector<double> steps(t.size(), nominal);
  double latest = t[i - 1];
  for (; i < t.size(); ++i) {
    const double s = t[i] - latest;
    if (t[i] > latest) latest = t[i];
    if (isNominal(s, nominal)) continue;
    steps[i] = s > 0.0 && std::isfinite(s) ? s : 0.0;
  }
  return steps;
}

std::vector<double> integrationWeights(const std::vector<double>& steps, double nominal_step_s, std::size_t begin,
                                       std::size_t end) {
  if (steps.empty() || end <= begin || end > steps.size()) return {};
  bool all_nominal = true;
  for (std::size_t i = begin + 1; i < end && all_nominal; ++i) all_nominal = steps[i] == nominal_step_s;
  if (all_nominal) return {};
  // At the range's ends the step inside the range stands for the one outside it (what lies
  // beyond the range is not part of it).
  const double first = end - begin > 1 ? steps[begin + 1] : nominal_step_s;
  const double last = end - begin > 1 ? steps[end - 1] : nominal_step_s;
  std::vector<double> w(end - begin);
  for (std::size_t i = begin; i < end; ++i) {
    const double before = i == begin ? first : steps[i];
    const double after = i + 1 == end ? last : steps[i + 1];
    w[i - begin] = 0.5 * (before + after);
  }
  return w;
}

}  // namespace gimballab::core
