#include <gtest/gtest.h>

#include <cmath>

#include "annotated_csv.hpp"
#include "core/calibration/ferraris_calibration.hpp"
#include "core/math/rotation.hpp"
#include "test_paths.hpp"

using namespace gimballab::core;
using namespace gimballab::core::calibration;

namespace {

double relDev(double a, double b) {
  if (a == b) return 0.0;
  return std::abs(a - b) / std::max(std::abs(b), 1e-300);
}

template <class M>
double maxRelDev(const M& a, const M& b) {
  double m = 0.0;
  for (Eigen::Index i = 0; i < a.size(); ++i) m = std::max(m, relDev(a.data()[i], b.data()[i]));
  return m;
}

double maxRelDev(const CalibrationInfo& a, const CalibrationInfo& b) {
  return std::max({maxRelDev(a.K_a, b.K_a), maxRelDev(a.R_a, b.R_a), maxRelDev(a.b_a, b.b_a),
                   maxRelDev(a.K_g, b.K_g), maxRelDev(a.R_g, b.R_g), maxRelDev(a.K_ga, b.K_ga),
                   maxRelDev(a.b_g, b.b_g)});
}

bool hasWarning(const FerrarisResult& r, const std::string& part) {
  for (const auto& w : r.warnings)
    if (w.find(part) != std::string::npos) return true;
  return false;
}

/// An ideal noise-free Ferraris session with known parameters, SI units (gyr rad/s).
/// Static sections: gravity along +-axis; rotations: constant rate about the axis, total
/// `turn_deg`, with gravity along that axis (the axis points up).
struct Synthetic {
  Recording rec;
  FerrarisSections sections;
  CalibrationInfo truth;
};

Synthetic makeSynthetic(double turn_deg = -360.0, double rate_hz = 100.0, double g = 9.81) {
  Synthetic s;
  CalibrationInfo& c = s.truth;
  c.K_a = Eigen::Vector3d(1.012, 0.994, 1.003).asDiagonal();
  c.R_a << 1.0, 0.004, -0.011, -0.008, 1.0, 0.006, 0.013, -0.002, 1.0;
  c.R_a.rowwise().normalize();
  c.b_a << 0.31, -0.12, 0.45;
  c.K_g = Eigen::Vector3d(0.981, 1.022, 1.008).asDiagonal();
  c.R_g << 1.0, -0.007, 0.003, 0.009, 1.0, -0.012, -0.004, 0.015, 1.0;
  c.R_g.rowwise().normalize();
  c.K_ga << 5e-4, -2e-4, 1e-4, 3e-4, -6e-4, 2e-4, -1e-4, 4e-4, 5e-4;
  c.b_g << 0.42, -0.33, 0.18;
  Recording& r = s.rec;
  r.rate_hz = rate_hz;
  r.units = {"m/s^2", "rad/s"};
  const auto push = [&](const Eigen::Vector3d& acc_true, const Eigen::Vector3d& gyr_true_dps) {
    r.t_s.push_back(static_cast<double>(r.n()) / rate_hz);
    r.acc_m_s2.push_back(c.K_a * c.R_a * acc_true + c.b_a);
    r.gyr_rad_s.push_back((c.K_g * c.R_g * gyr_true_dps + c.K_ga * acc_true + c.b_g) *
                          math::kRadPerDeg);
  };
  // Equal lengths within each +-pair: imucal's b_g is the length-weighted mean over the six
  // static sections, which contains K_ga times the mean gravity, zero only for balanced pairs.
  for (std::size_t p = 0; p < 6; ++p) {
    const std::size_t start = r.n();
    const double sign = p % 2 == 0 ? 1.0 : -1.0;
    for (int i = 0; i < 300 + 17 * static_cast<int>(p / 2); ++i)
      push(sign * g * Eigen::Vector3d::Unit(static_cast<Eigen::Index>(p / 2)),
           Eigen::Vector3d::Zero());
    s.sections.set(kFerrarisLabels[p], {start, r.n()});
  }
  for (std::size_t a = 0; a < 3; ++a) {
    const std::size_t start = r.n();
    const int n = 400 + 31 * static_cast<int>(a);
    const Eigen::Vector3d axis = Eigen::Vector3d::Unit(static_cast<Eigen::Index>(a));
    for (int i = 0; i < n; ++i) push(g * axis, axis * (turn_deg * rate_hz / n));
    s.sections.set(kFerrarisLabels[6 + a], {start, r.n()});
  }
  return s;
}

}  // namespace

TEST(Ferraris, ReproducesImucalExampleCalibration) {
  GIMBALLAB_SKIP_WITHOUT_TEST_DATA("imucal/annotated_session.csv", "imucal/example_cal.json");
  const auto session = gimballab::test::readAnnotatedSession(
      gimballab::test::testData("imucal/annotated_session.csv"));
  ASSERT_TRUE(session.ok);
  ASSERT_EQ(session.rec.n(), 9414u);
  const auto expected = readCalibrationFile(gimballab::test::testData("imucal/example_cal.json"));
  ASSERT_TRUE(expected.has_value()) << expected.error().message;

  FerrarisParams params;
  params.rate_hz = 204.8;
  const auto r = computeFerraris(session.rec, session.sections, params);
  ASSERT_TRUE(r.has_value()) << r.error().message;
  const double dev = maxRelDev(r->info, expected->info);
  EXPECT_LT(dev, 1e-9) << "max relative deviation " << dev;
  RecordProperty("max_relative_deviation", std::to_string(dev));
  std::cout << "[ imucal example ] max relative deviation " << dev << "\n";
  EXPECT_EQ(r->info.from_acc_unit, "a.u.");
  EXPECT_EQ(r->info.from_gyr_unit, "a.u.");
  EXPECT_EQ(r->info.acc_unit, "m/s^2");
  EXPECT_EQ(r->info.gyr_unit, "deg/s");

  // That recording turned the other way round: R_g diagonal near -1, all three sections flagged.
  EXPECT_TRUE(r->quality.reversed_rotation);
  EXPECT_TRUE(hasWarning(*r, "reversed rotation"));
  for (const auto& rot : r->quality.rotations) {
    EXPECT_FALSE(rot.sense_matches) << rot.label;
    EXPECT_TRUE(hasWarning(*r, "section " + rot.label + ": turned the other way"));
    // After calibration every rotation integrates to the expected angle about its axis.
    EXPECT_NEAR(rot.angle_cal_deg, -360.0, 1e-6);
    EXPECT_GT(rot.axis_dominance, 0.99);
  }
  // Quiet static sections: no motion warning, calibrated |acc| close to g.
  for (const auto& st : r->quality.statics) {
    EXPECT_FALSE(st.motion) << st.label;
    EXPECT_NEAR(st.acc_cal_norm_m_s2, 9.81, 0.05) << st.label;
    EXPECT_LT(st.position_tilt_deg, 5.0) << st.label;
  }
  EXPECT_LT(std::abs(r->quality.R_a_non_orthogonality_deg.xy), 2.0);
}

TEST(Ferraris, RecoversKnownParametersOfIdealSession) {
  const Synthetic s = makeSynthetic();
  const auto r = computeFerraris(s.rec, s.sections);
  ASSERT_TRUE(r.has_value()) << r.error().message;
  EXPECT_EQ(r->info.from_acc_unit, "m/s^2");
  EXPECT_EQ(r->info.from_gyr_unit, "deg/s");  // rad/s recordings enter as deg/s
  EXPECT_LT((r->info.K_a - s.truth.K_a).norm(), 1e-12);
  EXPECT_LT((r->info.R_a - s.truth.R_a).norm(), 1e-12);
  EXPECT_LT((r->info.b_a - s.truth.b_a).norm(), 1e-12);
  EXPECT_LT((r->info.K_ga - s.truth.K_ga).norm(), 1e-12);
  EXPECT_LT((r->info.b_g - s.truth.b_g).norm(), 1e-12);
  EXPECT_LT((r->info.K_g - s.truth.K_g).norm(), 1e-10);
  EXPECT_LT((r->info.R_g - s.truth.R_g).norm(), 1e-10);
  EXPECT_TRUE(r->warnings.empty()) << r->warnings.front();
  EXPECT_FALSE(r->quality.reversed_rotation);
  for (const auto& st : r->quality.statics) EXPECT_NEAR(st.acc_cal_norm_m_s2, 9.81, 1e-9);
  for (const auto& rot : r->quality.rotations) {
    ASSERT_TRUE(rot.angle_raw_deg.has_value());
    EXPECT_NEAR(rot.angle_cal_deg, -360.0, 1e-9);
    EXPECT_TRUE(rot.sense_matches);
  }
  EXPECT_GT(r->quality.confidence, 0.5);
}

TEST(Ferraris, TurntableDefaultsToTwoTurnsAndGravityIsConfigurable) {
  const Synthetic s = makeSynthetic(-720.0, 100.0, 9.80665);
  FerrarisParams p;
  p.cal_type = CalType::Turntable;
  p.gravity_m_s2 = 9.80665;
  const auto r = computeFerraris(s.rec, s.sections, p);
  ASSERT_TRUE(r.has_value()) << r.error().message;
  EXPECT_EQ(r->expected_angle_deg, -720.0);
  EXPECT_EQ(r->info.cal_type, CalType::Turntable);
  EXPECT_LT((r->info.K_g - s.truth.K_g).norm(), 1e-10);
  EXPECT_LT((r->info.K_a - s.truth.K_a).norm(), 1e-12);
  // With the wrong gravity the acc scale is off by the gravity ratio.
  p.gravity_m_s2 = 9.81;
  const auto wrong = computeFerraris(s.rec, s.sections, p);
  ASSERT_TRUE(wrong.has_value());
  EXPECT_NEAR(wrong->info.K_a(0, 0) / s.truth.K_a(0, 0), 9.80665 / 9.81, 1e-12);
}

TEST(Ferraris, WarnsAboutWrongSamplingRate) {
  // A file without time stamps declared at 50 Hz whose sensor sampled at 100 Hz: its time
  // comes from the wrong rate, so the turns integrate to 720 deg.
  Synthetic s = makeSynthetic(-360.0, 100.0);
  s.rec.rate_hz = 50.0;
  for (std::size_t i = 0; i < s.rec.n(); ++i) s.rec.t_s[i] = static_cast<double>(i) / 50.0;
  const auto r = computeFerraris(s.rec, s.sections, {});
  ASSERT_TRUE(r.has_value());
  EXPECT_TRUE(hasWarning(*r, "section x_rot: integrates to 7"));
  EXPECT_TRUE(hasWarning(*r, "wrong sampling rate"));
  EXPECT_NEAR(*r->quality.rotations[1].angle_raw_deg,
              -720.0 * s.truth.K_g(1, 1) * s.truth.R_g(1, 1), 1e-6);
}

TEST(Ferraris, TimeStampsWinOverAGivenRate) {
  // The same 100 Hz recording with its time stamps and a rate of 50 Hz given: the turns are
  // integrated over the stamps (docs/ALGORITHMS.md, "Time stamps") and come out right.
  const Synthetic s = makeSynthetic(-360.0, 100.0);
  FerrarisParams p;
  p.rate_hz = 50.0;
  const auto r = computeFerraris(s.rec, s.sections, p);
  ASSERT_TRUE(r.has_value());
  EXPECT_FALSE(hasWarning(*r, "wrong sampling rate"));
  EXPECT_NEAR(*r->quality.rotations[1].angle_raw_deg, -360.0 * s.truth.K_g(1, 1) * s.truth.R_g(1, 1), 1e-6);
  EXPECT_LT((r->info.K_g - s.truth.K_g).norm(), 1e-9);
}

TEST(Ferraris, WarnsAboutOppositeSenseAndMotionAtRest) {
  Synthetic s = makeSynthetic(+360.0);
  // shake y_a: add a large gyro oscillation in its middle
  const SampleRange ya = *s.sections.get("y_a");
  for (std::size_t i = ya.start + 50; i < ya.start + 150; ++i)
    s.rec.gyr_rad_s[i] += Eigen::Vector3d(0.3, -0.2, 0.1) * std::sin(0.3 * static_cast<double>(i));
  const auto r = computeFerraris(s.rec, s.sections);
  ASSERT_TRUE(r.has_value());
  EXPECT_TRUE(r->quality.reversed_rotation);
  EXPECT_TRUE(hasWarning(*r, "section z_rot: turned the other way"));
  EXPECT_TRUE(hasWarning(*r, "section y_a (samples"));
  EXPECT_TRUE(r->quality.statics[3].motion);
  EXPECT_FALSE(r->quality.statics[2].motion);
  EXPECT_LT(r->quality.statics[3].confidence, r->quality.statics[2].confidence);
  // Declaring the real sense removes the reversal.
  FerrarisParams p;
  p.expected_angle_deg = 360.0;
  const auto fixed = computeFerraris(s.rec, s.sections, p);
  ASSERT_TRUE(fixed.has_value());
  EXPECT_FALSE(fixed->quality.reversed_rotation);
}

TEST(Ferraris, MissingOrBadSectionsAreNamed) {
  Synthetic s = makeSynthetic();
  FerrarisSections sec = s.sections;
  sec.ranges[1].reset();
  auto r = computeFerraris(s.rec, sec);
  ASSERT_FALSE(r.has_value());
  EXPECT_NE(r.error().message.find("section x_a is missing"), std::string::npos);

  sec = s.sections;
  sec.set("z_rot", {10, s.rec.n() + 5});
  r = computeFerraris(s.rec, sec);
  ASSERT_FALSE(r.has_value());
  EXPECT_NE(r.error().message.find("z_rot"), std::string::npos);

  Recording norate = s.rec;
  norate.rate_hz = 0.0;
  r = computeFerraris(norate, s.sections);
  ASSERT_FALSE(r.has_value());
  EXPECT_NE(r.error().message.find("sampling rate"), std::string::npos);

  FerrarisParams p;
  p.expected_angle_deg = 0.0;
  EXPECT_FALSE(computeFerraris(s.rec, s.sections, p).has_value());

  // Non-finite samples (gyro not enabled in a NilsPod file: NaN) are named, never propagated.
  Recording nan = s.rec;
  nan.gyr_rad_s[s.sections.get("z_rot")->start + 3].x() = std::numeric_limits<double>::quiet_NaN();
  r = computeFerraris(nan, s.sections);
  ASSERT_FALSE(r.has_value());
  EXPECT_NE(r.error().message.find("section z_rot: sample"), std::string::npos)
      << r.error().message;

  // Identical static sections: degenerate, clear error rather than NaN.
  Recording flat = s.rec;
  for (auto& a : flat.acc_m_s2) a = Eigen::Vector3d(0.0, 0.0, 9.81);
  r = computeFerraris(flat, s.sections);
  ASSERT_FALSE(r.has_value());
  EXPECT_NE(r.error().message.find("accelerometer scale is zero"), std::string::npos);
}

TEST(FerrarisSections, JsonFormsAndValidation) {
  const auto j = nlohmann::json::parse(
      R"({"x_p": {"start": 0, "end": 10}, "x_rot": {"start": 20, "end": 40}})");
  auto s = sectionsFromJson(j, "s.json");
  ASSERT_TRUE(s.has_value()) << s.error().message;
  EXPECT_EQ(s->get("x_p"), (SampleRange{0, 10}));
  EXPECT_EQ(s->get("x_rot")->size(), 20u);
  EXPECT_EQ(s->missing().size(), 7u);
  EXPECT_EQ(sectionsToJson(*s).dump(),
            R"({"x_p":{"start":0,"end":10},"x_rot":{"start":20,"end":40}})");

  // pandas column-major form of imucal's section list
  const auto pj =
      nlohmann::json::parse(R"({"start": {"x_p": 5, "y_a": 100}, "end": {"x_p": 50, "y_a": 180}})");
  s = sectionsFromJson(pj, "list.json");
  ASSERT_TRUE(s.has_value()) << s.error().message;
  EXPECT_EQ(s->get("y_a"), (SampleRange{100, 180}));

  auto bad =
      sectionsFromJson(nlohmann::json::parse(R"({"x_up": {"start": 0, "end": 1}})"), "s.json");
  ASSERT_FALSE(bad.has_value());
  EXPECT_NE(bad.error().message.find("x_up"), std::string::npos);
  bad = sectionsFromJson(nlohmann::json::parse(R"({"x_p": {"start": 10, "end": 10}})"), "s.json");
  ASSERT_FALSE(bad.has_value());
  bad = sectionsFromJson(nlohmann::json::parse(R"({"x_p": {"start": -1, "end": 10}})"), "s.json");
  ASSERT_FALSE(bad.has_value());

  Recording rec;
  for (std::size_t i = 0; i < s->ranges.size(); ++i)
    if (s->ranges[i])
      rec.sections.push_back({std::string(kFerrarisLabels[i]), s->ranges[i]->start, s->ranges[i]->end});
  const auto fromRec = sectionsFromRecording(rec);
  ASSERT_TRUE(fromRec.has_value()) << fromRec.error().message;
  ASSERT_TRUE(fromRec->has_value());
  EXPECT_EQ((*fromRec)->get("x_p"), (SampleRange{5, 50}));
  EXPECT_EQ((*fromRec)->ranges, s->ranges);
  EXPECT_FALSE(sectionsFromRecording(Recording{})->has_value());
  // A label that is not a Ferraris section, a repeated one or an empty range: kind Sections,
  // naming the label.
  rec.source_path = "annotated.csv";
  for (const LabelledRange& bad_range : {LabelledRange{"x_up", 0, 5}, LabelledRange{"x_p", 60, 70},
                                        LabelledRange{"y_rot", 9, 9}}) {
    Recording r = rec;
    r.sections.push_back(bad_range);
    const auto e = sectionsFromRecording(r);
    ASSERT_FALSE(e.has_value()) << bad_range.label;
    EXPECT_EQ(e.error().kind, ErrorKind::Sections) << e.error().message;
    EXPECT_EQ(e.error().where.file, "annotated.csv");
    EXPECT_NE(e.error().message.find(bad_range.label), std::string::npos) << e.error().message;
  }
}
