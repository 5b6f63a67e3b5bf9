#pragma once
/// \file recording.hpp
/// The one sample container used everywhere in GimbalLab (docs/ARCHITECTURE.md, "Data flow").
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <iosfwd>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/result.hpp"

namespace gimballab::core {

/// Units of the acc / gyr arrays of a Recording. Inside core everything is SI (m/s^2, rad/s);
/// raw recordings (sensor LSB, "a.u.") keep their numbers and say so here, so that a
/// calibration can check it is applied to data in its from-units.
struct SampleUnits {
  std::string acc = "m/s^2";  ///< "m/s^2" or a raw unit such as "a.u."
  std::string gyr = "rad/s";  ///< "rad/s" or a raw unit such as "a.u."
  /// True when acc is in m/s^2 and gyr in rad/s.
  bool isSi() const { return acc == "m/s^2" && gyr == "rad/s"; }
};

/// Samples [start, end) of a recording (end exclusive) with a label: a section annotated in the
/// file (imucal's "part" column: "x_p", "x_rot", ...).
struct LabelledRange {
  std::string label;
  std::size_t start = 0;
  std::size_t end = 0;
};

/// An IMU recording: time, accelerometer and gyroscope samples, optional extra tracks.
/// All vectors that are present have n() entries.
struct Recording {
  std::vector<double> t_s;                   ///< sample times, s, relative to the first sample
  std::vector<Eigen::Vector3d> acc_m_s2;     ///< specific force in S, m/s^2 (see units)
  std::vector<Eigen::Vector3d> gyr_rad_s;    ///< angular rate in S, rad/s (see units)
  SampleUnits units;                         ///< units of acc / gyr arrays
  double rate_hz = 0.0;                      ///< nominal sampling rate, Hz

  std::vector<Eigen::Vector3d> mag_uT;       ///< magnetometer (NilsPod: raw; BROAD: uT), optional
  std::vector<uint32_t> counter;             ///< device sample counter, optional
  std::vector<Eigen::Quaterniond> true_q_ES; ///< ground truth (simulator) q_ES, optional
  std::vector<Eigen::Quaterniond> ref_q_ES;  ///< reference orientation (BROAD optical), NaN = missing
  std::vector<uint8_t> movement;             ///< BROAD mask: 1 = sample is scored, optional
  /// Further scalar / vector channels by name (baro_mbar, temperature_degC, analog_0, ...).
  std::map<std::string, std::vector<double>> extra;

  std::string format;                        ///< "nilspod", "csv", "hdf5-broad", "session", "simulated"
  std::string source_path;                   ///< file it came from, if any
  std::string sensor_id;                     ///< e.g. "6f13"
  /// Absolute time of the sample at t_s = 0, s since 1970-01-01 UTC (NilsPod: from the header's
  /// start day and the sample counter); what places a step log on the recording. Unknown if empty.
  std::optional<double> first_sample_unix_s;
  std::string start_time_utc;                ///< recording start, ISO 8601 UTC; empty if unknown
  /// Sections annotated in the file, in file order (sample indices of this recording).
  std::vector<LabelledRange> sections;
  /// Display-only facts by name (firmware, ranges, CSV dialect, session operator, ...): shown to
  /// the user and carried into sidecars, never read by code to decide; what code needs is a
  /// typed member above.
  std::map<std::string, std::string> metadata;
  std::vector<Warning> warnings;             ///< problems found while reading (never hidden)

  /// Number of samples.
  std::size_t n() const { return t_s.size(); }
  /// Duration from first to last sample, s (0 for fewer than 2 samples).
  double duration_s() const { return t_s.size() < 2 ? 0.0 : t_s.back() - t_s.front(); }
  /// Empty string if all present tracks have n() entries, else a message naming the track.
  std::string checkConsistent() const;
  /// Keeps samples [begin, end) of every track (end exclusive, clamped to n()); sections are
  /// cut to the kept samples and renumbered from begin (those left empty are dropped).
  Recording slice(std::size_t begin, std::size_t end) const;
  /// Appends the samples of `chunk` (same acc / gyr units assumed). An optional track
  /// (counter, mag, ground truth) is kept only while every appended chunk has it; the
  /// reference, movement and extra tracks are kept only while both sides have them. The
  /// first chunk appended to an empty recording is taken whole (with its metadata).
  void append(const Recording& chunk);
};

/// NaN and Inf samples in the IMU channels acc_x ... gyr_z (and mag_x ... mag_z when the
/// recording has a magnetometer track): one Warning of kind NonFinite per channel that has
/// any, naming the file, the channel, the count (how many NaN, how many Inf) and the first
/// sample index (0-based; also in `where.line`, `where.field` is the channel): such samples pass
/// the readers, so the user must be told. Not checked: reference and ground-truth
/// orientations (BROAD's optical reference has NaN rows by design) and extra channels.
/// A NilsPod sensor that was not enabled is NaN in every sample; its reader says so, so such
/// an all-NaN sensor of a NilsPod recording is not reported again here.
/// A step between consecutive time stamps is regular within this factor of the median interval;
/// longer steps are gaps (dropped samples). Shared by the live stream statistics and the readers.
inline constexpr double kRegularIntervalFactor = 1.5;

/// The sampling rate shown by time stamps t_s (s): the number of regular intervals over their
/// sum, where regular means between median / gap_factor and gap_factor x median (gaps and
/// repeated stamps left out); 1 / median when none is regular, `fallback` when no two stamps
/// increase. The device clock's rate of a live session (docs/ARCHITECTURE.md, live devices).
double rateFromTimeStamps(const std::vector<double>& t_s, double gap_factor, double fallback = 0.0);

std::vector<Warning> nonFiniteSampleWarnings(const Recording& rec);

/// The messages of `rec.warnings`, in order, for lists that show text only.
std::vector<std::string> warningTexts(const Recording& rec);

/// The kind named by toString(WarningKind) ("samples_lost", ...); nullopt for any other text.
std::optional<WarningKind> warningKindFromString(std::string_view name);


}  // namespace gimballab::core
