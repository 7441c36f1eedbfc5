// Sparse GPs (FITC, VFE): exactness when U = X, gradients against finite differences, the VFE
// bound's ordering, stability with near-duplicate inducing inputs, determinism.
#include <cmath>
#include <algorithm>
#include <limits>
#include <numbers>
#include <random>
#include <set>

#include <Eigen/Cholesky>
#include <gtest/gtest.h>

#include "gpcomp/train/dataset.hpp"
#include "gpcomp/train/exact_gp.hpp"
#include "gpcomp/train/fit.hpp"
#include "gpcomp/train/inducing.hpp"
#include "gpcomp/runtime/predictor.hpp"
#include "gpcomp/train/sparse_gp.hpp"
#include "test_support.hpp"

namespace gpcomp::train {
using runtime::BasisFamily;
using runtime::Kernel;
using runtime::Model;
using runtime::ModelMethod;
using runtime::OutputModel;
using runtime::PredictStatus;
using runtime::Predictor;
using runtime::method_name;

namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;
using test_support::random_normal;
using test_support::richardson_derivative;

VectorXd smooth_targets(const MatrixXd& z, unsigned seed) {
  const VectorXd noise = random_normal(z.rows(), 1, seed).col(0);
  VectorXd y(z.rows());
  for (Index i = 0; i < z.rows(); ++i) y[i] = std::sin(2.0 * z(i, 0)) + 0.3 * z.row(i).sum() + 0.1 * noise[i];
  return y;
}

// The kernel's log-parameters in [-0.5, 0.5], then log noise 0.05.
VectorXd random_theta(const Kernel& kernel, unsigned seed) {
  VectorXd theta(kernel.parameter_count() + 1);
  theta << test_support::uniform_log_parameters(kernel, 0.5, seed), std::log(0.05);
  return theta;
}

SparseGpOptions options_for(ModelMethod method, Index block = 256, int threads = 1) {
  SparseGpOptions o;
  o.method = method;
  o.block_rows = block;
  o.threads = threads;
  return o;
}

class SparseAtTrainingInputs : public ::testing::TestWithParam<ModelMethod> {};

// U = X: Qff = Kff, so both objectives are the exact LML and the posteriors the exact one.
TEST_P(SparseAtTrainingInputs, EqualsTheExactGp) {
  const Kernel kernel = Kernel::parse("se_ard", 2);
  const MatrixXd z = 2.0 * random_normal(30, 2, 11);
  const VectorXd y = smooth_targets(z, 12);
  VectorXd theta(4);
  theta << 0.0, std::log(1.5), std::log(2.0), std::log(0.1);
  ExactGp exact(kernel, z, y);
  const LmlEvaluation e = exact.log_marginal_likelihood(theta, true);
  ASSERT_TRUE(e.ok);
  SparseGp sparse(kernel, z, y, z, options_for(GetParam(), 7));
  const SparseEvaluation s = sparse.objective(theta, true);
  ASSERT_TRUE(s.ok) << s.failure;
  EXPECT_EQ(s.jitter, 0.0);
  EXPECT_NEAR(s.value, e.value, 1e-8 * std::abs(e.value));
  for (Index p = 0; p < theta.size(); ++p) EXPECT_NEAR(s.gradient[p], e.gradient[p], 1e-6 * (1.0 + std::abs(e.gradient[p])));

  const ExactPosterior ep = exact.posterior(theta);
  const SparsePosterior sp = sparse.posterior(theta);
  const MatrixXd x = random_normal(9, 2, 13);
  VectorXd mean, variance;
  sparse_predict(kernel, theta, z, sp, x, mean, variance);
  for (Index i = 0; i < x.rows(); ++i) {
    const VectorXd xi = x.row(i).transpose();  // contiguous, as Kernel::evaluate reads
    VectorXd k(z.rows());
    for (Index j = 0; j < z.rows(); ++j) {
      const VectorXd zj = z.row(j).transpose();
      k[j] = kernel.evaluate(theta.data(), xi.data(), zj.data());
    }
    const double exact_mean = k.dot(ep.alpha);
    VectorXd v = k;
    ep.cholesky.triangularView<Eigen::Lower>().solveInPlace(v);
    const double exact_var = kernel.evaluate(theta.data(), xi.data(), xi.data()) - v.squaredNorm();
    EXPECT_NEAR(mean[i], exact_mean, 1e-7 * (1.0 + std::abs(exact_mean))) << "row " << i;
    EXPECT_NEAR(variance[i], exact_var, 1e-7) << "row " << i;
  }
}

INSTANTIATE_TEST_SUITE_P(Methods, SparseAtTrainingInputs, ::testing::Values(ModelMethod::vfe, ModelMethod::fitc),
                         [](const auto& info) { return std::string(method_name(info.param)); });

// At U != X, against the textbook formulas computed densely (N x N, Eigen's LLT): FITC's
// log N(y | 0, Qff + diag(Kff - Qff) + s2 I) and VFE's log N(y | 0, Qff + s2 I) - tr(Kff - Qff) / (2 s2),
// with Qff = Kfu Kuu^-1 Kuf.
TEST(SparseObjective, MatchesTheDenseFormulas) {
  const int d = 2;
  const Kernel kernel = Kernel::parse("matern52_ard + linear", d);
  const MatrixXd z = random_normal(60, d, 81);
  const VectorXd y = smooth_targets(z, 82);
  const MatrixXd u = 1.3 * random_normal(9, d, 83);
  const VectorXd theta = random_theta(kernel, 84);
  const double s2 = std::exp(theta[theta.size() - 1]);
  const auto k = [&](const MatrixXd& a, const MatrixXd& b) {
    MatrixXd out(a.rows(), b.rows());
    for (Index i = 0; i < a.rows(); ++i) {
      const VectorXd ai = a.row(i).transpose();
      for (Index j = 0; j < b.rows(); ++j) {
        const VectorXd bj = b.row(j).transpose();
        out(i, j) = kernel.evaluate(theta.data(), ai.data(), bj.data());
      }
    }
    return out;
  };
  const MatrixXd kuf = k(u, z), kff = k(z, z);
  const MatrixXd qff = kuf.transpose() * k(u, u).llt().solve(kuf);
  const auto log_normal = [&](const MatrixXd& sigma) {
    const Eigen::LLT<MatrixXd> llt(sigma);
    const double log_det = 2.0 * MatrixXd(llt.matrixL()).diagonal().array().log().sum();
    return -0.5 * y.dot(llt.solve(y)) - 0.5 * log_det - 0.5 * static_cast<double>(y.size()) * std::log(2.0 * std::numbers::pi);
  };
  const MatrixXd identity = MatrixXd::Identity(z.rows(), z.rows());
  const double vfe = log_normal(qff + s2 * identity) - (kff - qff).trace() / (2.0 * s2);
  const MatrixXd fitc_diagonal = (kff - qff).diagonal().asDiagonal();
  const double fitc = log_normal(qff + MatrixXd(fitc_diagonal) + s2 * identity);
  SparseGp vfe_gp(kernel, z, y, u, options_for(ModelMethod::vfe, 16));
  SparseGp fitc_gp(kernel, z, y, u, options_for(ModelMethod::fitc, 16));
  EXPECT_NEAR(vfe_gp.objective(theta, false).value, vfe, 1e-9 * std::abs(vfe));
  EXPECT_NEAR(fitc_gp.objective(theta, false).value, fitc, 1e-9 * std::abs(fitc));
}

struct GradientCase {
  const char* kernel;
  ModelMethod method;
};

class SparseGradient : public ::testing::TestWithParam<GradientCase> {};

// Every hyperparameter and every inducing coordinate against Richardson-extrapolated central
// differences; blocks of 7 rows so several blocks and groups contribute.
TEST_P(SparseGradient, MatchesFiniteDifferences) {
  const int d = 3;
  const Kernel kernel = Kernel::parse(GetParam().kernel, d);
  const MatrixXd z = random_normal(40, d, 21);
  const VectorXd y = smooth_targets(z, 22);
  const MatrixXd u = 1.2 * random_normal(6, d, 23);
  SparseGp gp(kernel, z, y, u, options_for(GetParam().method, 7, 2));
  const VectorXd theta = random_theta(kernel, 24);
  const SparseEvaluation e = gp.objective(theta, true, true);
  ASSERT_TRUE(e.ok) << e.failure;
  ASSERT_EQ(e.gradient.size(), theta.size());
  ASSERT_EQ(e.inducing_gradient.rows(), u.rows());
  const auto value = [&](const VectorXd& t) {
    const SparseEvaluation v = gp.objective(t, false);
    EXPECT_TRUE(v.ok) << v.failure;
    return v.value;
  };
  for (Index p = 0; p < theta.size(); ++p) {
    const double fd = richardson_derivative(value, theta, p, 1e-3);
    EXPECT_NEAR(e.gradient[p], fd, 1e-6 * (1.0 + std::abs(fd))) << "parameter " << p;
  }
  const VectorXd flat = Eigen::Map<const VectorXd>(u.data(), u.size());
  const auto value_in_u = [&](const VectorXd& f) {
    SparseGp moved(kernel, z, y, Eigen::Map<const MatrixXd>(f.data(), u.rows(), u.cols()),
                   options_for(GetParam().method, 7, 2));
    const SparseEvaluation v = moved.objective(theta, false);
    EXPECT_TRUE(v.ok) << v.failure;
    return v.value;
  };
  for (Index i = 0; i < flat.size(); ++i) {
    const double fd = richardson_derivative(value_in_u, flat, i, 1e-3);
    EXPECT_NEAR(e.inducing_gradient(i % u.rows(), i / u.rows()), fd, 1e-6 * (1.0 + std::abs(fd))) << "coordinate " << i;
  }
}

INSTANTIATE_TEST_SUITE_P(
    Kernels, SparseGradient,
    ::testing::Values(GradientCase{"se_ard", ModelMethod::vfe}, GradientCase{"se_ard", ModelMethod::fitc},
                      GradientCase{"matern52_ard", ModelMethod::vfe}, GradientCase{"matern32", ModelMethod::fitc},
                      GradientCase{"rq_ard", ModelMethod::vfe}, GradientCase{"se_ard + linear", ModelMethod::fitc},
                      GradientCase{"se * matern52_ard", ModelMethod::vfe},
                      GradientCase{"linear * se + matern32_ard", ModelMethod::fitc},
                      GradientCase{"matern12_ard", ModelMethod::vfe}),
    [](const auto& info) {
      return test_support::test_name(info.param.kernel) + "_" + method_name(info.param.method);
    });

// Titsias's bound: never above the exact LML, and with nested inducing sets it only rises.
TEST(SparseVfe, BoundIsBelowTheLmlAndRisesWithNestedInducingSets) {
  const Kernel kernel = Kernel::parse("matern52_ard", 2);
  const MatrixXd z = 1.5 * random_normal(80, 2, 31);
  const VectorXd y = smooth_targets(z, 32);
  VectorXd theta(4);
  theta << 0.0, std::log(0.8), std::log(1.2), std::log(0.02);
  ExactGp exact(kernel, z, y);
  const double lml = exact.log_marginal_likelihood(theta, false).value;
  const std::vector<Index> order = random_subset(z.rows(), z.rows(), 33);  // all rows, in order
  std::mt19937 rng(34);
  std::vector<Index> shuffled = order;
  std::shuffle(shuffled.begin(), shuffled.end(), rng);
  double previous = -std::numeric_limits<double>::infinity();
  for (Index m : {2, 5, 10, 20, 40, 80}) {
    const MatrixXd u = select_rows(z, std::vector<Index>(shuffled.begin(), shuffled.begin() + m));
    SparseGp gp(kernel, z, y, u, options_for(ModelMethod::vfe));
    const SparseEvaluation e = gp.objective(theta, false);
    ASSERT_TRUE(e.ok) << e.failure;
    EXPECT_LE(e.value, lml + 1e-8 * std::abs(lml)) << "M = " << m;
    EXPECT_GE(e.value, previous - 1e-8 * std::abs(lml)) << "M = " << m;
    previous = e.value;
  }
  EXPECT_NEAR(previous, lml, 1e-7 * std::abs(lml));  // M = N: the bound is tight
}

// Two inducing inputs 1e-10 apart make K(U, U) singular to working precision: the jitter grows,
// is reported, and value and gradients stay finite.
TEST(SparseStability, NearDuplicateInducingInputsStayFinite) {
  const Kernel kernel = Kernel::parse("se_ard", 2);
  const MatrixXd z = random_normal(50, 2, 41);
  const VectorXd y = smooth_targets(z, 42);
  MatrixXd u = random_normal(8, 2, 43);
  u.row(1) = u.row(0);
  u(1, 0) += 1e-10;
  for (ModelMethod method : {ModelMethod::vfe, ModelMethod::fitc}) {
    SparseGp gp(kernel, z, y, u, options_for(method));
    const SparseEvaluation e = gp.objective(VectorXd::Constant(4, 0.0), true, true);
    ASSERT_TRUE(e.ok) << e.failure;
    EXPECT_GT(e.jitter, 0.0);
    EXPECT_TRUE(std::isfinite(e.value));
    EXPECT_TRUE(e.gradient.allFinite());
    EXPECT_TRUE(e.inducing_gradient.allFinite());
    const SparsePosterior post = gp.posterior(VectorXd::Constant(4, 0.0));
    EXPECT_TRUE(post.alpha.allFinite());
  }
}

// Row groups are fixed, so the thread count cannot change a single bit; the block size only
// changes the order of summation.
TEST(SparseDeterminism, ThreadsDoNotChangeTheResultAndBlocksBarely) {
  const Kernel kernel = Kernel::parse("se_ard + linear", 3);
  const MatrixXd z = random_normal(300, 3, 51);
  const VectorXd y = smooth_targets(z, 52);
  const MatrixXd u = kmeans_inducing(z, 20, 53);
  const VectorXd theta = random_theta(kernel, 54);
  SparseGp one(kernel, z, y, u, options_for(ModelMethod::fitc, 16, 1));
  SparseGp three(kernel, z, y, u, options_for(ModelMethod::fitc, 16, 3));
  SparseGp big(kernel, z, y, u, options_for(ModelMethod::fitc, 1000, 1));
  const SparseEvaluation a = one.objective(theta, true, true);
  const SparseEvaluation b = three.objective(theta, true, true);
  const SparseEvaluation c = big.objective(theta, true, true);
  ASSERT_TRUE(a.ok && b.ok && c.ok);
  EXPECT_EQ(a.value, b.value);
  EXPECT_EQ(a.gradient, b.gradient);
  EXPECT_EQ(a.inducing_gradient, b.inducing_gradient);
  EXPECT_NEAR(a.value, c.value, 1e-11 * std::abs(a.value));
  EXPECT_TRUE(a.gradient.isApprox(c.gradient, 1e-10));
}

// fit_gp's sparse models predict, through the runtime Predictor (packed k^T S k variance), what
// the two-triangular-solve reference gives, for both methods and an optimised U.
TEST(SparseFit, RuntimePredictorMatchesTheReference) {
  const MatrixXd x = 1.5 * random_normal(400, 3, 71);
  MatrixXd y(400, 1);
  y.col(0) = (3.0 + 2.0 * smooth_targets(x, 72).array()).matrix();
  for (const char* method : {"vfe", "fitc"}) {
    MatrixXd fixed_u;
    for (bool optimize : {false, true}) {
      SCOPED_TRACE(std::string(method) + (optimize ? " optimised U" : " fixed U"));
      FitOptions options;
      options.kernel = "matern52_ard";
      options.method = method_from_name(method);
      options.inducing = 15;
      options.optimize_inducing = optimize;
      options.optimizer.max_iterations = 60;
      const FitResult fit = fit_gp(make_dataset(x, y, {"a", "b", "c"}, {"r"}), options);
      EXPECT_STREQ(method_name(fit.method), method);
      const auto model = std::make_shared<const Model>(fit.model);
      const OutputModel& o = model->outputs[0];
      ASSERT_EQ(o.inducing_inputs.rows(), 15);
      Predictor predictor(model);
      const MatrixXd test = 1.5 * random_normal(20, 3, 73);
      const MatrixXd z = (test.rowwise() - model->input_standardization.mean.transpose()).array().rowwise() /
                         model->input_standardization.scale.transpose().array();
      SparsePosterior post;
      post.alpha = o.alpha;
      post.inducing_cholesky = o.cholesky;
      post.posterior_cholesky = o.posterior_cholesky;
      VectorXd mean, variance;
      sparse_predict(o.kernel, o.log_parameters, o.inducing_inputs, post, z, mean, variance);
      for (Index i = 0; i < test.rows(); ++i) {
        const VectorXd xi = test.row(i).transpose();
        double m = 0.0, v = 0.0;
        ASSERT_EQ(predictor.predict(xi.data(), &m, &v), PredictStatus::ok);
        // k . alpha: alpha grows with the conditioning of K(U, U) (about 1e-9 here once U moves), so
        // the last-bit differences of the two kernel evaluations show at 1e-9, not 1e-15.
        EXPECT_NEAR(m, o.target_mean + o.target_scale * mean[i], 1e-8 * (1.0 + std::abs(m)));
        EXPECT_NEAR(v, o.target_scale * o.target_scale * variance[i], 1e-9 * o.target_scale * o.target_scale);
      }
      if (!optimize) fixed_u = o.inducing_inputs;
      if (optimize) {
        EXPECT_GT((o.inducing_inputs - fixed_u).norm(), 1e-3);  // the inducing inputs moved
      }
    }
  }
}

TEST(Inducing, SubsetsAndKmeansAreSeededAndValid) {
  const MatrixXd z = random_normal(200, 2, 61);
  const std::vector<Index> r = random_subset(200, 30, 7);
  EXPECT_EQ(r, random_subset(200, 30, 7));
  EXPECT_NE(r, random_subset(200, 30, 8));
  EXPECT_EQ(std::set<Index>(r.begin(), r.end()).size(), 30u);
  const std::vector<Index> g = greedy_subset(z, 30, 7);
  EXPECT_EQ(std::set<Index>(g.begin(), g.end()).size(), 30u);
  // Farthest-point traversal covers the extremes: the rows of largest |z| are in it.
  Index far = 0;
  z.rowwise().squaredNorm().maxCoeff(&far);
  EXPECT_NE(std::find(g.begin(), g.end(), far), g.end());
  // k-means centres: from one blob per corner, one centre lands in each blob.
  MatrixXd blobs(400, 2);
  const MatrixXd noise = 0.05 * random_normal(400, 2, 62);
  for (Index i = 0; i < 400; ++i) {
    blobs(i, 0) = (i % 4 < 2 ? -3.0 : 3.0) + noise(i, 0);
    blobs(i, 1) = (i % 2 == 0 ? -3.0 : 3.0) + noise(i, 1);
  }
  const MatrixXd centres = kmeans_inducing(blobs, 4, 63);
  EXPECT_EQ(centres, kmeans_inducing(blobs, 4, 63));
  for (Index c = 0; c < 4; ++c) EXPECT_NEAR(centres.row(c).cwiseAbs().minCoeff(), 3.0, 0.05) << centres;
  std::set<std::pair<int, int>> corners;
  for (Index c = 0; c < 4; ++c) corners.insert({centres(c, 0) > 0, centres(c, 1) > 0});
  EXPECT_EQ(corners.size(), 4u);
  test_support::error_message([&] { random_subset(10, 11, 0); }, ErrorCode::bad_parameter);
}

}  // namespace
}  // namespace gpcomp::train

namespace gpcomp::train {
namespace {

// Explicit basis columns in the sparse GPs: at U = X the objective, gradient, beta's posterior
// and the prediction are the exact GP's with the same basis (normal, vague and information-form
// priors); at U != X the gradient matches finite differences.
MatrixXd linear_basis(const MatrixXd& z) {
  MatrixXd h(z.rows(), z.cols() + 1);
  h << MatrixXd::Ones(z.rows(), 1), z;
  return h;
}

std::vector<BasisPrior> test_priors() {
  BasisPrior information;
  information.kind = BasisPrior::Kind::information;
  MatrixXd s(3, 3);
  s << 2.0, 0.3, -0.2, 0.3, 1.0, 0.1, -0.2, 0.1, 0.5;
  information.precision = s.inverse();
  information.information = information.precision * Eigen::Vector3d(0.5, -1.0, 0.25);
  return {parse_basis_prior("normal:2"), parse_basis_prior("vague"), information};
}

TEST_P(SparseAtTrainingInputs, WithABasisEqualsTheExactGpWithTheSameBasis) {
  const Kernel kernel = Kernel::parse("se_ard", 2);
  const MatrixXd z = 2.0 * random_normal(30, 2, 11);
  const VectorXd y = smooth_targets(z, 12);
  const MatrixXd h = linear_basis(z);
  VectorXd theta(4);
  theta << 0.0, std::log(1.5), std::log(2.0), std::log(0.1);
  for (const BasisPrior& prior : test_priors()) {
    SCOPED_TRACE(static_cast<int>(prior.kind));
    ExactGpOptions exact_options;
    exact_options.basis_prior = prior;
    ExactGp exact(kernel, z, y, exact_options, h);
    const LmlEvaluation e = exact.log_marginal_likelihood(theta, true);
    ASSERT_TRUE(e.ok) << e.failure;
    SparseGpOptions options = options_for(GetParam(), 7);
    options.basis_prior = prior;
    SparseGp sparse(kernel, z, y, z, options, h);
    const SparseEvaluation s = sparse.objective(theta, true);
    ASSERT_TRUE(s.ok) << s.failure;
    EXPECT_NEAR(s.value, e.value, 1e-8 * std::abs(e.value));
    for (Index p = 0; p < theta.size(); ++p) EXPECT_NEAR(s.gradient[p], e.gradient[p], 1e-6 * (1.0 + std::abs(e.gradient[p])));
    const ExactPosterior ep = exact.posterior(theta);
    const SparsePosterior sp = sparse.posterior(theta);
    EXPECT_LT((sp.basis.mean - ep.basis.mean).norm(), 1e-7 * (1.0 + ep.basis.mean.norm()));
    EXPECT_LT((sp.basis.covariance - ep.basis.covariance).norm(), 1e-7 * (1.0 + ep.basis.covariance.norm()));
    // The runtime's formula for both: mean k^T alpha + h^T beta, and r^T cov r with r = h - S^T k.
    const MatrixXd x = random_normal(6, 2, 13);
    for (Index i = 0; i < x.rows(); ++i) {
      const VectorXd xi = x.row(i).transpose();
      VectorXd k(z.rows());
      for (Index j = 0; j < z.rows(); ++j) {
        const VectorXd zj = z.row(j).transpose();
        k[j] = kernel.evaluate(theta.data(), xi.data(), zj.data());
      }
      const Eigen::Vector3d hi(1.0, xi[0], xi[1]);
      const double exact_mean = k.dot(ep.alpha) + hi.dot(ep.basis.mean);
      const double sparse_mean = k.dot(sp.alpha) + hi.dot(sp.basis.mean);
      EXPECT_NEAR(sparse_mean, exact_mean, 1e-7 * (1.0 + std::abs(exact_mean))) << "row " << i;
      const VectorXd re = hi - ep.basis_solve.transpose() * k, rs = hi - sp.basis_solve.transpose() * k;
      EXPECT_NEAR(rs.dot(sp.basis.covariance * rs), re.dot(ep.basis.covariance * re), 1e-7) << "row " << i;
    }
  }
}

TEST_P(SparseGradient, WithABasisMatchesFiniteDifferences) {
  const ModelMethod method = GetParam().method;
  const Kernel kernel = Kernel::parse(GetParam().kernel, 2);
  const MatrixXd z = random_normal(40, 2, 31);
  const VectorXd y = smooth_targets(z, 32);
  const MatrixXd u = random_normal(9, 2, 33);
  const VectorXd theta = random_theta(kernel, 34);
  for (const BasisPrior& prior : test_priors()) {
    SCOPED_TRACE(static_cast<int>(prior.kind));
    SparseGpOptions options = options_for(method, 11);
    options.basis_prior = prior;
    SparseGp gp(kernel, z, y, u, options, linear_basis(z));
    const SparseEvaluation e = gp.objective(theta, true, true);
    ASSERT_TRUE(e.ok) << e.failure;
    for (Index p = 0; p < theta.size(); ++p) {
      const double fd = richardson_derivative([&](const VectorXd& t) { return gp.objective(t, false).value; }, theta, p, 1e-3);
      EXPECT_NEAR(e.gradient[p], fd, 1e-6 * (1.0 + std::abs(fd))) << "parameter " << p;
    }
    for (Index j = 0; j < u.rows(); j += 4) {
      MatrixXd up = u, down = u;
      up(j, 1) += 1e-5;
      down(j, 1) -= 1e-5;
      gp.set_inducing(up);
      const double f_up = gp.objective(theta, false).value;
      gp.set_inducing(down);
      const double f_down = gp.objective(theta, false).value;
      gp.set_inducing(u);
      EXPECT_NEAR(e.inducing_gradient(j, 1), (f_up - f_down) / 2e-5, 1e-5 * (1.0 + std::abs(e.inducing_gradient(j, 1))));
    }
  }
}

TEST(SparseFit, ABasisThroughFitGpAndTheRuntime) {
  const MatrixXd x = 1.5 * random_normal(300, 3, 81);
  MatrixXd y(300, 1);
  const VectorXd noise = random_normal(300, 1, 82).col(0);
  y.col(0) = 2.0 * x.col(0) - x.col(2) + 0.3 * (2.0 * x.col(0)).array().sin().matrix() + 0.05 * noise;
  for (const char* method : {"vfe", "fitc"}) {
    SCOPED_TRACE(method);
    FitOptions options;
    options.method = method_from_name(method);
    options.inducing = 20;
    options.basis = BasisFamily::linear;
    options.optimizer.max_iterations = 60;
    const FitResult fit = fit_gp(make_dataset(x, y, {"a", "b", "c"}, {"r"}), options);
    const auto model = std::make_shared<const Model>(fit.model);
    const OutputModel& o = model->outputs[0];
    ASSERT_EQ(o.basis_mean.size(), 4);
    ASSERT_EQ(o.basis_solve.rows(), 20);
    Predictor predictor(model);
    const MatrixXd far = 4.0 * random_normal(10, 3, 83);  // far out, where the trend carries the mean
    for (Index i = 0; i < far.rows(); ++i) {
      const VectorXd xi = far.row(i).transpose();
      double m = 0.0, v = 0.0;
      ASSERT_EQ(predictor.predict(xi.data(), &m, &v), PredictStatus::ok);
      // The GP part fades far out; the trend stays, give or take the bounded sine.
      const double trend = 2.0 * xi[0] - xi[2];
      EXPECT_NEAR(m, trend, 0.4 + 0.05 * std::abs(trend)) << "row " << i;
      EXPECT_GT(v, 0.0);
    }
  }
}

}  // namespace
}  // namespace gpcomp::train
