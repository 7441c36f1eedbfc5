// Kernel conformance: every spec of test_support::kKernelSpecs through every driver of the kernel
// engine, against the plain one-pair reference Kernel::evaluate, and every derivative against
// Richardson finite differences of that reference:
//   square      compute_kernel_matrix (lower triangle), kernel_gradient_contraction
//   rectangular compute_cross_kernel, cross_kernel_gradient (hyperparameters and rows of A)
//   diagonal    kernel_diagonal, kernel_diagonal_gradient
//   one row     Predictor: mean k(z, Z)^T alpha and variance k(z, z) - |L^-1 k(z, Z)|^2, and a
//               sparse model's mean k(z, U)^T alpha
// A new kernel family joins by adding its specs to kKernelSpecs.
#include <gtest/gtest.h>

#include <memory>

#include "gpcomp/train/cross_kernel.hpp"
#include "gpcomp/train/kernel_matrix.hpp"
#include "gpcomp/runtime/kernel.hpp"
#include "gpcomp/runtime/predictor.hpp"
#include "test_support.hpp"

namespace gpcomp::train {
using runtime::Kernel;
using runtime::Model;
using runtime::ModelMethod;
using runtime::OutputModel;
using runtime::PredictStatus;
using runtime::Predictor;
using runtime::is_sparse;

namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;
using test_support::random_normal;
using test_support::richardson_derivative;

constexpr int kDim = 3;

// K(A, B) pair by pair from the reference.
MatrixXd reference_matrix(const Kernel& kernel, const VectorXd& theta, const MatrixXd& a, const MatrixXd& b) {
  MatrixXd k(a.rows(), b.rows());
  for (Index i = 0; i < a.rows(); ++i) {
    for (Index j = 0; j < b.rows(); ++j) {
      const VectorXd x = a.row(i).transpose(), y = b.row(j).transpose();
      k(i, j) = kernel.evaluate(theta.data(), x.data(), y.data());
    }
  }
  return k;
}

void expect_close(double actual, double expected, double tolerance, const std::string& what) {
  EXPECT_LE(std::abs(actual - expected), tolerance * (1.0 + std::abs(expected)))
      << what << ": " << actual << " vs " << expected;
}

// Analytic g against FD of f, relative for substantial components, with a floor of 1e-3 |g|.
void expect_gradient(const VectorXd& g, const std::function<double(const VectorXd&)>& f, const VectorXd& at,
                     const std::string& what) {
  const double floor = std::max(1e-3 * g.norm(), 1e-8);
  for (Index p = 0; p < at.size(); ++p) {
    const double fd = richardson_derivative(f, at, p, 1e-3);
    EXPECT_LE(std::abs(g[p] - fd) / std::max(std::abs(fd), floor), 1e-6)
        << what << " coordinate " << p << ": analytic " << g[p] << " fd " << fd;
  }
}

class KernelConformance : public ::testing::TestWithParam<const char*> {
 protected:
  const Kernel kernel = Kernel::parse(GetParam(), kDim);
  const VectorXd theta = test_support::uniform_log_parameters(kernel, 0.8, 11);
  const MatrixXd z = random_normal(21, kDim, 1);  // 21 rows: two panels, the second one padded
  const MatrixXd u = random_normal(6, kDim, 2);
};

TEST_P(KernelConformance, SquareDriverMatchesTheReference) {
  KernelMatrixWorkspace ws;
  ws.threads = 2;
  compute_kernel_matrix(kernel, theta, z, ws);
  const MatrixXd& k = kernel_matrix(kernel, ws);
  const MatrixXd expected = reference_matrix(kernel, theta, z, z);
  for (Index j = 0; j < z.rows(); ++j) {
    for (Index i = j; i < z.rows(); ++i) {
      expect_close(k(i, j), expected(i, j), 1e-13, "K(" + std::to_string(i) + "," + std::to_string(j) + ")");
    }
  }
}

TEST_P(KernelConformance, SquareGradientMatchesFiniteDifferences) {
  MatrixXd w = random_normal(z.rows(), z.rows(), 3);
  w = (w + w.transpose()).eval();
  KernelMatrixWorkspace ws;
  compute_kernel_matrix(kernel, theta, z, ws);
  const VectorXd g = kernel_gradient_contraction(kernel, theta, z, w.triangularView<Eigen::Lower>(), ws);
  expect_gradient(
      g, [&](const VectorXd& t) { return (reference_matrix(kernel, t, z, z).array() * w.array()).sum(); }, theta,
      "d/dtheta sum W o K");
}

TEST_P(KernelConformance, RectangularDriverMatchesTheReference) {
  CrossKernelWorkspace ws;
  const MatrixXd& k = compute_cross_kernel(kernel, theta, u, z, ws);
  const MatrixXd expected = reference_matrix(kernel, theta, u, z);
  ASSERT_EQ(k.rows(), u.rows());
  ASSERT_EQ(k.cols(), z.rows());
  for (Index i = 0; i < k.rows(); ++i) {
    for (Index j = 0; j < k.cols(); ++j) expect_close(k(i, j), expected(i, j), 1e-12, "K(U, Z)");
  }
}

// Inducing inputs are often training rows (random initialisation, K(U, U)): coincident pairs must
// give the reference's value exactly, whatever the cancellation in |a|^2 + |b|^2 - 2 a.b.
TEST_P(KernelConformance, RectangularDriverIsExactAtCoincidentRows) {
  MatrixXd a = 3.0 * random_normal(4, kDim, 8);
  a.row(1) = 7.0 * z.row(5);
  CrossKernelWorkspace ws;
  const MatrixXd& k = compute_cross_kernel(kernel, theta, a, a, ws);
  const MatrixXd expected = reference_matrix(kernel, theta, a, a);
  for (Index i = 0; i < a.rows(); ++i) EXPECT_EQ(k(i, i), expected(i, i)) << "k(a_" << i << ", a_" << i << ")";
}

TEST_P(KernelConformance, RectangularGradientsMatchFiniteDifferences) {
  const MatrixXd w = random_normal(u.rows(), z.rows(), 4);
  CrossKernelWorkspace ws;
  compute_cross_kernel(kernel, theta, u, z, ws);
  VectorXd g = VectorXd::Zero(theta.size());
  MatrixXd h = MatrixXd::Zero(u.rows(), kDim);
  cross_kernel_gradient(kernel, theta, u, z, w, ws, g, &h);
  expect_gradient(
      g, [&](const VectorXd& t) { return (reference_matrix(kernel, t, u, z).array() * w.array()).sum(); }, theta,
      "d/dtheta sum W o K(U, Z)");
  const VectorXd flat = Eigen::Map<const VectorXd>(u.data(), u.size());
  const VectorXd h_flat = Eigen::Map<const VectorXd>(h.data(), h.size());
  expect_gradient(
      h_flat,
      [&](const VectorXd& a) {
        const MatrixXd moved = Eigen::Map<const MatrixXd>(a.data(), u.rows(), kDim);
        return (reference_matrix(kernel, theta, moved, z).array() * w.array()).sum();
      },
      flat, "d/dU sum W o K(U, Z)");
}

TEST_P(KernelConformance, DiagonalDriverMatchesTheReference) {
  VectorXd diagonal;
  kernel_diagonal(kernel, theta, z, diagonal);
  ASSERT_EQ(diagonal.size(), z.rows());
  const MatrixXd expected = reference_matrix(kernel, theta, z, z);
  for (Index i = 0; i < z.rows(); ++i) expect_close(diagonal[i], expected(i, i), 1e-13, "k(x_i, x_i)");
  const VectorXd w = random_normal(z.rows(), 1, 5).col(0);
  VectorXd g = VectorXd::Zero(theta.size());
  kernel_diagonal_gradient(kernel, theta, z, w, g);
  expect_gradient(
      g, [&](const VectorXd& t) { return w.dot(reference_matrix(kernel, t, z, z).diagonal()); }, theta,
      "d/dtheta sum w_i k(x_i, x_i)");
}

// A one-output model over `basis` (training inputs, or inducing inputs when sparse) with identity
// standardisations, so that the predictor's mean is k(x, basis)^T alpha.
std::shared_ptr<Model> row_model(const Kernel& kernel, const VectorXd& theta, ModelMethod method,
                                 const MatrixXd& basis, unsigned seed) {
  auto model = std::make_shared<Model>();
  model->method = method;
  for (int k = 0; k < kDim; ++k) model->input_names.push_back("x" + std::to_string(k));
  model->input_standardization.mean = VectorXd::Zero(kDim);
  model->input_standardization.scale = VectorXd::Ones(kDim);
  OutputModel out;
  out.name = "y";
  out.kernel = kernel;
  out.log_parameters.resize(theta.size() + 1);
  out.log_parameters << theta, std::log(0.1);
  out.alpha = random_normal(basis.rows(), 1, seed).col(0);
  if (is_sparse(method)) {
    model->training_inputs.resize(0, kDim);
    out.inducing_inputs = basis;
  } else {
    model->training_inputs = basis;
  }
  model->outputs.push_back(out);
  return model;
}

TEST_P(KernelConformance, RowDriverMatchesTheReference) {
  // With L = c I the latent variance is k(x, x) - |k(x, Z)|^2 / c^2.
  const double c = 4.0;
  const auto model = row_model(kernel, theta, ModelMethod::exact, z, 6);
  model->outputs[0].cholesky = c * MatrixXd::Identity(z.rows(), z.rows());
  Predictor predictor(model);
  const MatrixXd queries = random_normal(7, kDim, 7);
  for (Index q = 0; q < queries.rows(); ++q) {
    const VectorXd x = queries.row(q).transpose();
    const VectorXd k = reference_matrix(kernel, theta, queries.row(q), z).row(0).transpose();
    double mean = 0.0, variance = 0.0;
    ASSERT_EQ(predictor.predict(x.data(), &mean, &variance), PredictStatus::ok);
    expect_close(mean, k.dot(model->outputs[0].alpha), 1e-12, "mean");
    const double prior = kernel.evaluate(theta.data(), x.data(), x.data());
    expect_close(variance, std::max(0.0, prior - k.squaredNorm() / (c * c)), 1e-12, "variance");
  }
}

TEST_P(KernelConformance, RowDriverOfASparseModelMatchesTheReference) {
  const auto model = row_model(kernel, theta, ModelMethod::vfe, u, 9);
  Predictor predictor(model);
  const MatrixXd queries = random_normal(5, kDim, 10);
  for (Index q = 0; q < queries.rows(); ++q) {
    const VectorXd x = queries.row(q).transpose();
    const VectorXd k = reference_matrix(kernel, theta, queries.row(q), u).row(0).transpose();
    double mean = 0.0;
    ASSERT_EQ(predictor.predict(x.data(), &mean), PredictStatus::ok);
    expect_close(mean, k.dot(model->outputs[0].alpha), 1e-12, "sparse mean");
  }
}

INSTANTIATE_TEST_SUITE_P(EverySpec, KernelConformance, ::testing::ValuesIn(test_support::kKernelSpecs),
                         [](const ::testing::TestParamInfo<const char*>& info) {
                           return test_support::test_name(info.param);
                         });

}  // namespace
}  // namespace gpcomp::train
