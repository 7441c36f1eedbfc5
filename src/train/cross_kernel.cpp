#include "gpcomp/train/cross_kernel.hpp"

#include <cmath>

#include "gpcomp/runtime/detail/kernel_families.hpp"
#include "gpcomp/runtime/detail/kernel_tree.hpp"

namespace gpcomp::train {
using runtime::Kernel;
using runtime::KernelTerm;

namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

// r2 = |a/l|^2 + |b/l|^2 - 2 (a/l).(b/l) from one matrix product: the O(rows(A) rows(B) d) part
// runs at BLAS speed. The expansion loses the digits of r2 that |a|^2 + |b|^2 carry beyond it,
// which matters for near pairs (sqrt(r2) has an infinite slope at 0: Matern 1/2 would see
// sqrt(eps) of noise at coincident points), so pairs with r2 below 1e-4 (|a|^2 + |b|^2) are
// recomputed from direct differences: exact zeros, relative error below 1e-11 elsewhere.
void squared_distances(const MatrixXd& as, const MatrixXd& bs, MatrixXd& r2) {
  constexpr double kNear = 1e-4;
  const VectorXd a_norms = as.rowwise().squaredNorm();
  const VectorXd b_norms = bs.rowwise().squaredNorm();
  const Eigen::ArrayXd a_near = kNear * a_norms.array();
  r2.noalias() = -2.0 * as * bs.transpose();
  if (r2.size() == 0) return;
  r2.colwise() += a_norms;
  for (Index j = 0; j < r2.cols(); ++j) {
    auto column = r2.col(j).array();
    column += b_norms[j];
    // One vectorised test per column; near pairs are rare.
    if ((column - a_near).minCoeff() >= kNear * b_norms[j]) continue;
    for (Index i = 0; i < r2.rows(); ++i) {
      if (column[i] < a_near[i] + kNear * b_norms[j]) column[i] = (as.row(i) - bs.row(j)).squaredNorm();
    }
  }
}

}  // namespace

const MatrixXd& compute_cross_kernel(const Kernel& kernel, const Eigen::Ref<const VectorXd>& log_parameters,
                                     const Eigen::Ref<const MatrixXd>& a, const Eigen::Ref<const MatrixXd>& b,
                                     CrossKernelWorkspace& ws) {
  const double* theta = log_parameters.data();
  const std::size_t terms = kernel.terms().size();
  ws.node_values.resize(kernel.nodes().size());
  ws.term_inputs.resize(terms);
  ws.scaled_a.resize(terms);
  ws.scaled_b.resize(terms);
  const auto node = [&](int i) -> MatrixXd& { return ws.node_values[static_cast<std::size_t>(i)]; };
  const auto term = [&](int ti, MatrixXd& value) {
    const KernelTerm& t = kernel.terms()[static_cast<std::size_t>(ti)];
    const gpcomp::runtime::detail::TermScalars s = gpcomp::runtime::detail::decode_scalars(t, theta);
    MatrixXd& u = ws.term_inputs[static_cast<std::size_t>(ti)];
    gpcomp::runtime::detail::visit_family(t.family, [&](auto f) {
      if constexpr (gpcomp::runtime::detail::is_stationary<decltype(f)>) {
        MatrixXd& as = ws.scaled_a[static_cast<std::size_t>(ti)];
        MatrixXd& bs = ws.scaled_b[static_cast<std::size_t>(ti)];
        gpcomp::runtime::detail::scale_by_length_scales(t, theta, a, as);
        gpcomp::runtime::detail::scale_by_length_scales(t, theta, b, bs);
        squared_distances(as, bs, u);
      } else {
        u.noalias() = a * b.transpose();
      }
      value.resize(u.rows(), u.cols());
      value.array() = s.signal_variance * f.f(u.array(), s.own);
    });
  };
  if (kernel.is_zero()) ws.node_values[0].resize(a.rows(), b.rows());
  gpcomp::runtime::detail::evaluate_tree(kernel, gpcomp::runtime::detail::reachable_nodes(kernel), node, term);
  return ws.node_values[static_cast<std::size_t>(kernel.root())];
}

void cross_kernel_gradient(const Kernel& kernel, const Eigen::Ref<const VectorXd>& log_parameters,
                           const Eigen::Ref<const MatrixXd>& a, const Eigen::Ref<const MatrixXd>& b,
                           const MatrixXd& w, CrossKernelWorkspace& ws, Eigen::Ref<VectorXd> gradient,
                           MatrixXd* input_gradient) {
  const double* theta = log_parameters.data();
  const Index d = a.cols();
  for (std::size_t ti = 0; ti < kernel.terms().size(); ++ti) {
    const KernelTerm& t = kernel.terms()[ti];
    const int term = static_cast<int>(ti);
    const MatrixXd& q = gpcomp::runtime::detail::product_rule_weights(kernel, term, w, ws.node_values, ws.weights);
    const MatrixXd& value = ws.node_values[static_cast<std::size_t>(gpcomp::runtime::detail::term_node(kernel, term))];
    const gpcomp::runtime::detail::TermScalars s = gpcomp::runtime::detail::decode_scalars(t, theta);
    const auto u = ws.term_inputs[ti].array();
    gradient[t.first_parameter] += (q.array() * value.array()).sum();  // d(s2 f)/dlog s2 = value
    gpcomp::runtime::detail::visit_family(t.family, [&](auto f) {
      using F = decltype(f);
      if constexpr (gpcomp::runtime::detail::has_own_parameter<F>) {
        gradient[t.own_parameter()] += gpcomp::runtime::detail::weighted_sum(q.array(), F::s2_df_dlog_c(u, value.array(), s.signal_variance, s.own));
      }
      const auto du = F::s2_df_du(u, value.array(), s.signal_variance, s.own);  // s2 df/du
      if constexpr (!gpcomp::runtime::detail::is_stationary<F>) {
        // du/da_i = b_j.
        if (input_gradient != nullptr) {
          if constexpr (std::is_arithmetic_v<std::decay_t<decltype(du)>>) {
            input_gradient->noalias() += du * q * b;
          } else {
            ws.derivative = q.array() * du;
            input_gradient->noalias() += ws.derivative * b;
          }
        }
      } else {
        ws.derivative = q.array() * du;  // D = W o s2 df/dr2
        const MatrixXd& dm = ws.derivative;
        const MatrixXd& as = ws.scaled_a[ti];
        const MatrixXd& bs = ws.scaled_b[ti];
        ws.product.noalias() = dm * bs;  // D (B / l)
        const VectorXd row_sums = dm.rowwise().sum();
        const VectorXd col_sums = dm.colwise().sum().transpose();
        // dr2/dlog l_k = -2 (as_ik - bs_jk)^2, summed against D through sums and one product.
        for (Index k = 0; k < d; ++k) {
          const double sum = row_sums.dot(as.col(k).cwiseAbs2()) + col_sums.dot(bs.col(k).cwiseAbs2()) -
                             2.0 * as.col(k).dot(ws.product.col(k));
          gradient[t.first_length_scale() + (t.ard ? k : 0)] += -2.0 * sum;
        }
        if (input_gradient != nullptr) {
          // dr2/da_ik = 2 (as_ik - bs_jk) / l_k.
          for (Index k = 0; k < d; ++k) {
            input_gradient->col(k) += (2.0 / gpcomp::runtime::detail::length_scale(t, theta, k)) *
                                      (row_sums.cwiseProduct(as.col(k)) - ws.product.col(k));
          }
        }
      }
    });
  }
}

namespace {

// Node values of the diagonal k(x_i, x_i), as N x 1 matrices; inputs u per term.
void diagonal_nodes(const Kernel& kernel, const double* theta, const Eigen::Ref<const MatrixXd>& x,
                    std::vector<MatrixXd>& values, std::vector<MatrixXd>& inputs) {
  values.assign(kernel.nodes().size(), MatrixXd());
  inputs.assign(kernel.terms().size(), MatrixXd());
  if (kernel.is_zero()) values[0].resize(x.rows(), 1);
  const auto node = [&](int i) -> MatrixXd& { return values[static_cast<std::size_t>(i)]; };
  const auto term = [&](int ti, MatrixXd& value) {
    const KernelTerm& t = kernel.terms()[static_cast<std::size_t>(ti)];
    const gpcomp::runtime::detail::TermScalars s = gpcomp::runtime::detail::decode_scalars(t, theta);
    gpcomp::runtime::detail::visit_family(t.family, [&](auto f) {
      MatrixXd& u = inputs[static_cast<std::size_t>(ti)];
      u = gpcomp::runtime::detail::diagonal_input<decltype(f)>(x).matrix();
      value = (s.signal_variance * f.f(u.array(), s.own)).matrix();
    });
  };
  gpcomp::runtime::detail::evaluate_tree(kernel, gpcomp::runtime::detail::reachable_nodes(kernel), node, term);
}

}  // namespace

void kernel_diagonal(const Kernel& kernel, const Eigen::Ref<const VectorXd>& log_parameters,
                     const Eigen::Ref<const MatrixXd>& x, VectorXd& diagonal) {
  std::vector<MatrixXd> values, inputs;
  diagonal_nodes(kernel, log_parameters.data(), x, values, inputs);
  diagonal = values[static_cast<std::size_t>(kernel.root())].col(0);
}

void kernel_diagonal_gradient(const Kernel& kernel, const Eigen::Ref<const VectorXd>& log_parameters,
                              const Eigen::Ref<const MatrixXd>& x, const VectorXd& weights,
                              Eigen::Ref<VectorXd> gradient) {
  const double* theta = log_parameters.data();
  std::vector<MatrixXd> values, inputs;
  diagonal_nodes(kernel, theta, x, values, inputs);
  const MatrixXd w = weights;
  MatrixXd scratch;
  for (std::size_t ti = 0; ti < kernel.terms().size(); ++ti) {
    const KernelTerm& t = kernel.terms()[ti];
    const int term = static_cast<int>(ti);
    const MatrixXd& q = gpcomp::runtime::detail::product_rule_weights(kernel, term, w, values, scratch);
    const MatrixXd& value = values[static_cast<std::size_t>(gpcomp::runtime::detail::term_node(kernel, term))];
    gradient[t.first_parameter] += (q.array() * value.array()).sum();
    // At x = x' the length scales have no effect (r2 = 0 whatever they are); own parameters may.
    gpcomp::runtime::detail::visit_family(t.family, [&](auto f) {
      using F = decltype(f);
      if constexpr (gpcomp::runtime::detail::has_own_parameter<F>) {
        const gpcomp::runtime::detail::TermScalars s = gpcomp::runtime::detail::decode_scalars(t, theta);
        gradient[t.own_parameter()] +=
            gpcomp::runtime::detail::weighted_sum(q.array(), F::s2_df_dlog_c(inputs[ti].array(), value.array(), s.signal_variance, s.own));
      }
    });
  }
}

}  // namespace gpcomp::train
