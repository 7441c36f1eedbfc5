// A bounded one-dimensional search, for the few scalar choices the fit makes without a gradient
// (a learned Coulomb velocity's value for thinning and for all joints at once).
#pragma once

#include <cmath>
#include <functional>

namespace gpcomp::train::detail {

// argmin of f over [a, b] for a unimodal f, by golden sections until the bracket is narrower than
// `tolerance`.
inline double golden_section_minimum(const std::function<double(double)>& f, double a, double b, double tolerance) {
  const double ratio = 0.5 * (std::sqrt(5.0) - 1.0);
  double c = b - ratio * (b - a), d = a + ratio * (b - a);
  double fc = f(c), fd = f(d);
  while (b - a > tolerance) {
    if (fc < fd) {
      b = d, d = c, fd = fc;
      c = b - ratio * (b - a), fc = f(c);
    } else {
      a = c, c = d, fc = fd;
      d = a + ratio * (b - a), fd = f(d);
    }
  }
  return 0.5 * (a + b);
}

}  // namespace gpcomp::train::detail
