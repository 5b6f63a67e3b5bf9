#pragma once
/// \file sample_timing.hpp
/// Time stamps are the truth (docs/ALGORITHMS.md, "Time stamps"): what the time stamps of a
/// recording say about its sampling (gaps, irregular and non-increasing steps, the clock's rate)
/// and the time step of each sample that every consumer integrates with (filters, the Ferraris
/// rotation sums, the evaluation). One place, so that a reader, `info`, the Recording page, the
/// replay and every computation agree on what a gap is.
#include <cstddef>
#include <string>
#include <vector>

#include "core/recording.hpp"
#include "core/result.hpp"

namespace gimballab::core {

/// A step within this fraction of the nominal sample time is the nominal step: files round
/// their time stamps (a CSV's 6 decimals are 2e-4 of a 204.8 Hz step), and such rounding must
/// not make a uniform recording non-uniform.
inline constexpr double kStepTolerance = 1e-3;

/// One gap: the time stamps step from sample `index - 1` to `index` by more than
/// kRegularIntervalFactor nominal sample times.
struct TimingGap {
  std::size_t index = 0;       ///< first sample after the gap
  double start_s = 0.0;        ///< t_s of sample index - 1
  double span_s = 0.0;         ///< t_s[index] - t_s[index - 1]
  std::size_t missing = 0;     ///< samples missing: round(span / nominal step) - 1
};

/// What the time stamps of a recording show.
struct SampleTiming {
  double nominal_rate_hz = 0.0;   ///< the recording's rate_hz (the rate its steps are judged by)
  /// The clock's rate: regular steps (within kRegularIntervalFactor of their median) over their
  /// sum (rateFromTimeStamps); 0 with fewer than two increasing stamps.
  double measured_rate_hz = 0.0;
  std::size_t steps = 0;          ///< n - 1
  std::size_t gaps = 0;           ///< steps longer than kRegularIntervalFactor nominal steps
  std::size_t missing_samples = 0;///< samples the gaps miss, in total
  double longest_gap_s = 0.0;     ///< span of the longest gap, s (0 without gaps)
  std::size_t longest_gap_index = 0; ///< first sample after the longest gap
  /// Steps that are not the nominal step (off by more than kStepTolerance) but no gap either:
  /// shorter than nominal / kRegularIntervalFactor, or jitter between that and a gap.
  std::size_t irregular_steps = 0;
  std::size_t short_steps = 0;    ///< of those, steps shorter than nominal / kRegularIntervalFactor
  std::size_t non_increasing = 0; ///< steps <= 0 (repeated or backward stamps; no time passes)
  std::size_t first_non_increasing = 0; ///< first sample whose stamp does not increase
  /// True when every step is the nominal one: consumers step by 1 / rate and give the results
  /// of a recording without time stamps, bit for bit.
  bool uniform = true;
  std::vector<TimingGap> gap_list;  ///< every gap, in time order
};

/// The median of the positive finite steps of `t_s`, s; 0 when no two stamps increase.
double medianStep(const std::vector<double>& t_s);

/// The timing of `rec` judged against `rate_hz` (0: rec.rate_hz). Without a usable nominal rate
/// the median step is the nominal one.
SampleTiming analyseTiming(const Recording& rec, double rate_hz = 0.0);

/// Typed warnings of `timing` for `rec` (file named from rec.source_path): one SamplesLost
/// warning for the gaps (count, samples missing, longest gap, where: sample index and time),
/// with up to `max_listed` gaps named in their own warnings, and one Timing warning for
/// non-increasing and one for irregular steps (count and the first). Empty for uniform timing.
std::vector<Warning> timingWarnings(const Recording& rec, const SampleTiming& timing,
                                    std::size_t max_listed = 5, const std::string& file = {});

/// One line for summaries (`info`, the Recording page, the replay): "uniform (204.800 Hz
/// measured)" or "3 gaps, 13 samples missing, longest 0.1100 s before sample 117; 2 irregular
/// steps (99.998 Hz measured)".
std::string timingSummary(const SampleTiming& timing);

/// Adds timingWarnings(rec, analyseTiming(rec)) to rec.warnings, leaving out the gap warnings
/// when the reader already reported lost samples (a NilsPod counter jump is the same gap) and
/// the timing warnings when the reader already reported its time stamps' faults (time going
/// backwards, a repeated NilsPod counter). `file`
/// names the file in the messages (empty: rec.source_path).
void addTimingWarnings(Recording& rec, const std::string& file = {});

/// The time step of each sample, s: step[i] = t_s[i] minus the latest stamp before it (a
/// non-increasing stamp gives 0: no time passes; the sample after a stamp that went back is
/// judged from the time already reached), step[0] = the nominal step; a step within kStepTolerance of the nominal
/// step 1 / rate_hz is the nominal step. Empty when every step is nominal (uniform): then every
/// consumer steps by 1 / rate_hz, exactly as for a recording without time stamps.
/// rate_hz 0 means rec.rate_hz; with no usable rate the median step is the nominal one.
std::vector<double> sampleSteps(const Recording& rec, double rate_hz = 0.0);

/// Integration weights of samples [begin, end) for sums over time (rotation integrals): the
/// half steps on both sides of each sample, w[i] = (step[i] + step[i + 1]) / 2, with the step
/// inside the range standing for the one outside it at both ends, so that a gap's time is split
/// between the samples around it. Empty when the steps in that range are all nominal (the
/// caller then multiplies by 1 / rate).
std::vector<double> integrationWeights(const std::vector<double>& steps, double nominal_step_s,
                                       std::size_t begin, std::size_t end);

}  // namespace gimballab::core
