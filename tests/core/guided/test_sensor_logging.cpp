// "Sensor records internally" with the NilsPod's recording started and stopped over Bluetooth LE
// by the guided session, against the simulated peripheral: the commands it sees (bytes, order),
// the session's messages and stored state, and every failure (refused, not found, no
// Bluetooth, link lost for a while or for good, flash full, cancel, crash and resume), and the
// NilsPod's own Android client, SensorLib (mad-lab-fau/SensorLib; "SensorLib
// AbstractNilsPodSensor.java:495" is sls-portabiles/.../sensors/AbstractNilsPodSensor.java line
// 495): error code 2 is no refusal, a sensor saving its configuration is waited out, the clock
// is set before the recording starts.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <memory>
#include <optional>

#include "core/guided/guided_session.hpp"
#include "core/guided/sensor_logging.hpp"
#include "core/io/nilspod_ble_transport.hpp"
#include "core/protocols/protocol_simulator.hpp"
#include "core/session/session_reader.hpp"
#include "protocols/protocol_test_util.hpp"
#include "test_paths.hpp"

namespace {

using namespace gimballab::core;
using namespace gimballab::core::guided;
namespace ble = gimballab::core::io::nilspod_ble;
namespace fs = std::filesystem;

constexpr double kClock0 = 1.8e9;
const std::string kAddress = "C4:9E:8A:12:6F:13";
const ble::Bytes kStart{0xC4}, kStop{0xC3};

struct TempDir {
  std::string path;
  explicit TempDir(const std::string& name) : path(gimballab::test::tempPath("sensor_logging", name)) {
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() { fs::remove_all(path); }
};

/// A transport that forwards to a peripheral the test keeps (the session owns the transport).
class SharedFake final : public ble::Transport {
 public:
  explicit SharedFake(std::shared_ptr<ble::FakePeripheral> p) : m_p(std::move(p)) {}
  Result<std::vector<ble::Advertisement>> scan(double t) override { return m_p->scan(t); }
  Result<void> connect(const std::string& a, double t) override { return m_p->connect(a, t); }
  std::vector<std::string> services() const override { return m_p->services(); }
  Result<ble::Bytes> read(std::string_view s, std::string_view c, double t) override { return m_p->read(s, c, t); }
  Result<void> write(std::string_view s, std::string_view c, const ble::Bytes& v) override { return m_p->write(s, c, v); }
  Result<void> subscribe(std::string_view s, std::string_view c) override { return m_p->subscribe(s, c); }
  Result<std::vector<ble::Notification>> wait(double t) override { return m_p->wait(t); }
  void disconnect() override { m_p->disconnect(); }
  bool connected() const override { return m_p->connected(); }
  int mtu() const override { return m_p->mtu(); }
  Result<int> requestMtu(int m, double t) override { return m_p->requestMtu(m, t); }

 private:
  std::shared_ptr<ble::FakePeripheral> m_p;
};

/// The simulated sensor, registered as the transport factory for one test.
struct Peripheral {
  std::shared_ptr<ble::FakePeripheral> p;
  explicit Peripheral(std::uint8_t logging_error = 0) {
    ble::FakePeripheral::Options o;
    o.address = kAddress;
    o.logging_error = logging_error;
    o.samples.t_s = {0.0};  // what it logs per wait (the flash content is not read back)
    o.samples.acc_m_s2 = {{0.0, 0.0, 9.81}};
    o.samples.gyr_rad_s = {{0.0, 0.0, 0.0}};
    p = std::make_shared<ble::FakePeripheral>(o);
    auto shared = p;
    ble::setTransportFactory([shared] { return std::make_unique<SharedFake>(shared); });
  }
  ~Peripheral() { ble::setTransportFactory({}); }
  ble::FakePeripheral* operator->() const { return p.get(); }
};

struct Fixture {
  protocols::Protocol protocol = gimballab::test::loadBundledProtocol("ferraris-gimbal");
  gimbal::SimulationParams sim = gimballab::test::realisticSimulation(9);
  protocols::ProtocolSimulation truth = protocols::simulateProtocol(protocol, sim);
  std::vector<protocols::TimedStep> log = gimballab::test::operatorLog(protocol, truth, kClock0, 9);
};
const Fixture& fixture() {
  static const Fixture f;
  return f;
}

GuidedSessionSetup internalSetup(const TempDir& dir, const std::string& address = kAddress) {
  GuidedSessionSetup s;
  s.sensor_id = "NilsPodX-6F13";
  s.operator_name = "test";
  s.protocol = "ferraris-gimbal";
  s.repetitions = 1;
  s.source.kind = SourceKind::Internal;
  s.source.ble_address = address;
  s.session_dir = dir.path + "/sessions";
  s.store_root = dir.path + "/store";
  return s;
}

/// Confirms steps [from, to) as the operator would.
void confirm(GuidedSession& s, std::size_t from, std::size_t to) {
  const auto& log = fixture().log;
  for (std::size_t i = from; i < to && i < log.size(); ++i) {
    const auto& t = log[i];
    if (t.kind == protocols::StepKind::Static) {
      ASSERT_TRUE(s.next(t.mark_s).has_value()) << t.step_id;
      EXPECT_TRUE(s.tick(t.done_s + 0.01)) << t.step_id;
    } else {
      ASSERT_TRUE(s.next(t.done_s).has_value()) << t.step_id;
    }
  }
}

std::string allMessages(GuidedSession& s, bool alarms_only = false) {
  std::string out;
  for (const auto& m : s.takeMessages())
    if (m.alarm || !alarms_only) out += m.text + "\n";
  return out;
}

std::string storedValue(const std::string& path, const std::string& key) {
  auto r = session::SessionReader::open(path);
  EXPECT_TRUE(r.has_value()) << (r ? "" : r.error().message);
  if (!r) return {};
  const auto it = r->meta().values.find(key);
  return it == r->meta().values.end() ? std::string() : it->second;
}

/// The kind of the session's newest note (the recording's last change), or nullopt.
std::optional<session::NoteKind> lastNoteKind(const std::string& path) {
  auto r = session::SessionReader::open(path);
  EXPECT_TRUE(r.has_value()) << (r ? "" : r.error().message);
  if (!r || r->notes().empty()) return std::nullopt;
  return r->notes().back().kind;
}

std::size_t sessionFiles(const TempDir& dir) {
  std::size_t n = 0;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir.path + "/sessions", ec))
    if (e.path().extension() == ".gimbal") ++n;
  return n;
}

TEST(SensorLogging, SessionStartsTheRecordingAndStopsItAfterTheLastStep) {
  TempDir dir("flow");
  Peripheral peer;
  const auto& f = fixture();
  auto s = GuidedSession::create(internalSetup(dir), f.log.front().shown_s);
  ASSERT_TRUE(s.has_value()) << s.error().message;
  // Start logging, byte for byte, and nothing else; the sensor confirmed it.
  ASSERT_EQ(peer->commands(), std::vector<ble::Bytes>{kStart});
  EXPECT_EQ(peer->state(), ble::OperationState::Logging);
  ASSERT_NE(s->sensorLogging(), nullptr);
  EXPECT_TRUE(s->sensorLogging()->logging());
  EXPECT_NE(allMessages(*s).find("records to its flash"), std::string::npos);
  EXPECT_EQ(storedValue(s->path(), "sensor_logging"), "started");
  EXPECT_EQ(storedValue(s->path(), "ble_address"), kAddress);

  confirm(*s, 0, f.log.size() - 1);
  EXPECT_EQ(peer->commands().size(), 1u) << "stopped before the last step";
  EXPECT_GT(peer->loggedSamples(), 0u);  // it recorded while the steps were done
  confirm(*s, f.log.size() - 1, f.log.size());
  ASSERT_TRUE(s->timedLog()->finished());
  EXPECT_EQ(peer->commands(), (std::vector<ble::Bytes>{kStart, kStop}));
  EXPECT_EQ(peer->state(), ble::OperationState::Idle);
  EXPECT_FALSE(peer->connected());
  const std::string msgs = allMessages(*s);
  EXPECT_NE(msgs.find("stopped over Bluetooth (all steps logged)"), std::string::npos) << msgs;
  EXPECT_EQ(msgs.find("Stop the sensor's recording"), std::string::npos) << "no longer the operator's job";
  const std::size_t logged = peer->loggedSamples();
  EXPECT_FALSE(s->tick(f.log.back().done_s + 5.0));
  EXPECT_EQ(peer->loggedSamples(), logged);

  // The sensor's file imported: the calibration as without Bluetooth.
  Recording rec = f.truth.recording;
  rec.first_sample_unix_s = kClock0 + 1.5;
  ASSERT_TRUE(s->importRecording(rec, "sensor.bin").has_value());
  const std::string path = s->path();
  const GuidedResult r = s->finish();
  ASSERT_TRUE(r.ok) << r.summary;
  ASSERT_TRUE(r.calibration.has_value());
  EXPECT_NEAR(r.calibration->outcome.result.info.K_g(0, 0), f.sim.imu.K_g(0, 0), 3e-3);
  EXPECT_EQ(storedValue(path, "sensor_logging"), "stopped");
  EXPECT_EQ(peer->commands().size(), 2u);
}

TEST(SensorLogging, RefusedStartNamesTheCauseAndLeavesNoSessionFile) {
  TempDir dir("refused");
  Peripheral peer(4);  // no memory: the flash is full
  auto s = GuidedSession::create(internalSetup(dir), kClock0);
  ASSERT_FALSE(s.has_value());
  EXPECT_EQ(s.error().kind, ErrorKind::Device);
  EXPECT_NE(s.error().message.find(kAddress), std::string::npos) << s.error().message;
  EXPECT_NE(s.error().message.find("refused start logging: no memory (the flash is full)"), std::string::npos)
      << s.error().message;
  EXPECT_EQ(s.error().where.file, kAddress);
  EXPECT_EQ(peer->commands(), std::vector<ble::Bytes>{kStart});
  EXPECT_EQ(peer->state(), ble::OperationState::Idle);
  EXPECT_FALSE(peer->connected());
  EXPECT_EQ(sessionFiles(dir), 0u);
}

TEST(SensorLogging, SensorNotFoundOrNoBluetoothIsADeviceError) {
  TempDir dir("absent");
  {
    Peripheral peer;
    auto s = GuidedSession::create(internalSetup(dir, "C4:9E:8A:00:00:01"), kClock0);
    ASSERT_FALSE(s.has_value());
    EXPECT_EQ(s.error().kind, ErrorKind::Device);
    EXPECT_NE(s.error().message.find("Starting the sensor's recording: ble C4:9E:8A:00:00:01"), std::string::npos)
        << s.error().message;
    EXPECT_NE(s.error().message.find("not found"), std::string::npos) << s.error().message;
    EXPECT_TRUE(peer->commands().empty());
  }
  auto s = GuidedSession::create(internalSetup(dir), kClock0);  // no transport registered
  ASSERT_FALSE(s.has_value());
  EXPECT_EQ(s.error().kind, ErrorKind::Device);
  EXPECT_NE(s.error().message.find("Bluetooth LE is not available"), std::string::npos) << s.error().message;
  EXPECT_EQ(sessionFiles(dir), 0u);
  // Without an address the session is the manual one: the operator starts the recording.
  auto manual = GuidedSession::create(internalSetup(dir, ""), kClock0);
  ASSERT_TRUE(manual.has_value()) << manual.error().message;
  EXPECT_EQ(manual->sensorLogging(), nullptr);
  EXPECT_NE(allMessages(*manual).find("Start the sensor's own recording now"), std::string::npos);
}

TEST(SensorLogging, LinkLostForAWhileAlarmsOnceAndTheRecordingIsStoppedAfterReconnecting) {
  TempDir dir("lost");
  Peripheral peer;
  const auto& f = fixture();
  auto s = GuidedSession::create(internalSetup(dir), f.log.front().shown_s);
  ASSERT_TRUE(s.has_value()) << s.error().message;
  (void)s->takeMessages();
  confirm(*s, 0, 3);
  peer->loseLink(true);
  (void)s->tick(f.log[3].shown_s);
  const std::string alarm = allMessages(*s, true);
  EXPECT_NE(alarm.find("Bluetooth link to the sensor was lost; it keeps recording on its own"), std::string::npos)
      << alarm;
  EXPECT_EQ(s->sensorLogging()->state(), SensorLogging::State::Lost);
  EXPECT_EQ(storedValue(s->path(), "sensor_logging"), "lost");
  EXPECT_EQ(lastNoteKind(s->path()), session::NoteKind::kWarning);
  (void)s->tick(f.log[3].shown_s + 0.1);
  EXPECT_TRUE(allMessages(*s, true).empty()) << "the loss is told once";
  EXPECT_EQ(peer->state(), ble::OperationState::Logging);  // the sensor itself carries on
  confirm(*s, 3, f.log.size());
  ASSERT_TRUE(s->timedLog()->finished());
  EXPECT_EQ(peer->commands(), (std::vector<ble::Bytes>{kStart, kStop}));
  EXPECT_EQ(peer->state(), ble::OperationState::Idle);
  EXPECT_EQ(s->sensorLogging()->state(), SensorLogging::State::Stopped);
}

TEST(SensorLogging, SensorGoneForGoodAsksToStopItByHand) {
  TempDir dir("gone");
  Peripheral peer;
  const auto& f = fixture();
  auto s = GuidedSession::create(internalSetup(dir), f.log.front().shown_s);
  ASSERT_TRUE(s.has_value()) << s.error().message;
  confirm(*s, 0, 2);
  peer->loseLink(false);
  confirm(*s, 2, f.log.size());
  ASSERT_TRUE(s->timedLog()->finished());
  const std::string alarm = allMessages(*s, true);
  EXPECT_NE(alarm.find("stopping the sensor's recording"), std::string::npos) << alarm;
  EXPECT_NE(alarm.find("stop it by hand"), std::string::npos) << alarm;
  EXPECT_EQ(peer->commands(), std::vector<ble::Bytes>{kStart});
  EXPECT_EQ(peer->state(), ble::OperationState::Logging);
  EXPECT_EQ(storedValue(s->path(), "sensor_logging"), "stop_failed");
  EXPECT_EQ(lastNoteKind(s->path()), session::NoteKind::kWarning);
  // The import still works: the steps are in the file the operator copies.
  Recording rec = f.truth.recording;
  rec.first_sample_unix_s = kClock0;
  ASSERT_TRUE(s->importRecording(rec, "sensor.bin").has_value());
  EXPECT_TRUE(s->finish().ok);
}

TEST(SensorLogging, FlashFullDuringTheSessionIsAnAlarmAndNoStopIsSent) {
  TempDir dir("full");
  Peripheral peer;
  const auto& f = fixture();
  auto s = GuidedSession::create(internalSetup(dir), f.log.front().shown_s);
  ASSERT_TRUE(s.has_value()) << s.error().message;
  confirm(*s, 0, 2);
  peer->flashFull();
  (void)s->tick(f.log[2].shown_s);
  const std::string alarm = allMessages(*s, true);
  EXPECT_NE(alarm.find("stopped recording on its own (it reports idle, no memory (the flash is full))"),
            std::string::npos)
      << alarm;
  EXPECT_EQ(storedValue(s->path(), "sensor_logging"), "failed");
  EXPECT_EQ(lastNoteKind(s->path()), session::NoteKind::kWarning);
  confirm(*s, 2, f.log.size());
  EXPECT_EQ(peer->commands(), std::vector<ble::Bytes>{kStart});
}

TEST(SensorLogging, CancelStopsTheRecordingAndAResumeStartsANewOne) {
  TempDir dir("cancel");
  Peripheral peer;
  const auto& f = fixture();
  auto s = GuidedSession::create(internalSetup(dir), f.log.front().shown_s);
  ASSERT_TRUE(s.has_value()) << s.error().message;
  confirm(*s, 0, 4);
  const std::string path = s->path();
  s->cancel("operator stopped");
  EXPECT_TRUE(s->finished());
  EXPECT_EQ(peer->commands(), (std::vector<ble::Bytes>{kStart, kStop}));
  EXPECT_EQ(peer->state(), ble::OperationState::Idle);
  EXPECT_NE(allMessages(*s).find("stopped over Bluetooth (session cancelled)"), std::string::npos);
  EXPECT_EQ(storedValue(path, "sensor_logging"), "cancelled");
  EXPECT_EQ(lastNoteKind(path), session::NoteKind::kEvent);  // "session cancelled", after the stop (an event too)

  auto again = GuidedSession::resume(path, f.log[4].shown_s);
  ASSERT_TRUE(again.has_value()) << again.error().message;
  EXPECT_EQ(again->timedLog()->step(), 4u);
  EXPECT_EQ(peer->commands(), (std::vector<ble::Bytes>{kStart, kStop, kStart}));
  EXPECT_NE(allMessages(*again, true).find("a new one was started"), std::string::npos);
  confirm(*again, 4, f.log.size());
  EXPECT_EQ(peer->commands(), (std::vector<ble::Bytes>{kStart, kStop, kStart, kStop}));
}

TEST(SensorLogging, CrashAndResumeKeepsTheRunningRecording) {
  TempDir dir("crash");
  Peripheral peer;
  const auto& f = fixture();
  std::string path;
  {
    auto s = GuidedSession::create(internalSetup(dir), f.log.front().shown_s);
    ASSERT_TRUE(s.has_value()) << s.error().message;
    confirm(*s, 0, 4);
    path = s->path();
    s->abandon();  // as a crash: nothing is sent
  }
  EXPECT_EQ(peer->commands(), std::vector<ble::Bytes>{kStart});
  EXPECT_EQ(peer->state(), ble::OperationState::Logging);
  auto again = GuidedSession::resume(path, f.log[4].shown_s);
  ASSERT_TRUE(again.has_value()) << again.error().message;
  EXPECT_NE(allMessages(*again).find("it kept recording, carry on"), std::string::npos);
  EXPECT_EQ(peer->commands(), std::vector<ble::Bytes>{kStart});  // no second start
  confirm(*again, 4, f.log.size());
  EXPECT_EQ(peer->commands(), (std::vector<ble::Bytes>{kStart, kStop}));
}

TEST(SensorLogging, ResumeWithTheSensorOutOfReachStillResumes) {
  TempDir dir("resume-away");
  Peripheral peer;
  const auto& f = fixture();
  std::string path;
  {
    auto s = GuidedSession::create(internalSetup(dir), f.log.front().shown_s);
    ASSERT_TRUE(s.has_value()) << s.error().message;
    confirm(*s, 0, 2);
    path = s->path();
    s->abandon();
  }
  peer->loseLink(false);
  auto again = GuidedSession::resume(path, f.log[2].shown_s);
  ASSERT_TRUE(again.has_value()) << again.error().message;
  EXPECT_EQ(again->sensorLogging(), nullptr);
  EXPECT_NE(allMessages(*again, true).find("Make sure the sensor records (start it by hand)"), std::string::npos);
}

TEST(SensorLogging, SourceSpecAndMetadataKeepTheAddress) {
  auto s = SourceSettings::fromSpec("internal:ble:" + kAddress);
  ASSERT_TRUE(s.has_value()) << s.error().message;
  EXPECT_EQ(s->kind, SourceKind::Internal);
  EXPECT_EQ(s->ble_address, kAddress);
  EXPECT_EQ(s->spec(), "internal:ble:" + kAddress);
  EXPECT_EQ(SourceSettings::fromSpec("internal")->spec(), "internal");
  auto bad = SourceSettings::fromSpec("internal:C4:9E");
  ASSERT_FALSE(bad.has_value());
  EXPECT_EQ(bad.error().kind, ErrorKind::Usage);
  EXPECT_NE(bad.error().message.find("ble:ADDRESS"), std::string::npos);
  EXPECT_FALSE(SourceSettings::fromSpec("internal:ble:").has_value());

  TempDir dir("meta");
  GuidedSessionSetup setup = internalSetup(dir);
  auto back = GuidedSessionSetup::fromMetadata(setup.toMetadata(), "x.gimbal");
  ASSERT_TRUE(back.has_value());
  EXPECT_EQ(back->source.kind, SourceKind::Internal);
  EXPECT_EQ(back->source.ble_address, kAddress);
}

TEST(SensorLogging, AStreamingSensorIsStoppedFirstAndStopIsIdempotent) {
  ble::FakePeripheral::Options o;
  o.address = kAddress;
  o.samples.t_s = {0.0};
  o.samples.acc_m_s2 = {{0.0, 0.0, 9.81}};
  o.samples.gyr_rad_s = {{0.0, 0.0, 0.0}};
  auto p = std::make_shared<ble::FakePeripheral>(o);
  {
    // Left streaming by someone else: stop streaming, then start logging.
    ble::Sensor other(std::make_unique<SharedFake>(p));
    ASSERT_TRUE(other.connect(kAddress).has_value());
    ASSERT_TRUE(other.startStreaming().has_value());
  }
  auto lg = SensorLogging::start(kAddress, std::make_unique<SharedFake>(p), 0.5);
  ASSERT_TRUE(lg.has_value()) << lg.error().message;
  EXPECT_EQ(p->commands(), (std::vector<ble::Bytes>{ble::Bytes{0xC2}, ble::Bytes{0xC1}, kStart}));
  EXPECT_EQ(p->state(), ble::OperationState::Logging);
  EXPECT_FALSE(lg->wasLoggingAlready());
  EXPECT_NE(lg->describe().find("records to its flash (acc"), std::string::npos) << lg->describe();
  ASSERT_TRUE(lg->stop().has_value());
  EXPECT_EQ(p->state(), ble::OperationState::Idle);
  EXPECT_TRUE(lg->stop().has_value());  // twice is harmless
  EXPECT_EQ(p->commands().size(), 4u);
}

/// The simulated sensor's options for the tests that drive SensorLogging directly.
ble::FakePeripheral::Options fakeOptions() {
  ble::FakePeripheral::Options o;
  o.address = kAddress;
  o.samples.t_s = {0.0};
  o.samples.acc_m_s2 = {{0.0, 0.0, 9.81}};
  o.samples.gyr_rad_s = {{0.0, 0.0, 0.0}};
  return o;
}

using EventKind = ble::FakePeripheral::Event::Kind;

/// The index of the first write of `value` to `characteristic`, or events().size().
std::size_t firstWrite(const ble::FakePeripheral& p, std::string_view characteristic, const ble::Bytes& value = {}) {
  const auto& ev = p.events();
  for (std::size_t i = 0; i < ev.size(); ++i)
    if (ev[i].kind == EventKind::Write && ev[i].characteristic == characteristic && (value.empty() || ev[i].value == value))
      return i;
  return ev.size();
}

constexpr double kSensorClock = 1750000123.7;
double sensorClock() { return kSensorClock; }

TEST(SensorLogging, ErrorCode2AtConnectOrAfterACommandIsNoRefusal) {
  // The error codes are byte 0 of the system state: SUCCESS 0, UNKNOWN_COMMAND 1, INVALID_STATE
  // 2, INVALID_ARGUMENT 3, NO_MEMORY 4, MAX_NUM_SESSIONS 5 (SensorLib AbstractNilsPodSensor.
  // java:495-502). Real sensors report 2 right after connecting; SensorLib takes no refusal
  // from it. Here the confirmation of start logging comes three notification waits late, so
  // the code read on connect is all there is at first.
  auto o = fakeOptions();
  o.error_code_at_connect = ble::kInvalidState;
  o.state_notify_delay_waits = 3;
  auto p = std::make_shared<ble::FakePeripheral>(o);
  auto lg = SensorLogging::start(kAddress, std::make_unique<SharedFake>(p), 0.5, sensorClock);
  ASSERT_TRUE(lg.has_value()) << lg.error().message;
  EXPECT_EQ(lg->sensor().state().error_code, ble::kSuccess);  // the answer to start logging
  EXPECT_EQ(p->commands(), std::vector<ble::Bytes>{kStart});
  EXPECT_EQ(p->state(), ble::OperationState::Logging);
  EXPECT_TRUE(lg->logging());
  ASSERT_TRUE(lg->stop().has_value());
  EXPECT_EQ(p->state(), ble::OperationState::Idle);

  // A sensor whose every state after a command still shows 2: noted, its state decides.
  o.state_notify_delay_waits = 0;
  o.error_code_sticks = true;
  auto q = std::make_shared<ble::FakePeripheral>(o);
  auto sticky = SensorLogging::start(kAddress, std::make_unique<SharedFake>(q), 0.5, sensorClock);
  ASSERT_TRUE(sticky.has_value()) << sticky.error().message;
  EXPECT_EQ(sticky->sensor().state().error_code, ble::kInvalidState);
  EXPECT_EQ(q->state(), ble::OperationState::Logging);
  const auto& notes = sticky->notes();
  EXPECT_TRUE(std::any_of(notes.begin(), notes.end(), [](const std::string& n) {
    return n.find("answered start logging with error code 2") != std::string::npos;
  }));
  ASSERT_TRUE(sticky->stop().has_value());
  EXPECT_EQ(q->state(), ble::OperationState::Idle);
  EXPECT_EQ(q->commands(), (std::vector<ble::Bytes>{kStart, kStop}));

  // Another code after the command is still a refusal (4: the flash is full).
  o.error_code_sticks = false;
  o.logging_error = ble::kNoMemory;
  auto full = std::make_shared<ble::FakePeripheral>(o);
  auto refused = SensorLogging::start(kAddress, std::make_unique<SharedFake>(full), 0.5, sensorClock);
  ASSERT_FALSE(refused.has_value());
  EXPECT_NE(refused.error().message.find("refused start logging: no memory"), std::string::npos) << refused.error().message;
}

TEST(SensorLogging, SavingConfigurationIsWaitedOutNotRefusedAsBusy) {
  // SensorLib sends a command only once the state is no longer SAVING_CONFIG
  // (AbstractNilsPodSensor.java:745-751): a state to wait out.
  auto o = fakeOptions();
  o.saving_config_waits = 5;
  auto p = std::make_shared<ble::FakePeripheral>(o);
  ASSERT_EQ(p->state(), ble::OperationState::SavingConfig);
  auto lg = SensorLogging::start(kAddress, std::make_unique<SharedFake>(p), 0.5, sensorClock);
  ASSERT_TRUE(lg.has_value()) << lg.error().message;
  EXPECT_EQ(p->state(), ble::OperationState::Logging);
  EXPECT_EQ(p->commands(), std::vector<ble::Bytes>{kStart});
  const auto& ev = p->events();
  const std::size_t clock = firstWrite(*p, ble::kDateTimeCharacteristic), start = firstWrite(*p, ble::kCommandCharacteristic);
  ASSERT_LT(clock, ev.size());
  ASSERT_LT(start, ev.size());
  EXPECT_EQ(ev[clock].state, ble::OperationState::Idle);
  EXPECT_EQ(ev[start].state, ble::OperationState::Idle);
  // The sensor told it was idle before anything was written.
  const auto idle = std::find_if(ev.begin(), ev.end(), [](const ble::FakePeripheral::Event& e) {
    return e.kind == EventKind::StateNotified && e.state == ble::OperationState::Idle;
  });
  ASSERT_NE(idle, ev.end());
  EXPECT_LT(static_cast<std::size_t>(idle - ev.begin()), clock);
  ASSERT_TRUE(lg->stop().has_value());

  // Saving without end: a State error naming the state after the timeout; nothing written.
  o.saving_config_waits = -1;
  auto stuck = std::make_shared<ble::FakePeripheral>(o);
  auto never = SensorLogging::start(kAddress, std::make_unique<SharedFake>(stuck), 0.3, sensorClock);
  ASSERT_FALSE(never.has_value());
  EXPECT_EQ(never.error().kind, ErrorKind::State);
  EXPECT_NE(never.error().message.find("still reports saving configuration after 0.3 s"), std::string::npos)
      << never.error().message;
  EXPECT_TRUE(stuck->commands().empty());
  EXPECT_TRUE(stuck->clockWrites().empty());
  EXPECT_FALSE(stuck->connected());
}

TEST(SensorLogging, ClockIsSetBeforeTheRecordingStarts) {
  // SensorLib updateRtc (NilsPodSensor.java:755-769): Unix seconds as 4 bytes, big-endian, to
  // the date time characteristic 98ff0404 of the configuration service.
  auto o = fakeOptions();
  auto p = std::make_shared<ble::FakePeripheral>(o);
  auto lg = SensorLogging::start(kAddress, std::make_unique<SharedFake>(p), 0.5, sensorClock);
  ASSERT_TRUE(lg.has_value()) << lg.error().message;
  ASSERT_EQ(p->clockWrites(), std::vector<std::uint32_t>{1750000123u});
  ASSERT_TRUE(lg->clockSet().has_value());
  EXPECT_EQ(*lg->clockSet(), 1750000123u);
  const std::size_t clock = firstWrite(*p, ble::kDateTimeCharacteristic, ble::Bytes{0x68, 0x4E, 0xE1, 0xFB});
  const std::size_t start = firstWrite(*p, ble::kCommandCharacteristic, kStart);
  ASSERT_LT(clock, p->events().size()) << "no clock write of 68 4E E1 FB";
  ASSERT_LT(start, p->events().size());
  EXPECT_LT(clock, start);
  EXPECT_EQ(lg->describe().find("clock was not set"), std::string::npos) << lg->describe();
  // A sensor found recording already (a resume) keeps its clock: the file's start is on it.
  auto again = SensorLogging::start(kAddress, std::make_unique<SharedFake>(p), 0.5, [] { return kSensorClock + 60.0; });
  ASSERT_TRUE(again.has_value()) << again.error().message;
  EXPECT_TRUE(again->wasLoggingAlready());
  EXPECT_FALSE(again->clockSet().has_value());
  EXPECT_EQ(p->clockWrites().size(), 1u);
  ASSERT_TRUE(again->stop().has_value());
  EXPECT_EQ(p->commands(), (std::vector<ble::Bytes>{kStart, kStop}));
}

}  // namespace
