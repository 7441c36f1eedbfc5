#include "gpcomp/runtime/online_gp.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "gpcomp/runtime/error.hpp"
#include "kernel_row.hpp"
#include "online_units.hpp"

namespace gpcomp::runtime {

struct OnlineGp::Output {
  const OutputModel* model = nullptr;
  detail::KernelRow kernel;  // k(z, W) or k(z, U)
  double diagonal = 0.0;  // noise + jitter, on Ky's diagonal
  Eigen::Index p = 0;
  // The window's factorisation, capacity + 1 rows so that a point can enter before one leaves.
  Eigen::MatrixXd factor, spare;  // L (lower; spare: refactor's workspace)
  Eigen::VectorXd u, targets;     // L^-1 y, y
  Eigen::MatrixXd vt, ht;         // V^T = (L^-1 H)^T and H^T, p x (C + 1)
  Eigen::MatrixXd gram;           // V^T V
  Eigen::VectorXd projection;     // V^T u
  Eigen::MatrixXd prior_precision;    // P0
  Eigen::VectorXd prior_information;  // b0
  Eigen::MatrixXd basis_factor, basis_scratch;  // R, R R^T = w P0 + V^T V
  Eigen::VectorXd beta, residual;               // beta, u - V beta
  // Scratch.
  Eigen::VectorXd v, carried, h, basis_r, carried_basis, column;
  double prior_variance = 0.0;  // k(z, z) of the prepared point
  double pivot = 0.0;           // exact: k(z, z) + diagonal - |v|^2
  // Sparse models: factor is Lb, u is c = Lb^-1 A G^-1 y, v is Lu^-1 k(U, z) and s = Lb^-1 v.
  Eigen::MatrixXd inducing;     // U (M x d, standardised)
  Eigen::VectorXd s;
  bool fitc = false;
  double noise = 0.0;
};

namespace {


// The output's model, its kernel over `rows` points (both modes: the window's capacity + 1, or M
// inducing inputs) and the scratch of v.
void prepare_kernel(OnlineGp::Output& out, const OutputModel& o, Eigen::Index d, Eigen::Index rows) {
  out.model = &o;
  out.kernel = detail::KernelRow(o, d, rows);
  out.v = Eigen::VectorXd::Zero(rows);
  out.carried = Eigen::VectorXd::Zero(rows);
}

// One Givens rotation of a factor column and the carried column, the result written to `target`
// (another column, shifted, or the source itself): one pass that reads and writes each number once.
void rotate_column(const double* source, double* target, double* __restrict carried, Eigen::Index count, double c,
                   double s) noexcept {
  for (Eigen::Index i = 0; i < count; ++i) {
    const double a = source[i], b = carried[i];
    target[i] = c * a + s * b;
    carried[i] = c * b - s * a;
  }
}

// Factor of Ky over the first n window rows into `into` (top-left n x n); false if not positive
// definite. No allocation (the factorisation runs in place).
bool factor_window(OnlineGp::Output& out, const Eigen::MatrixXd& window, Eigen::Index n, Eigen::VectorXd& z,
                   Eigen::MatrixXd& into) noexcept {
  for (Eigen::Index i = 0; i < n; ++i) {
    z = window.row(i).transpose();
    out.prior_variance = out.kernel.evaluate(window, n, z.data());
    into.col(i).head(n) = out.kernel.column(n);
    into(i, i) += out.diagonal;
  }
  Eigen::Ref<Eigen::MatrixXd> block(into.topLeftCorner(n, n));
  Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> llt(block);
  return llt.info() == Eigen::Success && block.diagonal().allFinite();
}

// u, V, V^T V, V^T u from L and the stored y and H.
void whiten(OnlineGp::Output& out, Eigen::Index n) noexcept {
  auto u = out.u.head(n);
  u = out.targets.head(n);
  out.factor.topLeftCorner(n, n).triangularView<Eigen::Lower>().solveInPlace(u);
  if (out.p == 0) return;
  auto vt = out.vt.leftCols(n);  // V^T L^T = H^T
  vt = out.ht.leftCols(n);
  out.factor.topLeftCorner(n, n).triangularView<Eigen::Lower>().transpose().solveInPlace<Eigen::OnTheRight>(vt);
  out.gram.noalias() = out.vt.leftCols(n) * out.vt.leftCols(n).transpose();
  out.projection.noalias() = out.vt.leftCols(n) * out.u.head(n);
}

}  // namespace

OnlineGp::~OnlineGp() = default;
OnlineGp::OnlineGp(OnlineGp&&) noexcept = default;
OnlineGp& OnlineGp::operator=(OnlineGp&&) noexcept = default;

OnlineGp::OnlineGp(std::shared_ptr<const Model> model, const OnlineOptions& options)
    : model_(std::move(model)), options_(options) {
  if (!model_) throw Error(ErrorCode::usage, "online GP: no model");
  validate_model(*model_);
  if (!model_->has_variance()) throw Error(ErrorCode::usage, "online GP: the model was saved without Cholesky factors");
  // Its factor holds the training rows' correlated noise, which a window of new rows cannot extend.
  detail::check_learner_model(*model_, options_.trigger, "online GP", "which the window cannot extend");
  if (options_.capacity < 1) throw Error(ErrorCode::usage, "online GP: the capacity must be at least 1");
  if (!(options_.forgetting > 0.0 && options_.forgetting <= 1.0)) {
    throw Error(ErrorCode::usage, "online GP: the forgetting factor must be in (0, 1]");
  }
  if (model_->sparse()) {
    init_sparse();
    return;
  }
  const Eigen::Index d = model_->input_dim(), capacity = options_.capacity, rows = capacity + 1;
  const Eigen::Index training = model_->training_rows(), first = std::max<Eigen::Index>(0, training - capacity);
  size_ = training - first;
  inputs_ = Eigen::MatrixXd::Zero(rows, d);
  inputs_.topRows(size_) = model_->training_inputs.bottomRows(size_);
  basis_evaluator_.emplace(model_->basis, &model_->rigid_body, d);
  z_.resize(d);
  row_mean_.resize(model_->output_dim());
  row_variance_.resize(model_->output_dim());
  const Standardization& s = model_->input_standardization;
  const Eigen::MatrixXd raw_training =
      (model_->training_inputs * s.scale.asDiagonal()).rowwise() + s.mean.transpose();

  outputs_.resize(model_->outputs.size());
  for (std::size_t index = 0; index < outputs_.size(); ++index) {
    Output& out = outputs_[index];
    const OutputModel& o = model_->outputs[index];
    prepare_kernel(out, o, d, rows);
    out.diagonal = o.noise_variance() + o.jitter;
    out.p = model_->basis_size(index);
    const Eigen::Index p = out.p;
    out.factor = Eigen::MatrixXd::Zero(rows, rows);
    out.spare = Eigen::MatrixXd::Zero(rows, rows);
    out.u = Eigen::VectorXd::Zero(rows);
    out.targets = Eigen::VectorXd::Zero(rows);
    out.vt = Eigen::MatrixXd::Zero(p, rows);
    out.ht = Eigen::MatrixXd::Zero(p, rows);
    out.gram = Eigen::MatrixXd::Zero(p, p);
    out.projection = Eigen::VectorXd::Zero(p);
    out.basis_factor = Eigen::MatrixXd::Zero(p, p);
    out.basis_scratch = Eigen::MatrixXd::Zero(p, p);
    out.beta = Eigen::VectorXd::Zero(p);
    out.residual = Eigen::VectorXd::Zero(rows);
    out.h = Eigen::VectorXd::Zero(p);
    out.basis_r = Eigen::VectorXd::Zero(p);
    out.carried_basis = Eigen::VectorXd::Zero(p);
    out.column = Eigen::VectorXd::Zero(p);

    // The training targets, standardised: y = Ky alpha + H beta = L (L^T alpha) + H beta.
    const auto l = o.cholesky.triangularView<Eigen::Lower>();
    Eigen::VectorXd y = l * (l.transpose() * o.alpha);
    Eigen::MatrixXd h_training(training, p);
    if (p > 0) {
      for (Eigen::Index i = 0; i < training; ++i) {
        const Eigen::VectorXd x = raw_training.row(i).transpose();
        const Eigen::VectorXd z = model_->training_inputs.row(i).transpose();
        basis_evaluator_->set_input(x.data(), z.data());
        basis_evaluator_->output_basis(o.basis_joint, o.basis_columns, o.target_scale, out.h.data());
        h_training.row(i) = out.h.transpose();
      }
      y += h_training * o.basis_mean;
      // The prior in information form: the posterior's precision less what the training rows
      // contributed, P0 = cov^-1 - H^T Ky^-1 H, and b0 = P0 beta - H^T alpha (model.hpp's alpha
      // is Ky^-1 (y - H beta)). Rounding can leave a vague prior slightly indefinite: the
      // eigenvalues under 1e-9 of the largest posterior precision are taken as zero.
      const Eigen::MatrixXd posterior_precision = o.basis_covariance.llt().solve(Eigen::MatrixXd::Identity(p, p));
      Eigen::MatrixXd p0 = posterior_precision - h_training.transpose() * o.basis_solve;
      p0 = 0.5 * (p0 + p0.transpose()).eval();
      const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(p0);
      const double floor = 1e-9 * posterior_precision.diagonal().maxCoeff();
      Eigen::VectorXd values = eigen.eigenvalues();
      Eigen::MatrixXd range = eigen.eigenvectors();
      for (Eigen::Index k = 0; k < p; ++k) {
        if (values[k] <= floor) {
          values[k] = 0.0;
          range.col(k).setZero();
        }
      }
      out.prior_precision = eigen.eigenvectors() * values.asDiagonal() * eigen.eigenvectors().transpose();
      const Eigen::VectorXd b0 = out.prior_precision * o.basis_mean - h_training.transpose() * o.alpha;
      out.prior_information = range * (range.transpose() * b0);
      out.ht.leftCols(size_) = h_training.bottomRows(size_).transpose();
    } else {
      out.prior_precision.resize(0, 0);
      out.prior_information.resize(0);
    }
    out.targets.head(size_) = y.tail(size_);
    if (!factor_window(out, inputs_, size_, z_, out.factor)) {
      throw Error(ErrorCode::numerical, "online GP: the window's covariance is not positive definite for output '" +
                                            o.name + "'");
    }
    whiten(out, size_);
    if (p > 0 && !update_basis(static_cast<Eigen::Index>(index), false)) {
      throw Error(ErrorCode::numerical, "online GP: beta's posterior precision is not positive definite for output '" +
                                            o.name + "'");
    }
  }
}

void OnlineGp::init_sparse() {
  const Eigen::Index d = model_->input_dim();
  if (model_->basis != BasisFamily::none) {
    throw Error(ErrorCode::usage, "online GP: a sparse model with explicit basis functions cannot be updated online "
                                  "(fit it without a basis, or use an exact or sod model)");
  }
  basis_evaluator_.emplace(model_->basis, &model_->rigid_body, d);  // none: standardise_input's
  z_.resize(d);
  row_mean_.resize(model_->output_dim());
  row_variance_.resize(model_->output_dim());
  outputs_.resize(model_->outputs.size());
  for (std::size_t index = 0; index < outputs_.size(); ++index) {
    Output& out = outputs_[index];
    const OutputModel& o = model_->outputs[index];
    const Eigen::Index m = o.inducing_inputs.rows();
    prepare_kernel(out, o, d, m);
    out.fitc = model_->method == ModelMethod::fitc;
    out.noise = o.noise_variance();
    out.inducing = o.inducing_inputs;
    out.factor = o.posterior_cholesky.triangularView<Eigen::Lower>();
    // c = Lb^T Lu^T alpha (model.hpp: alpha = Lu^-T Lb^-T c).
    out.u = o.posterior_cholesky.triangularView<Eigen::Lower>().transpose() *
            (o.cholesky.triangularView<Eigen::Lower>().transpose() * o.alpha);
    out.s = Eigen::VectorXd::Zero(m);
  }
}

bool OnlineGp::update_basis(Eigen::Index index, bool refresh) noexcept {
  Output& out = outputs_[static_cast<std::size_t>(index)];
  const Eigen::Index n = size_;
  if (out.p == 0) return true;
  if (refresh) {  // drop what the rank-1 additions and subtractions have accumulated
    out.gram.noalias() = out.vt.leftCols(n) * out.vt.leftCols(n).transpose();
    out.projection.noalias() = out.vt.leftCols(n) * out.u.head(n);
  }
  out.basis_scratch = out.gram;
  out.basis_scratch.noalias() += prior_weight_ * out.prior_precision;
  Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> llt(out.basis_scratch);
  // A that lost definiteness (forgetting with a window that does not excite every column) keeps
  // the last beta and R; the residual u - V beta still follows the window.
  const auto pivots = out.basis_scratch.diagonal();
  const bool ok = llt.info() == Eigen::Success && pivots.allFinite() && pivots.minCoeff() > 1e-8 * pivots.maxCoeff();
  if (ok) {
    out.basis_factor.swap(out.basis_scratch);
    out.beta = out.projection;
    out.beta.noalias() += prior_weight_ * out.prior_information;
    out.basis_factor.triangularView<Eigen::Lower>().solveInPlace(out.beta);
    out.basis_factor.triangularView<Eigen::Lower>().transpose().solveInPlace(out.beta);
  }
  out.residual.head(n).noalias() = out.vt.leftCols(n).transpose() * out.beta;
  out.residual.head(n) = out.u.head(n) - out.residual.head(n);
  return ok;
}

void OnlineGp::prepare_point(bool for_prediction) noexcept {
  if (model_->sparse()) {
    for (Output& out : outputs_) {
      const Eigen::Index m = out.inducing.rows();
      out.prior_variance = out.kernel.evaluate(out.inducing, m, z_.data());
      out.v = out.kernel.column(m);
      out.model->cholesky.triangularView<Eigen::Lower>().solveInPlace(out.v);
      if (for_prediction) {  // an add that takes every point needs v only
        out.s = out.v;
        out.factor.triangularView<Eigen::Lower>().solveInPlace(out.s);
      }
    }
    return;
  }
  const Eigen::Index n = size_;
  for (Output& out : outputs_) {
    out.prior_variance = out.kernel.evaluate(inputs_, n, z_.data());
    auto v = out.v.head(n);
    v = out.kernel.column(n);
    out.factor.topLeftCorner(n, n).triangularView<Eigen::Lower>().solveInPlace(v);
    out.pivot = out.prior_variance + out.diagonal - v.squaredNorm();
    if (out.p > 0) {
      const OutputModel& o = *out.model;
      basis_evaluator_->output_basis(o.basis_joint, o.basis_columns, o.target_scale, out.h.data());
    }
  }
}

void OnlineGp::output_prediction(Eigen::Index index, double& mean, double& latent_variance) noexcept {
  Output& out = outputs_[static_cast<std::size_t>(index)];
  if (model_->sparse()) {
    mean = out.s.dot(out.u);
    latent_variance = std::max(0.0, out.prior_variance - out.v.squaredNorm() + out.s.squaredNorm());
    return;
  }
  const Eigen::Index n = size_;
  const auto v = out.v.head(n);
  if (out.p == 0) {
    mean = v.dot(out.u.head(n));
    latent_variance = std::max(0.0, out.prior_variance - v.squaredNorm());
    return;
  }
  mean = v.dot(out.residual.head(n)) + out.h.dot(out.beta);
  latent_variance = std::max(0.0, out.prior_variance - v.squaredNorm());
  // beta's share: |R^-1 (h - V^T v)|^2.
  auto& r = out.basis_r;
  r.noalias() = out.vt.leftCols(n) * v;
  r = out.h - r;
  out.basis_factor.triangularView<Eigen::Lower>().solveInPlace(r);
  latent_variance += r.squaredNorm();
}

PredictStatus OnlineGp::predict(const double* x, double* mean, double* variance) noexcept {
  if (const PredictStatus status = detail::query_status(*model_, x, mean); status != PredictStatus::ok) return status;
  detail::standardise_input(*model_, x, z_, *basis_evaluator_);
  prepare_point(true);
  for (Eigen::Index o = 0; o < output_dim(); ++o) {
    const OutputModel& om = model_->outputs[static_cast<std::size_t>(o)];
    double m = 0.0, latent = 0.0;
    output_prediction(o, m, latent);
    detail::to_user_units(om, options_.variance, m, latent, row_mean_[o], row_variance_[o]);
  }
  std::copy(row_mean_.data(), row_mean_.data() + row_mean_.size(), mean);
  if (variance != nullptr) std::copy(row_variance_.data(), row_variance_.data() + row_variance_.size(), variance);
  return PredictStatus::ok;
}

AddResult OnlineGp::add(const double* x, const double* y) noexcept {
  if (!detail::valid_observation(*model_, x, y)) return AddResult::bad_input;
  const Eigen::Index m = output_dim();
  detail::standardise_input(*model_, x, z_, *basis_evaluator_);
  const AddTrigger& trigger = options_.trigger;
  prepare_point(trigger.kind != AddTrigger::Kind::always);

  if (trigger.kind != AddTrigger::Kind::always) {
    bool fire = false;
    for (Eigen::Index o = 0; o < m && !fire; ++o) {
      const OutputModel& om = model_->outputs[static_cast<std::size_t>(o)];
      double mean = 0.0, latent = 0.0;
      output_prediction(o, mean, latent);
      const double error = std::abs((y[o] - om.target_mean) / om.target_scale - mean);
      fire = detail::trigger_fires(trigger, error, latent, om.noise_variance(),
                                   outputs_[static_cast<std::size_t>(o)].prior_variance);
    }
    if (!fire) {
      ++skipped_;
      return AddResult::skipped;
    }
  }
  if (model_->sparse()) {
    add_sparse(y);
    return AddResult::added;
  }
  for (const Output& out : outputs_) {
    if (!(out.pivot >= 0.5 * out.diagonal) || !std::isfinite(out.pivot)) {
      ++rejected_;
      return AddResult::rejected;
    }
  }

  // Append the point as row n of every factor (beyond the window until size_ moves, so a
  // refusal below leaves the window as it was), then the statistics.
  const Eigen::Index n = size_;
  for (Eigen::Index index = 0; index < m; ++index) {
    Output& out = outputs_[static_cast<std::size_t>(index)];
    const OutputModel& om = *out.model;
    const double pivot = std::sqrt(out.pivot);
    const auto v = out.v.head(n);
    out.factor.row(n).head(n) = v.transpose();
    out.factor(n, n) = pivot;
    const double target = (y[index] - om.target_mean) / om.target_scale;
    out.targets[n] = target;
    out.u[n] = (target - v.dot(out.u.head(n))) / pivot;
    bool finite = std::isfinite(out.u[n]);
    if (out.p > 0) {
      out.ht.col(n) = out.h;
      out.column.noalias() = out.vt.leftCols(n) * v;
      out.vt.col(n) = (out.h - out.column) / pivot;
      finite = finite && out.vt.col(n).allFinite();
    }
    if (!finite) {
      ++rejected_;
      return AddResult::rejected;
    }
  }
  for (Output& out : outputs_) {
    if (out.p == 0) continue;
    out.gram.noalias() += out.vt.col(n) * out.vt.col(n).transpose();
    out.projection += out.u[n] * out.vt.col(n);
  }
  inputs_.row(n) = z_.transpose();
  size_ = n + 1;
  if (size_ > options_.capacity) remove_oldest();
  prior_weight_ *= options_.forgetting;
  const bool refresh = ++adds_since_refresh_ >= static_cast<std::uint64_t>(options_.capacity);
  if (refresh) adds_since_refresh_ = 0;
  for (Eigen::Index index = 0; index < m; ++index) {
    if (!update_basis(index, refresh)) ++basis_failures_;
  }
  ++added_;
  return AddResult::added;
}

void OnlineGp::add_sparse(const double* y) noexcept {
  // B <- lambda B + x x^T and Lb^-1 w with w <- lambda w + x a, x = v / sqrt(g), a = y / sqrt(g):
  // scale Lb and c by sqrt(lambda), then the rank-1 update of Lb by Givens rotations, which carry c
  // with the scalar a (the rotations that zero x also give Lb'^-1 (w + a x) from [c; a]).
  const double root_lambda = std::sqrt(options_.forgetting);
  for (Eigen::Index index = 0; index < output_dim(); ++index) {
    Output& out = outputs_[static_cast<std::size_t>(index)];
    const OutputModel& om = *out.model;
    const double g = out.noise + (out.fitc ? std::max(0.0, out.prior_variance - out.v.squaredNorm()) : 0.0);
    const double root_g = std::sqrt(g);
    const Eigen::Index m = out.inducing.rows();
    auto x = out.carried.head(m);
    x = out.v / root_g;
    double a = (y[index] - om.target_mean) / om.target_scale / root_g;
    if (root_lambda != 1.0) {
      if (out.factor.diagonal().minCoeff() * root_lambda >= 1e-8) {
        out.factor.triangularView<Eigen::Lower>() *= root_lambda;
        out.u *= root_lambda;
      } else {
        ++basis_failures_;  // a direction the data do not excite would shrink towards singular
      }
    }
    double* l = out.factor.data();
    const Eigen::Index ld = out.factor.rows();
    for (Eigen::Index k = 0; k < m; ++k) {
      const double diagonal = l[k * ld + k], b = x[k];
      const double r = std::sqrt(diagonal * diagonal + b * b);
      const double c = diagonal / r, sn = b / r;
      l[k * ld + k] = r;
      rotate_column(l + k * ld + k + 1, l + k * ld + k + 1, x.data() + k + 1, m - 1 - k, c, sn);
      const double ck = out.u[k];
      out.u[k] = c * ck + sn * a;
      a = c * a - sn * ck;
    }
  }
  prior_weight_ *= options_.forgetting;
  ++added_;
}

void OnlineGp::remove_oldest() noexcept {
  const Eigen::Index n = size_;
  for (Output& out : outputs_) {
    // L = [l11 0; l21 L22]: without point 0, L22 L22^T + l21 l21^T is the new Ky. Rotation k acts
    // on column k of L22 and the carried column w (= l21 at first), zeroing w's entry k; the
    // rotated columns are written one column left and one row up, so the factor shifts in the same
    // pass. The same rotations act on the rows of [u V] and the carried row (u_0, V_0), which
    // leaves the rows of L22'^-1 [y H] and, at the end, the part that left.
    double* l = out.factor.data();
    const Eigen::Index ld = out.factor.rows();
    auto w = out.carried.head(n - 1);
    w = out.factor.col(0).segment(1, n - 1);
    double carried_u = out.u[0];
    if (out.p > 0) out.carried_basis = out.vt.col(0);
    // Blocked: the rotations of kBlock columns are found on the block's own rows, then applied
    // to the rows below in tiles of kTile, so that w's tile stays in L1 while the columns stream
    // through once (the same arithmetic, in the same order per element, as one column at a time).
    constexpr Eigen::Index kBlock = 8, kTile = 256;
    double cosines[kBlock], sines[kBlock];
    for (Eigen::Index k0 = 1; k0 < n; k0 += kBlock) {
      const Eigen::Index kb = std::min(kBlock, n - k0), block_end = k0 + kb;  // rows and columns [k0, block_end)
      for (Eigen::Index j = 0; j < kb; ++j) {
        const Eigen::Index k = k0 + j;
        const double a = l[k * ld + k], b = w[k - 1];
        const double r = std::sqrt(a * a + b * b);
        const double c = a / r, sn = b / r;
        cosines[j] = c;
        sines[j] = sn;
        l[(k - 1) * ld + (k - 1)] = r;
        rotate_column(l + k * ld + k + 1, l + (k - 1) * ld + k, w.data() + k, block_end - 1 - k, c, sn);
        const double uk = out.u[k];
        out.u[k - 1] = c * uk + sn * carried_u;
        carried_u = c * carried_u - sn * uk;
        if (out.p > 0) {
          out.column = out.vt.col(k);
          out.vt.col(k - 1) = c * out.column + sn * out.carried_basis;
          out.carried_basis = c * out.carried_basis - sn * out.column;
        }
      }
      for (Eigen::Index i0 = block_end; i0 < n; i0 += kTile) {
        const Eigen::Index len = std::min(kTile, n - i0);
        for (Eigen::Index j = 0; j < kb; ++j) {
          const Eigen::Index k = k0 + j;
          rotate_column(l + k * ld + i0, l + (k - 1) * ld + i0 - 1, w.data() + i0 - 1, len, cosines[j], sines[j]);
        }
      }
    }
    std::copy(out.targets.data() + 1, out.targets.data() + n, out.targets.data());
    if (out.p > 0) {
      std::copy(out.ht.data() + out.p, out.ht.data() + out.p * n, out.ht.data());
      out.gram.noalias() -= out.carried_basis * out.carried_basis.transpose();
      out.projection -= carried_u * out.carried_basis;
    }
  }
  for (Eigen::Index k = 0; k < inputs_.cols(); ++k) {
    double* column = inputs_.col(k).data();
    std::copy(column + 1, column + n, column);
  }
  size_ = n - 1;
}

bool OnlineGp::refactor() noexcept {
  if (model_->sparse()) return true;  // no window: the statistics are the state
  const Eigen::Index n = size_;
  for (Output& out : outputs_) {
    if (!factor_window(out, inputs_, n, z_, out.spare)) return false;
  }
  for (Output& out : outputs_) {
    out.factor.swap(out.spare);
    whiten(out, n);
  }
  for (Eigen::Index index = 0; index < output_dim(); ++index) {
    if (!update_basis(index, false)) ++basis_failures_;
  }
  return true;
}

Eigen::Ref<const Eigen::MatrixXd> OnlineGp::window_inputs() const noexcept { return inputs_.topRows(size_); }

Eigen::Ref<const Eigen::VectorXd> OnlineGp::window_targets(Eigen::Index output) const noexcept {
  return outputs_[static_cast<std::size_t>(output)].targets.head(size_);
}

Eigen::Ref<const Eigen::VectorXd> OnlineGp::basis_mean(Eigen::Index output) const noexcept {
  return outputs_[static_cast<std::size_t>(output)].beta;
}

const Eigen::MatrixXd& OnlineGp::basis_prior_precision(Eigen::Index output) const noexcept {
  return outputs_[static_cast<std::size_t>(output)].prior_precision;
}

const Eigen::VectorXd& OnlineGp::basis_prior_information(Eigen::Index output) const noexcept {
  return outputs_[static_cast<std::size_t>(output)].prior_information;
}

}  // namespace gpcomp::runtime
