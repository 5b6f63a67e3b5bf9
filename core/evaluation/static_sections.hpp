#pragma once
/// \file static_sections.hpp
/// Static-section detection for the thesis-style evaluation (thesis 3.4.2, DOMAIN.md "How
/// results are computed", step 4) and matching of the sections to a protocol's static steps.
///
/// Two detectors:
/// - SectionMethod::Thesis: the thesis' method on a filter's output. The w component of q_ES is
///   differentiated, d[k] = |w[k] - w[k-1]| (thesis eq. 3.1), peaks at least 10 s apart are the
///   rotations, and each static section is the span between two peaks (or a recording end) minus
///   the protocol's margin (static_margin_samples) at both ends.
/// - SectionMethod::Rest: a rest detector on the sensor data (gyro norm and accelerometer
///   spread over a sliding window, core/math/stillness.hpp, then a minimum duration);
///   independent of any filter, so every filter is judged on the same samples.
#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "core/math/rotation.hpp"
#include "core/protocols/protocol.hpp"
#include "core/recording.hpp"
#include "core/result.hpp"

namespace gimballab::core::evaluation {

using math::Quat;
using math::Vec3;

/// Which static-section detector the evaluation uses.
enum class SectionMethod {
  Thesis,  ///< peaks of the differentiated w of each filter's output (thesis 3.4.2)
  Rest,    ///< rest detection on gyro norm and accelerometer spread (one set for all filters)
};
/// "thesis" / "rest".
const char* sectionMethodName(SectionMethod m);
/// Inverse of sectionMethodName; the error names the value and the accepted ones.
Result<SectionMethod> sectionMethodFromName(const std::string& name);

/// A span of samples [start, end) (end exclusive) of one recording.
struct SampleRange {
  std::size_t start = 0;  ///< first sample
  std::size_t end = 0;    ///< one past the last sample
  /// Number of samples.
  std::size_t size() const { return end > start ? end - start : 0; }
};

/// Settings of the thesis detector.
struct ThesisSectionParams {
  /// Least distance between two rotation peaks, s. Default 10 (thesis: holds of 10 s, periods
  /// of about 12 s for the 18 deg method and 14 s for defined steps).
  double min_peak_distance_s = 10.0;
  /// Samples removed at both ends of each static section; < 0: the protocol's
  /// static_margin_samples (500 for the 18 deg method, 1000 for defined steps). Default -1.
  int margin_samples = -1;
  /// Length of the centred moving average applied to d[k] before the peak search, s. The
  /// per-sample differences of a filter's output chatter (Madgwick's normalised gradient step
  /// moves q by beta * dt every sample); averaging over a fraction of a rotation keeps the
  /// rotation peaks and removes the chatter. 0 = raw differences as in eq. 3.1. Default 0.5.
  double smooth_s = 0.5;
  /// A peak counts as a rotation when it exceeds the local baseline (median of the smoothed d
  /// over +-min_peak_distance_s around it) by this many local median absolute deviations. This
  /// rejects the largest noise maxima inside long holds (which the distance rule alone keeps)
  /// and still accepts turns over a steadily drifting baseline (gyro integration with a bias).
  /// Default 12.
  double noise_factor = 12.0;
  /// Least peak height, per-sample change of w, so that exactly constant data gives no peaks.
  /// Default 1e-9.
  double min_height = 1e-9;
  /// Problems (empty when valid).
  std::vector<std::string> validate() const;
};

/// Settings of the rest detector: the stillness measure of core/math/stillness.hpp (mean gyro
/// norm and acc STD over a window) on a whole recording, then a least duration and a trim.
/// Its limits are tighter than the session engine's (0.05 rad/s, 0.15 m/s^2): the engine
/// decides live, while the operator waits, and its static spans are shortened afterwards
/// (section_settle_s); these sections are averaged as they are (only trim_s) into the
/// orientation that is evaluated, and the recording is complete, so a strict limit costs no
/// more than a shorter section.
struct RestSectionParams {
  /// Window for the gyro mean norm and the accelerometer spread, s; each window decides for
  /// its centre. Default 0.5 (as the session engine: long enough to average the noise, short
  /// against the 2 s moves of the 18 deg method).
  double window_s = 0.5;
  /// Rest when the windowed mean gyro norm is below this, rad/s. Default 0.035 (2 deg/s: above
  /// uncalibrated gyro biases of about 0.6 deg/s, which are not removed here, below the 9 deg/s
  /// of an 18 deg step in 2 s).
  double gyr_threshold_rad_s = 0.035;
  /// Rest when the windowed RMS deviation of acc from its window mean (root of the summed
  /// per-axis variances) is below this, m/s^2. Default 0.1 (BMI160 noise is about 0.02 m/s^2
  /// per axis and sample at 204.8 Hz, 0.035 m/s^2 summed over the axes).
  double acc_threshold_m_s2 = 0.1;
  /// Least duration of a rest, s (shorter still phases inside moves are ignored). Default 3.
  double min_duration_s = 3.0;
  /// Removed at both ends of each rest, s: the frame's swing after a move (about 0.25 deg,
  /// 1.6 Hz, fading in about 0.7 s) is below the gyro threshold before it has died out.
  /// Default 1.0.
  double trim_s = 1.0;
  /// Problems (empty when valid).
  std::vector<std::string> validate() const;
};

/// What the thesis detector found, for plots and troubleshooting.
struct ThesisSectionDetection {
  std::vector<SampleRange> sections;  ///< static sections after the margins, in order
  std::vector<std::size_t> peaks;     ///< sample indices of the rotation peaks, in order
  std::size_t margin_samples = 0;     ///< margin used
  /// Sections dropped because the margins left nothing (a hold shorter than 2 margins).
  std::size_t n_dropped_short = 0;
};

/// Thesis detector on the orientation series q_ES of one filter (sample rate rate_hz).
/// `protocol_margin` is used when params.margin_samples < 0.
ThesisSectionDetection detectSectionsThesis(std::span<const Quat> q_ES, double rate_hz,
                                            const ThesisSectionParams& params, int protocol_margin);

/// Rest detector on a recording in SI units (acc m/s^2, gyr rad/s). Sections in order.
std::vector<SampleRange> detectRestSections(const Recording& rec, const RestSectionParams& params);

/// Checks that `found` sections fit the static steps of `protocol` one to one, in order.
/// The error names `where` (file, filter), the method, the counts found and expected.
Result<void> checkSectionCount(const std::vector<SampleRange>& found,
                               const protocols::Protocol& protocol, SectionMethod method,
                               const std::string& where);

}  // namespace gimballab::core::evaluation
