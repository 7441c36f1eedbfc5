#include "gpcomp/runtime/kernel.hpp"

#include <cmath>

#include "gpcomp/runtime/kernel_profiles.hpp"

namespace gpcomp {

int KernelTerm::parameter_count() const {
  const bool has_extra =
      family == KernelFamily::rational_quadratic || family == KernelFamily::linear;
  return 1 + length_scale_count + (has_extra ? 1 : 0);
}

std::vector<ParameterBounds> Kernel::default_bounds() const {
  // Inputs and outputs are standardised before fitting, so these ranges are wide but finite:
  // they keep the optimiser away from kernels that are numerically singular.
  std::vector<ParameterBounds> bounds;
  for (const KernelTerm& t : terms_) {
    bounds.push_back({1e-5, 1e5});  // signal_variance
    for (int k = 0; k < t.length_scale_count; ++k) bounds.push_back({1e-3, 1e3});
    if (t.family == KernelFamily::rational_quadratic) bounds.push_back({1e-3, 1e3});  // alpha
    if (t.family == KernelFamily::linear) bounds.push_back({1e-5, 1e5});              // offset
  }
  return bounds;
}

namespace {

double evaluate_term(const KernelTerm& t, const double* log_parameters, int d, const double* x,
                     const double* y) {
  const double s2 = std::exp(log_parameters[t.first_parameter]);
  if (t.family == KernelFamily::linear) {
    double dot = 0.0;
    for (int k = 0; k < d; ++k) dot += x[k] * y[k];
    return s2 * (dot + std::exp(log_parameters[t.extra_parameter()]));
  }
  double r2 = 0.0;
  for (int k = 0; k < d; ++k) {
    const double l = std::exp(log_parameters[t.first_length_scale() + (t.ard ? k : 0)]);
    const double diff = (x[k] - y[k]) / l;
    r2 += diff * diff;
  }
  switch (t.family) {
    case KernelFamily::squared_exponential: return s2 * profiles::SquaredExponential::f(r2);
    case KernelFamily::matern32: return s2 * profiles::Matern32::f(r2);
    case KernelFamily::matern52: return s2 * profiles::Matern52::f(r2);
    case KernelFamily::rational_quadratic:
      return s2 * profiles::RationalQuadratic::f(r2, std::exp(log_parameters[t.extra_parameter()]));
    case KernelFamily::linear: break;
  }
  return 0.0;
}

double evaluate_node(const Kernel& kernel, int node_index, const double* log_parameters,
                     const double* x, const double* y) {
  const KernelNode& node = kernel.nodes()[node_index];
  if (node.kind == KernelNode::Kind::term) {
    return evaluate_term(kernel.terms()[node.term], log_parameters, kernel.input_dim(), x, y);
  }
  const bool sum = node.kind == KernelNode::Kind::sum;
  double value = sum ? 0.0 : 1.0;
  for (int child : node.children) {
    const double c = evaluate_node(kernel, child, log_parameters, x, y);
    value = sum ? value + c : value * c;
  }
  return value;
}

}  // namespace

double Kernel::evaluate(const double* log_parameters, const double* x, const double* x_prime) const {
  return evaluate_node(*this, root_, log_parameters, x, x_prime);
}

std::vector<std::string> gp_parameter_names(const Kernel& kernel) {
  std::vector<std::string> names = kernel.parameter_names();
  names.push_back("noise_variance");
  return names;
}

std::vector<ParameterBounds> gp_default_bounds(const Kernel& kernel) {
  std::vector<ParameterBounds> bounds = kernel.default_bounds();
  bounds.push_back({1e-8, 10.0});  // noise_variance (of the standardised output)
  return bounds;
}

}  // namespace gpcomp
