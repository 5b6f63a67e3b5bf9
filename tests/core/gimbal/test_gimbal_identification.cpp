// Gimbal self-calibration on the simulator: the gimbal-identify protocol with typical gimbal and
// IMU errors (the recording corrected with the sensor's exact calibration), the parameters the
// data cannot determine, and the corrected reference of the evaluation.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <random>

#include "core/calibration/calibration_info.hpp"
#include "core/evaluation/evaluation.hpp"
#include "core/evaluation/gimbal_calibration.hpp"
#include "core/gimbal/gimbal_identification.hpp"
#include "core/protocols/protocol_simulator.hpp"

namespace {

namespace ev = gimballab::core::evaluation;
namespace gm = gimballab::core::gimbal;
namespace pr = gimballab::core::protocols;
namespace cal = gimballab::core::calibration;
using gimballab::core::Recording;
using gimballab::core::math::Quat;
using gimballab::core::math::Vec3;

pr::Protocol protocolNamed(const std::string& name) {
  auto p = pr::findProtocol(name);
  EXPECT_TRUE(p.has_value()) << (p ? "" : p.error().message);
  return p ? *p : pr::Protocol{};
}

// What a perfect calibration of the simulated sensor gives (noise, quantisation and the gyro
// bias walk remain).
cal::CalibrationInfo exactCalibration(const gm::ImuErrors& e) {
  cal::CalibrationInfo c;
  c.from_acc_unit = "m/s^2";
  c.from_gyr_unit = "deg/s";
  c.K_a = e.K_a;
  c.R_a = e.R_a;
  c.b_a = e.b_a;
  c.K_g = e.K_g;
  c.R_g = e.R_g;
  c.K_ga = e.K_ga;
  c.b_g = e.b_g;
  return c;
}

struct Identified {
  gm::GimbalErrors truth;
  gm::IdentificationData data;
  gm::GimbalIdentification estimate;
  gm::GimbalIdentification equivalent;  // the truth in the estimator's form (exact data)
};

Identified identifySimulated(uint64_t seed, bool typicalImu) {
  const pr::Protocol p = protocolNamed("gimbal-identify");
  gm::SimulationParams sp;
  sp.seed = seed;
  sp.gimbal = gm::GimbalErrors::typical(seed);
  sp.imu = typicalImu ? gm::ImuErrors::typical(seed) : gm::ImuErrors::none();
  const pr::ProtocolSimulation sim = pr::simulateProtocol(p, sp);
  Recording rec = sim.recording;
  if (typicalImu) {
    auto c = cal::applyCalibration(rec, exactCalibration(sp.imu));
    EXPECT_TRUE(c.has_value()) << (c ? "" : c.error().message);
    rec = *c;
  }
  Identified out;
  out.truth = sp.gimbal;
  auto d = ev::gimbalObservations(rec, p, "sim");
  EXPECT_TRUE(d.has_value()) << (d ? "" : d.error().message);
  out.data = *d;
  auto est = gm::identifyGimbal(out.data);
  EXPECT_TRUE(est.has_value()) << (est ? "" : est.error().message);
  out.estimate = *est;
  auto eq = gm::identifyGimbal(gm::predictObservations(out.truth, out.data));
  EXPECT_TRUE(eq.has_value());
  out.equivalent = *eq;
  return out;
}

double value(const gm::GimbalErrors& e, const std::string& key) { return e.toJson().at(key).get<double>(); }

const std::vector<std::string> kNotIdentifiable = {"outer_tilt_z_deg",  "bearing_zero_deg",
                                                   "outer_zero_deg",    "inner_zero_deg",
                                                   "bearing_wobble_deg", "bearing_wobble_phase_deg"};

TEST(GimbalIdentification, ProtocolGivesAHoldPerStaticStepAndAnAxisPerTurn) {
  const pr::Protocol p = protocolNamed("gimbal-identify");
  EXPECT_EQ(p.method, "gimbal-identify");
  gm::SimulationParams sp;
  const pr::ProtocolSimulation sim = pr::simulateProtocol(p, sp);
  auto d = ev::gimbalObservations(sim.recording, p, "ideal");
  ASSERT_TRUE(d.has_value()) << d.error().message;
  std::size_t turns = 0;
  for (const auto& s : p.steps) turns += s.kind == pr::StepKind::Rotation;
  EXPECT_EQ(d->gravity.size(), p.staticSteps().size());
  EXPECT_EQ(d->axes.size(), turns);
  // Ideal gimbal and sensor: the measured directions are the ideal chain's (up to the tail of
  // the frame's swing after each turn, which the holds still contain: below 0.01 deg).
  const gm::GimbalModel ideal;
  for (const auto& g : d->gravity)
    EXPECT_LT(gimballab::core::math::angleBetween_deg(g.up_S, ideal.q_ES(g.dials).conjugate() * Vec3::UnitZ()), 0.01) << g.where;
  for (const auto& a : d->axes) {
    const auto ax = ideal.axes(a.dials);
    const Vec3 e = a.joint == gm::Joint::Bearing ? ax.bearing_E : a.joint == gm::Joint::Outer ? ax.outer_E : ax.inner_E;
    EXPECT_LT(gimballab::core::math::angleBetween_deg(a.axis_S, ideal.q_ES(a.dials).conjugate() * e), 0.01) << a.where;
  }
  auto est = gm::identifyGimbal(*d);
  ASSERT_TRUE(est.has_value());
  for (const auto& key : est->estimated) EXPECT_NEAR(value(est->errors, key), 0.0, 0.01) << key;
}

TEST(GimbalIdentification, NamesTheParametersTheDataCannotDetermine) {
  const Identified r = identifySimulated(3, false);
  // Heading, the three dial zeros, the outer axis's turn about the vertical and the two wobble
  // components: 6 directions of the 14 parameters leave every sensor-frame reading unchanged.
  EXPECT_EQ(r.estimate.null_dimension, 6);
  std::vector<std::string> got = r.estimate.not_identifiable, want = kNotIdentifiable;
  std::sort(got.begin(), got.end());
  std::sort(want.begin(), want.end());
  EXPECT_EQ(got, want);
  EXPECT_EQ(r.estimate.estimated.size(), 8u);
  const nlohmann::json j = r.estimate.toJson();
  for (const auto& key : gm::gimbalErrorKeys()) {
    ASSERT_TRUE(j.at("gimbal_errors").contains(key)) << key;
    const bool fixed = std::find(want.begin(), want.end(), key) != want.end();
    EXPECT_EQ(j.at("gimbal_errors_std").at(key).is_null(), fixed) << key;
  }
}

TEST(GimbalIdentification, TypicalGimbalAndImuWithinTwentiethOfADegree) {
  for (uint64_t seed : {1u, 7u}) {
    const Identified r = identifySimulated(seed, true);
    ASSERT_EQ(r.estimate.estimated.size(), 8u);
    EXPECT_TRUE(r.estimate.converged);
    for (const auto& key : r.estimate.estimated) {
      const double est = value(r.estimate.errors, key), truth = value(r.equivalent.errors, key);
      const double sd = r.estimate.std_deg.at(key);
      EXPECT_NEAR(est, truth, 0.05) << "seed " << seed << " " << key;
      EXPECT_GT(sd, 0.0) << key;
      EXPECT_LT(sd, 0.05) << key;
      EXPECT_LT(std::abs(est - truth), 5.0 * sd + 1e-3) << "seed " << seed << " " << key << " std " << sd;
    }
    std::cout << "seed " << seed << ": key, truth, equivalent truth, estimate, std, error (deg)\n";
    for (const auto& key : gm::gimbalErrorKeys()) {
      const auto it = r.estimate.std_deg.find(key);
      std::cout << "  " << key << " " << value(r.truth, key) << " " << value(r.equivalent.errors, key) << " "
                << value(r.estimate.errors, key) << " " << (it == r.estimate.std_deg.end() ? -1.0 : it->second) << " "
                << value(r.estimate.errors, key) - value(r.equivalent.errors, key) << "\n";
    }
    std::cout << "  sigma0 " << r.estimate.sigma0 << " rms gravity " << r.estimate.rms_gravity_deg << " rms axes "
              << r.estimate.rms_axes_deg << " deg, " << r.estimate.iterations << " iterations\n";
  }
}

TEST(GimbalIdentification, EquivalentModelMakesTheSameSensorOrientations) {
  const Identified r = identifySimulated(5, true);
  const gm::GimbalModel truth(r.truth), est(r.estimate.errors);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> dial(0.0, 360.0);
  double worstUp = 0.0, worstRel = 0.0;
  for (int i = 0; i < 200; ++i) {
    const gm::DialAngles a{dial(rng), dial(rng), dial(rng)}, b{dial(rng), dial(rng), dial(rng)};
    // Gravity in the sensor frame, and the rotation between two settings in the sensor frame.
    worstUp = std::max(worstUp, gimballab::core::math::angleBetween_deg(
                                    truth.q_ES(a).conjugate() * Vec3::UnitZ(), est.q_ES(a).conjugate() * Vec3::UnitZ()));
    const Quat relT = truth.q_ES(a).conjugate() * truth.q_ES(b), relE = est.q_ES(a).conjugate() * est.q_ES(b);
    worstRel = std::max(worstRel, gimballab::core::math::geodesicAngle(relT, relE) * gimballab::core::math::kDegPerRad);
  }
  EXPECT_LT(worstUp, 0.05);
  EXPECT_LT(worstRel, 0.1);
  // The nominal chain is far off in comparison.
  const gm::GimbalModel ideal;
  double nominalUp = 0.0;
  for (int i = 0; i < 50; ++i) {
    const gm::DialAngles a{dial(rng), dial(rng), dial(rng)};
    nominalUp = std::max(nominalUp, gimballab::core::math::angleBetween_deg(
                                        truth.q_ES(a).conjugate() * Vec3::UnitZ(), ideal.q_ES(a).conjugate() * Vec3::UnitZ()));
  }
  EXPECT_GT(nominalUp, 5.0 * worstUp);
}

struct Rmse {
  double axis = 0.0;   // about the protocol's axis (pitch or roll)
  double angle = 0.0;  // geodesic angle of the error rotation
};

Rmse madgwickRmse(const pr::Protocol& p, const Recording& rec, const std::optional<gm::GimbalErrors>& g) {
  ev::EvaluationOptions o;
  o.filters = {{"madgwick", {}}};
  o.threads = 1;
  o.gimbal = g;
  ev::EvaluationInput in;
  in.recording = rec;
  in.sensor = "sim";
  auto r = ev::evaluate({in}, p, o);
  EXPECT_TRUE(r.has_value()) << (r ? "" : r.error().message);
  if (!r || r->table.empty()) return {};
  const auto& row = r->table.front();
  return {p.axis == "roll" ? row.roll.rmse_mean_deg : row.pitch.rmse_mean_deg, row.angle.rmse_mean_deg};
}

TEST(GimbalIdentification, CorrectedReferenceCutsMadgwickErrorFiveFold) {
  const Identified r = identifySimulated(2, true);
  for (const char* name : {"steps18-pitch", "steps18-roll", "defined-steps-pitch", "defined-steps-roll"}) {
    const pr::Protocol p = protocolNamed(name);
    gm::SimulationParams sp;
    sp.seed = 2;
    sp.gimbal = r.truth;  // the same gimbal, an ideal sensor
    const pr::ProtocolSimulation sim = pr::simulateProtocol(p, sp);
    const Rmse nominal = madgwickRmse(p, sim.recording, std::nullopt);
    const Rmse corrected = madgwickRmse(p, sim.recording, r.estimate.errors);
    const Rmse exact = madgwickRmse(p, sim.recording, r.truth);
    std::cout << name << ": Madgwick RMSE (" << p.axis << ", angle) nominal " << nominal.axis << ", " << nominal.angle
              << "; corrected " << corrected.axis << ", " << corrected.angle << "; true gimbal " << exact.axis << ", "
              << exact.angle << " deg\n";
    EXPECT_GT(nominal.angle, 5.0 * corrected.angle) << name;
    EXPECT_NEAR(corrected.angle, exact.angle, 0.02) << name;
  }
}

TEST(GimbalIdentification, WrongRecordingAndUncalibratedDataAreNamed) {
  const pr::Protocol p = protocolNamed("gimbal-identify");
  const pr::Protocol other = protocolNamed("steps18-pitch");
  gm::SimulationParams sp;
  const pr::ProtocolSimulation sim = pr::simulateProtocol(other, sp);
  auto d = ev::gimbalObservations(sim.recording, p, "steps.csv");
  ASSERT_FALSE(d.has_value());
  EXPECT_EQ(d.error().kind, gimballab::core::ErrorKind::Sections);
  EXPECT_NE(d.error().message.find("steps.csv"), std::string::npos);
  Recording raw = sim.recording;
  raw.units.acc = "a.u.";
  auto u = ev::gimbalObservations(raw, p, "raw.csv");
  ASSERT_FALSE(u.has_value());
  EXPECT_EQ(u.error().kind, gimballab::core::ErrorKind::Units);
  EXPECT_FALSE(gm::identifyGimbal({}).has_value());
}

TEST(GimbalIdentification, GimbalFileTakesTheCalOutputOrBareErrors) {
  gm::GimbalErrors e;
  e.mount_roll_deg = 0.25;
  auto a = gm::gimbalErrorsFromFileJson({{"gimbal_errors", e.toJson()}, {"not_identifiable", nlohmann::json::array()}}, "g.json");
  ASSERT_TRUE(a.has_value());
  EXPECT_DOUBLE_EQ(a->mount_roll_deg, 0.25);
  auto b = gm::gimbalErrorsFromFileJson(e.toJson(), "g.json");
  ASSERT_TRUE(b.has_value());
  EXPECT_DOUBLE_EQ(b->mount_roll_deg, 0.25);
  auto c = gm::gimbalErrorsFromFileJson({{"gimbal_errors", {{"mount_roll", 1.0}}}}, "g.json");
  ASSERT_FALSE(c.has_value());
  EXPECT_NE(c.error().message.find("mount_roll"), std::string::npos);
  EXPECT_FALSE(gm::readGimbalFile("/nonexistent/g.json").has_value());
}

}  // namespace
