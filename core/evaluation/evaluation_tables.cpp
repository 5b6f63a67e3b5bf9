#include "core/evaluation/evaluation_tables.hpp"

#include "core/json_text.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <set>
#include <utility>

namespace gimballab::core::evaluation {

namespace {

constexpr int kDegDecimals = 3;   // angles in deg
constexpr int kUnitDecimals = 4;  // g and quaternion parts

/// The step of the 18 deg method, deg: the expected angle of the first step in the result.
double stepAngleDeg(const EvaluationResult& r) {
  for (const auto& row : r.table)
    if (!row.expected_deg.empty()) return std::abs(row.expected_deg.front());
  if (!r.steps.empty()) return std::abs(r.steps.front().error.expected_deg);
  return 18.0;
}

std::string axisName(const std::string& axis) {
  return axis == "roll" ? "X_S" : axis == "pitch" ? "Y_S" : axis;
}

/// The intervals of the row of `ci` for this sensor and filter, or nullptr.
const RowIntervals* rowIntervals(const EvaluationIntervals* ci, const TableRow& row) {
  if (!ci) return nullptr;
  for (const auto& ri : ci->rows)
    if (ri.sensor == row.sensor && ri.filter == row.filter) return &ri;
  return nullptr;
}

std::string intervalsNote(const EvaluationIntervals& ci) {
  return "CI: " + formatFixed(ci.params.level_pct, 0) +
         " % bias-corrected expanded percentile bootstrap over the repetitions (" +
         std::to_string(ci.params.n_resamples) + " resamples, seed " +
         std::to_string(ci.params.seed) + ").";
}

ResultTable build(const EvaluationResult& r, const std::string& title,
                  const EvaluationIntervals* ci = nullptr) {
  ResultTable t;
  t.title = title;
  const std::size_t n = evaluatedInputs(r);
  t.notes.push_back(std::to_string(n) + " repetition(s) evaluated.");
  if (!r.z_turns.empty()) {
    t.headers = {"Sensor",
                 "Repetition",
                 "Inner turns: mean acc_z (g)",
                 "STD (g)",
                 "Bearing turns: mean acc_z (g)",
                 "STD (g)"};
    t.keys = {"sensor",      "repetition",     "inner_mean_g",
              "inner_std_g", "bearing_mean_g", "bearing_std_g"};
    for (const auto& z : r.z_turns)
      t.addRow({Cell::label(z.sensor), Cell::integer(z.repetition),
                Cell::number(z.inner_mean_g, kUnitDecimals),
                Cell::number(z.inner_std_g, kUnitDecimals),
                Cell::number(z.bearing_mean_g, kUnitDecimals),
                Cell::number(z.bearing_std_g, kUnitDecimals)});
    t.notes.push_back(
        "Construction check Z (thesis 4.1): STD of acc_z about 0.005 g (inner) and 0.015 g "
        "(bearing) on the "
        "thesis' gimbal.");
  } else if (!r.y_axis.empty()) {
    t.headers = {"Sensor", "Repetition", "Filter", "max |q_x|", "max |q_z|"};
    t.keys = {"sensor", "repetition", "filter", "max_abs_qx", "max_abs_qz"};
    for (const auto& y : r.y_axis)
      t.addRow({Cell::label(y.sensor), Cell::integer(y.repetition), Cell::label(y.filter),
                Cell::number(y.max_abs_qx, kUnitDecimals),
                Cell::number(y.max_abs_qz, kUnitDecimals)});
    t.notes.push_back(
        "Construction check Y (thesis 4.1): ideally only q_w and q_y change; the thesis' gimbal "
        "reached 0.029 "
        "(q_x) and 0.023 (q_z).");
  } else {
    t.headers = {"Sensor",
                 "Filter",
                 "Repetitions",
                 "Steps",
                 "RMSE roll (deg)",
                 "STD roll (deg)",
                 "RMSE pitch (deg)",
                 "STD pitch (deg)",
                 "Worst |error| (deg)"};
    t.keys = {"sensor",         "filter",        "n_repetitions",
              "n_steps",        "rmse_roll_deg", "std_roll_deg",
              "rmse_pitch_deg", "std_pitch_deg", "max_abs_angle_deg"};
    if (ci) {
      // Short headers (the level is in the note): the table stays readable on a page.
      const auto at = t.headers.end() - 1;  // before the worst error
      t.headers.insert(at, {"Roll CI low (deg)", "Roll CI high (deg)", "Pitch CI low (deg)",
                            "Pitch CI high (deg)"});
      t.keys.insert(t.keys.end() - 1, {"rmse_roll_ci_lo_deg", "rmse_roll_ci_hi_deg",
                                       "rmse_pitch_ci_lo_deg", "rmse_pitch_ci_hi_deg"});
    }
    for (const auto& row : r.table) {
      std::vector<Cell> cells = {
          Cell::label(row.sensor), Cell::label(row.filter), Cell::integer(row.n_repetitions),
          Cell::integer(row.n_steps), Cell::number(row.roll.rmse_mean_deg, kDegDecimals),
          Cell::number(row.roll.rmse_std_deg, kDegDecimals),
          Cell::number(row.pitch.rmse_mean_deg, kDegDecimals),
          Cell::number(row.pitch.rmse_std_deg, kDegDecimals)};
      if (ci) {
        const RowIntervals* ri = rowIntervals(ci, row);
        const Interval none;
        for (const Interval& i : {ri ? ri->roll : none, ri ? ri->pitch : none}) {
          cells.push_back(Cell::number(i.lo_deg, kDegDecimals));
          cells.push_back(Cell::number(i.hi_deg, kDegDecimals));
        }
      }
      cells.push_back(Cell::number(row.angle.max_abs_deg, kDegDecimals));
      t.addRow(std::move(cells));
    }
    if (ci) t.notes.push_back(intervalsNote(*ci));
    if (r.method == "steps18")
      t.notes.push_back(
          "Errors: each step's measured rotation between consecutive static orientations, as Euler "
          "angles, minus the " +
          formatFixed(stepAngleDeg(r), 0) + "° step.");
    else if (r.method == "defined-steps")
      t.notes.push_back(
          "Errors: rotation from each step's expected orientation to the estimate, as Euler "
          "angles.");
    t.notes.push_back(r.aggregation == Aggregation::Steps
                          ? "RMSE: the RMSE of each step over the repetitions, then the mean over "
                            "the steps; STD: "
                            "STD (N-1) of those per-step RMSEs."
                          : "RMSE: the RMSE over the steps of each repetition, then the mean over "
                            "the repetitions; "
                            "STD: STD (N-1) of those RMSEs.");
    t.notes.push_back(
        "Roll and pitch are the Euler ZYX angles of the error rotation (about X_S and Y_S); worst "
        "|error| is the largest geodesic angle of a step. Static sections: " +
        std::string(sectionMethodName(r.section_method)) + " detector.");
  }
  for (const auto& d : r.diagnostics) t.notes.push_back(d);
  return t;
}

}  // namespace

std::size_t evaluatedInputs(const EvaluationResult& r) {
  if (!r.z_turns.empty()) return r.z_turns.size();
  std::set<std::pair<std::string, int>> reps;
  for (const auto& y : r.y_axis) reps.insert({y.sensor, y.repetition});
  for (const auto& s : r.steps) reps.insert({s.sensor, s.repetition});
  if (!reps.empty()) return reps.size();
  std::set<std::size_t> inputs;
  for (const auto& s : r.sections) inputs.insert(s.input);
  if (!inputs.empty()) return inputs.size();
  std::map<std::string, int> per_sensor;
  for (const auto& row : r.table)
    per_sensor[row.sensor] = std::max(per_sensor[row.sensor], row.n_repetitions);
  std::size_t n = 0;
  for (const auto& [sensor, count] : per_sensor) n += static_cast<std::size_t>(count);
  return n;
}

ResultTable evaluationTable(const EvaluationResult& r, const protocols::Protocol& protocol) {
  std::string title =
      protocol.title.empty() ? r.protocol : protocol.title + " (" + r.protocol + ")";
  return build(r, title);
}

ResultTable evaluationTable(const EvaluationResult& r) {
  std::string title = r.protocol;
  if (!r.axis.empty() && (r.method == "steps18" || r.method == "defined-steps"))
    title += " (" + r.method + ", " + r.axis + " about " + axisName(r.axis) + ")";
  return build(r, title);
}

ResultTable evaluationTable(const EvaluationResult& r, const protocols::Protocol& protocol,
                            const EvaluationIntervals& ci) {
  std::string title =
      protocol.title.empty() ? r.protocol : protocol.title + " (" + r.protocol + ")";
  return build(r, title, &ci);
}

ResultTable evaluationTable(const EvaluationResult& r, const EvaluationIntervals& ci) {
  std::string title = r.protocol;
  if (!r.axis.empty() && (r.method == "steps18" || r.method == "defined-steps"))
    title += " (" + r.method + ", " + r.axis + " about " + axisName(r.axis) + ")";
  return build(r, title, &ci);
}

ResultTable summaryTable(const EvaluationResult& r, const EvaluationIntervals& ci) {
  ResultTable t = summaryTable(r);
  t.headers.insert(t.headers.end(), {"RMSE roll CI low (deg)", "RMSE roll CI high (deg)",
                                     "RMSE pitch CI low (deg)", "RMSE pitch CI high (deg)"});
  t.keys.insert(t.keys.end(), {"rmse_roll_ci_lo_deg", "rmse_roll_ci_hi_deg",
                               "rmse_pitch_ci_lo_deg", "rmse_pitch_ci_hi_deg"});
  for (std::size_t i = 0; i < r.table.size() && i < t.rows.size(); ++i) {
    const RowIntervals* ri = rowIntervals(&ci, r.table[i]);
    const Interval none;
    for (const Interval& iv : {ri ? ri->roll : none, ri ? ri->pitch : none})
      for (const double v : {iv.lo_deg, iv.hi_deg}) {
        const Cell c = Cell::number(v, kDegDecimals);
        t.rows[i].push_back(c.text);
        t.values[i].push_back(c.value);
      }
  }
  t.notes.push_back(intervalsNote(ci));
  return t;
}

ResultTable comparisonTable(const EvaluationIntervals& ci) {
  ResultTable t;
  const std::string level = formatFixed(ci.params.level_pct, 0) + " % CI";
  t.title = "Paired comparison of the filters (first minus second)";
  t.headers = {"Sensor",
               "Filter A",
               "Filter B",
               "Repetitions",
               "Roll RMSE A - B (deg)",
               "Roll " + level + " low (deg)",
               "Roll " + level + " high (deg)",
               "Pitch RMSE A - B (deg)",
               "Pitch " + level + " low (deg)",
               "Pitch " + level + " high (deg)"};
  t.keys = {"sensor",
            "filter_a",
            "filter_b",
            "n_repetitions",
            "rmse_roll_diff_deg",
            "rmse_roll_diff_ci_lo_deg",
            "rmse_roll_diff_ci_hi_deg",
            "rmse_pitch_diff_deg",
            "rmse_pitch_diff_ci_lo_deg",
            "rmse_pitch_diff_ci_hi_deg"};
  for (const auto& c : ci.comparisons)
    t.addRow({Cell::label(c.sensor), Cell::label(c.filter_a), Cell::label(c.filter_b),
              Cell::integer(c.n_repetitions), Cell::number(c.roll_diff_deg, kDegDecimals),
              Cell::number(c.roll.lo_deg, kDegDecimals), Cell::number(c.roll.hi_deg, kDegDecimals),
              Cell::number(c.pitch_diff_deg, kDegDecimals),
              Cell::number(c.pitch.lo_deg, kDegDecimals),
              Cell::number(c.pitch.hi_deg, kDegDecimals)});
  t.notes.push_back(
      "Negative: filter A has the smaller RMSE. The repetitions are resampled jointly for both "
      "filters, so an interval that excludes 0 says the difference is more than chance of the "
      "recordings.");
  t.notes.push_back(intervalsNote(ci));
  return t;
}

Result<void> writeEvaluationFolder(const std::string& dir, const EvaluationResult& r,
                                   const std::vector<InputLabel>& inputs,
                                   const EvaluationIntervals& ci) {
  if (auto w = writeEvaluationFolder(dir, r, inputs); !w) return w;
  const std::filesystem::path d(dir);
  if (auto w = writeCsv(summaryTable(r, ci), (d / "summary.csv").string()); !w) return w;
  nlohmann::json j = summaryJson(r, inputs);
  addIntervalsToSummary(j, ci);
  return writeTextFileAtomic((d / "summary.json").string(), jsonText(j, 2) + "\n");
}

ResultTable stepErrorTable(const EvaluationResult& r) {
  ResultTable t;
  t.title = r.protocol + ": error of each step";
  t.headers = {
      "Sensor",           "Repetition",        "Filter",           "Step", "Expected (deg)",
      "Roll error (deg)", "Pitch error (deg)", "Angle error (deg)"};
  t.keys = {"sensor",       "repetition",   "filter",        "step",
            "expected_deg", "roll_err_deg", "pitch_err_deg", "angle_err_deg"};
  for (const auto& s : r.steps)
    t.addRow({Cell::label(s.sensor), Cell::integer(s.repetition), Cell::label(s.filter),
              Cell::integer(s.step), Cell::number(s.error.expected_deg, kDegDecimals),
              Cell::number(s.error.roll_err_deg, kDegDecimals),
              Cell::number(s.error.pitch_err_deg, kDegDecimals),
              Cell::number(s.error.angle_err_deg, kDegDecimals)});
  t.notes.push_back(
      "One row per repetition x filter x step; errors are the Euler ZYX angles of the error "
      "rotation "
      "and its geodesic angle.");
  return t;
}

ResultTable summaryTable(const EvaluationResult& r) {
  ResultTable t;
  t.title = r.protocol + ": summary per sensor and filter";
  t.headers = {"Sensor",         "Filter",          "RMSE roll (deg)", "RMSE pitch (deg)",
               "STD roll (deg)", "STD pitch (deg)", "Repetitions"};
  t.keys = {"sensor",       "filter",        "rmse_roll_deg", "rmse_pitch_deg",
            "std_roll_deg", "std_pitch_deg", "n_repetitions"};
  for (const auto& row : r.table)
    t.addRow({Cell::label(row.sensor), Cell::label(row.filter),
              Cell::number(row.roll.rmse_mean_deg, kDegDecimals),
              Cell::number(row.pitch.rmse_mean_deg, kDegDecimals),
              Cell::number(row.roll.rmse_std_deg, kDegDecimals),
              Cell::number(row.pitch.rmse_std_deg, kDegDecimals),
              Cell::integer(row.n_repetitions)});
  t.notes.push_back(r.aggregation == Aggregation::Steps
                        ? "rmse_*: mean over steps of the per-step RMSE over repetitions; std_*: "
                          "STD (N-1) of those "
                          "per-step RMSEs"
                        : "rmse_*: mean over repetitions of the per-repetition RMSE over steps; "
                          "std_*: STD (N-1) of "
                          "those RMSEs");
  return t;
}

}  // namespace gimballab::core::evaluation
