#pragma once
/// \file sensor_logging.hpp
/// "Sensor records internally" with a NilsPod over Bluetooth LE: the guided session starts the
/// sensor's logging to its flash when it starts and stops it when the steps are through (or the
/// session is cancelled), through the transport interface of core/io/nilspod_ble_transport.hpp.
/// Every command is confirmed by the sensor's system state; a lost link, a refused command or a
/// sensor that stops on its own (flash full) is an error that says what the operator should do.
///
/// Not thread-safe; all calls from one thread (the transport's).
#include <memory>
#include <string>

#include "core/io/nilspod_ble_transport.hpp"
#include "core/result.hpp"

namespace gimballab::core::guided {

class SensorLogging {
 public:
  enum class State {
    Logging,  ///< the sensor confirmed it records to its flash
    Lost,     ///< the link was lost while logging (the sensor most likely keeps logging)
    Stopped,  ///< stop logging confirmed, disconnected
    Failed    ///< the sensor left logging on its own or refused a command
  };

  /// Connects to `address` with a transport of the registered factory, reads the sensor's
  /// configuration and starts logging (a sensor found logging already, as after a resume, is
  /// left logging). Waits for the system state to confirm, at most `timeout_s`. Errors: Device
  /// (no Bluetooth, sensor not found, link lost, command refused: the message says why, e.g.
  /// its flash is full), State (the sensor is busy streaming or downloading).
  static Result<SensorLogging> start(const std::string& address, double timeout_s = 5.0);
  /// The same over the given transport (tests).
  static Result<SensorLogging> start(const std::string& address, std::unique_ptr<io::nilspod_ble::Transport> transport,
                                     double timeout_s = 5.0);

  SensorLogging(SensorLogging&&) noexcept;
  SensorLogging& operator=(SensorLogging&&) noexcept;
  /// Does not stop the sensor: call stop(); a destroyed object leaves the sensor as it is.
  ~SensorLogging();

  /// Reads what arrived without blocking (system state notifications). Error once, when the
  /// link is lost (state Lost) or the sensor stopped logging on its own (state Failed).
  Result<void> poll();
  /// Sends stop logging (reconnecting first when the link was lost), waits for the
  /// confirmation and disconnects. Errors: Device naming the sensor and what to do by hand.
  Result<void> stop(double timeout_s = 5.0);

  State state() const { return m_state; }
  bool logging() const { return m_state == State::Logging; }
  /// The sensor was found logging already when start() connected.
  bool wasLoggingAlready() const { return m_already; }
  const std::string& address() const { return m_address; }
  /// One line for the operator: "NilsPod C4:…: records to its flash (acc ±16 g, …)".
  std::string describe() const;
  /// The sensor's flow (commands, configuration, state).
  const io::nilspod_ble::Sensor& sensor() const { return *m_sensor; }

 private:
  SensorLogging(std::string address, std::unique_ptr<io::nilspod_ble::Sensor> sensor);
  /// Reads notifications until the sensor reports `want` (or an error code), at most
  /// `timeout_s`; then reads the system state once more.
  Result<void> awaitState(io::nilspod_ble::OperationState want, io::nilspod_ble::Command sent, double timeout_s);

  std::string m_address;
  std::unique_ptr<io::nilspod_ble::Sensor> m_sensor;
  State m_state = State::Stopped;
  bool m_already = false;
};

/// The system state's error code in words ("no memory (the flash is full)"); empty for 0.
std::string sensorErrorText(int code);

}  // namespace gimballab::core::guided
