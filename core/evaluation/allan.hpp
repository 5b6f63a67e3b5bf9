#pragma once
/// \file allan.hpp
/// Noise characterisation of a static recording: the overlapping Allan deviation of each
/// channel on octave-spaced averaging times, and the noise figures read off its slopes
/// (IEEE Std 952-1997, Annex C; El-Sheimy, Hou, Niu, "Analysis and modeling of inertial
/// sensors using Allan variance", IEEE TIM 57(1), 2008):
/// - white noise, slope -1/2: sigma(tau) = N / sqrt(tau); N is the line's value at tau = 1 s,
///   the angle random walk of a gyroscope and the velocity random walk of an accelerometer;
/// - bias instability, the flat part: B = min_tau sigma(tau) / 0.664 (the minimum of the curve
///   of a flicker-noise bias is sqrt(2 ln 2 / pi) B = 0.664 B);
/// - rate random walk, slope +1/2: sigma(tau) = K sqrt(tau / 3); K is the line's value at
///   tau = 3 s, read from the rising part after the minimum with the white noise taken off
///   (K^2 = 3 (sigma^2 - N^2 / tau) / tau).
/// Channels in the units of the recording CSV: acc m/s^2, gyr deg/s.
#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/recording.hpp"
#include "core/result.hpp"
#include "core/result_table.hpp"

namespace gimballab::core::evaluation {

/// Settings of the Allan analysis.
struct AllanParams {
  /// Least number of averaging windows (n / m) at the longest tau; fewer make the last points
  /// too noisy to read. Default 8 (relative error of the last point about 25 %).
  double min_windows = 8.0;
  /// Least duration of the analysed span, s. Default 10 (a few octaves above 1 s).
  double min_duration_s = 10.0;
  /// Local slopes within this distance of -1/2 (white noise) or +1/2 (rate random walk) count
  /// as that line. Default 0.1.
  double slope_tolerance = 0.1;
  /// Window of the stillness check, s. Default 1.
  double still_window_s = 1.0;
  /// A gyroscope channel whose windowed mean moves by more than this is not static, deg/s.
  /// Default 1 (a turn of the slowest dial is tens of deg/s; bias walk over an hour is 0.01).
  double still_gyr_dps = 1.0;
  /// An accelerometer channel whose windowed mean moves by more than this is not static, m/s^2.
  /// Default 0.2 (a tilt of about 1.2 deg).
  double still_acc_m_s2 = 0.2;

  /// Problems: non-positive or non-finite settings.
  std::vector<std::string> validate() const;
};

/// Factor between the minimum of the Allan deviation and the bias instability:
/// sigma_min = sqrt(2 ln 2 / pi) B = 0.664 B.
inline constexpr double kBiasInstabilityFactor = 0.664;

/// The Allan deviation of one channel and its figures, in the channel's unit u (m/s^2 or
/// deg/s). A figure that the curve does not show is NaN.
struct AllanChannel {
  std::string key;           ///< CSV column name, e.g. "gyr_x_deg_s"
  std::string unit;          ///< "m/s^2" or "deg/s"
  std::vector<double> adev;  ///< overlapping Allan deviation at each tau, u
  /// White-noise coefficient N, u*sqrt(s) (u/sqrt(Hz)): the -1/2 line at tau = 1 s.
  double white = 0.0;
  double white_tau_lo_s = 0.0;  ///< first tau of the points the -1/2 line was fitted to, s
  double white_tau_hi_s = 0.0;  ///< last tau of those points, s
  bool white_on_line = false;   ///< false: no -1/2 stretch; N read at the slope nearest -1/2
  /// Bias instability B = min adev / 0.664, u.
  double bias_instability = 0.0;
  double bias_instability_tau_s = 0.0;  ///< tau of the minimum, s
  /// Rate random walk K, u/sqrt(s): the +1/2 line at tau = 3 s; NaN when the curve does not
  /// rise after its minimum (too short a recording for the bias walk to show).
  double rate_random_walk = 0.0;
  double rrw_tau_lo_s = 0.0;  ///< first tau of the rising points used, s (0 without them)
  double rrw_tau_hi_s = 0.0;  ///< last tau of those points, s
};

/// The noise analysis of a recording span.
struct AllanResult {
  std::string file;            ///< source of the recording
  double rate_hz = 0.0;        ///< sampling rate used (tau0 = 1 / rate_hz), Hz
  std::size_t n_samples = 0;   ///< samples analysed
  double from_s = 0.0;         ///< start of the span, s (recording time)
  double to_s = 0.0;           ///< end of the span, s
  std::vector<double> taus_s;  ///< averaging times m tau0, m = 1, 2, 4, ..., s
  /// acc_x_m_s2, acc_y_m_s2, acc_z_m_s2, gyr_x_deg_s, gyr_y_deg_s, gyr_z_deg_s.
  std::array<AllanChannel, 6> channels;
  std::vector<Warning> warnings;  ///< not static (naming the channel), curve without a minimum
};

/// Overlapping Allan deviation of the rate samples `y` (sample interval tau0_s) at the cluster
/// sizes `m` (each in [1, (n-1)/2]): sigma^2(m tau0) = sum_k (ybar_{k+m} - ybar_k)^2 /
/// (2 (n - 2m + 1)) with ybar_k the mean of y[k .. k+m). Sizes out of range give NaN.
std::vector<double> overlappingAllanDeviation(const std::vector<double>& y,
                                              const std::vector<std::size_t>& m);

/// Octave-spaced cluster sizes 1, 2, 4, ... while n / m >= min_windows (and 2m < n).
std::vector<std::size_t> octaveClusterSizes(std::size_t n, double min_windows);

/// The figures of one channel from its Allan curve (taus_s and adev of equal length).
AllanChannel allanFigures(std::string key, std::string unit, const std::vector<double>& taus_s,
                          std::vector<double> adev, double slope_tolerance);

/// Allan analysis of the span [from_s, to_s) of a recording in SI units (acc m/s^2, gyr rad/s;
/// shown as m/s^2 and deg/s). Errors: raw units (Units), no rate (Rate), a span outside the
/// recording or empty (Usage, field "from_s" / "to_s"), too short a span (Usage, field
/// "duration"), bad params (Usage). A channel whose windowed mean moves is named in a warning.
Result<AllanResult> allanAnalysis(const Recording& rec, const AllanParams& params = {},
                                  std::optional<double> from_s = std::nullopt,
                                  std::optional<double> to_s = std::nullopt);

/// JSON of the `noise` command (docs/CLI.md): taus_s, adev per channel key, gyr_arw_deg_rt_h,
/// gyr_bias_instability_deg_h, acc_vrw_m_s_rt_h, acc_bias_instability_m_s2 (x, y, z) and
/// beyond the contract gyr_rrw_deg_h_rt_h, acc_rrw_m_s2_rt_h, the taus of the minima
/// (gyr_ / acc_bias_instability_tau_s), bias_instability_factor, rate_hz, n_samples, from_s,
/// to_s, file and warnings. NaN figures are null.
nlohmann::json allanJson(const AllanResult& r);

/// The figures table, one row per channel: random walk (ARW deg/sqrt(h) or VRW m/s/sqrt(h)),
/// bias instability (deg/h or m/s^2) and the tau of the minimum, rate random walk
/// (deg/h/sqrt(h) or m/s^2/sqrt(h)), with notes on how each is read (the
/// warnings are not among them: AllanResult::warnings).
ResultTable allanTable(const AllanResult& r);

}  // namespace gimballab::core::evaluation
