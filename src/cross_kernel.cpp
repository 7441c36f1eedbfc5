#include "gpcomp/cross_kernel.hpp"

#include <cmath>

#include "gpcomp/runtime/kernel_profiles.hpp"
#include "kernel_tree.hpp"

namespace gpcomp {
namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

double extra_value(const KernelTerm& t, const Eigen::Ref<const VectorXd>& theta) {
  return (t.family == KernelFamily::linear || t.family == KernelFamily::rational_quadratic)
             ? std::exp(theta[t.extra_parameter()])
             : 0.0;
}

double length_scale(const KernelTerm& t, const Eigen::Ref<const VectorXd>& theta, Index k) {
  return std::exp(theta[t.first_length_scale() + (t.ard ? k : 0)]);
}

void scale_columns(const KernelTerm& t, const Eigen::Ref<const VectorXd>& theta, const Eigen::Ref<const MatrixXd>& x,
                   MatrixXd& out) {
  out.resize(x.rows(), x.cols());
  for (Index k = 0; k < x.cols(); ++k) out.col(k) = x.col(k) / length_scale(t, theta, k);
}

// s2 f(r2) for a stationary term, elementwise.
void apply_profile(const KernelTerm& t, double s2, double extra, const MatrixXd& r2, MatrixXd& value) {
  namespace p = profiles;
  value.resize(r2.rows(), r2.cols());
  const auto r = r2.array();
  switch (t.family) {
    case KernelFamily::squared_exponential: value.array() = s2 * p::SquaredExponential::f(r); break;
    case KernelFamily::matern32: value.array() = s2 * p::Matern32::f(r); break;
    case KernelFamily::matern52: value.array() = s2 * p::Matern52::f(r); break;
    case KernelFamily::rational_quadratic: value.array() = s2 * p::RationalQuadratic::f(r, extra); break;
    case KernelFamily::linear: break;
  }
}

// out = W o s2 df/dr2, elementwise.
void profile_derivative(const KernelTerm& t, double s2, double extra, const MatrixXd& r2, const MatrixXd& w,
                        MatrixXd& out) {
  namespace p = profiles;
  out.resize(r2.rows(), r2.cols());
  const auto r = r2.array();
  switch (t.family) {
    case KernelFamily::squared_exponential: out.array() = w.array() * (s2 * p::SquaredExponential::df_dr2(r)); break;
    case KernelFamily::matern32: out.array() = w.array() * (s2 * p::Matern32::df_dr2(r)); break;
    case KernelFamily::matern52: out.array() = w.array() * (s2 * p::Matern52::df_dr2(r)); break;
    case KernelFamily::rational_quadratic:
      out.array() = w.array() * (s2 * p::RationalQuadratic::df_dr2(r, extra));
      break;
    case KernelFamily::linear: break;
  }
}

// Combines the children of sum and product nodes; children come before their parents.
void combine_nodes(const Kernel& kernel, const std::vector<bool>& used, std::vector<MatrixXd>& values) {
  const auto& nodes = kernel.nodes();
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    const KernelNode& node = nodes[i];
    if (!used[i] || node.kind == KernelNode::Kind::term) continue;
    values[i] = values[node.children[0]];
    for (std::size_t c = 1; c < node.children.size(); ++c) {
      if (node.kind == KernelNode::Kind::sum) {
        values[i] += values[node.children[c]];
      } else {
        values[i].array() *= values[node.children[c]].array();
      }
    }
  }
}

// W o (product of the term's siblings along its path): dK/dK_term by the product rule.
const MatrixXd& term_weights(const Kernel& kernel, int term, const MatrixXd& w, const std::vector<MatrixXd>& values,
                             MatrixXd& scratch) {
  const std::vector<int> siblings = detail::product_siblings(kernel, term);
  if (siblings.empty()) return w;
  scratch = w;
  for (int c : siblings) scratch.array() *= values[c].array();
  return scratch;
}

}  // namespace

const MatrixXd& compute_cross_kernel(const Kernel& kernel, const Eigen::Ref<const VectorXd>& theta,
                                     const Eigen::Ref<const MatrixXd>& a, const Eigen::Ref<const MatrixXd>& b,
                                     CrossKernelWorkspace& ws) {
  const auto& nodes = kernel.nodes();
  ws.node_values.resize(nodes.size());
  ws.term_r2.resize(kernel.terms().size());
  ws.scaled_a.resize(kernel.terms().size());
  ws.scaled_b.resize(kernel.terms().size());
  const std::vector<bool> used = detail::reachable_nodes(kernel);
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    if (!used[i] || nodes[i].kind != KernelNode::Kind::term) continue;
    const int ti = nodes[i].term;
    const KernelTerm& t = kernel.terms()[ti];
    const double s2 = std::exp(theta[t.first_parameter]);
    const double extra = extra_value(t, theta);
    MatrixXd& value = ws.node_values[i];
    if (t.family == KernelFamily::linear) {
      value.noalias() = a * b.transpose();
      value.array() = s2 * (value.array() + extra);
      continue;
    }
    MatrixXd& as = ws.scaled_a[ti];
    MatrixXd& bs = ws.scaled_b[ti];
    scale_columns(t, theta, a, as);
    scale_columns(t, theta, b, bs);
    MatrixXd& r2 = ws.term_r2[ti];
    r2.noalias() = -2.0 * as * bs.transpose();
    r2.colwise() += as.rowwise().squaredNorm();
    r2.rowwise() += bs.rowwise().squaredNorm().transpose();
    r2 = r2.cwiseMax(0.0);  // rounding can make coincident points slightly negative
    apply_profile(t, s2, extra, r2, value);
  }
  combine_nodes(kernel, used, ws.node_values);
  return ws.node_values[kernel.root()];
}

void cross_kernel_gradient(const Kernel& kernel, const Eigen::Ref<const VectorXd>& theta,
                           const Eigen::Ref<const MatrixXd>& a, const Eigen::Ref<const MatrixXd>& b,
                           const MatrixXd& w, CrossKernelWorkspace& ws, Eigen::Ref<VectorXd> gradient,
                           MatrixXd* input_gradient) {
  const Index d = a.cols();
  for (std::size_t ti = 0; ti < kernel.terms().size(); ++ti) {
    const KernelTerm& t = kernel.terms()[ti];
    const int node = detail::term_node(kernel, static_cast<int>(ti));
    const MatrixXd& q = term_weights(kernel, static_cast<int>(ti), w, ws.node_values, ws.weights);
    const MatrixXd& value = ws.node_values[node];
    const double s2 = std::exp(theta[t.first_parameter]);
    const double extra = extra_value(t, theta);
    gradient[t.first_parameter] += (q.array() * value.array()).sum();  // d(s2 f)/dlog s2 = value
    if (t.family == KernelFamily::linear) {
      gradient[t.extra_parameter()] += s2 * extra * q.sum();
      if (input_gradient != nullptr) input_gradient->noalias() += s2 * q * b;
      continue;
    }
    const MatrixXd& as = ws.scaled_a[ti];
    const MatrixXd& bs = ws.scaled_b[ti];
    const MatrixXd& r2 = ws.term_r2[ti];
    if (t.family == KernelFamily::rational_quadratic) {
      gradient[t.extra_parameter()] +=
          (q.array() * (s2 * profiles::RationalQuadratic::df_dlog_alpha(r2.array(), extra))).sum();
    }
    profile_derivative(t, s2, extra, r2, q, ws.derivative);  // D = W o s2 df/dr2
    const MatrixXd& dm = ws.derivative;
    ws.product.noalias() = dm * bs;  // D (B / l)
    const VectorXd row_sums = dm.rowwise().sum();
    const VectorXd col_sums = dm.colwise().sum().transpose();
    // dr2/dlog l_k = -2 (as_ik - bs_jk)^2, summed against D through sums and one product.
    for (Index k = 0; k < d; ++k) {
      const double s = row_sums.dot(as.col(k).cwiseAbs2()) + col_sums.dot(bs.col(k).cwiseAbs2()) -
                       2.0 * as.col(k).dot(ws.product.col(k));
      gradient[t.first_length_scale() + (t.ard ? k : 0)] += -2.0 * s;
    }
    if (input_gradient != nullptr) {
      // dr2/da_ik = 2 (as_ik - bs_jk) / l_k.
      for (Index k = 0; k < d; ++k) {
        input_gradient->col(k) +=
            (2.0 / length_scale(t, theta, k)) * (row_sums.cwiseProduct(as.col(k)) - ws.product.col(k));
      }
    }
  }
}

namespace {

// Node values of the diagonal k(x_i, x_i), as N x 1 matrices.
void diagonal_nodes(const Kernel& kernel, const Eigen::Ref<const VectorXd>& theta, const Eigen::Ref<const MatrixXd>& x,
                    std::vector<MatrixXd>& values, const std::vector<bool>& used) {
  const auto& nodes = kernel.nodes();
  values.assign(nodes.size(), MatrixXd());
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    if (!used[i] || nodes[i].kind != KernelNode::Kind::term) continue;
    const KernelTerm& t = kernel.terms()[nodes[i].term];
    const double s2 = std::exp(theta[t.first_parameter]);
    if (t.family == KernelFamily::linear) {
      values[i] = s2 * (x.rowwise().squaredNorm().array() + extra_value(t, theta)).matrix();
    } else {
      values[i] = MatrixXd::Constant(x.rows(), 1, s2);  // every profile has f(0) = 1
    }
  }
  combine_nodes(kernel, used, values);
}

}  // namespace

void kernel_diagonal(const Kernel& kernel, const Eigen::Ref<const VectorXd>& theta, const Eigen::Ref<const MatrixXd>& x,
                     VectorXd& diagonal) {
  std::vector<MatrixXd> values;
  diagonal_nodes(kernel, theta, x, values, detail::reachable_nodes(kernel));
  diagonal = values[kernel.root()].col(0);
}

void kernel_diagonal_gradient(const Kernel& kernel, const Eigen::Ref<const VectorXd>& theta,
                              const Eigen::Ref<const MatrixXd>& x, const VectorXd& weights,
                              Eigen::Ref<VectorXd> gradient) {
  std::vector<MatrixXd> values;
  diagonal_nodes(kernel, theta, x, values, detail::reachable_nodes(kernel));
  const MatrixXd w = weights;
  MatrixXd scratch;
  for (std::size_t ti = 0; ti < kernel.terms().size(); ++ti) {
    const KernelTerm& t = kernel.terms()[ti];
    const MatrixXd& q = term_weights(kernel, static_cast<int>(ti), w, values, scratch);
    const MatrixXd& value = values[detail::term_node(kernel, static_cast<int>(ti))];
    gradient[t.first_parameter] += (q.array() * value.array()).sum();
    // At r2 = 0 the length scales and the rq alpha have no effect; the linear offset does.
    if (t.family == KernelFamily::linear) {
      gradient[t.extra_parameter()] += std::exp(theta[t.first_parameter]) * extra_value(t, theta) * q.sum();
    }
  }
}

}  // namespace gpcomp
