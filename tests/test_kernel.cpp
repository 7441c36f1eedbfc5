// Kernels: spec parsing, the pair reference against closed forms, positive semi-definiteness and
// thread independence. Every driver against the reference: test_kernel_conformance.cpp.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <random>

#include "gpcomp/train/kernel_matrix.hpp"
#include "gpcomp/runtime/error.hpp"
#include "gpcomp/runtime/kernel.hpp"
#include "test_support.hpp"

namespace gpcomp::train {
using runtime::Kernel;
using runtime::gp_default_bounds;
using runtime::gp_parameter_names;

namespace {

using test_support::kKernelSpecs;

using test_support::random_normal;

Eigen::VectorXd random_log_parameters(const Kernel& kernel, unsigned seed) {
  return test_support::uniform_log_parameters(kernel, 0.8, seed);
}

Eigen::MatrixXd full_kernel_matrix(const Kernel& kernel, const Eigen::VectorXd& theta,
                                   const Eigen::MatrixXd& z) {
  KernelMatrixWorkspace ws;
  compute_kernel_matrix(kernel, theta, z, ws);
  Eigen::MatrixXd k = kernel_matrix(kernel, ws);
  return k.selfadjointView<Eigen::Lower>();
}

TEST(KernelSpec, ParsesNamesAndCounts) {
  const Kernel k = Kernel::parse("  se_ard+linear ", 3);
  EXPECT_EQ(k.spec(), "se_ard + linear");
  EXPECT_EQ(k.parameter_count(), 1 + 3 + 2);
  const std::vector<std::string> expected{"se_ard.signal_variance", "se_ard.length_scale[0]",
                                          "se_ard.length_scale[1]", "se_ard.length_scale[2]",
                                          "linear.signal_variance", "linear.offset"};
  EXPECT_EQ(k.parameter_names(), expected);
  const Kernel single = Kernel::parse("rq", 4);
  EXPECT_EQ(single.parameter_names(),
            (std::vector<std::string>{"signal_variance", "length_scale", "alpha"}));
  EXPECT_EQ(gp_parameter_names(single).back(), "noise_variance");
  EXPECT_EQ(gp_default_bounds(single).size(), 4u);
}

TEST(KernelSpec, CanonicalFormKeepsPrecedence) {
  EXPECT_EQ(Kernel::parse("(se+rq)*linear", 2).spec(), "(se + rq) * linear");
  EXPECT_EQ(Kernel::parse("se+(rq*linear)", 2).spec(), "se + rq * linear");
  EXPECT_EQ(Kernel::parse("((se))", 2).spec(), "se");
  // Round trip: the canonical spec parses to itself.
  for (const char* spec : kKernelSpecs) {
    const Kernel k = Kernel::parse(spec, 3);
    EXPECT_EQ(Kernel::parse(k.spec(), 3).spec(), k.spec());
  }
}

TEST(KernelSpec, DuplicateTermsGetNumberedPrefixes) {
  const Kernel k = Kernel::parse("se + se", 1);
  EXPECT_EQ(k.parameter_names()[0], "se#1.signal_variance");
  EXPECT_EQ(k.parameter_names()[2], "se#2.signal_variance");
}

void expect_spec_error(const std::string& spec, const std::string& fragment) {
  try {
    Kernel::parse(spec, 2);
    FAIL() << "no error for '" << spec << "'";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::bad_kernel_spec);
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos)
        << "message '" << e.what() << "' lacks '" << fragment << "'";
  }
}

TEST(KernelSpec, BadSpecsNameTheOffendingToken) {
  expect_spec_error("se_ard + foo", "unknown kernel 'foo' at position 10");
  expect_spec_error("se_ard +", "'end of spec'");
  expect_spec_error("se_ard linear", "unexpected 'linear'");
  expect_spec_error("(se + rq", "unbalanced '('");
  expect_spec_error("se)", "unexpected ')'");
  expect_spec_error("", "empty kernel spec");
  expect_spec_error("se - rq", "unexpected '-'");
}

TEST(Kernel, StationaryFormulasAtKnownDistances) {
  // One input, unit length scale and signal variance: k depends on r = |x - x'| alone.
  const double x = 0.0, y = 1.3, r = 1.3;
  const Eigen::VectorXd theta0 = Eigen::VectorXd::Zero(2);
  EXPECT_NEAR(Kernel::parse("se", 1).evaluate(theta0.data(), &x, &y), std::exp(-0.5 * r * r), 1e-15);
  EXPECT_NEAR(Kernel::parse("matern12", 1).evaluate(theta0.data(), &x, &y), std::exp(-r), 1e-15);
  const double a3 = std::sqrt(3.0) * r, a5 = std::sqrt(5.0) * r;
  EXPECT_NEAR(Kernel::parse("matern32", 1).evaluate(theta0.data(), &x, &y), (1 + a3) * std::exp(-a3), 1e-15);
  EXPECT_NEAR(Kernel::parse("matern52", 1).evaluate(theta0.data(), &x, &y),
              (1 + a5 + a5 * a5 / 3) * std::exp(-a5), 1e-15);
  const Eigen::Vector3d rq_theta(0.0, 0.0, std::log(2.0));
  EXPECT_NEAR(Kernel::parse("rq", 1).evaluate(rq_theta.data(), &x, &y), std::pow(1 + r * r / 4.0, -2.0), 1e-15);
  const Eigen::Vector2d lin_theta(std::log(2.0), std::log(0.5));
  EXPECT_NEAR(Kernel::parse("linear", 1).evaluate(lin_theta.data(), &x, &y), 2.0 * (x * y + 0.5), 1e-15);
}

TEST(Kernel, MatricesArePositiveSemiDefinite) {
  const Eigen::MatrixXd z = random_normal(30, 3, 3);
  for (const char* spec : kKernelSpecs) {
    const Kernel kernel = Kernel::parse(spec, 3);
    const Eigen::MatrixXd k = full_kernel_matrix(kernel, random_log_parameters(kernel, 4), z);
    const Eigen::VectorXd eig = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(k).eigenvalues();
    EXPECT_GE(eig.minCoeff(), -1e-10 * eig.maxCoeff()) << spec;
  }
}

TEST(Kernel, ContractionIsIdenticalForAnyThreadCount) {
  const Eigen::MatrixXd z = random_normal(200, 4, 7);
  Eigen::MatrixXd w = random_normal(200, 200, 8);
  w = (w + w.transpose()).eval();
  const Eigen::MatrixXd w_lower = w.triangularView<Eigen::Lower>();
  const Kernel kernel = Kernel::parse("matern52_ard * linear + rq", 4);
  const Eigen::VectorXd theta = random_log_parameters(kernel, 9);
  Eigen::VectorXd first;
  for (int threads : {1, 2, 3, 8}) {
    KernelMatrixWorkspace ws;
    ws.threads = threads;
    compute_kernel_matrix(kernel, theta, z, ws);
    const Eigen::VectorXd g = kernel_gradient_contraction(kernel, theta, z, w_lower, ws);
    if (first.size() == 0) {
      first = g;
    } else {
      for (int p = 0; p < g.size(); ++p) EXPECT_EQ(g[p], first[p]) << "threads " << threads;
    }
  }
}

}  // namespace
}  // namespace gpcomp::train
