// Closed-form leave-one-out of the exact GP (Rasmussen & Williams sec. 5.4.2): means and
// variances against brute-force refits on N - 1 rows, L_LOO against the sum of the refits' log
// densities, its analytic gradient against finite differences, and bit-identical results.
#include "gpcomp/train/exact_gp.hpp"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cctype>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "gpcomp/runtime/error.hpp"
#include "gpcomp/runtime/kernel.hpp"
#include "test_support.hpp"

namespace gpcomp::train {
using runtime::Kernel;
using runtime::gp_parameter_names;

namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;
using RowMajorMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

const double kLog2Pi = std::log(2.0 * std::numbers::pi);

using test_support::random_normal;

// Kernel log parameters in [-0.7, 0.7], log noise variance in [log 0.02, log 0.3].
VectorXd random_gp_parameters(const Kernel& kernel, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-0.7, 0.7);
  std::uniform_real_distribution<double> noise(std::log(0.02), std::log(0.3));
  VectorXd theta(kernel.parameter_count() + 1);
  for (Index p = 0; p + 1 < theta.size(); ++p) theta[p] = u(rng);
  theta[theta.size() - 1] = noise(rng);
  return theta;
}

// Targets with structure (a smooth function plus noise), so the LOO predictions are informative.
VectorXd smooth_targets(const MatrixXd& z, unsigned seed) {
  const VectorXd noise = random_normal(z.rows(), 1, seed).col(0);
  VectorXd y(z.rows());
  for (Index i = 0; i < z.rows(); ++i) y[i] = std::sin(z(i, 0)) + 0.5 * z.row(i).sum() + 0.2 * noise[i];
  return y;
}

using test_support::test_name;

// The predictive distribution of a noisy observation at row i of z from a GP trained on all
// other rows, at the same hyperparameters: a genuine refit on N - 1 rows, then
//   mean = k*^T Ky^-1 y,   var = k(x, x) - k*^T Ky^-1 k* + s_n^2,
// with k* and k(x, x) from Kernel::evaluate pair by pair and Ky^-1 through an Eigen LLT of
// the refit's own Ky (independent of the closed form and of dpotri).
struct Prediction {
  double mean = 0.0;
  double variance = 0.0;
};

Prediction brute_force_loo(const Kernel& kernel, const VectorXd& theta, const MatrixXd& z, const VectorXd& y, Index i) {
  const Index n = z.rows();
  MatrixXd rest(n - 1, z.cols());
  VectorXd rest_y(n - 1);
  for (Index r = 0, k = 0; r < n; ++r) {
    if (r == i) continue;
    rest.row(k) = z.row(r);
    rest_y[k] = y[r];
    ++k;
  }
  // The refit's posterior from ExactGp on the N - 1 rows.
  ExactGp refit(kernel, rest, rest_y);
  const ExactPosterior post = refit.posterior(theta);
  EXPECT_EQ(post.jitter, 0.0);

  const RowMajorMatrix rows = rest;
  const Eigen::RowVectorXd x = z.row(i);
  VectorXd k_star(n - 1);
  for (Index r = 0; r < n - 1; ++r) k_star[r] = kernel.evaluate(theta.data(), x.data(), rows.row(r).data());
  const double k_xx = kernel.evaluate(theta.data(), x.data(), x.data());
  const double noise = std::exp(theta[theta.size() - 1]);

  MatrixXd ky(n - 1, n - 1);
  for (Index a = 0; a < n - 1; ++a)
    for (Index b = 0; b < n - 1; ++b) ky(a, b) = kernel.evaluate(theta.data(), rows.row(a).data(), rows.row(b).data());
  ky.diagonal().array() += noise;
  const Eigen::LLT<MatrixXd> llt(ky);
  EXPECT_EQ(llt.info(), Eigen::Success);

  Prediction p;
  p.mean = k_star.dot(post.alpha);
  // Cross-check the refit's alpha against the independent solve.
  EXPECT_LT((post.alpha - llt.solve(rest_y)).norm(), 1e-10 * (1.0 + post.alpha.norm()));
  p.variance = k_xx - k_star.dot(llt.solve(k_star)) + noise;
  return p;
}

// ---------------------------------------------------------------- closed form vs refits

class LooVsRefit : public ::testing::TestWithParam<const char*> {};

TEST_P(LooVsRefit, MeansVariancesAndLogProbabilityMatchBruteForce) {
  const int d = 2;
  const Index n = 25;
  const Kernel kernel = Kernel::parse(GetParam(), d);
  const MatrixXd z = random_normal(n, d, 201);
  const VectorXd y = smooth_targets(z, 202);
  ExactGp gp(kernel, z, y);
  for (unsigned trial = 0; trial < 2; ++trial) {
    SCOPED_TRACE("trial " + std::to_string(trial));
    const VectorXd theta = random_gp_parameters(kernel, 210 + trial);
    const LooResult loo = gp.leave_one_out(theta);
    ASSERT_EQ(loo.means.size(), n);
    ASSERT_EQ(loo.variances.size(), n);
    EXPECT_EQ(loo.jitter, 0.0);
    double expected_log_probability = 0.0;
    for (Index i = 0; i < n; ++i) {
      const Prediction p = brute_force_loo(kernel, theta, z, y, i);
      // var is a difference of O(1) terms; the mean is O(|y|).
      EXPECT_NEAR(loo.means[i], p.mean, 1e-9 * (1.0 + std::abs(p.mean))) << "row " << i;
      EXPECT_NEAR(loo.variances[i], p.variance, 1e-9 * p.variance) << "row " << i;
      EXPECT_GT(loo.variances[i], std::exp(theta[theta.size() - 1])) << "row " << i << ": below the noise";
      const double r = y[i] - p.mean;
      expected_log_probability += -0.5 * std::log(p.variance) - 0.5 * r * r / p.variance - 0.5 * kLog2Pi;
    }
    EXPECT_NEAR(loo.log_predictive_probability, expected_log_probability, 1e-9 * std::abs(expected_log_probability));
    // The objective reports the same value, with or without its gradient.
    const LmlEvaluation value_only = gp.loo_log_probability(theta, false);
    const LmlEvaluation with_gradient = gp.loo_log_probability(theta, true);
    ASSERT_TRUE(value_only.ok) << value_only.failure;
    ASSERT_TRUE(with_gradient.ok) << with_gradient.failure;
    EXPECT_EQ(value_only.value, loo.log_predictive_probability);
    EXPECT_EQ(with_gradient.value, value_only.value);
    EXPECT_EQ(value_only.gradient.size(), 0);
    // And the LML path is unaffected by the LOO calls on the same object.
    ExactGp fresh(kernel, z, y);
    EXPECT_EQ(gp.log_marginal_likelihood(theta, true).value, fresh.log_marginal_likelihood(theta, true).value);
  }
}

INSTANTIATE_TEST_SUITE_P(Kernels, LooVsRefit,
                         ::testing::Values("se_ard", "matern32_ard", "rq", "se_ard + linear", "se_ard * linear"),
                         [](const ::testing::TestParamInfo<const char*>& info) { return test_name(info.param); });

// One training row: its LOO prediction is the prior, N(0, k(x, x) + s_n^2).
TEST(Loo, SingleRowGivesThePrior) {
  const Kernel kernel = Kernel::parse("se", 1);
  const MatrixXd z = (MatrixXd(1, 1) << 0.3).finished();
  const VectorXd y = (VectorXd(1) << 1.7).finished();
  const VectorXd theta = (VectorXd(3) << std::log(2.0), 0.0, std::log(0.1)).finished();
  ExactGp gp(kernel, z, y);
  const LooResult loo = gp.leave_one_out(theta);
  EXPECT_NEAR(loo.means[0], 0.0, 1e-15);
  EXPECT_NEAR(loo.variances[0], 2.1, 1e-14);
  EXPECT_NEAR(loo.log_predictive_probability, -0.5 * std::log(2.1) - 0.5 * 1.7 * 1.7 / 2.1 - 0.5 * kLog2Pi, 1e-14);
  // d/dlog s2 and d/dlog s_n^2 in closed form: with v = s2 + n, dL/dv = -1/(2v) + y^2/(2 v^2).
  const LmlEvaluation e = gp.loo_log_probability(theta, true);
  ASSERT_TRUE(e.ok) << e.failure;
  const double v = 2.1, dl_dv = -0.5 / v + 0.5 * 1.7 * 1.7 / (v * v);
  EXPECT_NEAR(e.gradient[0], 2.0 * dl_dv, 1e-14);
  EXPECT_NEAR(e.gradient[1], 0.0, 1e-15);  // no distances with one row
  EXPECT_NEAR(e.gradient[2], 0.1 * dl_dv, 1e-14);
}

// ---------------------------------------------------------------- gradient vs finite differences

class LooGradient : public ::testing::TestWithParam<const char*> {};

// Central differences with one Richardson step, fd = (4 D(h/2) - D(h)) / 3, as for the LML.
TEST_P(LooGradient, MatchesCentralFiniteDifferences) {
  const int d = 3;
  const Index n = 30;
  const Kernel kernel = Kernel::parse(GetParam(), d);
  const MatrixXd z = random_normal(n, d, 301);
  const VectorXd y = smooth_targets(z, 302);
  ExactGp gp(kernel, z, y);
  const std::vector<std::string> names = gp_parameter_names(kernel);
  for (unsigned trial = 0; trial < 3; ++trial) {
    const VectorXd theta = random_gp_parameters(kernel, 310 + trial);
    const LmlEvaluation eval = gp.loo_log_probability(theta, true);
    ASSERT_TRUE(eval.ok) << eval.failure;
    ASSERT_EQ(eval.gradient.size(), gp.parameter_count());
    EXPECT_EQ(eval.jitter, 0.0);
    const auto loo = [&](const VectorXd& t) {
      const LmlEvaluation e = gp.loo_log_probability(t, false);
      EXPECT_TRUE(e.ok) << e.failure;
      EXPECT_EQ(e.jitter, 0.0);
      return e.value;
    };
    const double norm = eval.gradient.norm();
    ASSERT_GT(norm, 0.0);
    for (Index p = 0; p < theta.size(); ++p) {
      const double h = 2e-3;
      const double fd = test_support::richardson_derivative(loo, theta, p, h);
      const double g = eval.gradient[p];
      const double err = std::abs(g - fd) / std::max(std::abs(g), 1e-2 * norm);
      EXPECT_LT(err, 1e-6) << GetParam() << " trial " << trial << " " << names[p] << ": analytic " << g << " fd "
                           << fd << " |grad| " << norm;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Kernels, LooGradient,
                         ::testing::Values("se_ard", "matern52_ard", "se_ard + linear", "rq_ard",
                                           "(se_ard + linear) * rq"),
                         [](const ::testing::TestParamInfo<const char*>& info) { return test_name(info.param); });

// The gradient in R&W's form (eq. 5.13), term by term with Z_p = Ky^-1 dKy/dtheta_p, the
// derivative matrices taken by finite differences of the kernel matrix: checks the contraction
// W' against the textbook expression rather than only against the value.
TEST(Loo, GradientEqualsRasmussenWilliamsEquation513) {
  const int d = 2;
  const Index n = 20;
  const Kernel kernel = Kernel::parse("matern52_ard + linear", d);
  const MatrixXd z = random_normal(n, d, 401);
  const VectorXd y = smooth_targets(z, 402);
  const VectorXd theta = random_gp_parameters(kernel, 403);
  const RowMajorMatrix rows = z;
  const auto ky = [&](const VectorXd& t) {
    MatrixXd k(n, n);
    for (Index a = 0; a < n; ++a)
      for (Index b = 0; b < n; ++b) k(a, b) = kernel.evaluate(t.data(), rows.row(a).data(), rows.row(b).data());
    k.diagonal().array() += std::exp(t[t.size() - 1]);
    return k;
  };
  const MatrixXd inverse = ky(theta).llt().solve(MatrixXd::Identity(n, n));
  const VectorXd alpha = inverse * y;
  ExactGp gp(kernel, z, y);
  const LmlEvaluation eval = gp.loo_log_probability(theta, true);
  ASSERT_TRUE(eval.ok) << eval.failure;
  for (Index p = 0; p < theta.size(); ++p) {
    const double h = 1e-4;
    VectorXd plus = theta, minus = theta;
    plus[p] += h;
    minus[p] -= h;
    const MatrixXd dk = (ky(plus) - ky(minus)) / (2.0 * h);
    const MatrixXd zp = inverse * dk;
    const VectorXd z_alpha = zp * alpha;
    const MatrixXd z_inverse = zp * inverse;
    double expected = 0.0;
    for (Index i = 0; i < n; ++i) {
      const double c = inverse(i, i);
      expected += (alpha[i] * z_alpha[i] - 0.5 * (1.0 + alpha[i] * alpha[i] / c) * z_inverse(i, i)) / c;
    }
    EXPECT_NEAR(eval.gradient[p], expected, 1e-6 * (1.0 + std::abs(expected))) << "parameter " << p;
  }
}

// ---------------------------------------------------------------- determinism

TEST(Loo, BitIdenticalForAnyThreadCountAndRepeatedCalls) {
  const int d = 3;
  const Index n = 200;
  const MatrixXd z = random_normal(n, d, 501);
  const VectorXd y = smooth_targets(z, 502);
  for (const char* spec : {"se_ard", "(se_ard + linear) * rq"}) {
    SCOPED_TRACE(spec);
    const Kernel kernel = Kernel::parse(spec, d);
    const VectorXd theta = random_gp_parameters(kernel, 503);
    LmlEvaluation first;
    LooResult first_loo;
    for (const int threads : {1, 2, 5}) {
      ExactGpOptions options;
      options.threads = threads;
      ExactGp gp(kernel, z, y, options);
      for (int repeat = 0; repeat < 2; ++repeat) {
        const LmlEvaluation e = gp.loo_log_probability(theta, true);
        const LooResult loo = gp.leave_one_out(theta);
        ASSERT_TRUE(e.ok) << e.failure;
        if (threads == 1 && repeat == 0) {
          first = e;
          first_loo = loo;
          continue;
        }
        EXPECT_EQ(e.value, first.value) << "threads " << threads;
        ASSERT_EQ(e.gradient.size(), first.gradient.size());
        for (Index p = 0; p < e.gradient.size(); ++p) {
          EXPECT_EQ(e.gradient[p], first.gradient[p]) << "threads " << threads << " parameter " << p;
        }
        EXPECT_TRUE((loo.means.array() == first_loo.means.array()).all()) << "threads " << threads;
        EXPECT_TRUE((loo.variances.array() == first_loo.variances.array()).all()) << "threads " << threads;
      }
    }
  }
}

// ---------------------------------------------------------------- failures

TEST(Loo, FailuresAreReportedNotThrownByTheObjective) {
  const Kernel kernel = Kernel::parse("se_ard", 2);
  ExactGp gp(kernel, random_normal(5, 2, 601), random_normal(5, 1, 602).col(0));
  VectorXd theta = VectorXd::Zero(4);
  theta[1] = std::numeric_limits<double>::quiet_NaN();
  const LmlEvaluation e = gp.loo_log_probability(theta, true);
  EXPECT_FALSE(e.ok);
  EXPECT_FALSE(e.failure.empty());
  EXPECT_THROW(gp.leave_one_out(theta), Error);
  EXPECT_THROW(gp.loo_log_probability(VectorXd::Zero(3), true), Error);  // wrong size: a usage error
}

}  // namespace
}  // namespace gpcomp::train
