#include "core/io/live_stream.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <optional>

namespace gimballab::core::io {

namespace {

/// poll() timeout in ms for a wait in s (0 for none or a non-finite wait; at most an hour).
int waitMs(double max_wait_s) {
  if (!(max_wait_s > 0.0)) return 0;
  return static_cast<int>(std::ceil(std::min(max_wait_s, 3600.0) * 1000.0));
}

/// Appends the samples of `part` to `all` (both from the same decoder).
void appendSamples(Recording& all, const Recording& part) {
  all.t_s.insert(all.t_s.end(), part.t_s.begin(), part.t_s.end());
  all.acc_m_s2.insert(all.acc_m_s2.end(), part.acc_m_s2.begin(), part.acc_m_s2.end());
  all.gyr_rad_s.insert(all.gyr_rad_s.end(), part.gyr_rad_s.begin(), part.gyr_rad_s.end());
}

/// Waits for the descriptor to become readable: the poll revents, 0 on a timeout or a signal.
short waitReadable(int fd, double max_wait_s) {
  pollfd p{fd, POLLIN, 0};
  const int r = ::poll(&p, 1, waitMs(max_wait_s));
  return r > 0 ? p.revents : 0;
}

std::optional<speed_t> baudConstant(int baud) {
  switch (baud) {
    case 50:
      return B50;
    case 75:
      return B75;
    case 110:
      return B110;
    case 134:
      return B134;
    case 150:
      return B150;
    case 200:
      return B200;
    case 300:
      return B300;
    case 600:
      return B600;
    case 1200:
      return B1200;
    case 1800:
      return B1800;
    case 2400:
      return B2400;
    case 4800:
      return B4800;
    case 9600:
      return B9600;
    case 19200:
      return B19200;
    case 38400:
      return B38400;
    case 57600:
      return B57600;
    case 115200:
      return B115200;
    case 230400:
      return B230400;
#ifdef B460800
    case 460800:
      return B460800;
    case 500000:
      return B500000;
    case 576000:
      return B576000;
    case 921600:
      return B921600;
    case 1000000:
      return B1000000;
    case 1152000:
      return B1152000;
    case 1500000:
      return B1500000;
    case 2000000:
      return B2000000;
    case 2500000:
      return B2500000;
    case 3000000:
      return B3000000;
    case 3500000:
      return B3500000;
    case 4000000:
      return B4000000;
#endif
    default:
      return std::nullopt;
  }
}

std::unexpected<Error> unsupportedBaud(const std::string& port, int baud) {
  return fail(
      ErrorKind::Usage,
      "serial " + port + ": baud rate " + std::to_string(baud) +
          " is not supported (use a standard rate such as 9600, 115200, 230400, 460800 or 921600)",
      Where{port, std::nullopt, "baud", {}});
}

std::unexpected<Error> invalidProfile(const std::string& port, const DeviceProfile& profile) {
  return fail(ErrorKind::Format,
              port + ": device profile '" + profile.name + "': " + profile.validate().front(),
              Where{port, std::nullopt, "profile", {}});
}

}  // namespace

LiveStream::~LiveStream() = default;

// ---------------------------------------------------------------------------------------------
// UDP

UdpStream::UdpStream(int port, DeviceProfile profile, std::string bind_address, UdpSender sender)
    : m_port(port),
      m_boundPort(port),
      m_address(std::move(bind_address)),
      m_want(std::move(sender)),
      m_decoder(std::move(profile)) {
  // openUdpStream refuses a host that is not IPv4; one constructed directly listens to none.
  in_addr want{};
  if (!m_want.host.empty() && ::inet_pton(AF_INET, m_want.host.c_str(), &want) == 1) m_wantAddr = want.s_addr;
}

namespace {
std::string ipText(std::uint32_t addr_net) {
  char buf[INET_ADDRSTRLEN] = {};
  in_addr a{};
  a.s_addr = addr_net;
  ::inet_ntop(AF_INET, &a, buf, sizeof buf);
  return buf;
}
double steadyNow_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
}  // namespace

std::string UdpStream::sender() const {
  return m_locked ? ipText(m_senderAddr) + ":" + std::to_string(ntohs(m_senderPort)) : std::string();
}

bool UdpStream::accept(std::uint32_t addr, std::uint16_t port) {
  const double now = steadyNow_s();
  const auto from = [&] { return ipText(addr) + ":" + std::to_string(ntohs(port)); };
  bool take = false;
  if (!m_want.host.empty()) {
    take = m_wantAddr != 0 && m_wantAddr == addr && (m_want.port == 0 || ntohs(port) == m_want.port);
    if (take && !m_locked) {
      m_locked = true;
      m_senderAddr = addr;
      m_senderPort = port;
    } else if (take && port != m_senderPort) {
      m_notices.push_back(name() + ": the sender " + m_want.host + " now sends from port " +
                          std::to_string(ntohs(port)) + " (was " + std::to_string(ntohs(m_senderPort)) + ")");
      m_senderPort = port;
    }
  } else if (!m_locked) {
    m_locked = true;
    m_senderAddr = addr;
    m_senderPort = port;
    take = true;
  } else if (addr == m_senderAddr && port == m_senderPort) {
    take = true;
  } else if (addr == m_senderAddr && now - m_lastAccepted_s >= kSenderRestart_s) {
    m_notices.push_back(name() + ": " + sender() + " silent for " + std::to_string(static_cast<int>(now - m_lastAccepted_s)) +
                        " s; now listening to " + from() + " on the same host (the device restarted)");
    m_senderPort = port;
    take = true;
  }
  if (take) {
    m_lastAccepted_s = now;
    return true;
  }
  const int p = ntohs(port);
  const std::string host = ipText(addr);
  auto it = std::find_if(m_ignored.begin(), m_ignored.end(),
                         [&](const IgnoredSender& s) { return s.address == host && s.port == p; });
  if (it == m_ignored.end()) {
    m_ignored.push_back({host, p, 0});
    it = m_ignored.end() - 1;
    const std::string keep = m_want.host.empty() ? "the first sender, " + sender()
                                                 : "the sender named, " + m_want.host +
                                                       (m_want.port ? ":" + std::to_string(m_want.port) : std::string());
    m_notices.push_back(name() + ": datagrams from a second sender, " + from() + ", are ignored; the session keeps to " +
                        keep + " (choose the sender with udp:PORT@HOST[:SRCPORT])");
  }
  ++it->datagrams;
  return false;
}

UdpStream::~UdpStream() { close(); }

std::string UdpStream::name() const {
  return "udp " + m_address + ":" + std::to_string(m_boundPort);
}

Result<void> UdpStream::open() {
  if (m_fd >= 0) return {};
  const std::string where = "udp:" + m_address + ":" + std::to_string(m_port);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<std::uint16_t>(m_port));
  if (m_port < 0 || m_port > 65535)
    return fail(ErrorKind::Usage, name() + ": the port must be 0 (any) to 65535",
                Where{where, {}, "port", {}});
  if (::inet_pton(AF_INET, m_address.c_str(), &addr.sin_addr) != 1)
    return fail(ErrorKind::Usage, name() + ": '" + m_address + "' is not an IPv4 address",
                Where{where, {}, "address", {}});
  const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd < 0)
    return fail(ErrorKind::Io, name() + ": cannot create a socket (" + std::strerror(errno) + ")",
                Where{where, {}, {}, {}});
  // A larger receive buffer rides out a slow reader (a device at 1 kHz sending one line per
  // datagram); the kernel may grant less, which is fine.
  const int rcvbuf = 1 << 20;
  (void)::setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof rcvbuf);
  if (::bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
    const int err = errno;
    ::close(fd);
    return fail(ErrorKind::Io, name() + ": cannot listen (" + std::strerror(err) + ")",
                Where{where, {}, {}, {}});
  }
  sockaddr_in bound{};
  socklen_t len = sizeof bound;
  if (::getsockname(fd, reinterpret_cast<sockaddr*>(&bound), &len) == 0)
    m_boundPort = ntohs(bound.sin_port);
  m_fd = fd;
  return {};
}

void UdpStream::close() {
  if (m_fd >= 0) ::close(m_fd);
  m_fd = -1;
}

Result<Recording> UdpStream::read(double max_wait_s) {
  if (m_fd < 0) return fail(ErrorKind::State, name() + ": not open", Where{name(), {}, {}, {}});
  Recording out = m_decoder.emptyChunk();
  if (waitReadable(m_fd, max_wait_s) == 0) return out;
  // One datagram at most 64 KiB; a bounded number per call keeps a flood from starving the
  // caller.
  std::string buf(65536, '\0');
  for (int i = 0; i < 4096; ++i) {
    sockaddr_in from{};
    socklen_t from_len = sizeof from;
    const ssize_t n = ::recvfrom(m_fd, buf.data(), buf.size(), 0, reinterpret_cast<sockaddr*>(&from), &from_len);
    if (n < 0) {
      if (errno == EINTR) continue;
      if (errno == EAGAIN || errno == EWOULDBLOCK) break;
      return fail(ErrorKind::Io, name() + ": receive failed (" + std::strerror(errno) + ")",
                  Where{name(), {}, {}, {}});
    }
    if (!accept(from.sin_addr.s_addr, from.sin_port)) continue;
    appendSamples(out, m_decoder.feed(std::string_view(buf.data(), static_cast<std::size_t>(n))));
    appendSamples(out, m_decoder.flushPartial());  // a datagram ends its last line
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// Serial

SerialStream::SerialStream(std::string device, DeviceProfile profile)
    : m_path(device.find('/') == std::string::npos ? "/dev/" + device : std::move(device)),
      m_decoder(std::move(profile)) {}

SerialStream::~SerialStream() { close(); }

bool isSupportedBaud(int baud) { return baudConstant(baud).has_value(); }

std::string serialPermissionHintForErrno(const std::string& path, int err) {
  if (err != EACCES && err != EPERM) return {};
  return "you are not allowed to open " + path +
         ": your user must be in the \"dialout\" group, which owns the serial ports. Add yourself with "
         "the command  sudo usermod -aG dialout $USER  and then log out and log in again (or restart) so "
         "that the new group takes effect";
}

std::string serialPermissionHint(const std::string& path) {
  if (::access(path.c_str(), F_OK) != 0) return {};
  if (::access(path.c_str(), R_OK | W_OK) == 0) return {};
  return serialPermissionHintForErrno(path, errno);
}

Result<void> SerialStream::open() {
  if (m_fd >= 0) return {};
  const Where at{m_path, {}, {}, {}};
  const auto speed = baudConstant(m_decoder.profile().baud);
  if (!speed) return unsupportedBaud(m_path, m_decoder.profile().baud);
  const int fd = ::open(m_path.c_str(), O_RDONLY | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    const int err = errno;
    std::string msg = name() + ": cannot open (" + std::strerror(err) + ")";
    if (err == EACCES || err == EPERM)
      msg += ": " + serialPermissionHintForErrno(m_path, err);
    else if (err == ENOENT)
      msg += ": no such port; is the device plugged in?";
    return fail(ErrorKind::Device, std::move(msg), at);
  }
  termios tio{};
  if (::tcgetattr(fd, &tio) != 0) {
    const int err = errno;
    ::close(fd);
    return fail(ErrorKind::Device, name() + ": not a serial port (" + std::strerror(err) + ")", at);
  }
  ::cfmakeraw(&tio);
  tio.c_cflag |= CLOCAL | CREAD | CS8;
  tio.c_cflag &= ~static_cast<tcflag_t>(PARENB | CSTOPB | CRTSCTS);
  tio.c_iflag &= ~static_cast<tcflag_t>(IXON | IXOFF | IXANY);
  tio.c_cc[VMIN] = 0;
  tio.c_cc[VTIME] = 0;
  if (::cfsetispeed(&tio, *speed) != 0 || ::cfsetospeed(&tio, *speed) != 0 ||
      ::tcsetattr(fd, TCSANOW, &tio) != 0) {
    const int err = errno;
    ::close(fd);
    return fail(ErrorKind::Device,
                name() + ": cannot set " + std::to_string(m_decoder.profile().baud) +
                    " baud, 8N1, raw mode (" + std::strerror(err) + ")",
                at);
  }
  m_fd = fd;
  return {};
}

void SerialStream::close() {
  if (m_fd >= 0) ::close(m_fd);
  m_fd = -1;
}

Result<Recording> SerialStream::read(double max_wait_s) {
  if (m_fd < 0) return fail(ErrorKind::State, name() + ": not open", Where{m_path, {}, {}, {}});
  Recording out = m_decoder.emptyChunk();
  const short ev = waitReadable(m_fd, max_wait_s);
  if (ev == 0) return out;
  bool gone = (ev & (POLLHUP | POLLERR | POLLNVAL)) != 0 && (ev & POLLIN) == 0;
  char buf[4096];
  // At most 1 MiB per call (seconds of data even at 921600 baud).
  for (int i = 0; i < 256 && !gone; ++i) {
    const ssize_t n = ::read(m_fd, buf, sizeof buf);
    if (n > 0) {
      appendSamples(out, m_decoder.feed(std::string_view(buf, static_cast<std::size_t>(n))));
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) break;
    // End of file (0) or EIO: the device was unplugged or the other end closed.
    gone = true;
  }
  // Samples that came before the device went away are returned first; the next read reports.
  if (gone && out.n() == 0)
    return fail(ErrorKind::Device, name() + ": the device went away (unplugged or closed)",
                Where{m_path, {}, {}, {}});
  return out;
}

// ---------------------------------------------------------------------------------------------
// Factories

Result<std::unique_ptr<LiveStream>> openUdpStream(int port, DeviceProfile profile,
                                                  std::string bind_address, UdpSender sender) {
  if (!profile.validate().empty())
    return invalidProfile("udp:" + bind_address + ":" + std::to_string(port), profile);
  if (in_addr probe{}; !sender.host.empty() && ::inet_pton(AF_INET, sender.host.c_str(), &probe) != 1)
    return fail(ErrorKind::Usage, "udp:" + std::to_string(port) + ": the sender '" + sender.host + "' is not an IPv4 address",
                Where{"udp:" + std::to_string(port), {}, "sender", {}});
  auto s = std::make_unique<UdpStream>(port, std::move(profile), std::move(bind_address), std::move(sender));
  if (auto r = s->open(); !r) return std::unexpected(r.error());
  return std::unique_ptr<LiveStream>(std::move(s));
}

Result<std::unique_ptr<LiveStream>> openSerialStream(std::string device_path_or_name,
                                                     DeviceProfile profile) {
  auto s = std::make_unique<SerialStream>(std::move(device_path_or_name), std::move(profile));
  if (!s->decoder()->profile().validate().empty())
    return invalidProfile(s->path(), s->decoder()->profile());
  if (auto r = s->open(); !r) return std::unexpected(r.error());
  return std::unique_ptr<LiveStream>(std::move(s));
}

}  // namespace gimballab::core::io
