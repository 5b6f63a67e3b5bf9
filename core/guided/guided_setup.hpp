#pragma once
/// \file guided_setup.hpp
/// What a guided session is set up with (docs/ARCHITECTURE.md, "Guided sessions"): sensor,
/// operator, protocol, repetitions, where the samples come from, the calibration applied to
/// the live data and the simulated sensor and gimbal. The setup is stored in the session file's
/// metadata with typed, locale-independent values, so that a resumed session (in the app or in
/// `gimballab-cli session resume`) continues exactly as it started.
///
/// Metadata keys (format "guided_setup_version" = "2"):
///   repetitions, source_kind (see toString(SourceKind)), source_spec ("udp:5005"), speed,
///   serial_port, baud, udp_port, replay_file, device_profile, calibration_applied, store_root,
///   sim_rate_hz, sim_gravity_m_s2, sim_seed, sim_sensor_id, sim_imu, sim_gimbal (JSON),
///   log_started_unix_s (sensor records internally), ble_address (ble; internal with its
///   recording started over Bluetooth), sensor_logging (the last state of that recording:
///   started, stopped, cancelled, lost, failed).
/// Files written before version 2 stored the source as the index of the app's source list
/// ("source_index": 0 simulator 1x, 1 simulator at "speed", 2 hand-driven simulator, 3 serial,
/// 4 UDP, 5 internal); fromMetadata() reads those too.
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/gimbal/imu_simulator.hpp"
#include "core/result.hpp"
#include "core/session/session_types.hpp"

namespace gimballab::core::guided {

/// Where the samples of a guided session come from.
enum class SourceKind {
  Simulator,        ///< simulated gimbal with a simulated operator performing the protocol
  SimulatorManual,  ///< simulated gimbal driven by hand through three dials
  Serial,           ///< a device on a serial port, device line protocol
  Udp,              ///< a device sending the device line protocol to a UDP port
  /// A recording file (NilsPod .bin, CSV, session, ...) played back as if it were live, at
  /// `speed` times real time: the operator's steps are found in it as in live data.
  Replay,
  /// The sensor records to its own memory (NilsPod): the operator confirms each step, the
  /// step times are logged on the computer clock and the sensor's file is imported at the end.
  /// With a ble_address the session starts and stops the NilsPod's recording over Bluetooth LE
  /// (core/guided/sensor_logging.hpp).
  Internal,
  /// A NilsPod over Bluetooth LE (core/io/nilspod_ble_transport.hpp), its address in
  /// ble_address: configuration read from the sensor, samples timed by its counter.
  Ble
};
/// "simulator", "simulator-manual", "serial", "udp", "replay", "internal", "ble".
std::string_view toString(SourceKind k);
/// Inverse of toString(SourceKind).
std::optional<SourceKind> parseSourceKind(std::string_view text);

/// The source and its parameters.
struct SourceSettings {
  SourceKind kind = SourceKind::Simulator;
  double speed = 1.0;          ///< simulator: sample time per wall time (1 = real time)
  std::string serial_port;     ///< serial: "ttyACM0" or a path ("/dev/pts/3")
  int baud = 0;                ///< serial: baud rate; 0 = the device profile's
  int udp_port = 0;            ///< udp: local port (1..65535)
  /// udp: the one sender to listen to (dotted IPv4 address); empty = the first sender heard.
  std::string udp_sender_host;
  int udp_sender_port = 0;     ///< udp: with udp_sender_host, its source port; 0 = any
  std::string replay_file;     ///< replay: the recording to play back
  std::string ble_address;     ///< ble, internal: the sensor's Bluetooth address ("C4:9E:8A:12:6F:13")
  std::string device_profile;  ///< serial / udp: device profile file; empty = generic (g, deg/s)

  /// Parses a command-line spec: "simulator", "simulator-manual", "internal",
  /// "internal:ble:ADDRESS", "serial:PORT",
  /// "udp:PORT", "udp:PORT@HOST", "udp:PORT@HOST:SRCPORT" (only datagrams from that sender),
  /// "replay:FILE", "ble:ADDRESS". Errors (ErrorKind::Usage) name the spec and what is expected.
  static Result<SourceSettings> fromSpec(std::string_view spec);
  /// The spec of these settings (inverse of fromSpec).
  std::string spec() const;
  /// Simulated (auto or manual): the samples can be produced again.
  bool simulated() const { return kind == SourceKind::Simulator || kind == SourceKind::SimulatorManual; }
  /// A device that streams samples (serial, UDP).
  bool device() const { return kind == SourceKind::Serial || kind == SourceKind::Udp; }
  /// Problems with the values, empty if valid.
  std::vector<std::string> validate() const;
};

/// Everything a guided session is started with.
struct GuidedSessionSetup {
  std::string sensor_id;       ///< e.g. "NilsPodX-6F13"; letters, digits, '-', '_', '.'
  std::string operator_name;
  std::string protocol;        ///< protocol name ("ferraris-gimbal")
  int repetitions = 0;         ///< repetitions of the protocol; 0 = the protocol's own
  SourceSettings source;
  std::string calibration_path;  ///< calibration applied to the live data; empty = none
  gimbal::SimulationParams simulation;  ///< simulated sensor and gimbal (simulator sources)
  std::string session_dir;     ///< folder of the session file
  std::string store_root;      ///< calibration store; empty = results are not stored there

  /// Problems with the values (each names the field), empty if valid.
  std::vector<std::string> validate() const;
  /// The session metadata of this setup (see the file comment for the keys).
  session::SessionMeta toMetadata() const;
  /// The setup stored in a session's metadata (current and older files). `where` names the
  /// file in messages. Errors: ErrorKind::Format naming the key and its value.
  static Result<GuidedSessionSetup> fromMetadata(const session::SessionMeta& meta, const std::string& where);
};

/// The simulated sensor and gimbal from the command line's specs: each "none", "typical" or
/// a JSON file of errors (the keys of `simulate --json`). Typical errors are drawn with `seed`
/// (IMU) and `seed + 100` (gimbal), as the app does. Errors name the spec.
Result<gimbal::SimulationParams> simulationFromSpecs(const std::string& imu_spec, const std::string& gimbal_spec,
                                                     std::uint64_t seed);

/// Locale-independent number text: shortest form that reads back to the same double.
std::string numberText(double v);
/// Locale-independent number parsing of the whole of `text`; nullopt if it is not a number.
std::optional<double> parseNumber(std::string_view text);
std::optional<long long> parseInteger(std::string_view text);

}  // namespace gimballab::core::guided
