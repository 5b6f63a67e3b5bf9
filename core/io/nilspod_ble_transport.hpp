#pragma once
/// \file nilspod_ble_transport.hpp
/// A NilsPod over Bluetooth LE as a live source, without Qt: the transport interface (scan,
/// connect, discover the services, read / write a characteristic, the ATT MTU, notifications),
/// the sensor's flow on top of it (connect, read the firmware revision and the configuration,
/// ask for a larger MTU, start / stop streaming, set the sensor's clock, start / stop logging
/// to the sensor's flash), the LiveStream "ble:ADDRESS" and a simulated sensor
/// (FakePeripheral) that speaks the protocol of nilspod_ble_codec.hpp byte for byte.
///
/// The order on connect: the firmware revision, the sensor configuration, the sampling rate and
/// the system state are read, then the MTU is asked for, then the notifications are enabled. A
/// command is sent only when the sensor is not saving its configuration (that state is waited
/// out). Stopping a stream waits for the sensor to report idle before disconnecting.
///
/// The radio is behind Transport: the app registers a Qt Bluetooth implementation
/// (ui/ble_transport_qt.hpp) with setTransportFactory(); tests register a FakePeripheral.
#include <functional>
#include <memory>
#include <optional>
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
  /// The ATT MTU of the link, bytes (a notification carries at most notificationPayload(mtu())).
  /// Default: kDefaultMtu, for a transport that cannot tell.
  virtual int mtu() const { return kDefaultMtu; }
  /// Asks for an ATT MTU of `mtu` bytes and returns the MTU in use afterwards (the peripheral
  /// may grant less). Default: the transport cannot ask, mtu() as it is.
  virtual Result<int> requestMtu(int mtu, double timeout_s) {
    (void)mtu;
    (void)timeout_s;
    return this->mtu();
  }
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
  /// Connects to `address`, checks the services, reads the firmware revision (Device
  /// Information; the sensor configuration of firmware before 0.16.0 has no range byte), the
  /// sensor configuration, the sampling rate and the system state, asks for an MTU of
  /// kRequestedMtu, and subscribes to the streaming and system state characteristics. What is
  /// worth telling (ranges assumed, samples larger than a notification, firmware revision not
  /// readable) is in notes(). Errors name the address and what is missing.
  Result<SensorConfig> connect(const std::string& address, double timeout_s = 10.0);
  const SensorConfig& config() const { return m_config; }
  const SystemState& state() const { return m_state; }
  /// The firmware revision read on connect; empty when it could not be read.
  const std::optional<FirmwareRevision>& firmware() const { return m_firmware; }
  /// The ATT MTU of the link after connect().
  int mtu() const { return m_mtu; }
  /// Facts of the last connect() for the operator, one sentence each.
  const std::vector<Warning>& notes() const { return m_notes; }
  /// System states received since the connect (notifications and readState()).
  std::int64_t stateUpdates() const { return m_stateUpdates; }
  /// Sends a command; while the sensor saves its configuration that is waited out first, at
  /// most savingConfigTimeout(). Errors: State (not connected, still saving after the timeout:
  /// the message names the state), else the transport's.
  Result<void> send(Command c);
  Result<void> startStreaming();
  Result<void> stopStreaming();
  /// Logging to the sensor's flash ("sensor records internally").
  Result<void> startLogging();
  Result<void> stopLogging();
  /// Sets the sensor's clock to `unix_s` (UTC, whole seconds) through the date time
  /// characteristic. Errors: State (not connected), Usage (outside the 32-bit range), else the
  /// transport's.
  Result<void> setClock(double unix_s);
  /// Samples that arrived within `max_wait_s` (system state notifications update state()). The
  /// first chunk with samples after connect() carries the notes as warnings.
  Result<Recording> read(double max_wait_s);
  /// Reads the system state characteristic into state().
  Result<SystemState> readState(double timeout_s);
  /// Waits (reading notifications, their samples kept for read()) until the sensor reports
  /// `want`, at most `timeout_s`; then reads the state once. False when it did not.
  Result<bool> waitForState(OperationState want, double timeout_s);
  /// Waits while the sensor reports SavingConfig, at most `timeout_s`. Error State naming the
  /// state when it does not end.
  Result<void> waitWhileSavingConfig(double timeout_s);
  double savingConfigTimeout() const { return m_savingTimeout_s; }
  void setSavingConfigTimeout(double s) { m_savingTimeout_s = s; }
  const PacketDecoder& decoder() const { return m_decoder; }
  void disconnect();
  Transport& transport() { return *m_transport; }
  const std::string& address() const { return m_address; }

 private:
  /// Handles the notifications of one wait() of at most `max_wait_s`; how many there were.
  Result<std::size_t> pump(double max_wait_s);
  Recording emptyChunk() const;

  std::unique_ptr<Transport> m_transport;
  std::string m_address;
  SensorConfig m_config;
  SystemState m_state;
  std::optional<FirmwareRevision> m_firmware;
  int m_mtu = kDefaultMtu;
  std::vector<Warning> m_notes;
  bool m_notesPending = false;
  std::int64_t m_stateUpdates = 0;
  double m_savingTimeout_s = 5.0;
  Recording m_pending;  ///< samples decoded while waiting for a state, for the next read()
  PacketDecoder m_decoder{SensorConfig{}};
};

/// "ble:ADDRESS" as a live stream: open() connects, reads the configuration and starts
/// streaming; close() stops streaming, waits (at most kStopWait_s) for the sensor to report
/// idle and disconnects. The device line decoder is absent; the drops come from the sample
/// counter (counterDrops()).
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
  static constexpr double kStopWait_s = 2.0;

 private:
  std::string m_address;
  Sensor m_sensor;
  bool m_open = false;
};

/// A NilsPod simulated in memory: advertises, has the two services and the Device Information
/// service, answers the reads (firmware revision, configuration, system state), obeys the
/// commands (its state in the system state) and, while streaming, sends the samples of a
/// recording (SI units in, counts out) `per_notification` at a time, as many notifications per
/// wait() as `notifications_per_wait`. Notifications are at most notificationPayload(mtu())
/// bytes: samples that do not fit together go in separate notifications, a sample larger than
/// that is sent in pieces (the first ones full, the last one the rest). Every read, write,
/// subscription, MTU request, state notification and disconnect is in events().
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
    /// The firmware revision it reports; before 0.16.0 its configuration has no range byte.
    /// Empty: no Device Information service.
    std::optional<FirmwareRevision> firmware = FirmwareRevision{0, 17, 0};
    /// The error code the system state shows after a connect (real sensors: 2, invalid state).
    std::uint8_t error_code_at_connect = kInvalidState;
    /// The error code is not cleared by a command (every later state shows it too).
    bool error_code_sticks = false;
    /// The most the link's MTU becomes on requestMtu() (the link starts at kDefaultMtu; 23: the
    /// notifications stay at 20 bytes).
    int max_mtu = kRequestedMtu;
    /// Nonzero: the sensor is saving its configuration from its creation until this many
    /// wait() calls have passed while connected, then it goes idle (notified); negative: it
    /// never ends. Commands written meanwhile are refused (error code 2).
    int saving_config_waits = 0;
    /// A state change is notified this many wait() calls late (0: at the next wait()).
    int state_notify_delay_waits = 0;
  };
  struct Event {
    enum class Kind { Read, Write, Subscribe, MtuRequest, StateNotified, Disconnect };
    Kind kind;
    std::string characteristic;  ///< Read, Write, Subscribe (lower case)
    Bytes value;                 ///< Write: the bytes written
    OperationState state;        ///< the sensor's state then (StateNotified: the state notified)
    std::uint8_t error_code = 0; ///< StateNotified: the error code notified
    int mtu = 0;                 ///< MtuRequest: the MTU asked for
  };
  explicit FakePeripheral(Options o);
  Result<std::vector<Advertisement>> scan(double timeout_s) override;
  Result<void> connect(const std::string& address, double timeout_s) override;
  std::vector<std::string> services() const override;
  Result<Bytes> read(std::string_view service, std::string_view characteristic, double timeout_s) override;
  Result<void> write(std::string_view service, std::string_view characteristic, const Bytes& value) override;
  Result<void> subscribe(std::string_view service, std::string_view characteristic) override;
  Result<std::vector<Notification>> wait(double max_wait_s) override;
  void disconnect() override;
  bool connected() const override { return m_connected; }
  int mtu() const override { return m_mtu; }
  Result<int> requestMtu(int mtu, double timeout_s) override;

  /// Every command written, in order.
  const std::vector<Bytes>& commands() const { return m_commands; }
  /// Everything that happened on the link, in order.
  const std::vector<Event>& events() const { return m_events; }
  /// The clock values written (Unix seconds), in order.
  const std::vector<std::uint32_t>& clockWrites() const { return m_clock; }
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
  SystemState systemState() const;
  void changed();

  Options m_o;
  bool m_connected = false, m_reachable = true;
  std::uint8_t m_error = 0;
  bool m_notifyStream = false, m_notifyState = false, m_stateChanged = false;
  int m_notifyIn = 0, m_savingLeft = 0, m_mtu = kDefaultMtu;
  OperationState m_state = OperationState::Idle;
  std::vector<Bytes> m_commands;
  std::vector<Event> m_events;
  std::vector<std::uint32_t> m_clock;
  std::size_t m_next = 0, m_sent = 0, m_logged = 0, m_notifications = 0;
  std::uint16_t m_counter = 0;
};

}  // namespace gimballab::core::io::nilspod_ble
