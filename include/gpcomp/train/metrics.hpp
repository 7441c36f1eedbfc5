// Accuracy and calibration of probabilistic predictions, one output at a time.
//
// The one implementation behind gp-eval (and gp-cv). For n test points with measured targets y_i,
// predictive means m_i and, optionally, predictive standard deviations s_i > 0 of a *noisy
// observation* (latent variance + noise variance: what a measured y scatters with), and
// e_i = y_i - m_i:
//
//   RMSE       sqrt( (1/n) sum e_i^2 )
//   MAE        (1/n) sum |e_i|
//   max error  max |e_i|
//   SMSE       MSE / var(y), var(y) = (1/n) sum (y_i - ybar)^2 the population variance of the test
//              targets (Rasmussen & Williams, "Gaussian Processes for Machine Learning", sec. 2.5).
//              0 is perfect; 1 is what predicting the test mean everywhere scores.
//   R^2        1 - sum e_i^2 / sum (y_i - ybar)^2 = 1 - SMSE.
//   explained  share of the residual explained compared with no compensation (predicting 0):
//              1 - sum e_i^2 / sum y_i^2. 1: the residual is removed entirely; 0: no better than
//              leaving it uncompensated; negative: compensating makes it worse.
//   NLPD       mean negative log predictive density, (1/n) sum [ 1/2 log(2 pi s_i^2)
//              + e_i^2 / (2 s_i^2) ] (in nats; lower is better; depends on the units of y).
//   MSLL       mean standardised log loss (R&W sec. 2.5): (1/n) sum [ NLPD_i - NLPD_i^train ], with
//              NLPD_i^train = 1/2 log(2 pi v) + (y_i - mu)^2 / (2 v) the loss of the trivial model
//              N(mu, v) built from the training mean mu and variance v of the output. About 0 for
//              the trivial model, negative when better.
//   coverage   share of points with |e_i| <= k s_i, for k = 1 and k = 2; a calibrated model
//              gives erf(k / sqrt 2): 68.27 % and 95.45 %.
//   calibration  for each nominal central-interval level p in calibration_levels, the share of
//              points with |e_i| <= z_p s_i, z_p = Phi^-1((1 + p) / 2). A calibrated model lies on
//              the diagonal; below it is overconfident (intervals too narrow), above it
//              underconfident.
//
// Quantities that are undefined for the data (SMSE and R^2 for constant targets, "explained" for
// all-zero targets, everything that needs s_i when no standard deviations are given, MSLL when no
// training moments are given) are NaN; the JSON writers turn NaN into null.
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace gpcomp::train {

// Standard normal CDF, Phi(x) = erfc(-x / sqrt 2) / 2 (accurate in both tails).
double normal_cdf(double x) noexcept;

// Standard normal quantile Phi^-1(p): P. J. Acklam's rational approximation (relative error
// below 1.2e-9 on (0, 1)), then two Newton steps on Phi(x) - p with normal_cdf, which bring it
// to a few ulps. Returns -inf for p = 0, +inf for p = 1 and NaN outside [0, 1].
double normal_quantile(double p) noexcept;

// Nominal coverage of the central interval m +- k s of a normal: erf(k / sqrt 2).
double normal_interval_coverage(double k) noexcept;

// The nominal levels of the calibration curve.
inline constexpr std::array<double, 11> calibration_levels = {0.1, 0.2, 0.3, 0.4, 0.5, 0.6,
                                                              0.7, 0.8, 0.9, 0.95, 0.99};

struct CalibrationPoint {
  double nominal = 0.0;    // central-interval level p
  double empirical = 0.0;  // share of points inside m +- Phi^-1((1 + p) / 2) s
};

// Mean and (population) variance of an output over the training data: the trivial model of MSLL.
struct TrainingMoments {
  double mean = 0.0;
  double variance = 1.0;
};

struct OutputMetrics {
  std::string name;
  std::size_t count = 0;
  double target_mean = 0.0;      // ybar of the test targets
  double target_variance = 0.0;  // population variance of the test targets
  double mse = 0.0;
  double rmse = 0.0;
  double mae = 0.0;
  double max_abs_error = 0.0;
  double smse = 0.0;
  double r_squared = 0.0;
  double explained_vs_zero = 0.0;
  bool has_std = false;           // the standard-deviation metrics below are defined
  double mean_std = 0.0;          // (1/n) sum s_i
  double nlpd = 0.0;
  double msll = 0.0;              // NaN without training moments
  double coverage_1sigma = 0.0;
  double coverage_2sigma = 0.0;
  std::vector<CalibrationPoint> calibration;  // one per calibration_levels entry; empty without s
};

// Metrics of one output. y and mean must have the same, non-zero, length; stddev is empty (no
// variance: has_std = false and the s-dependent metrics are NaN) or of the same length with
// every entry finite and > 0. Throws gpcomp::Error: usage (lengths), too_few_rows (no points),
// non_finite (NaN/Inf anywhere), bad_parameter (s_i <= 0, or a training variance <= 0).
OutputMetrics compute_output_metrics(std::span<const double> y, std::span<const double> mean,
                                     std::span<const double> stddev = {},
                                     std::optional<TrainingMoments> training = std::nullopt,
                                     std::string name = {});

// {"name", "count", "rmse", ..., "calibration": [{"nominal", "empirical"}, ...]}, with NaN as null
// and the nominal coverages alongside ("coverage_1sigma_nominal", "coverage_2sigma_nominal").
nlohmann::json metrics_to_json(const OutputMetrics& metrics);

}  // namespace gpcomp::train
