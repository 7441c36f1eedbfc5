// Runs of a log, the autocorrelation time of a residual, and thinning (train/time_series.hpp).
#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "gpcomp/runtime/error.hpp"
#include "gpcomp/train/time_series.hpp"
#include "test_support.hpp"

namespace {

using gpcomp::ErrorCode;
using gpcomp::test_support::contains;
using gpcomp::test_support::error_message;
using gpcomp::train::TimeRuns;

Eigen::VectorXd vector(std::vector<double> values) { return Eigen::Map<Eigen::VectorXd>(values.data(), static_cast<Eigen::Index>(values.size())); }

TEST(TimeRuns, CutAtLabelsBackwardStepsAndGaps) {
  // Two labels; inside the first a logger restart (time drops), inside the second a gap of 5 steps.
  const Eigen::VectorXd time = vector({0.0, 0.01, 0.02, 0.0, 0.01, 0.0, 0.01, 0.02, 0.07, 0.08});
  const Eigen::VectorXd labels = vector({1, 1, 1, 1, 1, 2, 2, 2, 2, 2});
  const TimeRuns runs = gpcomp::train::time_runs(time, labels);
  ASSERT_EQ(runs.runs.size(), 4u);
  const std::vector<std::pair<Eigen::Index, Eigen::Index>> expected = {{0, 3}, {3, 5}, {5, 8}, {8, 10}};
  for (std::size_t r = 0; r < expected.size(); ++r) {
    EXPECT_EQ(runs.runs[r].begin, expected[r].first) << "run " << r;
    EXPECT_EQ(runs.runs[r].end, expected[r].second) << "run " << r;
  }
  EXPECT_NEAR(runs.step, 0.01, 1e-15);
  // Without labels the drops and the gap alone cut the same four runs.
  const TimeRuns unlabelled = gpcomp::train::time_runs(time, Eigen::VectorXd());
  EXPECT_EQ(unlabelled.runs.size(), 4u);
  // A step of 1.5 median steps is no gap at the default factor 2, one at 1.2.
  const Eigen::VectorXd uneven = vector({0.0, 1.0, 2.0, 3.5, 4.5, 5.5});
  EXPECT_EQ(gpcomp::train::time_runs(uneven, Eigen::VectorXd()).runs.size(), 1u);
  EXPECT_EQ(gpcomp::train::time_runs(uneven, Eigen::VectorXd(), 1.2).runs.size(), 2u);
}

TEST(TimeRuns, RefuseWhatTheyCannotRead) {
  EXPECT_TRUE(contains(error_message([] { gpcomp::train::time_runs(vector({0.0, 1.0}), vector({1.0})); }, ErrorCode::usage),
                       "1 run labels for 2 rows"));
  EXPECT_TRUE(contains(error_message([] { gpcomp::train::time_runs(vector({0.0, NAN}), Eigen::VectorXd()); }, ErrorCode::usage),
                       "not finite"));
  EXPECT_TRUE(contains(error_message([] { gpcomp::train::time_runs(vector({0.0, 1.0}), Eigen::VectorXd(), 1.0); }, ErrorCode::usage),
                       "gap factor"));
}

// An AR(1) series, r_i = phi r_{i-1} + e_i, has rho(k) = phi^k: with phi = 0.7 and threshold 0.1,
// rho(6) = 0.118 and rho(7) = 0.082, so the autocorrelation time is 7 steps. Four runs of 50 000
// rows, each started afresh, 1 ms apart.
TEST(AutocorrelationTime, IsTheFirstLagBelowTheThresholdOfAnAr1Series) {
  const double phi = 0.7;
  const Eigen::Index per_run = 50000, run_count = 4;
  Eigen::VectorXd r(per_run * run_count), time(per_run * run_count);
  std::mt19937_64 rng(7);
  std::normal_distribution<double> normal;
  for (Eigen::Index run = 0; run < run_count; ++run) {
    double value = normal(rng) / std::sqrt(1.0 - phi * phi);  // stationary from the first row
    for (Eigen::Index i = 0; i < per_run; ++i) {
      if (i > 0) value = phi * value + normal(rng);
      r[run * per_run + i] = value + 3.0;  // a mean the estimator must remove
      time[run * per_run + i] = 1e-3 * static_cast<double>(i);
    }
  }
  const TimeRuns runs = gpcomp::train::time_runs(time, Eigen::VectorXd());
  ASSERT_EQ(runs.runs.size(), 4u);
  const auto tau = gpcomp::train::autocorrelation_time(r, runs);
  EXPECT_TRUE(tau.reached);
  EXPECT_EQ(tau.steps, 7);
  EXPECT_NEAR(tau.seconds, 0.007, 1e-12);
  ASSERT_EQ(tau.rho.size(), 8u);
  for (int k = 1; k <= 7; ++k) EXPECT_NEAR(tau.rho[static_cast<std::size_t>(k)], std::pow(phi, k), 0.02) << "lag " << k;
  // White noise falls below at the first lag; a strict threshold may never be reached.
  Eigen::VectorXd white(20000);
  for (Eigen::Index i = 0; i < white.size(); ++i) white[i] = normal(rng);
  const auto white_tau = gpcomp::train::autocorrelation_time(white, gpcomp::train::time_runs(time.head(20000), Eigen::VectorXd()));
  EXPECT_EQ(white_tau.steps, 1);
  const auto never = gpcomp::train::autocorrelation_time(r, runs, -0.5, 20);
  EXPECT_FALSE(never.reached);
  EXPECT_EQ(never.steps, 21);
}

// Pairs across a run boundary do not count: two runs, each a constant of opposite sign around a
// zero mean, are perfectly correlated inside (rho = 1 at every lag a run holds) and never below.
TEST(AutocorrelationTime, PoolsPairsInsideRunsOnly) {
  Eigen::VectorXd r(200), time(200);
  for (Eigen::Index i = 0; i < 200; ++i) {
    r[i] = i < 100 ? 1.0 : -1.0;
    time[i] = 0.01 * static_cast<double>(i % 100);
  }
  const TimeRuns runs = gpcomp::train::time_runs(time, Eigen::VectorXd());
  ASSERT_EQ(runs.runs.size(), 2u);
  const auto tau = gpcomp::train::autocorrelation_time(r, runs, 0.1, 30);
  EXPECT_FALSE(tau.reached);
  for (double rho : tau.rho) EXPECT_NEAR(rho, 1.0, 1e-12);
  EXPECT_EQ(gpcomp::train::autocorrelation_time(Eigen::VectorXd::Constant(200, 2.0), runs).steps, 1);
}

TEST(AutocorrelationTime, RefusesRunsPastTheResidualAndThresholdsOutsideMinusOneToOne) {
  const TimeRuns runs = gpcomp::train::time_runs(vector({0.0, 1.0, 2.0, 3.0}), Eigen::VectorXd());
  EXPECT_TRUE(contains(error_message([&] { gpcomp::train::autocorrelation_time(vector({1.0, 2.0}), runs); }, ErrorCode::usage),
                       "the runs cover 4 rows, the residual has 2"));
  for (const double threshold : {1.0, -1.0, std::nan("")}) {
    EXPECT_TRUE(contains(error_message([&] { gpcomp::train::autocorrelation_time(vector({1.0, 2.0, 0.0, 1.0}), runs, threshold); },
                                       ErrorCode::usage),
                         "the threshold must be in (-1, 1)"))
        << threshold;
  }
}

TEST(ThinRows, RefusesANanSpacingAndRunsPastTheTimeColumn) {
  const TimeRuns runs = gpcomp::train::time_runs(vector({0.0, 1.0, 2.0}), Eigen::VectorXd());
  EXPECT_TRUE(contains(error_message([&] { gpcomp::train::thin_rows(vector({0.0, 1.0, 2.0}), runs, NAN); }, ErrorCode::usage),
                       "the spacing is not a number"));
  EXPECT_TRUE(contains(error_message([&] { gpcomp::train::thin_rows(vector({0.0, 1.0}), runs, 1.0); }, ErrorCode::usage),
                       "a run ends past the time column"));
}

TEST(ThinRows, KeepsRowsASpacingApartInsideEachRun) {
  // 1 kHz times written as decimals (k * 0.001 rounds): every 4th row at 4 ms, from each run's start.
  Eigen::VectorXd time(30);
  for (Eigen::Index i = 0; i < 30; ++i) time[i] = static_cast<double>(i % 15) * 0.001;
  const TimeRuns runs = gpcomp::train::time_runs(time, Eigen::VectorXd());
  ASSERT_EQ(runs.runs.size(), 2u);
  const std::vector<Eigen::Index> kept = gpcomp::train::thin_rows(time, runs, 0.004);
  EXPECT_EQ(kept, (std::vector<Eigen::Index>{0, 4, 8, 12, 15, 19, 23, 27}));
  EXPECT_EQ(gpcomp::train::thin_rows(time, runs, 0.0).size(), 30u);
  EXPECT_EQ(gpcomp::train::thin_rows(time, runs, 1.0), (std::vector<Eigen::Index>{0, 15}));
}

}  // namespace

namespace {

// The crossing is linear between the last lag above the threshold and the first below it:
// rho = 1, 0.5, 0.05 at 10 ms steps crosses 0.1 at 10 ms x (1 + 0.4 / 0.45).
TEST(TimeSeries, TheCrossingTimeInterpolatesBetweenTheLagsEitherSide) {
  gpcomp::train::AutocorrelationTime a;
  a.steps = 2;
  a.seconds = 0.02;
  a.reached = true;
  a.rho = {1.0, 0.5, 0.05};
  EXPECT_NEAR(gpcomp::train::crossing_time(a), 0.01 * (1.0 + 0.4 / 0.45), 1e-15);
  EXPECT_NEAR(gpcomp::train::crossing_time(a, 0.5), 0.01, 1e-15);  // on the lag above
  a.reached = false;
  EXPECT_EQ(gpcomp::train::crossing_time(a), 0.02);
  // White noise crosses within the first step: thinning by it keeps every row.
  a = {1, 0.01, true, {1.0, 0.0}};
  EXPECT_NEAR(gpcomp::train::crossing_time(a), 0.009, 1e-15);
}

}  // namespace
