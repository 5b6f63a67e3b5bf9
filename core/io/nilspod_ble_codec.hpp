#pragma once
/// \file nilspod_ble_codec.hpp
/// The NilsPod's Bluetooth LE protocol as bytes, without Qt and without a radio: the GATT
/// services and characteristics, the command bytes, the configuration characteristics and the
/// streamed sample packets. The transport (core/io/nilspod_ble_transport.hpp) moves the bytes.
///
/// Facts (the NilsPod firmware as its Android client library describes it):
///   streaming service  6e400001-b5a3-f393-e0a9-e50e24dcca9e (Nordic UART layout)
///     commands         6e400002-...  write: one command, 1-2 bytes
///     streaming        6e400003-...  notify: whole samples while streaming
///   configuration service 98ff0000-770d-4a83-9e9b-ce6bbd75e472
///     system state     98ff0a0a-...  read / notify: error code, operation state, power
///                                    state, error flags, battery level (%)
///     sensor config    98ff0202-...  read: uint16 little-endian sensor bit mask, from firmware
///                                    0.16.0 on one byte with the acc range code (low nibble)
///                                    and the gyro range code (high nibble), ..., last byte the
///                                    sample size; before 0.16.0 no range byte (mask, sample
///                                    size) and the ranges are the defaults, 16 g and 2000 deg/s
///     date time        98ff0404-...  write: the sensor clock, Unix seconds (UTC) as uint32
///                                    big-endian
///     sampling rate    98ff0505-...  read: first byte k, rate = 1024 / k Hz
///                                    (k = 1, 2, 4, 5, 10, 20, 40, 80, 160)
///   device information service 0000180a-... (Bluetooth SIG)
///     firmware revision 00002a26-... read: "major.minor.patch" as text
///   commands: C0 clear events, C1 stop streaming, C2 start streaming, C3 stop logging (to
///   the flash), C4 start logging, F2 read session list, A0 default configuration, CF FF reset
///   system state error codes (byte 0): 0 success, 1 unknown command, 2 invalid state (also
///   reported by sensors right after connecting: no refusal), 3 invalid argument, 4 no memory,
///   5 too many sessions; error flags (byte 3) bit 0x80 is a power-loss warning, not an error
///   sample (sample-size bytes; a notification holds one or more): only the enabled sensors, in
///   this order, all little-endian: gyro x, y, z int16, acc x, y, z int16, mag x, y, z int16,
///   baro int16 ((v + 101325) / 100 mbar), analog 3 x uint8, ECG int32, PPG int32, temperature
///   int16 (v / 512 + 23 degC); in the last two bytes a 16-bit sample counter, little-endian,
///   that wraps at 65536
///   ATT MTU: 23 bytes unless the link negotiates more (the client asks for 247); a notification
///   carries at most MTU - 3 bytes (20 at the default)
///   scaling (BMI160): gyro 16.4 LSB per deg/s at +-2000 deg/s (x 2000 / range), acc 32768 /
///   range_g LSB per g; range codes acc 0x03 2 g, 0x05 4 g, 0x08 8 g, 0x0C 16 g; gyro 0x00
///   2000, 0x10 1000, 0x20 500, 0x30 250, 0x40 125 deg/s (high nibble)
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/recording.hpp"
#include "core/result.hpp"

namespace gimballab::core::io::nilspod_ble {

inline constexpr std::string_view kStreamingService = "6e400001-b5a3-f393-e0a9-e50e24dcca9e";
inline constexpr std::string_view kCommandCharacteristic = "6e400002-b5a3-f393-e0a9-e50e24dcca9e";
inline constexpr std::string_view kStreamingCharacteristic = "6e400003-b5a3-f393-e0a9-e50e24dcca9e";
inline constexpr std::string_view kConfigurationService = "98ff0000-770d-4a83-9e9b-ce6bbd75e472";
inline constexpr std::string_view kSystemStateCharacteristic = "98ff0a0a-770d-4a83-9e9b-ce6bbd75e472";
inline constexpr std::string_view kSensorConfigCharacteristic = "98ff0202-770d-4a83-9e9b-ce6bbd75e472";
inline constexpr std::string_view kDateTimeCharacteristic = "98ff0404-770d-4a83-9e9b-ce6bbd75e472";
inline constexpr std::string_view kSamplingRateCharacteristic = "98ff0505-770d-4a83-9e9b-ce6bbd75e472";
inline constexpr std::string_view kDeviceInformationService = "0000180a-0000-1000-8000-00805f9b34fb";
inline constexpr std::string_view kFirmwareRevisionCharacteristic = "00002a26-0000-1000-8000-00805f9b34fb";

/// The ATT MTU every link starts with, the MTU the client asks for, and the bytes of a
/// notification that the ATT header leaves at an MTU.
inline constexpr int kDefaultMtu = 23;
inline constexpr int kRequestedMtu = 247;
constexpr int notificationPayload(int mtu) { return mtu - 3; }

using Bytes = std::vector<std::uint8_t>;

enum class Command : std::uint8_t {
  ClearEvents = 0xC0,
  StopStreaming = 0xC1,
  StartStreaming = 0xC2,
  StopLogging = 0xC3,
  StartLogging = 0xC4,
  ReadSessionList = 0xF2,
  DefaultConfig = 0xA0,
  Reset = 0xCF,  ///< sent as CF FF
};
/// The bytes written to the command characteristic.
Bytes commandBytes(Command c);
/// "start streaming", ... for messages.
std::string_view toString(Command c);

/// The sensor's operation state (system state byte 1).
enum class OperationState : std::uint8_t { Idle, Streaming, Logging, SessionDownload, SessionList, FlashErase, SavingConfig };
std::string_view toString(OperationState s);

/// The system state's error codes (byte 0).
enum ErrorCode : std::uint8_t {
  kSuccess = 0, kUnknownCommand = 1, kInvalidState = 2, kInvalidArgument = 3, kNoMemory = 4, kMaxNumSessions = 5
};

struct SystemState {
  /// 0 success, 1 unknown command, 2 invalid state, 3 invalid argument, 4 no memory, 5 too many
  /// sessions. Sensors report 2 right after a connect with nothing refused: 2 is no refusal.
  std::uint8_t error_code = 0;
  OperationState state = OperationState::Idle;
  std::uint8_t power_state = 0;  ///< 0 no power, 0x01 wireless charging complete, 0x10 charging, 0x11 wireless charging
  /// 0x01 BMI160, 0x02 BMP280, 0x04 flash, 0x08 RTC, 0x10 ECG, 0x20 PPG failed; 0x80 the power
  /// was lost once (a warning, not a failure: see hardwareErrorFlags()).
  std::uint8_t error_flags = 0;
  int battery_percent = 0;
};
/// The error flags that name a failed part (the power-loss warning 0x80 left out).
constexpr std::uint8_t hardwareErrorFlags(std::uint8_t flags) { return flags & 0x7F; }
/// Parses the system state characteristic. Errors: Protocol (too short, unknown state).
Result<SystemState> parseSystemState(std::span<const std::uint8_t> bytes);
/// Bytes of a system state (for a simulated sensor).
Bytes encodeSystemState(const SystemState& s);

/// Sensor bit mask (sensor configuration, first two bytes).
enum SensorBits : std::uint16_t {
  kAcc = 0x0001, kGyr = 0x0002, kMag = 0x0004, kBaro = 0x0008, kAnalog = 0x0010, kEcg = 0x0020, kPpg = 0x0040, kTemperature = 0x0080
};

/// The firmware revision of the Device Information service ("0.17.2").
struct FirmwareRevision {
  int major = 0, minor = 0, patch = 0;
  bool atLeast(int ma, int mi, int pa = 0) const;
  /// "0.17.2".
  std::string text() const;
};
/// Parses the firmware revision string (trailing NULs and blanks, a leading "v" and anything
/// after the numbers ignored; the patch may be missing). Errors: Protocol (no "major.minor").
Result<FirmwareRevision> parseFirmwareRevision(std::span<const std::uint8_t> bytes);
/// The string's bytes (for a simulated sensor).
Bytes encodeFirmwareRevision(const FirmwareRevision& fw);

/// The layout of the sensor configuration characteristic: with the range byte (firmware 0.16.0
/// and newer) or without it (older firmware: the ranges are the defaults, 16 g, 2000 deg/s).
enum class ConfigLayout { WithRanges, WithoutRanges };
/// The layout firmware `fw` uses.
ConfigLayout configLayout(const FirmwareRevision& fw);

/// What the sensor's configuration says about the streamed samples.
struct SensorConfig {
  std::uint16_t sensors = kAcc | kGyr;
  double acc_range_g = 16.0;
  double gyr_range_dps = 2000.0;
  /// False when the configuration has no range byte (firmware before 0.16.0) and the ranges
  /// are the defaults above.
  bool ranges_reported = true;
  int sample_size = 14;  ///< bytes per streamed sample, counter included
  double rate_hz = 102.4;

  bool has(SensorBits b) const { return (sensors & b) != 0; }
  /// LSB per g and per deg/s of the current ranges.
  double accLsbPerG() const { return 32768.0 / acc_range_g; }
  double gyrLsbPerDps() const { return 16.4 * 2000.0 / gyr_range_dps; }
  /// "acc +-16 g, gyro +-2000 deg/s, 102.4 Hz, 14-byte samples".
  std::string describe() const;
};
/// Parses the sensor configuration characteristic into `into` (sensors, ranges, sample size).
/// WithoutRanges: no range byte is read, the ranges are 16 g and 2000 deg/s and
/// ranges_reported is false. Errors: Protocol (too short: 4 bytes with the range byte, 3
/// without; a range code that is none of the known ones, a sample size smaller than the enabled
/// sensors need); `into` is unchanged on error.
Result<void> parseSensorConfig(std::span<const std::uint8_t> bytes, SensorConfig& into,
                               ConfigLayout layout = ConfigLayout::WithRanges);
/// Parses the sampling rate characteristic. Errors: Protocol (empty, unknown code).
Result<double> parseSamplingRate(std::span<const std::uint8_t> bytes);
/// Bytes of the two characteristics (for a simulated sensor). Errors: Usage for a range or
/// rate without a code.
Result<Bytes> encodeSensorConfig(const SensorConfig& c, ConfigLayout layout = ConfigLayout::WithRanges);
Result<Bytes> encodeSamplingRate(double rate_hz);
/// The byte size of one sample for the enabled sensors: 6 per IMU sensor, 2 for the counter
/// and the other sensors' bytes (mag 6, baro 2, analog 3, ECG 4, PPG 4, temperature 2).
int minimumSampleSize(std::uint16_t sensors);
/// The 4 bytes of the date time characteristic: `unix_s` (whole seconds, UTC) big-endian.
Bytes encodeDateTime(std::uint32_t unix_s);
/// The seconds of the date time characteristic. Errors: Protocol (not 4 bytes).
Result<std::uint32_t> parseDateTime(std::span<const std::uint8_t> bytes);

/// Turns the notifications of the streaming characteristic into samples (SI units, time from
/// the sample counter: t = (counter - first counter) / rate, the counter unwrapped), counting
/// the samples the counter shows missing.
class PacketDecoder {
 public:
  explicit PacketDecoder(SensorConfig config);
  /// The most bytes one notification carries on the link (notificationPayload(mtu)); 0: no
  /// limit (the default). A sample larger than the limit cannot come whole in one
  /// notification: decode() then joins the pieces (reassembling()).
  void setNotificationLimit(std::size_t bytes);
  std::size_t notificationLimit() const { return m_limit; }
  /// Whether samples are joined from several notifications (sample size above the limit).
  bool reassembling() const { return m_limit > 0 && static_cast<std::size_t>(m_config.sample_size) > m_limit; }
  /// One notification: whole samples. A notification whose size is not a multiple of the
  /// sample size is refused whole (counted in malformed(), lastProblem() says why). When
  /// reassembling, the notifications are pieces of the sample bytes in order: whole samples are
  /// decoded as soon as their last piece is there; a notification shorter than the limit ends a
  /// sample, so a sample still incomplete after it lost a piece and is dropped (malformed()).
  Recording decode(std::span<const std::uint8_t> notification);
  std::int64_t counterDrops() const { return m_drops; }
  std::int64_t malformed() const { return m_malformed; }
  std::int64_t samples() const { return m_samples; }
  const std::string& lastProblem() const { return m_problem; }
  const SensorConfig& config() const { return m_config; }
  /// Starts the time axis again (a new stream).
  void restart();

 private:
  SensorConfig m_config;
  std::optional<std::uint16_t> m_last;
  std::int64_t m_unwrapped = 0, m_first = 0, m_drops = 0, m_malformed = 0, m_samples = 0;
  std::string m_problem;
  std::size_t m_limit = 0;
  Bytes m_partial;  ///< bytes of a sample whose last piece has not come yet

  void decodeSamples(std::span<const std::uint8_t> whole, Recording& out);
};

/// One sample's bytes for the configuration (gyro and acc in counts, the other sensors' bytes
/// zero, the counter little-endian in the last two bytes), for a simulated sensor.
Bytes encodeSample(const SensorConfig& c, const std::int16_t gyr[3], const std::int16_t acc[3], std::uint16_t counter);

}  // namespace gimballab::core::io::nilspod_ble
