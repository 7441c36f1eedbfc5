#include "kernel_row.hpp"

#include "gpcomp/runtime/detail/kernel_families.hpp"
#include "gpcomp/runtime/detail/kernel_tree.hpp"

namespace gpcomp::runtime::detail {

KernelRow::KernelRow(const OutputModel& output, Eigen::Index input_dim, Eigen::Index rows)
    : kernel_(&output.kernel), root_(output.kernel.root()), used_nodes_(reachable_nodes(output.kernel)) {
  for (const KernelTerm& t : output.kernel.terms()) {
    Term term;
    term.family = t.family;
    const TermScalars scalars = decode_scalars(t, output.log_parameters.data());
    term.signal_variance = scalars.signal_variance;
    term.own = scalars.own;
    if (t.stationary()) term.inverse_length_scales = inverse_length_scales(t, output.log_parameters.data(), input_dim);
    terms_.push_back(std::move(term));
  }
  const auto count = static_cast<Eigen::Index>(output.kernel.nodes().size());
  nodes_ = Eigen::MatrixXd::Zero(rows, count);
  node_scalars_ = Eigen::VectorXd::Zero(count);
  r2_ = Eigen::VectorXd::Zero(rows);
}

double KernelRow::evaluate(const Eigen::Ref<const Eigen::MatrixXd>& points, Eigen::Index n, const double* z) noexcept {
  const Eigen::Index d = points.cols();
  const auto node = [&](int i) { return nodes_.col(i).head(n); };
  const auto term = [&](int index, auto&& column) {
    const Term& t = terms_[static_cast<std::size_t>(index)];
    visit_family(t.family, [&](auto f) {
      if constexpr (is_stationary<decltype(f)>) {
        auto r2 = r2_.head(n).array();
        r2.setZero();
        for (Eigen::Index k = 0; k < d; ++k) r2 += ((points.col(k).head(n).array() - z[k]) * t.inverse_length_scales[k]).square();
        column.array() = t.signal_variance * f.f(r2, t.own);
      } else {
        column.noalias() = points.topRows(n) * Eigen::Map<const Eigen::VectorXd>(z, d);
        column.array() = t.signal_variance * f.f(column.array(), t.own);
      }
    });
  };
  evaluate_tree(*kernel_, used_nodes_, node, term);
  const auto scalar_term = [&](int index, double& value) {
    const Term& t = terms_[static_cast<std::size_t>(index)];
    visit_family(t.family, [&](auto f) {
      double u = 0.0;
      if constexpr (!is_stationary<decltype(f)>) {
        for (Eigen::Index k = 0; k < d; ++k) u += z[k] * z[k];
      }
      value = t.signal_variance * f.f(u, t.own);
    });
  };
  evaluate_tree(*kernel_, used_nodes_, [&](int i) -> double& { return node_scalars_[i]; }, scalar_term);
  return node_scalars_[root_];
}

}  // namespace gpcomp::runtime::detail
