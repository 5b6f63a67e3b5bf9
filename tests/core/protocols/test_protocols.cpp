#include <gtest/gtest.h>

#include <map>

#include "core/protocols/protocol_simulator.hpp"
#include "test_paths.hpp"

using namespace gimballab::core;
using namespace gimballab::core::protocols;
using math::Vec3;

namespace {
Protocol load(const std::string& name) {
  auto p = loadProtocolFile(gimballab::test::resources("protocols/" + name + ".json"));
  EXPECT_TRUE(p.has_value()) << (p ? "" : p.error().message);
  return p ? *p : Protocol{};
}
}  // namespace

TEST(Protocols, EveryBundledProtocolLoads) {
  const char* names[] = {"ferraris-gimbal", "ferraris-cube", "ferraris-turntable", "steps18-pitch", "steps18-roll",
                         "defined-steps-pitch", "defined-steps-roll", "construction-check-z", "construction-check-y"};
  for (const char* n : names) {
    const Protocol p = load(n);
    EXPECT_EQ(p.name, n);
    EXPECT_FALSE(p.steps.empty());
    for (const auto& s : p.steps) {
      // Derived orientations come from the model.
      EXPECT_LT(math::geodesicAngle(s.expected_q_ES, gimbal::GimbalModel::idealQ_ES(s.dials)), 1e-12) << n << " " << s.id;
      EXPECT_FALSE(s.instruction.empty());
    }
  }
}

TEST(Protocols, FerrarisGimbalDerivedFacts) {
  const Protocol p = load("ferraris-gimbal");
  const std::map<std::string, std::string> up{{"x_p", "+X"}, {"x_a", "-X"}, {"y_p", "+Y"},
                                              {"y_a", "-Y"}, {"z_p", "+Z"}, {"z_a", "-Z"}};
  for (const auto& [id, axis] : up) EXPECT_EQ(p.step(id)->up_axis, axis) << id;
  // Rotations: about Z_S, X_S, Y_S, each -360 deg right-handed (clockwise about the up axis).
  const std::map<std::string, Vec3> rotAxis{{"z_rot", Vec3::UnitZ()}, {"x_rot", Vec3::UnitX()}, {"y_rot", Vec3::UnitY()}};
  for (const auto& [id, axis] : rotAxis) {
    const ProtocolStep* s = p.step(id);
    ASSERT_NE(s, nullptr);
    EXPECT_NEAR((s->rotation_axis_S - axis).norm(), 0.0, 1e-12) << id;
    EXPECT_EQ(s->rotation_angle_deg, -360.0);
  }
  EXPECT_EQ(p.expected_angle_deg, -360.0);
}

TEST(Protocols, Steps18HasTwentyOneStaticPositions) {
  for (const char* n : {"steps18-pitch", "steps18-roll"}) {
    const Protocol p = load(n);
    const auto st = p.staticSteps();
    ASSERT_EQ(st.size(), 21u);
    EXPECT_EQ(p.steps[st.back()].dials.outer_deg, 360.0);
    for (std::size_t k = 1; k < st.size(); ++k) {
      const auto rel = p.steps[st[k - 1]].expected_q_ES.conjugate() * p.steps[st[k]].expected_q_ES;
      const Vec3 v = math::quatLog(rel);
      EXPECT_NEAR(v.norm() * math::kDegPerRad, 18.0, 1e-9);
      const int axis = std::string(n) == "steps18-pitch" ? 1 : 0;  // Y_S or X_S
      EXPECT_NEAR(std::abs(v.normalized()(axis)), 1.0, 1e-9) << n;
    }
  }
}

TEST(Protocols, DefinedStepsSequence) {
  const Protocol p = load("defined-steps-pitch");
  std::vector<double> outer;
  for (auto i : p.staticSteps()) outer.push_back(p.steps[i].dials.outer_deg);
  EXPECT_EQ(outer, (std::vector<double>{0, 18, 0, 54, 0, 90, 0, 180, 0, 270, 0, 360, 0}));
  EXPECT_EQ(p.static_margin_samples, 1000);
}

TEST(Protocols, MalformedFilesGiveClearErrors) {
  struct Case {
    const char* json;
    const char* expect;
  };
  const Case cases[] = {
      {"{", "not valid JSON"},
      {R"({"name":"a","purpose":"evaluation","method":"x"})", "'steps'"},
      {R"({"name":"a","purpose":"fun","method":"x","steps":[]})", "purpose"},
      {R"({"name":"a","purpose":"evaluation","method":"x","steps":[{"id":"s","kind":"static","instruction":"i"}]})", "hold_s"},
      {R"({"name":"a","purpose":"evaluation","method":"x","steps":[{"id":"s","kind":"spin","instruction":"i"}]})", "kind"},
      {R"({"name":"a","purpose":"evaluation","method":"x","steps":[{"id":"s","kind":"rotation","joint":"elbow","angle_deg":3,"duration_s":1,"instruction":"i"}]})", "elbow"},
      {R"({"name":"a","purpose":"evaluation","method":"x","steps":[{"id":"s","kind":"static","hold_s":1,"dials":{"outerr":3},"instruction":"i"}]})", "outerr"},
      {R"({"name":"a","purpose":"calibration","method":"ferraris","steps":[{"id":"s","kind":"static","hold_s":1,"section":"x_p","instruction":"i"}]})", "x_a"},
      {R"({"name":"a","version":7,"purpose":"evaluation","method":"x","steps":[]})", "newer"},
  };
  for (const auto& c : cases) {
    auto p = parseProtocol(c.json, "my.json");
    ASSERT_FALSE(p.has_value()) << c.json;
    EXPECT_NE(p.error().message.find("my.json"), std::string::npos) << p.error().message;
    EXPECT_NE(p.error().message.find(c.expect), std::string::npos) << p.error().message;
  }
}

TEST(ProtocolSimulator, FerrarisStaticSectionsReadGravityOnTheTableAxes) {
  const Protocol p = load("ferraris-gimbal");
  gimbal::SimulationParams params;
  const ProtocolSimulation sim = simulateProtocol(p, params);
  const auto& rec = sim.recording;
  const std::map<std::string, Vec3> up{{"x_p", Vec3::UnitX()}, {"x_a", -Vec3::UnitX()}, {"y_p", Vec3::UnitY()},
                                       {"y_a", -Vec3::UnitY()}, {"z_p", Vec3::UnitZ()}, {"z_a", -Vec3::UnitZ()}};
  const auto sections = sim.imucalSections();
  for (const auto& [label, axis] : up) {
    const std::size_t b = sections.at(label).at("start"), e = sections.at(label).at("end");
    ASSERT_GT(e, b + 4 * 204);  // the 5 s minimum hold less 1 s of settling
    Eigen::Vector3d m = Eigen::Vector3d::Zero();
    for (std::size_t k = b; k < e; ++k) m += rec.acc_m_s2[k];
    m /= static_cast<double>(e - b);
    // The swing after each move leaves a mean tilt of a few thousandths of a degree.
    EXPECT_NEAR((m - axis * math::kGravity_m_s2).norm(), 0.0, 3e-3) << label;
  }
  // Each rotation section integrates to -360 deg about its axis.
  const std::map<std::string, int> rotAxis{{"x_rot", 0}, {"y_rot", 1}, {"z_rot", 2}};
  for (const auto& [label, axis] : rotAxis) {
    const std::size_t b = sections.at(label).at("start"), e = sections.at(label).at("end");
    double s = 0;
    for (std::size_t k = b; k < e; ++k) s += rec.gyr_rad_s[k](axis);
    // Residual swing of the frame from the move before the turn adds up to ~0.02 deg.
    EXPECT_NEAR(s / params.rate_hz * math::kDegPerRad, -360.0, 0.02) << label;
  }
}

TEST(ProtocolSimulator, TimingIsOperatorLikeAndDeterministic) {
  const Protocol p = load("steps18-pitch");
  gimbal::SimulationParams params;
  params.seed = 4;
  const auto a = simulateProtocol(p, params);
  const auto b = simulateProtocol(p, params);
  EXPECT_EQ(a.recording.n(), b.recording.n());
  ASSERT_EQ(a.spans.size(), p.steps.size());
  for (const auto& s : a.spans) {
    const double len = s.t1_s - s.t0_s;
    if (s.kind == StepKind::Static) {
      EXPECT_GE(len, 10.0 + 0.5 - 1e-9);
      EXPECT_LE(len, 10.0 + 2.0 + 1e-9);
    } else {
      EXPECT_NEAR(len, 2.0, 2.0 * 0.15 + 1e-9);
    }
  }
  params.seed = 5;
  EXPECT_NE(simulateProtocol(p, params).recording.n(), a.recording.n());
  // Ground truth matches the protocol's expected orientation in the middle of each hold.
  for (const auto& s : a.spans) {
    if (s.kind != StepKind::Static) continue;
    const auto& q = a.recording.true_q_ES[(s.start + s.end) / 2];
    EXPECT_LT(math::geodesicAngle(q, p.steps[s.step].expected_q_ES) * math::kDegPerRad, 1e-3) << s.id;
  }
}
