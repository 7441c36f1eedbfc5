// Predictor: means and variances against the direct formulas computed here (k*^T alpha and
// k** - v^T v), for one and two outputs and composite kernels; status codes for bad input with
// the caller's buffers left untouched; batch against single-point prediction; non-negative
// variances; models without Cholesky factors; validate_model's checks; and prior_variance against
// target_scale^2 k(z, z) from Kernel::evaluate (no noise, no basis term).
#include "gpcomp/runtime/predictor.hpp"

#include <gtest/gtest.h>

#include "test_support.hpp"

#include <Eigen/Cholesky>
#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "gpcomp/train/basis.hpp"
#include "gpcomp/train/dataset.hpp"
#include "gpcomp/train/exact_gp.hpp"
#include "gpcomp/train/fit.hpp"
#include "gpcomp/runtime/error.hpp"
#include "gpcomp/runtime/kernel.hpp"
#include "gpcomp/runtime/model.hpp"
#include "gpcomp/train/standardization.hpp"

namespace gpcomp::train {
using runtime::Kernel;
using runtime::Model;
using runtime::OutputModel;
using runtime::PredictStatus;
using runtime::Predictor;
using runtime::Standardization;
using runtime::VarianceKind;
using runtime::predict_status_message;
using runtime::validate_model;

namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;
using RowMajorMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

constexpr double kSentinel = -777.25;
const double kNaN = std::numeric_limits<double>::quiet_NaN();
const double kInf = std::numeric_limits<double>::infinity();

using test_support::random_normal;

VectorXd random_gp_parameters(const Kernel& kernel, unsigned seed, double log_noise) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-0.6, 0.6);
  VectorXd theta(kernel.parameter_count() + 1);
  for (Index p = 0; p + 1 < theta.size(); ++p) theta[p] = u(rng);
  theta[theta.size() - 1] = log_noise;
  return theta;
}

struct OutputSpec {
  const char* kernel;
  double log_noise;
};

// A model trained (at fixed hyperparameters) on raw inputs with non-trivial mean and spread, one
// output per spec, each with its own target standardisation.
std::shared_ptr<Model> build_model(const MatrixXd& raw_inputs, const MatrixXd& raw_outputs,
                                   const std::vector<OutputSpec>& specs, unsigned seed) {
  auto model = std::make_shared<Model>();
  const Index d = raw_inputs.cols();
  for (Index k = 0; k < d; ++k) model->input_names.push_back(std::string("x").append(std::to_string(k)));
  model->input_standardization = fit_standardization(raw_inputs);
  model->training_inputs = standardize(raw_inputs, model->input_standardization);
  for (std::size_t o = 0; o < specs.size(); ++o) {
    const Kernel kernel = Kernel::parse(specs[o].kernel, static_cast<int>(d));
    const Standardization t = fit_standardization(raw_outputs.col(static_cast<Index>(o)));
    const VectorXd y = standardize(raw_outputs.col(static_cast<Index>(o)), t).col(0);
    const VectorXd theta = random_gp_parameters(kernel, seed + static_cast<unsigned>(o), specs[o].log_noise);
    ExactGp gp(kernel, model->training_inputs, y);
    const ExactPosterior post = gp.posterior(theta);
    model->outputs.push_back(
        test_support::output_model(std::string("y").append(std::to_string(o)), kernel, theta, t.mean[0], t.scale[0], post));
  }
  return model;
}

struct Problem {
  MatrixXd raw_inputs;
  MatrixXd raw_outputs;
  MatrixXd test_inputs;  // raw units
};

// 25 training rows of d = 3 inputs around (2, -1, 5) with spreads (3, 0.5, 10); two outputs.
Problem make_problem(Index n = 25, Index m_test = 12) {
  Problem p;
  const Eigen::RowVector3d centre(2.0, -1.0, 5.0), spread(3.0, 0.5, 10.0);
  const auto to_raw = [&](const MatrixXd& z) {
    MatrixXd raw = z;
    for (Index i = 0; i < z.rows(); ++i) raw.row(i) = centre + z.row(i).cwiseProduct(spread);
    return raw;
  };
  const MatrixXd z = random_normal(n, 3, 1);
  p.raw_inputs = to_raw(z);
  p.raw_outputs.resize(n, 2);
  for (Index i = 0; i < n; ++i) {
    p.raw_outputs(i, 0) = 10.0 + 4.0 * std::sin(z(i, 0)) + z(i, 1) * z(i, 2);
    p.raw_outputs(i, 1) = -3.0 + 0.2 * std::cos(2.0 * z(i, 2)) + 0.1 * z(i, 0);
  }
  p.raw_outputs += 0.05 * random_normal(n, 2, 2);
  p.test_inputs = to_raw(1.3 * random_normal(m_test, 3, 3));
  return p;
}

// The direct formulas, with nothing of the Predictor: z = (x - mean) / scale,
// mean = target_mean + target_scale k*^T alpha, latent var = target_scale^2 (k** - v^T v) with
// v = L^-1 k*, every kernel value from Kernel::evaluate.
struct Direct {
  double mean = 0.0;
  double latent_variance = 0.0;
  double quadratic_form_llt = 0.0;  // k*^T Ky^-1 k* from an independent Eigen LLT of Ky
  double prior = 0.0;               // k**
};

Direct direct_prediction(const Model& model, std::size_t output, const VectorXd& x) {
  const OutputModel& o = model.outputs[output];
  const VectorXd z = (x - model.input_standardization.mean).cwiseQuotient(model.input_standardization.scale);
  const RowMajorMatrix zt = model.training_inputs;
  const Index n = zt.rows();
  VectorXd k(n);
  MatrixXd ky(n, n);
  for (Index i = 0; i < n; ++i) {
    k[i] = o.kernel.evaluate(o.log_parameters.data(), z.data(), zt.row(i).data());
    for (Index j = 0; j < n; ++j) ky(i, j) = o.kernel.evaluate(o.log_parameters.data(), zt.row(i).data(), zt.row(j).data());
  }
  ky.diagonal().array() += o.noise_variance() + o.jitter;
  Direct d;
  d.prior = o.kernel.evaluate(o.log_parameters.data(), z.data(), z.data());
  d.mean = o.target_mean + o.target_scale * k.dot(o.alpha);
  const VectorXd v = o.cholesky.triangularView<Eigen::Lower>().solve(k);
  d.latent_variance = o.target_scale * o.target_scale * (d.prior - v.squaredNorm());
  d.quadratic_form_llt = k.dot(Eigen::LLT<MatrixXd>(ky).solve(k));
  return d;
}

void expect_matches_direct(const Model& model, const MatrixXd& test_inputs) {
  auto shared = std::make_shared<const Model>(model);
  Predictor latent(shared, VarianceKind::latent);
  Predictor observed(shared, VarianceKind::observation);
  const std::size_t m = model.outputs.size();
  std::vector<double> mean(m), var(m), mean_obs(m), var_obs(m);
  for (Index i = 0; i < test_inputs.rows(); ++i) {
    const VectorXd x = test_inputs.row(i).transpose();
    ASSERT_EQ(latent.predict(x.data(), mean.data(), var.data()), PredictStatus::ok);
    ASSERT_EQ(observed.predict(x.data(), mean_obs.data(), var_obs.data()), PredictStatus::ok);
    for (std::size_t o = 0; o < m; ++o) {
      SCOPED_TRACE("output " + std::to_string(o) + " (" + model.outputs[o].kernel.spec() + ") point " +
                   std::to_string(i));
      const OutputModel& out = model.outputs[o];
      const Direct d = direct_prediction(model, o, x);
      const double s2 = out.target_scale * out.target_scale;
      EXPECT_NEAR(mean[o], d.mean, 1e-11 * (std::abs(d.mean) + out.target_scale));
      EXPECT_EQ(mean_obs[o], mean[o]);
      // Variances: a difference of O(k**) terms, so the error bound scales with the prior.
      const double tol = 1e-11 * s2 * (1.0 + d.prior);
      EXPECT_NEAR(var[o], std::max(0.0, d.latent_variance), tol);
      EXPECT_NEAR(var[o], std::max(0.0, s2 * (d.prior - d.quadratic_form_llt)), 1e-9 * s2 * (1.0 + d.prior));
      EXPECT_NEAR(var_obs[o], var[o] + s2 * out.noise_variance(), tol);
      EXPECT_GE(var[o], 0.0);
    }
  }
}

// ---------------------------------------------------------------- against the direct formulas

TEST(Predictor, SingleOutputMatchesDirectFormula) {
  const Problem p = make_problem();
  for (const char* spec : {"se_ard", "matern52_ard + linear", "(se_ard + linear) * rq", "matern32 * rq_ard"}) {
    SCOPED_TRACE(spec);
    const auto model = build_model(p.raw_inputs, p.raw_outputs.leftCols(1), {{spec, std::log(0.05)}}, 10);
    expect_matches_direct(*model, p.test_inputs);
    // At the training inputs too (where the variance is smallest).
    expect_matches_direct(*model, p.raw_inputs.topRows(5));
  }
}

TEST(Predictor, TwoOutputsMatchDirectFormula) {
  const Problem p = make_problem();
  const auto model = build_model(p.raw_inputs, p.raw_outputs,
                                 {{"se_ard + linear", std::log(0.02)}, {"matern32_ard * linear + rq", std::log(0.1)}}, 20);
  ASSERT_EQ(model->output_dim(), 2);
  EXPECT_NE(model->outputs[0].target_scale, model->outputs[1].target_scale);
  expect_matches_direct(*model, p.test_inputs);

  // Each output of the two-output model equals the single-output model built alone.
  for (std::size_t o = 0; o < 2; ++o) {
    auto alone = std::make_shared<Model>(*model);
    alone->outputs = {model->outputs[o]};
    Predictor both(model), single(alone);
    double mean2[2], var2[2], mean1 = 0.0, var1 = 0.0;
    for (Index i = 0; i < p.test_inputs.rows(); ++i) {
      const VectorXd x = p.test_inputs.row(i).transpose();
      ASSERT_EQ(both.predict(x.data(), mean2, var2), PredictStatus::ok);
      ASSERT_EQ(single.predict(x.data(), &mean1, &var1), PredictStatus::ok);
      EXPECT_EQ(mean2[o], mean1);
      EXPECT_EQ(var2[o], var1);
    }
  }
}

TEST(Predictor, ObservationVarianceAddsTheNoise) {
  const Problem p = make_problem();
  const auto model = build_model(p.raw_inputs, p.raw_outputs, {{"se_ard", -3.0}, {"rq", -1.0}}, 30);
  Predictor latent(model, VarianceKind::latent), observed(model, VarianceKind::observation);
  for (Index i = 0; i < p.test_inputs.rows(); ++i) {
    const VectorXd x = p.test_inputs.row(i).transpose();
    double m[2], v[2], mo[2], vo[2];
    ASSERT_EQ(latent.predict(x.data(), m, v), PredictStatus::ok);
    ASSERT_EQ(observed.predict(x.data(), mo, vo), PredictStatus::ok);
    for (int o = 0; o < 2; ++o) {
      const OutputModel& out = model->outputs[o];
      const double noise = out.target_scale * out.target_scale * out.noise_variance();
      EXPECT_NEAR(vo[o] - v[o], noise, 1e-12 * vo[o]);
    }
  }
}

// ---------------------------------------------------------------- bad input

class PredictorInput : public ::testing::Test {
 protected:
  void SetUp() override {
    problem_ = make_problem();
    model_ = build_model(problem_.raw_inputs, problem_.raw_outputs,
                         {{"se_ard", std::log(0.05)}, {"linear + matern52", std::log(0.05)}}, 40);
  }
  Problem problem_;
  std::shared_ptr<Model> model_;
};

TEST_F(PredictorInput, WrongDimensionsReturnAStatusAndTouchNothing) {
  Predictor predictor(model_);
  ASSERT_EQ(predictor.input_dim(), 3u);
  ASSERT_EQ(predictor.output_dim(), 2u);
  const std::vector<double> x3 = {1.0, -1.0, 4.0}, x2 = {1.0, -1.0}, x4 = {1.0, -1.0, 4.0, 0.0};
  std::vector<double> mean(2, kSentinel), var(2, kSentinel), mean3(3, kSentinel), var1(1, kSentinel);
  const auto untouched = [](const std::vector<double>& v) {
    for (double e : v) EXPECT_EQ(e, kSentinel);
  };
  EXPECT_EQ(predictor.predict(std::span<const double>(x2), mean, var), PredictStatus::wrong_input_dimension);
  EXPECT_EQ(predictor.predict(std::span<const double>(x4), mean, var), PredictStatus::wrong_input_dimension);
  EXPECT_EQ(predictor.predict(std::span<const double>(x3), mean3, var), PredictStatus::wrong_output_dimension);
  EXPECT_EQ(predictor.predict(std::span<const double>(x3), mean, var1), PredictStatus::wrong_output_dimension);
  untouched(mean);
  untouched(var);
  untouched(mean3);
  untouched(var1);
  EXPECT_NE(predictor.predict(nullptr, mean.data(), var.data()), PredictStatus::ok);
  EXPECT_NE(predictor.predict(x3.data(), nullptr, var.data()), PredictStatus::ok);
  untouched(mean);
  untouched(var);
  // And the good call works.
  EXPECT_EQ(predictor.predict(std::span<const double>(x3), mean, var), PredictStatus::ok);
  EXPECT_EQ(predictor.predict(std::span<const double>(x3), mean), PredictStatus::ok);
}

TEST_F(PredictorInput, NonFiniteInputReturnsAStatusAndTouchesNothing) {
  Predictor predictor(model_);
  for (const double bad : {kNaN, kInf, -kInf}) {
    for (std::size_t k = 0; k < 3; ++k) {
      std::vector<double> x = {1.0, -1.0, 4.0};
      x[k] = bad;
      std::vector<double> mean(2, kSentinel), var(2, kSentinel);
      EXPECT_EQ(predictor.predict(x.data(), mean.data(), var.data()), PredictStatus::non_finite_input);
      EXPECT_EQ(predictor.predict(std::span<const double>(x), mean, var), PredictStatus::non_finite_input);
      EXPECT_EQ(predictor.predict(x.data(), mean.data()), PredictStatus::non_finite_input);
      for (int o = 0; o < 2; ++o) {
        EXPECT_EQ(mean[o], kSentinel);
        EXPECT_EQ(var[o], kSentinel);
      }
    }
  }
}

TEST_F(PredictorInput, BatchChecksEveryRowBeforeWriting) {
  Predictor predictor(model_);
  MatrixXd inputs = problem_.test_inputs;
  const Index m = inputs.rows();
  MatrixXd means = MatrixXd::Constant(m, 2, kSentinel), vars = MatrixXd::Constant(m, 2, kSentinel);
  inputs(m - 1, 2) = kNaN;  // only the last row is bad
  EXPECT_EQ(predictor.predict_batch(inputs, means, vars), PredictStatus::non_finite_input);
  EXPECT_EQ(predictor.predict_batch(inputs, means), PredictStatus::non_finite_input);
  EXPECT_TRUE((means.array() == kSentinel).all());
  EXPECT_TRUE((vars.array() == kSentinel).all());

  inputs = problem_.test_inputs;
  MatrixXd narrow = inputs.leftCols(2);
  EXPECT_EQ(predictor.predict_batch(narrow, means, vars), PredictStatus::wrong_input_dimension);
  MatrixXd short_means = MatrixXd::Constant(m - 1, 2, kSentinel);
  EXPECT_EQ(predictor.predict_batch(inputs, short_means, vars), PredictStatus::wrong_output_dimension);
  MatrixXd one_column = MatrixXd::Constant(m, 1, kSentinel);
  EXPECT_EQ(predictor.predict_batch(inputs, one_column), PredictStatus::wrong_output_dimension);
  MatrixXd short_vars = MatrixXd::Constant(m - 1, 2, kSentinel);
  EXPECT_EQ(predictor.predict_batch(inputs, means, short_vars), PredictStatus::wrong_output_dimension);
  EXPECT_TRUE((means.array() == kSentinel).all());
  EXPECT_TRUE((vars.array() == kSentinel).all());
  EXPECT_TRUE((short_means.array() == kSentinel).all());
  EXPECT_TRUE((one_column.array() == kSentinel).all());
  EXPECT_TRUE((short_vars.array() == kSentinel).all());
}

// ---------------------------------------------------------------- batch vs single

// The means are the same bits; the variances come from one triangular solve for many rows, so
// their rounding differs (test_batch_prediction.cpp holds the bound for every kernel).
TEST_F(PredictorInput, BatchMatchesLoopingSingle) {
  Predictor batch_predictor(model_), single_predictor(model_);
  const MatrixXd& inputs = problem_.test_inputs;
  const Index m = inputs.rows();
  MatrixXd means(m, 2), vars(m, 2), means_only(m, 2);
  ASSERT_EQ(batch_predictor.predict_batch(inputs, means, vars), PredictStatus::ok);
  ASSERT_EQ(batch_predictor.predict_batch(inputs, means_only), PredictStatus::ok);
  // Row-major input and output storage give the same numbers.
  const RowMajorMatrix inputs_rm = inputs;
  MatrixXd means_from_rm(m, 2), vars_from_rm(m, 2);
  ASSERT_EQ(batch_predictor.predict_batch(inputs_rm, means_from_rm, vars_from_rm), PredictStatus::ok);
  for (Index i = 0; i < m; ++i) {
    const VectorXd x = inputs.row(i).transpose();
    double mean[2], var[2], mean_only[2];
    ASSERT_EQ(single_predictor.predict(x.data(), mean, var), PredictStatus::ok);
    ASSERT_EQ(single_predictor.predict(x.data(), mean_only), PredictStatus::ok);
    for (int o = 0; o < 2; ++o) {
      EXPECT_EQ(means(i, o), mean[o]) << i << "," << o;
      EXPECT_NEAR(vars(i, o), var[o], 1e-12 * std::abs(var[o])) << i << "," << o;
      EXPECT_EQ(means_only(i, o), mean[o]) << i << "," << o;
      EXPECT_EQ(mean_only[o], mean[o]) << i << "," << o;
      EXPECT_EQ(means_from_rm(i, o), mean[o]) << i << "," << o;
      EXPECT_EQ(vars_from_rm(i, o), vars(i, o)) << i << "," << o;
    }
  }
  // An empty batch is fine.
  MatrixXd none(0, 3), none_means(0, 2), none_vars(0, 2);
  EXPECT_EQ(batch_predictor.predict_batch(none, none_means, none_vars), PredictStatus::ok);
}

// ---------------------------------------------------------------- non-negative variance

// With a tiny noise, k** - v^T v at a training input is a cancellation of O(k**) terms down to
// O(noise): rounding can make it negative. The predictor must clamp it at zero.
TEST(Predictor, VarianceNeverNegativeAtTrainingInputsWithTinyNoise) {
  const Problem p = make_problem(40, 12);
  for (const char* spec : {"se_ard", "matern52_ard + linear", "rq"}) {
    SCOPED_TRACE(spec);
    const auto model = build_model(p.raw_inputs, p.raw_outputs, {{spec, std::log(1e-10)}, {spec, std::log(1e-12)}}, 50);
    Predictor predictor(model, VarianceKind::latent);
    MatrixXd means(p.raw_inputs.rows(), 2), vars(p.raw_inputs.rows(), 2);
    ASSERT_EQ(predictor.predict_batch(p.raw_inputs, means, vars), PredictStatus::ok);
    EXPECT_TRUE(vars.allFinite());
    EXPECT_GE(vars.minCoeff(), 0.0);
    for (int o = 0; o < 2; ++o) {
      const OutputModel& out = model->outputs[o];
      // At a training input the latent variance is at most the noise (+ jitter), up to rounding
      // of the O(k**) cancellation.
      const double bound = out.noise_variance() + out.jitter + 1e-9;
      EXPECT_LE(vars.col(o).maxCoeff(), out.target_scale * out.target_scale * bound);
      // The mean interpolates the targets.
      const VectorXd residual = means.col(o) - p.raw_outputs.col(o);
      EXPECT_LT(residual.cwiseAbs().maxCoeff(), 1e-4 * out.target_scale);
    }
    // Perturbed training inputs as well.
    const MatrixXd near = p.raw_inputs + 1e-7 * random_normal(p.raw_inputs.rows(), 3, 51);
    ASSERT_EQ(predictor.predict_batch(near, means, vars), PredictStatus::ok);
    EXPECT_GE(vars.minCoeff(), 0.0);
  }
}

// 40 evenly spaced points in [-1, 1], SE with length scale 3 and noise 1e-15: Ky is factorised
// here (Eigen LLT) and k** - |L^-1 k*|^2 at the training inputs comes out negative by rounding
// for many of them. The predictor must return zero there, never a negative variance.
TEST(Predictor, VarianceClampedWhereRoundingMakesItNegative) {
  const Index n = 40;
  MatrixXd z(n, 1);
  for (Index i = 0; i < n; ++i) z(i, 0) = -1.0 + 2.0 * static_cast<double>(i) / static_cast<double>(n - 1);
  const VectorXd y = z.col(0).array().sin();
  const Kernel kernel = Kernel::parse("se", 1);
  const VectorXd theta = (VectorXd(3) << 0.0, std::log(3.0), std::log(1e-15)).finished();
  MatrixXd ky(n, n);
  for (Index i = 0; i < n; ++i)
    for (Index j = 0; j < n; ++j) ky(i, j) = kernel.evaluate(theta.data(), &z(i, 0), &z(j, 0));
  ky.diagonal().array() += 1e-15;
  const Eigen::LLT<MatrixXd> llt(ky);
  ASSERT_EQ(llt.info(), Eigen::Success);

  auto model = std::make_shared<Model>();
  model->input_names = {"x"};
  model->input_standardization = {VectorXd::Zero(1), VectorXd::Ones(1)};
  model->training_inputs = z;
  OutputModel out;
  out.name = "y";
  out.kernel = kernel;
  out.log_parameters = theta;
  out.alpha = llt.solve(y);
  out.cholesky = llt.matrixL();
  model->outputs.push_back(out);

  int negative_before_clamp = 0;
  for (Index i = 0; i < n; ++i) {
    VectorXd k(n);
    for (Index j = 0; j < n; ++j) k[j] = kernel.evaluate(theta.data(), &z(i, 0), &z(j, 0));
    const VectorXd v = out.cholesky.triangularView<Eigen::Lower>().solve(k);
    if (kernel.evaluate(theta.data(), &z(i, 0), &z(i, 0)) - v.squaredNorm() < 0.0) ++negative_before_clamp;
  }
  ASSERT_GT(negative_before_clamp, 0) << "the case no longer exercises the clamp";

  Predictor predictor(model, VarianceKind::latent);
  MatrixXd means(n, 1), vars(n, 1);
  ASSERT_EQ(predictor.predict_batch(z, means, vars), PredictStatus::ok);
  EXPECT_GE(vars.minCoeff(), 0.0);
  EXPECT_LT(vars.maxCoeff(), 1e-13);
  EXPECT_TRUE(means.allFinite());
}

// ---------------------------------------------------------------- no Cholesky factors

TEST_F(PredictorInput, ModelWithoutCholeskyGivesMeansButNoVariance) {
  auto stripped = std::make_shared<Model>(*model_);
  for (OutputModel& o : stripped->outputs) o.cholesky.resize(0, 0);
  EXPECT_FALSE(stripped->has_variance());
  EXPECT_TRUE(model_->has_variance());
  EXPECT_NO_THROW(validate_model(*stripped));
  Predictor full(model_), means_only(stripped);
  const MatrixXd& inputs = problem_.test_inputs;
  const Index m = inputs.rows();

  const VectorXd x = inputs.row(0).transpose();
  double mean[2] = {kSentinel, kSentinel}, var[2] = {kSentinel, kSentinel};
  EXPECT_EQ(means_only.predict(x.data(), mean, var), PredictStatus::no_variance);
  EXPECT_EQ(var[0], kSentinel);
  EXPECT_EQ(var[1], kSentinel);
  std::vector<double> mean_v(2, kSentinel), var_v(2, kSentinel);
  EXPECT_EQ(means_only.predict(std::span<const double>(x.data(), 3), mean_v, var_v), PredictStatus::no_variance);
  EXPECT_EQ(var_v[0], kSentinel);
  EXPECT_EQ(var_v[1], kSentinel);
  MatrixXd means = MatrixXd::Constant(m, 2, kSentinel), vars = MatrixXd::Constant(m, 2, kSentinel);
  EXPECT_EQ(means_only.predict_batch(inputs, means, vars), PredictStatus::no_variance);
  EXPECT_TRUE((vars.array() == kSentinel).all());

  // Means alone work, and equal the full model's.
  double full_mean[2], full_var[2];
  ASSERT_EQ(means_only.predict(x.data(), mean), PredictStatus::ok);
  ASSERT_EQ(full.predict(x.data(), full_mean, full_var), PredictStatus::ok);
  EXPECT_EQ(mean[0], full_mean[0]);
  EXPECT_EQ(mean[1], full_mean[1]);
  ASSERT_EQ(means_only.predict(std::span<const double>(x.data(), 3), mean_v), PredictStatus::ok);
  EXPECT_EQ(mean_v[0], full_mean[0]);
  MatrixXd full_means(m, 2), full_vars(m, 2);
  ASSERT_EQ(means_only.predict_batch(inputs, means), PredictStatus::ok);
  ASSERT_EQ(full.predict_batch(inputs, full_means, full_vars), PredictStatus::ok);
  EXPECT_EQ(means, full_means);

  // One output without its factor is enough to switch variances off.
  auto half = std::make_shared<Model>(*model_);
  half->outputs[1].cholesky.resize(0, 0);
  EXPECT_FALSE(half->has_variance());
  Predictor half_predictor(half);
  EXPECT_EQ(half_predictor.predict(x.data(), mean, var), PredictStatus::no_variance);
  EXPECT_EQ(half_predictor.predict(x.data(), mean), PredictStatus::ok);
}

// ---------------------------------------------------------------- validate_model

TEST_F(PredictorInput, ValidateModelRejectsBadModels) {
  EXPECT_NO_THROW(validate_model(*model_));
  const Index n = model_->training_rows();
  const std::vector<std::pair<std::string, std::function<void(Model&)>>> mutations = {
      {"alpha too short", [&](Model& m) { m.outputs[0].alpha.conservativeResize(n - 1); }},
      {"alpha too long", [&](Model& m) { m.outputs[1].alpha.conservativeResize(n + 1); }},
      {"alpha NaN", [](Model& m) { m.outputs[0].alpha[3] = kNaN; }},
      {"alpha Inf", [](Model& m) { m.outputs[1].alpha[0] = kInf; }},
      {"cholesky wrong shape", [&](Model& m) { m.outputs[0].cholesky = MatrixXd::Identity(n - 1, n - 1); }},
      {"cholesky not square", [&](Model& m) { m.outputs[0].cholesky = MatrixXd::Identity(n, n + 1); }},
      {"cholesky NaN", [](Model& m) { m.outputs[1].cholesky(5, 2) = kNaN; }},
      {"cholesky zero pivot", [](Model& m) { m.outputs[0].cholesky(4, 4) = 0.0; }},
      {"cholesky negative pivot", [](Model& m) { m.outputs[0].cholesky(0, 0) = -1.0; }},
      {"too few log parameters", [](Model& m) { m.outputs[0].log_parameters.conservativeResize(m.outputs[0].log_parameters.size() - 1); }},
      {"too many log parameters", [](Model& m) { m.outputs[1].log_parameters.conservativeResize(m.outputs[1].log_parameters.size() + 1); }},
      {"log parameter NaN", [](Model& m) { m.outputs[1].log_parameters[0] = kNaN; }},
      {"kernel input dimension", [](Model& m) { m.outputs[0].kernel = Kernel::parse("se_ard", 4); }},
      {"input names", [](Model& m) { m.input_names.pop_back(); }},
      {"standardisation size", [](Model& m) { m.input_standardization.mean.conservativeResize(2); }},
      {"standardisation zero scale", [](Model& m) { m.input_standardization.scale[1] = 0.0; }},
      {"standardisation negative scale", [](Model& m) { m.input_standardization.scale[0] = -2.0; }},
      {"standardisation NaN mean", [](Model& m) { m.input_standardization.mean[2] = kNaN; }},
      {"training inputs NaN", [](Model& m) { m.training_inputs(7, 1) = kNaN; }},
      {"no training rows", [](Model& m) { m.training_inputs.resize(0, 3); }},
      {"no outputs", [](Model& m) { m.outputs.clear(); }},
      {"target scale zero", [](Model& m) { m.outputs[0].target_scale = 0.0; }},
      {"target scale negative", [](Model& m) { m.outputs[1].target_scale = -1.0; }},
      {"target mean NaN", [](Model& m) { m.outputs[0].target_mean = kNaN; }},
      {"jitter negative", [](Model& m) { m.outputs[0].jitter = -1e-9; }},
      {"jitter NaN", [](Model& m) { m.outputs[1].jitter = kNaN; }},
  };
  for (const auto& [what, mutate] : mutations) {
    SCOPED_TRACE(what);
    auto bad = std::make_shared<Model>(*model_);
    mutate(*bad);
    try {
      validate_model(*bad);
      ADD_FAILURE() << "validate_model accepted: " << what;
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::bad_model) << e.what();
      EXPECT_FALSE(std::string(e.what()).empty());
    }
    EXPECT_THROW(Predictor{bad}, Error);
  }
}

TEST(Predictor, StatusMessagesAreDistinct) {
  std::set<std::string> messages;
  for (const PredictStatus s : {PredictStatus::ok, PredictStatus::wrong_input_dimension, PredictStatus::wrong_output_dimension,
                                PredictStatus::non_finite_input, PredictStatus::no_variance}) {
    const std::string text = predict_status_message(s);
    EXPECT_FALSE(text.empty());
    messages.insert(text);
  }
  EXPECT_EQ(messages.size(), 5u);
}

// Far from the data the posterior reverts to the prior: mean -> target_mean, variance -> k(z, z).
TEST(Predictor, RevertsToThePriorFarFromTheData) {
  const Problem p = make_problem();
  const auto model = build_model(p.raw_inputs, p.raw_outputs.leftCols(1), {{"se_ard", std::log(0.05)}}, 60);
  Predictor predictor(model);
  const double x[3] = {1e4, -1e4, 1e5};
  double mean = 0.0, var = 0.0;
  ASSERT_EQ(predictor.predict(x, &mean, &var), PredictStatus::ok);
  const OutputModel& o = model->outputs[0];
  EXPECT_NEAR(mean, o.target_mean, 1e-12 * std::abs(o.target_mean));
  EXPECT_NEAR(var, o.target_scale * o.target_scale * std::exp(o.log_parameters[0]), 1e-12);
}

// ---------------------------------------------------------------- prior variance

// target_scale^2 k(z, z) with z the standardised x, from Kernel::evaluate: nothing of the Predictor.
VectorXd independent_prior(const Model& model, const VectorXd& x) {
  const VectorXd z = (x - model.input_standardization.mean).cwiseQuotient(model.input_standardization.scale);
  VectorXd prior(model.output_dim());
  for (Index o = 0; o < prior.size(); ++o) {
    const OutputModel& out = model.outputs[static_cast<std::size_t>(o)];
    prior[o] = out.target_scale * out.target_scale * out.kernel.evaluate(out.log_parameters.data(), z.data(), z.data());
  }
  return prior;
}

void expect_prior_matches(const std::shared_ptr<const Model>& model, const MatrixXd& inputs) {
  // The noise is never in it: the same whatever variance predict() returns.
  Predictor latent(model, VarianceKind::latent), observed(model, VarianceKind::observation);
  std::vector<double> prior(model->outputs.size()), prior_observed(model->outputs.size());
  for (Index i = 0; i < inputs.rows(); ++i) {
    SCOPED_TRACE("point " + std::to_string(i));
    const VectorXd x = inputs.row(i).transpose();
    const VectorXd expected = independent_prior(*model, x);
    ASSERT_EQ(latent.prior_variance(x.data(), prior.data()), PredictStatus::ok);
    ASSERT_EQ(observed.prior_variance(std::span<const double>(x.data(), static_cast<std::size_t>(x.size())),
                                      prior_observed), PredictStatus::ok);
    for (std::size_t o = 0; o < prior.size(); ++o) {
      SCOPED_TRACE("output " + std::to_string(o) + " (" + model->outputs[o].kernel.spec() + ")");
      EXPECT_DOUBLE_EQ(prior[o], expected[static_cast<Index>(o)]);
      EXPECT_EQ(prior_observed[o], prior[o]);
      EXPECT_GT(prior[o], 0.0);
    }
  }
}

TEST(PredictorPrior, IsTheScaledKernelDiagonalAtTheStandardisedInput) {
  const Problem p = make_problem();
  for (const char* spec : {"se_ard", "rq_ard", "matern52_ard + linear", "(se_ard + linear) * rq"}) {
    SCOPED_TRACE(spec);
    expect_prior_matches(build_model(p.raw_inputs, p.raw_outputs.leftCols(1), {{spec, std::log(0.05)}}, 70),
                         p.test_inputs);
  }
  // Two outputs with their own target scales; a linear term makes the prior depend on x.
  const auto two = build_model(p.raw_inputs, p.raw_outputs,
                               {{"se_ard + linear", std::log(0.02)}, {"matern32_ard * linear + rq", std::log(0.1)}}, 80);
  expect_prior_matches(two, p.test_inputs);
  Predictor predictor(two);
  double a[2], b[2];
  ASSERT_EQ(predictor.prior_variance(p.test_inputs.row(0).transpose().eval().data(), a), PredictStatus::ok);
  ASSERT_EQ(predictor.prior_variance(p.test_inputs.row(1).transpose().eval().data(), b), PredictStatus::ok);
  EXPECT_NE(a[0], b[0]);
}

// Far from the data a stationary kernel's latent variance is its prior; a mean-only model has it too.
TEST(PredictorPrior, IsTheLatentVarianceFarFromTheDataAndNeedsNoCholesky) {
  const Problem p = make_problem();
  const auto model = build_model(p.raw_inputs, p.raw_outputs, {{"se_ard", std::log(0.05)}, {"rq", std::log(0.1)}}, 90);
  auto stripped = std::make_shared<Model>(*model);
  for (OutputModel& o : stripped->outputs) o.cholesky.resize(0, 0);
  Predictor full(model), means_only(stripped);
  const double x[3] = {1e4, -1e4, 1e5};
  double mean[2], var[2], prior[2], prior_means_only[2];
  ASSERT_EQ(full.predict(x, mean, var), PredictStatus::ok);
  ASSERT_EQ(full.prior_variance(x, prior), PredictStatus::ok);
  ASSERT_EQ(means_only.prior_variance(x, prior_means_only), PredictStatus::ok);
  for (int o = 0; o < 2; ++o) {
    EXPECT_NEAR(var[o], prior[o], 1e-12 * prior[o]);
    EXPECT_EQ(prior_means_only[o], prior[o]);
  }
}

// An explicit basis's term (beta's uncertainty) is not in it: far from the data the latent
// variance exceeds it by that term.
TEST(PredictorPrior, LeavesOutTheExplicitBasisTerm) {
  const MatrixXd x = random_normal(60, 2, 5);
  MatrixXd y(60, 1);
  y.col(0) = 2.0 * x.col(0) + x.array().sin().rowwise().sum().matrix();
  FitOptions options;
  options.kernel = "se_ard";
  options.basis = parse_basis_family("linear");
  options.optimizer.name = "none";
  const auto model = std::make_shared<const Model>(fit_gp(make_dataset(x, y, {"x0", "x1"}, {"y"}), options).model);
  ASSERT_GT(model->basis_size(0), 0);
  Predictor predictor(model);
  const MatrixXd points = 1.5 * random_normal(6, 2, 6);
  expect_prior_matches(model, points);
  VectorXd far(2);
  far << 30.0, -30.0;
  double mean = 0.0, var = 0.0, prior = 0.0;
  ASSERT_EQ(predictor.predict(far.data(), &mean, &var), PredictStatus::ok);
  ASSERT_EQ(predictor.prior_variance(far.data(), &prior), PredictStatus::ok);
  EXPECT_DOUBLE_EQ(prior, independent_prior(*model, far)[0]);
  EXPECT_GT(var, 1.5 * prior);
}

TEST_F(PredictorInput, PriorVarianceBadInputReturnsAStatusAndTouchesNothing) {
  Predictor predictor(model_);
  const std::vector<double> x3 = {1.0, -1.0, 4.0}, x2 = {1.0, -1.0};
  std::vector<double> prior(2, kSentinel), prior3(3, kSentinel);
  EXPECT_EQ(predictor.prior_variance(std::span<const double>(x2), prior), PredictStatus::wrong_input_dimension);
  EXPECT_EQ(predictor.prior_variance(std::span<const double>(x3), prior3), PredictStatus::wrong_output_dimension);
  EXPECT_EQ(predictor.prior_variance(nullptr, prior.data()), PredictStatus::wrong_input_dimension);
  EXPECT_EQ(predictor.prior_variance(x3.data(), nullptr), PredictStatus::wrong_input_dimension);
  for (const double bad : {kNaN, kInf, -kInf}) {
    std::vector<double> x = x3;
    x[1] = bad;
    EXPECT_EQ(predictor.prior_variance(x.data(), prior.data()), PredictStatus::non_finite_input);
    EXPECT_EQ(predictor.prior_variance(std::span<const double>(x), prior), PredictStatus::non_finite_input);
  }
  for (double e : prior) EXPECT_EQ(e, kSentinel);
  for (double e : prior3) EXPECT_EQ(e, kSentinel);
  EXPECT_EQ(predictor.prior_variance(std::span<const double>(x3), prior), PredictStatus::ok);
}

}  // namespace
}  // namespace gpcomp::train
