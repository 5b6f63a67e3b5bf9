#pragma once
// A live guided session fed over UDP, for the soak benchmark (bench_soak) and its short version in
// the suite (tests/ui/test_session_wizard_soak): the wizard on a Ferraris protocol with a device
// profile of `rate_hz`, a sender thread producing the simulated operator's samples on the fly as
// the documented device lines (`t_ms,ax,ay,az,gx,gy,gz`, g and deg/s) `speed` times faster than
// real time, and in the GUI thread a 5 ms timer measuring how late the event loop serves it.
// Measures samples sent / stored / found missing, the resident set after a warm-up and at the
// end, and the process's CPU time without the sender's.
#include <QApplication>
#include <QDir>
#include <QElapsedTimer>
#include <QFile>
#include <QStandardPaths>
#include <QTemporaryDir>
#include <QEventLoop>
#include <QTimer>
#include <QUdpSocket>
#include <algorithm>
#include <arpa/inet.h>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <netinet/in.h>
#include <string>
#include <sys/resource.h>
#include <sys/socket.h>
#include <thread>
#include <unistd.h>
#include <vector>

#include "core/protocols/protocol.hpp"
#include "core/protocols/simulated_stream.hpp"
#include "ui/session_wizard.hpp"
#include "widgets/gimbal_view_3d.hpp"

namespace gimballab::soak {

struct SoakOptions {
  double data_s = 60.0;     ///< seconds of samples (the equivalent session length)
  double speed = 10.0;      ///< sample time per wall time
  double rate_hz = 1000.0;  ///< the device's rate
  bool view3d = true;       ///< the step page's 3D view shown (else hidden)
  int per_datagram = 10;    ///< samples per UDP datagram
  double warmup_s = 60.0;   ///< data seconds before the first resident-set reading
  std::string protocol = "ferraris-gimbal";
};

struct SoakResult {
  std::string error;                 ///< empty when the run went through
  std::size_t sent = 0, stored = 0;  ///< samples sent; stored in the session file
  std::int64_t missing = 0;          ///< found missing from the time stamps
  std::size_t storedAtWarmup = 0;
  double rssWarmup_kB = 0, rssEnd_kB = 0;
  double wall_s = 0, cpu_s = 0;  ///< the app's CPU time (the sender's taken out)
  bool finishedEarly = false;    ///< the wizard finished the protocol before the end
  std::vector<double> latency_ms;  ///< lateness of each 5 ms timer tick
  std::size_t lost() const { return sent > stored ? sent - stored : 0; }
  double bytesPerSample() const {
    const double n = static_cast<double>(stored) - static_cast<double>(storedAtWarmup);
    return n > 0 ? (rssEnd_kB - rssWarmup_kB) * 1024.0 / n : 0.0;
  }
  double cores() const { return wall_s > 0 ? cpu_s / wall_s : 0.0; }
  double latencyPercentile(double p) const {
    if (latency_ms.empty()) return 0.0;
    std::vector<double> v = latency_ms;
    const auto k = static_cast<std::size_t>(std::clamp(p / 100.0 * static_cast<double>(v.size() - 1), 0.0,
                                                       static_cast<double>(v.size() - 1)));
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
    return v[k];
  }
};

inline double residentKb() {
  long pages = 0, resident = 0;
  if (FILE* f = std::fopen("/proc/self/statm", "r")) {
    if (std::fscanf(f, "%ld %ld", &pages, &resident) != 2) resident = 0;
    std::fclose(f);
  }
  return static_cast<double>(resident) * static_cast<double>(sysconf(_SC_PAGESIZE)) / 1024.0;
}

inline double cpuSeconds(int who) {
  rusage u{};
  getrusage(who, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec) * 1e-6;
}

inline SoakResult runSoak(const SoakOptions& o) {
  namespace proto = core::protocols;
  SoakResult res;
  const auto failed = [&res](std::string why) {
    res.error = std::move(why);
    return res;
  };
  QTemporaryDir dir;
  const auto p = proto::findProtocol(o.protocol);
  if (!dir.isValid() || !p) return failed("no temporary folder or protocol");
  const QString profile = dir.filePath(QStringLiteral("soak-device.json"));
  {
    QFile f(profile);
    if (!f.open(QIODevice::WriteOnly)) return failed("profile not written");
    f.write(QStringLiteral("{\"format\": \"gimballab-device\", \"name\": \"Soak device\", \"baud\": 115200, "
                           "\"acc\": {\"unit\": \"g\", \"scale\": 1.0}, \"gyr\": {\"unit\": \"deg/s\", \"scale\": 1.0}, "
                           "\"rate_hz\": %1, \"stall_s\": 1.0}\n")
                .arg(o.rate_hz)
                .toUtf8());
  }
  core::gimbal::SimulationParams sp;
  sp.rate_hz = o.rate_hz;
  sp.sensor_id = "soak";
  auto one = proto::SimulatedStream::autoOperator(*p, sp, {}, 1);
  if (!one) return failed(one.error().message);
  // Enough repetitions that the session stays live to the end of the data: a further
  // repetition adds fewer samples than the first (which has the lead-in), so the samples per
  // repetition are taken from two, with two more than the data needs.
  auto two = proto::SimulatedStream::autoOperator(*p, sp, {}, 2);
  if (!two) return failed(two.error().message);
  const auto n1 = static_cast<double>(one->totalSamples());
  const double perRep = std::max(1.0, static_cast<double>(two->totalSamples()) - n1);
  const int reps = 3 + static_cast<int>(std::ceil(std::max(0.0, o.data_s * o.rate_hz - n1) / perRep));
  const auto total = static_cast<std::size_t>(o.data_s * o.rate_hz);

  ui::SessionWizard w;
  w.setSessionDir(dir.filePath(QStringLiteral("sessions")));
  w.setCalibrationStoreRoot(dir.filePath(QStringLiteral("store")));
  w.setSensorId(QStringLiteral("soak"));
  w.setOperatorName(QStringLiteral("soak"));
  w.setResumePrompt(false);
  w.resize(1500, 950);
  w.show();
  w.setProtocol(QString::fromStdString(o.protocol));
  w.setRepetitions(reps);
  quint16 port = 0;
  {
    QUdpSocket probe;
    probe.bind(QHostAddress::LocalHost, 0);
    port = probe.localPort();
  }
  w.setSourceSpec(QStringLiteral("udp:%1").arg(port));
  w.setDeviceProfile(profile);
  if (!w.start()) return failed("start: " + w.lastError().toStdString());
  for (auto* v : w.stepPage()->findChildren<widgets::GimbalView3D*>()) v->setVisible(o.view3d);
  QApplication::processEvents();

  std::atomic<std::size_t> sent{0};
  std::atomic<bool> stop{false}, done{false};
  std::atomic<double> senderCpu{0.0};
  std::thread sender([&] {
    auto stream = proto::SimulatedStream::autoOperator(*p, sp, {}, reps);
    const int fd = socket(AF_INET, SOCK_DGRAM, 0);
    sockaddr_in to{};
    to.sin_family = AF_INET;
    to.sin_port = htons(port);
    to.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    const auto t0 = std::chrono::steady_clock::now();
    std::string buf;
    char line[160];
    std::size_t n = 0;
    while (stream && !stop && n < total && !stream->finished()) {
      const core::Recording r = stream->nextSamples(std::min<std::size_t>(static_cast<std::size_t>(o.per_datagram), total - n));
      buf.clear();
      for (std::size_t i = 0; i < r.n(); ++i) {
        const auto& a = r.acc_m_s2[i];
        const auto& g = r.gyr_rad_s[i];
        const double k = 180.0 / M_PI;
        const int len = std::snprintf(line, sizeof line, "%.3f,%.7f,%.7f,%.7f,%.6f,%.6f,%.6f\n", r.t_s[i] * 1000.0,
                                      a.x() / 9.81, a.y() / 9.81, a.z() / 9.81, g.x() * k, g.y() * k, g.z() * k);
        buf.append(line, static_cast<std::size_t>(len));
      }
      (void)sendto(fd, buf.data(), buf.size(), 0, reinterpret_cast<const sockaddr*>(&to), sizeof to);
      n += r.n();
      sent = n;
      const auto due = t0 + std::chrono::duration<double>(static_cast<double>(n) / o.rate_hz / o.speed);
      std::this_thread::sleep_until(due);
    }
    close(fd);
    senderCpu = cpuSeconds(RUSAGE_THREAD);
    done = true;
  });

  const double cpu0 = cpuSeconds(RUSAGE_SELF);
  QElapsedTimer wall;
  wall.start();
  QElapsedTimer tick;
  tick.start();
  QTimer probe;
  probe.setTimerType(Qt::PreciseTimer);
  probe.setInterval(5);
  res.latency_ms.reserve(static_cast<std::size_t>(o.data_s / o.speed * 200.0) + 16);
  bool warm = false;
  QObject::connect(&probe, &QTimer::timeout, [&] {
    const double dt = static_cast<double>(tick.nsecsElapsed()) * 1e-6;
    tick.restart();
    res.latency_ms.push_back(std::max(0.0, dt - 5.0));
    if (!warm && static_cast<double>(w.samplesWritten()) >= o.warmup_s * o.rate_hz) {
      warm = true;
      res.rssWarmup_kB = residentKb();
      res.storedAtWarmup = w.samplesWritten();
    }
  });
  probe.start();
  // The app's own event loop runs (no busy polling that would count as the app's CPU); a
  // check every 50 ms ends it when the sender is done and the samples are in.
  QElapsedTimer drain;
  QEventLoop loop;
  QTimer check;
  check.setInterval(50);
  QObject::connect(&check, &QTimer::timeout, [&] {
    if (w.result().has_value()) {
      res.finishedEarly = true;
      stop = true;
    }
    if (done) {
      if (!drain.isValid()) drain.start();
      if (w.samplesWritten() >= sent || drain.elapsed() > 3000 || res.finishedEarly) loop.quit();
    }
  });
  check.start();
  loop.exec();
  check.stop();
  probe.stop();
  res.wall_s = static_cast<double>(wall.nsecsElapsed()) * 1e-9;
  sender.join();
  res.cpu_s = cpuSeconds(RUSAGE_SELF) - cpu0 - senderCpu;
  res.sent = sent;
  res.stored = w.samplesWritten();
  if (const auto* s = w.session()) res.missing = s->timing().droppedSamples();
  res.rssEnd_kB = residentKb();
  if (!warm) {
    res.rssWarmup_kB = res.rssEnd_kB;
    res.storedAtWarmup = res.stored;
  }
  return res;
}

}  // namespace gimballab::soak
