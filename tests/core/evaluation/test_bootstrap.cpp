// Bootstrap confidence intervals of the evaluation tables (core/evaluation/bootstrap.hpp):
// the statistic is the table's RMSE, the draws are seeded, and over many seeds the intervals
// contain the long-run value in about the nominal share.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/evaluation/aggregation.hpp"
#include "core/evaluation/bootstrap.hpp"
#include "core/evaluation/evaluation_tables.hpp"
#include "core/protocols/protocol_simulator.hpp"

namespace ev = gimballab::core::evaluation;
using Matrix = std::vector<std::vector<double>>;

namespace {

/// A model of one sensor x filter's step errors, deg: e[r][s] = mu_s + a_r + eps_rs with a
/// repetition effect a_r ~ N(0, sd_rep) (what one mounting / initial orientation shares over
/// its steps) and step noise eps ~ N(0, sd_step).
struct ErrorModel {
  std::vector<double> mu;
  double sd_rep = 0.15, sd_step = 0.3;

  Matrix draw(std::size_t reps, std::mt19937_64& rng) const {
    std::normal_distribution<double> z(0.0, 1.0);
    Matrix e(reps, std::vector<double>(mu.size()));
    for (auto& row : e) {
      const double a = sd_rep * z(rng);
      for (std::size_t s = 0; s < mu.size(); ++s) row[s] = mu[s] + a + sd_step * z(rng);
    }
    return e;
  }
};

ErrorModel model20() {
  ErrorModel m;
  for (int s = 0; s < 20; ++s) m.mu.push_back(0.2 * std::sin(0.7 * s));
  return m;
}

/// The long-run value of the table's RMSE: with infinitely many repetitions.
/// Steps: mean_s sqrt(E e_s^2) = mean_s sqrt(mu_s^2 + sd_rep^2 + sd_step^2), exact.
/// Repetitions: E[RMSE_r], by Monte Carlo over 200000 repetitions.
double longRun(const ErrorModel& m, ev::Aggregation mode) {
  if (mode == ev::Aggregation::Steps) {
    double a = 0.0;
    for (const double mu : m.mu)
      a += std::sqrt(mu * mu + m.sd_rep * m.sd_rep + m.sd_step * m.sd_step);
    return a / static_cast<double>(m.mu.size());
  }
  std::mt19937_64 rng(424242);
  const Matrix e = m.draw(200000, rng);
  return ev::tableRmse(e, mode);
}

/// Share of seeds whose interval contains the long-run value.
double coverage(const ErrorModel& m, ev::Aggregation mode, std::size_t reps, int seeds) {
  const double truth = longRun(m, mode);
  ev::BootstrapParams p;
  p.n_resamples = 1000;
  int hit = 0;
  for (int k = 0; k < seeds; ++k) {
    std::mt19937_64 rng(1000 + static_cast<uint64_t>(k));
    const Matrix e = m.draw(reps, rng);
    const ev::Interval ci = ev::bootstrapRmse(e, mode, p, 77 + static_cast<uint64_t>(k));
    if (ci.lo_deg <= truth && truth <= ci.hi_deg) ++hit;
  }
  return static_cast<double>(hit) / seeds;
}

}  // namespace

TEST(Bootstrap, StatisticIsTheTablesRmse) {
  std::mt19937_64 rng(3);
  const Matrix e = model20().draw(7, rng);
  for (const auto mode : {ev::Aggregation::Steps, ev::Aggregation::Repetitions})
    EXPECT_NEAR(ev::tableRmse(e, mode), ev::aggregateErrors(e, mode).rmse_mean_deg, 1e-12);
}

TEST(Bootstrap, IntervalsAreSeededAndBracketTheEstimate) {
  std::mt19937_64 rng(5);
  const Matrix e = model20().draw(10, rng);
  const ev::BootstrapParams p;
  const auto a = ev::bootstrapRmse(e, ev::Aggregation::Steps, p, 1);
  const auto b = ev::bootstrapRmse(e, ev::Aggregation::Steps, p, 1);
  const auto c = ev::bootstrapRmse(e, ev::Aggregation::Steps, p, 2);
  EXPECT_EQ(a.lo_deg, b.lo_deg);
  EXPECT_EQ(a.hi_deg, b.hi_deg);
  EXPECT_NE(a.lo_deg, c.lo_deg);
  const double est = ev::tableRmse(e, ev::Aggregation::Steps);
  EXPECT_LT(a.lo_deg, est);
  EXPECT_GT(a.hi_deg, est);
  // A higher level gives a wider interval from the same draws.
  ev::BootstrapParams p99 = p;
  p99.level_pct = 99.0;
  const auto w = ev::bootstrapRmse(e, ev::Aggregation::Steps, p99, 1);
  EXPECT_LT(w.lo_deg, a.lo_deg);
  EXPECT_GT(w.hi_deg, a.hi_deg);
}

// Known answers of the expansion: from 2 or 3 repetitions of one step the resampled means
// have their smallest and largest values beyond the 2.5 % tails and a symmetric distribution,
// so the interval is centre +- k * half-range with k = sqrt(n / (n - 1)) * t_{0.975, n-1} /
// z_0.975: 1.4142 * 12.7062 / 1.95996 = 9.1683 (n = 2), 1.2247 * 4.3027 / 1.95996 = 2.6887
// (n = 3). The centre moves by twice the resampling noise of the mean (about 0.02 here).
TEST(Bootstrap, ExpansionFactorKnownAnswers) {
  const ev::BootstrapParams p;
  const auto two = ev::bootstrapRmse(Matrix{{1.0}, {3.0}}, ev::Aggregation::Repetitions, p, 8);
  EXPECT_NEAR(two.hi_deg - two.lo_deg, 2.0 * 9.1683, 1e-3);
  EXPECT_NEAR(0.5 * (two.lo_deg + two.hi_deg), 2.0, 0.08);
  const auto three =
      ev::bootstrapRmse(Matrix{{0.0}, {1.0}, {2.0}}, ev::Aggregation::Repetitions, p, 8);
  EXPECT_NEAR(three.hi_deg - three.lo_deg, 2.0 * 2.6887, 1e-3);
  EXPECT_NEAR(0.5 * (three.lo_deg + three.hi_deg), 1.0, 0.08);
}

TEST(Bootstrap, DegenerateInputs) {
  const ev::BootstrapParams p;
  // One repetition: no interval.
  const auto one = ev::bootstrapRmse(Matrix{{1.0, 2.0}}, ev::Aggregation::Steps, p, 1);
  EXPECT_TRUE(std::isnan(one.lo_deg));
  EXPECT_TRUE(std::isnan(one.hi_deg));
  // Identical repetitions: the interval collapses onto the value.
  const auto same = ev::bootstrapRmse(Matrix(5, {3.0, 4.0}), ev::Aggregation::Repetitions, p, 1);
  EXPECT_NEAR(same.lo_deg, std::sqrt(12.5), 1e-12);
  EXPECT_NEAR(same.hi_deg, std::sqrt(12.5), 1e-12);
  ev::BootstrapParams bad;
  bad.level_pct = 100.0;
  EXPECT_FALSE(bad.validate().empty());
  bad = {};
  bad.n_resamples = 10;
  EXPECT_FALSE(bad.validate().empty());
}

// Coverage of the nominal 95 % interval over 400 seeds: the share of seeds whose interval
// contains the long-run value (the table's RMSE with infinitely many repetitions) of a model
// with a repetition effect and step noise. Measured with this model and these seeds (printed by
// the test), bias-corrected expanded percentile (bootstrap.hpp):
//   Repetitions aggregation: 5 repetitions 0.950, 20 repetitions 0.958;
//   Steps aggregation:       5 repetitions 0.925, 20 repetitions 0.958.
// (The plain percentile interval gave 0.840 / 0.940 and 0.573 / 0.845.) At 400 seeds the
// share itself scatters by +-1.1 % (one standard deviation at 95 %); the band 0.92 to 0.98 fails
// when the intervals are clearly too narrow or too wide.
TEST(Bootstrap, CoverageOverSeedsWith5And20Repetitions) {
  const ErrorModel m = model20();
  for (const auto mode : {ev::Aggregation::Repetitions, ev::Aggregation::Steps}) {
    const double c5 = coverage(m, mode, 5, 400);
    const double c20 = coverage(m, mode, 20, 400);
    std::printf("model coverage (%s): 5 repetitions %.3f, 20 repetitions %.3f (nominal 0.95)\n",
                ev::aggregationName(mode), c5, c20);
    EXPECT_GT(c5, 0.92) << ev::aggregationName(mode);
    EXPECT_LT(c5, 0.98) << ev::aggregationName(mode);
    EXPECT_GT(c20, 0.92) << ev::aggregationName(mode);
    EXPECT_LT(c20, 0.98) << ev::aggregationName(mode);
  }
}

namespace {

/// Step errors of the project's simulator and a filter: a pool of repetitions of one short
/// simulated session (the first six steps of defined-steps-pitch, 4 s holds) of one sensor with
/// typical errors and its exact calibration, each repetition with its own noise seed, evaluated
/// with Madgwick (thesis parameters). Computed once.
struct SimulatedPool {
  Matrix pitch, angle;  // e[r][s], deg
};

const SimulatedPool& simulatedPool() {
  static const SimulatedPool pool = [] {
    namespace pr = gimballab::core::protocols;
    namespace gm = gimballab::core::gimbal;
    auto found = pr::findProtocol("defined-steps-pitch");
    EXPECT_TRUE(found.has_value()) << (found ? "" : found.error().message);
    SimulatedPool out;
    if (!found) return out;
    pr::Protocol p = *found;
    p.steps.resize(7);
    for (auto& s : p.steps) s.hold_s = 4.0;
    const gm::ImuErrors imu = gm::ImuErrors::typical(3);
    std::vector<ev::EvaluationInput> inputs;
    constexpr int kPool = 160;
    for (int rep = 1; rep <= kPool; ++rep) {
      gm::SimulationParams sp;
      sp.seed = 5000 + static_cast<uint64_t>(rep);
      sp.imu = imu;
      ev::EvaluationInput in;
      in.recording = pr::simulateProtocol(p, sp).recording;
      in.sensor = "S";
      in.repetition = rep;
      inputs.push_back(std::move(in));
    }
    ev::EvaluationOptions o;
    o.filters = {{"madgwick", {}}};
    gimballab::core::calibration::CalibrationInfo c;
    c.from_acc_unit = "m/s^2";
    c.from_gyr_unit = "deg/s";
    c.K_a = imu.K_a;
    c.R_a = imu.R_a;
    c.b_a = imu.b_a;
    c.K_g = imu.K_g;
    c.R_g = imu.R_g;
    c.K_ga = imu.K_ga;
    c.b_g = imu.b_g;
    c.cal_type = gimballab::core::calibration::CalType::Turntable;
    o.calibration = c;
    const auto r = ev::evaluate(inputs, p, o);
    EXPECT_TRUE(r.has_value()) << (r ? "" : r.error().message);
    if (!r) return out;
    const std::size_t n_steps = p.staticSteps().size() - 1;
    out.pitch.assign(kPool, std::vector<double>(n_steps));
    out.angle = out.pitch;
    for (const auto& s : r->steps) {
      const auto i = static_cast<std::size_t>(s.repetition - 1);
      const auto k = static_cast<std::size_t>(s.step - 1);
      out.pitch[i][k] = s.error.pitch_err_deg;
      out.angle[i][k] = s.error.angle_err_deg;
    }
    return out;
  }();
  return pool;
}

/// Share of seeds whose interval from `reps` repetitions drawn from the pool contains the
/// pool's own table RMSE (the long-run value of repetitions drawn from it).
double poolCoverage(const Matrix& pool, ev::Aggregation mode, std::size_t reps, int seeds) {
  const double truth = ev::tableRmse(pool, mode);
  ev::BootstrapParams p;
  p.n_resamples = 1000;
  int hit = 0;
  for (int k = 0; k < seeds; ++k) {
    std::mt19937_64 rng(2000 + static_cast<uint64_t>(k));
    std::uniform_int_distribution<std::size_t> pick(0, pool.size() - 1);
    Matrix e;
    for (std::size_t r = 0; r < reps; ++r) e.push_back(pool[pick(rng)]);
    const ev::Interval ci = ev::bootstrapRmse(e, mode, p, 31 + static_cast<uint64_t>(k));
    if (ci.lo_deg <= truth && truth <= ci.hi_deg) ++hit;
  }
  return static_cast<double>(hit) / seeds;
}

}  // namespace

// The same on the simulator's own errors: repetitions drawn from the simulated pool, the
// long-run value the pool's RMSE. Measured (printed by the test):
//   pitch, Repetitions: 5 repetitions 0.950, 20 repetitions 0.940;
//   pitch, Steps:       5 repetitions 0.940, 20 repetitions 0.943;
//   angle, Repetitions: 5 repetitions 0.915, 20 repetitions 0.935;
//   angle, Steps:       5 repetitions 0.838, 20 repetitions 0.922.
// The pitch errors (the protocol's own axis, the thesis' column) are near-normal over the
// repetitions and reach the nominal share. The geodesic angle errors are strongly right-skewed
// over the repetitions (per-repetition RMSE: median 0.033, 90th percentile 0.064, largest
// 0.128 deg): five repetitions mostly miss the rare large ones, which no resampling of those
// five can know about, so its intervals from 5 repetitions fall short; its band is wider.
TEST(Bootstrap, CoverageOnSimulatedSessions) {
  const SimulatedPool& pool = simulatedPool();
  ASSERT_EQ(pool.pitch.size(), 160u);
  struct Case {
    const char* name;
    const Matrix* e;
    ev::Aggregation mode;
    double lo5;
  };
  for (const Case& c : {Case{"pitch", &pool.pitch, ev::Aggregation::Repetitions, 0.92},
                        Case{"pitch", &pool.pitch, ev::Aggregation::Steps, 0.92},
                        Case{"angle", &pool.angle, ev::Aggregation::Repetitions, 0.89},
                        Case{"angle", &pool.angle, ev::Aggregation::Steps, 0.80}}) {
    const double c5 = poolCoverage(*c.e, c.mode, 5, 400);
    const double c20 = poolCoverage(*c.e, c.mode, 20, 400);
    std::printf(
        "simulator coverage (%s, %s): 5 repetitions %.3f, 20 repetitions %.3f, long-run "
        "RMSE %.4f deg\n",
        c.name, ev::aggregationName(c.mode), c5, c20, ev::tableRmse(*c.e, c.mode));
    EXPECT_GT(c5, c.lo5) << c.name << " " << ev::aggregationName(c.mode);
    EXPECT_LT(c5, 0.98) << c.name << " " << ev::aggregationName(c.mode);
    EXPECT_GT(c20, 0.91) << c.name << " " << ev::aggregationName(c.mode);
    EXPECT_LT(c20, 0.98) << c.name << " " << ev::aggregationName(c.mode);
  }
}

TEST(Bootstrap, PairedComparisonCancelsWhatTheFiltersShare) {
  // Filter b's errors are filter a's plus 0.1 deg of noise and a 0.1 deg offset: most of the
  // scatter over repetitions is shared, so the paired interval of the difference is much
  // narrower than either filter's own interval and excludes zero.
  std::mt19937_64 rng(9);
  ErrorModel m = model20();
  m.sd_rep = 0.5;
  const Matrix a = m.draw(10, rng);
  Matrix b = a;
  std::normal_distribution<double> z(0.0, 0.1);
  for (auto& row : b)
    for (auto& x : row) x = x + (x >= 0 ? 0.1 : -0.1) + z(rng);
  const ev::BootstrapParams p;
  const auto d = ev::bootstrapRmseDifference(a, b, ev::Aggregation::Steps, p, 4);
  const auto ia = ev::bootstrapRmse(a, ev::Aggregation::Steps, p, 4);
  const double diff =
      ev::tableRmse(a, ev::Aggregation::Steps) - ev::tableRmse(b, ev::Aggregation::Steps);
  EXPECT_LT(diff, 0.0);
  EXPECT_LT(d.lo_deg, diff);
  EXPECT_GT(d.hi_deg, diff);
  EXPECT_LT(d.hi_deg, 0.0);  // a is better, and the interval says so
  EXPECT_LT(d.hi_deg - d.lo_deg, 0.5 * (ia.hi_deg - ia.lo_deg));
}

namespace {

/// Two filters on the same repetitions: a's errors from model20(), b's the same plus 0.15 deg of
/// its own step noise.
void drawPair(std::size_t reps, std::mt19937_64& rng, Matrix& a, Matrix& b) {
  a = model20().draw(reps, rng);
  b = a;
  std::normal_distribution<double> z(0.0, 0.15);
  for (auto& row : b)
    for (auto& x : row) x += z(rng);
}

}  // namespace

// Coverage of the paired comparison's 95 % interval of RMSE(a) - RMSE(b) over 400 seeds; the
// long-run difference is exact for the steps aggregation (mean_s of sqrt(mu_s^2 + var_a) -
// sqrt(mu_s^2 + var_a + 0.15^2)) and from 100000 repetitions for the repetitions aggregation.
// Measured: repetitions 0.932 (5 repetitions) and 0.955 (20); steps 0.935 and 0.938.
TEST(Bootstrap, PairedDifferenceCoverage) {
  const ErrorModel m = model20();
  ev::BootstrapParams p;
  p.n_resamples = 1000;
  for (const auto mode : {ev::Aggregation::Repetitions, ev::Aggregation::Steps}) {
    double truth = 0.0;
    if (mode == ev::Aggregation::Steps) {
      const double va = m.sd_rep * m.sd_rep + m.sd_step * m.sd_step;
      for (const double mu : m.mu)
        truth += std::sqrt(mu * mu + va) - std::sqrt(mu * mu + va + 0.15 * 0.15);
      truth /= static_cast<double>(m.mu.size());
    } else {
      std::mt19937_64 rng(424242);
      Matrix a, b;
      drawPair(100000, rng, a, b);
      truth = ev::tableRmse(a, mode) - ev::tableRmse(b, mode);
    }
    for (const std::size_t reps : {std::size_t{5}, std::size_t{20}}) {
      int hit = 0;
      for (int k = 0; k < 400; ++k) {
        std::mt19937_64 rng(3000 + static_cast<uint64_t>(k));
        Matrix a, b;
        drawPair(reps, rng, a, b);
        const auto ci = ev::bootstrapRmseDifference(a, b, mode, p, 55 + static_cast<uint64_t>(k));
        if (ci.lo_deg <= truth && truth <= ci.hi_deg) ++hit;
      }
      const double c = hit / 400.0;
      std::printf("paired coverage (%s): %zu repetitions %.3f, long-run difference %.4f deg\n",
                  ev::aggregationName(mode), reps, c, truth);
      EXPECT_GT(c, 0.92) << ev::aggregationName(mode) << " " << reps;
      EXPECT_LT(c, 0.98) << ev::aggregationName(mode) << " " << reps;
    }
  }
}

TEST(Bootstrap, EvaluationResultRowsAndComparisons) {
  // A result of 2 sensors x 2 filters x 6 repetitions x 4 steps.
  ev::EvaluationResult r;
  r.protocol = "steps18-pitch";
  r.method = "steps18";
  r.filters = {"madgwick", "mahony"};
  r.sensors = {"s1", "s2"};
  std::mt19937_64 rng(12);
  std::normal_distribution<double> z(0.0, 0.5);
  for (const auto& sensor : r.sensors)
    for (const auto& filter : r.filters) {
      Matrix e(6, std::vector<double>(4));
      for (int rep = 1; rep <= 6; ++rep)
        for (int step = 1; step <= 4; ++step) {
          ev::StepErrorRow s;
          s.sensor = sensor;
          s.filter = filter;
          s.repetition = rep;
          s.step = step;
          s.error.roll_err_deg = z(rng);
          s.error.pitch_err_deg = (filter == "mahony" ? 2.0 : 1.0) * z(rng);
          s.error.angle_err_deg = std::hypot(s.error.roll_err_deg, s.error.pitch_err_deg);
          e[static_cast<std::size_t>(rep - 1)][static_cast<std::size_t>(step - 1)] =
              s.error.pitch_err_deg;
          r.steps.push_back(s);
        }
      ev::TableRow row;
      row.sensor = sensor;
      row.filter = filter;
      row.n_repetitions = 6;
      row.n_steps = 4;
      row.pitch = ev::aggregateErrors(e, r.aggregation);
      r.table.push_back(row);
    }
  const auto ci = ev::bootstrapEvaluation(r, {});
  ASSERT_TRUE(ci.has_value()) << ci.error().message;
  ASSERT_EQ(ci->rows.size(), r.table.size());
  for (std::size_t i = 0; i < ci->rows.size(); ++i) {
    EXPECT_EQ(ci->rows[i].sensor, r.table[i].sensor);
    EXPECT_EQ(ci->rows[i].filter, r.table[i].filter);
    EXPECT_EQ(ci->rows[i].n_repetitions, 6);
    EXPECT_LE(ci->rows[i].pitch.lo_deg, r.table[i].pitch.rmse_mean_deg);
    EXPECT_GE(ci->rows[i].pitch.hi_deg, r.table[i].pitch.rmse_mean_deg);
  }
  ASSERT_EQ(ci->comparisons.size(), 2u);  // one pair per sensor
  EXPECT_EQ(ci->comparisons[0].filter_a, "madgwick");
  EXPECT_EQ(ci->comparisons[0].filter_b, "mahony");
  EXPECT_NEAR(ci->comparisons[0].pitch_diff_deg,
              r.table[0].pitch.rmse_mean_deg - r.table[1].pitch.rmse_mean_deg, 1e-12);
  const auto one = ev::compareFilters(r, "s2", "madgwick", "mahony", {});
  ASSERT_TRUE(one.has_value());
  EXPECT_EQ(one->pitch.lo_deg, ci->comparisons[1].pitch.lo_deg);
  EXPECT_FALSE(ev::compareFilters(r, "s3", "madgwick", "mahony", {}).has_value());
  EXPECT_FALSE(ev::compareFilters(r, "s1", "madgwick", "vqf", {}).has_value());

  nlohmann::json summary = {
      {"tables", nlohmann::json::array({{{"sensor", "s1"}, {"filter", "mahony"}}})}};
  ev::addIntervalsToSummary(summary, *ci);
  EXPECT_EQ(summary["tables"][0]["rmse_pitch_ci_lo_deg"].get<double>(), ci->rows[1].pitch.lo_deg);
  EXPECT_TRUE(summary["tables"][0].contains("rmse_roll_ci_hi_deg"));
  EXPECT_EQ(summary["confidence_intervals"]["level_pct"].get<double>(), 95.0);
  EXPECT_EQ(summary["confidence_intervals"]["comparisons"].size(), 2u);

  // Read back (what the report does with a stored summary.json).
  const auto back = ev::intervalsFromJson(summary["confidence_intervals"]);
  ASSERT_TRUE(back.has_value()) << back.error().message;
  ASSERT_EQ(back->rows.size(), ci->rows.size());
  EXPECT_EQ(back->rows[3].pitch.hi_deg, ci->rows[3].pitch.hi_deg);
  EXPECT_EQ(back->rows[2].sensor, "s2");
  ASSERT_EQ(back->comparisons.size(), 2u);
  EXPECT_EQ(back->comparisons[1].roll.lo_deg, ci->comparisons[1].roll.lo_deg);
  EXPECT_EQ(back->params.level_pct, 95.0);
  EXPECT_EQ(ev::summaryTable(r, *back).rows, ev::summaryTable(r, *ci).rows);
  EXPECT_FALSE(ev::intervalsFromJson(nlohmann::json::array()).has_value());
}
