#pragma once
/// \file evaluation_tables.hpp
/// The tables of an evaluation, built once from an EvaluationResult and shown or written by
/// the guided session, the evaluation workspace, the CLI and the report (result_table.hpp).
#include "core/evaluation/bootstrap.hpp"
#include "core/evaluation/evaluation.hpp"
#include "core/result_table.hpp"
#include "core/protocols/protocol.hpp"

namespace gimballab::core::evaluation {

/// The table of what was measured, with notes that say what the numbers are:
/// - evaluation protocols (steps18, defined-steps), the thesis layout per sensor x filter:
///   Sensor, Filter, Repetitions, Steps, RMSE roll, STD roll, RMSE pitch, STD pitch,
///   Worst |error| (deg, 3 decimals; the worst is the largest geodesic angle of a step);
/// - construction-check-z (thesis 4.1): per repetition the mean and STD of acc_z during the
///   inner-device and the bearing turns (g, 4 decimals);
/// - construction-check-y (thesis 4.1): per repetition and filter max |q_x| and max |q_z|
///   (4 decimals).
/// Notes: how many repetitions went in, how the errors and the RMSE / STD are defined (from
/// the result's method and aggregation), the static-section detector, the thesis' reference
/// values of the construction checks, and the result's diagnostics.
ResultTable evaluationTable(const EvaluationResult& r, const protocols::Protocol& protocol);
/// The same for a result whose protocol definition is not at hand (a stored summary.json):
/// everything is taken from the result; the title names the protocol by name.
ResultTable evaluationTable(const EvaluationResult& r);

/// One row per repetition x filter x step, the layout of steps.csv (keys: sensor, repetition,
/// filter, step, expected_deg, roll_err_deg, pitch_err_deg, angle_err_deg).
ResultTable stepErrorTable(const EvaluationResult& r);

/// One row per sensor x filter, the layout of summary.csv (keys: sensor, filter,
/// rmse_roll_deg, rmse_pitch_deg, std_roll_deg, std_pitch_deg, n_repetitions).
ResultTable summaryTable(const EvaluationResult& r);

/// evaluationTable with the bootstrap intervals (bootstrap.hpp) of every RMSE: for the
/// evaluation protocols the columns "Roll CI low / high" and "Pitch CI low / high" (deg, keys
/// rmse_roll_ci_lo_deg ... rmse_pitch_ci_hi_deg) after the STDs, and a note with the level,
/// the resamples and the seed. Rows of `ci` are matched by sensor and filter.
ResultTable evaluationTable(const EvaluationResult& r, const protocols::Protocol& protocol,
                            const EvaluationIntervals& ci);
/// The same without the protocol definition.
ResultTable evaluationTable(const EvaluationResult& r, const EvaluationIntervals& ci);
/// summaryTable with the contract's interval columns appended: rmse_roll_ci_lo_deg,
/// rmse_roll_ci_hi_deg, rmse_pitch_ci_lo_deg, rmse_pitch_ci_hi_deg.
ResultTable summaryTable(const EvaluationResult& r, const EvaluationIntervals& ci);
/// The paired comparisons of `ci`, one row per sensor x filter pair: the difference of the
/// roll and pitch RMSEs (first minus second filter, deg) with their intervals.
ResultTable comparisonTable(const EvaluationIntervals& ci);
/// Writes steps.csv, summary.csv and summary.json of `r` into `dir` as writeEvaluationFolder,
/// with the intervals in summary.csv (summaryTable(r, ci)) and in summary.json
/// (addIntervalsToSummary).
Result<void> writeEvaluationFolder(const std::string& dir, const EvaluationResult& r,
                                   const std::vector<InputLabel>& inputs,
                                   const EvaluationIntervals& ci);

/// Number of recordings (repetitions) that went into `r`.
std::size_t evaluatedInputs(const EvaluationResult& r);

}  // namespace gimballab::core::evaluation
