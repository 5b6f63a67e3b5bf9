#include "core/guided/guided_setup.hpp"

#include <arpa/inet.h>

#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <system_error>

#include "core/calibration/calibration_store.hpp"
#include "core/json_text.hpp"

namespace gimballab::core::guided {

namespace {

constexpr const char* kSetupVersion = "2";

std::string value(const session::SessionMeta& m, const char* key) {
  const auto it = m.values.find(key);
  return it == m.values.end() ? std::string() : it->second;
}

}  // namespace

std::string numberText(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

std::optional<double> parseNumber(std::string_view text) {
  double v = 0.0;
  const auto r = std::from_chars(text.data(), text.data() + text.size(), v);
  if (r.ec != std::errc() || r.ptr != text.data() + text.size() || text.empty()) return std::nullopt;
  return v;
}

std::optional<long long> parseInteger(std::string_view text) {
  long long v = 0;
  const auto r = std::from_chars(text.data(), text.data() + text.size(), v);
  if (r.ec != std::errc() || r.ptr != text.data() + text.size() || text.empty()) return std::nullopt;
  return v;
}

namespace {

template <class Errors>
Result<Errors> errorsFromSpec(const std::string& spec, std::uint64_t seed, const char* what) {
  if (spec.empty() || spec == "none") return Errors::none();
  if (spec == "typical") return Errors::typical(seed);
  std::ifstream in(spec);
  if (!in)
    return fail(ErrorKind::Usage, std::string(what) + " '" + spec + "': not none, typical or a readable JSON file",
                {spec, {}, what, {}});
  const auto j = nlohmann::json::parse(in, nullptr, false);
  if (j.is_discarded()) return fail(ErrorKind::Format, spec + ": not valid JSON", {spec, {}, what, {}});
  return Errors::fromJson(j, spec);
}

}  // namespace

Result<gimbal::SimulationParams> simulationFromSpecs(const std::string& imu_spec, const std::string& gimbal_spec,
                                                     std::uint64_t seed) {
  gimbal::SimulationParams sp;
  sp.seed = seed;
  auto imu = errorsFromSpec<gimbal::ImuErrors>(imu_spec, seed, "--sim-imu");
  if (!imu) return std::unexpected(imu.error());
  auto gim = errorsFromSpec<gimbal::GimbalErrors>(gimbal_spec, seed + 100, "--sim-gimbal");
  if (!gim) return std::unexpected(gim.error());
  sp.imu = *imu;
  sp.gimbal = *gim;
  return sp;
}

std::string_view toString(SourceKind k) {
  switch (k) {
    case SourceKind::Simulator: return "simulator";
    case SourceKind::SimulatorManual: return "simulator-manual";
    case SourceKind::Serial: return "serial";
    case SourceKind::Udp: return "udp";
    case SourceKind::Replay: return "replay";
    case SourceKind::Internal: return "internal";
    case SourceKind::Ble: return "ble";
  }
  return "simulator";
}

std::optional<SourceKind> parseSourceKind(std::string_view text) {
  for (const auto k : {SourceKind::Simulator, SourceKind::SimulatorManual, SourceKind::Serial, SourceKind::Udp,
                       SourceKind::Replay, SourceKind::Internal, SourceKind::Ble})
    if (toString(k) == text) return k;
  return std::nullopt;
}

Result<SourceSettings> SourceSettings::fromSpec(std::string_view spec) {
  SourceSettings s;
  const auto bad = [&](const std::string& why) {
    return fail(ErrorKind::Usage,
                "source '" + std::string(spec) + "': " + why +
                    " (expected simulator, simulator-manual, internal, internal:ble:ADDRESS, serial:PORT, udp:PORT[@HOST[:SRCPORT]], replay:FILE or "
                    "ble:ADDRESS)",
                {{}, {}, "source", {}});
  };
  const auto colon = spec.find(':');
  const std::string_view head = spec.substr(0, colon);
  const auto kind = parseSourceKind(head);
  if (!kind) return bad("unknown source");
  s.kind = *kind;
  const std::string_view arg = colon == std::string_view::npos ? std::string_view() : spec.substr(colon + 1);
  switch (s.kind) {
    case SourceKind::Serial:
      if (arg.empty()) return bad("the serial port is missing");
      s.serial_port = std::string(arg);
      break;
    case SourceKind::Udp: {
      // udp:PORT[@HOST[:SRCPORT]]: the local port, and the one sender to listen to.
      const auto at = arg.find('@');
      const auto port = parseInteger(arg.substr(0, at));
      if (!port || *port < 1 || *port > 65535) return bad("the UDP port must be a number from 1 to 65535");
      s.udp_port = static_cast<int>(*port);
      if (at != std::string_view::npos) {
        const std::string_view sender = arg.substr(at + 1);
        const auto c = sender.find(':');
        s.udp_sender_host = std::string(sender.substr(0, c));
        in_addr probe{};
        if (s.udp_sender_host.empty() || ::inet_pton(AF_INET, s.udp_sender_host.c_str(), &probe) != 1)
          return bad("the sender after '@' must be a dotted IPv4 address, optionally with :SRCPORT");
        if (c != std::string_view::npos) {
          const auto sp = parseInteger(sender.substr(c + 1));
          if (!sp || *sp < 1 || *sp > 65535) return bad("the sender's port must be a number from 1 to 65535");
          s.udp_sender_port = static_cast<int>(*sp);
        }
      }
      break;
    }
    case SourceKind::Replay:
      if (arg.empty()) return bad("the recording to play back is missing");
      s.replay_file = std::string(arg);
      break;
    case SourceKind::Ble:
      if (arg.empty()) return bad("the sensor's Bluetooth address is missing");
      s.ble_address = std::string(arg);
      break;
    case SourceKind::Internal:
      // internal:ble:ADDRESS: the session starts and stops the NilsPod's recording over Bluetooth.
      if (colon == std::string_view::npos) break;
      if (!arg.starts_with("ble:") || arg.size() <= 4)
        return bad("'internal' takes no argument, or ble:ADDRESS of the NilsPod whose recording it starts and stops");
      s.ble_address = std::string(arg.substr(4));
      break;
    default:
      if (colon != std::string_view::npos) return bad("this source takes no ':' argument");
      break;
  }
  return s;
}

std::string SourceSettings::spec() const {
  switch (kind) {
    case SourceKind::Serial: return "serial:" + serial_port;
    case SourceKind::Udp:
      return "udp:" + std::to_string(udp_port) +
             (udp_sender_host.empty() ? std::string()
                                      : "@" + udp_sender_host + (udp_sender_port ? ":" + std::to_string(udp_sender_port) : std::string()));
    case SourceKind::Replay: return "replay:" + replay_file;
    case SourceKind::Ble: return "ble:" + ble_address;
    case SourceKind::Internal: return ble_address.empty() ? std::string("internal") : "internal:ble:" + ble_address;
    default: return std::string(toString(kind));
  }
}

std::vector<std::string> SourceSettings::validate() const {
  std::vector<std::string> out;
  if (!(speed > 0.0) || !std::isfinite(speed)) out.push_back("speed " + numberText(speed) + " must be a positive number");
  if (kind == SourceKind::Serial && serial_port.empty()) out.push_back("the serial port is missing");
  if (kind == SourceKind::Serial && baud < 0) out.push_back("baud rate " + std::to_string(baud) + " is negative");
  if (kind == SourceKind::Udp && (udp_port < 1 || udp_port > 65535))
    out.push_back("UDP port " + std::to_string(udp_port) + " is not in 1..65535");
  if (kind == SourceKind::Replay && replay_file.empty()) out.push_back("the recording to play back is missing");
  if (kind == SourceKind::Ble && ble_address.empty()) out.push_back("the sensor's Bluetooth address is missing");
  return out;
}

std::vector<std::string> GuidedSessionSetup::validate() const {
  std::vector<std::string> out;
  if (protocol.empty()) out.push_back("no protocol chosen");
  if (repetitions < 0) out.push_back("repetitions " + std::to_string(repetitions) + " must be at least 1");
  if (!sensor_id.empty())
    if (auto why = calibration::sensorIdProblem(sensor_id); !why.empty()) out.push_back(why);
  if (session_dir.empty()) out.push_back("no session folder");
  for (auto& s : source.validate()) out.push_back("source: " + s);
  if (source.simulated() && !(simulation.rate_hz > 0.0))
    out.push_back("simulated sampling rate " + numberText(simulation.rate_hz) + " Hz must be positive");
  return out;
}

session::SessionMeta GuidedSessionSetup::toMetadata() const {
  session::SessionMeta m;
  m.sensor_id = sensor_id;
  m.operator_name = operator_name;
  m.protocol = protocol;
  auto& v = m.values;
  v["guided_setup_version"] = kSetupVersion;
  v["repetitions"] = std::to_string(repetitions);
  v["source_kind"] = std::string(toString(source.kind));
  v["source_spec"] = source.spec();
  v["speed"] = numberText(source.speed);
  if (source.kind == SourceKind::Serial) {
    v["serial_port"] = source.serial_port;
    v["baud"] = std::to_string(source.baud);
  }
  if (source.kind == SourceKind::Udp) {
    v["udp_port"] = std::to_string(source.udp_port);
    if (!source.udp_sender_host.empty()) {
      v["udp_sender_host"] = source.udp_sender_host;
      v["udp_sender_port"] = std::to_string(source.udp_sender_port);
    }
  }
  if (source.kind == SourceKind::Replay) v["replay_file"] = source.replay_file;
  if (source.kind == SourceKind::Ble || (source.kind == SourceKind::Internal && !source.ble_address.empty()))
    v["ble_address"] = source.ble_address;
  if (!source.device_profile.empty()) v["device_profile"] = source.device_profile;
  if (!calibration_path.empty()) v["calibration_applied"] = calibration_path;
  if (!store_root.empty()) v["store_root"] = store_root;
  m.rate_hz = source.simulated() ? simulation.rate_hz : 0.0;
  if (source.simulated()) {  // a resumed session simulates the same sensor and gimbal
    v["sim_rate_hz"] = numberText(simulation.rate_hz);
    v["sim_gravity_m_s2"] = numberText(simulation.gravity_m_s2);
    v["sim_seed"] = std::to_string(simulation.seed);
    v["sim_sensor_id"] = simulation.sensor_id;
    v["sim_imu"] = jsonText(simulation.imu.toJson());
    v["sim_gimbal"] = jsonText(simulation.gimbal.toJson());
  }
  return m;
}

Result<GuidedSessionSetup> GuidedSessionSetup::fromMetadata(const session::SessionMeta& meta,
                                                            const std::string& where) {
  GuidedSessionSetup s;
  s.sensor_id = meta.sensor_id;
  s.operator_name = meta.operator_name;
  s.protocol = meta.protocol;
  const auto bad = [&](const char* key, const std::string& text, const std::string& expected) {
    return fail(ErrorKind::Format, where + ": session value " + key + " = '" + text + "' is not " + expected,
                {where, {}, key, {}});
  };
  const auto number = [&](const char* key, double& out) -> Result<void> {
    const std::string t = value(meta, key);
    if (t.empty()) return {};
    const auto v = parseNumber(t);
    if (!v) return bad(key, t, "a number");
    out = *v;
    return {};
  };
  const auto integer = [&](const char* key, long long lo, long long hi, auto& out) -> Result<void> {
    const std::string t = value(meta, key);
    if (t.empty()) return {};
    const auto v = parseInteger(t);
    if (!v || *v < lo || *v > hi) return bad(key, t, "an integer from " + std::to_string(lo) + " to " + std::to_string(hi));
    out = static_cast<std::remove_reference_t<decltype(out)>>(*v);
    return {};
  };

  if (auto r = integer("repetitions", 0, 10000, s.repetitions); !r) return std::unexpected(r.error());
  const std::string version = value(meta, "guided_setup_version");
  if (auto r = number("speed", s.source.speed); !r) return std::unexpected(r.error());
  if (!(s.source.speed > 0.0)) s.source.speed = 1.0;
  if (!version.empty()) {
    const std::string kindText = value(meta, "source_kind");
    const auto kind = parseSourceKind(kindText);
    if (!kind) return bad("source_kind", kindText, "a known source (simulator, serial, udp, internal, ...)");
    s.source.kind = *kind;
    s.source.serial_port = value(meta, "serial_port");
    s.source.replay_file = value(meta, "replay_file");
    s.source.ble_address = value(meta, "ble_address");
    if (auto r = integer("baud", 0, 100000000, s.source.baud); !r) return std::unexpected(r.error());
    if (auto r = integer("udp_port", 0, 65535, s.source.udp_port); !r) return std::unexpected(r.error());
    s.source.udp_sender_host = value(meta, "udp_sender_host");
    if (auto r = integer("udp_sender_port", 0, 65535, s.source.udp_sender_port); !r) return std::unexpected(r.error());
  } else if (value(meta, "source_kind") == "internal") {
    s.source.kind = SourceKind::Internal;
  } else {
    // Format 1: the index of the app's source list at the time.
    int index = 0;
    if (auto r = integer("source_index", 0, 5, index); !r) return std::unexpected(r.error());
    static constexpr SourceKind kByIndex[] = {SourceKind::Simulator, SourceKind::Simulator, SourceKind::SimulatorManual,
                                              SourceKind::Serial,    SourceKind::Udp,       SourceKind::Internal};
    s.source.kind = kByIndex[index];
    if (index == 0) s.source.speed = 1.0;
  }
  s.source.device_profile = value(meta, "device_profile");
  s.calibration_path = value(meta, "calibration_applied");
  s.store_root = value(meta, "store_root");

  if (!value(meta, "sim_imu").empty()) {
    const auto imuJson = nlohmann::json::parse(value(meta, "sim_imu"), nullptr, false);
    const auto gimbalJson = nlohmann::json::parse(value(meta, "sim_gimbal"), nullptr, false);
    auto imu = gimbal::ImuErrors::fromJson(imuJson, where + ": sim_imu");
    if (!imu) return std::unexpected(imu.error());
    auto gim = gimbal::GimbalErrors::fromJson(gimbalJson, where + ": sim_gimbal");
    if (!gim) return std::unexpected(gim.error());
    s.simulation.imu = *imu;
    s.simulation.gimbal = *gim;
    if (auto r = number("sim_rate_hz", s.simulation.rate_hz); !r) return std::unexpected(r.error());
    if (auto r = number("sim_gravity_m_s2", s.simulation.gravity_m_s2); !r) return std::unexpected(r.error());
    if (auto r = integer("sim_seed", 0, std::numeric_limits<long long>::max(), s.simulation.seed); !r)
      return std::unexpected(r.error());
    if (!value(meta, "sim_sensor_id").empty()) s.simulation.sensor_id = value(meta, "sim_sensor_id");
  } else if (meta.rate_hz > 0.0) {
    s.simulation.rate_hz = meta.rate_hz;
  }
  return s;
}

}  // namespace gimballab::core::guided
