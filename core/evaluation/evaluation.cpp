#include "core/evaluation/evaluation.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <mutex>
#include <set>
#include <thread>

#include "core/evaluation/evaluation_tables.hpp"
#include "core/filters/filter_registry.hpp"
#include "core/json_text.hpp"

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
  if (gimbal)
    for (const auto& s : gimbal->validate()) p.push_back("gimbal model: " + s);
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
    for (const auto& w : r.warnings) res.diagnostics.push_back(inputName(inputs[i], i) + ": " + w.message);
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
    expected.push_back(referenceQ_ES(protocol.steps[s], options.gimbal));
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

namespace {

/// Reads resultToJson's form; the first problem is kept with the key it concerns.
class JsonReader {
 public:
  explicit JsonReader(std::string where) : where_(std::move(where)) {}
  std::string str(const nlohmann::json& o, const char* key, const std::string& path) {
    if (!o.contains(key) || o.at(key).is_null()) return {};
    if (!o.at(key).is_string()) {
      bad(path + key, "a string");
      return std::string();
    }
    return o.at(key).get<std::string>();
  }
  double num(const nlohmann::json& o, const char* key, const std::string& path) {
    if (!o.contains(key) || o.at(key).is_null()) return 0.0;
    if (!o.at(key).is_number()) {
      bad(path + key, "a number");
      return 0.0;
    }
    return o.at(key).get<double>();
  }
  int integer(const nlohmann::json& o, const char* key, const std::string& path) {
    if (!o.contains(key) || o.at(key).is_null()) return 0;
    if (!o.at(key).is_number_integer()) {
      bad(path + key, "a whole number");
      return 0;
    }
    return o.at(key).get<int>();
  }
  std::vector<double> nums(const nlohmann::json& o, const char* key, const std::string& path) {
    std::vector<double> out;
    for (const auto& v : array(o, key, path)) {
      if (!v.is_number()) {
        bad(path + key, "an array of numbers");
        return std::vector<double>();
      }
      out.push_back(v.get<double>());
    }
    return out;
  }
  std::vector<std::string> strs(const nlohmann::json& o, const char* key, const std::string& path) {
    std::vector<std::string> out;
    for (const auto& v : array(o, key, path)) {
      if (!v.is_string()) {
        bad(path + key, "an array of strings");
        return std::vector<std::string>();
      }
      out.push_back(v.get<std::string>());
    }
    return out;
  }
  const nlohmann::json& array(const nlohmann::json& o, const char* key, const std::string& path) {
    static const nlohmann::json empty = nlohmann::json::array();
    if (!o.contains(key) || o.at(key).is_null()) return empty;
    if (!o.at(key).is_array()) {
      bad(path + key, "an array");
      return empty;
    }
    return o.at(key);
  }
  const nlohmann::json& object(const nlohmann::json& o, const char* key, const std::string& path) {
    static const nlohmann::json empty = nlohmann::json::object();
    if (!o.contains(key) || o.at(key).is_null()) return empty;
    if (!o.at(key).is_object()) {
      bad(path + key, "an object");
      return empty;
    }
    return o.at(key);
  }
  ErrorStats stats(const nlohmann::json& o, const std::string& path) {
    ErrorStats s;
    s.rmse_mean_deg = num(o, "rmse_mean_deg", path);
    s.rmse_std_deg = num(o, "rmse_std_deg", path);
    s.mae_deg = num(o, "mae_deg", path);
    s.mean_deg = num(o, "mean_deg", path);
    s.std_deg = num(o, "std_deg", path);
    s.max_abs_deg = num(o, "max_abs_deg", path);
    s.per_step_rmse_deg = nums(o, "per_step_rmse_deg", path);
    return s;
  }
  void bad(const std::string& key, const char* expected) {
    if (!error)
      error = Error{
          where_ + ": " + key + " is not " + expected, ErrorKind::Format, {where_, {}, key, {}}};
  }
  std::optional<Error> error;

 private:
  std::string where_;
};

std::vector<SampleRange> rangePair(JsonReader& in, const nlohmann::json& o, const char* key,
                                   const std::string& path) {
  const auto v = in.nums(o, key, path);
  if (v.size() != 2 || v[0] < 0 || v[1] < v[0]) return {};
  return {SampleRange{static_cast<std::size_t>(v[0]), static_cast<std::size_t>(v[1])}};
}

}  // namespace

Result<EvaluationResult> resultFromJson(const nlohmann::json& j, const std::string& where) {
  if (!j.is_object())
    return fail(ErrorKind::Format, where + ": an evaluation result must be a JSON object", {where});
  if (!j.contains("protocol") || !j.contains("tables"))
    return fail(ErrorKind::Format, where + ": not an evaluation result (no 'protocol' or 'tables')",
                {where, {}, j.contains("protocol") ? "tables" : "protocol", {}});
  JsonReader in(where);
  EvaluationResult r;
  r.protocol = in.str(j, "protocol", "");
  r.method = in.str(j, "method", "");
  r.axis = in.str(j, "axis", "");
  if (const std::string m = in.str(j, "sections_method", ""); !m.empty()) {
    auto sm = sectionMethodFromName(m);
    if (!sm)
      return fail(ErrorKind::Format, where + ": sections_method: " + sm.error().message,
                  {where, {}, "sections_method", {}});
    r.section_method = *sm;
  }
  if (const std::string a = in.str(j, "aggregation", ""); !a.empty()) {
    auto ag = aggregationFromName(a);
    if (!ag)
      return fail(ErrorKind::Format, where + ": aggregation: " + ag.error().message,
                  {where, {}, "aggregation", {}});
    r.aggregation = *ag;
  }
  r.filters = in.strs(j, "filters", "");
  r.sensors = in.strs(j, "sensors", "");
  const auto& tables = in.array(j, "tables", "");
  for (std::size_t k = 0; k < tables.size(); ++k) {
    const auto& t = tables[k];
    const std::string path = "tables[" + std::to_string(k) + "].";
    if (!t.is_object()) {
      in.bad(path.substr(0, path.size() - 1), "an object");
      break;
    }
    TableRow row;
    row.sensor = in.str(t, "sensor", path);
    row.filter = in.str(t, "filter", path);
    row.n_repetitions = in.integer(t, "n_repetitions", path);
    row.n_steps = in.integer(t, "n_steps", path);
    row.roll = in.stats(in.object(t, "roll", path), path + "roll.");
    row.pitch = in.stats(in.object(t, "pitch", path), path + "pitch.");
    row.angle = in.stats(in.object(t, "angle", path), path + "angle.");
    // The flat keys are what every version wrote; they win over the nested statistics.
    if (t.contains("rmse_roll_deg")) row.roll.rmse_mean_deg = in.num(t, "rmse_roll_deg", path);
    if (t.contains("std_roll_deg")) row.roll.rmse_std_deg = in.num(t, "std_roll_deg", path);
    if (t.contains("rmse_pitch_deg")) row.pitch.rmse_mean_deg = in.num(t, "rmse_pitch_deg", path);
    if (t.contains("std_pitch_deg")) row.pitch.rmse_std_deg = in.num(t, "std_pitch_deg", path);
    if (t.contains("rmse_angle_deg")) row.angle.rmse_mean_deg = in.num(t, "rmse_angle_deg", path);
    if (t.contains("std_angle_deg")) row.angle.rmse_std_deg = in.num(t, "std_angle_deg", path);
    r.table.push_back(std::move(row));
  }
  const auto& series = in.array(j, "per_step", "");
  for (std::size_t k = 0; k < series.size(); ++k) {
    const std::string path = "per_step[" + std::to_string(k) + "].";
    if (!series[k].is_object()) continue;
    const std::string sensor = in.str(series[k], "sensor", path),
                      filter = in.str(series[k], "filter", path);
    for (auto& row : r.table)
      if (row.sensor == sensor && row.filter == filter) {
        row.expected_deg = in.nums(series[k], "expected_deg", path);
        if (row.roll.per_step_rmse_deg.empty())
          row.roll.per_step_rmse_deg = in.nums(series[k], "rmse_roll_deg", path);
        if (row.pitch.per_step_rmse_deg.empty())
          row.pitch.per_step_rmse_deg = in.nums(series[k], "rmse_pitch_deg", path);
        if (row.angle.per_step_rmse_deg.empty())
          row.angle.per_step_rmse_deg = in.nums(series[k], "rmse_angle_deg", path);
      }
  }
  const auto& secs = in.array(j, "sections", "");
  for (std::size_t k = 0; k < secs.size(); ++k) {
    const std::string path = "sections[" + std::to_string(k) + "].";
    if (!secs[k].is_object()) continue;
    SectionsFound sf;
    sf.input = static_cast<std::size_t>(std::max(0, in.integer(secs[k], "input", path)));
    sf.filter = in.str(secs[k], "filter", path);
    for (const auto& v : in.nums(secs[k], "peaks", path))
      sf.peaks.push_back(static_cast<std::size_t>(std::max(0.0, v)));
    const auto& ranges = in.array(secs[k], "ranges", path);
    for (std::size_t m = 0; m < ranges.size(); ++m) {
      const std::string rp = path + "ranges[" + std::to_string(m) + "].";
      if (!ranges[m].is_object()) continue;
      const int a = in.integer(ranges[m], "start", rp), b = in.integer(ranges[m], "end", rp);
      sf.ranges.push_back(
          {static_cast<std::size_t>(std::max(0, a)), static_cast<std::size_t>(std::max(a, b))});
      sf.step_ids.push_back(in.str(ranges[m], "step_id", rp));
    }
    r.sections.push_back(std::move(sf));
  }
  const auto& z = in.array(j, "construction_z", "");
  for (std::size_t k = 0; k < z.size(); ++k) {
    const std::string path = "construction_z[" + std::to_string(k) + "].";
    if (!z[k].is_object()) continue;
    ZTurnStats t;
    t.input = k;
    t.sensor = in.str(z[k], "sensor", path);
    t.repetition = in.integer(z[k], "repetition", path);
    t.inner_mean_g = in.num(z[k], "inner_mean_g", path);
    t.inner_std_g = in.num(z[k], "inner_std_g", path);
    t.bearing_mean_g = in.num(z[k], "bearing_mean_g", path);
    t.bearing_std_g = in.num(z[k], "bearing_std_g", path);
    if (auto v = rangePair(in, z[k], "inner_turns", path); !v.empty()) t.inner_turns = v.front();
    if (auto v = rangePair(in, z[k], "bearing_turns", path); !v.empty())
      t.bearing_turns = v.front();
    r.z_turns.push_back(t);
  }
  const auto& y = in.array(j, "construction_y", "");
  for (std::size_t k = 0; k < y.size(); ++k) {
    const std::string path = "construction_y[" + std::to_string(k) + "].";
    if (!y[k].is_object()) continue;
    YAxisStats t;
    t.sensor = in.str(y[k], "sensor", path);
    t.repetition = in.integer(y[k], "repetition", path);
    t.filter = in.str(y[k], "filter", path);
    t.max_abs_qx = in.num(y[k], "max_abs_qx", path);
    t.max_abs_qz = in.num(y[k], "max_abs_qz", path);
    r.y_axis.push_back(t);
  }
  r.diagnostics = in.strs(j, "diagnostics", "");
  if (in.error) return std::unexpected(*in.error);
  return r;
}

std::string stepsCsv(const EvaluationResult& r) { return csvText(stepErrorTable(r)); }

std::string summaryCsv(const EvaluationResult& r) { return csvText(summaryTable(r)); }

std::vector<InputLabel> inputLabels(const std::vector<EvaluationInput>& inputs) {
  std::vector<InputLabel> out;
  out.reserve(inputs.size());
  for (const auto& in : inputs) out.push_back({in.recording.source_path, in.sensor, in.repetition});
  return out;
}

nlohmann::json summaryJson(const EvaluationResult& r, const std::vector<InputLabel>& inputs) {
  std::vector<std::string> files;
  nlohmann::json labels = nlohmann::json::array();
  for (const auto& in : inputs) {
    files.push_back(in.file);
    labels.push_back({{"sensor", in.sensor}, {"repetition", in.repetition}});
  }
  nlohmann::json j = resultToJson(r, files);
  if (!inputs.empty()) {
    j["files"] = files;
    j["inputs"] = labels;
  }
  return j;
}

Result<void> writeEvaluationFolder(const std::string& dir, const EvaluationResult& r,
                                   const std::vector<InputLabel>& inputs) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec)
    return fail(ErrorKind::Io, dir + ": cannot create the folder (" + ec.message() + ")", {dir});
  const fs::path d(dir);
  if (auto w = writeCsv(stepErrorTable(r), (d / "steps.csv").string()); !w) return w;
  if (auto w = writeCsv(summaryTable(r), (d / "summary.csv").string()); !w) return w;
  return writeTextFileAtomic((d / "summary.json").string(),
                             jsonText(summaryJson(r, inputs), 2) + "\n");
}

}  // namespace gimballab::core::evaluation
