// The device vanishing and coming back during `session run`: a UDP sender that stops for
// 3 s in the middle of a hold and resumes (its time stamps starting again from zero, or
// running on), and a serial port (a pseudo-terminal behind a symlink) whose other end is
// closed and that appears again 2 s later at the same path as a new pseudo-terminal. Each
// time the CLI says on stderr that the source is lost (naming it and the silence), keeps
// every sample received before (committed at the loss), reopens or keeps listening, records
// the gap with its span in the session file, keeps time increasing, and finishes the session.
#include <gtest/gtest.h>
#include <sys/ioctl.h>
#include <termios.h>

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <pty.h>
#include <string>
#include <vector>

#include "core/math/rotation.hpp"
#include "core/protocols/protocol.hpp"
#include "core/protocols/protocol_simulator.hpp"
#include "live_session_util.hpp"

namespace {

using namespace gimballab::test::live;
namespace proto = gimballab::core::protocols;

/// A simulated Ferraris session on the gimbal as device lines (t_ms, g, deg/s) at 102.4 Hz,
/// and the sample in the middle of its fourth hold where the device is lost.
struct Lines {
  std::vector<std::string> text;  // one per sample, without the time
  std::vector<double> t_s;        // the device's time of each sample
  std::size_t cut = 0;            // the first sample after the loss
  Eigen::Vector3d true_k_g = Eigen::Vector3d::Zero();  // the simulated gyro scales
};

Lines simulatedSession() {
  gimballab::core::gimbal::SimulationParams sp;
  sp.rate_hz = 102.4;
  auto p = proto::findProtocol("ferraris-gimbal");
  EXPECT_TRUE(p.has_value());
  const auto sim = proto::simulateProtocol(*p, sp);
  Lines l;
  l.true_k_g = sim.params.imu.K_g.diagonal();
  const auto& r = sim.recording;
  char buf[200];
  for (std::size_t i = 0; i < r.n(); ++i) {
    const auto& a = r.acc_m_s2[i];
    const auto& w = r.gyr_rad_s[i];
    constexpr double d = gimballab::core::math::kDegPerRad;
    std::snprintf(buf, sizeof buf, ",%.6f,%.6f,%.6f,%.5f,%.5f,%.5f\n", a.x() / 9.81, a.y() / 9.81, a.z() / 9.81,
                  w.x() * d, w.y() * d, w.z() * d);
    l.text.emplace_back(buf);
    l.t_s.push_back(std::round(r.t_s[i] * 1e6) / 1e6);  // as sent, to the microsecond
  }
  int holds = 0;
  for (const auto& s : sim.spans)
    if (s.kind == proto::StepKind::Static && ++holds == 4) l.cut = (s.start + s.end) / 2;
  EXPECT_GT(l.cut, 0u);
  return l;
}

/// Lines [from, to) with the device time minus `t0_s`, in one string.
std::string linesText(const Lines& l, std::size_t from, std::size_t to, double t0_s) {
  std::string out;
  char buf[40];
  for (std::size_t i = from; i < to; ++i) {
    std::snprintf(buf, sizeof buf, "%.3f", (l.t_s[i] - t0_s) * 1000.0);
    out += buf;
    out += l.text[i];
  }
  return out;
}

/// Waits until `pred` holds, at most `limit`; the seconds waited, or -1.
template <class Pred>
double waitUntil(Pred pred, std::chrono::milliseconds limit) {
  const auto t0 = Clock::now();
  while (Clock::now() - t0 < limit) {
    if (pred()) return std::chrono::duration<double>(Clock::now() - t0).count();
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return -1.0;
}

bool contains(const fs::path& file, const std::string& what) { return slurp(file).find(what) != std::string::npos; }

/// What the session file holds after a loss at `lost_at` of the samples of `l`.
struct Stored {
  std::size_t n = 0, before = 0;  // samples, those up to the gap
  bool increasing = true, before_exact = true;
  int gaps = 0;
  double from_s = 0.0, to_s = 0.0, span_s = 0.0;
  std::string gap_text, integrity;
  bool closed = false;
};

Stored readBack(const std::string& path, const Lines& l) {
  Stored s;
  auto reader = gimballab::core::session::SessionReader::open(path);
  EXPECT_TRUE(reader.has_value()) << reader.error().message;
  if (!reader) return s;
  s.closed = reader->status() == gimballab::core::session::SessionStatus::kClosed;
  auto rec = reader->recording();
  EXPECT_TRUE(rec.has_value());
  if (!rec) return s;
  s.n = rec->n();
  for (const auto& note : reader->notes())
    // The source's gap note (the engine notes the gap it paused for as well).
    if (note.kind == gimballab::core::session::NoteKind::kGap && note.text.rfind("gap of ", 0) == 0) {
      ++s.gaps;
      s.gap_text = note.text;
      if (std::sscanf(note.text.c_str(), "gap of %lf s", &s.span_s) != 1) s.span_s = -1.0;
      const auto at = note.text.find("between t = ");
      if (at == std::string::npos || std::sscanf(note.text.c_str() + at, "between t = %lf s and t = %lf s", &s.from_s, &s.to_s) != 2)
        s.from_s = s.to_s = -1.0;
    }
  for (std::size_t i = 0; i < rec->n(); ++i) {
    if (i > 0 && !(rec->t_s[i] > rec->t_s[i - 1])) s.increasing = false;
    if (s.gaps > 0 && rec->t_s[i] <= s.from_s + 5e-4) ++s.before;  // the note has milliseconds
  }
  for (std::size_t i = 0; i < s.before && i < l.t_s.size(); ++i)
    if (std::abs(rec->t_s[i] - (l.t_s[i] - l.t_s[0])) > 2e-6) s.before_exact = false;
  s.integrity = integrityCheck(path);
  return s;
}

std::vector<std::string> runArgs(const std::string& source, const Dir& d) {
  return {"session", "run", "--protocol", "ferraris-gimbal", "--source", source, "--stall-s", "0.5", "--timeout-s", "90",
          "--json", "--session-dir", (d.path / "sessions").string(), "--store", (d.path / "store").string()};
}

void expectFinished(const fs::path& logs, int code, long min_drops, long max_drops) {
  const std::string out = slurp(logs.string() + ".out");
  EXPECT_EQ(code, 0) << slurp(logs.string() + ".err");
  const auto j = nlohmann::json::parse(out, nullptr, false);
  ASSERT_FALSE(j.is_discarded()) << out;
  EXPECT_EQ(j.value("state", ""), "finished") << out;
  EXPECT_TRUE(j.at("calibration").is_string()) << out;
  // A device whose clock restarted dropped nothing; one whose clock ran on shows the samples
  // of the gap missing.
  EXPECT_GE(j.value("dropped_samples", -1L), min_drops) << out;
  EXPECT_LE(j.value("dropped_samples", -1L), max_drops) << out;
}

void sendUdp(int sock, int port, const std::string& text) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  // Whole lines, about 1200 bytes a datagram, a little faster than 10x real time.
  std::size_t pos = 0;
  while (pos < text.size()) {
    std::size_t end = std::min(text.size(), pos + 1200);
    end = text.rfind('\n', end - 1) + 1;
    if (end <= pos) end = text.find('\n', pos) + 1;
    sendto(sock, text.data() + pos, end - pos, 0, reinterpret_cast<sockaddr*>(&a), sizeof a);
    pos = end;
    std::this_thread::sleep_for(std::chrono::microseconds(1500));
  }
}

/// The CLI has bound its UDP port when the test cannot bind it any more (at most 20 s).
bool waitUntilBound(int port) {
  return waitUntil(
             [port] {
               const int probe = socket(AF_INET, SOCK_DGRAM, 0);
               sockaddr_in a{};
               a.sin_family = AF_INET;
               a.sin_port = htons(static_cast<std::uint16_t>(port));
               const bool taken = bind(probe, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0;
               close(probe);
               return taken;
             },
             std::chrono::seconds(20)) >= 0.0;
}

void udpVanishAndReturn(bool restarted) {
  const Lines l = simulatedSession();
  Dir d("cli_device_loss", restarted ? "udp_restart" : "udp_ran_on");
  const int port = freeUdpPort();
  const fs::path logs = d.path / "run";
  const pid_t pid = spawn(runArgs("udp:" + std::to_string(port), d), logs);
  ASSERT_GT(pid, 0);
  ASSERT_TRUE(waitUntilBound(port));
  const int sock = socket(AF_INET, SOCK_DGRAM, 0);
  sendUdp(sock, port, linesText(l, 0, l.cut, l.t_s[0]));
  const auto lastSent = Clock::now();
  const fs::path err = logs.string() + ".err";
  const std::string lostText = "udp 0.0.0.0:" + std::to_string(port) + ": no data for ";
  const double detect_s = waitUntil([&] { return contains(err, lostText); }, std::chrono::seconds(5));
  ASSERT_GE(detect_s, 0.0) << slurp(err);
  const double detected_after_s = std::chrono::duration<double>(Clock::now() - lastSent).count();
  std::string path = sessionFileIn(d.path / "sessions");
  ASSERT_FALSE(path.empty());
  // Every sample received before the loss is committed while the device is away.
  EXPECT_EQ(storedSamples(path), l.cut);
  std::this_thread::sleep_until(lastSent + std::chrono::seconds(3));
  const double silent_s = std::chrono::duration<double>(Clock::now() - lastSent).count();
  // Restarted: its time stamps start at zero again; ran on: they jump by the silence.
  const double t0 = restarted ? l.t_s[l.cut] : l.t_s[0] - silent_s;
  const auto resent = Clock::now();
  std::thread rest([&] { sendUdp(sock, port, linesText(l, l.cut, l.t_s.size(), t0)); });
  const double back_s = waitUntil([&] { return contains(err, "receiving again after"); }, std::chrono::seconds(5));
  const double back_after_s = std::chrono::duration<double>(Clock::now() - resent).count();
  rest.join();
  close(sock);
  const long drops = restarted ? 0 : std::lround(silent_s * 102.4);
  expectFinished(logs, waitFor(pid, std::chrono::seconds(60)), restarted ? 0 : drops - 30, restarted ? 0 : drops + 30);
  EXPECT_GE(back_s, 0.0) << slurp(err);

  const Stored s = readBack(path, l);
  // The session ends at its last step: samples sent after that are not taken.
  EXPECT_GT(s.n, l.cut + 5000) << "samples after the loss";
  EXPECT_LE(s.n, l.t_s.size());
  EXPECT_EQ(s.before, l.cut) << "samples before the loss";
  EXPECT_TRUE(s.before_exact) << "samples before the loss changed";
  EXPECT_TRUE(s.increasing) << "time goes back";
  ASSERT_EQ(s.gaps, 1) << slurp(err);
  EXPECT_NEAR(s.from_s, l.t_s[l.cut - 1] - l.t_s[0], 1e-3) << s.gap_text;
  // The span on the session's time: the silence on the wall clock (placed by it when the
  // clock restarted, the device's own jump otherwise), within 0.25 s.
  EXPECT_NEAR(s.span_s, silent_s + 1.0 / 102.4, 0.25) << s.gap_text;
  EXPECT_NEAR(s.to_s - s.from_s, s.span_s, 2e-3) << s.gap_text;
  EXPECT_NE(s.gap_text.find(restarted ? "clock started again" : "time stamps kept"), std::string::npos) << s.gap_text;
  EXPECT_EQ(s.integrity, "ok");
  EXPECT_TRUE(s.closed);
  std::printf("[ measured ] udp %s: loss said %.2f s after the last datagram (stall 0.5 s), data again said %.2f s "
              "after the sender resumed; %zu samples before the loss, %zu after, all %zu stored; gap recorded %.3f s "
              "for %.3f s of silence\n",
              restarted ? "restarted" : "clock ran on", detected_after_s, back_after_s, s.before, s.n - s.before, s.n,
              s.span_s, silent_s);
}

TEST(CliDeviceLoss, UdpSenderRestartedAfterThreeSecondsIsRecordedAsAGapAndTheSessionFinishes) {
  udpVanishAndReturn(true);
}

TEST(CliDeviceLoss, UdpSenderWhoseClockRanOnKeepsItsTimeStamps) { udpVanishAndReturn(false); }

// A second device streaming to the same port (a lab accident, or anyone on the network):
// the session keeps to the first sender, names the other once and ignores its datagrams, and
// finishes with the calibration of the first device alone.
TEST(CliDeviceLoss, UdpSecondSenderIsNamedAndIgnoredAndTheSessionCalibrates) {
  const Lines l = simulatedSession();
  Dir d("cli_device_loss", "udp_second_sender");
  const int port = freeUdpPort();
  const fs::path logs = d.path / "run";
  const pid_t pid = spawn(runArgs("udp:" + std::to_string(port), d), logs);
  ASSERT_GT(pid, 0);
  ASSERT_TRUE(waitUntilBound(port));
  const int first = socket(AF_INET, SOCK_DGRAM, 0), second = socket(AF_INET, SOCK_DGRAM, 0);
  // The second sender's source port, as the CLI will name it.
  sendUdp(first, port, linesText(l, 0, 20, l.t_s[0]));
  sockaddr_in b{};
  b.sin_family = AF_INET;
  ASSERT_EQ(bind(second, reinterpret_cast<sockaddr*>(&b), sizeof b), 0);
  socklen_t blen = sizeof b;
  getsockname(second, reinterpret_cast<sockaddr*>(&b), &blen);
  const int secondPort = ntohs(b.sin_port);
  std::thread one([&] { sendUdp(first, port, linesText(l, 20, l.t_s.size(), l.t_s[0])); });
  // The other device: the same kind of stream, its own clock from zero, from 0.3 s on.
  std::thread two([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    sendUdp(second, port, linesText(l, 0, l.t_s.size() / 2, l.t_s[0]));
  });
  one.join();
  two.join();
  close(first);
  close(second);
  const int code = waitFor(pid, std::chrono::seconds(60));
  const std::string out = slurp(logs.string() + ".out"), err = slurp(logs.string() + ".err");
  ASSERT_EQ(code, 0) << err;
  const auto j = nlohmann::json::parse(out, nullptr, false);
  ASSERT_FALSE(j.is_discarded()) << out;
  EXPECT_EQ(j.value("state", ""), "finished") << err;
  const std::string named = "datagrams from a second sender, 127.0.0.1:" + std::to_string(secondPort) + ", are ignored";
  EXPECT_NE(err.find(named), std::string::npos) << err;
  ASSERT_EQ(j.at("ignored_senders").size(), 1u) << out;
  EXPECT_EQ(j["ignored_senders"][0].value("address", ""), "127.0.0.1");
  EXPECT_EQ(j["ignored_senders"][0].value("port", 0), secondPort);
  EXPECT_GT(j["ignored_senders"][0].value("datagrams", 0L), 100L);
  EXPECT_EQ(j.value("dropped_samples", -1L), 0L) << "the other device's samples are not counted as drops";
  ASSERT_TRUE(j.at("calibration").is_string()) << out;
  const auto cal = nlohmann::json::parse(slurp(j["calibration"].get<std::string>()), nullptr, false);
  ASSERT_FALSE(cal.is_discarded());
  for (int k = 0; k < 3; ++k) {
    const double kg = cal.at("K_g").at(static_cast<std::size_t>(k)).at(static_cast<std::size_t>(k)).get<double>();
    EXPECT_NEAR(kg / l.true_k_g(k), 1.0, 1e-3) << "gyro scale " << k;
  }
  // Noted in the session file as well.
  const std::string path = sessionFileIn(d.path / "sessions");
  auto reader = gimballab::core::session::SessionReader::open(path);
  ASSERT_TRUE(reader.has_value());
  bool noted = false;
  std::string notes;
  for (const auto& note : reader->notes()) {
    noted = noted || (note.text.find(named) != std::string::npos && note.kind == gimballab::core::session::NoteKind::kWarning);
    notes += note.text + "\n";
  }
  EXPECT_TRUE(noted) << notes;
}

/// A pseudo-terminal in raw mode; `link` is re-pointed at its slave.
struct Pty {
  int master = -1, slave = -1;
  explicit Pty(const fs::path& link) {
    if (openpty(&master, &slave, nullptr, nullptr, nullptr) != 0) return;
    // Not inherited by the CLI started later: the device goes away when the test closes it.
    fcntl(master, F_SETFD, FD_CLOEXEC);
    fcntl(slave, F_SETFD, FD_CLOEXEC);
    termios t{};
    tcgetattr(slave, &t);
    cfmakeraw(&t);
    tcsetattr(slave, TCSANOW, &t);
    const fs::path tmp = link.string() + ".new";
    fs::remove(tmp);
    fs::create_symlink(ttyname(slave), tmp);
    fs::rename(tmp, link);
  }
  /// Bytes written that the reader has not taken yet.
  int pending() const {
    int n = 0;
    ioctl(slave, FIONREAD, &n);
    return n;
  }
  void write(const std::string& text) const {
    for (std::size_t pos = 0; pos < text.size();) {
      const ssize_t n = ::write(master, text.data() + pos, std::min<std::size_t>(4096, text.size() - pos));
      if (n <= 0) return;
      pos += static_cast<std::size_t>(n);
    }
  }
  void vanish() {
    close(master);
    close(slave);
    master = slave = -1;
  }
  ~Pty() {
    if (master >= 0) vanish();
  }
};

TEST(CliDeviceLoss, SerialPortThatGoesAwayIsReopenedWhenItAppearsAgainAtTheSamePath) {
  const Lines l = simulatedSession();
  Dir d("cli_device_loss", "serial");
  const fs::path link = d.path / "imu";
  auto first = std::make_unique<Pty>(link);
  ASSERT_GE(first->master, 0);
  const fs::path logs = d.path / "run";
  const pid_t pid = spawn(runArgs("serial:" + link.string(), d), logs);
  ASSERT_GT(pid, 0);
  std::thread writer([&] { first->write(linesText(l, 0, l.cut, l.t_s[0])); });
  writer.join();
  // The reader has taken every byte: then the device goes away (its other end closed, the
  // path removed).
  ASSERT_GE(waitUntil([&] { return first->pending() == 0; }, std::chrono::seconds(10)), 0.0);
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  const auto gone = Clock::now();
  first->vanish();
  fs::remove(link);
  const fs::path err = logs.string() + ".err";
  const double detect_s = waitUntil([&] { return contains(err, "the device went away"); }, std::chrono::seconds(5));
  ASSERT_GE(detect_s, 0.0) << slurp(err);
  const std::string path = sessionFileIn(d.path / "sessions");
  ASSERT_FALSE(path.empty());
  EXPECT_EQ(storedSamples(path), l.cut);
  std::this_thread::sleep_until(gone + std::chrono::seconds(2));
  Pty second(link);
  ASSERT_GE(second.master, 0);
  const auto appeared = Clock::now();
  const double reopen_s = waitUntil([&] { return contains(err, "open again after"); }, std::chrono::seconds(5));
  ASSERT_GE(reopen_s, 0.0) << slurp(err);
  const double silent_s = std::chrono::duration<double>(Clock::now() - gone).count();
  // A reopened port starts its time at zero again.
  std::thread rest([&] { second.write(linesText(l, l.cut, l.t_s.size(), l.t_s[l.cut])); });
  const int code = waitFor(pid, std::chrono::seconds(60));
  rest.join();
  expectFinished(logs, code, 0, 0);

  const Stored s = readBack(path, l);
  // The session ends at its last step: samples sent after that are not taken.
  EXPECT_GT(s.n, l.cut + 5000) << "samples after the loss";
  EXPECT_LE(s.n, l.t_s.size());
  EXPECT_EQ(s.before, l.cut);
  EXPECT_TRUE(s.before_exact);
  EXPECT_TRUE(s.increasing) << "time goes back";
  ASSERT_EQ(s.gaps, 1) << slurp(err);
  EXPECT_NEAR(s.from_s, l.t_s[l.cut - 1] - l.t_s[0], 1e-3) << s.gap_text;
  // From the last sample to the first one of the new port: 0.1 s before the end, the wait,
  // the reopening; at least the 2 s the path was gone, at most that and the longest retry.
  EXPECT_GE(s.span_s, 2.0) << s.gap_text;
  EXPECT_NEAR(s.span_s, silent_s + 0.1, 0.3) << s.gap_text;
  EXPECT_NE(s.gap_text.find("clock started again"), std::string::npos) << s.gap_text;
  EXPECT_EQ(s.integrity, "ok");
  EXPECT_TRUE(s.closed);
  const double reopened_after_s = std::chrono::duration<double>(Clock::now() - appeared).count();
  (void)reopened_after_s;
  std::printf("[ measured ] serial: loss said %.3f s after the port was closed; the port reopened %.2f s after it "
              "appeared again (retries 0.25 s doubling to 2 s); %zu samples before the loss, %zu after, all %zu "
              "stored; gap recorded %.3f s for %.3f s without the port plus 0.1 s\n",
              detect_s, reopen_s, s.before, s.n - s.before, s.n, s.span_s, silent_s);
}

}  // namespace
