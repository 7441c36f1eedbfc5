#include "gpcomp/train/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>

#include "gpcomp/runtime/error.hpp"

namespace gpcomp::train {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Acklam's rational approximation of the normal quantile: a ratio of polynomials in
// r = (p - 1/2)^2 on the central region [p_low, 1 - p_low], and in q = sqrt(-2 log p) on the tails.
double acklam_quantile(double p) noexcept {
  static constexpr double a[] = {-3.969683028665376e+01, 2.209460984245205e+02, -2.759285104469687e+02,
                                 1.383577518672690e+02,  -3.066479806614716e+01, 2.506628277459239e+00};
  static constexpr double b[] = {-5.447609879822406e+01, 1.615858368580409e+02, -1.556989798598866e+02,
                                 6.680131188771972e+01,  -1.328068155288572e+01};
  static constexpr double c[] = {-7.784894002430293e-03, -3.223964580411365e-01, -2.400758277161838e+00,
                                 -2.549732539343734e+00, 4.374664141464968e+00,  2.938163982698783e+00};
  static constexpr double d[] = {7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00,
                                 3.754408661907416e+00};
  constexpr double p_low = 0.02425;
  if (p < p_low) {
    const double q = std::sqrt(-2.0 * std::log(p));
    return (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
           ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1.0);
  }
  if (p > 1.0 - p_low) {
    const double q = std::sqrt(-2.0 * std::log1p(-p));
    return -(((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
           ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1.0);
  }
  const double q = p - 0.5;
  const double r = q * q;
  return (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
         (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1.0);
}

void require(bool condition, ErrorCode code, const std::string& name, const std::string& what) {
  if (!condition) {
    std::string message = "metrics";
    if (!name.empty()) message.append(" of '").append(name).append("'");
    message.append(": ").append(what);
    throw Error(code, message);
  }
}

std::string index_text(const char* what, std::size_t i) {
  std::ostringstream out;
  out << what << " at point " << i;
  return out.str();
}

nlohmann::json number_or_null(double value) {
  if (std::isfinite(value)) return value;
  return nullptr;
}

}  // namespace

double normal_cdf(double x) noexcept { return 0.5 * std::erfc(-x / std::numbers::sqrt2); }

double normal_quantile(double p) noexcept {
  if (!(p >= 0.0 && p <= 1.0)) return kNaN;
  if (p == 0.0) return -std::numeric_limits<double>::infinity();
  if (p == 1.0) return std::numeric_limits<double>::infinity();
  double x = acklam_quantile(p);
  // Newton on f(x) = Phi(x) - p, f'(x) = phi(x). Work in the lower tail (Phi(x) small, computed
  // without cancellation by erfc) and mirror, so both tails keep their relative accuracy.
  const bool upper = p > 0.5;
  const double target = upper ? 1.0 - p : p;  // exact for p > 0.5 (Sterbenz)
  if (upper) x = -x;
  for (int step = 0; step < 2; ++step) {
    const double density = std::exp(-0.5 * x * x) / std::sqrt(2.0 * std::numbers::pi);
    if (!(density > 0.0)) break;
    x -= (normal_cdf(x) - target) / density;
  }
  return upper ? -x : x;
}

double normal_interval_coverage(double k) noexcept { return std::erf(k / std::numbers::sqrt2); }

OutputMetrics compute_output_metrics(std::span<const double> y, std::span<const double> mean,
                                     std::span<const double> stddev, std::optional<TrainingMoments> training,
                                     std::string name) {
  require(y.size() == mean.size(), ErrorCode::usage, name, "targets and means differ in length");
  require(stddev.empty() || stddev.size() == y.size(), ErrorCode::usage, name,
          "targets and standard deviations differ in length");
  require(!y.empty(), ErrorCode::too_few_rows, name, "no points");
  const std::size_t n = y.size();
  for (std::size_t i = 0; i < n; ++i) {
    require(std::isfinite(y[i]), ErrorCode::non_finite, name, index_text("non-finite target", i));
    require(std::isfinite(mean[i]), ErrorCode::non_finite, name, index_text("non-finite mean", i));
    if (!stddev.empty()) {
      require(std::isfinite(stddev[i]), ErrorCode::non_finite, name, index_text("non-finite standard deviation", i));
      require(stddev[i] > 0.0, ErrorCode::bad_parameter, name, index_text("standard deviation <= 0", i));
    }
  }
  if (training) {
    require(std::isfinite(training->mean) && std::isfinite(training->variance), ErrorCode::non_finite, name,
            "non-finite training moments");
    require(training->variance > 0.0, ErrorCode::bad_parameter, name, "training variance <= 0");
  }

  OutputMetrics m;
  m.name = std::move(name);
  m.count = n;
  const double inv_n = 1.0 / static_cast<double>(n);

  double sum_y = 0.0;
  for (double v : y) sum_y += v;
  m.target_mean = sum_y * inv_n;
  double ss_total = 0.0, ss_y = 0.0, ss_error = 0.0, sum_abs = 0.0, max_abs = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double centred = y[i] - m.target_mean;
    const double e = y[i] - mean[i];
    ss_total += centred * centred;
    ss_y += y[i] * y[i];
    ss_error += e * e;
    sum_abs += std::abs(e);
    max_abs = std::max(max_abs, std::abs(e));
  }
  m.target_variance = ss_total * inv_n;
  m.mse = ss_error * inv_n;
  m.rmse = std::sqrt(m.mse);
  m.mae = sum_abs * inv_n;
  m.max_abs_error = max_abs;
  m.smse = ss_total > 0.0 ? ss_error / ss_total : kNaN;  // = MSE / var(y)
  m.r_squared = ss_total > 0.0 ? 1.0 - ss_error / ss_total : kNaN;
  m.explained_vs_zero = ss_y > 0.0 ? 1.0 - ss_error / ss_y : kNaN;

  m.has_std = !stddev.empty();
  if (!m.has_std) {
    m.mean_std = m.nlpd = m.msll = m.coverage_1sigma = m.coverage_2sigma = kNaN;
    return m;
  }
  const double log_2pi = std::log(2.0 * std::numbers::pi);
  std::vector<double> z_levels;  // Phi^-1((1 + p) / 2) per calibration level
  for (double p : calibration_levels) z_levels.push_back(normal_quantile(0.5 * (1.0 + p)));
  std::vector<std::size_t> inside(calibration_levels.size(), 0);
  std::size_t inside1 = 0, inside2 = 0;
  double sum_std = 0.0, sum_nlpd = 0.0, sum_trivial = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double s = stddev[i];
    const double e = y[i] - mean[i];
    const double standardised = std::abs(e) / s;
    sum_std += s;
    sum_nlpd += 0.5 * (log_2pi + 2.0 * std::log(s)) + 0.5 * standardised * standardised;
    if (training) {
      const double d = y[i] - training->mean;
      sum_trivial += 0.5 * (log_2pi + std::log(training->variance)) + d * d / (2.0 * training->variance);
    }
    if (standardised <= 1.0) ++inside1;
    if (standardised <= 2.0) ++inside2;
    for (std::size_t k = 0; k < z_levels.size(); ++k) {
      if (standardised <= z_levels[k]) ++inside[k];
    }
  }
  m.mean_std = sum_std * inv_n;
  m.nlpd = sum_nlpd * inv_n;
  m.msll = training ? (sum_nlpd - sum_trivial) * inv_n : kNaN;
  m.coverage_1sigma = static_cast<double>(inside1) * inv_n;
  m.coverage_2sigma = static_cast<double>(inside2) * inv_n;
  for (std::size_t k = 0; k < calibration_levels.size(); ++k) {
    m.calibration.push_back({calibration_levels[k], static_cast<double>(inside[k]) * inv_n});
  }
  return m;
}

nlohmann::json metrics_to_json(const OutputMetrics& m) {
  nlohmann::json calibration = nlohmann::json::array();
  for (const CalibrationPoint& c : m.calibration) {
    calibration.push_back({{"nominal", c.nominal}, {"empirical", c.empirical}});
  }
  return {{"name", m.name},
          {"count", m.count},
          {"target_mean", number_or_null(m.target_mean)},
          {"target_variance", number_or_null(m.target_variance)},
          {"mse", number_or_null(m.mse)},
          {"rmse", number_or_null(m.rmse)},
          {"mae", number_or_null(m.mae)},
          {"max_abs_error", number_or_null(m.max_abs_error)},
          {"smse", number_or_null(m.smse)},
          {"r_squared", number_or_null(m.r_squared)},
          {"explained_vs_zero", number_or_null(m.explained_vs_zero)},
          {"has_std", m.has_std},
          {"mean_std", number_or_null(m.mean_std)},
          {"nlpd", number_or_null(m.nlpd)},
          {"msll", number_or_null(m.msll)},
          {"coverage_1sigma", number_or_null(m.coverage_1sigma)},
          {"coverage_1sigma_nominal", normal_interval_coverage(1.0)},
          {"coverage_2sigma", number_or_null(m.coverage_2sigma)},
          {"coverage_2sigma_nominal", normal_interval_coverage(2.0)},
          {"calibration", std::move(calibration)}};
}

}  // namespace gpcomp::train
