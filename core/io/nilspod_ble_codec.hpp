#pragma once
/// \file nilspod_ble_codec.hpp
/// The NilsPod's Bluetooth LE protocol as bytes, without Qt and without a radio: the GATT
/// services and characteristics, the command bytes, the configuration characteristics and the
/// streamed sample packets. The transport (core/io/nilspod_ble_transport.hpp) moves the bytes.
///
/// Facts (the NilsPod firmware as its public Android library describes it):
///   streaming service  6e400001-b5a3-f393-e0a9-e50e24dcca9e (Nordic UART layout)
///     commands         6e400002-...  write: one command, 1-2 bytes
///     streaming        6e400003-...  notify: whole samples while streaming
///   configuration service 98ff0000-770d-4a83-9e9b-ce6bbd75e472
///     system state     98ff0a0a-...  read / notify: error code, operation state, power
///                                    state, error flags, battery level (%)
///     sensor config    98ff0202-...  read: uint16 little-endian sensor bit mask, then one byte
///                                    with the acc range code (low nibble) and the gyro range
///                                    code (high nibble), ..., last byte the sample size
///     sampling rate    98ff0505-...  read: first byte k, rate = 1024 / k Hz
///                                    (k = 1, 2, 4, 5, 10, 20, 40, 80, 160)
///   commands: C0 clear events, C1 stop streaming, C2 start streaming, C3 stop logging (to
///   the flash), C4 start logging, F2 read session list, A0 default configuration, CF FF reset
///   sample (sample-size bytes; a notification holds one or more): gyro x, y, z as int16
///   little-endian (if enabled), acc x, y, z as int16 little-endian (if enabled), then the other
///   enabled sensors' bytes, and in the last two bytes a 16-bit sample counter, big-endian,
///   that wraps at 65536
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
inline constexpr std::string_view kSamplingRateCharacteristic = "98ff0505-770d-4a83-9e9b-ce6bbd75e472";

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

struct SystemState {
  std::uint8_t error_code = 0;  ///< 0 success, 1 unknown command, 2 invalid state, 3 invalid argument, 4 no memory, 5 too many sessions
  OperationState state = OperationState::Idle;
  std::uint8_t power_state = 0;  ///< 0 no power, 0x01 wireless charging complete, 0x10 charging, 0x11 wireless charging
  std::uint8_t error_flags = 0;  ///< 0x01 BMI160, 0x02 BMP280, 0x04 flash, 0x08 RTC, 0x10 ECG, 0x20 PPG failed
  int battery_percent = 0;
};
/// Parses the system state characteristic. Errors: Protocol (too short, unknown state).
Result<SystemState> parseSystemState(std::span<const std::uint8_t> bytes);
/// Bytes of a system state (for a simulated sensor).
Bytes encodeSystemState(const SystemState& s);

/// Sensor bit mask (sensor configuration, first two bytes).
enum SensorBits : std::uint16_t {
  kAcc = 0x0001, kGyr = 0x0002, kMag = 0x0004, kBaro = 0x0008, kAnalog = 0x0010, kEcg = 0x0020, kPpg = 0x0040, kTemperature = 0x0080
};

/// What the sensor's configuration says about the streamed samples.
struct SensorConfig {
  std::uint16_t sensors = kAcc | kGyr;
  double acc_range_g = 16.0;
  double gyr_range_dps = 2000.0;
  int sample_size = 14;  ///< bytes per streamed sample, counter included
  double rate_hz = 102.4;

  bool has(SensorBits b) const { return (sensors & b) != 0; }
  /// LSB per g and per deg/s of the current ranges.
  double accLsbPerG() const { return 32768.0 / acc_range_g; }
  double gyrLsbPerDps() const { return 16.4 * 2000.0 / gyr_range_dps; }
  /// "acc +-16 g, gyro +-2000 deg/s, 102.4 Hz, 14-byte samples".
  std::string describe() const;
};
/// Parses the sensor configuration characteristic into `into` (sensors, ranges, sample
/// size). Errors: Protocol (too short, a range code that is none of the known ones, a sample
/// size smaller than the enabled sensors need).
Result<void> parseSensorConfig(std::span<const std::uint8_t> bytes, SensorConfig& into);
/// Parses the sampling rate characteristic. Errors: Protocol (empty, unknown code).
Result<double> parseSamplingRate(std::span<const std::uint8_t> bytes);
/// Bytes of the two characteristics (for a simulated sensor). Errors: Usage for a range or
/// rate without a code.
Result<Bytes> encodeSensorConfig(const SensorConfig& c);
Result<Bytes> encodeSamplingRate(double rate_hz);
/// The byte size of one sample for the enabled sensors: 6 per IMU sensor, 2 for the counter
/// and the other sensors' bytes (mag 6, baro 2, analog 3, temperature 2; ECG / PPG unknown: 0).
int minimumSampleSize(std::uint16_t sensors);

/// Turns the notifications of the streaming characteristic into samples (SI units, time from
/// the sample counter: t = (counter - first counter) / rate, the counter unwrapped), counting
/// the samples the counter shows missing.
class PacketDecoder {
 public:
  explicit PacketDecoder(SensorConfig config);
  /// One notification: whole samples. A notification whose size is not a multiple of the
  /// sample size is refused whole (counted in malformed(), lastProblem() says why).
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
};

/// One sample's bytes for the configuration (gyro and acc in counts, the other sensors' bytes
/// zero), for a simulated sensor.
Bytes encodeSample(const SensorConfig& c, const std::int16_t gyr[3], const std::int16_t acc[3], std::uint16_t counter);

}  // namespace gimballab::core::io::nilspod_ble
