#pragma once
/// \file nilspod_ble_transport.hpp
/// A NilsPod over Bluetooth LE as a live source, without Qt: the transport interface (scan,
/// connect, discover the services, read / write a characteristic, notifications), the sensor's
/// flow on top of it (connect, read the configuration, start / stop streaming, start / stop
/// logging to the sensor's flash), the LiveStream "ble:ADDRESS" and a simulated sensor
/// (FakePeripheral) that speaks the protocol of nilspod_ble_codec.hpp byte for byte.
///
/// The radio is behind Transport: the app registers a Qt Bluetooth implementation
/// (ui/ble_transport_qt.hpp) with setTransportFactory(); tests register a FakePeripheral.
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "core/io/live_stream.hpp"
#include "core/io/nilspod_ble_codec.hpp"
#include "core/recording.hpp"
#include "core/result.hpp"

namespace gimballab::core::io::nilspod_ble {

struct Advertisement {
  std::string address;  ///< "C4:9E:8A:12:6F:13" (or a platform id)
  std::string name;     ///< "NilsPodX-6F13"
  int rssi = 0;         ///< dBm
};

struct Notification {
  std::string characteristic;  ///< UUID, lower case
  Bytes value;
};

/// The Bluetooth LE link to one peripheral. Calls block for at most their timeout. Errors:
/// Device (no adapter, not found, link lost, characteristic missing), Io, State (not connected).
class Transport {
 public:
  virtual ~Transport();
  /// Peripherals seen advertising within `timeout_s`.
  virtual Result<std::vector<Advertisement>> scan(double timeout_s) = 0;
  /// Connects and discovers the services and characteristics.
  virtual Result<void> connect(const std::string& address, double timeout_s) = 0;
  /// The service UUIDs discovered (lower case).
  virtual std::vector<std::string> services() const = 0;
  virtual Result<Bytes> read(std::string_view service, std::string_view characteristic, double timeout_s) = 0;
  virtual Result<void> write(std::string_view service, std::string_view characteristic, const Bytes& value) = 0;
  /// Enables notifications of a characteristic.
  virtual Result<void> subscribe(std::string_view service, std::string_view characteristic) = 0;
  /// Waits up to `max_wait_s` for notifications and returns those that arrived. Error Device
  /// when the link was lost.
  virtual Result<std::vector<Notification>> wait(double max_wait_s) = 0;
  virtual void disconnect() = 0;
  virtual bool connected() const = 0;
};

using TransportFactory = std::function<std::unique_ptr<Transport>()>;
/// Registers how transports are made (the app: Qt Bluetooth; tests: a fake). Empty = none.
void setTransportFactory(TransportFactory f);
/// A new transport, or nullptr when none is registered (a build without Qt Bluetooth).
std::unique_ptr<Transport> makeTransport();
/// Whether a factory is registered.
bool transportAvailable();

/// The NilsPod's flow over a transport.
class Sensor {
 public:
  explicit Sensor(std::unique_ptr<Transport> transport);
  /// Connects to `address`, checks the services, reads the sensor configuration, the sampling
  /// rate and the system state, and subscribes to the streaming and system state
  /// characteristics. Errors name the address and what is missing.
  Result<SensorConfig> connect(const std::string& address, double timeout_s = 10.0);
  const SensorConfig& config() const { return m_config; }
  const SystemState& state() const { return m_state; }
  Result<void> send(Command c);
  Result<void> startStreaming();
  Result<void> stopStreaming();
  /// Logging to the sensor's flash ("sensor records internally").
  Result<void> startLogging();
  Result<void> stopLogging();
  /// Samples that arrived within `max_wait_s` (system state notifications update state()).
  Result<Recording> read(double max_wait_s);
  const PacketDecoder& decoder() const { return m_decoder; }
  void disconnect();
  Transport& transport() { return *m_transport; }
  const std::string& address() const { return m_address; }

 private:
  std::unique_ptr<Transport> m_transport;
  std::string m_address;
  SensorConfig m_config;
  SystemState m_state;
  PacketDecoder m_decoder{SensorConfig{}};
};

/// "ble:ADDRESS" as a live stream: open() connects, reads the configuration and starts
/// streaming; close() stops streaming and disconnects. The device line decoder is absent; the
/// drops come from the sample counter (counterDrops()).
class BleStream final : public LiveStream {
 public:
  BleStream(std::string address, std::unique_ptr<Transport> transport);
  ~BleStream() override;
  Result<void> open() override;
  Result<Recording> read(double max_wait_s) override;
  void close() override;
  std::string name() const override { return "ble " + m_address; }
  std::int64_t counterDrops() const override { return m_sensor.decoder().counterDrops(); }
  Sensor& sensor() { return m_sensor; }

 private:
  std::string m_address;
  Sensor m_sensor;
  bool m_open = false;
};

/// A NilsPod simulated in memory: advertises, has the two services, answers the configuration
/// reads, obeys the commands (its state in the system state) and, while streaming, sends the
/// samples of a recording (SI units in, counts out) `per_notification` at a time, as many
/// notifications per wait() as `notifications_per_wait`.
class FakePeripheral final : public Transport {
 public:
  struct Options {
    std::string address = "C4:9E:8A:12:6F:13";
    std::string name = "NilsPodX-6F13";
    SensorConfig config;                ///< what it reports and streams
    Recording samples;                  ///< what it streams (SI); repeats from the start when done
    int per_notification = 1;
    int notifications_per_wait = 8;
    std::vector<std::size_t> lost;      ///< sample indices never sent (radio losses)
    bool lose_link_after_notifications = false;
    std::size_t link_lost_after = 0;    ///< with the flag above: the link drops after this many
    /// Nonzero: start logging is refused, the system state reports this error code (4: no
    /// memory, the flash is full) and the sensor stays idle.
    std::uint8_t logging_error = 0;
  };
  explicit FakePeripheral(Options o);
  Result<std::vector<Advertisement>> scan(double timeout_s) override;
  Result<void> connect(const std::string& address, double timeout_s) override;
  std::vector<std::string> services() const override;
  Result<Bytes> read(std::string_view service, std::string_view characteristic, double timeout_s) override;
  Result<void> write(std::string_view service, std::string_view characteristic, const Bytes& value) override;
  Result<void> subscribe(std::string_view service, std::string_view characteristic) override;
  Result<std::vector<Notification>> wait(double max_wait_s) override;
  void disconnect() override { m_connected = false; }
  bool connected() const override { return m_connected; }

  /// Every command written, in order.
  const std::vector<Bytes>& commands() const { return m_commands; }
  OperationState state() const { return m_state; }
  /// Samples written to the simulated flash while logging.
  std::size_t loggedSamples() const { return m_logged; }
  /// Samples sent (notified) so far.
  std::size_t sentSamples() const { return m_sent; }
  /// The radio link drops (the sensor walked out of range); with `reachable` a new connect()
  /// finds it again, else connect() fails as for a sensor that is gone. The sensor keeps its
  /// state (a logging sensor keeps logging).
  void loseLink(bool reachable = true) {
    m_connected = false;
    m_reachable = reachable;
  }
  /// The sensor leaves logging on its own (its flash is full): state idle, error code 4.
  void flashFull();

 private:
  Options m_o;
  bool m_connected = false, m_reachable = true;
  std::uint8_t m_error = 0;
  bool m_notifyStream = false, m_notifyState = false, m_stateChanged = false;
  OperationState m_state = OperationState::Idle;
  std::vector<Bytes> m_commands;
  std::size_t m_next = 0, m_sent = 0, m_logged = 0, m_notifications = 0;
  std::uint16_t m_counter = 0;
};

}  // namespace gimballab::core::io::nilspod_ble
