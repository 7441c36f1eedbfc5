#include "gpcomp/runtime/error_bound.hpp"

#include "gpcomp/runtime/model.hpp"

#include <cmath>
#include <limits>

namespace gpcomp::runtime {

const char* error_bound_method_name(ErrorBoundMethod method) noexcept {
  return method == ErrorBoundMethod::calibrated ? "calibrated" : "uniform";
}

std::optional<ErrorBoundMethod> error_bound_method_from_name(std::string_view name) {
  if (name == "calibrated") return ErrorBoundMethod::calibrated;
  if (name == "uniform") return ErrorBoundMethod::uniform;
  return std::nullopt;
}

namespace {

// delta from sigma_o = stddev(o), the one formula of both overloads.
template <typename Stddev>
double bound_of(const ErrorBound& bound, std::span<const double> mean, std::span<const double> weight, std::size_t sizes,
                Stddev&& stddev) noexcept {
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  const std::size_t n = bound.beta.size();
  if (!bound.recorded || bound.offset.size() != n || mean.size() != n || sizes != n || (!weight.empty() && weight.size() != n)) {
    return nan;
  }
  double sum = 0.0;
  for (std::size_t o = 0; o < n; ++o) {
    const double sigma = stddev(o);
    if (!std::isfinite(mean[o])) return nan;
    const double unexplained = weight.empty() ? 0.0 : std::abs(1.0 - weight[o]) * std::abs(mean[o]);
    const double term = bound.beta[o] * sigma + bound.offset[o] + unexplained;
    if (!std::isfinite(term) || !(sigma >= 0.0)) return nan;
    sum += term * term;
  }
  return std::sqrt(sum);
}

}  // namespace

bool error_bound_covers(const ErrorBound& bound, std::span<const double> x) noexcept {
  if (!bound.recorded) return false;
  if (bound.domain_lower.size() == 0) return true;
  if (static_cast<std::size_t>(bound.domain_lower.size()) != x.size()) return false;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const auto k = static_cast<Eigen::Index>(i);
    if (!(x[i] >= bound.domain_lower[k] && x[i] <= bound.domain_upper[k])) return false;
  }
  return true;
}

double compensation_error_bound(const ErrorBound& bound, std::span<const double> mean, std::span<const double> stddev,
                                std::span<const double> weight) noexcept {
  return bound_of(bound, mean, weight, stddev.size(), [&](std::size_t o) { return stddev[o]; });
}

double compensation_error_bound(const Model& model, std::span<const double> mean, std::span<const double> latent_variance,
                                std::span<const double> weight) noexcept {
  const bool observation = model.error_bound.variance == VarianceKind::observation;
  if (model.outputs.size() != model.error_bound.beta.size()) return std::numeric_limits<double>::quiet_NaN();
  return bound_of(model.error_bound, mean, weight, latent_variance.size(), [&](std::size_t o) {
    const double noise = observation ? model.outputs[o].observation_noise_variance() : 0.0;
    return latent_variance[o] >= 0.0 ? std::sqrt(latent_variance[o] + noise) : std::numeric_limits<double>::quiet_NaN();
  });
}

}  // namespace gpcomp::runtime
