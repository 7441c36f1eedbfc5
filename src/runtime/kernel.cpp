#include "gpcomp/runtime/kernel.hpp"

#include <cmath>

#include "gpcomp/runtime/detail/kernel_families.hpp"
#include "gpcomp/runtime/detail/kernel_tree.hpp"

namespace gpcomp::runtime {

bool KernelTerm::stationary() const {
  bool result = false;
  detail::visit_family(family, [&](auto f) { result = detail::is_stationary<decltype(f)>; });
  return result;
}

bool KernelTerm::has_own_parameter() const {
  bool result = false;
  detail::visit_family(family, [&](auto f) { result = detail::has_own_parameter<decltype(f)>; });
  return result;
}

int KernelTerm::parameter_count() const { return 1 + length_scale_count + (has_own_parameter() ? 1 : 0); }

std::vector<ParameterBounds> Kernel::default_bounds() const {
  // Inputs and outputs are standardised before fitting, so these ranges are wide but finite:
  // they keep the optimiser away from kernels that are numerically singular.
  std::vector<ParameterBounds> bounds;
  for (const KernelTerm& t : terms_) {
    bounds.push_back({1e-5, 1e5});  // signal_variance
    for (int k = 0; k < t.length_scale_count; ++k) bounds.push_back({1e-3, 1e3});
    detail::visit_family(t.family, [&](auto f) {
      if constexpr (detail::has_own_parameter<decltype(f)>) bounds.push_back(f.own_bounds);
    });
  }
  return bounds;
}

double Kernel::evaluate(const double* log_parameters, const double* x, const double* x_prime) const {
  std::vector<double> values(nodes_.size(), 0.0);
  const auto term = [&](int index, double& out) {
    const KernelTerm& t = terms_[static_cast<std::size_t>(index)];
    const detail::TermScalars s = detail::decode_scalars(t, log_parameters);
    detail::visit_family(t.family, [&](auto f) {
      double u = 0.0;
      for (int k = 0; k < input_dim_; ++k) {
        if constexpr (detail::is_stationary<decltype(f)>) {
          const double diff = (x[k] - x_prime[k]) / detail::length_scale(t, log_parameters, k);
          u += diff * diff;
        } else {
          u += x[k] * x_prime[k];
        }
      }
      out = s.signal_variance * f.f(u, s.own);
    });
  };
  detail::evaluate_tree(*this, detail::reachable_nodes(*this),
                        [&](int i) -> double& { return values[static_cast<std::size_t>(i)]; }, term);
  return values[static_cast<std::size_t>(root_)];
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

}  // namespace gpcomp::runtime
