#include "gpcomp/exact_gp.hpp"

#include <cmath>
#include <numbers>
#include <sstream>

#include "gpcomp/runtime/error.hpp"

namespace gpcomp {

ExactGp::ExactGp(Kernel kernel, Eigen::MatrixXd inputs, Eigen::VectorXd targets, ExactGpOptions options)
    : kernel_(std::move(kernel)), inputs_(std::move(inputs)), targets_(std::move(targets)), options_(options) {
  if (inputs_.rows() != targets_.size()) {
    throw Error(ErrorCode::bad_parameter, "exact GP: " + std::to_string(inputs_.rows()) +
                                              " input rows but " + std::to_string(targets_.size()) + " targets");
  }
  if (inputs_.cols() != kernel_.input_dim()) {
    throw Error(ErrorCode::bad_parameter, "exact GP: kernel expects " + std::to_string(kernel_.input_dim()) +
                                              " inputs, data have " + std::to_string(inputs_.cols()));
  }
  if (inputs_.rows() < 1) throw Error(ErrorCode::too_few_rows, "exact GP needs at least one training row");
  workspace_.threads = options_.threads;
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
  const double noise = std::exp(theta[theta.size() - 1]);
  report = factorize_with_jitter(k, noise, factor_, options_.jitter);
  if (!report.ok) {
    std::ostringstream msg;
    msg << "Cholesky factorisation of K + noise I failed even with jitter " << report.jitter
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
  const double n = static_cast<double>(rows());
  const double log_det_half = factor_.diagonal().array().log().sum();
  result.value = -0.5 * targets_.dot(alpha_) - log_det_half - 0.5 * n * std::log(2.0 * std::numbers::pi);
  if (!std::isfinite(result.value)) {
    result.failure = "log marginal likelihood is not finite";
    return result;
  }
  if (with_gradient) {
    // factor_ becomes W = Ky^-1 - alpha alpha^T (lower triangle).
    if (!invert_from_cholesky(factor_)) {
      result.failure = "inverse of Ky failed";
      return result;
    }
    const Eigen::Index rows_n = rows();
    for (Eigen::Index j = 0; j < rows_n; ++j) {
      factor_.col(j).segment(j, rows_n - j) -= alpha_.segment(j, rows_n - j) * alpha_[j];
    }
    const Eigen::Index p = kernel_.parameter_count();
    result.gradient.resize(p + 1);
    result.gradient.head(p) =
        -0.5 * kernel_gradient_contraction(kernel_, theta.head(p), inputs_, factor_, workspace_);
    result.gradient[p] = -0.5 * std::exp(theta[p]) * factor_.diagonal().sum();
    if (!result.gradient.allFinite()) {
      result.failure = "gradient is not finite";
      return result;
    }
  }
  result.ok = true;
  return result;
}

ExactPosterior ExactGp::posterior(const Eigen::Ref<const Eigen::VectorXd>& theta) {
  CholeskyReport report;
  std::string failure;
  if (!factorize(theta, report, failure)) throw Error(ErrorCode::numerical, "exact GP: " + failure);
  ExactPosterior post;
  post.jitter = report.jitter;
  post.alpha = alpha_;
  post.cholesky = factor_.triangularView<Eigen::Lower>();
  post.log_marginal_likelihood = -0.5 * targets_.dot(alpha_) - factor_.diagonal().array().log().sum() -
                                 0.5 * static_cast<double>(rows()) * std::log(2.0 * std::numbers::pi);
  if (!post.alpha.allFinite() || !std::isfinite(post.log_marginal_likelihood)) {
    throw Error(ErrorCode::numerical, "exact GP: posterior is not finite");
  }
  return post;
}

}  // namespace gpcomp
