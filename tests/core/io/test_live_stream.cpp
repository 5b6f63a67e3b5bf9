// POSIX live streams: UDP on 127.0.0.1 with datagrams sent from the test, a serial device
// through a pseudo-terminal, and the errors for ports that cannot be used.
#include <arpa/inet.h>
#include <fcntl.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <termios.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "core/io/live_stream.hpp"
#include "core/math/rotation.hpp"
#include "test_paths.hpp"

using namespace gimballab::core;
using namespace gimballab::core::io;

namespace {

DeviceProfile rawProfile() {
  DeviceProfile p;
  p.name = "test raw";
  p.acc_scale = 1.0 / 2048.0;
  p.gyr_scale = 1.0 / 16.4;
  p.rate_hz = 100.0;
  return p;
}

/// Line k of a device at 100 Hz: flat (2048 counts = 1 g on z), 10 deg/s about z.
std::string goodLine(int k) { return std::to_string(k * 10) + ",0,0,2048,0,0,164\n"; }

/// Reads until `n` samples came or `timeout_s` passed; the samples in order.
Recording readSamples(LiveStream& s, std::size_t n, double timeout_s = 5.0) {
  Recording all;
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (all.n() < n && std::chrono::steady_clock::now() < until) {
    auto r = s.read(0.05);
    if (!r) {
      ADD_FAILURE() << r.error().message;
      break;
    }
    all.t_s.insert(all.t_s.end(), r->t_s.begin(), r->t_s.end());
    all.acc_m_s2.insert(all.acc_m_s2.end(), r->acc_m_s2.begin(), r->acc_m_s2.end());
    all.gyr_rad_s.insert(all.gyr_rad_s.end(), r->gyr_rad_s.begin(), r->gyr_rad_s.end());
  }
  return all;
}

/// A pseudo-terminal pair: the test writes to the master, the stream opens the slave.
struct Pty {
  int master = -1;
  std::string slave;
  Pty() {
    master = ::posix_openpt(O_RDWR | O_NOCTTY);
    if (master < 0) return;
    if (::grantpt(master) != 0 || ::unlockpt(master) != 0) {
      ::close(master);
      master = -1;
      return;
    }
    slave = ::ptsname(master);
  }
  ~Pty() { closeMaster(); }
  Pty(const Pty&) = delete;
  Pty& operator=(const Pty&) = delete;
  bool write(const std::string& bytes) const {
    return ::write(master, bytes.data(), bytes.size()) == static_cast<ssize_t>(bytes.size());
  }
  void closeMaster() {
    if (master >= 0) ::close(master);
    master = -1;
  }
};

/// Sends datagrams to 127.0.0.1:port.
struct Sender {
  int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in to{};
  explicit Sender(int port) {
    to.sin_family = AF_INET;
    to.sin_port = htons(static_cast<std::uint16_t>(port));
    to.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  }
  ~Sender() { ::close(fd); }
  Sender(const Sender&) = delete;
  Sender& operator=(const Sender&) = delete;
  bool send(const std::string& d) const {
    return ::sendto(fd, d.data(), d.size(), 0, reinterpret_cast<const sockaddr*>(&to), sizeof to) ==
           static_cast<ssize_t>(d.size());
  }
};

}  // namespace

TEST(UdpStream, ReceivesLinesOnLoopback) {
  auto opened = openUdpStream(0, rawProfile(), "127.0.0.1");
  ASSERT_TRUE(opened.has_value()) << opened.error().message;
  LiveStream& s = **opened;
  auto* udp = dynamic_cast<UdpStream*>(&s);
  ASSERT_NE(udp, nullptr);
  const int port = udp->boundPort();
  ASSERT_GT(port, 0);
  EXPECT_EQ(s.name(), "udp 127.0.0.1:" + std::to_string(port));
  EXPECT_GE(s.fd(), 0);
  ASSERT_NE(s.decoder(), nullptr);

  // Nothing sent yet: a read times out empty after about the wait.
  const auto t0 = std::chrono::steady_clock::now();
  auto none = s.read(0.1);
  const double waited =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_TRUE(none.has_value());
  EXPECT_EQ(none->n(), 0u);
  EXPECT_GE(waited, 0.09);
  EXPECT_EQ(none->format, "device");

  // Three lines per datagram; one datagram ends without "\n"; one carries a malformed line.
  Sender tx(port);
  int k = 0;
  for (int d = 0; d < 10; ++d) {
    std::string dg = goodLine(k) + goodLine(k + 1) + goodLine(k + 2);
    k += 3;
    if (d == 4) dg += "oops,1,2,3,4,5,6\n";
    if (d == 7) dg.pop_back();
    ASSERT_TRUE(tx.send(dg));
  }
  const Recording got = readSamples(s, 30);
  ASSERT_EQ(got.n(), 30u);
  for (std::size_t i = 0; i < got.n(); ++i) {
    EXPECT_NEAR(got.t_s[i], 0.01 * static_cast<double>(i), 1e-12);
    EXPECT_NEAR(got.acc_m_s2[i].z(), 9.81, 1e-12);
    EXPECT_NEAR(got.gyr_rad_s[i].z(), 10.0 * math::kRadPerDeg, 1e-12);
  }
  const auto bad = s.takeMalformed();
  ASSERT_EQ(bad.size(), 1u);
  EXPECT_EQ(bad[0].text, "oops,1,2,3,4,5,6");
  EXPECT_NE(bad[0].reason.find("field 1"), std::string::npos) << bad[0].reason;
  EXPECT_EQ(s.decoder()->malformedCount(), 1);
  EXPECT_EQ(s.decoder()->sampleCount(), 30);
  EXPECT_NEAR(s.decoder()->measuredRate_hz(), 100.0, 1e-9);
  EXPECT_EQ(s.decoder()->droppedSamples(), 0);

  // Closed: reading is a State error; open() again listens on a port again.
  s.close();
  EXPECT_EQ(s.fd(), -1);
  auto closed = s.read(0.0);
  ASSERT_FALSE(closed.has_value());
  EXPECT_EQ(closed.error().kind, ErrorKind::State);
  ASSERT_TRUE(s.open().has_value());
  EXPECT_GE(s.fd(), 0);
}

/// The source port a Sender's datagrams come from (it is bound by its first send).
int sourcePort(const Sender& tx) {
  sockaddr_in a{};
  socklen_t len = sizeof a;
  ::getsockname(tx.fd, reinterpret_cast<sockaddr*>(&a), &len);
  return ntohs(a.sin_port);
}

TEST(UdpStream, KeepsToOneSenderAndNamesEveryOtherOnce) {
  auto opened = openUdpStream(0, rawProfile(), "127.0.0.1");
  ASSERT_TRUE(opened.has_value()) << opened.error().message;
  auto& s = dynamic_cast<UdpStream&>(**opened);
  Sender a(s.boundPort()), b(s.boundPort());
  ASSERT_TRUE(a.send(goodLine(0) + goodLine(1)));
  ASSERT_TRUE(b.send(goodLine(0) + goodLine(1) + goodLine(2)));
  ASSERT_TRUE(b.send(goodLine(3)));
  ASSERT_TRUE(a.send(goodLine(2)));
  const Recording got = readSamples(s, 3);
  EXPECT_EQ(got.n(), 3u) << "only the first sender's samples";
  EXPECT_EQ(s.read(0.05)->n(), 0u);
  EXPECT_EQ(s.sender(), "127.0.0.1:" + std::to_string(sourcePort(a)));
  const auto notices = s.takeNotices();
  ASSERT_EQ(notices.size(), 1u);
  EXPECT_NE(notices[0].find("second sender, 127.0.0.1:" + std::to_string(sourcePort(b)) + ", are ignored"), std::string::npos)
      << notices[0];
  ASSERT_EQ(s.ignoredSenders().size(), 1u);
  EXPECT_EQ(s.ignoredSenders()[0].port, sourcePort(b));
  EXPECT_EQ(s.ignoredSenders()[0].datagrams, 2);
  EXPECT_TRUE(s.takeNotices().empty()) << "named once";
}

TEST(UdpStream, ANamedSenderIsTheOnlyOneListenedTo) {
  auto probe = openUdpStream(0, rawProfile(), "127.0.0.1");
  ASSERT_TRUE(probe.has_value());
  const int port = dynamic_cast<UdpStream&>(**probe).boundPort();
  (*probe)->close();
  Sender a(port), b(port);
  ASSERT_TRUE(b.send(""));  // binds b's source port
  auto opened = openUdpStream(port, rawProfile(), "127.0.0.1", UdpSender{"127.0.0.1", sourcePort(b)});
  ASSERT_TRUE(opened.has_value()) << opened.error().message;
  auto& s = dynamic_cast<UdpStream&>(**opened);
  ASSERT_TRUE(a.send(goodLine(0) + goodLine(1)));
  ASSERT_TRUE(b.send(goodLine(0) + goodLine(1) + goodLine(2) + goodLine(3)));
  const Recording got = readSamples(s, 4);
  EXPECT_EQ(got.n(), 4u) << "the named sender's samples, not the first one's";
  ASSERT_EQ(s.ignoredSenders().size(), 1u);
  EXPECT_EQ(s.ignoredSenders()[0].port, sourcePort(a));
  auto bad = openUdpStream(0, rawProfile(), "127.0.0.1", UdpSender{"lab-pc", 0});
  ASSERT_FALSE(bad.has_value());
  EXPECT_EQ(bad.error().kind, ErrorKind::Usage);
}

TEST(UdpStream, PortInUseAndBadArgumentsAreTypedErrors) {
  auto first = openUdpStream(0, rawProfile(), "127.0.0.1");
  ASSERT_TRUE(first.has_value()) << first.error().message;
  const int port = dynamic_cast<UdpStream&>(**first).boundPort();
  auto second = openUdpStream(port, rawProfile(), "127.0.0.1");
  ASSERT_FALSE(second.has_value());
  EXPECT_EQ(second.error().kind, ErrorKind::Io);
  EXPECT_NE(second.error().message.find("127.0.0.1:" + std::to_string(port)), std::string::npos)
      << second.error().message;
  EXPECT_NE(second.error().message.find("cannot listen"), std::string::npos)
      << second.error().message;

  auto range = openUdpStream(70000, rawProfile());
  ASSERT_FALSE(range.has_value());
  EXPECT_EQ(range.error().kind, ErrorKind::Usage);
  EXPECT_EQ(range.error().where.field, "port");

  auto address = openUdpStream(0, rawProfile(), "localhost.example");
  ASSERT_FALSE(address.has_value());
  EXPECT_EQ(address.error().kind, ErrorKind::Usage);
  EXPECT_NE(address.error().message.find("'localhost.example' is not an IPv4 address"),
            std::string::npos);

  DeviceProfile bad = rawProfile();
  bad.rate_hz = 0.0;
  auto profile = openUdpStream(0, bad, "127.0.0.1");
  ASSERT_FALSE(profile.has_value());
  EXPECT_EQ(profile.error().kind, ErrorKind::Format);
  EXPECT_NE(profile.error().message.find("rate_hz"), std::string::npos) << profile.error().message;
}

TEST(SerialStream, ReadsThroughAPseudoTerminal) {
  Pty pty;
  ASSERT_GE(pty.master, 0) << "posix_openpt failed";
  DeviceProfile p = rawProfile();
  p.baud = 921600;
  auto opened = openSerialStream(pty.slave, p);
  ASSERT_TRUE(opened.has_value()) << opened.error().message;
  LiveStream& s = **opened;
  EXPECT_EQ(s.name(), "serial " + pty.slave);
  ASSERT_GE(s.fd(), 0);
  // Raw mode at the profile's rate, 8N1.
  termios tio{};
  ASSERT_EQ(::tcgetattr(s.fd(), &tio), 0);
  EXPECT_EQ(::cfgetispeed(&tio), static_cast<speed_t>(B921600));
  EXPECT_EQ(tio.c_lflag & (ICANON | ECHO), 0u);
  EXPECT_EQ(tio.c_cflag & CSIZE, static_cast<tcflag_t>(CS8));

  std::string burst = "# banner of the device\r\n";
  for (int k = 0; k < 40; ++k) burst += goodLine(k);
  burst += "this is not a sample\n";
  // Samples 50..54 lost on the way: 5 dropped.
  for (int k = 40; k < 65; ++k)
    if (k < 50 || k >= 55) burst += goodLine(k);
  burst += "600,1,2\n";
  ASSERT_TRUE(pty.write(burst));
  const Recording got = readSamples(s, 60);
  ASSERT_EQ(got.n(), 60u);
  for (std::size_t i = 0; i < got.n(); ++i) {
    const double k = static_cast<double>(i < 50 ? i : i + 5);
    EXPECT_NEAR(got.t_s[i], 0.01 * k, 1e-12);
    EXPECT_NEAR(got.acc_m_s2[i].z(), 9.81, 1e-12);
  }
  // Nothing more: the last line was malformed.
  const Recording rest = readSamples(s, 1, 0.3);
  EXPECT_EQ(rest.n(), 0u);
  const auto bad = s.takeMalformed();
  ASSERT_EQ(bad.size(), 2u);
  EXPECT_EQ(bad[0].text, "this is not a sample");
  EXPECT_EQ(bad[0].line_no, 42);
  EXPECT_EQ(bad[1].text, "600,1,2");
  EXPECT_EQ(s.decoder()->droppedSamples(), 5);

  // The other end closes (a device unplugged): samples first, then a Device error.
  ASSERT_TRUE(pty.write(goodLine(65)));
  const Recording last = readSamples(s, 1);
  EXPECT_EQ(last.n(), 1u);
  pty.closeMaster();
  bool reported = false;
  for (int i = 0; i < 20 && !reported; ++i) {
    auto r = s.read(0.05);
    if (!r) {
      EXPECT_EQ(r.error().kind, ErrorKind::Device);
      EXPECT_NE(r.error().message.find(pty.slave), std::string::npos) << r.error().message;
      EXPECT_NE(r.error().message.find("went away"), std::string::npos) << r.error().message;
      reported = true;
    }
  }
  EXPECT_TRUE(reported);
}

TEST(SerialStream, MissingDeviceNamesThePort) {
  auto s = openSerialStream("gimballab-no-such-port", rawProfile());
  ASSERT_FALSE(s.has_value());
  EXPECT_EQ(s.error().kind, ErrorKind::Device);
  EXPECT_EQ(s.error().where.file, "/dev/gimballab-no-such-port");
  EXPECT_NE(s.error().message.find("serial /dev/gimballab-no-such-port: cannot open"),
            std::string::npos)
      << s.error().message;
  EXPECT_NE(s.error().message.find("no such port"), std::string::npos) << s.error().message;
}

TEST(SerialStream, NotATerminalAndUnsupportedBaud) {
  auto devnull = openSerialStream("/dev/null", rawProfile());
  ASSERT_FALSE(devnull.has_value());
  EXPECT_EQ(devnull.error().kind, ErrorKind::Device);
  EXPECT_NE(devnull.error().message.find("/dev/null: not a serial port"), std::string::npos)
      << devnull.error().message;

  EXPECT_TRUE(isSupportedBaud(115200));
  EXPECT_TRUE(isSupportedBaud(9600));
  EXPECT_FALSE(isSupportedBaud(12345));
  EXPECT_FALSE(isSupportedBaud(0));
  Pty pty;
  ASSERT_GE(pty.master, 0);
  DeviceProfile p = rawProfile();
  p.baud = 12345;
  auto odd = openSerialStream(pty.slave, p);
  ASSERT_FALSE(odd.has_value());
  EXPECT_EQ(odd.error().kind, ErrorKind::Usage);
  EXPECT_EQ(odd.error().where.field, "baud");
  EXPECT_NE(odd.error().message.find("baud rate 12345 is not supported"), std::string::npos)
      << odd.error().message;
}

TEST(SerialStream, PermissionDeniedNamesTheDialoutGroup) {
  // A port only root may open (a file of mode 0600 owned by the test's user); opened as an
  // unprivileged user in a child process when the test runs as root.
  const std::string path = gimballab::test::tempPath("serial", "ttyLocked");
  std::ofstream(path) << "x";
  ASSERT_EQ(::chmod(path.c_str(), 0600), 0);
  auto check = [&path]() -> bool {
    auto s = openSerialStream(path, rawProfile());
    return !s.has_value() && s.error().kind == ErrorKind::Device &&
           s.error().message.find(path) != std::string::npos &&
           s.error().message.find("Permission denied") != std::string::npos &&
           s.error().message.find("must be in the \"dialout\" group") != std::string::npos &&
           s.error().message.find("sudo usermod -aG dialout $USER") != std::string::npos &&
           serialPermissionHint(path).find("\"dialout\"") != std::string::npos;
  };
  if (::geteuid() == 0) {
    const pid_t child = ::fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
      // nobody / nogroup
      if (::setgid(65534) != 0 || ::setuid(65534) != 0) ::_exit(2);
      ::_exit(check() ? 0 : 1);
    }
    int status = 0;
    ASSERT_EQ(::waitpid(child, &status, 0), child);
    ::unlink(path.c_str());
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 0) << "1: wrong error, 2: could not drop privileges";
  } else {
    ASSERT_EQ(::chmod(path.c_str(), 0000), 0);
    EXPECT_TRUE(check());
    ::unlink(path.c_str());
  }
}
