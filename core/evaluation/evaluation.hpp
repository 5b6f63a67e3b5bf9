#pragma once
/// \file evaluation.hpp
/// The thesis-style evaluation pipeline (thesis 3.4.2 and 4.3; DOMAIN.md "How results are
/// computed"): for each recording (one repetition of one sensor) apply the calibration, set the
/// initial orientation from gravity, run each filter, find the static sections, average the
/// orientation over each section, compute the per-step errors of the protocol's method and
/// aggregate them per sensor x filter into the thesis' tables.
///
/// Methods by Protocol::method: "steps18" and "defined-steps" give step errors and tables;
/// "construction-z" gives the Z acceleration of the turns (inner device, bearing) and
/// "construction-y" the largest |q_x|, |q_z| of each filter's output (thesis 3.2.2, 4.1).
///
/// Design notes:
/// - Section detectors: SectionMethod::Thesis is the thesis' procedure (peaks of the
///   differentiated w of each filter's output, protocol margins) and reproduces its numbers;
///   the default SectionMethod::Rest finds the holds from the sensor data once per recording,
///   so every filter is averaged over the same samples and a filter that moves during a hold
///   cannot move the sections. On simulated sessions both find every hold and give errors that
///   agree to a few thousandths of a degree.
/// - Heading: 6D filters start from gravity with an arbitrary heading. The 18 deg method uses
///   relative rotations in the sensor frame, which do not depend on it; defined steps align the
///   estimate in heading to the expected orientation with the first static section
///   (step_errors.hpp).
/// - Euler singularity: errors are the Euler angles of the small error rotation, so pitch
///   +-90 / 270 deg poses of the defined steps are no special case.
/// - Ideal data: gyro integration of an ideal IMU reproduces the truth, so its errors (below
///   0.01 deg) measure the pipeline. Madgwick and Mahony keep discretisation errors of their
///   own on ideal data: Madgwick's normalised gradient step keeps q in a limit cycle of
///   +-beta dt about the truth (0.05 deg at beta 0.18, 204.8 Hz), and both compare acc_k with
///   the orientation before the gyro update, which shifts Mahony's estimate during large turns
///   (up to about 0.12 deg after the 270 / 360 deg turns, fading with 1 / Kp = 3.6 s).
/// - Threads: the recording x filter runs are spread over `threads` std::threads; results do
///   not depend on the thread count.
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/calibration/calibration_info.hpp"
#include "core/evaluation/aggregation.hpp"
#include "core/evaluation/gimbal_calibration.hpp"
#include "core/evaluation/static_sections.hpp"
#include "core/evaluation/step_errors.hpp"
#include "core/filters/filter_common.hpp"
#include "core/protocols/protocol.hpp"
#include "core/recording.hpp"
#include "core/result.hpp"

namespace gimballab::core::evaluation {

/// One recording of the evaluation: a repetition of a protocol with one sensor.
struct EvaluationInput {
  Recording recording;  ///< samples (SI units, or raw units matching the calibration)
  std::string sensor;   ///< sensor label, e.g. "Sensor 1" or the NilsPod id
  int repetition = 1;   ///< repetition number within the sensor, 1-based
};

/// A filter to evaluate and its parameters (missing parameters keep the registry defaults,
/// which are the thesis values: Madgwick beta 0.18, Mahony Kp 0.28 / Ki 0.02).
struct FilterSpec {
  std::string name;                      ///< registry name: gyro, madgwick, mahony, vqf, ...
  std::map<std::string, double> params;  ///< overrides, e.g. {"beta", 0.1}
};

/// Progress / cancel callback: fraction done in [0, 1] and a short stage text. Called from the
/// worker threads, one call at a time; returning false cancels the evaluation.
using EvaluationProgressFn = std::function<bool(double fraction, const std::string& stage)>;

/// Options of evaluate().
struct EvaluationOptions {
  /// Filters to run. Default: gyro, madgwick, mahony with the thesis parameters.
  std::vector<FilterSpec> filters = {{"gyro", {}}, {"madgwick", {}}, {"mahony", {}}};
  /// Calibration applied to every recording first (thesis: the turntable calibration of the
  /// sensor). Default: none (recordings must then be in SI units).
  std::optional<calibration::CalibrationInfo> calibration;
  /// Per-sensor calibrations by sensor label; they take precedence over `calibration`.
  std::map<std::string, calibration::CalibrationInfo> sensor_calibrations;
  /// Static-section detector. Default Rest: one set of sections from the sensor data for all
  /// filters, independent of how a filter behaves during the holds. Thesis selects the thesis'
  /// peak method on each filter's own w series (the one that reproduces the thesis' numbers).
  SectionMethod sections = SectionMethod::Rest;
  ThesisSectionParams thesis;  ///< settings of the thesis detector
  RestSectionParams rest;      ///< settings of the rest detector
  /// How repetitions and steps are combined into the tables. Default Steps (DOMAIN.md step 7).
  Aggregation aggregation = Aggregation::Steps;
  /// Initial orientation. Default Median100 (thesis: median of the first 100 samples).
  filters::InitMode init = filters::InitMode::Median100;
  /// Worker threads for the filter runs; 0 = std::thread::hardware_concurrency(). Default 0.
  unsigned threads = 0;
  /// Progress and cancel. Default none.
  EvaluationProgressFn progress;
  /// Calibrated gimbal model (gimbal-cal's GIMBAL.json): the reference orientations of the
  /// static steps come from this chain instead of the ideal one (gimbal_calibration.hpp
  /// referenceQ_ES). Default none: the ideal gimbal.
  std::optional<::gimballab::core::gimbal::GimbalErrors> gimbal;
  /// Problems of the options (empty when valid): unknown filter or parameter, bad detector
  /// settings, duplicate filter names.
  std::vector<std::string> validate() const;
};

/// The static sections used for one recording and filter (the same for every filter with the
/// rest detector).
struct SectionsFound {
  std::size_t input = 0;              ///< index into the inputs
  std::string filter;                 ///< filter name; empty for the rest detector
  std::vector<SampleRange> ranges;    ///< one per static step, in order (sample indices)
  std::vector<std::size_t> peaks;     ///< thesis detector: the rotation peaks (empty for rest)
  std::vector<std::string> step_ids;  ///< protocol step id of each range
};

/// The error of one repetition x filter x step.
struct StepErrorRow {
  std::size_t input = 0;  ///< index into the inputs
  std::string sensor;     ///< sensor label
  int repetition = 1;     ///< repetition number
  std::string filter;     ///< filter name
  int step = 1;           ///< step number, 1-based (thesis numbering)
  std::string step_id;    ///< protocol id of the static step the step ends in
  StepErrorDeg error;     ///< the angles, deg
};

/// One row of the thesis tables (per sensor x filter), for one protocol.
struct TableRow {
  std::string sensor;                ///< sensor label
  std::string filter;                ///< filter name
  int n_repetitions = 0;             ///< repetitions that went in
  int n_steps = 0;                   ///< steps per repetition
  ErrorStats roll;                   ///< roll errors (about X_S)
  ErrorStats pitch;                  ///< pitch errors (about Y_S)
  ErrorStats angle;                  ///< geodesic angle errors
  std::vector<double> expected_deg;  ///< expected angle of each step (x axis of Fig. 4.4)
};

/// Construction check "construction-z" (thesis 4.1): Z acceleration during the turns, in g.
struct ZTurnStats {
  std::size_t input = 0;        ///< index into the inputs
  std::string sensor;           ///< sensor label
  int repetition = 1;           ///< repetition number
  double inner_mean_g = 0.0;    ///< mean acc_z during the inner-device turns, g
  double inner_std_g = 0.0;     ///< STD (N-1) of acc_z there, g (thesis 0.005 g)
  double bearing_mean_g = 0.0;  ///< mean acc_z during the bearing turns, g
  double bearing_std_g = 0.0;   ///< STD (N-1) of acc_z there, g (thesis 0.015 g)
  SampleRange inner_turns;      ///< samples of the inner-device turns
  SampleRange bearing_turns;    ///< samples of the bearing turns
};

/// Construction check "construction-y" (thesis 4.1): largest |q_x|, |q_z| of the filter
/// output over the whole run (ideally 0: only q_w and q_y change for a turn about Y_S).
struct YAxisStats {
  std::size_t input = 0;    ///< index into the inputs
  std::string sensor;       ///< sensor label
  int repetition = 1;       ///< repetition number
  std::string filter;       ///< filter (thesis: Madgwick beta 0.18)
  double max_abs_qx = 0.0;  ///< max |q_x| (thesis 0.029)
  double max_abs_qz = 0.0;  ///< max |q_z| (thesis 0.023)
};

/// Everything an evaluation produced.
struct EvaluationResult {
  std::string protocol;                                ///< protocol name
  std::string method;                                  ///< Protocol::method
  std::string axis;                                    ///< "pitch" or "roll" (evaluation protocols)
  SectionMethod section_method = SectionMethod::Rest;  ///< detector used
  Aggregation aggregation = Aggregation::Steps;        ///< aggregation of the tables
  std::vector<std::string> filters;                    ///< filter names, in option order
  std::vector<std::string> sensors;      ///< sensor labels, in order of first appearance
  std::vector<StepErrorRow> steps;       ///< sensor-major, then filter, repetition, step
  std::vector<SectionsFound> sections;   ///< sections per input (and filter for thesis)
  std::vector<TableRow> table;           ///< per sensor x filter (sensor-major)
  std::vector<ZTurnStats> z_turns;       ///< construction-z only
  std::vector<YAxisStats> y_axis;        ///< construction-y only
  std::vector<std::string> diagnostics;  ///< notes: calibration, warnings, dropped sections
};

/// Runs the evaluation. Errors name the file (source_path or sensor / repetition), filter and
/// what did not fit, e.g. the number of static sections found vs the protocol's static steps.
Result<EvaluationResult> evaluate(const std::vector<EvaluationInput>& inputs,
                                  const protocols::Protocol& protocol,
                                  const EvaluationOptions& options);

/// The table row of `sensor` x `filter`, or nullptr.
const TableRow* findRow(const EvaluationResult& r, const std::string& sensor,
                        const std::string& filter);

/// A thesis table as printed in Tables 4.4-4.7: the roll column from the roll protocol's
/// result and the pitch column from the pitch protocol's result, per sensor x filter present
/// in both. Each returned row takes `roll` from roll_result and `pitch` from pitch_result.
std::vector<TableRow> combineRollPitch(const EvaluationResult& roll_result,
                                       const EvaluationResult& pitch_result);

/// summary.json of the CLI contract: protocol, method, axis, sections, aggregation (with a
/// sentence saying what the numbers are), tables, per-step series, sections found, checks.
nlohmann::json resultToJson(const EvaluationResult& r,
                            const std::vector<std::string>& input_names = {});

/// The result read back from resultToJson's form (a summary.json, a session's stored result):
/// protocol, method, axis, detector, aggregation, filters, sensors, the tables with their
/// per-step series, the sections, the construction checks and the diagnostics (the per-step
/// rows are not in it and stay empty). Errors (ErrorKind::Format) name `where` and the key.
Result<EvaluationResult> resultFromJson(const nlohmann::json& j, const std::string& where);

/// steps.csv text (evaluation_tables.hpp stepErrorTable as CSV):
/// sensor,repetition,filter,step,expected_deg,roll_err_deg,pitch_err_deg,angle_err_deg
std::string stepsCsv(const EvaluationResult& r);
/// summary.csv text (evaluation_tables.hpp summaryTable as CSV):
/// sensor,filter,rmse_roll_deg,rmse_pitch_deg,std_roll_deg,std_pitch_deg,n_repetitions
std::string summaryCsv(const EvaluationResult& r);

/// What summary.json says about each input: the file it came from and its labels.
struct InputLabel {
  std::string file;    ///< path or name of the recording
  std::string sensor;  ///< sensor label
  int repetition = 1;  ///< repetition number within the sensor
};
/// The labels of `inputs` (file: Recording::source_path).
std::vector<InputLabel> inputLabels(const std::vector<EvaluationInput>& inputs);

/// summary.json of an evaluation folder: resultToJson with the input file names, plus "files"
/// (the names, in input order) and "inputs" ([{sensor, repetition}]) when inputs are given.
nlohmann::json summaryJson(const EvaluationResult& r, const std::vector<InputLabel>& inputs = {});

/// Writes the evaluation folder of the CLI contract into `dir` (created if needed):
/// steps.csv, summary.csv and summary.json (summaryJson, indented), each written atomically.
/// Errors: ErrorKind::Io naming the folder or file.
Result<void> writeEvaluationFolder(const std::string& dir, const EvaluationResult& r,
                                   const std::vector<InputLabel>& inputs = {});

}  // namespace gimballab::core::evaluation
