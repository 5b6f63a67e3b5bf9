#include "core/evaluation/evaluation.hpp"

#include <algorithm>
#include <atomic>
#include <charconv>
#include <cmath>
#include <mutex>
#include <set>
#include <thread>

#include "core/filters/filter_registry.hpp"

namespace gimballab::core::evaluation {

namespace {

using protocols::Protocol;

bool isStepsMethod(const std::string& m) { return m == "steps18" || m == "defined-steps"; }

/// Runs fn(i) for i in [0, n) on up to `threads` std::threads (the caller's thread included).
template <class Fn>
void parallelFor(std::size_t n, unsigned threads, Fn&& fn) {
  const std::size_t workers = std::max<std::size_t>(1, std::min<std::size_t>(threads, n));
  std::atomic<std::size_t> next{0};
  auto work = [&] {
    for (std::size_t i = next++; i < n; i = next++) fn(i);
  };
  std::vector<std::thread> pool;
  pool.reserve(workers - 1);
  for (std::size_t w = 1; w < workers; ++w) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
}

std::string inputName(const EvaluationInput& in, std::size_t i) {
  if (!in.recording.source_path.empty()) return in.recording.source_path;
  return "input " + std::to_string(i + 1) + " (sensor '" + in.sensor + "', repetition " +
         std::to_string(in.repetition) + ")";
}

/// Mean and STD (N-1) of acc_z / g over [r.start, r.end).
void zStats(const Recording& rec, SampleRange r, double& mean_g, double& std_g) {
  mean_g = std_g = 0.0;
  const std::size_t n = r.size();
  if (n == 0) return;
  double s = 0.0;
  for (std::size_t k = r.start; k < r.end; ++k) s += rec.acc_m_s2[k].z();
  const double m = s / static_cast<double>(n);
  double v = 0.0;
  for (std::size_t k = r.start; k < r.end; ++k)
    v += (rec.acc_m_s2[k].z() - m) * (rec.acc_m_s2[k].z() - m);
  mean_g = m / math::kGravity_m_s2;
  std_g = n > 1 ? std::sqrt(v / static_cast<double>(n - 1)) / math::kGravity_m_s2 : 0.0;
}

/// Outcome of one recording x filter run.
struct JobResult {
  std::optional<Error> error;
  SectionsFound sections;            // thesis detector only
  std::vector<StepErrorDeg> errors;  // steps methods
  YAxisStats y;                      // construction-y
};

/// Prepared recording: calibrated copy (if any) and rest sections.
struct Prepared {
  std::optional<Recording> calibrated;
  const Recording* rec = nullptr;
  std::vector<SampleRange> rest;
  std::optional<Error> error;
};

void putNumber(std::string& line, double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof(buf), v);
  line.append(buf, r.ptr);
}

std::string csvField(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) {
    if (c == '"') q += '"';
    q += c;
  }
  return q + '"';
}

nlohmann::json statsJson(const ErrorStats& s) {
  return {{"rmse_mean_deg", s.rmse_mean_deg},
          {"rmse_std_deg", s.rmse_std_deg},
          {"mae_deg", s.mae_deg},
          {"mean_deg", s.mean_deg},
          {"std_deg", s.std_deg},
          {"max_abs_deg", s.max_abs_deg},
          {"per_step_rmse_deg", s.per_step_rmse_deg}};
}

}  // namespace

std::vector<std::string> EvaluationOptions::validate() const {
  std::vector<std::string> p;
  if (filters.empty()) p.push_back("no filter given");
  std::set<std::string> seen;
  for (const auto& f : filters) {
    if (!seen.insert(f.name).second) p.push_back("filter '" + f.name + "' given twice");
    if (auto c = filters::checkFilterParams(f.name, f.params); !c) p.push_back(c.error().message);
  }
  for (const auto& s : thesis.validate()) p.push_back("thesis sections: " + s);
  for (const auto& s : rest.validate()) p.push_back("rest sections: " + s);
  if (calibration)
    for (const auto& s : calibration->validate()) p.push_back("calibration: " + s);
  for (const auto& [label, cal] : sensor_calibrations)
    for (const auto& s : cal.validate()) p.push_back("calibration of sensor '" + label + "': " + s);
  return p;
}

Result<EvaluationResult> evaluate(const std::vector<EvaluationInput>& inputs,
                                  const Protocol& protocol, const EvaluationOptions& options) {
  if (const auto probs = options.validate(); !probs.empty())
    return fail("evaluation options: " + probs.front());
  if (inputs.empty()) return fail("evaluation: no recordings given");
  const std::string& method = protocol.method;
  const bool steps_method = isStepsMethod(method);
  if (!steps_method && method != "construction-z" && method != "construction-y")
    return fail(
        "protocol '" + protocol.name + "': method '" + method +
        "' is not evaluated (expected steps18, defined-steps, construction-z or construction-y)");
  const std::vector<std::size_t> static_idx = protocol.staticSteps();
  if (static_idx.size() < 2)
    return fail("protocol '" + protocol.name + "': needs at least 2 static steps, has " +
                std::to_string(static_idx.size()));
  if (method == "construction-z" && static_idx.size() != 3)
    return fail("protocol '" + protocol.name +
                "': construction-z needs 3 static steps (rest, turns, rest, turns, rest)");

  EvaluationResult res;
  res.protocol = protocol.name;
  res.method = method;
  res.axis = protocol.axis;
  res.section_method = options.sections;
  res.aggregation = options.aggregation;
  for (const auto& f : options.filters) res.filters.push_back(f.name);
  for (const auto& in : inputs)
    if (std::find(res.sensors.begin(), res.sensors.end(), in.sensor) == res.sensors.end())
      res.sensors.push_back(in.sensor);

  const unsigned threads =
      options.threads ? options.threads : std::max(1u, std::thread::hardware_concurrency());
  const std::size_t nin = inputs.size(), nf = options.filters.size();
  const bool z_check = method == "construction-z";
  const bool need_rest = z_check || (steps_method && options.sections == SectionMethod::Rest);
  const bool run_filters = !z_check;

  // Progress: samples through the filters (plus one unit per recording for preparation).
  std::size_t total_units = nin;
  if (run_filters)
    for (const auto& in : inputs) total_units += in.recording.n() * nf;
  std::atomic<std::size_t> done_units{0};
  std::atomic<bool> cancelled{false};
  std::mutex progress_mutex;
  auto report = [&](std::size_t add, const std::string& stage) {
    const std::size_t d = done_units += add;
    if (!options.progress || cancelled) return;
    std::lock_guard<std::mutex> lock(progress_mutex);
    if (!options.progress(
            static_cast<double>(d) / static_cast<double>(std::max<std::size_t>(1, total_units)),
            stage))
      cancelled = true;
  };

  // Phase 1: calibration, unit check, rest sections.
  std::vector<Prepared> prep(nin);
  parallelFor(nin, threads, [&](std::size_t i) {
    Prepared& p = prep[i];
    if (cancelled) return;
    const EvaluationInput& in = inputs[i];
    const calibration::CalibrationInfo* cal = nullptr;
    if (auto it = options.sensor_calibrations.find(in.sensor);
        it != options.sensor_calibrations.end())
      cal = &it->second;
    else if (options.calibration)
      cal = &*options.calibration;
    if (cal) {
      auto c = calibration::applyCalibration(in.recording, *cal);
      if (!c) {
        p.error = Error{inputName(in, i) + ": calibration: " + c.error().message};
        return;
      }
      p.calibrated = std::move(*c);
      p.rec = &*p.calibrated;
    } else {
      p.rec = &in.recording;
    }
    if (const std::string bad = p.rec->checkConsistent(); !bad.empty()) {
      p.error = Error{inputName(in, i) + ": " + bad};
      return;
    }
    if (p.rec->n() < 2) {
      p.error =
          Error{inputName(in, i) + ": recording has " + std::to_string(p.rec->n()) + " samples"};
      return;
    }
    if (!p.rec->units.isSi()) {
      p.error = Error{inputName(in, i) + ": data in " + p.rec->units.acc + " / " +
                      p.rec->units.gyr + ", need m/s^2 and rad/s: give the sensor's calibration"};
      return;
    }
    if (need_rest) {
      p.rest = detectRestSections(*p.rec, options.rest);
      if (auto c = checkSectionCount(p.rest, protocol, SectionMethod::Rest, inputName(in, i)); !c)
        p.error = c.error();
    }
    report(1, "prepare");
  });
  if (cancelled) return fail("evaluation cancelled");
  for (const auto& p : prep)
    if (p.error) return std::unexpected(*p.error);
  for (std::size_t i = 0; i < nin; ++i) {
    const Recording& r = *prep[i].rec;
    for (const auto& w : r.warnings) res.diagnostics.push_back(inputName(inputs[i], i) + ": " + w);
    if (prep[i].calibrated)
      res.diagnostics.push_back(inputName(inputs[i], i) + ": calibration applied");
  }

  if (z_check) {
    for (std::size_t i = 0; i < nin; ++i) {
      const auto& rest = prep[i].rest;
      ZTurnStats z;
      z.input = i;
      z.sensor = inputs[i].sensor;
      z.repetition = inputs[i].repetition;
      z.inner_turns = {rest[0].end, rest[1].start};
      z.bearing_turns = {rest[1].end, rest[2].start};
      zStats(*prep[i].rec, z.inner_turns, z.inner_mean_g, z.inner_std_g);
      zStats(*prep[i].rec, z.bearing_turns, z.bearing_mean_g, z.bearing_std_g);
      res.z_turns.push_back(z);
      SectionsFound sf;
      sf.input = i;
      sf.ranges = rest;
      for (std::size_t s : static_idx) sf.step_ids.push_back(protocol.steps[s].id);
      res.sections.push_back(std::move(sf));
    }
    return res;
  }

  // Expected orientations of the static steps.
  std::vector<Quat> expected;
  std::vector<double> dial_deg;
  std::vector<std::string> step_ids;
  for (std::size_t s : static_idx) {
    expected.push_back(protocol.steps[s].expected_q_ES);
    dial_deg.push_back(protocol.steps[s].dials.outer_deg);
    step_ids.push_back(protocol.steps[s].id);
  }

  // Phase 2: every recording x filter.
  std::vector<JobResult> jobs(nin * nf);
  parallelFor(jobs.size(), threads, [&](std::size_t j) {
    const std::size_t i = j / nf, fi = j % nf;
    JobResult& out = jobs[j];
    if (cancelled) return;
    const Recording& rec = *prep[i].rec;
    const FilterSpec& spec = options.filters[fi];
    std::size_t reported = 0;
    const filters::ProgressFn fp = [&](std::size_t d, std::size_t) {
      report(d - reported, spec.name);
      reported = d;
      return !cancelled.load();
    };
    auto q = filters::runFilter(spec.name, spec.params, rec, options.init, fp);
    if (!q) {
      out.error = Error{inputName(inputs[i], i) + ": " + q.error().message};
      return;
    }
    if (method == "construction-y") {
      out.y.input = i;
      out.y.sensor = inputs[i].sensor;
      out.y.repetition = inputs[i].repetition;
      out.y.filter = spec.name;
      for (const Quat& v : *q) {
        out.y.max_abs_qx = std::max(out.y.max_abs_qx, std::abs(v.x()));
        out.y.max_abs_qz = std::max(out.y.max_abs_qz, std::abs(v.z()));
      }
      return;
    }
    const std::vector<SampleRange>* ranges = &prep[i].rest;
    if (options.sections == SectionMethod::Thesis) {
      const double fs = rec.rate_hz > 0.0
                            ? rec.rate_hz
                            : static_cast<double>(rec.n() - 1) / std::max(1e-9, rec.duration_s());
      ThesisSectionDetection det =
          detectSectionsThesis(*q, fs, options.thesis, protocol.static_margin_samples);
      if (auto c = checkSectionCount(det.sections, protocol, SectionMethod::Thesis,
                                     inputName(inputs[i], i) + ", filter '" + spec.name + "'");
          !c) {
        out.error = c.error();
        return;
      }
      out.sections.input = i;
      out.sections.filter = spec.name;
      out.sections.ranges = std::move(det.sections);
      out.sections.peaks = std::move(det.peaks);
      out.sections.step_ids = step_ids;
      ranges = &out.sections.ranges;
    }
    std::vector<Quat> means;
    means.reserve(ranges->size());
    for (const SampleRange& r : *ranges)
      means.push_back(math::quaternionMean(std::span<const Quat>(q->data() + r.start, r.size())));
    out.errors = method == "steps18" ? steps18Errors(means, expected)
                                     : definedStepsErrors(means, expected, dial_deg);
  });
  if (cancelled) return fail("evaluation cancelled");
  for (const auto& jr : jobs)
    if (jr.error) return std::unexpected(*jr.error);

  if (method == "construction-y") {
    for (const auto& jr : jobs) res.y_axis.push_back(jr.y);
    return res;
  }

  // Sections found.
  for (std::size_t i = 0; i < nin; ++i) {
    if (options.sections == SectionMethod::Rest) {
      SectionsFound sf;
      sf.input = i;
      sf.ranges = prep[i].rest;
      sf.step_ids = step_ids;
      res.sections.push_back(std::move(sf));
    } else {
      for (std::size_t fi = 0; fi < nf; ++fi) res.sections.push_back(jobs[i * nf + fi].sections);
    }
  }

  // Rows and tables, sensor-major; repetitions in the order given.
  for (const std::string& sensor : res.sensors) {
    std::vector<std::size_t> reps;
    for (std::size_t i = 0; i < nin; ++i)
      if (inputs[i].sensor == sensor) reps.push_back(i);
    for (std::size_t fi = 0; fi < nf; ++fi) {
      TableRow row;
      row.sensor = sensor;
      row.filter = options.filters[fi].name;
      row.n_repetitions = static_cast<int>(reps.size());
      std::vector<std::vector<double>> er, ep, ea;
      for (std::size_t i : reps) {
        const auto& errs = jobs[i * nf + fi].errors;
        er.emplace_back();
        ep.emplace_back();
        ea.emplace_back();
        for (std::size_t s = 0; s < errs.size(); ++s) {
          StepErrorRow sr;
          sr.input = i;
          sr.sensor = sensor;
          sr.repetition = inputs[i].repetition;
          sr.filter = row.filter;
          sr.step = static_cast<int>(s + 1);
          sr.step_id = step_ids[s + 1];
          sr.error = errs[s];
          res.steps.push_back(sr);
          er.back().push_back(errs[s].roll_err_deg);
          ep.back().push_back(errs[s].pitch_err_deg);
          ea.back().push_back(errs[s].angle_err_deg);
        }
        if (row.expected_deg.empty())
          for (const auto& e : errs) row.expected_deg.push_back(e.expected_deg);
      }
      row.n_steps = static_cast<int>(row.expected_deg.size());
      row.roll = aggregateErrors(er, options.aggregation);
      row.pitch = aggregateErrors(ep, options.aggregation);
      row.angle = aggregateErrors(ea, options.aggregation);
      res.table.push_back(std::move(row));
    }
  }
  return res;
}

const TableRow* findRow(const EvaluationResult& r, const std::string& sensor,
                        const std::string& filter) {
  for (const auto& row : r.table)
    if (row.sensor == sensor && row.filter == filter) return &row;
  return nullptr;
}

std::vector<TableRow> combineRollPitch(const EvaluationResult& roll_result,
                                       const EvaluationResult& pitch_result) {
  std::vector<TableRow> out;
  for (const auto& rr : roll_result.table) {
    const TableRow* pr = findRow(pitch_result, rr.sensor, rr.filter);
    if (!pr) continue;
    TableRow row = rr;
    row.pitch = pr->pitch;
    row.n_repetitions = std::min(rr.n_repetitions, pr->n_repetitions);
    out.push_back(std::move(row));
  }
  return out;
}

nlohmann::json resultToJson(const EvaluationResult& r,
                            const std::vector<std::string>& input_names) {
  nlohmann::json j;
  j["protocol"] = r.protocol;
  j["method"] = r.method;
  j["axis"] = r.axis;
  j["sections_method"] = sectionMethodName(r.section_method);
  j["aggregation"] = aggregationName(r.aggregation);
  j["aggregation_description"] = r.aggregation == Aggregation::Steps
                                     ? "rmse_*: mean over steps of the per-step RMSE over "
                                       "repetitions; std_*: STD (N-1) of those per-step RMSEs"
                                     : "rmse_*: mean over repetitions of the per-repetition RMSE "
                                       "over steps; std_*: STD (N-1) of those RMSEs";
  j["filters"] = r.filters;
  j["sensors"] = r.sensors;
  nlohmann::json tables = nlohmann::json::array();
  for (const auto& row : r.table) {
    tables.push_back({{"sensor", row.sensor},
                      {"filter", row.filter},
                      {"aggregation", aggregationName(r.aggregation)},
                      {"n_repetitions", row.n_repetitions},
                      {"n_steps", row.n_steps},
                      {"rmse_roll_deg", row.roll.rmse_mean_deg},
                      {"rmse_pitch_deg", row.pitch.rmse_mean_deg},
                      {"std_roll_deg", row.roll.rmse_std_deg},
                      {"std_pitch_deg", row.pitch.rmse_std_deg},
                      {"rmse_angle_deg", row.angle.rmse_mean_deg},
                      {"std_angle_deg", row.angle.rmse_std_deg},
                      {"roll", statsJson(row.roll)},
                      {"pitch", statsJson(row.pitch)},
                      {"angle", statsJson(row.angle)}});
  }
  j["tables"] = tables;
  nlohmann::json series = nlohmann::json::array();
  for (const auto& row : r.table)
    series.push_back({{"sensor", row.sensor},
                      {"filter", row.filter},
                      {"expected_deg", row.expected_deg},
                      {"rmse_roll_deg", row.roll.per_step_rmse_deg},
                      {"rmse_pitch_deg", row.pitch.per_step_rmse_deg},
                      {"rmse_angle_deg", row.angle.per_step_rmse_deg}});
  j["per_step"] = series;
  nlohmann::json secs = nlohmann::json::array();
  for (const auto& s : r.sections) {
    nlohmann::json ranges = nlohmann::json::array();
    for (std::size_t k = 0; k < s.ranges.size(); ++k)
      ranges.push_back({{"step_id", k < s.step_ids.size() ? s.step_ids[k] : std::string()},
                        {"start", s.ranges[k].start},
                        {"end", s.ranges[k].end}});
    nlohmann::json e = {
        {"input", s.input}, {"filter", s.filter}, {"ranges", ranges}, {"peaks", s.peaks}};
    if (s.input < input_names.size()) e["file"] = input_names[s.input];
    secs.push_back(e);
  }
  j["sections"] = secs;
  if (!r.z_turns.empty()) {
    nlohmann::json z = nlohmann::json::array();
    for (const auto& t : r.z_turns)
      z.push_back({{"sensor", t.sensor},
                   {"repetition", t.repetition},
                   {"inner_mean_g", t.inner_mean_g},
                   {"inner_std_g", t.inner_std_g},
                   {"bearing_mean_g", t.bearing_mean_g},
                   {"bearing_std_g", t.bearing_std_g},
                   {"inner_turns", {t.inner_turns.start, t.inner_turns.end}},
                   {"bearing_turns", {t.bearing_turns.start, t.bearing_turns.end}}});
    j["construction_z"] = z;
  }
  if (!r.y_axis.empty()) {
    nlohmann::json y = nlohmann::json::array();
    for (const auto& t : r.y_axis)
      y.push_back({{"sensor", t.sensor},
                   {"repetition", t.repetition},
                   {"filter", t.filter},
                   {"max_abs_qx", t.max_abs_qx},
                   {"max_abs_qz", t.max_abs_qz}});
    j["construction_y"] = y;
  }
  j["diagnostics"] = r.diagnostics;
  return j;
}

std::string stepsCsv(const EvaluationResult& r) {
  std::string s =
      "sensor,repetition,filter,step,expected_deg,roll_err_deg,pitch_err_deg,angle_err_deg\n";
  for (const auto& row : r.steps) {
    s += csvField(row.sensor) + ',' + std::to_string(row.repetition) + ',' + csvField(row.filter) +
         ',' + std::to_string(row.step);
    for (double v : {row.error.expected_deg, row.error.roll_err_deg, row.error.pitch_err_deg,
                     row.error.angle_err_deg}) {
      s += ',';
      putNumber(s, v);
    }
    s += '\n';
  }
  return s;
}

std::string summaryCsv(const EvaluationResult& r) {
  std::string s =
      "sensor,filter,rmse_roll_deg,rmse_pitch_deg,std_roll_deg,std_pitch_deg,n_repetitions\n";
  for (const auto& row : r.table) {
    s += csvField(row.sensor) + ',' + csvField(row.filter);
    for (double v : {row.roll.rmse_mean_deg, row.pitch.rmse_mean_deg, row.roll.rmse_std_deg,
                     row.pitch.rmse_std_deg}) {
      s += ',';
      putNumber(s, v);
    }
    s += ',' + std::to_string(row.n_repetitions) + '\n';
  }
  return s;
}

}  // namespace gimballab::core::evaluation
