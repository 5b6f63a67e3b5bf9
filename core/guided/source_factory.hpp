#pragma once
/// \file source_factory.hpp
/// The one place where the source of a guided session is created from its SourceKind
/// (docs/ARCHITECTURE.md, "Adding a live source"): the simulator (automatic or hand-driven)
/// and the devices of core/io/live_stream.hpp, all as an io::LiveStream that the caller polls
/// (the CLI in a loop, the wizard from a timer / socket notifier). Adding a source is one
/// LiveStream class plus one case in makeSource().
#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include "core/guided/guided_setup.hpp"
#include "core/io/live_stream.hpp"
#include "core/protocols/protocol.hpp"
#include "core/protocols/simulated_stream.hpp"
#include "core/result.hpp"

namespace gimballab::core::guided {

/// The simulator as a live stream, paced by the wall clock times its speed factor.
class SimulatorStream final : public io::LiveStream {
 public:
  explicit SimulatorStream(protocols::SimulatedStream stream);
  /// Starts the clock.
  Result<void> open() override;
  /// The samples of the wall time elapsed since the last read (times the speed), after
  /// waiting up to `max_wait_s` for at least one sample to be due.
  Result<Recording> read(double max_wait_s) override;
  std::string name() const override { return m_stream.isManual() ? "simulator (hand-driven)" : "simulator"; }
  bool finished() const override { return m_stream.finished(); }
  /// The simulated stream (dials of the hand-driven mode, speed, truth).
  protocols::SimulatedStream& stream() { return m_stream; }
  const protocols::SimulatedStream& stream() const { return m_stream; }

 private:
  using Clock = std::chrono::steady_clock;
  protocols::SimulatedStream m_stream;
  Clock::time_point m_last{};
  bool m_open = false;
};

/// A recording played back as if live: paced by the wall clock times `speed`, with the
/// recording's own time stamps (from its first sample). Loaded at open().
class ReplayStream final : public io::LiveStream {
 public:
  ReplayStream(std::string path, double speed, std::size_t skip_samples = 0);
  /// Reads the file. Errors name it (as loadRecording does); raw units are refused.
  Result<void> open() override;
  Result<Recording> read(double max_wait_s) override;
  std::string name() const override { return "replay " + m_path; }
  /// All samples played.
  bool finished() const override { return m_loaded && m_next >= m_rec.n(); }

 private:
  using Clock = std::chrono::steady_clock;
  std::string m_path;
  double m_speed;
  Recording m_rec;
  std::size_t m_next = 0;
  bool m_loaded = false;
  double m_played_s = 0.0;  // recording time played so far
  Clock::time_point m_last{};
};

/// Creates and opens the source of `setup` for `protocol`. A resumed session passes the
/// samples it already has in `skip_samples`: the simulated operator continues after them.
/// Errors: Usage for SourceKind::Internal (no live data), Format for a bad device profile,
/// Device / Io when the port cannot be opened.
Result<std::unique_ptr<io::LiveStream>> makeSource(const GuidedSessionSetup& setup, const protocols::Protocol& protocol,
                                                   std::size_t skip_samples = 0);

/// A device profile found on the search path.
struct ProfileEntry {
  std::string path;  ///< the JSON file
  std::string name;  ///< its "name", or the file name when it cannot be read
  std::string problem;  ///< why it cannot be used, empty when it can
};
/// Folders searched for device profiles, first match wins: GIMBALLAB_DEVICES (if set), then
/// core::dataSearchPath("devices") (the user's $XDG_DATA_HOME/gimballab/devices, the installed
/// share/gimballab/devices, ...; core/resource_paths.hpp).
std::vector<std::string> deviceProfileSearchPath();
/// Every *.json profile on the search path (one per file name, user profiles first).
std::vector<ProfileEntry> listDeviceProfiles();

/// The device profile of a setup: its file, or the generic profile (g, deg/s); a serial baud
/// rate in the setup overrides the profile's.
Result<io::DeviceProfile> deviceProfile(const SourceSettings& source);

}  // namespace gimballab::core::guided
