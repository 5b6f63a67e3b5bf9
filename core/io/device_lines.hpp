#pragma once
/// \file device_lines.hpp
/// The text line protocol of live devices (serial port or UDP) and the device profile that
/// says how to read its numbers. Pure, no I/O apart from loadDeviceProfile; the live streams
/// (core/io/live_stream.hpp) and the GUI sources feed received bytes into DeviceLineDecoder.
///
/// Line protocol (also resources/devices/README.md):
///   one sample per text line, ASCII, fields separated by commas, line end "\n" ("\r\n" ok):
///     t_ms,ax,ay,az,gx,gy,gz
///   t_ms   device time in milliseconds (integer or decimal), non-decreasing; a smaller value
///          than the last one is taken as a device restart (or a 32-bit wrap) and the time
///          continues from the last sample plus one sample interval (the measured one when
///          known, else the profile's nominal one)
///   ax..az accelerometer, gx..gz gyroscope, in the sensor frame, as numbers whose unit and
///          scale the device profile gives: value_in_unit = number * scale, with the acc unit
///          "g" or "m/s^2" and the gyr unit "deg/s" or "rad/s"
///   counter a non-negative integer counting the samples on the device (optional, profile key
///          "counter"): a jump by more than one counts the samples between as dropped (modulo
///          the counter's wrap, "counter": {"modulo": 65536}); a step back without a wrap is a
///          restart
///   Empty lines and lines starting with '#' (banners, comments) are ignored. Any other line
///   that is not exactly seven finite numbers is malformed: it is counted and reported with
///   its text and line number, and the stream goes on. Any line longer than 256 characters
///   (a comment too) is malformed as well (noise on the wire without line ends); it is
///   counted once and reading resumes at the next line end. The samples and the counts do
///   not depend on how the bytes are split into the pieces fed.
///   UDP: the same lines, one or more per datagram; a datagram ends its last line even
///   without "\n" (DeviceLineDecoder::flushPartial).
///
/// Time: sample times are the device's own clock (t_ms), in s from the first sample; nothing
/// is resampled and the nominal rate never sets a sample time (apart from the one interval
/// bridging a device restart). The decoder measures the device's rate from its time stamps
/// and counts the samples that time-stamp gaps show missing.
///
/// Device profile (resources/devices/*.json):
///   {"format": "gimballab-device", "name": "...", "baud": 115200,
///    "acc": {"unit": "g", "scale": 0.00048828125}, "gyr": {"unit": "deg/s", "scale": 0.0609756},
///    "rate_hz": 100, "stall_s": 1, "counter": {"modulo": 65536}}   (counter optional)
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/recording.hpp"
#include "core/result.hpp"

namespace gimballab::core::io {

/// How a device's numbers become SI samples, and what to expect from it.
struct DeviceProfile {
  std::string name = "generic (g, deg/s)";  ///< shown in the UI
  std::int32_t baud = 115200;               ///< serial baud rate (8N1). Default: 115200
  std::string acc_unit = "g";               ///< "g" or "m/s^2". Default: "g"
  double acc_scale = 1.0;                   ///< number * scale = value in acc_unit. Default: 1
  std::string gyr_unit = "deg/s";           ///< "deg/s" or "rad/s". Default: "deg/s"
  double gyr_scale = 1.0;                   ///< number * scale = value in gyr_unit. Default: 1
  double rate_hz = 100.0;                   ///< nominal (expected) sampling rate, Hz. Default: 100
  double stall_s = 1.0;                     ///< silence before "no data" is reported, s. Default: 1
  bool counter = false;                     ///< lines end with a sample counter (8 fields). Default: no
  double counter_modulo = 0.0;              ///< the counter wraps to 0 at this value; 0 = never

  /// Factor from a line's acc number to m/s^2 (scale times 9.81 for g).
  double accToSi() const;
  /// Factor from a line's gyro number to rad/s (scale times pi/180 for deg/s).
  double gyrToSi() const;
  /// Problems with the values (unknown unit, non-positive scale, baud, rate), empty if valid.
  std::vector<std::string> validate() const;
};

/// Parses a device profile JSON text; `where` names the source in messages (a path). Errors
/// are ErrorKind::Format with where.file = `where` and where.field = the JSON key at fault
/// ("rate_hz", "acc.unit", ...).
Result<DeviceProfile> parseDeviceProfile(std::string_view json, std::string where);
/// Loads a device profile file: ErrorKind::Io when it cannot be read, else as
/// parseDeviceProfile.
Result<DeviceProfile> loadDeviceProfile(const std::string& path);

/// One line that could not be used.
struct MalformedLine {
  std::int64_t line_no = 0;  ///< 1-based count of lines received (comments included)
  std::string text;          ///< the line as received (bytes, cut to 256 characters)
  std::string reason;        ///< why it was refused
};

/// Turns the bytes of the line protocol into samples. Pure, no I/O.
class DeviceLineDecoder {
 public:
  /// Longest line accepted, characters (without the line end).
  static constexpr std::size_t kMaxLine = 256;
  /// A time-stamp step longer than this many nominal intervals means samples were dropped.
  static constexpr double kGapIntervals = 1.5;

  explicit DeviceLineDecoder(DeviceProfile profile = {});
  /// Feeds received bytes; returns the samples of every complete line among them (SI units,
  /// t_s on the device clock from the first sample; metadata as emptyChunk()).
  Recording feed(std::string_view bytes);
  /// Treats buffered bytes without a line end as a complete line (end of a datagram).
  Recording flushPartial();
  /// Malformed lines since the last call.
  std::vector<MalformedLine> takeMalformed();
  /// Malformed lines in total.
  std::int64_t malformedCount() const { return m_malformedCount; }
  /// Good samples in total.
  std::int64_t sampleCount() const { return m_samples; }
  /// Device restarts (time going backwards) seen.
  int restarts() const { return m_restarts; }
  const DeviceProfile& profile() const { return m_profile; }
  /// An empty chunk with this device's metadata (format "device", nominal rate, name).
  Recording emptyChunk() const;

  /// The device's sampling rate measured from the time stamps of the good samples, Hz: the
  /// mean of the regular intervals (those up to kGapIntervals nominal intervals; intervals
  /// across a restart are left out). 0 until two samples in a row arrived.
  double measuredRate_hz() const;
  /// Samples missing according to the time stamps: every step longer than kGapIntervals
  /// nominal intervals counts round(step / interval) - 1 samples, with the measured interval
  /// (the nominal one while none is measured). Steps across a restart are left out.
  std::int64_t droppedSamples() const;
  /// Time-stamp gaps (steps longer than kGapIntervals nominal intervals) seen.
  std::int64_t gapCount() const { return m_gapCount; }
  /// Samples missing by the device's sample counter (profile with "counter"; 0 without):
  /// with a counter, droppedSamples() is this count, the time stamps only time the samples.
  std::int64_t counterDrops() const { return m_counterDrops; }

 private:
  void decodeLine(std::string_view raw, Recording& out);
  void reject(std::string_view line, std::string reason);
  /// The measured mean interval, s, or the nominal one when none is measured yet.
  double interval_s() const;

  DeviceProfile m_profile;
  std::string m_buffer;
  std::int64_t m_lineNo = 0, m_malformedCount = 0, m_samples = 0;
  int m_restarts = 0;
  bool m_skipToLineEnd = false;  // inside an over-long line that was already reported
  std::optional<double> m_firstMs, m_lastMs;
  double m_offset_s = 0.0, m_lastT_s = 0.0;
  // Rate and drop statistics over the device's time stamps.
  double m_regularSum_s = 0.0;
  std::int64_t m_regularCount = 0;
  std::map<double, std::int64_t> m_gaps_s;  // gap length, s -> how often (few distinct lengths)
  std::int64_t m_gapCount = 0;
  std::optional<double> m_lastCounter;
  std::int64_t m_counterDrops = 0;
  std::vector<MalformedLine> m_malformed;
};

}  // namespace gimballab::core::io
