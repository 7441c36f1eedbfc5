// Helpers shared by the test files.
#pragma once

#include <cctype>
#include <functional>
#include <random>
#include <string>

#include <Eigen/Core>
#include <gtest/gtest.h>

#include "gpcomp/train/exact_gp.hpp"
#include "gpcomp/runtime/error.hpp"
#include "gpcomp/runtime/model.hpp"

namespace gpcomp::test_support {

inline ::testing::AssertionResult contains(const std::string& text, const std::string& part) {
  if (text.find(part) != std::string::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "\"" << text << "\" does not contain \"" << part << "\"";
}

// Runs `action`, expects a gpcomp::Error with `code`, and returns its message ("" otherwise).
inline std::string error_message(const std::function<void()>& action, ErrorCode code) {
  try {
    action();
  } catch (const Error& error) {
    EXPECT_EQ(error.code(), code) << error_code_name(error.code()) << ": " << error.what();
    return error.what();
  }
  ADD_FAILURE() << "no gpcomp::Error thrown, expected " << error_code_name(code);
  return "";
}

// Every kernel family, isotropic and ARD, with sums, products and nesting: the specs that the
// kernel conformance test runs through every driver. A new family adds its specs here.
inline const char* const kKernelSpecs[] = {
    "se", "se_ard", "matern12", "matern12_ard", "matern32", "matern32_ard", "matern52", "matern52_ard", "rq",
    "rq_ard", "linear", "se_ard + linear", "se_ard * linear", "matern12_ard * rq + linear",
    "matern52_ard * (rq + linear) + se", "(se + matern32) * (linear + rq_ard)", "se + se_ard * (matern12 + se)",
    // Flattened on parsing (one sum of three, one product of three): nodes the root does not reach.
    "(se + linear) + rq", "(se_ard * rq) * linear"};

// A kernel spec as a test name: "se_ard + linear" -> "se_ard_plus_linear", '*' -> "_times_".
inline std::string test_name(const char* spec) {
  std::string name;
  for (const char* c = spec; *c; ++c) {
    if (std::isalnum(static_cast<unsigned char>(*c)) || *c == '_') name += *c;
    else if (*c == '+') name += "_plus_";
    else if (*c == '*') name += "_times_";
  }
  return name;
}

// rows x cols standard normal numbers from std::mt19937(seed).
inline Eigen::MatrixXd random_normal(Eigen::Index rows, Eigen::Index cols, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal;
  Eigen::MatrixXd m(rows, cols);
  for (Eigen::Index i = 0; i < rows; ++i)
    for (Eigen::Index k = 0; k < cols; ++k) m(i, k) = normal(rng);
  return m;
}

// The kernel's log-parameters drawn uniformly from [-half_width, half_width], std::mt19937(seed).
inline Eigen::VectorXd uniform_log_parameters(const runtime::Kernel& kernel, double half_width, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-half_width, half_width);
  Eigen::VectorXd theta(kernel.parameter_count());
  for (Eigen::Index p = 0; p < theta.size(); ++p) theta[p] = u(rng);
  return theta;
}

// d f / d x_p by central differences with one Richardson step, (4 D(h/2) - D(h)) / 3: error
// O(h^4), so h ~ 1e-3 gives about 1e-10 relative on smooth objectives.
inline double richardson_derivative(const std::function<double(const Eigen::VectorXd&)>& f,
                                    const Eigen::VectorXd& x, Eigen::Index p, double h) {
  const auto central = [&](double step) {
    Eigen::VectorXd plus = x, minus = x;
    plus[p] += step;
    minus[p] -= step;
    return (f(plus) - f(minus)) / (2.0 * step);
  };
  return (4.0 * central(0.5 * h) - central(h)) / 3.0;
}

// The OutputModel of a posterior computed at theta on targets y = target_mean + target_scale * f.
inline runtime::OutputModel output_model(std::string name, const runtime::Kernel& kernel, const Eigen::VectorXd& theta,
                                         double target_mean, double target_scale, const train::ExactPosterior& post,
                                         bool with_variance = true) {
  runtime::OutputModel out;
  out.name = std::move(name);
  out.kernel = kernel;
  out.log_parameters = theta;
  out.target_mean = target_mean;
  out.target_scale = target_scale;
  out.alpha = post.alpha;
  if (with_variance) out.cholesky = post.cholesky;
  out.jitter = post.jitter;
  out.log_marginal_likelihood = post.log_marginal_likelihood;
  return out;
}

}  // namespace gpcomp::test_support
