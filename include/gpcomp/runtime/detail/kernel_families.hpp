// Internal to the gpcomp libraries (a detail/ header: installed for them, not part of the API).
// The kernel families: the one definition of each, and the one switch over them.
//
// Every base term is k = s2 f(u; c), with s2 its signal variance, u its input and c its own
// parameter when it has one (rq alpha, linear offset):
//   squared_distance families  u = r2 = sum_k ((x_k - x'_k) / l_k)^2   (isotropic or ARD l)
//   inner_product families     u = x . x'
// A family states f, s2 df/du and, with an own parameter, s2 df/dlog c. The derivatives also get
// the term's value k = s2 f, so that SE and Matern 1/2 reuse its exponential. Each formula is a
// template over a double (the one-pair reference) or an Eigen array expression (the vectorised
// drivers: kernel_matrix.cpp, cross_kernel.cpp, predictor.cpp), so one text serves all of them.
//
// Adding a family: a struct here, its name in Families, an enumerator in KernelFamily
// (kernel.hpp, with its formula and names in the header comment), a row in docs/reference/kernels.md's kernel
// table and its specs in the conformance test's list. The parser makes terms from Families
// only, so visit_family always finds a term's family.
#pragma once

#include <algorithm>
#include <cmath>
#include <tuple>
#include <type_traits>

#include <Eigen/Core>

#include "gpcomp/runtime/kernel.hpp"

namespace gpcomp::runtime::detail {

enum class KernelInput { squared_distance, inner_product };

// What a family declares besides its formulas. derivative_needs_input: s2 df/du reads u (else
// it follows from k alone, and the trainer need not keep u). A family with an own parameter
// redeclares own_parameter (its name) and own_bounds (natural units).
template <KernelFamily Id, KernelInput Input, bool DerivativeNeedsInput>
struct FamilyTraits {
  static constexpr KernelFamily id = Id;
  static constexpr KernelInput input = Input;
  static constexpr bool derivative_needs_input = DerivativeNeedsInput;
  static constexpr const char* own_parameter = nullptr;
  static constexpr ParameterBounds own_bounds{};
};

// f = exp(-r2/2);  s2 df/dr2 = -k/2
struct SquaredExponential : FamilyTraits<KernelFamily::squared_exponential, KernelInput::squared_distance, false> {
  static constexpr const char* name = "se";
  template <class U> static auto f(const U& r2, double) {
    using std::exp;
    return exp(-0.5 * r2);
  }
  template <class U, class K> static auto s2_df_du(const U&, const K& k, double, double) { return -0.5 * k; }
};

// r = sqrt(r2);  f = exp(-r) (the exponential kernel);  s2 df/dr2 = -k / (2 r).
// The derivative is singular where r = 0 and multiplies (x_k - x'_k)^2 <= r^2 in every use: it
// is 0 at coincident points (the kink, where 0 is a subgradient; no huge number then meets the
// expanded sums of cross_kernel.cpp), and r is floored at 1e-6 elsewhere, which keeps the
// product finite with an error below r.
struct Matern12 : FamilyTraits<KernelFamily::matern12, KernelInput::squared_distance, true> {
  static constexpr const char* name = "matern12";
  template <class U> static auto f(const U& r2, double) {
    using std::exp, std::sqrt;
    return exp(-sqrt(r2));
  }
  template <class U, class K> static auto s2_df_du(const U& r2, const K& k, double, double) {
    using std::sqrt;
    if constexpr (std::is_arithmetic_v<U>) {
      return r2 > 0.0 ? -0.5 * k / std::max(sqrt(r2), 1e-6) : 0.0;
    } else {
      return (r2 > 0.0).select(-0.5 * k / sqrt(r2).max(1e-6), 0.0);
    }
  }
};

// a = sqrt(3 r2);  f = (1 + a) exp(-a);  s2 df/dr2 = -(3/2) s2 exp(-a)  (smooth at r2 = 0)
struct Matern32 : FamilyTraits<KernelFamily::matern32, KernelInput::squared_distance, true> {
  static constexpr const char* name = "matern32";
  template <class U> static auto f(const U& r2, double) {
    using std::exp, std::sqrt;
    const auto a = sqrt(3.0 * r2);
    return (1.0 + a) * exp(-a);
  }
  template <class U, class K> static auto s2_df_du(const U& r2, const K&, double s2, double) {
    using std::exp, std::sqrt;
    return s2 * (-1.5 * exp(-sqrt(3.0 * r2)));
  }
};

// a = sqrt(5 r2);  f = (1 + a + a^2/3) exp(-a);  s2 df/dr2 = -(5/6) s2 (1 + a) exp(-a)
struct Matern52 : FamilyTraits<KernelFamily::matern52, KernelInput::squared_distance, true> {
  static constexpr const char* name = "matern52";
  template <class U> static auto f(const U& r2, double) {
    using std::exp, std::sqrt;
    const auto a = sqrt(5.0 * r2);
    return (1.0 + a + (5.0 / 3.0) * r2) * exp(-a);
  }
  template <class U, class K> static auto s2_df_du(const U& r2, const K&, double s2, double) {
    using std::exp, std::sqrt;
    const auto a = sqrt(5.0 * r2);
    return s2 * ((-5.0 / 6.0) * (1.0 + a) * exp(-a));
  }
};

// c = alpha, v = r2 / (2 alpha);  f = (1 + v)^(-alpha);  s2 df/dr2 = -(1/2) s2 (1 + v)^(-alpha-1);
// s2 df/dlog alpha = s2 alpha f (v / (1 + v) - log(1 + v))
struct RationalQuadratic : FamilyTraits<KernelFamily::rational_quadratic, KernelInput::squared_distance, true> {
  static constexpr const char* name = "rq";
  static constexpr const char* own_parameter = "alpha";
  static constexpr ParameterBounds own_bounds{1e-3, 1e3};
  template <class U> static auto f(const U& r2, double alpha) {
    using std::exp, std::log1p;
    return exp(-alpha * log1p(r2 * (0.5 / alpha)));
  }
  template <class U, class K> static auto s2_df_du(const U& r2, const K&, double s2, double alpha) {
    using std::exp, std::log1p;
    return s2 * (-0.5 * exp(-(alpha + 1.0) * log1p(r2 * (0.5 / alpha))));
  }
  template <class U, class K> static auto s2_df_dlog_c(const U& r2, const K&, double s2, double alpha) {
    using std::exp, std::log1p;
    const auto v = r2 * (0.5 / alpha);
    return s2 * (alpha * exp(-alpha * log1p(v)) * (v / (1.0 + v) - log1p(v)));
  }
};

// c = offset;  f = x . x' + offset;  s2 df/du = s2;  s2 df/dlog offset = s2 offset
struct Linear : FamilyTraits<KernelFamily::linear, KernelInput::inner_product, false> {
  static constexpr const char* name = "linear";
  static constexpr const char* own_parameter = "offset";
  static constexpr ParameterBounds own_bounds{1e-5, 1e5};
  template <class U> static auto f(const U& u, double offset) { return u + offset; }
  template <class U, class K> static double s2_df_du(const U&, const K&, double s2, double) { return s2; }
  template <class U, class K> static double s2_df_dlog_c(const U&, const K&, double s2, double offset) {
    return s2 * offset;
  }
};

using Families = std::tuple<SquaredExponential, Matern12, Matern32, Matern52, RationalQuadratic, Linear>;

// Calls fn(Family{}) for the family with this id.
template <class Fn>
void visit_family(KernelFamily id, Fn&& fn) {
  std::apply([&](auto... family) { (void)((family.id == id ? (fn(family), true) : false) || ...); }, Families{});
}

// Calls fn(Family{}) for every family, in table order.
template <class Fn>
void for_each_family(Fn&& fn) {
  std::apply([&](auto... family) { (fn(family), ...); }, Families{});
}

template <class Family>
constexpr bool is_stationary = Family::input == KernelInput::squared_distance;
template <class Family>
constexpr bool has_own_parameter = Family::own_parameter != nullptr;

// The input u of a family at x = x': 0 for distances, |x|^2 for inner products.
template <class Family, class Rows>
auto diagonal_input(const Rows& x) {
  if constexpr (is_stationary<Family>) {
    return Eigen::ArrayXd::Zero(x.rows());
  } else {
    return x.rowwise().squaredNorm().array();
  }
}

// sum(q o d) for a family derivative d: an array, or a constant (then factored out of the sum,
// which is cheaper).
template <class Q, class D>
double weighted_sum(const Q& q, const D& d) {
  if constexpr (std::is_arithmetic_v<D>) {
    return d * q.sum();
  } else {
    return (q * d).sum();
  }
}

// A term's decoded natural parameters.
struct TermScalars {
  double signal_variance = 1.0;  // s2
  double own = 0.0;              // c (alpha, offset), 0 when the family has none
};

inline TermScalars decode_scalars(const KernelTerm& t, const double* log_parameters) {
  TermScalars s;
  s.signal_variance = std::exp(log_parameters[t.first_parameter]);
  if (t.has_own_parameter()) s.own = std::exp(log_parameters[t.own_parameter()]);
  return s;
}

// l_k of input k.
inline double length_scale(const KernelTerm& t, const double* log_parameters, Eigen::Index k) {
  return std::exp(log_parameters[t.first_length_scale() + (t.ard ? k : 0)]);
}

// 1 / l_k. The predictor scales by it (a product in the control loop); the trainer divides by
// l_k. Both are kept so that fits and predictions stay bit for bit what they were.
inline double inverse_length_scale(const KernelTerm& t, const double* log_parameters, Eigen::Index k) {
  return std::exp(-log_parameters[t.first_length_scale() + (t.ard ? k : 0)]);
}

// 1 / l_k for every input k (d entries): what the one-row drivers (Predictor, OnlineGp) scale by.
inline Eigen::VectorXd inverse_length_scales(const KernelTerm& t, const double* log_parameters, Eigen::Index d) {
  Eigen::VectorXd out(d);
  for (Eigen::Index k = 0; k < d; ++k) out[k] = inverse_length_scale(t, log_parameters, k);
  return out;
}

// out = x with column k divided by l_k: the scaled inputs of the trainer's drivers.
template <class In>
void scale_by_length_scales(const KernelTerm& t, const double* log_parameters, const In& x, Eigen::MatrixXd& out) {
  out.resize(x.rows(), x.cols());
  for (Eigen::Index k = 0; k < x.cols(); ++k) out.col(k) = x.col(k) / length_scale(t, log_parameters, k);
}

}  // namespace gpcomp::runtime::detail
