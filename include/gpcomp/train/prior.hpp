// Priors on hyperparameters, for maximum a posteriori (MAP) fits.
//
// A prior is a density over a hyperparameter's natural value x = exp(u); the optimiser works on
// u = log x, so what enters the objective is the density of u, which carries the Jacobian x:
//   log_normal(mu, sigma):  ln x ~ Normal(mu, sigma)      log p(u) = -(u - mu)^2 / (2 sigma^2) + c
//   gamma(shape k, rate b): x ~ Gamma(k, b)               log p(u) = k u - b exp(u) + c
// The constants c are included, so priors compare across fits.
#pragma once

#include <string>
#include <string_view>

namespace gpcomp::train {

struct Prior {
  enum class Kind { none, log_normal, gamma };
  Kind kind = Kind::none;
  double a = 0.0;  // log_normal: mu;    gamma: shape k
  double b = 0.0;  // log_normal: sigma; gamma: rate b

  // log p(u) and d log p / du at u = log x.
  double log_density(double u) const;
  double log_density_derivative(double u) const;
  std::string describe() const;  // "lognormal:0:1", the form parse_prior reads
};

// "lognormal:MU:SIGMA" or "gamma:SHAPE:RATE" (SIGMA, SHAPE, RATE > 0). Throws Error(bad_parameter).
Prior parse_prior(std::string_view text);

}  // namespace gpcomp::train
