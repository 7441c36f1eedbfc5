// Error bounds: the runtime's compensation bound, the calibrated and uniform bounds of
// train/error_bound.hpp, and their storage in the model file.
#include "gpcomp/train/error_bound.hpp"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "gpcomp/runtime/error.hpp"
#include "gpcomp/runtime/error_bound.hpp"
#include "gpcomp/runtime/model_io.hpp"
#include "gpcomp/runtime/predictor.hpp"
#include "gpcomp/train/exact_gp.hpp"
#include "test_support.hpp"

namespace gpcomp::runtime {
namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

TEST(CompensationErrorBound, ClosedFormWithAWeight) {
  ErrorBound b;
  b.recorded = true;
  b.beta = {2.0, 3.0};
  b.offset = {0.1, 0.0};
  const std::vector<double> mean = {1.0, -2.0}, sd = {0.5, 0.2}, w = {1.0, 0.5};
  // 2 * 0.5 + 0.1 = 1.1 and 3 * 0.2 + 0.5 * 2 = 1.6
  EXPECT_NEAR(compensation_error_bound(b, mean, sd, w), std::sqrt(1.1 * 1.1 + 1.6 * 1.6), 1e-15);
  EXPECT_NEAR(compensation_error_bound(b, mean, sd), std::sqrt(1.1 * 1.1 + 0.6 * 0.6), 1e-15);
  EXPECT_TRUE(std::isnan(compensation_error_bound(b, mean, std::vector<double>{0.5})));
  const std::vector<double> bad = {0.5, std::nan("")};
  EXPECT_TRUE(std::isnan(compensation_error_bound(b, mean, bad)));
  // A weight above 1 over-compensates: |1 - w| |mean| still counts.
  const std::vector<double> over = {1.0, 1.5};
  EXPECT_NEAR(compensation_error_bound(b, mean, sd, over), std::sqrt(1.1 * 1.1 + 1.6 * 1.6), 1e-15);
  const std::vector<double> nan_mean = {std::nan(""), -2.0};
  EXPECT_TRUE(std::isnan(compensation_error_bound(b, nan_mean, sd)));
  b.recorded = false;
  EXPECT_TRUE(std::isnan(compensation_error_bound(b, mean, sd)));
}

// A one-output 1-D model of the posterior at theta on (z, y), standardised = user units.
std::shared_ptr<Model> one_output_model(const Kernel& kernel, const VectorXd& theta, const MatrixXd& z, const VectorXd& y) {
  train::ExactGp gp(kernel, z, y);
  auto model = std::make_shared<Model>();
  model->input_names = {"x"};
  model->input_standardization = Standardization{VectorXd::Zero(z.cols()), VectorXd::Ones(z.cols())};
  model->training_inputs = z;
  model->outputs.push_back(test_support::output_model("y", kernel, theta, 0.0, 1.0, gp.posterior(theta)));
  return model;
}

std::shared_ptr<Model> small_model() {
  const Kernel kernel = Kernel::parse("se", 1);
  MatrixXd z(4, 1);
  z << 0.0, 0.3, 0.6, 1.0;
  return one_output_model(kernel, VectorXd::Constant(3, std::log(0.5)), z, VectorXd::LinSpaced(4, -1.0, 1.0));
}

TEST(CalibratedErrorBound, IsTheEmpiricalQuantileOfTheStandardisedErrors) {
  const auto model = small_model();
  // Ratios |y - mean| / sd = 0.1, 0.2, ..., 1.0 in shuffled order.
  const std::vector<int> order = {7, 2, 9, 0, 4, 1, 8, 3, 6, 5};
  MatrixXd y(10, 1), mean = MatrixXd::Zero(10, 1), sd(10, 1);
  for (Index i = 0; i < 10; ++i) {
    sd(i, 0) = 0.5 + 0.1 * static_cast<double>(i);
    y(i, 0) = (i % 2 == 0 ? 1.0 : -1.0) * 0.1 * (order[static_cast<std::size_t>(i)] + 1) * sd(i, 0);
  }
  const ErrorBound b90 = train::calibrated_error_bound(*model, y, mean, sd, 0.9, "held-out.csv");
  EXPECT_NEAR(b90.beta[0], 0.9, 1e-12);  // the 9th of 10
  EXPECT_EQ(b90.rows, 10);
  EXPECT_EQ(b90.source, "held-out.csv");
  EXPECT_NEAR(train::calibrated_error_bound(*model, y, mean, sd, 0.95, "").beta[0], 1.0, 1e-12);  // ceil(9.5) = 10th
  EXPECT_NEAR(train::calibrated_error_bound(*model, y, mean, sd, 0.05, "").beta[0], 0.1, 1e-12);
  EXPECT_NEAR(train::calibrated_error_bound(*model, y, mean, sd, 0.7, "").beta[0], 0.7, 1e-12);  // 0.7 * 10 rounds up to 7.000000000000001
  MatrixXd bad = y;
  bad(3, 0) = std::nan("");
  EXPECT_NE(test_support::error_message([&] { train::calibrated_error_bound(*model, bad, mean, sd, 0.9, ""); }, ErrorCode::usage), "");
  EXPECT_NEAR(train::error_bound_coverage(*model, b90, y, mean, sd)[0], 0.9, 1e-12);
  EXPECT_NE(test_support::error_message([&] { train::calibrated_error_bound(*model, y, mean, sd, 1.0, ""); }, ErrorCode::usage), "");
  EXPECT_NE(test_support::error_message([&] { train::calibrated_error_bound(*model, y.topRows(0), mean.topRows(0), sd.topRows(0), 0.9, ""); },
                                        ErrorCode::usage),
            "");
}

// The Model overload converts the latent variance to the bound's sigma: latent as it is, an
// observation bound with target_scale^2 noise added.
TEST(CompensationErrorBound, ConvertsTheLatentVarianceToTheBoundsSigma) {
  auto model = small_model();
  model->outputs[0].target_scale = 3.0;
  const double noise = model->outputs[0].noise_variance();  // 0.5, standardised
  model->error_bound.recorded = true;
  model->error_bound.confidence = 0.9;
  model->error_bound.beta = {2.0};
  model->error_bound.offset = {0.25};
  const std::vector<double> mean = {1.0}, latent = {0.04};
  model->error_bound.variance = VarianceKind::latent;
  EXPECT_NEAR(compensation_error_bound(*model, mean, latent), 2.0 * 0.2 + 0.25, 1e-15);
  model->error_bound.variance = VarianceKind::observation;
  EXPECT_NEAR(compensation_error_bound(*model, mean, latent), 2.0 * std::sqrt(0.04 + 9.0 * noise) + 0.25, 1e-14);
  const std::vector<double> negative = {-0.01};
  EXPECT_TRUE(std::isnan(compensation_error_bound(*model, mean, negative)));
  // bound_stddevs, the same conversion for gp-eval, from the observation std.
  MatrixXd observation(1, 1);
  observation << std::sqrt(0.04 + 9.0 * noise);
  model->error_bound.variance = VarianceKind::latent;
  EXPECT_NEAR(train::bound_stddevs(*model, model->error_bound, observation)(0, 0), 0.2, 1e-14);
}

// The theorem's bound is in standardised units: scaling the targets by 10 leaves beta and scales
// the offset by 10; the domain is the training box in user units; a higher confidence costs more.
TEST(UniformErrorBound, ScalesWithTheTargetsAndCoversTheTrainingBox) {
  const auto model = small_model();
  auto scaled = std::make_shared<Model>(*model);
  scaled->outputs[0].target_scale = 10.0;
  scaled->input_standardization = Standardization{VectorXd::Constant(1, 2.0), VectorXd::Constant(1, 4.0)};
  const ErrorBound a = train::uniform_error_bound(*model, 0.99), b = train::uniform_error_bound(*scaled, 0.99);
  EXPECT_EQ(a.beta[0], b.beta[0]);
  EXPECT_NEAR(b.offset[0], 10.0 * a.offset[0], 1e-12 * b.offset[0]);
  EXPECT_GT(a.offset[0], 0.0);
  ASSERT_EQ(b.domain_lower.size(), 1);
  EXPECT_NEAR(b.domain_lower[0], 2.0, 1e-15);        // z = 0 -> x = 2 + 4 * 0
  EXPECT_NEAR(b.domain_upper[0], 6.0, 1e-15);        // z = 1 -> x = 6
  const std::vector<double> inside = {4.0}, outside = {6.5};
  EXPECT_TRUE(error_bound_covers(b, inside));
  EXPECT_FALSE(error_bound_covers(b, outside));
  EXPECT_GT(train::uniform_error_bound(*model, 0.999).beta[0], a.beta[0]);
}

TEST(UniformErrorBound, RefusesModelsOutsideTheTheorem) {
  auto model = small_model();
  model->outputs[0].kernel = Kernel::parse("matern32", 1);
  EXPECT_TRUE(test_support::contains(
      test_support::error_message([&] { train::uniform_error_bound(*model, 0.99); }, ErrorCode::usage), "four derivatives"));
  model = small_model();
  model->method = ModelMethod::vfe;
  EXPECT_TRUE(test_support::contains(
      test_support::error_message([&] { train::uniform_error_bound(*model, 0.99); }, ErrorCode::usage), "exact GPs"));
}

// Functions drawn from the GP prior (where the theorem's assumptions hold exactly), observed
// with noise at 15 points; the bound must hold on the whole grid inside the training box for at
// least `confidence` of the draws, and a bound with beta = 1 must fail on most of them (the check
// has power). The calibrated bound, fitted on some draws' pointwise errors, covers others' at its
// level: the standardised error of the exact posterior is a standard normal.
class UniformErrorBound : public ::testing::TestWithParam<const char*> {};

TEST_P(UniformErrorBound, HoldsOnSamplePathsOfThePrior) {
  const Kernel kernel = Kernel::parse(GetParam(), 1);
  const double noise = 0.01;
  VectorXd theta(3);
  theta << 0.0, std::log(0.2), std::log(noise);
  const Index grid = 141, every = 10;
  MatrixXd x(grid, 1);
  for (Index i = 0; i < grid; ++i) x(i, 0) = static_cast<double>(i) / static_cast<double>(grid - 1);
  MatrixXd k(grid, grid);
  for (Index i = 0; i < grid; ++i) {
    for (Index j = 0; j < grid; ++j) k(i, j) = kernel.evaluate(theta.data(), x.row(i).data(), x.row(j).data());
  }
  k.diagonal().array() += 1e-9;
  const Eigen::LLT<MatrixXd> prior(k);
  ASSERT_EQ(prior.info(), Eigen::Success);
  std::mt19937_64 rng(7);
  std::normal_distribution<double> normal;
  const int draws = 40;
  const double confidence = 0.9;
  int failures = 0, naive_failures = 0;
  std::vector<double> beta_trials;
  MatrixXd held_y, held_mean, held_sd;  // pointwise, for the calibration
  std::vector<double> pooled_y, pooled_mean, pooled_sd;
  for (int draw = 0; draw < draws; ++draw) {
    VectorXd white(grid);
    for (Index i = 0; i < grid; ++i) white[i] = normal(rng);
    const VectorXd f = prior.matrixL() * white;
    const Index n = (grid - 1) / every + 1;
    MatrixXd z(n, 1);
    VectorXd y(n);
    for (Index i = 0; i < n; ++i) {
      z(i, 0) = x(i * every, 0);
      y[i] = f[i * every] + std::sqrt(noise) * normal(rng);
    }
    const auto model = one_output_model(kernel, theta, z, y);
    const ErrorBound bound = train::uniform_error_bound(*model, confidence);
    ASSERT_EQ(bound.variance, VarianceKind::latent);
    ASSERT_GT(bound.beta[0], 1.0);
    beta_trials.push_back(bound.beta[0]);
    Predictor latent(model, VarianceKind::latent);
    bool inside = true, naive_inside = true;
    for (Index i = 0; i < grid; ++i) {
      double mean = 0.0, var = 0.0;
      ASSERT_EQ(latent.predict(x.row(i).data(), &mean, &var), PredictStatus::ok);
      const double error = std::abs(f[i] - mean), sd = std::sqrt(var);
      inside = inside && error <= bound.beta[0] * sd + bound.offset[0];
      naive_inside = naive_inside && error <= sd;
      if (i % every != 0) {  // off the training points: the calibration's held-out rows
        pooled_y.push_back(f[i] + std::sqrt(noise) * normal(rng));
        pooled_mean.push_back(mean);
        pooled_sd.push_back(std::sqrt(var + noise));
      }
    }
    failures += inside ? 0 : 1;
    naive_failures += naive_inside ? 0 : 1;
  }
  std::printf("%s: the uniform bound failed on %d of %d draws (beta %.2f .. %.2f), beta = 1 on %d\n", GetParam(), failures,
              draws, *std::min_element(beta_trials.begin(), beta_trials.end()),
              *std::max_element(beta_trials.begin(), beta_trials.end()), naive_failures);
  // Binomial: at most 1 - confidence of the draws, plus three standard deviations.
  EXPECT_LE(failures, static_cast<int>(draws * (1.0 - confidence) + 3.0 * std::sqrt(draws * confidence * (1.0 - confidence))));
  EXPECT_GE(naive_failures, draws * 3 / 4);
  // Calibrated on the first half of the pooled rows, scored on the second half.
  const Index half = static_cast<Index>(pooled_y.size() / 2);
  const auto column = [](const std::vector<double>& v, Index begin, Index count) {
    return MatrixXd(Eigen::Map<const MatrixXd>(v.data() + begin, count, 1));
  };
  const auto model = small_model();
  const ErrorBound calibrated = train::calibrated_error_bound(*model, column(pooled_y, 0, half), column(pooled_mean, 0, half),
                                                              column(pooled_sd, 0, half), confidence, "");
  EXPECT_NEAR(calibrated.beta[0], 1.6449, 0.1);  // the normal's 90 % two-sided quantile
  const double coverage = train::error_bound_coverage(*model, calibrated, column(pooled_y, half, half), column(pooled_mean, half, half),
                                                      column(pooled_sd, half, half))[0];
  EXPECT_NEAR(coverage, confidence, 0.03);
  std::printf("%s: calibrated beta %.4f on %td rows, coverage %.4f on the other %td\n", GetParam(), calibrated.beta[0], half, coverage, half);
}

INSTANTIATE_TEST_SUITE_P(Kernels, UniformErrorBound, ::testing::Values("se", "matern52"),
                         [](const auto& info) { return std::string(info.param); });

TEST(ErrorBoundFile, RoundTripsAndRejectsBadValues) {
  auto model = small_model();
  model->error_bound = train::uniform_error_bound(*model, 0.95);
  for (const char* extension : {".json", ".cbor"}) {
    const std::string path = testing::TempDir() + "bounded" + extension;
    save_model(*model, path);
    const auto loaded = load_model(path);
    ASSERT_TRUE(loaded->error_bound.recorded);
    EXPECT_EQ(loaded->error_bound.method, ErrorBoundMethod::uniform);
    EXPECT_EQ(loaded->error_bound.variance, VarianceKind::latent);
    EXPECT_EQ(loaded->error_bound.confidence, 0.95);
    EXPECT_EQ(loaded->error_bound.beta, model->error_bound.beta);
    EXPECT_EQ(loaded->error_bound.offset, model->error_bound.offset);
    EXPECT_EQ(loaded->error_bound.grid_spacing, model->error_bound.grid_spacing);
    EXPECT_EQ(loaded->error_bound.source, model->error_bound.source);
  }
  nlohmann::json document = model_to_json(*model);
  const auto refused = [&](const std::function<void(nlohmann::json&)>& edit, const std::string& expected) {
    nlohmann::json copy = document;
    copy.erase("checksum");
    edit(copy["error_bound"]);
    ModelLoadOptions unchecked;
    unchecked.verify_checksum = false;
    const std::string message = test_support::error_message([&] { model_from_json(copy, "m.json", unchecked); }, ErrorCode::bad_model);
    EXPECT_TRUE(test_support::contains(message, expected)) << message;
  };
  refused([](nlohmann::json& b) { b["method"] = "guess"; }, "error_bound.method 'guess' is unknown");
  refused([](nlohmann::json& b) { b["beta"] = {1.0, 2.0}; }, "error_bound.beta has 2 entries, expected 1");
  refused([](nlohmann::json& b) { b["beta"] = {-1.0}; }, "finite and non-negative");
  refused([](nlohmann::json& b) { b["confidence"] = 1.5; }, "confidence is not in (0, 1)");
  refused([](nlohmann::json& b) { b["variance"] = "both"; }, "error_bound.variance 'both' is unknown");
  refused([](nlohmann::json& b) { b["domain"]["lower"] = {2.0}; }, "lower <= upper");
  refused([](nlohmann::json& b) { b["domain"]["upper"] = {1.0, 2.0}; }, "error_bound.domain.upper has 2 entries, expected 1");
  // A bound scales sigma: a model without variances cannot carry one.
  auto mean_only = std::make_shared<Model>(*model);
  mean_only->outputs[0].cholesky.resize(0, 0);
  EXPECT_TRUE(test_support::contains(test_support::error_message([&] { validate_model(*mean_only); }, ErrorCode::bad_model),
                                     "stores no variances"));
}

}  // namespace
}  // namespace gpcomp::runtime
