// Bootstrap confidence intervals of the evaluation tables (core/evaluation/bootstrap.hpp):
// the statistic is the table's RMSE, the draws are seeded, and over many seeds the intervals
// contain the long-run value in about the nominal share.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/evaluation/aggregation.hpp"
#include "core/evaluation/bootstrap.hpp"
#include "core/evaluation/evaluation_tables.hpp"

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
    for (const double mu : m.mu) a += std::sqrt(mu * mu + m.sd_rep * m.sd_rep + m.sd_step * m.sd_step);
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

// Coverage of the nominal 95 % percentile interval over 400 seeds: the share of seeds whose
// interval contains the long-run value (the table's RMSE with infinitely many repetitions).
// Measured with this model and these seeds (printed by the test):
//   Repetitions aggregation: 5 repetitions 0.840, 20 repetitions 0.940;
//   Steps aggregation:       5 repetitions 0.573, 20 repetitions 0.845.
// The percentile bootstrap treats the repetitions at hand as the population, so with few of them
// it is too narrow: for a mean of n values (Repetitions) it covers about what a normal interval
// of width z * sqrt((n-1)/n) with the sample STD does, about 83 % for n = 5 and 93 % for n = 20.
// The Steps aggregation (the default; the mean over steps of sqrt(mean over repetitions of
// e^2)) is in addition biased low with few repetitions (E sqrt(x) < sqrt(E x)), and the bias
// does not shrink with the number of steps while the interval does: with noise-dominated step
// errors as here it covers well under the nominal share. The bands below are those measured
// values with room for the seeds' own scatter (+-2.5 % at 400 seeds); they fail when the
// intervals become much narrower or wider than a percentile bootstrap gives.
TEST(Bootstrap, CoverageOverSeedsWith5And20Repetitions) {
  const ErrorModel m = model20();
  struct Band {
    ev::Aggregation mode;
    double lo5, hi5, lo20, hi20;
  };
  for (const Band& b : {Band{ev::Aggregation::Repetitions, 0.76, 0.90, 0.89, 0.975},
                        Band{ev::Aggregation::Steps, 0.48, 0.68, 0.78, 0.91}}) {
    const double c5 = coverage(m, b.mode, 5, 400);
    const double c20 = coverage(m, b.mode, 20, 400);
    std::printf("coverage (%s): 5 repetitions %.3f, 20 repetitions %.3f (nominal 0.95)\n",
                ev::aggregationName(b.mode), c5, c20);
    EXPECT_GT(c5, b.lo5) << ev::aggregationName(b.mode);
    EXPECT_LT(c5, b.hi5) << ev::aggregationName(b.mode);
    EXPECT_GT(c20, b.lo20) << ev::aggregationName(b.mode);
    EXPECT_LT(c20, b.hi20) << ev::aggregationName(b.mode);
    EXPECT_GT(c20, c5) << ev::aggregationName(b.mode);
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
  const double diff = ev::tableRmse(a, ev::Aggregation::Steps) - ev::tableRmse(b, ev::Aggregation::Steps);
  EXPECT_LT(diff, 0.0);
  EXPECT_LT(d.lo_deg, diff);
  EXPECT_GT(d.hi_deg, diff);
  EXPECT_LT(d.hi_deg, 0.0);  // a is better, and the interval says so
  EXPECT_LT(d.hi_deg - d.lo_deg, 0.5 * (ia.hi_deg - ia.lo_deg));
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

  nlohmann::json summary = {{"tables", nlohmann::json::array({{{"sensor", "s1"}, {"filter", "mahony"}}})}};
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
