// Metrics of probabilistic predictions (include/gpcomp/train/metrics.hpp): hand-computed cases for each
// metric, the normal quantile, and the calibration of data drawn from the predictive distribution.
#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "gpcomp/train/metrics.hpp"
#include "gpcomp/runtime/error.hpp"

namespace {

using gpcomp::train::compute_output_metrics;
using gpcomp::ErrorCode;
using gpcomp::train::OutputMetrics;
using gpcomp::train::TrainingMoments;

ErrorCode error_code_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const gpcomp::Error& e) {
    return e.code();
  }
  ADD_FAILURE() << "no gpcomp::Error thrown";
  return ErrorCode::usage;
}

// y = 1 2 3 4, m = 1.5 2 2 5: e = -0.5 0 1 -1; s = 0.3 1 2 0.4: |e|/s = 1.667 0 0.5 2.5.
const std::vector<double> kY = {1.0, 2.0, 3.0, 4.0};
const std::vector<double> kMean = {1.5, 2.0, 2.0, 5.0};
const std::vector<double> kStd = {0.3, 1.0, 2.0, 0.4};

TEST(Metrics, PointErrorsByHand) {
  const OutputMetrics m = compute_output_metrics(kY, kMean, {}, std::nullopt, "r");
  EXPECT_EQ(m.name, "r");
  EXPECT_EQ(m.count, 4u);
  EXPECT_DOUBLE_EQ(m.target_mean, 2.5);
  EXPECT_DOUBLE_EQ(m.target_variance, 1.25);  // (2.25 + 0.25 + 0.25 + 2.25) / 4
  EXPECT_DOUBLE_EQ(m.mse, 0.5625);             // (0.25 + 0 + 1 + 1) / 4
  EXPECT_DOUBLE_EQ(m.rmse, 0.75);
  EXPECT_DOUBLE_EQ(m.mae, 0.625);              // (0.5 + 0 + 1 + 1) / 4
  EXPECT_DOUBLE_EQ(m.max_abs_error, 1.0);
  EXPECT_DOUBLE_EQ(m.smse, 0.45);              // 0.5625 / 1.25
  EXPECT_DOUBLE_EQ(m.r_squared, 0.55);
  EXPECT_DOUBLE_EQ(m.explained_vs_zero, 0.925);  // 1 - 2.25 / (1 + 4 + 9 + 16)
}

TEST(Metrics, WithoutStandardDeviationsTheProbabilisticMetricsAreNaN) {
  const OutputMetrics m = compute_output_metrics(kY, kMean);
  EXPECT_FALSE(m.has_std);
  EXPECT_TRUE(std::isnan(m.nlpd));
  EXPECT_TRUE(std::isnan(m.msll));
  EXPECT_TRUE(std::isnan(m.coverage_1sigma));
  EXPECT_TRUE(std::isnan(m.coverage_2sigma));
  EXPECT_TRUE(std::isnan(m.mean_std));
  EXPECT_TRUE(m.calibration.empty());
  const nlohmann::json j = gpcomp::train::metrics_to_json(m);
  EXPECT_TRUE(j.at("nlpd").is_null());
  EXPECT_TRUE(j.at("msll").is_null());
  EXPECT_FALSE(j.at("has_std").get<bool>());
  EXPECT_DOUBLE_EQ(j.at("rmse").get<double>(), 0.75);
}

TEST(Metrics, NlpdAndMsllByHand) {
  const double two_pi = 2.0 * std::numbers::pi;
  const double nlpd = (0.5 * std::log(two_pi * 0.09) + 0.25 / 0.18 +  //
                       0.5 * std::log(two_pi * 1.0) + 0.0 +          //
                       0.5 * std::log(two_pi * 4.0) + 1.0 / 8.0 +    //
                       0.5 * std::log(two_pi * 0.16) + 1.0 / 0.32) / 4.0;
  // Trivial model N(2, 2): 1/2 log(2 pi 2) + (y - 2)^2 / 4, (y - 2)^2 = 1 0 1 4.
  const double trivial = 0.5 * std::log(two_pi * 2.0) + (1.0 + 0.0 + 1.0 + 4.0) / 4.0 / 4.0;
  const OutputMetrics m = compute_output_metrics(kY, kMean, kStd, TrainingMoments{2.0, 2.0});
  ASSERT_TRUE(m.has_std);
  EXPECT_NEAR(m.nlpd, nlpd, 1e-14);
  EXPECT_NEAR(m.nlpd, 1.7218816665168584, 1e-14);  // the same, evaluated in Python
  EXPECT_NEAR(m.msll, nlpd - trivial, 1e-14);
  EXPECT_NEAR(m.msll, 0.081369543032213, 1e-14);
  EXPECT_DOUBLE_EQ(m.mean_std, 0.925);  // (0.3 + 1 + 2 + 0.4) / 4
  // Without training moments there is no MSLL, the rest stays.
  const OutputMetrics no_training = compute_output_metrics(kY, kMean, kStd);
  EXPECT_TRUE(std::isnan(no_training.msll));
  EXPECT_NEAR(no_training.nlpd, nlpd, 1e-14);
}

TEST(Metrics, CoverageAndCalibrationByHand) {
  // |e|/s = 1.667 0 0.5 2.5.
  const OutputMetrics m = compute_output_metrics(kY, kMean, kStd);
  EXPECT_DOUBLE_EQ(m.coverage_1sigma, 0.5);   // 0 and 0.5
  EXPECT_DOUBLE_EQ(m.coverage_2sigma, 0.75);  // and 1.667
  ASSERT_EQ(m.calibration.size(), gpcomp::train::calibration_levels.size());
  // level: z = Phi^-1((1 + p) / 2) -> points inside
  const std::vector<std::pair<double, double>> expected = {
      {0.1, 0.25},  // z 0.126: 0
      {0.3, 0.25},  // z 0.385: 0
      {0.4, 0.5},   // z 0.524: 0, 0.5
      {0.9, 0.5},   // z 1.645: 1.667 is just outside
      {0.95, 0.75}, // z 1.960
      {0.99, 1.0},  // z 2.576: all
  };
  for (const auto& [level, share] : expected) {
    bool found = false;
    for (const gpcomp::train::CalibrationPoint& c : m.calibration) {
      if (c.nominal == level) {
        EXPECT_DOUBLE_EQ(c.empirical, share) << "level " << level;
        found = true;
      }
    }
    EXPECT_TRUE(found) << "level " << level;
  }
  const nlohmann::json j = gpcomp::train::metrics_to_json(m);
  EXPECT_EQ(j.at("calibration").size(), gpcomp::train::calibration_levels.size());
  EXPECT_NEAR(j.at("coverage_1sigma_nominal").get<double>(), 0.6826894921370859, 1e-15);
  EXPECT_NEAR(j.at("coverage_2sigma_nominal").get<double>(), 0.9544997361036416, 1e-15);
}

TEST(Metrics, ReferencePredictors) {
  const std::vector<double> y = {-1.0, 0.5, 2.0, 3.5};
  // Perfect prediction.
  OutputMetrics m = compute_output_metrics(y, y);
  EXPECT_EQ(m.rmse, 0.0);
  EXPECT_EQ(m.smse, 0.0);
  EXPECT_EQ(m.r_squared, 1.0);
  EXPECT_EQ(m.explained_vs_zero, 1.0);
  // Predicting the test mean (1.25): SMSE 1, R^2 0.
  m = compute_output_metrics(y, std::vector<double>(4, 1.25));
  EXPECT_DOUBLE_EQ(m.smse, 1.0);
  EXPECT_NEAR(m.r_squared, 0.0, 1e-15);
  // Predicting zero, i.e. no compensation: nothing explained.
  m = compute_output_metrics(y, std::vector<double>(4, 0.0));
  EXPECT_EQ(m.explained_vs_zero, 0.0);
  // Twice the residual is as far off as nothing; three times (error -2 y) is 4 times worse.
  m = compute_output_metrics(y, std::vector<double>{-2.0, 1.0, 4.0, 7.0});
  EXPECT_NEAR(m.explained_vs_zero, 0.0, 1e-15);
  m = compute_output_metrics(y, std::vector<double>{-3.0, 1.5, 6.0, 10.5});
  EXPECT_DOUBLE_EQ(m.explained_vs_zero, -3.0);
  // The trivial model of MSLL itself scores exactly 0.
  const std::vector<double> s(4, std::sqrt(2.0));
  m = compute_output_metrics(y, std::vector<double>(4, 0.75), s, TrainingMoments{0.75, 2.0});
  EXPECT_NEAR(m.msll, 0.0, 1e-15);
}

TEST(Metrics, UndefinedRatiosAreNaN) {
  const std::vector<double> constant = {2.0, 2.0, 2.0};
  const OutputMetrics m = compute_output_metrics(constant, std::vector<double>{1.0, 2.0, 3.0});
  EXPECT_TRUE(std::isnan(m.smse));
  EXPECT_TRUE(std::isnan(m.r_squared));
  EXPECT_DOUBLE_EQ(m.explained_vs_zero, 1.0 - 2.0 / 12.0);
  const OutputMetrics zero = compute_output_metrics(std::vector<double>(3, 0.0), std::vector<double>(3, 0.0));
  EXPECT_TRUE(std::isnan(zero.explained_vs_zero));
  EXPECT_TRUE(gpcomp::train::metrics_to_json(zero).at("explained_vs_zero").is_null());
}

TEST(Metrics, BadInputThrows) {
  const std::vector<double> two = {1.0, 2.0};
  const std::vector<double> three = {1.0, 2.0, 3.0};
  EXPECT_EQ(error_code_of([&] { compute_output_metrics(two, three); }), ErrorCode::usage);
  EXPECT_EQ(error_code_of([&] { compute_output_metrics(two, two, three); }), ErrorCode::usage);
  EXPECT_EQ(error_code_of([&] { compute_output_metrics({}, {}); }), ErrorCode::too_few_rows);
  const std::vector<double> with_nan = {1.0, std::numeric_limits<double>::quiet_NaN()};
  EXPECT_EQ(error_code_of([&] { compute_output_metrics(with_nan, two); }), ErrorCode::non_finite);
  EXPECT_EQ(error_code_of([&] { compute_output_metrics(two, with_nan); }), ErrorCode::non_finite);
  EXPECT_EQ(error_code_of([&] { compute_output_metrics(two, two, with_nan); }), ErrorCode::non_finite);
  EXPECT_EQ(error_code_of([&] { compute_output_metrics(two, two, std::vector<double>{1.0, 0.0}); }),
            ErrorCode::bad_parameter);
  EXPECT_EQ(error_code_of([&] { compute_output_metrics(two, two, two, TrainingMoments{0.0, 0.0}); }),
            ErrorCode::bad_parameter);
  try {
    compute_output_metrics(two, two, std::vector<double>{1.0, -1.0}, std::nullopt, "tau2");
    ADD_FAILURE() << "no error for a negative standard deviation";
  } catch (const gpcomp::Error& e) {
    EXPECT_NE(std::string(e.what()).find("'tau2'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("point 1"), std::string::npos) << e.what();
  }
}

TEST(NormalQuantile, KnownValues) {
  // Reference values: Python's statistics.NormalDist().inv_cdf (Wichura's AS 241), themselves off
  // by up to a few ulps (at p = 0.95 by 4; checked against long-double erfcl), hence 2e-15.
  const std::vector<std::pair<double, double>> table = {
      {0.55, 0.12566134685507413}, {0.6, 0.2533471031357998},  {0.65, 0.3853204664075676},
      {0.7, 0.5244005127080407},   {0.75, 0.6744897501960817}, {0.8, 0.8416212335729144},
      {0.85, 1.0364333894937894},  {0.9, 1.2815515655446008},  {0.95, 1.6448536269514715},
      {0.975, 1.9599639845400536}, {0.995, 2.5758293035489},
  };
  for (const auto& [p, x] : table) {
    EXPECT_NEAR(gpcomp::train::normal_quantile(p), x, 2e-15 * std::max(1.0, x)) << "p " << p;
    EXPECT_NEAR(gpcomp::train::normal_quantile(1.0 - p), -x, 4e-15) << "p " << 1.0 - p;
  }
  EXPECT_EQ(gpcomp::train::normal_quantile(0.5), 0.0);
  EXPECT_EQ(gpcomp::train::normal_quantile(0.0), -std::numeric_limits<double>::infinity());
  EXPECT_EQ(gpcomp::train::normal_quantile(1.0), std::numeric_limits<double>::infinity());
  EXPECT_TRUE(std::isnan(gpcomp::train::normal_quantile(-0.1)));
  EXPECT_TRUE(std::isnan(gpcomp::train::normal_quantile(1.5)));
  EXPECT_TRUE(std::isnan(gpcomp::train::normal_quantile(std::numeric_limits<double>::quiet_NaN())));
}

TEST(NormalQuantile, InvertsTheCdfIntoTheTails) {
  for (double p : {1e-300, 1e-100, 1e-30, 1e-12, 1e-6, 1e-3, 0.01, 0.02, 0.02425, 0.03, 0.1, 0.25, 0.4, 0.49}) {
    const double x = gpcomp::train::normal_quantile(p);
    EXPECT_NEAR(gpcomp::train::normal_cdf(x) / p, 1.0, 1e-13) << "p " << p;
  }
  for (int i = 1; i < 1000; ++i) {
    const double p = i / 1000.0;
    EXPECT_NEAR(gpcomp::train::normal_cdf(gpcomp::train::normal_quantile(p)), p, 4e-16) << "p " << p;
    // Symmetry, up to the rounding of 1 - p.
    EXPECT_NEAR(gpcomp::train::normal_quantile(1.0 - p), -gpcomp::train::normal_quantile(p), 1e-14) << "p " << p;
  }
}

TEST(NormalQuantile, IntervalCoverage) {
  EXPECT_NEAR(gpcomp::train::normal_interval_coverage(1.0), 0.6826894921370859, 1e-15);
  EXPECT_NEAR(gpcomp::train::normal_interval_coverage(2.0), 0.9544997361036416, 1e-15);
  for (double p : gpcomp::train::calibration_levels) {
    EXPECT_NEAR(gpcomp::train::normal_interval_coverage(gpcomp::train::normal_quantile(0.5 * (1.0 + p))), p, 1e-15);
  }
}

// Data drawn from the predictive distributions themselves: coverage at every level is nominal up
// to sampling error (binomial sd <= 0.0011 for 200000 points; the tolerance is 4.5 of them).
TEST(Metrics, CalibrationOfDataDrawnFromThePredictionIsNominal) {
  const std::size_t n = 200000;
  std::mt19937_64 rng(20240605);
  std::uniform_real_distribution<double> mean_draw(-3.0, 3.0), std_draw(0.05, 2.0);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::vector<double> y(n), mean(n), s(n), overconfident(n);
  for (std::size_t i = 0; i < n; ++i) {
    mean[i] = mean_draw(rng);
    s[i] = std_draw(rng);
    y[i] = mean[i] + s[i] * noise(rng);
    overconfident[i] = 0.5 * s[i];
  }
  const OutputMetrics m = compute_output_metrics(y, mean, s, TrainingMoments{0.0, 4.0});
  EXPECT_NEAR(m.coverage_1sigma, 0.6826894921370859, 0.005);
  EXPECT_NEAR(m.coverage_2sigma, 0.9544997361036416, 0.005);
  for (const gpcomp::train::CalibrationPoint& c : m.calibration) EXPECT_NEAR(c.empirical, c.nominal, 0.005) << c.nominal;
  // E[NLPD] = E[log s] + (1 + log 2 pi) / 2 for the true predictive distribution.
  double mean_log_s = 0.0;
  for (double v : s) mean_log_s += std::log(v) / static_cast<double>(n);
  EXPECT_NEAR(m.nlpd, mean_log_s + 0.5 * (1.0 + std::log(2.0 * std::numbers::pi)), 0.01);
  EXPECT_LT(m.msll, 0.0);  // far better than N(0, 4)

  // Intervals half as wide: coverage below nominal everywhere, and a worse NLPD.
  const OutputMetrics o = compute_output_metrics(y, mean, overconfident);
  for (std::size_t k = 0; k < o.calibration.size(); ++k) {
    EXPECT_LT(o.calibration[k].empirical, o.calibration[k].nominal - 0.02) << o.calibration[k].nominal;
  }
  EXPECT_GT(o.nlpd, m.nlpd);
  EXPECT_NEAR(o.coverage_1sigma, gpcomp::train::normal_interval_coverage(0.5), 0.005);
}

}  // namespace
