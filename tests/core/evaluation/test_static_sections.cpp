// Static-section detectors on synthetic series with known holds and rotations.
#include "core/evaluation/static_sections.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace gimballab::test {
namespace {

namespace ev = core::evaluation;
namespace math = core::math;

constexpr double kFs = 100.0;

/// Pitch angle profile: holds of hold_s, then smooth turns of turn_s by step_deg, `n_turns`
/// times. Returns angle per sample (deg) and the true rotation midpoints.
std::vector<double> stepProfile(int n_turns, double hold_s, double turn_s, double step_deg,
                                std::vector<std::size_t>* mids = nullptr) {
  std::vector<double> a;
  double angle = 0.0;
  auto hold = [&](double s) {
    for (int k = 0; k < static_cast<int>(s * kFs); ++k) a.push_back(angle);
  };
  hold(hold_s);
  for (int t = 0; t < n_turns; ++t) {
    const int m = static_cast<int>(turn_s * kFs);
    if (mids) mids->push_back(a.size() + static_cast<std::size_t>(m / 2));
    for (int k = 1; k <= m; ++k) {
      const double u = static_cast<double>(k) / m;
      a.push_back(angle + step_deg * (0.5 - 0.5 * std::cos(math::kPi * u)));
    }
    angle += step_deg;
    hold(hold_s);
  }
  return a;
}

TEST(ThesisSections, PeaksAtTheRotationsAndMarginsAtBothEnds) {
  std::vector<std::size_t> mids;
  const auto a = stepProfile(5, 12.0, 2.0, 18.0, &mids);
  std::vector<math::Quat> q;
  for (double d : a) q.push_back(math::rotY(-d * math::kRadPerDeg));
  ev::ThesisSectionParams p;
  const auto det = ev::detectSectionsThesis(q, kFs, p, 150);
  ASSERT_EQ(det.peaks.size(), 5u);
  for (std::size_t i = 0; i < 5; ++i)
    EXPECT_NEAR(static_cast<double>(det.peaks[i]), static_cast<double>(mids[i]),
                100.0);  // within the turn
  ASSERT_EQ(det.sections.size(), 6u);
  EXPECT_EQ(det.margin_samples, 150u);
  EXPECT_EQ(det.sections[0].start, 150u);
  EXPECT_EQ(det.sections[0].end, det.peaks[0] - 150);
  EXPECT_EQ(det.sections[1].start, det.peaks[0] + 150);
  EXPECT_EQ(det.sections.back().end, q.size() - 150);
}

TEST(ThesisSections, ExplicitMarginOverridesTheProtocol) {
  const auto a = stepProfile(2, 12.0, 2.0, 36.0);
  std::vector<math::Quat> q;
  for (double d : a) q.push_back(math::rotX(d * math::kRadPerDeg));
  ev::ThesisSectionParams p;
  p.margin_samples = 40;
  const auto det = ev::detectSectionsThesis(q, kFs, p, 500);
  ASSERT_EQ(det.sections.size(), 3u);
  EXPECT_EQ(det.sections[0].start, 40u);
}

TEST(ThesisSections, ConstantSeriesHasOneSection) {
  std::vector<math::Quat> q(5000, math::Quat::Identity());
  const auto det = ev::detectSectionsThesis(q, kFs, {}, 100);
  EXPECT_TRUE(det.peaks.empty());
  ASSERT_EQ(det.sections.size(), 1u);
  EXPECT_EQ(det.sections[0].start, 100u);
  EXPECT_EQ(det.sections[0].end, 4900u);
}

TEST(ThesisSections, DegenerateInputGivesNothing) {
  EXPECT_TRUE(ev::detectSectionsThesis({}, kFs, {}, 100).sections.empty());
  std::vector<math::Quat> q(10, math::Quat::Identity());
  EXPECT_TRUE(ev::detectSectionsThesis(q, 0.0, {}, 100).sections.empty());
}

core::Recording restRecording(const std::vector<double>& angle_deg) {
  core::Recording r;
  r.rate_hz = kFs;
  for (std::size_t k = 0; k < angle_deg.size(); ++k) {
    r.t_s.push_back(static_cast<double>(k) / kFs);
    const math::Quat q = math::rotY(-angle_deg[k] * math::kRadPerDeg);
    r.acc_m_s2.push_back(q.conjugate() * math::Vec3(0, 0, math::kGravity_m_s2));
    const double rate = k ? (angle_deg[k] - angle_deg[k - 1]) * kFs * math::kRadPerDeg : 0.0;
    r.gyr_rad_s.push_back(math::Vec3(0, -rate, 0));
  }
  return r;
}

TEST(RestSections, OneSectionPerHoldInsideTheHold) {
  const auto a = stepProfile(3, 10.0, 2.0, 18.0);
  const core::Recording rec = restRecording(a);
  ev::RestSectionParams p;
  const auto s = ev::detectRestSections(rec, p);
  ASSERT_EQ(s.size(), 4u);
  // Holds: [0, 1000), [1200, 2200), [2400, 3400), [3600, 4600).
  for (std::size_t i = 0; i < 4; ++i) {
    const std::size_t h0 = i * 1200, h1 = h0 + 1000;
    // trim 1 s; the slow start and end of a turn (below 2 deg/s) may count as rest, 0.1 s
    EXPECT_GE(s[i].start + 10, h0 + 100) << i;
    EXPECT_LE(s[i].end, h1 - 100 + 10) << i;
    EXPECT_GT(s[i].size(), 600u) << i;
  }
}

TEST(RestSections, ShortPausesAreIgnored) {
  // Hold 10 s, turn, 1 s pause, turn, hold 10 s: the pause is shorter than min_duration_s.
  auto a = stepProfile(1, 10.0, 2.0, 18.0);       // hold 10 s, turn, hold 10 s
  a.resize(a.size() - 900);                       // ... cut the second hold to 1 s
  const auto b = stepProfile(1, 0.0, 2.0, 18.0);  // turn
  for (double v : b) a.push_back(18.0 + v);
  for (int k = 0; k < 1000; ++k) a.push_back(36.0);  // hold 10 s
  const auto s = ev::detectRestSections(restRecording(a), {});
  EXPECT_EQ(s.size(), 2u);
}

TEST(RestSections, NoisyGyroAboveThresholdIsNotRest) {
  core::Recording rec = restRecording(std::vector<double>(3000, 0.0));
  for (auto& g : rec.gyr_rad_s) g = math::Vec3(0.05, 0, 0);  // 2.9 deg/s > 2 deg/s
  EXPECT_TRUE(ev::detectRestSections(rec, {}).empty());
}

TEST(SectionParams, ValidateNamesTheField) {
  ev::ThesisSectionParams t;
  t.min_peak_distance_s = 0.0;
  ASSERT_EQ(t.validate().size(), 1u);
  EXPECT_NE(t.validate()[0].find("min_peak_distance_s"), std::string::npos);
  ev::RestSectionParams r;
  r.gyr_threshold_rad_s = -1.0;
  ASSERT_EQ(r.validate().size(), 1u);
  EXPECT_NE(r.validate()[0].find("gyr_threshold_rad_s"), std::string::npos);
  EXPECT_FALSE(ev::sectionMethodFromName("peaks"));
  EXPECT_EQ(*ev::sectionMethodFromName("thesis"), ev::SectionMethod::Thesis);
}

}  // namespace
}  // namespace gimballab::test
