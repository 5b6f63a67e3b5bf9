#pragma once
/// \file live_stream.hpp
/// Live devices without Qt (POSIX): a UDP port and a serial port speaking the line protocol
/// of core/io/device_lines.hpp, read by polling. For the command line (`session run`) and
/// anything else without an event loop; a GUI can watch fd() with a socket notifier.
///
///   auto s = openUdpStream(5005, profile);
///   if (!s) ...;                                   // s.error(): kind Device / Io, names the port
///   auto chunk = (*s)->read(0.1);                  // samples of the last 0.1 s at most
///   for (const auto& m : (*s)->takeMalformed()) ...
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "core/io/device_lines.hpp"
#include "core/recording.hpp"
#include "core/result.hpp"

namespace gimballab::core::io {

/// A source of live samples that is read by polling.
class LiveStream {
 public:
  virtual ~LiveStream();
  /// Opens the port (again after close()); a no-op when open. Errors: ErrorKind::Device (the
  /// device cannot be opened or configured; for a serial port without permission the message
  /// says the user must be in the "dialout" group) or ErrorKind::Io (sockets); the message
  /// and where.file name the port.
  virtual Result<void> open() = 0;
  /// Waits up to `max_wait_s` seconds for data (0: does not wait) and returns the decoded
  /// samples that arrived, SI units, t_s on the device clock (empty on a timeout). Error
  /// ErrorKind::Device when the device went away, ErrorKind::State when not open.
  virtual Result<Recording> read(double max_wait_s) = 0;
  /// Closes the port (reading again needs open()). Default: nothing to close.
  virtual void close() {}
  /// A descriptor that becomes readable when data arrived (for a GUI notifier), -1 if none.
  virtual int fd() const { return -1; }
  /// Malformed lines since the last call.
  virtual std::vector<MalformedLine> takeMalformed() { return {}; }
  /// The line decoder (counts, measured rate, drops), null for sources without one.
  virtual const DeviceLineDecoder* decoder() const { return nullptr; }
  /// Samples the device's own sample counter shows missing so far (a line profile with a
  /// counter, a NilsPod over Bluetooth LE); 0 without a counter.
  virtual std::int64_t counterDrops() const { return decoder() ? decoder()->counterDrops() : 0; }
  /// "udp 0.0.0.0:5005", "serial /dev/ttyACM0".
  virtual std::string name() const = 0;
  /// The source has delivered everything it will (a simulated operator done, a recording
  /// played to its end); a device never is.
  virtual bool finished() const { return false; }
  /// What the source noticed for the operator since the last call, one sentence each naming
  /// the source (a UDP port: a second sender ignored, the sender restarted).
  virtual std::vector<std::string> takeNotices() { return {}; }
  /// A sender whose datagrams a UDP source ignores.
  struct IgnoredSender {
    std::string address;         ///< dotted IPv4
    int port = 0;                ///< its source port
    std::int64_t datagrams = 0;  ///< datagrams ignored so far
  };
  /// Every sender ignored so far (UDP), in the order they were first heard.
  virtual std::vector<IgnoredSender> ignoredSenders() const { return {}; }
};

/// The one sender a UDP source listens to: a dotted IPv4 address and optionally its source
/// port (0: any port of that host). Empty host: the first sender heard.
struct UdpSender {
  std::string host;
  int port = 0;
};

/// The device line protocol in UDP datagrams sent to a local port. The socket listens on
/// `bind_address` (0.0.0.0: every interface; 127.0.0.1: this computer only), and one session
/// is one device: the stream keeps to one sender, the one `sender` names or else the first it
/// hears, and ignores the datagrams of every other sender, naming each once in a notice and
/// counting them (ignoredSenders()). A sender on the same host that starts sending from a new
/// port after the one listened to has been silent for kSenderRestart_s is the device
/// restarted (a new socket gets a new port), and is followed.
class UdpStream final : public LiveStream {
 public:
  /// `port` 0 picks any free port (see boundPort()); `bind_address` is a dotted IPv4
  /// address. Does not open.
  UdpStream(int port, DeviceProfile profile, std::string bind_address = "0.0.0.0", UdpSender sender = {});
  /// Silence of the sender listened to after which a new port of the same host is followed, s.
  static constexpr double kSenderRestart_s = 1.0;
  ~UdpStream() override;
  UdpStream(const UdpStream&) = delete;
  UdpStream& operator=(const UdpStream&) = delete;
  Result<void> open() override;
  Result<Recording> read(double max_wait_s) override;
  void close() override;
  int fd() const override { return m_fd; }
  std::vector<MalformedLine> takeMalformed() override { return m_decoder.takeMalformed(); }
  const DeviceLineDecoder* decoder() const override { return &m_decoder; }
  std::string name() const override;
  /// The port actually bound once open (the requested one before).
  int boundPort() const { return m_boundPort; }
  std::vector<std::string> takeNotices() override { return std::exchange(m_notices, {}); }
  std::vector<IgnoredSender> ignoredSenders() const override { return m_ignored; }
  /// "127.0.0.1:40000" of the sender listened to; empty before the first datagram.
  std::string sender() const;

 private:
  /// Whether a datagram from `addr`:`port` (network order) is the device's.
  bool accept(std::uint32_t addr, std::uint16_t port);

  int m_port;
  int m_boundPort;
  std::string m_address;
  UdpSender m_want;
  std::uint32_t m_wantAddr = 0;    // m_want.host parsed once (network order)
  DeviceLineDecoder m_decoder;
  int m_fd = -1;
  bool m_locked = false;
  std::uint32_t m_senderAddr = 0;  // network order
  std::uint16_t m_senderPort = 0;  // network order
  double m_lastAccepted_s = 0.0;   // steady clock
  std::vector<std::string> m_notices;
  std::vector<IgnoredSender> m_ignored;
};

/// The device line protocol on a serial port (USB CDC, FTDI, a pseudo-terminal): raw mode,
/// 8N1, no flow control, the profile's baud rate.
class SerialStream final : public LiveStream {
 public:
  /// `device`: a path ("/dev/ttyUSB0", "/dev/pts/3") or a name under /dev ("ttyACM0").
  /// Does not open.
  SerialStream(std::string device, DeviceProfile profile);
  ~SerialStream() override;
  SerialStream(const SerialStream&) = delete;
  SerialStream& operator=(const SerialStream&) = delete;
  Result<void> open() override;
  Result<Recording> read(double max_wait_s) override;
  void close() override;
  int fd() const override { return m_fd; }
  std::vector<MalformedLine> takeMalformed() override { return m_decoder.takeMalformed(); }
  const DeviceLineDecoder* decoder() const override { return &m_decoder; }
  std::string name() const override { return "serial " + m_path; }
  /// The device path in use ("ttyACM0" becomes "/dev/ttyACM0").
  const std::string& path() const { return m_path; }

 private:
  std::string m_path;
  DeviceLineDecoder m_decoder;
  int m_fd = -1;
};

/// The plain-words hint when the current user may not open the serial port `path` (the device
/// file denies read / write access, EACCES): serial ports belong to the "dialout" group and
/// the user must be added to it with `sudo usermod -aG dialout $USER`, then log in again.
/// Empty when access is allowed or the port does not exist.
std::string serialPermissionHint(const std::string& path);
/// The same hint for an errno of a failed open() (EACCES or EPERM), else empty.
std::string serialPermissionHintForErrno(const std::string& path, int err);

/// Whether a serial baud rate is supported (the termios rates from 50 to 4000000 baud).
bool isSupportedBaud(int baud);

/// Creates and opens a UDP stream. Errors: ErrorKind::Usage for a port outside 0..65535 or a
/// bind address or sender that is not IPv4, ErrorKind::Format for an invalid profile, else as
/// open().
Result<std::unique_ptr<LiveStream>> openUdpStream(int port, DeviceProfile profile,
                                                  std::string bind_address = "0.0.0.0", UdpSender sender = {});
/// Creates and opens a serial stream. Errors: ErrorKind::Usage (field "baud") for a baud rate
/// without a termios constant, ErrorKind::Format for an invalid profile, else as open().
Result<std::unique_ptr<LiveStream>> openSerialStream(std::string device_path_or_name,
                                                     DeviceProfile profile);

}  // namespace gimballab::core::io
