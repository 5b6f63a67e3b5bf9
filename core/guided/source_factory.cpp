#include "core/guided/source_factory.hpp"

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <set>
#include <thread>

#include "core/io/nilspod_ble_transport.hpp"
#include "core/io/recording_loader.hpp"
#include "core/resource_paths.hpp"

namespace gimballab::core::guided {

SimulatorStream::SimulatorStream(protocols::SimulatedStream stream) : m_stream(std::move(stream)) {}

Result<void> SimulatorStream::open() {
  m_last = Clock::now();
  m_open = true;
  return {};
}

Result<Recording> SimulatorStream::read(double max_wait_s) {
  if (!m_open) return fail(ErrorKind::State, "simulator: not started");
  if (m_stream.finished()) {
    if (max_wait_s > 0) std::this_thread::sleep_for(std::chrono::duration<double>(std::min(max_wait_s, 0.05)));
    return Recording{};
  }
  // Wait until at least one sample is due (or max_wait_s passed).
  const double sample_s = 1.0 / (m_stream.params().rate_hz * m_stream.speed());
  const double since = std::chrono::duration<double>(Clock::now() - m_last).count();
  if (since < sample_s && max_wait_s > 0)
    std::this_thread::sleep_for(std::chrono::duration<double>(std::min(max_wait_s, sample_s - since)));
  const auto now = Clock::now();
  const double wall = std::chrono::duration<double>(now - m_last).count();
  m_last = now;
  return m_stream.advance(wall);
}

std::vector<std::string> deviceProfileSearchPath() {
  std::vector<std::string> dirs;
  if (const char* env = std::getenv("GIMBALLAB_DEVICES"); env && *env) dirs.emplace_back(env);
  for (auto& dir : dataSearchPath("devices")) dirs.push_back(std::move(dir));
  return dirs;
}

std::vector<ProfileEntry> listDeviceProfiles() {
  namespace fs = std::filesystem;
  std::vector<ProfileEntry> out;
  std::set<std::string> seen;
  for (const auto& dir : deviceProfileSearchPath()) {
    std::error_code ec;
    std::vector<fs::path> files;
    for (auto it = fs::directory_iterator(dir, ec); !ec && it != fs::directory_iterator(); it.increment(ec))
      if (it->path().extension() == ".json") files.push_back(it->path());
    std::sort(files.begin(), files.end());
    for (const auto& f : files) {
      if (!seen.insert(f.filename().string()).second) continue;
      ProfileEntry e{f.string(), f.stem().string(), {}};
      if (auto p = io::loadDeviceProfile(f.string())) e.name = p->name;
      else e.problem = p.error().message;
      out.push_back(std::move(e));
    }
  }
  return out;
}

ReplayStream::ReplayStream(std::string path, double speed, std::size_t skip_samples)
    : m_path(std::move(path)), m_speed(speed > 0.0 ? speed : 1.0), m_next(skip_samples) {}

Result<void> ReplayStream::open() {
  if (!m_loaded) {
    auto rec = io::loadRecording(m_path);
    if (!rec) return std::unexpected(rec.error());
    if (!rec->units.isSi())
      return fail(ErrorKind::Units,
                  m_path + ": the recording is in raw units (" + rec->units.acc + ", " + rec->units.gyr +
                      "); play back a recording in SI units (convert it with its calibration first)",
                  {m_path});
    if (rec->n() == 0) return fail(ErrorKind::Format, m_path + ": the recording has no samples", {m_path});
    m_rec = std::move(*rec);
    m_rec.ref_q_ES.clear();
    m_rec.movement.clear();
    m_rec.extra.clear();
    m_loaded = true;
    if (m_next > 0 && m_next <= m_rec.n()) m_played_s = m_rec.t_s[m_next - 1] - m_rec.t_s.front();
  }
  m_last = Clock::now();
  return {};
}

Result<Recording> ReplayStream::read(double max_wait_s) {
  if (!m_loaded) return fail(ErrorKind::State, name() + ": not open");
  if (finished()) {
    if (max_wait_s > 0) std::this_thread::sleep_for(std::chrono::duration<double>(std::min(max_wait_s, 0.05)));
    return Recording{};
  }
  const double t0 = m_rec.t_s.front();
  const double due = m_rec.t_s[m_next] - t0;  // recording time of the next sample
  const double since = std::chrono::duration<double>(Clock::now() - m_last).count() * m_speed;
  if (m_played_s + since < due && max_wait_s > 0)
    std::this_thread::sleep_for(std::chrono::duration<double>(std::min(max_wait_s, (due - m_played_s - since) / m_speed)));
  const auto now = Clock::now();
  m_played_s += std::chrono::duration<double>(now - m_last).count() * m_speed;
  m_last = now;
  std::size_t end = m_next;
  while (end < m_rec.n() && m_rec.t_s[end] - t0 <= m_played_s) ++end;
  Recording out = m_rec.slice(m_next, end);
  for (double& t : out.t_s) t -= t0;
  out.metadata.clear();
  out.warnings.clear();
  out.sections.clear();
  out.first_sample_unix_s.reset();
  out.start_time_utc.clear();
  m_next = end;
  return out;
}

Result<io::DeviceProfile> deviceProfile(const SourceSettings& source) {
  io::DeviceProfile profile;
  if (!source.device_profile.empty()) {
    auto p = io::loadDeviceProfile(source.device_profile);
    if (!p) return std::unexpected(p.error());
    profile = *p;
  }
  if (source.kind == SourceKind::Serial && source.baud > 0) profile.baud = source.baud;
  return profile;
}

Result<std::unique_ptr<io::LiveStream>> makeSource(const GuidedSessionSetup& setup, const protocols::Protocol& protocol,
                                                   std::size_t skip_samples) {
  const SourceSettings& src = setup.source;
  switch (src.kind) {
    case SourceKind::Simulator:
    case SourceKind::SimulatorManual: {
      const int reps = setup.repetitions > 0 ? setup.repetitions : std::max(1, protocol.repetitions);
      auto stream = src.kind == SourceKind::SimulatorManual
                        ? protocols::SimulatedStream::manual(setup.simulation)
                        : protocols::SimulatedStream::autoOperator(protocol, setup.simulation, {}, reps);
      if (!stream) return std::unexpected(stream.error());
      if (skip_samples > 0) (void)stream->nextSamples(skip_samples);  // the operator continues from there
      stream->setSpeed(src.speed);
      auto out = std::make_unique<SimulatorStream>(std::move(*stream));
      if (auto r = out->open(); !r) return std::unexpected(r.error());
      return std::unique_ptr<io::LiveStream>(std::move(out));
    }
    case SourceKind::Serial: {
      auto profile = deviceProfile(src);
      if (!profile) return std::unexpected(profile.error());
      return io::openSerialStream(src.serial_port, *profile);
    }
    case SourceKind::Udp: {
      auto profile = deviceProfile(src);
      if (!profile) return std::unexpected(profile.error());
      return io::openUdpStream(src.udp_port, *profile, "0.0.0.0", io::UdpSender{src.udp_sender_host, src.udp_sender_port});
    }
    case SourceKind::Replay: {
      auto out = std::make_unique<ReplayStream>(src.replay_file, src.speed, skip_samples);
      if (auto r = out->open(); !r) return std::unexpected(r.error());
      return std::unique_ptr<io::LiveStream>(std::move(out));
    }
    case SourceKind::Ble: {
      auto transport = io::nilspod_ble::makeTransport();
      if (!transport)
        return fail(ErrorKind::Device,
                    "ble " + src.ble_address + ": Bluetooth LE is not available in this build (Qt Bluetooth missing)",
                    {src.ble_address, {}, "source", {}});
      auto out = std::make_unique<io::nilspod_ble::BleStream>(src.ble_address, std::move(transport));
      if (auto r = out->open(); !r) return std::unexpected(r.error());
      return std::unique_ptr<io::LiveStream>(std::move(out));
    }
    case SourceKind::Internal: break;
  }
  return fail(ErrorKind::Usage, "the sensor records internally: there is no live source to open", {{}, {}, "source", {}});
}

}  // namespace gimballab::core::guided
