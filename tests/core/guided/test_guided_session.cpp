// GuidedSession without a window: whole sessions on the simulated stream (no timers, no
// sleeps), kill and resume, evaluation, sensor records internally, device time stamps, and
// the setup's metadata (current and older files).
#include <gtest/gtest.h>

#include <clocale>
#include <cstdio>
#include <filesystem>

#include "core/calibration/calibration_store.hpp"
#include "core/guided/guided_session.hpp"
#include "core/guided/source_factory.hpp"
#include "core/io/device_lines.hpp"
#include "core/math/rotation.hpp"
#include "core/protocols/protocol_simulator.hpp"
#include "core/protocols/simulated_stream.hpp"
#include "core/session/session_reader.hpp"
#include "core/session/session_writer.hpp"
#include "protocols/protocol_test_util.hpp"
#include "test_paths.hpp"

namespace {

using namespace gimballab::core;
using namespace gimballab::core::guided;
namespace fs = std::filesystem;

constexpr double kClock0 = 1.8e9;  // a computer clock (Unix time, s)

struct TempDir {
  std::string path;
  explicit TempDir(const std::string& name) : path(gimballab::test::tempPath("guided", name)) {
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() { fs::remove_all(path); }
};

GuidedSessionSetup setupFor(const std::string& protocol, const TempDir& dir, const gimbal::SimulationParams& sim) {
  GuidedSessionSetup s;
  s.sensor_id = "NilsPodX-6F13";  // a real NilsPod name, with a hyphen
  s.operator_name = "test";
  s.protocol = protocol;
  s.repetitions = 1;
  s.source.kind = SourceKind::Simulator;
  s.simulation = sim;
  s.session_dir = dir.path + "/sessions";
  s.store_root = dir.path + "/store";
  return s;
}

/// Pushes the stream into the session in chunks of `chunk` samples until the steps are
/// through or `limit` samples were pushed; returns the samples pushed.
std::size_t drive(GuidedSession& s, protocols::SimulatedStream& stream, std::size_t limit = SIZE_MAX,
                  std::size_t chunk = 41) {
  std::size_t pushed = 0;
  while (!s.readyToFinish() && !stream.finished() && pushed < limit) {
    Recording r = stream.nextSamples(std::min(chunk, limit - pushed));
    pushed += r.n();
    auto ok = s.push(r);
    EXPECT_TRUE(ok.has_value()) << (ok ? "" : ok.error().message);
  }
  return pushed;
}

void expectCalibrationNearTruth(const GuidedResult& r, const gimbal::ImuErrors& truth) {
  ASSERT_TRUE(r.ok) << r.summary;
  ASSERT_TRUE(r.calibration.has_value());
  const auto& c = r.calibration->outcome.result.info;
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(c.b_a[i], truth.b_a[i], 0.02) << "b_a " << i;
    EXPECT_NEAR(c.K_a(i, i), truth.K_a(i, i), 2e-3) << "K_a " << i;
    EXPECT_NEAR(c.K_g(i, i), truth.K_g(i, i), 3e-3) << "K_g " << i;
    EXPECT_NEAR(c.b_g[i], truth.b_g[i], 0.05) << "b_g " << i;
  }
}

TEST(GuidedSession, FerrarisOnTheSimulatorStoresACalibrationNearTheSimulatedSensor) {
  TempDir dir("ferraris");
  const auto sim = gimballab::test::realisticSimulation(7);
  auto session = GuidedSession::create(setupFor("ferraris-gimbal", dir, sim), kClock0);
  ASSERT_TRUE(session.has_value()) << session.error().message;
  auto stream = protocols::SimulatedStream::autoOperator(session->protocol(), sim);
  ASSERT_TRUE(stream.has_value());
  const std::size_t pushed = drive(*session, *stream);
  ASSERT_TRUE(session->readyToFinish()) << session->engine()->progress().text;
  EXPECT_EQ(session->samplesWritten(), pushed);
  const GuidedResult r = session->finish();
  expectCalibrationNearTruth(r, sim.imu);
  EXPECT_EQ(r.calibration->sections.origin, calibration::SectionOrigin::Given);
  EXPECT_NEAR(r.measured_rate_hz, 204.8, 1e-6);
  // Stored in the calibration store under the sensor's folder, and in the closed session.
  ASSERT_FALSE(r.calibration->saved_path.empty());
  EXPECT_TRUE(fs::exists(r.calibration->saved_path));
  EXPECT_NE(r.calibration->saved_path.find("nilspodx-6f13"), std::string::npos);
  const calibration::CalibrationStore store(dir.path + "/store");
  auto listed = store.list("NilsPodX-6F13");
  ASSERT_TRUE(listed.has_value()) << listed.error().message;
  EXPECT_EQ(listed->size(), 1u);
  auto reader = session::SessionReader::open(session->path());
  ASSERT_TRUE(reader.has_value());
  EXPECT_EQ(reader->status(), session::SessionStatus::kClosed);
  ASSERT_EQ(reader->results().size(), 1u);
  EXPECT_EQ(reader->results()[0].kind, "calibration");
  // The calibration is stored with its quality figures and grades (the report reads them).
  const auto stored = nlohmann::json::parse(reader->results()[0].json);
  EXPECT_TRUE(stored.at("calibration").contains("b_a"));
  EXPECT_EQ(stored.at("quality").at("grade"), calibration::gradeName(r.calibration->outcome.grades.overall.grade));
  EXPECT_EQ(stored.at("sections_origin"), "given");
  EXPECT_EQ(reader->meta().values.at("source_kind"), "simulator");
  EXPECT_EQ(reader->meta().values.at("measured_rate_hz"), "204.8");
  // The steps are all done, in protocol order.
  std::size_t done = 0;
  for (const auto& m : session->markers()) done += m.status == protocols::EngineStepStatus::Done;
  EXPECT_EQ(done, session->protocol().steps.size());
  EXPECT_FALSE(session->readyToFinish());
  EXPECT_FALSE(session->push(stream->nextSamples(5)).has_value());  // finished: no more data
}

TEST(GuidedSession, KilledHalfWayAndResumedFinishesWithTheSameResult) {
  TempDir dir("resume");
  const auto sim = gimballab::test::realisticSimulation(8);
  std::string path;
  std::size_t first = 0;
  {
    auto session = GuidedSession::create(setupFor("ferraris-gimbal", dir, sim), kClock0);
    ASSERT_TRUE(session.has_value()) << session.error().message;
    path = session->path();
    auto stream = protocols::SimulatedStream::autoOperator(session->protocol(), sim);
    ASSERT_TRUE(stream.has_value());
    first = drive(*session, *stream, stream->totalSamples() / 2);
    session->abandon();  // as a crash: the file stays open
  }
  auto again = GuidedSession::resume(path, kClock0 + 100.0);
  ASSERT_TRUE(again.has_value()) << again.error().message;
  EXPECT_EQ(again->resumedSamples(), first);
  EXPECT_EQ(again->setup().sensor_id, "NilsPodX-6F13");
  EXPECT_EQ(again->setup().simulation.imu.toJson(), sim.imu.toJson());  // the same simulated sensor
  // The source factory's simulator continues after the stored samples.
  auto source = makeSource(again->setup(), again->protocol(), again->resumedSamples());
  ASSERT_TRUE(source.has_value()) << source.error().message;
  auto& stream = dynamic_cast<SimulatorStream&>(**source).stream();
  EXPECT_EQ(stream.produced(), first);
  drive(*again, stream);
  ASSERT_TRUE(again->readyToFinish()) << again->engine()->progress().text;
  const GuidedResult r = again->finish();
  expectCalibrationNearTruth(r, sim.imu);
  auto reader = session::SessionReader::open(path);
  ASSERT_TRUE(reader.has_value());
  auto rec = reader->recording();
  ASSERT_TRUE(rec.has_value());
  EXPECT_EQ(rec->n(), stream.produced());
  for (std::size_t i = 1; i < rec->n(); ++i) ASSERT_GT(rec->t_s[i], rec->t_s[i - 1]) << i;
  bool noted = false;
  for (const auto& n : reader->notes()) {
    if (n.text == "session resumed") {
      noted = true;
      EXPECT_EQ(n.kind, session::NoteKind::kEvent);
    }
    // The engine's events ("[rotation_started] ...") are events; nothing here is an operator's note.
    EXPECT_NE(n.kind, session::NoteKind::kNote) << n.text;
    if (n.text.starts_with("[") && !n.text.starts_with("[hold_restarted]")) {
      EXPECT_EQ(n.kind, session::NoteKind::kEvent) << n.text;
    }
  }
  EXPECT_TRUE(noted);
  // A closed session cannot be resumed again.
  auto closed = GuidedSession::resume(path, kClock0);
  ASSERT_FALSE(closed.has_value());
  EXPECT_EQ(closed.error().kind, ErrorKind::State);
}

TEST(GuidedSession, Steps18EvaluationOnAnIdealSensorHasNearZeroErrors) {
  TempDir dir("steps18");
  gimbal::SimulationParams sim;  // ideal sensor and gimbal
  auto setup = setupFor("steps18-pitch", dir, sim);
  setup.repetitions = 2;
  auto session = GuidedSession::create(setup, kClock0);
  ASSERT_TRUE(session.has_value()) << session.error().message;
  auto stream = protocols::SimulatedStream::autoOperator(session->protocol(), sim, {}, 2);
  ASSERT_TRUE(stream.has_value());
  drive(*session, *stream, SIZE_MAX, 200);
  ASSERT_TRUE(session->readyToFinish()) << session->engine()->progress().text;
  const GuidedResult r = session->finish();
  ASSERT_TRUE(r.ok) << r.summary;
  ASSERT_TRUE(r.evaluation.has_value());
  ASSERT_FALSE(r.evaluation->table.empty());
  for (const auto& row : r.evaluation->table) {
    EXPECT_EQ(row.n_repetitions, 2) << row.filter;
    if (row.filter == "gyro") {
      EXPECT_LT(row.pitch.rmse_mean_deg, 0.01) << row.filter;
      EXPECT_LT(row.roll.rmse_mean_deg, 0.01) << row.filter;
    }
    EXPECT_LT(row.angle.max_abs_deg, 0.2) << row.filter;
  }
  auto reader = session::SessionReader::open(session->path());
  ASSERT_TRUE(reader.has_value());
  ASSERT_EQ(reader->results().size(), 1u);
  EXPECT_EQ(reader->results()[0].kind, "evaluation");
}

TEST(GuidedSession, SensorRecordsInternallyLogAlignedToTheImportedFile) {
  TempDir dir("internal");
  const auto sim = gimballab::test::realisticSimulation(9);
  auto setup = setupFor("ferraris-gimbal", dir, sim);
  setup.source.kind = SourceKind::Internal;
  const auto truth = protocols::simulateProtocol(gimballab::test::loadBundledProtocol("ferraris-gimbal"), sim);
  const auto log = gimballab::test::operatorLog(gimballab::test::loadBundledProtocol("ferraris-gimbal"), truth, kClock0, 9);
  auto session = GuidedSession::create(setup, log.front().shown_s);
  ASSERT_TRUE(session.has_value()) << session.error().message;
  ASSERT_TRUE(session->internal());
  EXPECT_FALSE(session->push(truth.recording.slice(0, 10)).has_value());  // no live data
  std::string path = session->path();
  // The operator confirms every step on the computer clock; kill after the fourth, resume.
  for (std::size_t i = 0; i < log.size(); ++i) {
    const auto& t = log[i];
    if (t.kind == protocols::StepKind::Static) {
      ASSERT_TRUE(session->next(t.mark_s).has_value()) << t.step_id;
      EXPECT_TRUE(session->tick(t.done_s + 0.01)) << t.step_id;
    } else {
      ASSERT_TRUE(session->next(t.done_s).has_value()) << t.step_id;
    }
    if (i == 3) {
      session->abandon();
      auto again = GuidedSession::resume(path, log[4].shown_s);
      ASSERT_TRUE(again.has_value()) << again.error().message;
      ASSERT_EQ(again->timedLog()->step(), 4u);
      session = std::move(again);
    }
  }
  ASSERT_TRUE(session->timedLog()->finished());
  EXPECT_FALSE(session->readyToFinish());  // the recording is not imported yet
  // The sensor's clock is 3.2 s off the computer's.
  Recording rec = truth.recording;
  rec.first_sample_unix_s = kClock0 + 3.2;
  ASSERT_TRUE(session->importRecording(rec, "sensor.csv").has_value());
  ASSERT_TRUE(session->alignment().has_value());
  EXPECT_NEAR(session->alignment()->correction_s, 3.2, 0.3);
  ASSERT_TRUE(session->readyToFinish());
  const GuidedResult r = session->finish();
  expectCalibrationNearTruth(r, sim.imu);
  EXPECT_NE(r.summary.find("Step log aligned to sensor.csv"), std::string::npos) << r.summary;
}

TEST(GuidedSession, TurnsAreIntegratedWithTheDeviceTimeStampsNotTheNominalRate) {
  // A device at 102.4 Hz whose profile says 100 Hz (the field test of a NilsPod streamed as
  // device lines): the gyro scale must come out right, and the measured rate is reported.
  TempDir dir("device");
  auto sim = gimballab::test::realisticSimulation(10);
  sim.rate_hz = 102.4;
  auto setup = setupFor("ferraris-gimbal", dir, sim);
  setup.source = *SourceSettings::fromSpec("udp:5005");
  auto session = GuidedSession::create(setup, kClock0);
  ASSERT_TRUE(session.has_value()) << session.error().message;
  auto stream = protocols::SimulatedStream::autoOperator(session->protocol(), sim);
  ASSERT_TRUE(stream.has_value());
  io::DeviceProfile profile;  // g, deg/s, nominal 100 Hz
  ASSERT_DOUBLE_EQ(profile.rate_hz, 100.0);
  io::DeviceLineDecoder decoder(profile);
  const double g = profile.accToSi(), dps = 180.0 / 3.14159265358979323846;
  while (!session->readyToFinish() && !stream->finished()) {
    const Recording r = stream->nextSamples(50);
    std::string lines;
    char buf[256];
    for (std::size_t i = 0; i < r.n(); ++i) {
      const auto& a = r.acc_m_s2[i];
      const auto& w = r.gyr_rad_s[i];
      std::snprintf(buf, sizeof buf, "%.3f,%.6f,%.6f,%.6f,%.5f,%.5f,%.5f\n", r.t_s[i] * 1000.0, a.x() / g, a.y() / g,
                    a.z() / g, w.x() * dps, w.y() * dps, w.z() * dps);
      lines += buf;
    }
    ASSERT_TRUE(session->push(decoder.feed(lines)).has_value());
  }
  ASSERT_TRUE(session->readyToFinish());
  const GuidedResult r = session->finish();
  EXPECT_NEAR(r.measured_rate_hz, 102.4, 0.01);
  expectCalibrationNearTruth(r, sim.imu);
}

TEST(GuidedSessionSetup, MetadataRoundTripIsLocaleIndependent) {
  // A decimal comma locale, where atof / printf would read and write "204,8".
  const bool german = std::setlocale(LC_ALL, "de_DE.UTF-8") != nullptr;
  GuidedSessionSetup s;
  s.sensor_id = "NilsPodX-6F13";
  s.operator_name = "A. Operator";
  s.protocol = "ferraris-gimbal";
  s.repetitions = 3;
  s.source.kind = SourceKind::Simulator;
  s.source.speed = 12.5;
  s.simulation = gimballab::test::realisticSimulation(42);
  s.simulation.rate_hz = 102.4;
  s.calibration_path = "/cal/a.json";
  s.store_root = "/store";
  const auto meta = s.toMetadata();
  EXPECT_EQ(meta.values.at("speed"), "12.5");
  EXPECT_EQ(meta.values.at("sim_rate_hz"), "102.4");
  auto back = GuidedSessionSetup::fromMetadata(meta, "x.gimbal");
  ASSERT_TRUE(back.has_value()) << back.error().message;
  EXPECT_EQ(back->sensor_id, s.sensor_id);
  EXPECT_EQ(back->repetitions, 3);
  EXPECT_EQ(back->source.kind, SourceKind::Simulator);
  EXPECT_DOUBLE_EQ(back->source.speed, 12.5);
  EXPECT_DOUBLE_EQ(back->simulation.rate_hz, 102.4);
  EXPECT_EQ(back->simulation.seed, 42u);
  EXPECT_EQ(back->simulation.imu.toJson(), s.simulation.imu.toJson());
  EXPECT_EQ(back->calibration_path, "/cal/a.json");
  EXPECT_EQ(back->store_root, "/store");
  for (const char* spec : {"udp:5005", "udp:5005@192.168.1.20", "udp:5005@10.0.0.7:40000", "serial:/dev/pts/3", "internal",
                           "simulator-manual"}) {
    auto src = SourceSettings::fromSpec(spec);
    ASSERT_TRUE(src.has_value()) << spec;
    s.source = *src;
    auto again = GuidedSessionSetup::fromMetadata(s.toMetadata(), "x.gimbal");
    ASSERT_TRUE(again.has_value()) << spec;
    EXPECT_EQ(again->source.spec(), spec);
  }
  if (german) std::setlocale(LC_ALL, "C");
}

TEST(GuidedSessionSetup, OlderFilesStoredTheSourceAsAListIndex) {
  // What the app wrote before the setup had its own format: the index of its source list,
  // std::to_string numbers, the simulation as separate values.
  session::SessionMeta m;
  m.sensor_id = "6f13";
  m.protocol = "ferraris-gimbal";
  m.rate_hz = 204.8;
  m.values["repetitions"] = "2";
  m.values["source"] = "Simulator, automatic operator, 50x";
  m.values["source_index"] = "1";
  m.values["speed"] = "50.000000";
  m.values["sim_rate_hz"] = "204.800000";
  m.values["sim_gravity_m_s2"] = "9.810000";
  m.values["sim_seed"] = "5";
  m.values["sim_sensor_id"] = "sim0";
  m.values["sim_imu"] = gimbal::ImuErrors::typical(5).toJson().dump();
  m.values["sim_gimbal"] = gimbal::GimbalErrors::none().toJson().dump();
  auto s = GuidedSessionSetup::fromMetadata(m, "old.gimbal");
  ASSERT_TRUE(s.has_value()) << s.error().message;
  EXPECT_EQ(s->source.kind, SourceKind::Simulator);
  EXPECT_DOUBLE_EQ(s->source.speed, 50.0);
  EXPECT_EQ(s->repetitions, 2);
  EXPECT_EQ(s->simulation.seed, 5u);
  EXPECT_DOUBLE_EQ(s->simulation.rate_hz, 204.8);
  m.values["source_index"] = "4";
  EXPECT_EQ(GuidedSessionSetup::fromMetadata(m, "old.gimbal")->source.kind, SourceKind::Udp);
  m.values["source_index"] = "0";
  EXPECT_DOUBLE_EQ(GuidedSessionSetup::fromMetadata(m, "old.gimbal")->source.speed, 1.0);
  m.values.erase("source_index");
  m.values["source_kind"] = "internal";
  EXPECT_EQ(GuidedSessionSetup::fromMetadata(m, "old.gimbal")->source.kind, SourceKind::Internal);
  // A value that is not a number is named with its key.
  m.values["repetitions"] = "two";
  auto bad = GuidedSessionSetup::fromMetadata(m, "old.gimbal");
  ASSERT_FALSE(bad.has_value());
  EXPECT_EQ(bad.error().kind, ErrorKind::Format);
  EXPECT_EQ(bad.error().where.field, "repetitions");
  EXPECT_NE(bad.error().message.find("old.gimbal"), std::string::npos);
}

TEST(GuidedSession, OlderSessionFileResumesAndFinishes) {
  // A session file with the metadata of the previous format, interrupted after a third of
  // its samples, continues with the same simulated sensor.
  TempDir dir("legacy");
  const auto sim = gimballab::test::realisticSimulation(11);
  session::SessionMeta m;
  m.sensor_id = "6f13";
  m.protocol = "ferraris-gimbal";
  m.rate_hz = sim.rate_hz;
  m.values["repetitions"] = "1";
  m.values["source"] = "Simulator, automatic operator";
  m.values["source_index"] = "0";
  m.values["speed"] = "1.000000";
  m.values["sim_rate_hz"] = std::to_string(sim.rate_hz);
  m.values["sim_gravity_m_s2"] = std::to_string(sim.gravity_m_s2);
  m.values["sim_seed"] = std::to_string(sim.seed);
  m.values["sim_sensor_id"] = sim.sensor_id;
  m.values["sim_imu"] = sim.imu.toJson().dump();
  m.values["sim_gimbal"] = sim.gimbal.toJson().dump();
  const std::string path = dir.path + "/old.gimbal";
  auto stream = protocols::SimulatedStream::autoOperator(gimballab::test::loadBundledProtocol("ferraris-gimbal"), sim);
  ASSERT_TRUE(stream.has_value());
  {
    auto w = session::SessionWriter::create(path, m);
    ASSERT_TRUE(w.has_value()) << w.error().message;
    ASSERT_TRUE(w->appendSamples(stream->nextSamples(stream->totalSamples() / 3)).has_value());
  }  // not closed
  auto s = GuidedSession::resume(path, kClock0, std::nullopt);
  ASSERT_TRUE(s.has_value()) << s.error().message;
  EXPECT_EQ(s->resumedSamples(), stream->produced());
  drive(*s, *stream);
  ASSERT_TRUE(s->readyToFinish()) << s->engine()->progress().text;
  const GuidedResult r = s->finish();
  expectCalibrationNearTruth(r, sim.imu);
}

TEST(GuidedSession, InvalidSetupsAreRefusedNamingTheField) {
  TempDir dir("invalid");
  auto setup = setupFor("ferraris-gimbal", dir, {});
  setup.sensor_id = "sensor 1/2";
  auto a = GuidedSession::create(setup, kClock0);
  ASSERT_FALSE(a.has_value());
  EXPECT_EQ(a.error().kind, ErrorKind::Usage);
  EXPECT_NE(a.error().message.find("sensor 1/2"), std::string::npos);
  setup.sensor_id = "ok_1";
  setup.protocol = "no-such-protocol";
  auto b = GuidedSession::create(setup, kClock0);
  ASSERT_FALSE(b.has_value());
  EXPECT_EQ(b.error().kind, ErrorKind::Protocol);
  auto spec = SourceSettings::fromSpec("udp:99999");
  ASSERT_FALSE(spec.has_value());
  EXPECT_EQ(spec.error().kind, ErrorKind::Usage);
  EXPECT_FALSE(SourceSettings::fromSpec("serial:").has_value());
  for (const char* bad : {"udp:5005@", "udp:5005@lab-pc", "udp:5005@10.0.0.7:0", "udp:5005@10.0.0.7:x"}) {
    auto u = SourceSettings::fromSpec(bad);
    ASSERT_FALSE(u.has_value()) << bad;
    EXPECT_EQ(u.error().kind, ErrorKind::Usage);
  }
  EXPECT_EQ(SourceSettings::fromSpec("udp:5005@10.0.0.7:40000")->udp_sender_port, 40000);
  EXPECT_FALSE(SourceSettings::fromSpec("simulator:3").has_value());
  EXPECT_FALSE(SourceSettings::fromSpec("bluetooth").has_value());
  auto missing = GuidedSession::resume(dir.path + "/none.gimbal", kClock0);
  ASSERT_FALSE(missing.has_value());
  EXPECT_NE(missing.error().message.find("none.gimbal"), std::string::npos);
}

/// Every sample track of `got` equals that of `want`, bit for bit (no NaN in these).
void expectSameSamples(const Recording& got, const Recording& want) {
  ASSERT_EQ(got.n(), want.n());
  ASSERT_EQ(got.true_q_ES.size(), want.true_q_ES.size());
  for (std::size_t i = 0; i < want.n(); ++i) {
    ASSERT_EQ(got.t_s[i], want.t_s[i]) << i;
    ASSERT_EQ(got.acc_m_s2[i], want.acc_m_s2[i]) << i;
    ASSERT_EQ(got.gyr_rad_s[i], want.gyr_rad_s[i]) << i;
    if (!want.true_q_ES.empty()) {
      ASSERT_EQ(got.true_q_ES[i].coeffs(), want.true_q_ES[i].coeffs()) << i;
    }
  }
}

TEST(GuidedSession, LiveSamplesAreKeptInTheFileAndReadBackBitExact) {
  TempDir dir("readback");
  const auto sim = gimballab::test::realisticSimulation(9);
  auto session = GuidedSession::create(setupFor("ferraris-gimbal", dir, sim), kClock0);
  ASSERT_TRUE(session.has_value()) << session.error().message;
  auto stream = protocols::SimulatedStream::autoOperator(session->protocol(), sim);
  ASSERT_TRUE(stream.has_value());
  Recording delivered;  // what the source gave, as the session must give it back
  const std::size_t third = stream->totalSamples() / 3;
  bool checked = false;
  while (!session->readyToFinish() && !stream->finished()) {
    Recording r = stream->nextSamples(37);
    delivered.append(r);
    ASSERT_TRUE(session->push(r).has_value());
    if (!checked && delivered.n() >= third) {
      // Mid-session: the samples come back from the file, those still buffered included.
      checked = true;
      expectSameSamples(session->recording(), delivered);
      EXPECT_EQ(session->samplesWritten(), delivered.n());
    }
  }
  ASSERT_TRUE(checked);
  ASSERT_TRUE(session->readyToFinish()) << session->engine()->progress().text;
  ASSERT_FALSE(delivered.true_q_ES.empty());
  const GuidedResult r = session->finish();
  expectCalibrationNearTruth(r, sim.imu);
  EXPECT_NEAR(r.measured_rate_hz, 204.8, 1e-6);
  // The result page's samples: every one, as delivered, also after the file was closed.
  expectSameSamples(session->recording(), delivered);
  EXPECT_EQ(session->recording().rate_hz, r.measured_rate_hz);
  EXPECT_EQ(session->samplesWritten(), delivered.n());
}

TEST(GuidedSession, MeasuredRateIgnoresGaps) {
  Recording r;
  for (int i = 0; i < 1000; ++i) r.t_s.push_back((i < 500 ? i : i + 37) / 102.4);
  r.acc_m_s2.assign(r.t_s.size(), Eigen::Vector3d::Zero());
  r.gyr_rad_s.assign(r.t_s.size(), Eigen::Vector3d::Zero());
  EXPECT_NEAR(measuredRate_hz(r), 102.4, 1e-9);
  EXPECT_DOUBLE_EQ(measuredRate_hz(Recording{}, 7.0), 7.0);
}

}  // namespace
