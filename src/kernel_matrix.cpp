#include "gpcomp/kernel_matrix.hpp"

#include <cmath>

#include "gpcomp/runtime/kernel_profiles.hpp"
#include "kernel_tree.hpp"
#include "parallel.hpp"

namespace gpcomp {

namespace {

using Eigen::ArrayXd;
using Eigen::Index;
using Eigen::MatrixXd;

// Fixed chunking of the column passes (see parallel.hpp): independent of the thread count.
constexpr int kColumnChunks = 48;

// Calls body(first_column, end_column, chunk) over balanced ranges of lower-triangle columns.
template <class Body>
void for_lower_columns(Index n, int threads, Body&& body) {
  const int chunks = static_cast<int>(std::min<Index>(kColumnChunks, std::max<Index>(n, 1)));
  const std::vector<long> ranges = detail::triangular_column_ranges(n, chunks);
  detail::parallel_chunks(chunks, threads, [&](int c) { body(ranges[c], ranges[c + 1], c); });
}

void ensure_square(MatrixXd& m, Index n) {
  if (m.rows() != n || m.cols() != n) m = MatrixXd::Zero(n, n);
}

bool needs_stored_r2(const KernelTerm& t) {
  return t.stationary() && t.family != KernelFamily::squared_exponential;
}

// zs = Z / l, column k divided by that input's length scale.
void scale_inputs(const KernelTerm& t, const Eigen::Ref<const Eigen::VectorXd>& theta,
                  const Eigen::Ref<const MatrixXd>& z, MatrixXd& zs) {
  zs.resize(z.rows(), z.cols());
  for (Index k = 0; k < z.cols(); ++k) {
    const double l = std::exp(theta[t.first_length_scale() + (t.ard ? k : 0)]);
    zs.col(k) = z.col(k) / l;
  }
}

// Applies the term's radial profile, s2 f(r2), to one column segment.
void apply_profile(const KernelTerm& t, const Eigen::Ref<const Eigen::VectorXd>& theta,
                   const double* r2, double* out, Index n) {
  namespace p = profiles;
  const double s2 = std::exp(theta[t.first_parameter]);
  const p::ConstArray r(r2, n);
  p::Array v(out, n);
  switch (t.family) {
    case KernelFamily::squared_exponential: v = s2 * p::SquaredExponential::f(r); break;
    case KernelFamily::matern32: v = s2 * p::Matern32::f(r); break;
    case KernelFamily::matern52: v = s2 * p::Matern52::f(r); break;
    case KernelFamily::rational_quadratic:
      v = s2 * p::RationalQuadratic::f(r, std::exp(theta[t.extra_parameter()]));
      break;
    case KernelFamily::linear: break;
  }
}

// Squared distances between rows of zs, lower triangle, one column at a time. Direct
// differences rather than |a|^2 + |b|^2 - 2 a.b: exact zeros for duplicate rows, no cancellation.
void squared_distances(const MatrixXd& zs, MatrixXd& r2, int threads) {
  const Index n = zs.rows();
  for_lower_columns(n, threads, [&](Index begin, Index end, int) {
    for (Index j = begin; j < end; ++j) {
      auto col = r2.col(j).segment(j, n - j).array();
      col.setZero();
      for (Index k = 0; k < zs.cols(); ++k) {
        col += (zs.col(k).segment(j, n - j).array() - zs(j, k)).square();
      }
    }
  });
}

void compute_term(const KernelTerm& t, const Eigen::Ref<const Eigen::VectorXd>& theta,
                  const Eigen::Ref<const MatrixXd>& z, KernelMatrixWorkspace& ws, int term_index,
                  MatrixXd& value) {
  const Index n = z.rows();
  if (t.family == KernelFamily::linear) {
    const double s2 = std::exp(theta[t.first_parameter]);
    const double offset = std::exp(theta[t.extra_parameter()]);
    value.triangularView<Eigen::Lower>().setZero();
    value.selfadjointView<Eigen::Lower>().rankUpdate(z);  // lower = Z Z^T
    for (Index j = 0; j < n; ++j) {
      auto col = value.col(j).segment(j, n - j).array();
      col = s2 * (col + offset);
    }
    return;
  }
  scale_inputs(t, theta, z, ws.scaled_inputs);
  MatrixXd* r2 = &value;  // SE needs no stored distances: compute them in place
  if (needs_stored_r2(t)) {
    ensure_square(ws.term_r2[term_index], n);
    r2 = &ws.term_r2[term_index];
  }
  squared_distances(ws.scaled_inputs, *r2, ws.threads);
  for_lower_columns(n, ws.threads, [&](Index begin, Index end, int) {
    for (Index j = begin; j < end; ++j) {
      apply_profile(t, theta, r2->col(j).data() + j, value.col(j).data() + j, n - j);
    }
  });
}

// Writes W o dK/dK_term into out, the weights of a term below product nodes: the product rule
// multiplies by the values of the term's siblings in each product on its path. Returns false when
// the term has no product ancestor (then the weights are W itself).
bool term_weights(const Kernel& kernel, int term, const MatrixXd& w, KernelMatrixWorkspace& ws) {
  bool any_product = false;
  for (int c : detail::product_siblings(kernel, term)) {
    if (!any_product) {
      ensure_square(ws.weights, w.rows());
      ws.weights.array() = w.array() * ws.node_values[c].array();
      any_product = true;
    } else {
      ws.weights.array() *= ws.node_values[c].array();
    }
  }
  return any_product;
}

// Adds G_p for one term's parameters into g.
void term_gradient(const KernelTerm& t, const Eigen::Ref<const Eigen::VectorXd>& theta,
                   const Eigen::Ref<const MatrixXd>& z, const MatrixXd& q, const MatrixXd& value,
                   KernelMatrixWorkspace& ws, int term_index, Eigen::VectorXd& g) {
  const Index n = z.rows();
  const int count = t.parameter_count();
  const double s2 = std::exp(theta[t.first_parameter]);
  const double extra = (t.family == KernelFamily::linear || t.family == KernelFamily::rational_quadratic)
                           ? std::exp(theta[t.extra_parameter()])
                           : 0.0;
  if (t.stationary()) scale_inputs(t, theta, z, ws.scaled_inputs);
  const MatrixXd& zs = ws.scaled_inputs;
  const MatrixXd* r2 = needs_stored_r2(t) ? &ws.term_r2[term_index] : nullptr;

  std::vector<Eigen::VectorXd> partial(kColumnChunks, Eigen::VectorXd::Zero(count));
  for_lower_columns(n, ws.threads, [&](Index begin, Index end, int chunk) {
    Eigen::VectorXd& acc = partial[chunk];
    ArrayXd p(n);    // Q o s2 df/dr2 on the column segment
    ArrayXd tmp(n);
    for (Index j = begin; j < end; ++j) {
      const Index len = n - j;
      const auto qj = q.col(j).segment(j, len).array();
      const auto vj = value.col(j).segment(j, len).array();
      // Symmetric sums: each off-diagonal pair counts twice, the diagonal (first entry) once.
      const auto sym = [&](const auto& column) { return 2.0 * column.sum() - column(0); };
      acc[0] += sym((qj * vj).eval());  // d/dlog s2 of s2 f is the value itself
      if (t.family == KernelFamily::linear) {
        acc[1] += s2 * extra * sym(qj.eval());
        continue;
      }
      auto pj = p.head(len);
      if (t.family == KernelFamily::squared_exponential) {
        pj = -0.5 * qj * vj;
      } else {
        const profiles::ConstArray r(r2->col(j).data() + j, len);
        switch (t.family) {
          case KernelFamily::matern32: pj = qj * (s2 * profiles::Matern32::df_dr2(r)); break;
          case KernelFamily::matern52: pj = qj * (s2 * profiles::Matern52::df_dr2(r)); break;
          case KernelFamily::rational_quadratic:
            pj = qj * (s2 * profiles::RationalQuadratic::df_dr2(r, extra));
            tmp.head(len) = qj * (s2 * profiles::RationalQuadratic::df_dlog_alpha(r, extra));
            acc[count - 1] += sym(tmp.head(len));
            break;
          default: break;
        }
      }
      // dr2/dlog l_k = -2 (zs_ik - zs_jk)^2; the diagonal difference is zero.
      for (Index k = 0; k < zs.cols(); ++k) {
        const double s = (pj * (zs.col(k).segment(j, len).array() - zs(j, k)).square()).sum();
        acc[1 + (t.ard ? k : 0)] += -4.0 * s;
      }
    }
  });
  for (const auto& part : partial) g.segment(t.first_parameter, count) += part;
}

}  // namespace

void compute_kernel_matrix(const Kernel& kernel, const Eigen::Ref<const Eigen::VectorXd>& theta,
                           const Eigen::Ref<const MatrixXd>& inputs, KernelMatrixWorkspace& ws) {
  const Index n = inputs.rows();
  const auto& nodes = kernel.nodes();
  ws.node_values.resize(nodes.size());
  ws.term_r2.resize(kernel.terms().size());
  const std::vector<bool> used = detail::reachable_nodes(kernel);
  // Children have lower indices than their parents (the parser creates them first).
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    if (!used[i]) continue;
    MatrixXd& value = ws.node_values[i];
    ensure_square(value, n);
    const KernelNode& node = nodes[i];
    if (node.kind == KernelNode::Kind::term) {
      compute_term(kernel.terms()[node.term], theta, inputs, ws, node.term, value);
      continue;
    }
    value.triangularView<Eigen::Lower>() = ws.node_values[node.children[0]];
    for (std::size_t c = 1; c < node.children.size(); ++c) {
      const MatrixXd& child = ws.node_values[node.children[c]];
      if (node.kind == KernelNode::Kind::sum) {
        value.array() += child.array();
      } else {
        value.array() *= child.array();
      }
    }
  }
}

const MatrixXd& kernel_matrix(const Kernel& kernel, const KernelMatrixWorkspace& ws) {
  return ws.node_values[kernel.root()];
}

Eigen::VectorXd kernel_gradient_contraction(const Kernel& kernel,
                                            const Eigen::Ref<const Eigen::VectorXd>& theta,
                                            const Eigen::Ref<const MatrixXd>& inputs,
                                            const MatrixXd& weights_lower,
                                            KernelMatrixWorkspace& ws) {
  Eigen::VectorXd g = Eigen::VectorXd::Zero(kernel.parameter_count());
  for (std::size_t t = 0; t < kernel.terms().size(); ++t) {
    const int term = static_cast<int>(t);
    const bool weighted = term_weights(kernel, term, weights_lower, ws);
    const MatrixXd& q = weighted ? ws.weights : weights_lower;
    term_gradient(kernel.terms()[t], theta, inputs, q, ws.node_values[detail::term_node(kernel, term)], ws,
                  term, g);
  }
  return g;
}

double symmetric_sum(const MatrixXd& lower) {
  const Index n = lower.rows();
  double total = 0.0;
  for (Index j = 0; j < n; ++j) {
    total += 2.0 * lower.col(j).segment(j, n - j).sum() - lower(j, j);
  }
  return total;
}

}  // namespace gpcomp
