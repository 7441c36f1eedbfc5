#include "gpcomp/train/kernel_matrix.hpp"

#include <cmath>

#include "detail/parallel.hpp"
#include "gpcomp/runtime/detail/kernel_families.hpp"
#include "gpcomp/runtime/detail/kernel_tree.hpp"
#include "gpcomp/runtime/detail/panel_distances.hpp"

namespace gpcomp::train {
using runtime::Kernel;
using runtime::KernelNode;
using runtime::KernelTerm;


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

// Symmetric sum of a lower-triangle column segment: each off-diagonal pair counts twice, the
// diagonal (first entry) once.
template <class Column>
double symmetric_column_sum(const Column& column) {
  return 2.0 * column.sum() - column(0);
}

// Before the column pass: scaled inputs packed in panels for distance terms, the Gram matrix
// Z Z^T (lower triangle) in the term's node for inner-product terms.
void prepare_term(const KernelTerm& t, const double* theta, const Eigen::Ref<const MatrixXd>& z,
                  KernelMatrixWorkspace& ws, int term_index, MatrixXd& value) {
  gpcomp::runtime::detail::visit_family(t.family, [&](auto f) {
    if constexpr (gpcomp::runtime::detail::is_stationary<decltype(f)>) {
      gpcomp::runtime::detail::scale_by_length_scales(t, theta, z, ws.scaled_inputs);
      ws.term_panels[static_cast<std::size_t>(term_index)] = gpcomp::runtime::detail::pack_panels(ws.scaled_inputs);
    } else {
      value.triangularView<Eigen::Lower>().setZero();
      value.selfadjointView<Eigen::Lower>().rankUpdate(z);
    }
    if constexpr (f.derivative_needs_input) ensure_square(ws.term_inputs[static_cast<std::size_t>(term_index)], z.rows());
  });
}

// Column j (rows j..n-1) of one term: s2 f(u) into out, u kept when the derivative needs it.
// s: the term's decoded scalars (once per term, not per column); r2: scratch of padded length.
template <class Out>
void term_column(const KernelTerm& t, const gpcomp::runtime::detail::TermScalars& s, KernelMatrixWorkspace& ws,
                 int term_index, Index j, Index d, Eigen::ArrayXd& r2, Eigen::ArrayXd& point, Out&& out) {
  const Index len = out.size();
  MatrixXd& stored = ws.term_inputs[static_cast<std::size_t>(term_index)];
  gpcomp::runtime::detail::visit_family(t.family, [&](auto f) {
    if constexpr (gpcomp::runtime::detail::is_stationary<decltype(f)>) {
      const MatrixXd& panels = ws.term_panels[static_cast<std::size_t>(term_index)];
      const Index first = j / gpcomp::runtime::detail::kPanelRows;
      for (Index k = 0; k < d; ++k) point[k] = panels(k * gpcomp::runtime::detail::kPanelRows + j % gpcomp::runtime::detail::kPanelRows, first);
      gpcomp::runtime::detail::panel_squared_distances(panels, first, point.data(), d, r2.data());
      const auto u = r2.segment(j - first * gpcomp::runtime::detail::kPanelRows, len);
      if constexpr (f.derivative_needs_input) stored.col(j).segment(j, len) = u.matrix();
      out.array() = s.signal_variance * f.f(u, s.own);
    } else {
      if constexpr (f.derivative_needs_input) stored.col(j).segment(j, len) = out;
      out.array() = s.signal_variance * f.f(out.array(), s.own);
    }
  });
}

// Adds G_p for one term's parameters into g; q = W o dK/dK_term (lower triangle).
void term_gradient(const KernelTerm& t, const double* theta, const Eigen::Ref<const MatrixXd>& z, const MatrixXd& q,
                   const MatrixXd& value, KernelMatrixWorkspace& ws, int term_index, Eigen::VectorXd& g) {
  const Index n = z.rows();
  const int count = t.parameter_count();
  const gpcomp::runtime::detail::TermScalars s = gpcomp::runtime::detail::decode_scalars(t, theta);
  if (t.stationary()) gpcomp::runtime::detail::scale_by_length_scales(t, theta, z, ws.scaled_inputs);
  const MatrixXd& zs = ws.scaled_inputs;
  std::vector<Eigen::VectorXd> partial(kColumnChunks, Eigen::VectorXd::Zero(count));
  gpcomp::runtime::detail::visit_family(t.family, [&](auto f) {
    using F = decltype(f);
    // The stored inputs u when the derivatives read them; else the values stand in (unread).
    const MatrixXd& u = F::derivative_needs_input ? ws.term_inputs[static_cast<std::size_t>(term_index)] : value;
    for_lower_columns(n, ws.threads, [&](Index begin, Index end, int chunk) {
      Eigen::VectorXd& acc = partial[static_cast<std::size_t>(chunk)];
      ArrayXd p(n);  // q o s2 df/du on the column segment
      for (Index j = begin; j < end; ++j) {
        const Index len = n - j;
        const auto qj = q.col(j).segment(j, len).array();
        const auto vj = value.col(j).segment(j, len).array();
        const auto uj = u.col(j).segment(j, len).array();
        acc[0] += symmetric_column_sum((qj * vj).eval());  // d(s2 f)/dlog s2 is the value itself
        if constexpr (gpcomp::runtime::detail::has_own_parameter<F>) {
          const auto d = F::s2_df_dlog_c(uj, vj, s.signal_variance, s.own);
          if constexpr (std::is_arithmetic_v<std::decay_t<decltype(d)>>) {
            acc[count - 1] += d * symmetric_column_sum(qj.eval());  // summed in aligned storage
          } else {
            acc[count - 1] += symmetric_column_sum((qj * d).eval());
          }
        }
        if constexpr (gpcomp::runtime::detail::is_stationary<F>) {
          auto pj = p.head(len);
          pj = qj * F::s2_df_du(uj, vj, s.signal_variance, s.own);
          // dr2/dlog l_k = -2 (zs_ik - zs_jk)^2; the diagonal difference is zero.
          for (Index k = 0; k < zs.cols(); ++k) {
            const double sum = (pj * (zs.col(k).segment(j, len).array() - zs(j, k)).square()).sum();
            acc[1 + (t.ard ? k : 0)] += -4.0 * sum;
          }
        }
      }
    });
  });
  for (const auto& part : partial) g.segment(t.first_parameter, count) += part;
}

}  // namespace

void compute_kernel_matrix(const Kernel& kernel, const Eigen::Ref<const Eigen::VectorXd>& log_parameters,
                           const Eigen::Ref<const MatrixXd>& inputs, KernelMatrixWorkspace& ws) {
  const Index n = inputs.rows(), d = inputs.cols();
  const double* theta = log_parameters.data();
  const auto& nodes = kernel.nodes();
  ws.node_values.resize(nodes.size());
  ws.term_inputs.resize(kernel.terms().size());
  ws.term_panels.resize(kernel.terms().size());
  const std::vector<bool> used = gpcomp::runtime::detail::reachable_nodes(kernel);
  std::vector<gpcomp::runtime::detail::TermScalars> scalars;
  for (const KernelTerm& t : kernel.terms()) scalars.push_back(gpcomp::runtime::detail::decode_scalars(t, theta));
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    if (!used[i]) continue;
    ensure_square(ws.node_values[i], n);
    if (nodes[i].kind == KernelNode::Kind::term) {
      prepare_term(kernel.terms()[static_cast<std::size_t>(nodes[i].term)], theta, inputs, ws, nodes[i].term,
                   ws.node_values[i]);
    }
  }
  // One column at a time through the whole tree: the column's numbers stay in cache.
  for_lower_columns(n, ws.threads, [&](Index begin, Index end, int) {
    ArrayXd r2(gpcomp::runtime::detail::padded_rows(n)), point(d);
    for (Index j = begin; j < end; ++j) {
      const auto node = [&](int i) { return ws.node_values[static_cast<std::size_t>(i)].col(j).segment(j, n - j); };
      const auto term = [&](int t, auto&& out) {
        const auto index = static_cast<std::size_t>(t);
        term_column(kernel.terms()[index], scalars[index], ws, t, j, d, r2, point, out);
      };
      gpcomp::runtime::detail::evaluate_tree(kernel, used, node, term);
    }
  });
}

const MatrixXd& kernel_matrix(const Kernel& kernel, const KernelMatrixWorkspace& ws) {
  return ws.node_values[kernel.root()];
}

Eigen::VectorXd kernel_gradient_contraction(const Kernel& kernel,
                                            const Eigen::Ref<const Eigen::VectorXd>& log_parameters,
                                            const Eigen::Ref<const MatrixXd>& inputs,
                                            const MatrixXd& weights_lower,
                                            KernelMatrixWorkspace& ws) {
  Eigen::VectorXd g = Eigen::VectorXd::Zero(kernel.parameter_count());
  for (std::size_t t = 0; t < kernel.terms().size(); ++t) {
    const int term = static_cast<int>(t);
    const MatrixXd& q = gpcomp::runtime::detail::product_rule_weights(kernel, term, weights_lower, ws.node_values, ws.weights);
    term_gradient(kernel.terms()[t], log_parameters.data(), inputs, q,
                  ws.node_values[static_cast<std::size_t>(gpcomp::runtime::detail::term_node(kernel, term))], ws, term, g);
  }
  return g;
}

int kernel_matrix_count(const Kernel& kernel) {
  int count = static_cast<int>(kernel.nodes().size());
  for (const KernelTerm& t : kernel.terms()) {
    gpcomp::runtime::detail::visit_family(t.family, [&](auto f) { count += f.derivative_needs_input ? 1 : 0; });
  }
  return count;
}

double symmetric_sum(const MatrixXd& lower) {
  const Index n = lower.rows();
  double total = 0.0;
  for (Index j = 0; j < n; ++j) {
    total += 2.0 * lower.col(j).segment(j, n - j).sum() - lower(j, j);
  }
  return total;
}

}  // namespace gpcomp::train
