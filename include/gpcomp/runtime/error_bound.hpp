// A bound on a residual model's error, and the torque error it leaves a controller.
//
// Per output o, with sigma_o(x) the model's predictive standard deviation of kind `variance`
// (user units), the bound claims, with probability at least `confidence`,
//
//   |d_o(x) - mean_o(x)| <= beta_o sigma_o(x) + offset_o
//
// calibrated: beta_o is the empirical `confidence` quantile of |y - mean| / sigma on held-out
//             data (gp-eval --error-bound), offset_o = 0. It is a statement about single points
//             like those rows, output by output: about 1 - confidence of the points a controller
//             visits lie outside it, so a certificate built on it is empirical, not a guarantee.
// uniform:    Lederer, Umlauft & Hirche (NeurIPS 2019), Theorem 3.1: for a target drawn from the
//             model's GP prior, at once for every x in `domain` (the box of the training inputs)
//             and every output (train/error_bound.hpp derives beta_o and offset_o and states the
//             assumptions); outside the box it claims nothing.
//
// A controller that applies d_hat_o = w_o mean_o (w = 1: full compensation) is then left with
//
//   delta(x) = | (beta_o sigma_o + offset_o + |1 - w_o| |mean_o|)_o |_2
//
// bounding the Euclidean norm of the torque error d(x) - d_hat(x); compensation_error_bound
// evaluates it once per control step (noexcept, no allocation, O(outputs)). The certificate of
// sim/certificate.hpp turns delta into a bound on the tracking error.
#pragma once

#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "gpcomp/runtime/variance_kind.hpp"

namespace gpcomp::runtime {

enum class ErrorBoundMethod { calibrated, uniform };

// "calibrated", "uniform"; from_name gives nullopt for any other name.
const char* error_bound_method_name(ErrorBoundMethod method) noexcept;
std::optional<ErrorBoundMethod> error_bound_method_from_name(std::string_view name);

struct ErrorBound {
  bool recorded = false;  // false: the model carries no bound
  ErrorBoundMethod method = ErrorBoundMethod::calibrated;
  double confidence = 0.0;  // in (0, 1)
  VarianceKind variance = VarianceKind::observation;  // the sigma that beta scales
  std::vector<double> beta;    // per output, >= 0
  std::vector<double> offset;  // per output, >= 0, user units
  // Where the bound claims anything: the box domain_lower <= x <= domain_upper (user units, one
  // entry per input); both empty: everywhere (calibrated).
  Eigen::VectorXd domain_lower, domain_upper;
  // Where it came from: calibrated, the held-out CSV file and its rows; uniform, the grid
  // spacing tau of the covering (standardised units) and the box it covers.
  std::string source;
  Eigen::Index rows = 0;
  double grid_spacing = 0.0;
};

// delta above. mean and stddev have one entry per output of `bound`; weight is empty (full
// compensation) or has one entry per output. Returns NaN when the bound is not recorded, the
// sizes disagree or an input is not finite. It does not look at x: see error_bound_covers.
double compensation_error_bound(const ErrorBound& bound, std::span<const double> mean, std::span<const double> stddev,
                                std::span<const double> weight = {}) noexcept;

// Whether x (one entry per input, user units) lies in the bound's domain; false for a bound not
// recorded or a size that disagrees. noexcept, no allocation.
bool error_bound_covers(const ErrorBound& bound, std::span<const double> x) noexcept;

struct Model;
// The same for a model's own bound (model.error_bound) from the latent variances a Predictor (or
// OnlineGp) gives: sigma_o = sqrt(var_o) for a latent bound, sqrt(var_o + target_scale_o^2 noise_o)
// for an observation bound. NaN as above, and for a negative variance.
double compensation_error_bound(const Model& model, std::span<const double> mean, std::span<const double> latent_variance,
                                std::span<const double> weight = {}) noexcept;

}  // namespace gpcomp::runtime

#ifndef GPCOMP_NO_DEPRECATED_NAMES
// The names before the move to gpcomp::runtime, kept so that consumers do not break.
namespace gpcomp {
using runtime::ErrorBoundMethod;
using runtime::error_bound_method_name;
using runtime::error_bound_method_from_name;
using runtime::ErrorBound;
using runtime::compensation_error_bound;
using runtime::error_bound_covers;
}  // namespace gpcomp
#endif
