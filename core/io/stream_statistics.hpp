#pragma once
/// \file stream_statistics.hpp
/// Timing statistics of a live sample stream, on the device's own clock: the measured rate,
/// the jitter of the sample intervals, the samples that time-stamp gaps (or a device's sample
/// counter) show missing, and the warning when the measured rate is not the nominal one.
/// Pure, no I/O; used by the guided session (stored in the session file), the wizard's rate
/// line, the live monitor and `session run`.
///
/// Definitions (also resources/devices/README.md):
///   regular interval  a step between consecutive time stamps of at most kGapIntervals
///                     nominal intervals; measured rate = (number of regular intervals) /
///                     (sum of regular intervals), so integer-millisecond time stamps of a
///                     102.4 Hz device (steps of 9 and 10 ms) still give 102.4 Hz
///   jitter            standard deviation of the regular intervals, s
///   gap               a longer step: it counts round(step / measured interval) - 1 dropped
///                     samples
///   time going back   a device restart: neither a gap nor an interval
///   counter drops     reported by the source (addCounterDrops); droppedSamples() is the larger
///                     of the two counts, so a loss seen both ways counts once
///   rate warning      |measured / nominal - 1| > kRateTolerance (0.5 %), WarningKind::Timing
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/recording.hpp"
#include "core/result.hpp"

namespace gimballab::core::io {

class StreamStatistics {
 public:
  /// A step longer than this many nominal intervals is a gap.
  static constexpr double kGapIntervals = kRegularIntervalFactor;
  /// Relative difference of measured and nominal rate above which rateWarning() warns.
  static constexpr double kRateTolerance = 0.005;

  /// `nominal_rate_hz` <= 0: unknown (gaps are then steps longer than 1.5 measured intervals
  /// once some are measured).
  explicit StreamStatistics(double nominal_rate_hz = 0.0);

  /// Adds one sample's device time, s.
  void add(double t_s);
  /// Adds every time stamp of a chunk.
  void add(const Recording& chunk);
  /// Samples a device's counter says were lost (see droppedSamples()).
  void addCounterDrops(std::int64_t n);
  void reset();

  double nominalRate_hz() const { return m_nominal_hz; }
  std::int64_t samples() const { return m_samples; }
  /// Measured rate, Hz; 0 until a regular interval was seen.
  double measuredRate_hz() const;
  /// Mean regular interval, s (the nominal one, or 0, before any was measured).
  double interval_s() const;
  /// Standard deviation of the regular intervals, s (0 with fewer than two).
  double jitter_s() const;
  /// Largest regular interval minus the smallest, s.
  double intervalSpread_s() const;
  /// Samples missing: the larger of the count by the time stamps and the count by a device's
  /// counter (both see the same losses when the time comes from the counter; a device that
  /// stamps its lines when sending shows them by the counter only).
  std::int64_t droppedSamples() const;
  /// Only those reported by a counter.
  std::int64_t counterDrops() const { return m_counterDrops; }
  /// Gaps seen (steps longer than kGapIntervals intervals).
  std::int64_t gaps() const { return m_gapCount; }
  /// Longest gap, s (0 if none).
  double longestGap_s() const { return m_longestGap_s; }
  /// Times went backwards (device restarts).
  std::int64_t restarts() const { return m_restarts; }
  /// Measured / nominal - 1 (0 while either is unknown).
  double rateDeviation() const;
  /// A Timing warning when the measured rate differs from the nominal one by more than
  /// kRateTolerance, naming both; `where` names the source (a port, a session file).
  std::optional<Warning> rateWarning(const std::string& where = {}) const;
  /// A SamplesLost warning when samples were dropped.
  std::optional<Warning> dropWarning(const std::string& where = {}) const;
  /// One line for the operator: "102.40 Hz measured (profile 100 Hz, +2.4 %), jitter 0.3 ms,
  /// 12 dropped".
  std::string summary() const;

 private:
  double m_nominal_hz;
  std::optional<double> m_last_s;
  std::int64_t m_samples = 0, m_regular = 0, m_gapCount = 0, m_restarts = 0, m_counterDrops = 0;
  double m_sum_s = 0.0, m_sumSq_s2 = 0.0, m_min_s = 0.0, m_max_s = 0.0, m_longestGap_s = 0.0;
  std::vector<double> m_gaps_s;  // lengths of the gaps (few)
};

/// Time statistics of a whole recording (its t_s) against `nominal_rate_hz`.
StreamStatistics streamStatistics(const Recording& rec, double nominal_rate_hz);

}  // namespace gimballab::core::io
