// Radial profiles f(r2) of the stationary kernels, k = s2 f(r2), and their derivatives.
//
// This is the one definition of each kernel's shape. Each formula is written once as a template
// that takes either a double or an Eigen array expression, so the same text gives the scalar
// reference value and the vectorised paths (Eigen has SIMD exp/log/sqrt). The runtime predictor
// uses f(); the trainer uses f() and df_dr2(), and for the rational quadratic also df_dlog_alpha().
// The pointer overloads work on n contiguous doubles; out may alias r2.
#pragma once

#include <cmath>

#include <Eigen/Core>

namespace gpcomp::profiles {

using ConstArray = Eigen::Map<const Eigen::ArrayXd>;
using Array = Eigen::Map<Eigen::ArrayXd>;

// f = exp(-r2/2);  df/dr2 = -f/2
struct SquaredExponential {
  template <class T> static auto f(const T& r2) {
    using std::exp;
    return exp(-0.5 * r2);
  }
  template <class T> static auto df_dr2(const T& r2) {
    using std::exp;
    return -0.5 * exp(-0.5 * r2);
  }
};

// a = sqrt(3 r2);  f = (1 + a) exp(-a);  df/dr2 = -(3/2) exp(-a)  (smooth at r2 = 0)
struct Matern32 {
  template <class T> static auto f(const T& r2) {
    using std::exp, std::sqrt;
    const auto a = sqrt(3.0 * r2);
    return (1.0 + a) * exp(-a);
  }
  template <class T> static auto df_dr2(const T& r2) {
    using std::exp, std::sqrt;
    return -1.5 * exp(-sqrt(3.0 * r2));
  }
};

// a = sqrt(5 r2);  f = (1 + a + a^2/3) exp(-a);  df/dr2 = -(5/6)(1 + a) exp(-a)
struct Matern52 {
  template <class T> static auto f(const T& r2) {
    using std::exp, std::sqrt;
    const auto a = sqrt(5.0 * r2);
    return (1.0 + a + (5.0 / 3.0) * r2) * exp(-a);
  }
  template <class T> static auto df_dr2(const T& r2) {
    using std::exp, std::sqrt;
    const auto a = sqrt(5.0 * r2);
    return (-5.0 / 6.0) * (1.0 + a) * exp(-a);
  }
};

// u = r2 / (2 alpha);  f = (1 + u)^(-alpha);  df/dr2 = -(1/2)(1 + u)^(-alpha-1);
// df/dlog(alpha) = alpha f (u / (1 + u) - log(1 + u))
struct RationalQuadratic {
  template <class T> static auto f(const T& r2, double alpha) {
    using std::exp, std::log1p;
    return exp(-alpha * log1p(r2 * (0.5 / alpha)));
  }
  template <class T> static auto df_dr2(const T& r2, double alpha) {
    using std::exp, std::log1p;
    return -0.5 * exp(-(alpha + 1.0) * log1p(r2 * (0.5 / alpha)));
  }
  template <class T> static auto df_dlog_alpha(const T& r2, double alpha) {
    using std::exp, std::log1p;
    const auto u = r2 * (0.5 / alpha);
    return alpha * exp(-alpha * log1p(u)) * (u / (1.0 + u) - log1p(u));
  }
};

// Elementwise application of a profile formula to n contiguous values.
template <class Formula>
void apply(Formula formula, const double* r2, double* out, Eigen::Index n) {
  Array(out, n) = formula(ConstArray(r2, n));
}

}  // namespace gpcomp::profiles
