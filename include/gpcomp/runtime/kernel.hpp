// Covariance functions (kernels), parsed from a spec string such as "matern52_ard + linear".
//
// A Kernel is an immutable expression tree of base terms joined by '+' and '*'. Every base term
// carries its own signal variance s2 (the kernel is scaled by it):
//   se          k = s2 exp(-r2/2)                          r2 = sum_k (x_k - x'_k)^2 / l_k^2
//   matern12    k = s2 exp(-r)                             r = sqrt(r2) (the exponential kernel)
//   matern32    k = s2 (1 + a) exp(-a)                     a = sqrt(3 r2)
//   matern52    k = s2 (1 + a + a^2/3) exp(-a)             a = sqrt(5 r2)
//   rq          k = s2 (1 + r2 / (2 alpha))^(-alpha)
//   linear      k = s2 (x . x' + offset)
//   none        k = 0: no random part, only a whole spec (with explicit basis functions, the model
//               is then Bayesian linear regression on the basis; a node of kind zero, no terms)
// The stationary terms come isotropic (one length scale l shared by all inputs) or with an "_ard"
// suffix (one length scale per input). Spec grammar (white space is ignored):
//   spec    := 'none' | sum
//   sum     := product { '+' product }
//   product := factor { '*' factor }
//   factor  := name | '(' sum ')'
//   name    := se | se_ard | matern12 | matern12_ard | matern32 | matern32_ard | matern52 |
//              matern52_ard | rq | rq_ard | linear
//
// Hyperparameters are handled as natural logarithms, in a fixed order: term by term in spec order,
// each term's signal_variance first, then length_scale (or length_scale[0..d-1]), then its own
// parameter: alpha (rq) or offset (linear). With more than one term, names are prefixed by the
// term's name ("se_ard.signal_variance"; a name used twice becomes "se_ard#1.", "se_ard#2."). The
// noise variance belongs to the GP, not the kernel (see gp_parameter_names).
//
// Each family's formulas (value and derivatives) are written once, in the runtime's private
// kernel engine, and serve every driver: the runtime predictor (one row), the trainer's square
// and rectangular kernel matrices, and the diagonal.
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace gpcomp::runtime {

enum class KernelFamily { squared_exponential, matern12, matern32, matern52, rational_quadratic, linear };

// One base kernel of the expression.
struct KernelTerm {
  KernelFamily family = KernelFamily::squared_exponential;
  bool ard = false;          // one length scale per input dimension
  int first_parameter = 0;   // index of this term's log signal_variance in the parameter vector
  int length_scale_count = 0;  // d for ARD terms, 1 for isotropic, 0 for linear
  bool stationary() const;         // a function of x - x' (has length scales)
  bool has_own_parameter() const;  // rq alpha, linear offset
  // Index of the first log length scale, and of the own parameter.
  int first_length_scale() const { return first_parameter + 1; }
  int own_parameter() const { return first_parameter + 1 + length_scale_count; }
  int parameter_count() const;
};

// A node of the expression tree: a base term, or a sum or product of child nodes.
struct KernelNode {
  enum class Kind { term, sum, product, zero };  // zero: the kernel "none"
  Kind kind = Kind::term;
  int term = -1;              // index into Kernel::terms() when kind == term
  std::vector<int> children;  // indices into Kernel::nodes() for sum and product
};

// Box bounds of one hyperparameter in natural units (not logs).
struct ParameterBounds {
  double lower = 0.0;
  double upper = 0.0;
};

class Kernel {
 public:
  Kernel() = default;

  // Parses a spec for inputs of dimension input_dim. Throws gpcomp::Error (bad_kernel_spec) that
  // names the offending token and its position.
  static Kernel parse(std::string_view spec, int input_dim);

  const std::string& spec() const { return spec_; }  // canonical form, e.g. "se_ard + linear"
  int input_dim() const { return input_dim_; }
  int parameter_count() const { return parameter_count_; }
  const std::vector<std::string>& parameter_names() const { return parameter_names_; }
  // Sensible default bounds, assuming standardised inputs and outputs.
  std::vector<ParameterBounds> default_bounds() const;

  const std::vector<KernelTerm>& terms() const { return terms_; }
  const std::vector<KernelNode>& nodes() const { return nodes_; }
  bool is_zero() const { return nodes_.size() == 1 && nodes_[0].kind == KernelNode::Kind::zero; }  // "none"
  int root() const { return root_; }

  // k(x, x') for one pair; x and x' have input_dim() entries. The plain reference the fast
  // drivers are tested against. Allocates (a value and a flag per node).
  double evaluate(const double* log_parameters, const double* x, const double* x_prime) const;

 private:
  std::string spec_;
  int input_dim_ = 0;
  int parameter_count_ = 0;
  std::vector<std::string> parameter_names_;
  std::vector<KernelTerm> terms_;
  std::vector<KernelNode> nodes_;
  int root_ = -1;

  friend class KernelParser;
};

// The names of a GP's hyperparameters: the kernel's, then "noise_variance".
std::vector<std::string> gp_parameter_names(const Kernel& kernel);
// Default bounds of a GP's hyperparameters (kernel's, then the noise variance).
std::vector<ParameterBounds> gp_default_bounds(const Kernel& kernel);

const char* kernel_family_name(KernelFamily family, bool ard);

}  // namespace gpcomp::runtime

#ifndef GPCOMP_NO_DEPRECATED_NAMES
// The names before the move to gpcomp::runtime, kept so that consumers do not break.
namespace gpcomp {
using runtime::KernelFamily;
using runtime::KernelTerm;
using runtime::KernelNode;
using runtime::ParameterBounds;
using runtime::Kernel;
using runtime::gp_parameter_names;
using runtime::gp_default_bounds;
using runtime::kernel_family_name;
}  // namespace gpcomp
#endif
