#include "gpcomp/train/error_bound.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "gpcomp/runtime/error.hpp"

namespace gpcomp::train {
using runtime::BasisFamily;
using runtime::ErrorBound;
using runtime::ErrorBoundMethod;
using runtime::Kernel;
using runtime::KernelFamily;
using runtime::KernelTerm;
using runtime::Model;
using runtime::OutputModel;
using runtime::Standardization;
using runtime::VarianceKind;
using runtime::method_name;

namespace {

void require_shapes(const Model& model, const Eigen::MatrixXd& targets, const Eigen::MatrixXd& means,
                    const Eigen::MatrixXd& stds, const char* what) {
  const Eigen::Index m = model.output_dim();
  if (targets.cols() != m || means.cols() != m || stds.cols() != m || means.rows() != targets.rows() ||
      stds.rows() != targets.rows()) {
    throw Error(ErrorCode::usage, std::string(what) + ": targets, means and standard deviations must be rows x " +
                                      std::to_string(m) + " outputs");
  }
}

void require_confidence(double confidence) {
  if (!(confidence > 0.0 && confidence < 1.0)) {
    throw Error(ErrorCode::usage, "the error bound's confidence must be in (0, 1), not " + std::to_string(confidence));
  }
}

// sup over (a, b) of |grad_u k^di| / (s2 / l_i^2) for the radial kernels: a = u_i, b = |u_perp|.
double derivative_kernel_slope(KernelFamily family) {
  constexpr double step = 0.01, end = 6.0;  // the supremum lies within |u| < 4
  const double root5 = std::sqrt(5.0);
  double best = 0.0;
  for (double a = 0.0; a <= end; a += step) {
    for (double b = 0.0; b <= end; b += step) {
      double along = 0.0, across = 0.0;
      if (family == KernelFamily::squared_exponential) {
        const double e = std::exp(-0.5 * (a * a + b * b));
        along = a * (a * a - 3.0) * e;
        across = (1.0 - a * a) * b * e;
      } else {
        const double rho = std::hypot(a, b);
        const double e = std::exp(-root5 * rho);
        const double radial = rho > 0.0 ? (-5.0 * rho + 5.0 * root5 * a * a) / rho : 0.0;
        along = 5.0 / 3.0 * (a * radial - 10.0 * a) * e;
        across = 5.0 / 3.0 * b * radial * e;
      }
      best = std::max(best, std::hypot(along, across));
    }
  }
  return 1.01 * best;  // the grid's resolution
}

}  // namespace

ErrorBound calibrated_error_bound(const Model& model, const Eigen::MatrixXd& targets, const Eigen::MatrixXd& means,
                                  const Eigen::MatrixXd& observation_stds, double confidence, std::string source) {
  require_confidence(confidence);
  if (!model.has_variance()) throw Error(ErrorCode::usage, "a calibrated error bound needs a model with variances");
  require_shapes(model, targets, means, observation_stds, "calibrated_error_bound");
  const Eigen::Index n = targets.rows();
  if (n == 0) throw Error(ErrorCode::usage, "a calibrated error bound needs held-out rows");
  if (!targets.allFinite() || !means.allFinite() || !observation_stds.allFinite()) {
    throw Error(ErrorCode::usage, "a calibrated error bound needs finite targets, means and standard deviations");
  }
  ErrorBound bound;
  bound.recorded = true;
  bound.method = ErrorBoundMethod::calibrated;
  bound.confidence = confidence;
  bound.variance = VarianceKind::observation;
  bound.source = std::move(source);
  bound.rows = n;
  // The k-th smallest ratio, k = ceil(confidence n), leaves at least that share inside (the
  // slack keeps 0.7 * 10 = 7.000000000000001 at 7).
  const auto k = std::max<std::size_t>(
      1, static_cast<std::size_t>(std::ceil(confidence * static_cast<double>(n) * (1.0 - 1e-12))));
  for (Eigen::Index o = 0; o < model.output_dim(); ++o) {
    std::vector<double> ratios(static_cast<std::size_t>(n));
    for (Eigen::Index i = 0; i < n; ++i) {
      const double s = observation_stds(i, o);
      const double error = std::abs(targets(i, o) - means(i, o));
      ratios[static_cast<std::size_t>(i)] = s > 0.0 ? error / s : (error > 0.0 ? std::numeric_limits<double>::infinity() : 0.0);
    }
    std::nth_element(ratios.begin(), ratios.begin() + static_cast<std::ptrdiff_t>(k - 1), ratios.end());
    // Four ulps up: beta * s, recomputed where coverage is counted, can round below the k-th error.
    const double beta = ratios[k - 1] * (1.0 + 4.0 * std::numeric_limits<double>::epsilon());
    if (!std::isfinite(beta)) {
      throw Error(ErrorCode::numerical, "output '" + model.outputs[static_cast<std::size_t>(o)].name +
                                            "': a predictive standard deviation of 0 with a nonzero error leaves no finite bound");
    }
    bound.beta.push_back(beta);
    bound.offset.push_back(0.0);
  }
  return bound;
}

ErrorBound uniform_error_bound(const Model& model, double confidence) {
  require_confidence(confidence);
  const auto refuse = [](const std::string& why) {
    throw Error(ErrorCode::usage, "the uniform error bound (Lederer et al. 2019) " + why);
  };
  if (model.sparse()) refuse("is for exact GPs; this model is " + std::string(method_name(model.method)));
  if (model.basis != BasisFamily::none) refuse("assumes a zero-mean GP prior; this model has an explicit basis");
  if (!model.has_variance()) refuse("needs the model's variances (fitted without --no-variance)");
  for (const auto& o : model.provenance.outputs) {
    if (o.correlated_noise()) refuse("assumes independent noise; output '" + o.name + "' was fitted with correlated noise");
  }
  const Eigen::Index D = model.input_dim(), N = model.training_rows();
  const auto m = static_cast<double>(model.output_dim());
  const double delta = (1.0 - confidence) / m;  // per output
  // tau is chosen from kTauGrid values after looking at the data (|alpha|): a union bound over
  // the grid pays for the choice.
  constexpr int kTauGrid = 40;
  const double delta_theorem = delta / 2.0 / kTauGrid, delta_lipschitz = delta / 2.0;
  // The box of the training inputs (standardised).
  const Eigen::VectorXd sides = model.training_inputs.colwise().maxCoeff() - model.training_inputs.colwise().minCoeff();
  const double diagonal = sides.norm();
  const double dim = static_cast<double>(D);
  ErrorBound bound;
  bound.recorded = true;
  bound.method = ErrorBoundMethod::uniform;
  bound.confidence = confidence;
  bound.variance = VarianceKind::latent;
  bound.source = "the box of the training inputs";
  bound.rows = N;
  const Standardization& st = model.input_standardization;
  bound.domain_lower = (model.training_inputs.colwise().minCoeff().transpose().array() * st.scale.array() + st.mean.array()).matrix();
  bound.domain_upper = (model.training_inputs.colwise().maxCoeff().transpose().array() * st.scale.array() + st.mean.array()).matrix();
  double chosen_tau = 0.0;
  for (const OutputModel& out : model.outputs) {
    const Kernel& kernel = out.kernel;
    if (kernel.terms().size() != 1 || kernel.nodes().size() != 1) refuse("takes one kernel term; '" + kernel.spec() + "' has more");
    const KernelTerm& term = kernel.terms().front();
    if (term.family != KernelFamily::squared_exponential && term.family != KernelFamily::matern52) {
      refuse("needs a kernel with four derivatives (se or matern52), not '" + kernel.spec() + "'");
    }
    const bool se = term.family == KernelFamily::squared_exponential;
    const double s2 = std::exp(out.log_parameters[term.first_parameter]);
    Eigen::VectorXd lengths(D);
    for (Eigen::Index i = 0; i < D; ++i) {
      lengths[i] = std::exp(out.log_parameters[term.first_length_scale() + (term.ard ? static_cast<int>(i) : 0)]);
    }
    const double l_min = lengths.minCoeff();
    const double phi = std::numbers::phi;
    const double slope = se ? std::exp(-0.5) : std::sqrt(5.0) * phi * (1.0 + phi) * std::exp(-phi) / 3.0;
    const double lk = s2 * slope / l_min;
    const double noise = out.noise_variance() + out.jitter;
    const double l_mean = lk * std::sqrt(static_cast<double>(N)) * out.alpha.norm();
    const double c2 = se ? 1.0 : 5.0 / 3.0;
    const double derivative_slope = derivative_kernel_slope(term.family);
    double lf_squared = 0.0;
    for (Eigen::Index i = 0; i < D; ++i) {
      const double sd = std::sqrt(c2 * s2) / lengths[i];
      const double lki = s2 * derivative_slope / (lengths[i] * lengths[i] * l_min);
      const double lfi = std::sqrt(2.0 * std::log(2.0 * dim / delta_lipschitz)) * sd +
                         12.0 * std::sqrt(6.0 * dim) * std::max(sd, std::sqrt(diagonal * lki));
      lf_squared += lfi * lfi;
    }
    const double lf = std::sqrt(lf_squared);
    double best = std::numeric_limits<double>::infinity(), best_beta = 0.0, best_gamma = 0.0, best_tau = 0.0;
    for (int e = 1; e <= kTauGrid; ++e) {
      const double tau = std::pow(10.0, -e);
      double log_cover = 0.0;
      for (Eigen::Index i = 0; i < D; ++i) log_cover += std::log1p(std::ceil(sides[i] * std::sqrt(dim) / (2.0 * tau)));
      const double b = 2.0 * (log_cover - std::log(delta_theorem));
      const double omega = std::sqrt(2.0 * tau * lk * (1.0 + static_cast<double>(N) * s2 / noise));
      const double gamma = (l_mean + lf) * tau + std::sqrt(b) * omega;
      const double at_noise = std::sqrt(b) * std::sqrt(noise) + gamma;
      if (at_noise < best) {
        best = at_noise;
        best_beta = std::sqrt(b);
        best_gamma = gamma;
        best_tau = tau;
      }
    }
    bound.beta.push_back(best_beta);
    bound.offset.push_back(out.target_scale * best_gamma);
    chosen_tau = std::max(chosen_tau, best_tau);
  }
  bound.grid_spacing = chosen_tau;
  return bound;
}

Eigen::MatrixXd bound_stddevs(const Model& model, const ErrorBound& bound, const Eigen::MatrixXd& observation_stds) {
  if (bound.variance == VarianceKind::observation) return observation_stds;
  Eigen::MatrixXd latent(observation_stds.rows(), observation_stds.cols());
  for (Eigen::Index o = 0; o < observation_stds.cols(); ++o) {
    const double noise = model.outputs[static_cast<std::size_t>(o)].observation_noise_variance();
    for (Eigen::Index i = 0; i < observation_stds.rows(); ++i) {
      latent(i, o) = std::sqrt(std::max(0.0, observation_stds(i, o) * observation_stds(i, o) - noise));
    }
  }
  return latent;
}

std::vector<double> error_bound_coverage(const Model& model, const ErrorBound& bound, const Eigen::MatrixXd& targets,
                                         const Eigen::MatrixXd& means, const Eigen::MatrixXd& observation_stds) {
  require_shapes(model, targets, means, observation_stds, "error_bound_coverage");
  if (!bound.recorded || static_cast<Eigen::Index>(bound.beta.size()) != model.output_dim()) {
    throw Error(ErrorCode::usage, "error_bound_coverage: the bound does not match the model's outputs");
  }
  const Eigen::MatrixXd sigma = bound_stddevs(model, bound, observation_stds);
  std::vector<double> coverage;
  for (Eigen::Index o = 0; o < targets.cols(); ++o) {
    Eigen::Index inside = 0;
    const auto index = static_cast<std::size_t>(o);
    for (Eigen::Index i = 0; i < targets.rows(); ++i) {
      if (std::abs(targets(i, o) - means(i, o)) <= bound.beta[index] * sigma(i, o) + bound.offset[index]) ++inside;
    }
    coverage.push_back(targets.rows() > 0 ? static_cast<double>(inside) / static_cast<double>(targets.rows())
                                          : std::numeric_limits<double>::quiet_NaN());
  }
  return coverage;
}

}  // namespace gpcomp::train
