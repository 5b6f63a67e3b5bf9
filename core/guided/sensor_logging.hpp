#pragma once
/// \file sensor_logging.hpp
/// "Sensor records internally" with a NilsPod over Bluetooth LE: the guided session starts the
/// sensor's logging to its flash when it starts and stops it when the steps are through (or the
/// session is cancelled), through the transport interface of core/io/nilspod_ble_transport.hpp.
/// Every command is confirmed by the sensor's system state; a lost link, a refused command or a
/// sensor that stops on its own (flash full) is an error that says what the operator should do.
/// Before a new recording starts, the sensor's clock is set to the computer's (UTC), so the
/// start time in its file and the step log agree.
///
/// The error codes: only a system state received after a command answers it (the code read on
/// connect answers an earlier one). Code 2 (invalid state) refuses nothing: sensors report it on
/// connect; after a command it is noted and the confirmation is waited for as usual. A sensor
/// saving its configuration is waited out (at most the timeout), not taken as busy.
///
/// Not thread-safe; all calls from one thread (the transport's).
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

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

  /// The clock the sensor's clock is set from: Unix seconds, UTC.
  using Clock = std::function<double()>;
  /// The computer's clock.
  static double systemClock();

  /// Connects to `address` with a transport of the registered factory, reads the sensor's
  /// configuration, sets its clock to `clock` (default the computer's) and starts logging (a
  /// sensor found logging already, as after a resume, is left logging and its clock alone).
  /// Waits for the system state to confirm, at most `timeout_s` (and as long again for a sensor
  /// saving its configuration). Errors: Device (no Bluetooth, sensor not found, link lost,
  /// command refused: the message says why, e.g. its flash is full), State (the sensor is busy
  /// downloading or erasing, or saves its configuration for longer than the timeout). A clock
  /// that could not be set is a note, not an error.
  static Result<SensorLogging> start(const std::string& address, double timeout_s = 5.0, Clock clock = {});
  /// The same over the given transport (tests).
  static Result<SensorLogging> start(const std::string& address, std::unique_ptr<io::nilspod_ble::Transport> transport,
                                     double timeout_s = 5.0, Clock clock = {});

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
  /// The Unix seconds the sensor's clock was set to before its recording started; empty when
  /// it was not set (found logging, or the write failed: see notes()).
  const std::optional<std::uint32_t>& clockSet() const { return m_clockSet; }
  /// What is worth keeping with the session, one sentence each: the sensor's notes on connect
  /// (ranges assumed by an old firmware, ...), an error code 2 after a command, a clock not set.
  const std::vector<std::string>& notes() const { return m_notes; }
  /// The sensor's flow (commands, configuration, state).
  const io::nilspod_ble::Sensor& sensor() const { return *m_sensor; }

 private:
  SensorLogging(std::string address, std::unique_ptr<io::nilspod_ble::Sensor> sensor);
  /// Reads notifications until a system state received after `sent` reports `want` or refuses
  /// the command (an error code other than 0 and 2), at most `timeout_s`; then reads the
  /// system state once more.
  Result<void> awaitState(io::nilspod_ble::OperationState want, io::nilspod_ble::Command sent, double timeout_s);
  /// Copies the sensor's notes of its last connect.
  void takeSensorNotes();

  std::string m_address;
  std::unique_ptr<io::nilspod_ble::Sensor> m_sensor;
  State m_state = State::Stopped;
  bool m_already = false;
  std::optional<std::uint32_t> m_clockSet;
  std::string m_clockProblem;
  std::vector<std::string> m_notes;
};

/// The system state's error code in words ("no memory (the flash is full)"); empty for 0.
std::string sensorErrorText(int code);

}  // namespace gimballab::core::guided
