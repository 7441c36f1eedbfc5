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
// With correlated noise C (ExactGpOptions::correlated_noise), Ky = K + C + (s_n^2 + jitter) I and
// its log-parameters follow the noise's, their gradients contracted against the same W.
//
// With explicit basis columns H (N x p, basis.hpp), beta ~ N(0, B) integrated out (R&W sec. 2.7):
//   A     = B^-1 + H^T Ky^-1 H = R R^T,   c = H^T alpha,   beta_mean = A^-1 c
//   LML   = [the above] + 1/2 c^T beta_mean - sum_i log R_ii - 1/2 log |B|          (eq. 2.43)
//   vague prior (B^-1 -> 0, eq. 2.45): B^-1 and log |B| drop out, and + p/2 log(2 pi)
//   general prior N(Lambda0^-1 b0, Lambda0^-1) (BasisPrior::Kind::information): A = Lambda0 +
//   H^T Ky^-1 H, c = b0 + H^T alpha, and the constant 1/2 log |Lambda0| - 1/2 b0^T Lambda0^-1 b0
//   replaces -1/2 log |B|
//   W     = P - alpha_P alpha_P^T,   P = Ky^-1 - Ky^-1 H A^-1 H^T Ky^-1,   alpha_P = P y
// i.e. the gradient keeps its form with the precision of y's total covariance Ky + H B H^T (or
// its vague limit). Extra cost: p triangular solves and a rank-p update, O(p N^2).
//
// The LML's gradient in H itself, for basis columns that depend on parameters of their own:
//   dLML/dH = alpha beta_mean^T - Ky^-1 H A^-1       (N x p, any of the three priors)
// from d(1/2 c^T A^-1 c) = alpha^T dH beta_mean and d(-1/2 log |A|) = -tr(A^-1 H^T Ky^-1 dH),
// with alpha = Ky^-1 (y - H beta_mean). O(N p^2) after an evaluation.
//
// Leave-one-out (Rasmussen & Williams sec. 5.4.2), from the same factorisation: with
// A = Ky^-1 and c_i = A_ii, the predictive distribution of the noisy observation y_i given all
// other rows, at the same hyperparameters, is N(mu_i, var_i) with
//   mu_i = y_i - alpha_i / c_i,   var_i = 1 / c_i,
// and the LOO log predictive probability is
//   L_LOO = sum_i log N(y_i; mu_i, var_i) = sum_i 1/2 log c_i - alpha_i^2 / (2 c_i) - 1/2 log(2 pi).
// Its gradient (R&W eq. 5.13) is written as one contraction, dL_LOO/dtheta_p = sum_ij W'_ij
// dKy_ij/dtheta_p with W' = -A diag(a) A + 1/2 (alpha g^T + g alpha^T), a_i = (1 + alpha_i^2 /
// c_i) / (2 c_i), g = A (alpha / c) (derived in the implementation). Cost: Cholesky, dpotri and one
// symmetric rank-N product (dsyrk), about 2 N^3 flops in all, plus the O(p N^2) contraction
// shared with the LML: never p N^3, and about 1.7x an LML gradient (N = 500, one thread: 8.4 vs
// 4.9 ms). Without the gradient it is ~3x the LML value, which needs no dpotri. Values and
// variances are in the standardised units the GP is built on.
#pragma once

#include <memory>
#include <string>

#include <Eigen/Core>

#include "gpcomp/train/basis.hpp"
#include "gpcomp/train/cholesky.hpp"
#include "gpcomp/train/correlated_noise.hpp"
#include "gpcomp/train/kernel_matrix.hpp"
#include "gpcomp/runtime/kernel.hpp"

namespace gpcomp::train {

struct ExactGpOptions {
  JitterPolicy jitter;
  BasisPrior basis_prior;  // used when the GP has basis columns
  int threads = 0;  // for the O(N^2) kernel passes; 0 = all hardware threads
  // Noise correlated within a run (correlated_noise.hpp), shared and immutable; none when null.
  // Its log-parameters follow the noise's: theta = (kernel, log s_n^2, CorrelatedNoise's).
  std::shared_ptr<const CorrelatedNoise> correlated_noise;
};

struct LmlEvaluation {
  bool ok = false;           // false: factorisation failed or the value is not finite
  double value = 0.0;        // log marginal likelihood
  Eigen::VectorXd gradient;  // d LML / d theta, when asked for
  double jitter = 0.0;       // diagonal jitter that was needed
  std::string failure;       // why ok is false
};

// Closed-form leave-one-out predictions at fixed hyperparameters, standardised units.
struct LooResult {
  Eigen::VectorXd means;              // mu_i: prediction of y_i from the other N - 1 rows
  Eigen::VectorXd variances;          // var_i: of the noisy observation y_i (noise included)
  double log_predictive_probability = 0.0;  // L_LOO = sum_i log N(y_i; mu_i, var_i)
  double jitter = 0.0;                // diagonal jitter that was needed (part of every var_i)
};

// Prediction at z* with k* = K(Z, z*) and h* = h(z*) (R&W eq. 2.41 - 2.42):
//   mean = k*^T alpha + h*^T basis.mean
//   var  = k** - k*^T Ky^-1 k* + r^T basis.covariance r,   r = h* - basis_solve^T k*
struct ExactPosterior {
  Eigen::VectorXd alpha;     // Ky^-1 (y - H beta_mean); Ky^-1 y without a basis
  Eigen::MatrixXd cholesky;  // lower L, strict upper triangle zero
  double jitter = 0.0;
  double log_marginal_likelihood = 0.0;
  BasisPosterior basis;         // empty without a basis
  Eigen::MatrixXd basis_solve;  // Ky^-1 H (N x p)
};

// Owns the training data of one output and the N x N workspaces reused across evaluations. Not
// thread-safe: use one ExactGp per thread.
class ExactGp {
 public:
  // basis: H (N x p), one row h(z_i)^T per input row; none when empty (p = 0).
  ExactGp(runtime::Kernel kernel, Eigen::MatrixXd inputs, Eigen::VectorXd targets, ExactGpOptions options = {},
          Eigen::MatrixXd basis = {});

  const runtime::Kernel& kernel() const { return kernel_; }
  // The kernel's, the noise's and, with correlated noise, its own.
  Eigen::Index parameter_count() const {
    return kernel_.parameter_count() + 1 + (options_.correlated_noise ? options_.correlated_noise->parameter_count() : 0);
  }
  Eigen::Index rows() const { return inputs_.rows(); }
  const Eigen::MatrixXd& inputs() const { return inputs_; }
  const Eigen::VectorXd& targets() const { return targets_; }
  Eigen::Index basis_columns() const { return basis_.cols(); }
  const Eigen::MatrixXd& basis() const { return basis_; }
  const ExactGpOptions& options() const { return options_; }

  LmlEvaluation log_marginal_likelihood(const Eigen::Ref<const Eigen::VectorXd>& log_parameters,
                                        bool with_gradient);

  // Replaces column k of H (N values); the next evaluation uses it.
  void set_basis_column(Eigen::Index k, const Eigen::Ref<const Eigen::VectorXd>& values);
  // dLML/dH right after a successful log_marginal_likelihood, at its theta (N x p; empty
  // without a basis).
  Eigen::MatrixXd basis_gradient() const;

  // alpha and L at theta. Throws gpcomp::Error(numerical) if Ky cannot be factorised even with
  // the largest jitter, or if the result is not finite.
  ExactPosterior posterior(const Eigen::Ref<const Eigen::VectorXd>& log_parameters);

  // What the data say about beta at theta (basis.hpp): H^T Ky^-1 H, H^T Ky^-1 y and the LML
  // without the basis. Throws gpcomp::Error(numerical) like posterior().
  BasisEvidence basis_evidence(const Eigen::Ref<const Eigen::VectorXd>& log_parameters);

  // Leave-one-out means, variances and L_LOO at theta, from one factorisation. Throws
  // gpcomp::Error(numerical) like posterior(), and gpcomp::Error(usage) with basis columns (not
  // supported yet).
  LooResult leave_one_out(const Eigen::Ref<const Eigen::VectorXd>& log_parameters);

  // L_LOO and, when asked for, its gradient in theta (noise included), in the LML's struct:
  // value = L_LOO. Never throws for numerical trouble: ok = false with the failure text.
  LmlEvaluation loo_log_probability(const Eigen::Ref<const Eigen::VectorXd>& log_parameters,
                                    bool with_gradient);

 private:
  // -1/2 y^T alpha - sum log L_ii - N/2 log(2 pi) after factorize.
  double plain_log_marginal_likelihood() const;
  // With basis columns, after factorize: basis_solve_ <- Ky^-1 H, basis_factor_ <- R, beta_ <- A^-1 c,
  // alpha_ <- Ky^-1 (y - H beta_), and the LML terms the basis adds. False if A is singular.
  bool integrate_basis(double& lml_change, std::string& failure);
  // Builds Ky and factorises it into factor_; returns false (with failure text) on failure.
  bool factorize(const Eigen::Ref<const Eigen::VectorXd>& log_parameters, CholeskyReport& report,
                 std::string& failure);
  // factorize, then factor_ <- lower triangle of A = Ky^-1 and inverse_diagonal_ <- diag(A).
  bool invert(const Eigen::Ref<const Eigen::VectorXd>& log_parameters, CholeskyReport& report,
              std::string& failure);

  runtime::Kernel kernel_;
  Eigen::MatrixXd inputs_;
  Eigen::VectorXd targets_;
  ExactGpOptions options_;
  Eigen::MatrixXd basis_;        // H
  Eigen::MatrixXd basis_solve_;  // Ky^-1 H
  Eigen::MatrixXd basis_factor_; // R, lower Cholesky factor of A
  Eigen::MatrixXd covariance_;   // K + C with correlated noise (lower triangle)
  Eigen::VectorXd beta_;
  KernelMatrixWorkspace workspace_;
  Eigen::MatrixXd factor_;
  Eigen::VectorXd alpha_;
  Eigen::VectorXd inverse_diagonal_;  // c = diag(Ky^-1), leave-one-out only
  Eigen::MatrixXd loo_scaled_;        // A diag(sqrt a), leave-one-out gradient only
};

}  // namespace gpcomp::train
