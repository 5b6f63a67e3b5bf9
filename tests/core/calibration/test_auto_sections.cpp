#include <gtest/gtest.h>

#include <cmath>

#include "annotated_csv.hpp"
#include "core/calibration/auto_sections.hpp"
#include "core/calibration/ferraris_calibration.hpp"
#include "core/io/recording_loader.hpp"
#include "test_paths.hpp"

using namespace gimballab::core;
using namespace gimballab::core::calibration;

namespace {

const gimballab::test::AnnotatedSession& imucalSession() {
  static const auto s = gimballab::test::readAnnotatedSession(
      gimballab::test::testData("imucal/annotated_session.csv"));
  return s;
}

}  // namespace

TEST(AutoSections, FindsTheAnnotatedSectionsOfTheImucalSession) {
  GIMBALLAB_SKIP_WITHOUT_TEST_DATA("imucal/annotated_session.csv");
  const auto& session = imucalSession();
  ASSERT_TRUE(session.ok);
  const auto r = autoSections(session.rec);
  ASSERT_TRUE(r.has_value()) << r.error().message;
  for (std::size_t i = 0; i < 9; ++i) {
    const SampleRange a = *r->sections.ranges[i], m = *session.sections.ranges[i];
    const double inside = static_cast<double>(a.overlap(m)) / static_cast<double>(a.size());
    const double covers = static_cast<double>(a.overlap(m)) / static_cast<double>(m.size());
    std::cout << "[ auto ] " << kFerrarisLabels[i] << " auto " << a.start << "-" << a.end
              << " annotated " << m.start << "-" << m.end << " inside " << inside << " covers "
              << covers << "\n";
    // Every automatic section lies inside its annotated one (no sample of another section) and
    // covers most of it (static: minus the margins; x_rot: minus a rest lead-in).
    EXPECT_EQ(inside, 1.0) << kFerrarisLabels[i];
    EXPECT_GT(covers, 0.75) << kFerrarisLabels[i];
  }
  // The file is nine separately cut pieces: the splices are found, gyro scale is unknown (a.u.).
  EXPECT_FALSE(r->gyr_deg_per_unit.has_value());
  bool splice_note = false;
  for (const auto& n : r->notes) splice_note |= n.find("8 abrupt jumps") != std::string::npos;
  EXPECT_TRUE(splice_note);
}

TEST(AutoSections, CalibrationFromAutoSectionsIsCloseToImucals) {
  GIMBALLAB_SKIP_WITHOUT_TEST_DATA("imucal/annotated_session.csv", "imucal/example_cal.json");
  const auto& session = imucalSession();
  const auto sections = autoSections(session.rec);
  ASSERT_TRUE(sections.has_value()) << sections.error().message;
  const auto expected = readCalibrationFile(gimballab::test::testData("imucal/example_cal.json"));
  ASSERT_TRUE(expected.has_value());
  const auto r = computeFerraris(session.rec, sections->sections);
  ASSERT_TRUE(r.has_value()) << r.error().message;
  const CalibrationInfo& a = r->info;
  const CalibrationInfo& e = expected->info;
  const auto rel = [](const Eigen::Matrix3d& x, const Eigen::Matrix3d& y) {
    return (x.diagonal() - y.diagonal()).cwiseQuotient(y.diagonal()).cwiseAbs().maxCoeff();
  };
  const double k_a = rel(a.K_a, e.K_a), k_g = rel(a.K_g, e.K_g);
  const double r_a = (a.R_a - e.R_a).cwiseAbs().maxCoeff(),
               r_g = (a.R_g - e.R_g).cwiseAbs().maxCoeff();
  const double b_a = (a.b_a - e.b_a).cwiseAbs().maxCoeff(),
               b_g = (a.b_g - e.b_g).cwiseAbs().maxCoeff();
  std::cout << "[ auto vs imucal ] K_a rel " << k_a << ", R_a abs " << r_a << ", b_a " << b_a
            << " a.u., K_g rel " << k_g << ", R_g abs " << r_g << ", b_g " << b_g << " a.u.\n";
  EXPECT_LT(k_a, 2e-4);  // 0.02 %
  EXPECT_LT(r_a, 1e-3);  // 0.06 deg
  EXPECT_LT(b_a, 0.5);   // of ~2050 a.u. per g
  EXPECT_LT(k_g, 5e-4);
  EXPECT_LT(r_g, 5e-4);
  EXPECT_LT(b_g, 0.1);  // of ~16.4 a.u. per deg/s
  EXPECT_TRUE(r->quality.reversed_rotation);
}

TEST(AutoSections, LoaderSectionsAgreeWithTheTestReader) {
  GIMBALLAB_SKIP_WITHOUT_TEST_DATA("imucal/annotated_session.csv", "imucal/example_cal.json");
  // core/io puts the imucal `part` column into metadata; it must give the same sections and the
  // same calibration as the independent reader of this test.
  io::LoadOptions opt;
  opt.from_acc_unit = "a.u.";
  opt.from_gyr_unit = "a.u.";
  opt.rate_hz = 204.8;
  const auto rec =
      io::loadRecording(gimballab::test::testData("imucal/annotated_session.csv"), opt);
  ASSERT_TRUE(rec.has_value()) << rec.error().message;
  EXPECT_EQ(rec->units.acc, "a.u.");
  EXPECT_EQ(rec->units.gyr, "a.u.");
  const auto sec = sectionsFromRecording(*rec);
  ASSERT_TRUE(sec.has_value()) << sec.error().message;
  ASSERT_TRUE(sec->has_value());
  for (std::size_t i = 0; i < 9; ++i)
    EXPECT_EQ((*sec)->ranges[i], imucalSession().sections.ranges[i]) << kFerrarisLabels[i];
  const auto r = computeFerraris(*rec, **sec);
  ASSERT_TRUE(r.has_value()) << r.error().message;
  const auto expected = readCalibrationFile(gimballab::test::testData("imucal/example_cal.json"));
  ASSERT_TRUE(expected.has_value());
  EXPECT_LT((r->info.R_g - expected->info.R_g).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((r->info.b_a - expected->info.b_a).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(AutoSections, NilsPodSamplesAreNoCalibrationSessions) {
  // The NilsPodLib sample recordings are short recordings, not Ferraris sessions: the right
  // answer is an error that names the positions and rotations that are missing.
  for (const char* f : {"nilspod/11_2_legacy_sample/NilsPodX-8433_20190412_172203.bin",
                        "nilspod/12_0_legacy_sample/NilsPodX-7FAD_20190430_0933.bin",
                        "nilspod/14_1_legacy_sample/NilsPodX-4BFA_20190611_1348.bin",
                        "nilspod/18_0_sample/NilsPodX-6F13_20210109_162824.bin"}) {
    GIMBALLAB_SKIP_WITHOUT_TEST_DATA(f);
    const auto rec = io::loadRecording(gimballab::test::testData(f));
    ASSERT_TRUE(rec.has_value()) << f << ": " << rec.error().message;
    const auto r = autoSections(*rec);
    ASSERT_FALSE(r.has_value()) << f;
    std::cout << "[ nilspod ] " << r.error().message << "\n";
    EXPECT_NE(r.error().message.find("missing position"), std::string::npos) << f;
    EXPECT_NE(r.error().message.find("missing rotation"), std::string::npos) << f;
    EXPECT_NE(r.error().message.find(rec->source_path), std::string::npos) << f;
  }
}

TEST(AutoSections, RejectsBadInput) {
  Recording tiny;
  tiny.rate_hz = 100.0;
  tiny.units = {"m/s^2", "rad/s"};
  for (int i = 0; i < 50; ++i) {
    tiny.t_s.push_back(i * 0.01);
    tiny.acc_m_s2.emplace_back(0.0, 0.0, 9.81);
    tiny.gyr_rad_s.emplace_back(0.0, 0.0, 0.0);
  }
  auto r = autoSections(tiny);
  ASSERT_FALSE(r.has_value());
  EXPECT_NE(r.error().message.find("too short"), std::string::npos);
  tiny.rate_hz = 0.0;
  r = autoSections(tiny);
  ASSERT_FALSE(r.has_value());
  EXPECT_NE(r.error().message.find("sampling rate"), std::string::npos);
  // NaN gyro (sensor disabled) and all-constant data: defined errors, no crash.
  GIMBALLAB_SKIP_WITHOUT_TEST_DATA("imucal/annotated_session.csv");
  Recording nan = imucalSession().rec;
  nan.gyr_rad_s[17] = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  r = autoSections(nan);
  ASSERT_FALSE(r.has_value());
  EXPECT_NE(r.error().message.find("sample 17"), std::string::npos);
  Recording still = imucalSession().rec;
  for (auto& a : still.acc_m_s2) a = Eigen::Vector3d(0.0, 0.0, 2048.0);
  for (auto& g : still.gyr_rad_s) g = Eigen::Vector3d::Zero();
  r = autoSections(still);
  ASSERT_FALSE(r.has_value());
  EXPECT_NE(r.error().message.find("missing position x_p"), std::string::npos) << r.error().message;
  EXPECT_EQ(r.error().message.find("missing position z_p"), std::string::npos) << r.error().message;
  AutoSectionParams p;
  p.max_tilt_deg = 60.0;
  EXPECT_FALSE(autoSections(imucalSession().rec, p).has_value());
}
