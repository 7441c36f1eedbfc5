// Explicit basis functions (Rasmussen & Williams sec. 2.7): the semi-parametric model
//
//   y = h(x)^T beta + f(x) + noise,   f ~ GP(0, k),   beta ~ N(0, B)
//
// with beta integrated out. On standardised data the prior mean of beta is 0 and, for the
// normal prior, B = sd^2 I (the default sd = 10 is weak: standardised targets have unit variance).
// The vague prior is the limit B^-1 -> 0 (R&W eq. 2.45): the restricted likelihood, which needs
// the basis columns H to be linearly independent. ExactGp (exact_gp.hpp) evaluates the
// likelihood, its gradient and beta's posterior.
//
// The families act on the model's standardised inputs z and are defined once, in the runtime
// (gpcomp/runtime/explicit_basis.hpp), which evaluates them at prediction time. Column names:
// "1" for the constant, then the input names for linear.
#pragma once

#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "gpcomp/runtime/explicit_basis.hpp"

namespace gpcomp::train {

struct BasisPrior {
  // information: beta ~ N(precision^-1 information, precision^-1), a general Gaussian in
  // information form (precision positive definite, p x p). The shared rbd fit passes the other
  // outputs' evidence about beta to each output's fit this way (fit_gp, fit.hpp).
  enum class Kind { normal, vague, information };
  Kind kind = Kind::normal;
  double sd = 10.0;  // normal: B = sd^2 I, standardised units
  Eigen::MatrixXd precision;    // information only
  Eigen::VectorXd information;  // information only
};

// "none", "constant", "linear", "rbd"; throws gpcomp::Error(usage) naming the valid ones.
runtime::BasisFamily parse_basis_family(const std::string& name);

// "vague" or "normal:SD" (SD > 0); throws gpcomp::Error(usage) with what was expected.
BasisPrior parse_basis_prior(const std::string& text);

// H: one row h(z_i)^T per row of z (N x p; p = 0 for none) for the input-only families.
Eigen::MatrixXd basis_matrix(runtime::BasisFamily family, const Eigen::Ref<const Eigen::MatrixXd>& z);
// H of one output (p columns) from any family: row i is BasisEvaluator::output_basis at raw row
// x_i and standardised row z_i.
Eigen::MatrixXd basis_matrix(runtime::BasisEvaluator& evaluator, Eigen::Index p, Eigen::Index joint,
                             std::span<const Eigen::Index> columns, double target_scale,
                             const Eigen::Ref<const Eigen::MatrixXd>& x, const Eigen::Ref<const Eigen::MatrixXd>& z);
std::vector<std::string> basis_column_names(runtime::BasisFamily family, const std::vector<std::string>& input_names);

// What integrating beta out adds to a Gaussian log likelihood log N(y | 0, Sigma), the one
// definition of that algebra for every GP (exact_gp.hpp, sparse_gp.hpp), from
// gram = H^T Sigma^-1 H and projection = H^T Sigma^-1 y (R&W eq. 2.43 in information form):
//   A = Lambda0 + gram = R R^T,   c = b0 + projection,   mean = A^-1 c,
//   log_likelihood_change = 1/2 c^T mean - sum_i log R_ii + constant
// with Lambda0 = B^-1, b0 = 0, constant = -1/2 log |B| for the normal prior; Lambda0 = 0, b0 = 0,
// constant = p/2 log(2 pi) for the vague one (eq. 2.45); and for the information prior its
// precision, information and 1/2 log |Lambda0| - 1/2 b0^T Lambda0^-1 b0. Sigma^-1 (y - H mean)
// is then the GP's alpha, and the gradient in Sigma keeps its form with the precision of y's
// total covariance (exact_gp.hpp).
struct BasisIntegral {
  Eigen::MatrixXd factor;  // R, lower
  Eigen::VectorXd mean;    // beta's posterior mean
  double log_likelihood_change = 0.0;
};
// False (with a reason) when A is not positive definite or too ill-conditioned to trust.
bool integrate_basis(const BasisPrior& prior, const Eigen::MatrixXd& gram, const Eigen::VectorXd& projection,
                     BasisIntegral& out, std::string& failure);
// That `prior` is usable with p basis columns on n rows; throws gpcomp::Error naming `who`.
void check_basis_prior(const BasisPrior& prior, Eigen::Index p, Eigen::Index n, const std::string& who);

// What one output's data say about beta at fixed hyperparameters, without beta's prior: the
// inputs of integrate_basis, and the log likelihood (or sparse objective) without the basis.
// The basis shared across outputs adds these up (fit_gp, fit.hpp).
struct BasisEvidence {
  Eigen::MatrixXd gram;
  Eigen::VectorXd projection;
  double plain = 0.0;
};

// beta's posterior given the data, at fixed hyperparameters (R&W eq. 2.42):
//   A = B^-1 + H^T Ky^-1 H,   mean = A^-1 H^T Ky^-1 y,   covariance = A^-1.
struct BasisPosterior {
  Eigen::VectorXd mean;
  Eigen::MatrixXd covariance;
};

}  // namespace gpcomp::train
