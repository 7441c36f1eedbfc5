#include "gpcomp/runtime/predictor.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Eigenvalues>
#include <Eigen/QR>

#include "gpcomp/runtime/detail/kernel_families.hpp"
#include "gpcomp/runtime/detail/kernel_tree.hpp"
#include "gpcomp/runtime/detail/panel_distances.hpp"

namespace gpcomp::runtime {

const char* predict_status_message(PredictStatus status) noexcept {
  switch (status) {
    case PredictStatus::ok: return "ok";
    case PredictStatus::wrong_input_dimension: return "input has the wrong dimension";
    case PredictStatus::wrong_output_dimension: return "output buffer has the wrong size";
    case PredictStatus::non_finite_input: return "input contains NaN or Inf";
    case PredictStatus::no_variance: return "model was exported without variances";
  }
  return "unknown status";
}

namespace {

// Sparse variance, k(z, z) - |v|^2 + |Lb^-1 v|^2 with v = Lu^-1 k, in one pass over M^2/2 numbers:
// it equals k(z, z) - |T k|^2 for the upper triangular T with T^T T = Lu^-T (I - B^-1) Lu^-1.
// T comes from backward-stable steps only (no difference of two inverses, which would square
// the conditioning of K(U, U)): B = Lb Lb^T = V diag(l) V^T (well conditioned, l >= 1), so
// Q = V diag(sqrt(1 - 1/l)) has Q Q^T = I - B^-1; W^T = Lu^-T Q by a triangular solve; T is the
// R factor of a Householder QR of W. T is stored in panels of kVariancePanel rows: panel p holds
// rows p P .. p P + P - 1 from column p P on, column-major, zeros below the diagonal, so that
// T k is one small matrix-vector product per panel that reads each number once.
constexpr Eigen::Index kVariancePanel = 8;
using VariancePanel = Eigen::Matrix<double, kVariancePanel, Eigen::Dynamic>;

Eigen::VectorXd sparse_variance_panels(const OutputModel& o) {
  const Eigen::Index m = o.cholesky.rows();
  const Eigen::MatrixXd lb = o.posterior_cholesky.triangularView<Eigen::Lower>();
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(lb * lb.transpose());
  const Eigen::VectorXd scale = (1.0 - eigen.eigenvalues().array().inverse()).cwiseMax(0.0).sqrt();
  Eigen::MatrixXd wt = eigen.eigenvectors() * scale.asDiagonal();
  o.cholesky.triangularView<Eigen::Lower>().transpose().solveInPlace(wt);
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(wt.transpose());
  const Eigen::MatrixXd t = qr.matrixQR().triangularView<Eigen::Upper>();
  Eigen::Index size = 0;
  for (Eigen::Index r0 = 0; r0 < m; r0 += kVariancePanel) size += kVariancePanel * (m - r0);
  Eigen::VectorXd panels = Eigen::VectorXd::Zero(size);
  Eigen::Index at = 0;
  for (Eigen::Index r0 = 0; r0 < m; r0 += kVariancePanel) {
    const Eigen::Index len = m - r0;
    Eigen::Map<VariancePanel> panel(panels.data() + at, kVariancePanel, len);
    for (Eigen::Index i = 0; i < kVariancePanel && r0 + i < m; ++i) {
      panel.row(i).segment(i, len - i) = t.row(r0 + i).segment(r0 + i, len - i);
    }
    at += kVariancePanel * len;
  }
  return panels;
}

// |T k|^2 from the panels.
double panel_norm_squared(const Eigen::VectorXd& panels, const double* k, Eigen::Index m) noexcept {
  double total = 0.0;
  const double* at = panels.data();
  for (Eigen::Index r0 = 0; r0 < m; r0 += kVariancePanel) {
    const Eigen::Index len = m - r0;
    const Eigen::Map<const VariancePanel> panel(at, kVariancePanel, len);
    const Eigen::Matrix<double, kVariancePanel, 1> part = panel * Eigen::Map<const Eigen::VectorXd>(k + r0, len);
    total += part.squaredNorm();
    at += kVariancePanel * len;
  }
  return total;
}

}  // namespace

Predictor::Predictor(std::shared_ptr<const Model> model, VarianceKind kind)
    : model_(std::move(model)), variance_kind_(kind) {
  validate_model(*model_);
  const Eigen::Index d = model_->input_dim();
  Eigen::Index n = 1;
  std::size_t max_nodes = 1;
  for (std::size_t index = 0; index < model_->outputs.size(); ++index) {
    const OutputModel& o = model_->outputs[index];
    const Eigen::MatrixXd& basis = model_->sparse() ? o.inducing_inputs : model_->training_inputs;
    n = std::max(n, basis.rows());
    PreparedOutput prepared;
    prepared.rows = basis.rows();
    if (model_->sparse() && o.cholesky.size() != 0) prepared.variance_weights = sparse_variance_panels(o);
    const double* theta = o.log_parameters.data();
    for (const KernelTerm& t : o.kernel.terms()) {
      PreparedTerm p;
      p.family = t.family;
      const detail::TermScalars scalars = detail::decode_scalars(t, theta);
      p.signal_variance = scalars.signal_variance;
      p.own = scalars.own;
      if (t.stationary()) {
        p.inverse_length_scales = detail::inverse_length_scales(t, theta, d);
        p.inputs = detail::pack_panels(basis * p.inverse_length_scales.asDiagonal());
      } else {
        p.inputs = basis;
      }
      prepared.terms.push_back(std::move(p));
    }
    prepared.used_nodes = detail::reachable_nodes(o.kernel);
    max_nodes = std::max(max_nodes, o.kernel.nodes().size());
    prepared_.push_back(std::move(prepared));
  }
  z_.resize(d);
  scaled_z_.resize(d);
  row_input_.resize(d);
  r2_.resize(detail::padded_rows(n));
  node_buffers_.resize(n, static_cast<Eigen::Index>(max_nodes));
  node_scalars_.resize(static_cast<Eigen::Index>(max_nodes));
  solve_.resize(n);
  Eigen::Index p = 0;
  for (std::size_t o = 0; o < model_->outputs.size(); ++o) p = std::max(p, model_->basis_size(o));
  basis_evaluator_.emplace(model_->basis, &model_->rigid_body, d);
  basis_h_.resize(p);
  basis_r_.resize(p);
  basis_product_.resize(p);
  row_mean_.resize(model_->output_dim());
  row_variance_.resize(model_->output_dim());
}

void Predictor::cross_covariance(std::size_t output) noexcept {
  const PreparedOutput& prepared = prepared_[output];
  const Eigen::Index d = model_->input_dim();
  const auto node = [&](int i) { return node_buffers_.col(i).head(prepared.rows); };
  const auto term = [&](int index, auto&& out) {
    const PreparedTerm& t = prepared.terms[static_cast<std::size_t>(index)];
    detail::visit_family(t.family, [&](auto f) {
      if constexpr (detail::is_stationary<decltype(f)>) {
        scaled_z_ = z_.cwiseProduct(t.inverse_length_scales);
        detail::panel_squared_distances(t.inputs, 0, scaled_z_.data(), d, r2_.data());
        const Eigen::Map<const Eigen::ArrayXd> r2(r2_.data(), out.size());  // the padding rows are dropped
        out.array() = t.signal_variance * f.f(r2, t.own);
      } else {
        out.noalias() = t.inputs * z_;
        out.array() = t.signal_variance * f.f(out.array(), t.own);
      }
    });
  };
  detail::evaluate_tree(model_->outputs[output].kernel, prepared.used_nodes, node, term);
}

double Predictor::self_covariance(std::size_t output) noexcept {
  const PreparedOutput& prepared = prepared_[output];
  const auto term = [&](int index, double& out) {
    const PreparedTerm& t = prepared.terms[static_cast<std::size_t>(index)];
    detail::visit_family(t.family, [&](auto f) {
      double u = 0.0;  // the input at x = x': 0 for distances, z . z (in input order) for inner products
      if constexpr (!detail::is_stationary<decltype(f)>) {
        for (Eigen::Index k = 0; k < z_.size(); ++k) u += z_[k] * z_[k];
      }
      out = t.signal_variance * f.f(u, t.own);
    });
  };
  const Kernel& kernel = model_->outputs[output].kernel;
  detail::evaluate_tree(kernel, prepared.used_nodes, [&](int i) -> double& { return node_scalars_[i]; }, term);
  return node_scalars_[kernel.root()];
}

PredictStatus Predictor::check(const double* x) const noexcept {
  for (Eigen::Index k = 0; k < model_->input_dim(); ++k) {
    if (!std::isfinite(x[k])) return PredictStatus::non_finite_input;
  }
  return PredictStatus::ok;
}

// inline: so that predict_unchecked keeps it inlined, its machine code what it was before
// prior_variance shared it.
inline void Predictor::standardize(const double* x) noexcept {
  const Standardization& s = model_->input_standardization;
  z_ = (Eigen::Map<const Eigen::VectorXd>(x, model_->input_dim()) - s.mean).cwiseQuotient(s.scale);
}

void Predictor::predict_unchecked(const double* x, double* mean, double* variance) noexcept {
  standardize(x);
  const bool any_basis = basis_h_.size() > 0;
  if (any_basis) basis_evaluator_->set_input(x, z_.data());
  for (std::size_t o = 0; o < prepared_.size(); ++o) {
    const OutputModel& out = model_->outputs[o];
    cross_covariance(o);
    const Eigen::Index rows = prepared_[o].rows;
    const auto k = node_buffers_.col(out.kernel.root()).head(rows);
    const Eigen::Index p = out.basis_mean.size();
    auto h = basis_h_.head(p);
    if (p > 0) basis_evaluator_->output_basis(out.basis_joint, out.basis_columns, out.target_scale, h.data());
    mean[o] = out.target_mean + out.target_scale * (k.dot(out.alpha) + (p > 0 ? h.dot(out.basis_mean) : 0.0));
    if (variance != nullptr) {
      double explained = 0.0;
      if (model_->sparse()) {
        explained = panel_norm_squared(prepared_[o].variance_weights, k.data(), rows);
      } else {
        auto solve = solve_.head(rows);
        solve = k;
        out.cholesky.triangularView<Eigen::Lower>().solveInPlace(solve);
        explained = solve.squaredNorm();
      }
      double v = std::max(0.0, self_covariance(o) - explained);
      if (p > 0) {  // beta's uncertainty: r^T cov r, r = h - (Ky^-1 H)^T k
        auto r = basis_r_.head(p);
        auto product = basis_product_.head(p);
        r.noalias() = out.basis_solve.transpose() * k;
        r = h - r;
        product.noalias() = out.basis_covariance * r;
        v += std::max(0.0, r.dot(product));
      }
      if (variance_kind_ == VarianceKind::observation) v += out.noise_variance();
      variance[o] = out.target_scale * out.target_scale * v;
    }
  }
}

PredictStatus Predictor::predict(const double* x, double* mean, double* variance) noexcept {
  if (x == nullptr || mean == nullptr) return PredictStatus::wrong_input_dimension;
  if (variance != nullptr && !model_->has_variance()) return PredictStatus::no_variance;
  const PredictStatus status = check(x);
  if (status != PredictStatus::ok) return status;
  // Compute into scratch first so that the caller's buffers are written only on success.
  predict_unchecked(x, row_mean_.data(), variance ? row_variance_.data() : nullptr);
  std::copy(row_mean_.data(), row_mean_.data() + row_mean_.size(), mean);
  if (variance) std::copy(row_variance_.data(), row_variance_.data() + row_variance_.size(), variance);
  return PredictStatus::ok;
}

PredictStatus Predictor::predict(std::span<const double> x, std::span<double> mean,
                                 std::span<double> variance) noexcept {
  if (x.size() != input_dim()) return PredictStatus::wrong_input_dimension;
  if (mean.size() != output_dim()) return PredictStatus::wrong_output_dimension;
  if (!variance.empty() && variance.size() != output_dim()) return PredictStatus::wrong_output_dimension;
  return predict(x.data(), mean.data(), variance.empty() ? nullptr : variance.data());
}

PredictStatus Predictor::prior_variance(const double* x, double* prior) noexcept {
  if (x == nullptr || prior == nullptr) return PredictStatus::wrong_input_dimension;
  const PredictStatus status = check(x);
  if (status != PredictStatus::ok) return status;
  standardize(x);
  for (std::size_t o = 0; o < prepared_.size(); ++o) {
    const OutputModel& out = model_->outputs[o];
    prior[o] = out.target_scale * out.target_scale * self_covariance(o);
  }
  return PredictStatus::ok;
}

PredictStatus Predictor::prior_variance(std::span<const double> x, std::span<double> prior) noexcept {
  if (x.size() != input_dim()) return PredictStatus::wrong_input_dimension;
  if (prior.size() != output_dim()) return PredictStatus::wrong_output_dimension;
  return prior_variance(x.data(), prior.data());
}

PredictStatus Predictor::predict_batch(const Eigen::Ref<const Eigen::MatrixXd>& inputs,
                                       Eigen::Ref<Eigen::MatrixXd> means) noexcept {
  Eigen::Ref<Eigen::MatrixXd> none(means.leftCols(0));
  return predict_batch(inputs, means, none);
}

PredictStatus Predictor::predict_batch(const Eigen::Ref<const Eigen::MatrixXd>& inputs,
                                       Eigen::Ref<Eigen::MatrixXd> means,
                                       Eigen::Ref<Eigen::MatrixXd> variances) noexcept {
  const Eigen::Index d = model_->input_dim();
  const Eigen::Index m = model_->output_dim();
  const bool want_variance = variances.size() != 0;
  if (inputs.cols() != d) return PredictStatus::wrong_input_dimension;
  if (means.rows() != inputs.rows() || means.cols() != m) return PredictStatus::wrong_output_dimension;
  if (want_variance && (variances.rows() != inputs.rows() || variances.cols() != m)) {
    return PredictStatus::wrong_output_dimension;
  }
  if (want_variance && !model_->has_variance()) return PredictStatus::no_variance;
  if (!inputs.allFinite()) return PredictStatus::non_finite_input;
  for (Eigen::Index i = 0; i < inputs.rows(); ++i) {
    row_input_ = inputs.row(i).transpose();  // contiguous whatever the caller's storage order
    predict_unchecked(row_input_.data(), row_mean_.data(), want_variance ? row_variance_.data() : nullptr);
    means.row(i) = row_mean_.transpose();
    if (want_variance) variances.row(i) = row_variance_.transpose();
  }
  return PredictStatus::ok;
}

}  // namespace gpcomp::runtime
