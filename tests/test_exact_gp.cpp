// Exact GP engine: log marginal likelihood (LML) and its analytic gradient against finite
// differences and an independent Eigen computation, scikit-learn golden values, closed-form small
// cases (two training points, kernel ridge regression), degenerate data, and bit-identical
// results whatever the number of threads.
#include "gpcomp/train/exact_gp.hpp"

#include <gtest/gtest.h>

#include "test_support.hpp"

#include <Eigen/Cholesky>
#include <cctype>
#include <cmath>
#include <fstream>
#include <limits>
#include <memory>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "gpcomp/runtime/error.hpp"
#include "gpcomp/runtime/kernel.hpp"
#include "gpcomp/runtime/model.hpp"
#include "gpcomp/runtime/predictor.hpp"
#include "gpcomp/train/standardization.hpp"

namespace gpcomp::train {
using runtime::Kernel;
using runtime::Model;
using runtime::PredictStatus;
using runtime::Predictor;
using runtime::Standardization;
using runtime::VarianceKind;
using runtime::gp_parameter_names;

namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;
using RowMajorMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

const double kLog2Pi = std::log(2.0 * std::numbers::pi);

const char* const kGradientSpecs[] = {"se",           "se_ard", "matern12_ard", "matern32_ard", "matern52_ard",
                                      "rq",           "rq_ard", "linear",       "se_ard + linear",
                                      "se_ard * linear", "matern52_ard + se", "(se_ard + linear) * rq"};

using test_support::random_normal;

// Kernel log parameters in [-0.7, 0.7], then a log noise variance in [log 0.02, log 0.3]: a range
// where every kernel family is well conditioned and no jitter is needed.
VectorXd random_gp_parameters(const Kernel& kernel, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-0.7, 0.7);
  std::uniform_real_distribution<double> noise(std::log(0.02), std::log(0.3));
  VectorXd theta(kernel.parameter_count() + 1);
  for (Index p = 0; p + 1 < theta.size(); ++p) theta[p] = u(rng);
  theta[theta.size() - 1] = noise(rng);
  return theta;
}

// k(a_i, b_j) for all rows of a and b, one Kernel::evaluate call per pair.
MatrixXd pairwise_kernel(const Kernel& kernel, const VectorXd& theta, const MatrixXd& a, const MatrixXd& b) {
  const RowMajorMatrix ra = a, rb = b;  // rows contiguous for evaluate()
  MatrixXd k(a.rows(), b.rows());
  for (Index i = 0; i < a.rows(); ++i)
    for (Index j = 0; j < b.rows(); ++j) k(i, j) = kernel.evaluate(theta.data(), ra.row(i).data(), rb.row(j).data());
  return k;
}

// Ky = K + noise I built pair by pair (independent of kernel_matrix.cpp).
MatrixXd reference_ky(const Kernel& kernel, const VectorXd& theta, const MatrixXd& z, double extra_diagonal = 0.0) {
  MatrixXd ky = pairwise_kernel(kernel, theta, z, z);
  ky.diagonal().array() += std::exp(theta[theta.size() - 1]) + extra_diagonal;
  return ky;
}

double reference_lml(const Kernel& kernel, const VectorXd& theta, const MatrixXd& z, const VectorXd& y) {
  const Eigen::LLT<MatrixXd> llt(reference_ky(kernel, theta, z));
  EXPECT_EQ(llt.info(), Eigen::Success);
  const VectorXd alpha = llt.solve(y);
  const double half_log_det = llt.matrixL().toDenseMatrix().diagonal().array().log().sum();
  return -0.5 * y.dot(alpha) - half_log_det - 0.5 * static_cast<double>(y.size()) * kLog2Pi;
}

std::string unprefixed(const std::string& name) {
  const auto dot = name.find('.');
  return dot == std::string::npos ? name : name.substr(dot + 1);
}

// A one-output Model straight from ExactGp::posterior.
std::shared_ptr<const Model> make_model(const Kernel& kernel, const VectorXd& theta, const ExactPosterior& post,
                                        const MatrixXd& z, const Standardization& input_std,
                                        double target_mean, double target_scale) {
  auto model = std::make_shared<Model>();
  for (Index k = 0; k < z.cols(); ++k) model->input_names.push_back(std::string("x").append(std::to_string(k)));  // not "x" + ...: GCC 12 -Wrestrict false positive
  model->input_standardization = input_std;
  model->training_inputs = z;
  model->outputs.push_back(test_support::output_model("y", kernel, theta, target_mean, target_scale, post));
  return model;
}

Standardization identity_standardization(Index d) {
  return Standardization{VectorXd::Zero(d), VectorXd::Ones(d)};
}

// ---------------------------------------------------------------- gradient vs finite differences

class LmlGradient : public ::testing::TestWithParam<const char*> {};

// Central differences with one Richardson step: fd = (4 D(h/2) - D(h)) / 3, error O(h^4). With
// h = 2e-3 the truncation error is far below the rounding error (~eps |LML| / h ~ 1e-11).
TEST_P(LmlGradient, MatchesCentralFiniteDifferences) {
  const int d = 3;
  const Index n = 30;
  const Kernel kernel = Kernel::parse(GetParam(), d);
  const MatrixXd z = random_normal(n, d, 11);
  const VectorXd y = random_normal(n, 1, 12).col(0);
  ExactGp gp(kernel, z, y);
  const std::vector<std::string> names = gp_parameter_names(kernel);
  for (unsigned trial = 0; trial < 3; ++trial) {
    const VectorXd theta = random_gp_parameters(kernel, 100 + trial);
    const LmlEvaluation eval = gp.log_marginal_likelihood(theta, true);
    ASSERT_TRUE(eval.ok) << eval.failure;
    ASSERT_EQ(eval.gradient.size(), gp.parameter_count());
    EXPECT_EQ(eval.jitter, 0.0);
    const auto lml = [&](const VectorXd& t) {
      const LmlEvaluation e = gp.log_marginal_likelihood(t, false);
      EXPECT_TRUE(e.ok) << e.failure;
      EXPECT_EQ(e.jitter, 0.0);
      EXPECT_EQ(e.gradient.size(), 0);
      return e.value;
    };
    const double norm = eval.gradient.norm();
    ASSERT_GT(norm, 0.0);
    for (Index p = 0; p < theta.size(); ++p) {
      const double h = 2e-3;
      const double fd = test_support::richardson_derivative(lml, theta, p, h);
      const double g = eval.gradient[p];
      // Relative error for substantial components, an absolute floor of 1e-2 |grad| for tiny ones.
      const double err = std::abs(g - fd) / std::max(std::abs(g), 1e-2 * norm);
      EXPECT_LT(err, 1e-6) << GetParam() << " trial " << trial << " " << names[p] << ": analytic " << g
                           << " fd " << fd << " |grad| " << norm;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(AllKernels, LmlGradient, ::testing::ValuesIn(kGradientSpecs),
                         [](const ::testing::TestParamInfo<const char*>& info) { return test_support::test_name(info.param); });

// ---------------------------------------------------------------- value vs independent Eigen LLT

TEST(ExactGp, LmlAndPosteriorMatchIndependentEigenComputation) {
  const int d = 3;
  const Index n = 40;
  const MatrixXd z = random_normal(n, d, 21);
  const VectorXd y = random_normal(n, 1, 22).col(0);
  for (const char* spec : kGradientSpecs) {
    const Kernel kernel = Kernel::parse(spec, d);
    ExactGp gp(kernel, z, y);
    const VectorXd theta = random_gp_parameters(kernel, 23);
    const LmlEvaluation eval = gp.log_marginal_likelihood(theta, false);
    ASSERT_TRUE(eval.ok) << spec << ": " << eval.failure;
    const double expected = reference_lml(kernel, theta, z, y);
    EXPECT_NEAR(eval.value, expected, 1e-10 * std::abs(expected)) << spec;
    // The gradient pass must not change the value.
    const LmlEvaluation with_grad = gp.log_marginal_likelihood(theta, true);
    EXPECT_EQ(with_grad.value, eval.value) << spec;

    const ExactPosterior post = gp.posterior(theta);
    EXPECT_EQ(post.jitter, 0.0);
    EXPECT_NEAR(post.log_marginal_likelihood, expected, 1e-10 * std::abs(expected)) << spec;
    const MatrixXd ky = reference_ky(kernel, theta, z);
    const Eigen::LLT<MatrixXd> llt(ky);
    const VectorXd alpha = llt.solve(y);
    EXPECT_LT((post.alpha - alpha).norm(), 1e-10 * alpha.norm()) << spec;
    const MatrixXd l = llt.matrixL();
    EXPECT_LT((post.cholesky - l).norm(), 1e-12 * l.norm()) << spec;
    // Strict upper triangle documented as zero.
    EXPECT_EQ(MatrixXd(post.cholesky.triangularView<Eigen::StrictlyUpper>()).norm(), 0.0) << spec;
  }
}

// ---------------------------------------------------------------- scikit-learn golden values

class SklearnGolden : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    std::ifstream file(std::string(GPCOMP_TEST_DATA_DIR) + "/sklearn_golden.json");
    ASSERT_TRUE(file) << "cannot open sklearn_golden.json";
    golden_ = std::make_unique<nlohmann::json>(nlohmann::json::parse(file));
  }
  static void TearDownTestSuite() { golden_.reset(); }

  static MatrixXd matrix(const nlohmann::json& rows) {
    MatrixXd m(static_cast<Index>(rows.size()), static_cast<Index>(rows.at(0).size()));
    for (Index i = 0; i < m.rows(); ++i)
      for (Index k = 0; k < m.cols(); ++k) m(i, k) = rows.at(i).at(k).get<double>();
    return m;
  }
  static VectorXd vector(const nlohmann::json& values) {
    VectorXd v(static_cast<Index>(values.size()));
    for (Index i = 0; i < v.size(); ++i) v[i] = values.at(i).get<double>();
    return v;
  }

  struct Data {
    MatrixXd raw_inputs, z;
    VectorXd raw_output, y;
    Standardization input_std;
    double output_mean = 0.0, output_std = 1.0;
  };
  static Data data() {
    const nlohmann::json& ds = golden_->at("dataset");
    Data out;
    out.raw_inputs = matrix(ds.at("inputs"));
    out.raw_output = vector(ds.at("output"));
    out.input_std.mean = vector(ds.at("input_mean"));
    out.input_std.scale = vector(ds.at("input_std"));
    out.output_mean = ds.at("output_mean").get<double>();
    out.output_std = ds.at("output_std").get<double>();
    out.z = standardize(out.raw_inputs, out.input_std);
    out.y = (out.raw_output.array() - out.output_mean) / out.output_std;
    return out;
  }

  static std::unique_ptr<nlohmann::json> golden_;
};

std::unique_ptr<nlohmann::json> SklearnGolden::golden_;

TEST_F(SklearnGolden, OurStandardisationReproducesTheStoredOne) {
  const Data d = data();
  const Standardization s = fit_standardization(d.raw_inputs);
  for (Index k = 0; k < s.mean.size(); ++k) {
    EXPECT_NEAR(s.mean[k], d.input_std.mean[k], 1e-14 * std::abs(d.input_std.mean[k]) + 1e-15);
    EXPECT_NEAR(s.scale[k], d.input_std.scale[k], 1e-14 * d.input_std.scale[k]);
  }
  const Standardization t = fit_standardization(d.raw_output);
  EXPECT_NEAR(t.mean[0], d.output_mean, 1e-14 * std::abs(d.output_mean));
  EXPECT_NEAR(t.scale[0], d.output_std, 1e-14 * d.output_std);
}

TEST_F(SklearnGolden, LmlGradientAndPredictionsAgree) {
  const Data d = data();
  const nlohmann::json& cases = golden_->at("cases");
  ASSERT_GE(cases.size(), 6u);
  for (const nlohmann::json& c : cases) {
    const std::string spec = c.at("kernel").get<std::string>();
    SCOPED_TRACE(spec);
    const Kernel kernel = Kernel::parse(spec, static_cast<int>(d.z.cols()));
    const std::vector<std::string> names = gp_parameter_names(kernel);
    const auto& expected_names = c.at("parameter_names");
    ASSERT_EQ(names.size(), expected_names.size());
    for (std::size_t p = 0; p < names.size(); ++p) EXPECT_EQ(unprefixed(names[p]), expected_names.at(p).get<std::string>());

    const VectorXd theta = vector(c.at("log_parameters"));
    ExactGp gp(kernel, d.z, d.y);
    const LmlEvaluation eval = gp.log_marginal_likelihood(theta, true);
    ASSERT_TRUE(eval.ok) << eval.failure;
    EXPECT_EQ(eval.jitter, 0.0);  // sklearn ran with alpha = 0
    const double lml = c.at("log_marginal_likelihood").get<double>();
    EXPECT_LE(std::abs(eval.value - lml), 1e-8 * std::abs(lml)) << eval.value << " vs " << lml;
    const VectorXd grad = vector(c.at("gradient"));
    ASSERT_EQ(eval.gradient.size(), grad.size());
    for (Index p = 0; p < grad.size(); ++p) {
      EXPECT_LE(std::abs(eval.gradient[p] - grad[p]), 1e-8 * std::max(std::abs(grad[p]), 1e-2 * grad.norm()))
          << names[p] << ": " << eval.gradient[p] << " vs " << grad[p];
    }

    // Predictions, in user units. sklearn's std is that of a noisy observation.
    const ExactPosterior post = gp.posterior(theta);
    Predictor predictor(make_model(kernel, theta, post, d.z, d.input_std, d.output_mean, d.output_std),
                        VarianceKind::observation);
    const MatrixXd test = matrix(c.at("test_inputs"));
    const VectorXd mean = vector(c.at("predictive_mean"));
    const VectorXd sd = vector(c.at("predictive_std"));
    MatrixXd means(test.rows(), 1), variances(test.rows(), 1);
    ASSERT_EQ(predictor.predict_batch(test, means, variances), PredictStatus::ok);
    for (Index i = 0; i < test.rows(); ++i) {
      EXPECT_LE(std::abs(means(i, 0) - mean[i]), 1e-8 * std::abs(mean[i])) << "test point " << i;
      EXPECT_LE(std::abs(std::sqrt(variances(i, 0)) - sd[i]), 1e-8 * sd[i]) << "test point " << i;
    }
  }
}

TEST_F(SklearnGolden, OptimumOfScikitLearnFit) {
  const Data d = data();
  const nlohmann::json& opt = golden_->at("optimum");
  const Kernel kernel = Kernel::parse(opt.at("kernel").get<std::string>(), static_cast<int>(d.z.cols()));
  const VectorXd theta = vector(opt.at("log_parameters"));
  ExactGp gp(kernel, d.z, d.y);
  const LmlEvaluation eval = gp.log_marginal_likelihood(theta, true);
  ASSERT_TRUE(eval.ok) << eval.failure;
  const double lml = opt.at("log_marginal_likelihood").get<double>();
  EXPECT_LE(std::abs(eval.value - lml), 1e-8 * std::abs(lml)) << eval.value << " vs " << lml;
  // At the optimum the gradient is ~1e-5: compare on the scale of the LML, not component-wise.
  const VectorXd grad = vector(opt.at("gradient"));
  EXPECT_LT((eval.gradient - grad).lpNorm<Eigen::Infinity>(), 1e-8 * std::abs(lml))
      << eval.gradient.transpose() << " vs " << grad.transpose();
  EXPECT_LT(eval.gradient.lpNorm<Eigen::Infinity>(), 1e-4);
}

// ---------------------------------------------------------------- two points, closed form

// SE kernel, one input, training inputs 0 and r, signal variance s2, noise variance n. With
// c = s2 exp(-r^2 / (2 l^2)) and a = s2 + n, the latent variance at the training input 0 is
//   var(r) = s2 - [s2 c] Ky^-1 [s2 c]^T = n (s2 a - c^2) / (a^2 - c^2),
// which decreases in c, so it grows with the separation from n s2 / (2 s2 + n) (coincident
// points: two observations of the same value) to n s2 / (s2 + n) (one observation), always
// below n, and tends to n itself as n / s2 -> 0. The observation variance adds n.
TEST(ExactGp, TwoTrainingPointsClosedForm) {
  const double l = 0.8;
  const double y1 = 0.7, y2 = -0.4;
  for (const double s2 : {1.0, 2.5}) {
    for (const double n : {0.1, 1e-3}) {
      const Kernel kernel = Kernel::parse("se", 1);
      const VectorXd theta = (VectorXd(3) << std::log(s2), std::log(l), std::log(n)).finished();
      const double a = s2 + n;
      double previous = 0.0;
      for (const double r : {0.0, 0.05, 0.3, 0.8, 1.5, 3.0, 6.0, 40.0}) {
        SCOPED_TRACE("s2 " + std::to_string(s2) + " n " + std::to_string(n) + " r " + std::to_string(r));
        const MatrixXd x = (MatrixXd(2, 1) << 0.0, r).finished();
        const VectorXd y = (VectorXd(2) << y1, y2).finished();
        ExactGp gp(kernel, x, y);
        const ExactPosterior post = gp.posterior(theta);
        ASSERT_EQ(post.jitter, 0.0);
        const double c = s2 * std::exp(-r * r / (2.0 * l * l));
        const double det = a * a - c * c;
        const double var = n * (s2 * a - c * c) / det;
        const double mean = (s2 * (a * y1 - c * y2) + c * (a * y2 - c * y1)) / det;

        const std::shared_ptr<const Model> model = make_model(kernel, theta, post, x, identity_standardization(1), 0.0, 1.0);
        Predictor latent(model, VarianceKind::latent);
        Predictor observed(model, VarianceKind::observation);
        const double at = 0.0;
        double m = 0.0, v = 0.0, m_obs = 0.0, v_obs = 0.0;
        ASSERT_EQ(latent.predict(&at, &m, &v), PredictStatus::ok);
        ASSERT_EQ(observed.predict(&at, &m_obs, &v_obs), PredictStatus::ok);
        EXPECT_NEAR(m, mean, 1e-11);
        EXPECT_EQ(m_obs, m);
        // var is a difference of O(s2) terms: allow for the cancellation.
        EXPECT_NEAR(v, var, 1e-13 * s2 + 1e-12 * var);
        EXPECT_NEAR(v_obs, var + n, 1e-13 * s2 + 1e-12 * (var + n));
        EXPECT_LE(v, n);
        EXPECT_GE(v, previous * (1.0 - 1e-12)) << "variance must grow with the separation";
        previous = v;
        if (r == 0.0) {
          EXPECT_NEAR(v, n * s2 / (2.0 * s2 + n), 1e-13 * s2);
        }
      }
      // Separated points: one observation each.
      EXPECT_NEAR(previous, n * s2 / (s2 + n), 1e-14);
      EXPECT_GE(previous, n * (1.0 - n / s2)) << "tends to n as n / s2 -> 0";
    }
  }
}

// ---------------------------------------------------------------- kernel ridge regression

// The GP mean k(x*, Z) (K + s_n^2 I)^-1 y is kernel ridge regression with lambda = s_n^2. KRR is
// solved here with Eigen's LDLT on a pairwise-built K + lambda I.
TEST(ExactGp, MeanEqualsKernelRidgeRegression) {
  const int d = 2;
  const Index n = 35;
  const MatrixXd z = random_normal(n, d, 31);
  const VectorXd y = random_normal(n, 1, 32).col(0);
  const MatrixXd test = random_normal(15, d, 33);
  for (const char* spec : {"se_ard", "matern52_ard + se", "rq * linear"}) {
    SCOPED_TRACE(spec);
    const Kernel kernel = Kernel::parse(spec, d);
    const VectorXd theta = random_gp_parameters(kernel, 34);
    const double lambda = std::exp(theta[theta.size() - 1]);
    MatrixXd k = pairwise_kernel(kernel, theta, z, z);
    k.diagonal().array() += lambda;
    const VectorXd coefficients = k.ldlt().solve(y);
    const VectorXd krr = pairwise_kernel(kernel, theta, test, z) * coefficients;

    ExactGp gp(kernel, z, y);
    const ExactPosterior post = gp.posterior(theta);
    ASSERT_EQ(post.jitter, 0.0);
    EXPECT_LT((post.alpha - coefficients).norm(), 1e-10 * coefficients.norm());
    Predictor predictor(make_model(kernel, theta, post, z, identity_standardization(d), 0.0, 1.0));
    MatrixXd means(test.rows(), 1);
    ASSERT_EQ(predictor.predict_batch(test, means), PredictStatus::ok);
    EXPECT_LT((means.col(0) - krr).lpNorm<Eigen::Infinity>(), 1e-10 * (1.0 + krr.lpNorm<Eigen::Infinity>()));
  }
}

// ---------------------------------------------------------------- degenerate data

void expect_finite(const LmlEvaluation& e) {
  EXPECT_TRUE(std::isfinite(e.value));
  EXPECT_TRUE(std::isfinite(e.jitter));
  EXPECT_TRUE(e.gradient.allFinite()) << e.gradient.transpose();
}

TEST(ExactGpDegenerate, DuplicateInputRows) {
  const int d = 2;
  MatrixXd z = random_normal(12, d, 41);
  z.bottomRows(6) = z.topRows(6);  // every row twice
  const VectorXd y = random_normal(12, 1, 42).col(0);  // different targets at the same input
  const Kernel kernel = Kernel::parse("se_ard", d);
  ExactGp gp(kernel, z, y);
  // With noise the duplicates are harmless.
  VectorXd theta = (VectorXd(4) << 0.0, 0.0, 0.0, std::log(0.05)).finished();
  LmlEvaluation e = gp.log_marginal_likelihood(theta, true);
  ASSERT_TRUE(e.ok) << e.failure;
  EXPECT_EQ(e.jitter, 0.0);
  expect_finite(e);
  EXPECT_NEAR(e.value, reference_lml(kernel, theta, z, y), 1e-10 * std::abs(e.value));
  // Without noise K is singular (rank 6): either jitter rescues it and is reported, or a message.
  theta[3] = -60.0;
  e = gp.log_marginal_likelihood(theta, true);
  if (e.ok) {
    EXPECT_GT(e.jitter, 0.0);
    expect_finite(e);
    const ExactPosterior post = gp.posterior(theta);
    EXPECT_EQ(post.jitter, e.jitter);
    EXPECT_TRUE(post.alpha.allFinite());
    Predictor predictor(make_model(kernel, theta, post, z, identity_standardization(d), 0.0, 1.0));
    MatrixXd means(z.rows(), 1), variances(z.rows(), 1);
    ASSERT_EQ(predictor.predict_batch(z, means, variances), PredictStatus::ok);
    EXPECT_TRUE(means.allFinite());
    EXPECT_TRUE(variances.allFinite());
    EXPECT_GE(variances.minCoeff(), 0.0);
    // Duplicates with different targets: the mean at a duplicated input is their average.
    for (Index i = 0; i < 6; ++i) EXPECT_NEAR(means(i, 0), 0.5 * (y[i] + y[i + 6]), 1e-4);
  } else {
    EXPECT_FALSE(e.failure.empty());
  }
}

// A kernel matrix that is exactly s2 * ones: length scale e^40 makes every exp(-r2/2) round to 1.
// Its Cholesky fails at the second pivot (exactly zero) until a jitter is added.
struct RankOneProblem {
  Kernel kernel = Kernel::parse("se", 2);
  MatrixXd z = random_normal(6, 2, 51);
  VectorXd y = random_normal(6, 1, 52).col(0);
  VectorXd theta = (VectorXd(3) << 0.0, 40.0, -200.0).finished();
};

TEST(ExactGpDegenerate, SingularKernelMatrixGetsJitterReported) {
  const RankOneProblem p;
  ExactGp gp(p.kernel, p.z, p.y);
  const LmlEvaluation e = gp.log_marginal_likelihood(p.theta, true);
  ASSERT_TRUE(e.ok) << e.failure;
  EXPECT_GT(e.jitter, 0.0);
  EXPECT_LE(e.jitter, 1e-4 * (1.0 + 1e-12));  // the default cap, relative to mean(diag Ky) = 1
  expect_finite(e);
  const ExactPosterior post = gp.posterior(p.theta);
  EXPECT_EQ(post.jitter, e.jitter);
  // The value is that of Ky with the reported jitter.
  const Eigen::LLT<MatrixXd> llt(reference_ky(p.kernel, p.theta, p.z, e.jitter));
  ASSERT_EQ(llt.info(), Eigen::Success);
  const VectorXd alpha = llt.solve(p.y);
  const double expected = -0.5 * p.y.dot(alpha) - MatrixXd(llt.matrixL()).diagonal().array().log().sum() -
                          3.0 * kLog2Pi;
  // Ky has eigenvalues ~jitter next to ~N: both computations lose about eps / jitter.
  EXPECT_NEAR(e.value, expected, 1e-4 * std::abs(expected));
}

TEST(ExactGpDegenerate, FailurePastTheJitterCapIsClear) {
  const RankOneProblem p;
  ExactGpOptions options;
  options.jitter.max_relative = 0.0;  // no jitter allowed
  ExactGp gp(p.kernel, p.z, p.y, options);
  const LmlEvaluation e = gp.log_marginal_likelihood(p.theta, true);
  EXPECT_FALSE(e.ok);
  EXPECT_NE(e.failure.find("Cholesky"), std::string::npos) << e.failure;
  EXPECT_FALSE(std::isnan(e.value));
  EXPECT_TRUE(std::isfinite(e.jitter));
  try {
    gp.posterior(p.theta);
    ADD_FAILURE() << "posterior did not throw";
  } catch (const Error& error) {
    EXPECT_EQ(error.code(), ErrorCode::numerical);
    EXPECT_NE(std::string(error.what()).find("jitter"), std::string::npos) << error.what();
  }
}

// The jitter reported with a failed factorisation should be the largest one actually tried. With
// max_relative = 0 only the jitter-free attempt is allowed, so that is 0 after one attempt.
TEST(ExactGpDegenerate, FailedFactorisationReportsAJitterThatWasTried) {
  const RankOneProblem p;
  KernelMatrixWorkspace ws;
  compute_kernel_matrix(p.kernel, p.theta.head(2), p.z, ws);
  MatrixXd factor;
  JitterPolicy policy;
  policy.max_relative = 0.0;
  const CholeskyReport report = factorize_with_jitter(kernel_matrix(p.kernel, ws), 0.0, factor, policy);
  EXPECT_FALSE(report.ok);
  EXPECT_EQ(report.attempts, 1);
  EXPECT_EQ(report.jitter, 0.0) << "reports a jitter that was never tried";
  // With the default policy the last attempt is the cap itself.
  const MatrixXd negative = -MatrixXd::Identity(4, 4);  // no jitter up to the cap helps
  const CholeskyReport capped = factorize_with_jitter(negative, 0.0, factor);
  EXPECT_FALSE(capped.ok);
  EXPECT_EQ(capped.attempts, 8);  // 0, 1e-10, ..., 1e-4
  EXPECT_NEAR(capped.jitter, 1e-4, 1e-16);
}

TEST(ExactGpDegenerate, ConstantInputColumn) {
  MatrixXd raw = random_normal(20, 3, 61);
  raw.col(1).setConstant(3.7);
  std::vector<Index> constant;
  const Standardization s = fit_standardization(raw, &constant);
  ASSERT_EQ(constant, std::vector<Index>{1});
  EXPECT_EQ(s.scale[1], 1.0);
  const MatrixXd z = standardize(raw, s);
  EXPECT_TRUE(z.allFinite());
  EXPECT_EQ(z.col(1).cwiseAbs().maxCoeff(), 0.0);
  const VectorXd y = random_normal(20, 1, 62).col(0);

  const Kernel kernel = Kernel::parse("se_ard", 3);
  ExactGp gp(kernel, z, y);
  const VectorXd theta = (VectorXd(5) << 0.2, -0.1, 0.3, 0.1, std::log(0.1)).finished();
  const LmlEvaluation e = gp.log_marginal_likelihood(theta, true);
  ASSERT_TRUE(e.ok) << e.failure;
  EXPECT_EQ(e.jitter, 0.0);
  expect_finite(e);
  // The constant column carries no information: zero gradient for its length scale, and the same
  // LML as the GP without that column.
  EXPECT_EQ(e.gradient[2], 0.0);
  MatrixXd reduced(20, 2);
  reduced << z.col(0), z.col(2);
  ExactGp without(Kernel::parse("se_ard", 2), reduced, y);
  const LmlEvaluation r = without.log_marginal_likelihood((VectorXd(4) << 0.2, -0.1, 0.1, std::log(0.1)).finished(), true);
  ASSERT_TRUE(r.ok);
  EXPECT_NEAR(e.value, r.value, 1e-12 * std::abs(r.value));
  EXPECT_NEAR(e.gradient[1], r.gradient[1], 1e-10 * r.gradient.norm());
  EXPECT_NEAR(e.gradient[4], r.gradient[3], 1e-10 * r.gradient.norm());
}

TEST(ExactGpDegenerate, ConstantOutput) {
  const MatrixXd z = random_normal(15, 2, 71);
  const VectorXd raw_y = VectorXd::Constant(15, 4.2);
  std::vector<Index> constant;
  const Standardization t = fit_standardization(raw_y, &constant);
  ASSERT_EQ(constant.size(), 1u);
  EXPECT_EQ(t.scale[0], 1.0);
  const VectorXd y = standardize(raw_y, t).col(0);
  EXPECT_LT(y.cwiseAbs().maxCoeff(), 1e-14);

  const Kernel kernel = Kernel::parse("matern32_ard + linear", 2);
  ExactGp gp(kernel, z, y);
  const VectorXd theta = random_gp_parameters(kernel, 72);
  const LmlEvaluation e = gp.log_marginal_likelihood(theta, true);
  ASSERT_TRUE(e.ok) << e.failure;
  expect_finite(e);
  // y = 0: the LML is the log-determinant term alone.
  const Eigen::LLT<MatrixXd> llt(reference_ky(kernel, theta, z));
  const double log_det_half = MatrixXd(llt.matrixL()).diagonal().array().log().sum();
  EXPECT_NEAR(e.value, -log_det_half - 7.5 * kLog2Pi, 1e-10 * std::abs(e.value));
  const ExactPosterior post = gp.posterior(theta);
  EXPECT_LT(post.alpha.cwiseAbs().maxCoeff(), 1e-12);
  Predictor predictor(make_model(kernel, theta, post, z, identity_standardization(2), t.mean[0], t.scale[0]));
  const MatrixXd test = random_normal(5, 2, 73);
  MatrixXd means(5, 1), variances(5, 1);
  ASSERT_EQ(predictor.predict_batch(test, means, variances), PredictStatus::ok);
  for (Index i = 0; i < 5; ++i) EXPECT_NEAR(means(i, 0), 4.2, 1e-12);
  EXPECT_TRUE(variances.allFinite());
  EXPECT_GE(variances.minCoeff(), 0.0);
}

// N = 1: Ky = s2 + n, LML = -y^2 / (2 (s2 + n)) - log(s2 + n) / 2 - log(2 pi) / 2, and
// dLML/dlog v = v (y^2 / (s2 + n)^2 - 1 / (s2 + n)) / 2 for v = s2 and v = n; the length scale
// has no influence on a single point.
TEST(ExactGpDegenerate, SingleTrainingRow) {
  const MatrixXd raw = (MatrixXd(1, 2) << 1.5, -2.0).finished();
  std::vector<Index> constant;
  const Standardization s = fit_standardization(raw, &constant);
  EXPECT_EQ(constant.size(), 2u);  // one row has no spread
  EXPECT_TRUE((s.scale.array() == 1.0).all());
  const MatrixXd z = standardize(raw, s);
  EXPECT_TRUE((z.array() == 0.0).all());
  const VectorXd y = VectorXd::Constant(1, 0.8);

  const Kernel kernel = Kernel::parse("se_ard", 2);
  const double s2 = 1.3, noise = 0.2;
  const VectorXd theta = (VectorXd(4) << std::log(s2), 0.4, -0.3, std::log(noise)).finished();
  ExactGp gp(kernel, z, y);
  const LmlEvaluation e = gp.log_marginal_likelihood(theta, true);
  ASSERT_TRUE(e.ok) << e.failure;
  EXPECT_EQ(e.jitter, 0.0);
  const double a = s2 + noise, yy = y[0] * y[0];
  EXPECT_NEAR(e.value, -0.5 * yy / a - 0.5 * std::log(a) - 0.5 * kLog2Pi, 1e-14);
  EXPECT_NEAR(e.gradient[0], 0.5 * s2 * (yy / (a * a) - 1.0 / a), 1e-14);
  EXPECT_EQ(e.gradient[1], 0.0);
  EXPECT_EQ(e.gradient[2], 0.0);
  EXPECT_NEAR(e.gradient[3], 0.5 * noise * (yy / (a * a) - 1.0 / a), 1e-14);

  const ExactPosterior post = gp.posterior(theta);
  Predictor predictor(make_model(kernel, theta, post, z, s, 0.0, 1.0));
  const double x[2] = {1.5, -2.0};
  double m = 0.0, v = 0.0;
  ASSERT_EQ(predictor.predict(x, &m, &v), PredictStatus::ok);
  EXPECT_NEAR(m, s2 * y[0] / a, 1e-14);
  EXPECT_NEAR(v, s2 - s2 * s2 / a, 1e-14);
}

TEST(ExactGpDegenerate, BadShapesAndParametersFailClearly) {
  const Kernel kernel = Kernel::parse("se_ard", 2);
  try {
    ExactGp gp(kernel, MatrixXd(0, 2), VectorXd(0));
    ADD_FAILURE() << "no error for N = 0";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::too_few_rows);
  }
  EXPECT_THROW({ ExactGp bad(kernel, MatrixXd::Zero(3, 2), VectorXd::Zero(4)); }, Error);
  EXPECT_THROW({ ExactGp bad(kernel, MatrixXd::Zero(3, 3), VectorXd::Zero(3)); }, Error);

  ExactGp gp(kernel, random_normal(5, 2, 81), random_normal(5, 1, 82).col(0));
  EXPECT_THROW(gp.log_marginal_likelihood(VectorXd::Zero(3), true), Error);

  VectorXd theta = VectorXd::Zero(4);
  theta[1] = std::numeric_limits<double>::quiet_NaN();
  LmlEvaluation e = gp.log_marginal_likelihood(theta, true);
  EXPECT_FALSE(e.ok);
  EXPECT_FALSE(e.failure.empty());
  EXPECT_FALSE(std::isnan(e.value));
  EXPECT_THROW(gp.posterior(theta), Error);

  // exp(800) overflows: the kernel matrix is infinite.
  theta = VectorXd::Zero(4);
  theta[0] = 800.0;
  e = gp.log_marginal_likelihood(theta, true);
  EXPECT_FALSE(e.ok);
  EXPECT_FALSE(e.failure.empty());
  EXPECT_FALSE(std::isnan(e.value));
  EXPECT_TRUE(e.gradient.allFinite());
}

// ---------------------------------------------------------------- thread determinism

TEST(ExactGp, LmlAndGradientBitIdenticalForAnyThreadCount) {
  const int d = 4;
  const Index n = 300;
  const MatrixXd z = random_normal(n, d, 91);
  const VectorXd y = random_normal(n, 1, 92).col(0);
  for (const char* spec : {"se_ard", "(se_ard + linear) * rq", "matern52_ard + se"}) {
    SCOPED_TRACE(spec);
    const Kernel kernel = Kernel::parse(spec, d);
    const VectorXd theta = random_gp_parameters(kernel, 93);
    LmlEvaluation first;
    for (const int threads : {1, 2, 5}) {
      ExactGpOptions options;
      options.threads = threads;
      ExactGp gp(kernel, z, y, options);
      const LmlEvaluation e = gp.log_marginal_likelihood(theta, true);
      ASSERT_TRUE(e.ok) << e.failure;
      if (threads == 1) {
        first = e;
        continue;
      }
      EXPECT_EQ(e.value, first.value) << "threads " << threads;
      ASSERT_EQ(e.gradient.size(), first.gradient.size());
      for (Index p = 0; p < e.gradient.size(); ++p) {
        EXPECT_EQ(e.gradient[p], first.gradient[p]) << "threads " << threads << " parameter " << p;
      }
    }
  }
}

}  // namespace
}  // namespace gpcomp::train
