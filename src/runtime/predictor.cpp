#include "gpcomp/runtime/predictor.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <new>
#include <system_error>
#include <thread>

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
    case PredictStatus::out_of_memory: return "out of memory for the batch's work buffers";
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

Predictor::Sizes Predictor::sizes_of(const Model& model) {
  validate_model(model);  // before anything reads the model's shapes
  Sizes s;
  for (std::size_t o = 0; o < model.outputs.size(); ++o) {
    const OutputModel& out = model.outputs[o];
    s.rows = std::max(s.rows, model.sparse() ? out.inducing_inputs.rows() : model.training_inputs.rows());
    s.nodes = std::max(s.nodes, static_cast<Eigen::Index>(out.kernel.nodes().size()));
    s.basis = std::max(s.basis, model.basis_size(o));
  }
  return s;
}

Predictor::RowScratch::RowScratch(const Model& model, const Sizes& sizes) {
  const Eigen::Index d = model.input_dim();
  z.resize(d);
  scaled_z.resize(d);
  r2.resize(detail::padded_rows(sizes.rows));
  node_buffers.resize(sizes.rows, sizes.nodes);
  node_scalars.resize(sizes.nodes);
  solve.resize(sizes.rows);
  basis.emplace(model.basis, &model.rigid_body, d);
  h.resize(sizes.basis);
  r.resize(sizes.basis);
  product.resize(sizes.basis);
}

Predictor::Predictor(std::shared_ptr<const Model> model, VarianceKind kind)
    : model_(std::move(model)), variance_kind_(kind), sizes_(sizes_of(*model_)), scratch_(*model_, sizes_) {
  const Eigen::Index d = model_->input_dim();
  for (std::size_t index = 0; index < model_->outputs.size(); ++index) {
    const OutputModel& o = model_->outputs[index];
    const Eigen::MatrixXd& basis = model_->sparse() ? o.inducing_inputs : model_->training_inputs;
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
    prepared_.push_back(std::move(prepared));
  }
  row_mean_.resize(model_->output_dim());
  row_variance_.resize(model_->output_dim());
}

void Predictor::cross_covariance(std::size_t output, RowScratch& s) const noexcept {
  const PreparedOutput& prepared = prepared_[output];
  const Eigen::Index d = model_->input_dim();
  const auto node = [&](int i) { return s.node_buffers.col(i).head(prepared.rows); };
  const auto term = [&](int index, auto&& out) {
    const PreparedTerm& t = prepared.terms[static_cast<std::size_t>(index)];
    detail::visit_family(t.family, [&](auto f) {
      if constexpr (detail::is_stationary<decltype(f)>) {
        s.scaled_z = s.z.cwiseProduct(t.inverse_length_scales);
        detail::panel_squared_distances(t.inputs, 0, s.scaled_z.data(), d, s.r2.data());
        const Eigen::Map<const Eigen::ArrayXd> r2(s.r2.data(), out.size());  // the padding rows are dropped
        out.array() = t.signal_variance * f.f(r2, t.own);
      } else {
        out.noalias() = t.inputs * s.z;
        out.array() = t.signal_variance * f.f(out.array(), t.own);
      }
    });
  };
  detail::evaluate_tree(model_->outputs[output].kernel, prepared.used_nodes, node, term);
}

double Predictor::self_covariance(std::size_t output, RowScratch& s) const noexcept {
  const PreparedOutput& prepared = prepared_[output];
  const auto term = [&](int index, double& out) {
    const PreparedTerm& t = prepared.terms[static_cast<std::size_t>(index)];
    detail::visit_family(t.family, [&](auto f) {
      double u = 0.0;  // the input at x = x': 0 for distances, z . z (in input order) for inner products
      if constexpr (!detail::is_stationary<decltype(f)>) {
        for (Eigen::Index k = 0; k < s.z.size(); ++k) u += s.z[k] * s.z[k];
      }
      out = t.signal_variance * f.f(u, t.own);
    });
  };
  const Kernel& kernel = model_->outputs[output].kernel;
  detail::evaluate_tree(kernel, prepared.used_nodes, [&](int i) -> double& { return s.node_scalars[i]; }, term);
  return s.node_scalars[kernel.root()];
}

PredictStatus Predictor::check(const double* x) const noexcept {
  for (Eigen::Index k = 0; k < model_->input_dim(); ++k) {
    if (!std::isfinite(x[k])) return PredictStatus::non_finite_input;
  }
  return PredictStatus::ok;
}

// inline: so that predict_unchecked keeps it inlined, its machine code what it was before
// prior_variance shared it.
inline void Predictor::standardize(const double* x, RowScratch& s) const noexcept {
  const Standardization& st = model_->input_standardization;
  s.z = (Eigen::Map<const Eigen::VectorXd>(x, model_->input_dim()) - st.mean).cwiseQuotient(st.scale);
}

inline double Predictor::output_mean(std::size_t o, const double* k_data, const double* h_data) const noexcept {
  const OutputModel& out = model_->outputs[o];
  const Eigen::Map<const Eigen::VectorXd> k(k_data, prepared_[o].rows);
  const Eigen::Index p = out.basis_mean.size();
  const Eigen::Map<const Eigen::VectorXd> h(h_data, p);
  return out.target_mean + out.target_scale * (k.dot(out.alpha) + (p > 0 ? h.dot(out.basis_mean) : 0.0));
}

inline double Predictor::output_variance(std::size_t o, double latent, const double* k_data, const double* h_data,
                                         RowScratch& s) const noexcept {
  const OutputModel& out = model_->outputs[o];
  const Eigen::Map<const Eigen::VectorXd> k(k_data, prepared_[o].rows);
  const Eigen::Index p = out.basis_mean.size();
  const Eigen::Map<const Eigen::VectorXd> h(h_data, p);
  double v = std::max(0.0, latent);
  if (p > 0) {  // beta's uncertainty: r^T cov r, r = h - (Ky^-1 H)^T k
    auto r = s.r.head(p);
    auto product = s.product.head(p);
    r.noalias() = out.basis_solve.transpose() * k;
    r = h - r;
    product.noalias() = out.basis_covariance * r;
    v += std::max(0.0, r.dot(product));
  }
  if (variance_kind_ == VarianceKind::observation) v += out.noise_variance();
  return out.target_scale * out.target_scale * v;
}

void Predictor::predict_unchecked(const double* x, double* mean, double* variance, RowScratch& s) const noexcept {
  standardize(x, s);
  if (sizes_.basis > 0) s.basis->set_input(x, s.z.data());
  for (std::size_t o = 0; o < prepared_.size(); ++o) {
    const OutputModel& out = model_->outputs[o];
    cross_covariance(o, s);
    const Eigen::Index rows = prepared_[o].rows;
    const auto k = s.node_buffers.col(out.kernel.root()).head(rows);
    const Eigen::Index p = out.basis_mean.size();
    if (p > 0) s.basis->output_basis(out.basis_joint, out.basis_columns, out.target_scale, s.h.data());
    mean[o] = output_mean(o, k.data(), s.h.data());
    if (variance != nullptr) {
      double explained = 0.0;
      if (model_->sparse()) {
        explained = panel_norm_squared(prepared_[o].variance_weights, k.data(), rows);
      } else {
        auto solve = s.solve.head(rows);
        solve = k;
        out.cholesky.triangularView<Eigen::Lower>().solveInPlace(solve);
        explained = solve.squaredNorm();
      }
      variance[o] = output_variance(o, self_covariance(o, s) - explained, k.data(), s.h.data(), s);
    }
  }
}

PredictStatus Predictor::predict(const double* x, double* mean, double* variance) noexcept {
  if (x == nullptr || mean == nullptr) return PredictStatus::wrong_input_dimension;
  if (variance != nullptr && !model_->has_variance()) return PredictStatus::no_variance;
  const PredictStatus status = check(x);
  if (status != PredictStatus::ok) return status;
  // Compute into scratch first so that the caller's buffers are written only on success.
  predict_unchecked(x, row_mean_.data(), variance ? row_variance_.data() : nullptr, scratch_);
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
  standardize(x, scratch_);
  for (std::size_t o = 0; o < prepared_.size(); ++o) {
    const OutputModel& out = model_->outputs[o];
    prior[o] = out.target_scale * out.target_scale * self_covariance(o, scratch_);
  }
  return PredictStatus::ok;
}

PredictStatus Predictor::prior_variance(std::span<const double> x, std::span<double> prior) noexcept {
  if (x.size() != input_dim()) return PredictStatus::wrong_input_dimension;
  if (prior.size() != output_dim()) return PredictStatus::wrong_output_dimension;
  return prior_variance(x.data(), prior.data());
}

// ---------------------------------------------------------------- the batch path

struct Predictor::BatchBuffers {
  BatchBuffers(const Model& model, const Sizes& sizes) : row(model, sizes), x(model.input_dim()) {}
  RowScratch row;
  Eigen::VectorXd x;                    // one raw input row, contiguous (for the explicit basis)
  Eigen::MatrixXd z;                    // the block's standardised inputs, d x count
  std::vector<Eigen::MatrixXd> h;       // per output, its basis rows, p x count
  Eigen::MatrixXd k;                    // k(Z, z) per row of the block, N x count
  Eigen::MatrixXd part;                 // L^-1 k (exact), or one panel's T k (sparse)
  Eigen::VectorXd explained;            // |L^-1 k|^2 or |T k|^2 per row
};

// Each row's k(z, Z) and mean as predict() computes them (the same code, so the same bits); the
// variances' |L^-1 k|^2 for the whole block at once, by one triangular solve with count
// right-hand sides, then each row finished as predict() finishes it.
void Predictor::predict_block(const BatchInputs& inputs, Eigen::Index first, Eigen::Index count,
                              Eigen::MatrixXd& means, Eigen::MatrixXd* variances, BatchBuffers& b) const {
  const Standardization& st = model_->input_standardization;
  RowScratch& s = b.row;
  // Elementwise, as standardize() computes it: the same bits.
  b.z = ((inputs.middleRows(first, count).rowwise() - st.mean.transpose()).array().rowwise() /
         st.scale.transpose().array()).matrix().transpose();
  b.h.resize(prepared_.size());
  for (std::size_t o = 0; o < prepared_.size(); ++o) b.h[o].resize(model_->outputs[o].basis_mean.size(), count);
  for (Eigen::Index i = 0; i < count && sizes_.basis > 0; ++i) {
    b.x = inputs.row(first + i).transpose();
    s.basis->set_input(b.x.data(), b.z.col(i).data());
    for (std::size_t o = 0; o < prepared_.size(); ++o) {
      const OutputModel& out = model_->outputs[o];
      if (b.h[o].rows() > 0) s.basis->output_basis(out.basis_joint, out.basis_columns, out.target_scale, b.h[o].col(i).data());
    }
  }
  for (std::size_t o = 0; o < prepared_.size(); ++o) {
    const OutputModel& out = model_->outputs[o];
    const Eigen::Index rows = prepared_[o].rows;
    const auto column = static_cast<Eigen::Index>(o);
    b.k.resize(rows, count);
    for (Eigen::Index i = 0; i < count; ++i) {
      s.z = b.z.col(i);
      cross_covariance(o, s);
      b.k.col(i) = s.node_buffers.col(out.kernel.root()).head(rows);
      means(first + i, column) = output_mean(o, b.k.col(i).data(), b.h[o].col(i).data());
    }
    if (variances == nullptr) continue;
    if (model_->sparse()) {  // |T k|^2: T's panels times the block
      b.explained.setZero(count);
      const double* at = prepared_[o].variance_weights.data();
      for (Eigen::Index r0 = 0; r0 < rows; r0 += kVariancePanel) {
        const Eigen::Map<const VariancePanel> panel(at, kVariancePanel, rows - r0);
        b.part.noalias() = panel * b.k.middleRows(r0, rows - r0);
        b.explained += b.part.colwise().squaredNorm().transpose();
        at += kVariancePanel * (rows - r0);
      }
    } else {  // |L^-1 k|^2, solved in a copy: the basis term reads k itself
      b.part = b.k;
      out.cholesky.triangularView<Eigen::Lower>().solveInPlace(b.part);
      b.explained = b.part.colwise().squaredNorm().transpose();
    }
    for (Eigen::Index i = 0; i < count; ++i) {
      s.z = b.z.col(i);
      (*variances)(first + i, column) = output_variance(o, self_covariance(o, s) - b.explained[i], b.k.col(i).data(),
                                                        b.h[o].col(i).data(), s);
    }
  }
}

void Predictor::predict_blocks(const BatchInputs& inputs, Eigen::MatrixXd& means,
                               Eigen::MatrixXd* variances, int threads) const {
  const Eigen::Index rows = inputs.rows();
  const Eigen::Index blocks = (rows + kBatchRows - 1) / kBatchRows;
  if (threads <= 0) threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  threads = static_cast<int>(std::min<Eigen::Index>(threads, blocks));
  std::atomic<Eigen::Index> next{0};
  std::atomic<bool> failed{false};
  const auto worker = [&] {
    try {
      BatchBuffers b(*model_, sizes_);
      for (Eigen::Index block = next.fetch_add(1); block < blocks && !failed; block = next.fetch_add(1)) {
        const Eigen::Index first = block * kBatchRows;
        predict_block(inputs, first, std::min(kBatchRows, rows - first), means, variances, b);
      }
    } catch (const std::bad_alloc&) {
      failed = true;
    }
  };
  // A thread that cannot start leaves its blocks to the others (the caller's included).
  std::vector<std::thread> pool;
  pool.reserve(static_cast<std::size_t>(std::max(0, threads - 1)));
  for (int t = 1; t < threads; ++t) {
    try {
      pool.emplace_back(worker);
    } catch (const std::system_error&) {
      break;
    }
  }
  worker();
  for (std::thread& t : pool) t.join();
  if (failed) throw std::bad_alloc();
}

PredictStatus Predictor::predict_batch(const Eigen::Ref<const Eigen::MatrixXd>& inputs,
                                       Eigen::Ref<Eigen::MatrixXd> means, int threads) noexcept {
  Eigen::Ref<Eigen::MatrixXd> none(means.leftCols(0));
  return predict_batch(inputs, means, none, threads);
}

PredictStatus Predictor::predict_batch(const Eigen::Ref<const Eigen::MatrixXd>& inputs,
                                       Eigen::Ref<Eigen::MatrixXd> means,
                                       Eigen::Ref<Eigen::MatrixXd> variances, int threads) noexcept {
  const Eigen::Index m = model_->output_dim();
  const bool want_variance = variances.size() != 0;
  if (inputs.cols() != model_->input_dim()) return PredictStatus::wrong_input_dimension;
  if (means.rows() != inputs.rows() || means.cols() != m) return PredictStatus::wrong_output_dimension;
  if (want_variance && (variances.rows() != inputs.rows() || variances.cols() != m)) {
    return PredictStatus::wrong_output_dimension;
  }
  const BatchInputs view(inputs.data(), inputs.rows(), inputs.cols(), Eigen::Stride<Eigen::Dynamic, Eigen::Dynamic>(inputs.outerStride(), 1));
  return predict_batch_checked(view, [&](const Eigen::MatrixXd& mean_out, const Eigen::MatrixXd* variance_out) {
    means = mean_out;
    if (variance_out != nullptr) variances = *variance_out;
  }, want_variance, threads);
}

PredictStatus Predictor::predict_batch(const double* inputs, Eigen::Index rows, double* means, double* variances,
                                       int threads) noexcept {
  if (inputs == nullptr || means == nullptr || rows < 0) return PredictStatus::wrong_input_dimension;
  const Eigen::Index d = model_->input_dim(), m = model_->output_dim();
  using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  const BatchInputs view(inputs, rows, d, Eigen::Stride<Eigen::Dynamic, Eigen::Dynamic>(1, d));
  return predict_batch_checked(view, [&](const Eigen::MatrixXd& mean_out, const Eigen::MatrixXd* variance_out) {
    Eigen::Map<RowMajor>(means, rows, m) = mean_out;
    if (variance_out != nullptr) Eigen::Map<RowMajor>(variances, rows, m) = *variance_out;
  }, variances != nullptr, threads);
}

template <class Write>
PredictStatus Predictor::predict_batch_checked(const BatchInputs& inputs, Write&& write, bool want_variance,
                                               int threads) noexcept {
  if (want_variance && !model_->has_variance()) return PredictStatus::no_variance;
  if (!inputs.allFinite()) return PredictStatus::non_finite_input;
  if (inputs.rows() == 0) return PredictStatus::ok;
  try {
    Eigen::MatrixXd mean_out(inputs.rows(), model_->output_dim()), variance_out;
    if (want_variance) variance_out.resize(inputs.rows(), model_->output_dim());
    predict_blocks(inputs, mean_out, want_variance ? &variance_out : nullptr, threads);
    write(mean_out, want_variance ? &variance_out : nullptr);
  } catch (const std::bad_alloc&) {
    return PredictStatus::out_of_memory;
  }
  return PredictStatus::ok;
}

}  // namespace gpcomp::runtime
