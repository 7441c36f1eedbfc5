// Computing a model's error bound (runtime/error_bound.hpp says what a bound claims), and its
// coverage on data.
//
// calibrated_error_bound: per output, beta = the empirical `confidence` quantile of
//   |y - mean| / sigma over held-out rows (the smallest b with at least ceil(confidence n) rows
//   inside mean +- b sigma), sigma of a new observation; offset 0. It is as good as the held-out
//   data are representative of where the controller will ask, and it is per point and per
//   output: no joint or run-long probability comes with it.
//
// uniform_error_bound: Lederer, Umlauft & Hirche, "Uniform error bounds for Gaussian process
//   regression with application to safe control" (NeurIPS 2019), Theorem 3.1 with Theorem 3.2's
//   Lipschitz constant of the target. Assumptions, in the model's standardised units:
//   - each output's target is a sample of GP(0, k) with the model's kernel and hyperparameters,
//     observed with i.i.d. Gaussian noise of the model's noise variance;
//   - X is the box spanned by the training inputs (the bound says nothing outside it);
//   - k is one se or matern52 term (isotropic or ARD): Theorem 3.2 needs four derivatives.
//   Then with probability >= confidence, for every output o and every x in X at once,
//     |f(x) - mean(x)| <= sqrt(b(tau)) sigma(x) + g(tau)       (sigma latent)
//     b(tau) = 2 log(M(tau) / d_o),  M(tau) = prod_i (1 + ceil(s_i sqrt(D) / (2 tau)))
//            (a grid of spacing 2 tau / sqrt(D) covers the box of sides s_i within tau)
//     g(tau) = (L_mean + L_f) tau + sqrt(b(tau)) w(tau)
//     L_mean = L_k sqrt(N) |alpha|,  w(tau) = sqrt(2 tau L_k (1 + N s2 / (noise + jitter)))
//     L_k = s2 max_r |kappa'(r)| / l_min   (se: e^-1/2; matern52: sqrt5 phi (1 + phi) e^-phi / 3, phi the golden ratio)
//     L_f = |(L_f,i)_i|,  L_f,i = sqrt(2 log(2 D / d_L)) sqrt(c2 s2) / l_i
//                                 + 12 sqrt(6 D) max(sqrt(c2 s2) / l_i, sqrt(r L_k,i))
//     with c2 s2 / l_i^2 = max k^di(x, x) (se: c2 = 1, matern52: 5/3), L_k,i the Lipschitz
//     constant of k^di (its gradient's supremum, found on a fine grid of the two variables it
//     depends on, +1 %), r the box's diagonal.
//   The failure probability 1 - confidence is split evenly over the outputs, and for each into
//   halves for Theorem 3.1 and Theorem 3.2 (d_L); d_o is Theorem 3.1's half over the 40 values
//   of tau tried (a union bound, since tau is chosen after looking at alpha). The bound's domain
//   is that box, in user units. tau is the grid value in 10^-1 .. 10^-40 that minimises
//   the bound at sigma = the noise standard deviation (tau enters g linearly or as its square root,
//   b only logarithmically). beta = sqrt(b), offset = target_scale g.
//   Exact and sod models without a basis only; anything else is refused with the reason.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "gpcomp/runtime/model.hpp"

namespace gpcomp::train {

// targets, means, observation_stds: rows x outputs (user units), as evaluate() gives them.
// Throws gpcomp::Error(usage) for a confidence outside (0, 1), no rows, mismatched shapes, or a
// model without variances.
runtime::ErrorBound calibrated_error_bound(const runtime::Model& model, const Eigen::MatrixXd& targets, const Eigen::MatrixXd& means,
                                           const Eigen::MatrixXd& observation_stds, double confidence, std::string source);

// Throws gpcomp::Error(usage) naming why the theorem does not apply to this model.
runtime::ErrorBound uniform_error_bound(const runtime::Model& model, double confidence);

// The standard deviation the bound scales, from the observation one evaluate() gives
// (latent: sqrt(s^2 - target_scale^2 noise), floored at 0).
Eigen::MatrixXd bound_stddevs(const runtime::Model& model, const runtime::ErrorBound& bound, const Eigen::MatrixXd& observation_stds);

// Per output, the share of rows with |y - mean| <= beta sigma + offset.
std::vector<double> error_bound_coverage(const runtime::Model& model, const runtime::ErrorBound& bound, const Eigen::MatrixXd& targets,
                                         const Eigen::MatrixXd& means, const Eigen::MatrixXd& observation_stds);

}  // namespace gpcomp::train
