#include "gpcomp/train/exact_gp.hpp"

#include <cmath>
#include <numbers>
#include <sstream>

#include <Eigen/Cholesky>

#include "gpcomp/runtime/error.hpp"

namespace gpcomp::train {
using runtime::Kernel;


ExactGp::ExactGp(Kernel kernel, Eigen::MatrixXd inputs, Eigen::VectorXd targets, ExactGpOptions options,
                 Eigen::MatrixXd basis)
    : kernel_(std::move(kernel)), inputs_(std::move(inputs)), targets_(std::move(targets)), options_(options),
      basis_(std::move(basis)) {
  if (inputs_.rows() != targets_.size()) {
    throw Error(ErrorCode::bad_parameter, "exact GP: " + std::to_string(inputs_.rows()) +
                                              " input rows but " + std::to_string(targets_.size()) + " targets");
  }
  if (inputs_.cols() != kernel_.input_dim()) {
    throw Error(ErrorCode::bad_parameter, "exact GP: kernel expects " + std::to_string(kernel_.input_dim()) +
                                              " inputs, data have " + std::to_string(inputs_.cols()));
  }
  if (inputs_.rows() < 1) throw Error(ErrorCode::too_few_rows, "exact GP needs at least one training row");
  if (basis_.size() == 0) basis_.resize(inputs_.rows(), 0);
  if (basis_.rows() != inputs_.rows()) {
    throw Error(ErrorCode::bad_parameter, "exact GP: " + std::to_string(basis_.rows()) + " basis rows but " +
                                              std::to_string(inputs_.rows()) + " input rows");
  }
  if (!basis_.allFinite()) throw Error(ErrorCode::bad_parameter, "exact GP: the basis columns are not finite");
  if (options_.correlated_noise && options_.correlated_noise->time.size() != inputs_.rows()) {
    throw Error(ErrorCode::bad_parameter, "exact GP: " + std::to_string(options_.correlated_noise->time.size()) +
                                              " correlated-noise times but " + std::to_string(inputs_.rows()) + " input rows");
  }
  check_basis_prior(options_.basis_prior, basis_.cols(), inputs_.rows(), "exact GP");
  workspace_.threads = options_.threads;
}

double ExactGp::plain_log_marginal_likelihood() const {
  return -0.5 * targets_.dot(alpha_) - factor_.diagonal().array().log().sum() -
         0.5 * static_cast<double>(rows()) * std::log(2.0 * std::numbers::pi);
}

bool ExactGp::integrate_basis(double& lml_change, std::string& failure) {
  basis_solve_ = basis_;
  solve_with_cholesky(factor_, basis_solve_);
  BasisIntegral integral;
  if (!train::integrate_basis(options_.basis_prior, basis_.transpose() * basis_solve_, basis_.transpose() * alpha_, integral,
                       failure)) {
    return false;
  }
  basis_factor_ = std::move(integral.factor);
  beta_ = std::move(integral.mean);
  // alpha = Ky^-1 (y - H beta), whatever the prior's mean.
  alpha_.noalias() -= basis_solve_ * beta_;
  lml_change = integral.log_likelihood_change;
  return true;
}

bool ExactGp::factorize(const Eigen::Ref<const Eigen::VectorXd>& theta, CholeskyReport& report,
                        std::string& failure) {
  if (theta.size() != parameter_count()) {
    throw Error(ErrorCode::bad_parameter, "exact GP: expected " + std::to_string(parameter_count()) +
                                              " hyperparameters, got " + std::to_string(theta.size()));
  }
  if (!theta.allFinite()) {
    failure = "hyperparameters are not finite";
    return false;
  }
  const auto kernel_theta = theta.head(kernel_.parameter_count());
  compute_kernel_matrix(kernel_, kernel_theta, inputs_, workspace_);
  const Eigen::MatrixXd& k = kernel_matrix(kernel_, workspace_);
  bool finite = true;
  for (Eigen::Index j = 0; j < k.cols() && finite; ++j) finite = k.col(j).segment(j, k.rows() - j).allFinite();
  if (!finite) {
    failure = "kernel matrix is not finite";
    return false;
  }
  const Eigen::Index noise_index = kernel_.parameter_count();
  const double noise = std::exp(theta[noise_index]);
  if (options_.correlated_noise) {
    covariance_ = k;
    add_correlated_noise(*options_.correlated_noise, theta.segment(noise_index + 1, options_.correlated_noise->parameter_count()),
                         covariance_);
  }
  report = factorize_with_jitter(options_.correlated_noise ? covariance_ : k, noise, factor_, options_.jitter);
  if (!report.ok) {
    std::ostringstream msg;
    msg << "Cholesky factorisation of Ky (the kernel matrix and the noise) failed even with jitter " << report.jitter
        << " (" << report.attempts << " attempts); the kernel matrix is too ill-conditioned at"
        << " these hyperparameters";
    failure = msg.str();
    return false;
  }
  alpha_ = targets_;
  solve_with_cholesky(factor_, alpha_);
  return true;
}

LmlEvaluation ExactGp::log_marginal_likelihood(const Eigen::Ref<const Eigen::VectorXd>& theta,
                                               bool with_gradient) {
  LmlEvaluation result;
  CholeskyReport report;
  if (!factorize(theta, report, result.failure)) return result;
  result.jitter = report.jitter;
  result.value = plain_log_marginal_likelihood();
  if (basis_.cols() > 0) {
    double change = 0.0;
    if (!integrate_basis(change, result.failure)) return result;
    result.value += change;
  }
  if (!std::isfinite(result.value)) {
    result.failure = "log marginal likelihood is not finite";
    return result;
  }
  if (with_gradient) {
    // factor_ becomes W = P - alpha alpha^T (lower triangle), P = Ky^-1 without a basis.
    if (!invert_from_cholesky(factor_)) {
      result.failure = "inverse of Ky failed";
      return result;
    }
    if (basis_.cols() > 0) {
      // Ky^-1 H A^-1 H^T Ky^-1 = G G^T with G = Ky^-1 H R^-T.
      const Eigen::MatrixXd g =
          basis_factor_.triangularView<Eigen::Lower>().solve(basis_solve_.transpose()).transpose();
      symmetric_rank_k_update_lower(g, -1.0, 1.0, factor_);
    }
    const Eigen::Index rows_n = rows();
    for (Eigen::Index j = 0; j < rows_n; ++j) {
      factor_.col(j).segment(j, rows_n - j) -= alpha_.segment(j, rows_n - j) * alpha_[j];
    }
    const Eigen::Index p = kernel_.parameter_count();
    result.gradient.resize(parameter_count());
    result.gradient.head(p) =
        -0.5 * kernel_gradient_contraction(kernel_, theta.head(p), inputs_, factor_, workspace_);
    result.gradient[p] = -0.5 * std::exp(theta[p]) * factor_.diagonal().sum();
    if (options_.correlated_noise) {
      const Eigen::Index c = options_.correlated_noise->parameter_count();
      result.gradient.segment(p + 1, c) =
          -0.5 * correlated_noise_contraction(*options_.correlated_noise, theta.segment(p + 1, c), factor_);
    }
    if (!result.gradient.allFinite()) {
      result.failure = "gradient is not finite";
      return result;
    }
  }
  result.ok = true;
  return result;
}

void ExactGp::set_basis_column(Eigen::Index k, const Eigen::Ref<const Eigen::VectorXd>& values) {
  if (k < 0 || k >= basis_.cols() || values.size() != basis_.rows()) {
    throw Error(ErrorCode::bad_parameter, "exact GP: basis column " + std::to_string(k) + " of " +
                                              std::to_string(basis_.cols()) + " with " + std::to_string(values.size()) +
                                              " values for " + std::to_string(basis_.rows()) + " rows");
  }
  if (!values.allFinite()) throw Error(ErrorCode::bad_parameter, "exact GP: the basis columns are not finite");
  basis_.col(k) = values;
}

Eigen::MatrixXd ExactGp::basis_gradient() const {
  const Eigen::Index p = basis_.cols();
  if (p == 0 || basis_factor_.rows() != p) return Eigen::MatrixXd(rows(), 0);
  // A^-1 = R^-T R^-1.
  const Eigen::MatrixXd r_inverse = basis_factor_.triangularView<Eigen::Lower>().solve(Eigen::MatrixXd::Identity(p, p));
  Eigen::MatrixXd gradient = alpha_ * beta_.transpose();
  gradient.noalias() -= basis_solve_ * (r_inverse.transpose() * r_inverse);
  return gradient;
}

BasisEvidence ExactGp::basis_evidence(const Eigen::Ref<const Eigen::VectorXd>& theta) {
  CholeskyReport report;
  std::string failure;
  if (!factorize(theta, report, failure)) throw Error(ErrorCode::numerical, "exact GP: " + failure);
  Eigen::MatrixXd solved = basis_;
  solve_with_cholesky(factor_, solved);
  return {basis_.transpose() * solved, basis_.transpose() * alpha_, plain_log_marginal_likelihood()};
}

ExactPosterior ExactGp::posterior(const Eigen::Ref<const Eigen::VectorXd>& theta) {
  CholeskyReport report;
  std::string failure;
  if (!factorize(theta, report, failure)) throw Error(ErrorCode::numerical, "exact GP: " + failure);
  ExactPosterior post;
  post.jitter = report.jitter;
  post.log_marginal_likelihood = plain_log_marginal_likelihood();
  if (basis_.cols() > 0) {
    double change = 0.0;
    if (!integrate_basis(change, failure)) throw Error(ErrorCode::numerical, "exact GP: " + failure);
    post.log_marginal_likelihood += change;
    post.basis.mean = beta_;
    const Eigen::MatrixXd r_inverse =
        basis_factor_.triangularView<Eigen::Lower>().solve(Eigen::MatrixXd::Identity(basis_.cols(), basis_.cols()));
    post.basis.covariance = r_inverse.transpose() * r_inverse;
    post.basis_solve = basis_solve_;
  }
  post.alpha = alpha_;
  post.cholesky = factor_.triangularView<Eigen::Lower>();
  if (!post.alpha.allFinite() || !std::isfinite(post.log_marginal_likelihood)) {
    throw Error(ErrorCode::numerical, "exact GP: posterior is not finite");
  }
  return post;
}

// ---------------------------------------------------------------- leave-one-out
//
// Notation: A = Ky^-1 (symmetric positive definite), c_i = A_ii, alpha = A y, e_i the i-th unit
// vector. R&W eq. 5.12: the LOO prediction of y_i is N(mu_i, var_i), mu_i = y_i - alpha_i / c_i,
// var_i = 1 / c_i, so with the residual y_i - mu_i = alpha_i / c_i
//   log p_i = -1/2 log var_i - (y_i - mu_i)^2 / (2 var_i) - 1/2 log 2pi
//           =  1/2 log c_i   - alpha_i^2 / (2 c_i)        - 1/2 log 2pi.
//
// Gradient. Let D = dKy/dtheta_p (symmetric). Then dA = -A D A and dalpha = dA y = -A D alpha:
//   dc_i     = -[A D A]_ii    = -(A e_i)^T D (A e_i)
//   dalpha_i = -[A D alpha]_i = -(A e_i)^T D alpha.
// Differentiating log p_i:
//   d log p_i = dc_i / (2 c_i) + alpha_i^2 dc_i / (2 c_i^2) - alpha_i dalpha_i / c_i
//             = a_i dc_i - b_i dalpha_i,   a_i = (1 + alpha_i^2 / c_i) / (2 c_i),  b_i = alpha_i / c_i.
// Summing over i and using u^T D v = tr(D v u^T):
//   dL = -sum_i a_i tr(D A e_i e_i^T A) + sum_i b_i tr(D alpha e_i^T A)
//      = -tr(D A diag(a) A) + tr(D alpha g^T),      g = A b  (A symmetric)
//      = sum_ij D_ij M_ij,                          M = -A diag(a) A + g alpha^T.
// D is symmetric, so only the symmetric part of M counts:
//   dL/dtheta_p = sum_ij W'_ij dKy_ij/dtheta_p,   W' = -A diag(a) A + 1/2 (alpha g^T + g alpha^T),
// the same form as the LML's contraction (there W = A - alpha alpha^T with a factor -1/2). This
// is R&W eq. 5.13, sum_i [alpha_i [Z alpha]_i - 1/2 (1 + alpha_i^2 / c_i) [Z A]_ii] / c_i with
// Z = A D, rearranged: [Z alpha]_i = (A e_i)^T D alpha and [Z A]_ii = (A e_i)^T D (A e_i).
// Forming W' once: a_i > 0, so A diag(a) A = B B^T with B = A diag(sqrt a), one dsyrk (N^3
// flops); g is one symmetric matrix-vector product. Then one kernel contraction gives all kernel
// parameters (O(p N^2)), and the noise, D = s_n^2 I, gives s_n^2 tr W'. The jitter is a constant
// and contributes nothing.

bool ExactGp::invert(const Eigen::Ref<const Eigen::VectorXd>& theta, CholeskyReport& report,
                     std::string& failure) {
  if (basis_.cols() > 0) throw Error(ErrorCode::usage, "exact GP: leave-one-out with explicit basis functions is not supported yet");
  if (!factorize(theta, report, failure)) return false;
  if (!invert_from_cholesky(factor_)) {
    failure = "inverse of Ky failed";
    return false;
  }
  inverse_diagonal_ = factor_.diagonal();
  if (!inverse_diagonal_.allFinite() || !(inverse_diagonal_.minCoeff() > 0.0)) {
    failure = "diagonal of Ky^-1 is not positive and finite; Ky is too ill-conditioned at these hyperparameters";
    return false;
  }
  return true;
}

LooResult ExactGp::leave_one_out(const Eigen::Ref<const Eigen::VectorXd>& theta) {
  CholeskyReport report;
  std::string failure;
  if (!invert(theta, report, failure)) throw Error(ErrorCode::numerical, std::string("exact GP leave-one-out: ").append(failure));
  LooResult loo;
  loo.jitter = report.jitter;
  const Eigen::ArrayXd c = inverse_diagonal_.array();
  loo.means = (targets_.array() - alpha_.array() / c).matrix();
  loo.variances = c.inverse().matrix();
  loo.log_predictive_probability =
      (0.5 * c.log() - 0.5 * alpha_.array().square() / c).sum() -
      0.5 * static_cast<double>(rows()) * std::log(2.0 * std::numbers::pi);
  if (!loo.means.allFinite() || !loo.variances.allFinite() || !std::isfinite(loo.log_predictive_probability)) {
    throw Error(ErrorCode::numerical, "exact GP leave-one-out: result is not finite");
  }
  return loo;
}

LmlEvaluation ExactGp::loo_log_probability(const Eigen::Ref<const Eigen::VectorXd>& theta, bool with_gradient) {
  LmlEvaluation result;
  CholeskyReport report;
  if (!invert(theta, report, result.failure)) return result;
  result.jitter = report.jitter;
  const Eigen::ArrayXd c = inverse_diagonal_.array();
  const Eigen::ArrayXd alpha = alpha_.array();
  const double n = static_cast<double>(rows());
  result.value = (0.5 * c.log() - 0.5 * alpha.square() / c).sum() - 0.5 * n * std::log(2.0 * std::numbers::pi);
  if (!std::isfinite(result.value)) {
    result.failure = "leave-one-out log probability is not finite";
    return result;
  }
  if (with_gradient) {
    // g = A (alpha / c), before factor_ (holding A) is overwritten.
    const Eigen::VectorXd b = (alpha / c).matrix();
    const Eigen::VectorXd g = factor_.selfadjointView<Eigen::Lower>() * b;
    // B = A diag(sqrt a), then factor_ <- -B B^T = -A diag(a) A (lower triangle).
    const Eigen::ArrayXd a = (1.0 + alpha.square() / c) / (2.0 * c);
    loo_scaled_ = factor_.selfadjointView<Eigen::Lower>();
    loo_scaled_.array().rowwise() *= a.sqrt().transpose();
    symmetric_rank_k_lower(loo_scaled_, -1.0, factor_);
    // + 1/2 (alpha g^T + g alpha^T), lower triangle: factor_ is W'.
    const Eigen::Index rows_n = rows();
    for (Eigen::Index j = 0; j < rows_n; ++j) {
      const Eigen::Index len = rows_n - j;
      factor_.col(j).segment(j, len) += 0.5 * (alpha_.segment(j, len) * g[j] + g.segment(j, len) * alpha_[j]);
    }
    const Eigen::Index p = kernel_.parameter_count();
    result.gradient.resize(parameter_count());
    result.gradient.head(p) = kernel_gradient_contraction(kernel_, theta.head(p), inputs_, factor_, workspace_);
    result.gradient[p] = std::exp(theta[p]) * factor_.diagonal().sum();
    if (options_.correlated_noise) {
      const Eigen::Index c = options_.correlated_noise->parameter_count();
      result.gradient.segment(p + 1, c) = correlated_noise_contraction(*options_.correlated_noise, theta.segment(p + 1, c), factor_);
    }
    if (!result.gradient.allFinite()) {
      result.failure = "gradient is not finite";
      return result;
    }
  }
  result.ok = true;
  return result;
}

}  // namespace gpcomp::train
