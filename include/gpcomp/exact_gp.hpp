// The exact GP of one output: log marginal likelihood, its gradient, and the posterior.
//
// On standardised inputs Z (N x d) and targets y, with hyperparameters theta (natural logs: the
// kernel's, then the noise variance s_n^2):
//   Ky    = K(Z, Z) + (s_n^2 + jitter) I = L L^T,   alpha = Ky^-1 y
//   LML   = -1/2 y^T alpha - sum_i log L_ii - N/2 log(2 pi)
//   dLML/dtheta_p = -1/2 sum_ij W_ij dKy_ij/dtheta_p,   W = Ky^-1 - alpha alpha^T
// W is formed once (LAPACK dpotri) and all gradients are contracted against it in one pass per
// kernel term (kernel_matrix.hpp); for the noise, dKy/dlog s_n^2 = s_n^2 I gives -1/2 s_n^2 tr W.
// The jitter starts at zero and grows only if the factorisation fails (cholesky.hpp).
#pragma once

#include <string>

#include <Eigen/Core>

#include "gpcomp/cholesky.hpp"
#include "gpcomp/kernel_matrix.hpp"
#include "gpcomp/runtime/kernel.hpp"

namespace gpcomp {

struct ExactGpOptions {
  JitterPolicy jitter;
  int threads = 0;  // for the O(N^2) kernel passes; 0 = all hardware threads
};

struct LmlEvaluation {
  bool ok = false;           // false: factorisation failed or the value is not finite
  double value = 0.0;        // log marginal likelihood
  Eigen::VectorXd gradient;  // d LML / d theta, when asked for
  double jitter = 0.0;       // diagonal jitter that was needed
  std::string failure;       // why ok is false
};

struct ExactPosterior {
  Eigen::VectorXd alpha;     // Ky^-1 y
  Eigen::MatrixXd cholesky;  // lower L, strict upper triangle zero
  double jitter = 0.0;
  double log_marginal_likelihood = 0.0;
};

// Owns the training data of one output and the N x N workspaces reused across evaluations. Not
// thread-safe: use one ExactGp per thread.
class ExactGp {
 public:
  ExactGp(Kernel kernel, Eigen::MatrixXd inputs, Eigen::VectorXd targets, ExactGpOptions options = {});

  const Kernel& kernel() const { return kernel_; }
  Eigen::Index parameter_count() const { return kernel_.parameter_count() + 1; }
  Eigen::Index rows() const { return inputs_.rows(); }
  const Eigen::MatrixXd& inputs() const { return inputs_; }
  const Eigen::VectorXd& targets() const { return targets_; }

  LmlEvaluation log_marginal_likelihood(const Eigen::Ref<const Eigen::VectorXd>& log_parameters,
                                        bool with_gradient);

  // alpha and L at theta. Throws gpcomp::Error(numerical) if Ky cannot be factorised even with
  // the largest jitter, or if the result is not finite.
  ExactPosterior posterior(const Eigen::Ref<const Eigen::VectorXd>& log_parameters);

 private:
  // Builds Ky and factorises it into factor_; returns false (with failure text) on failure.
  bool factorize(const Eigen::Ref<const Eigen::VectorXd>& log_parameters, CholeskyReport& report,
                 std::string& failure);

  Kernel kernel_;
  Eigen::MatrixXd inputs_;
  Eigen::VectorXd targets_;
  ExactGpOptions options_;
  KernelMatrixWorkspace workspace_;
  Eigen::MatrixXd factor_;
  Eigen::VectorXd alpha_;
};

}  // namespace gpcomp
