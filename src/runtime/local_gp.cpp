#include "gpcomp/runtime/local_gp.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

#include "gpcomp/runtime/error.hpp"
#include "gpcomp/runtime/detail/kernel_families.hpp"
#include "kernel_row.hpp"
#include "online_units.hpp"

namespace gpcomp::runtime {

struct LocalGp::Node {
  int left = -1, right = -1;  // children; -1: a leaf
  Eigen::Index expert = -1;   // a leaf's slot
  Eigen::Index dim = 0;
  double split = 0.0, band = 0.0;  // s and o of the routing probability

  // p(z) of the left child.
  double left_probability(const double* z) const noexcept {
    const double x = z[dim];
    if (band <= 0.0) return x < split ? 1.0 : 0.0;
    return std::clamp((split + band - x) / (2.0 * band), 0.0, 1.0);
  }
};

struct LocalGp::Output {
  const OutputModel* model = nullptr;
  detail::KernelRow kernel;  // k(z, X_e), at most N-bar points
  double diagonal = 0.0;     // noise + jitter
  Eigen::Index p = 0;
  // Per slot e: the packed lower factor (row i at e T + i (i + 1) / 2, T = N-bar (N-bar + 1) / 2),
  // u and the targets y - H beta0 (at e N-bar).
  Eigen::VectorXd factors, u, targets;
  // Scratch.
  Eigen::VectorXd v, h, sigma_h;
  double prior_variance = 0.0;  // k(z, z) of the point last evaluated
  double pivot = 0.0;           // append: the new row's pivot, held until every output has passed
};

namespace {

constexpr double kLargestPool = 64.0 * 1024 * 1024 * 1024;  // bytes

Eigen::Index triangle(Eigen::Index n) { return n * (n + 1) / 2; }

// v = L^-1 k over the first n rows of a packed row-major lower factor; returns |v|^2.
double forward_substitute(const double* factor, Eigen::Index n, double* v) noexcept {
  double squared = 0.0;
  for (Eigen::Index i = 0; i < n; ++i) {
    const double* row = factor + triangle(i);
    const double s = v[i] - Eigen::Map<const Eigen::VectorXd>(row, i).dot(Eigen::Map<const Eigen::VectorXd>(v, i));
    v[i] = s / row[i];
    squared += v[i] * v[i];
  }
  return squared;
}

}  // namespace

LocalGp::~LocalGp() = default;
LocalGp::LocalGp(LocalGp&&) noexcept = default;
LocalGp& LocalGp::operator=(LocalGp&&) noexcept = default;

LocalGp::LocalGp(std::shared_ptr<const Model> model, const LocalOptions& options)
    : model_(std::move(model)), options_(options) {
  if (!model_) throw Error(ErrorCode::usage, "local GP: no model");
  validate_model(*model_);
  detail::check_learner_model(*model_, options_.trigger, "local GP", "which local experts of independent points cannot hold");
  const LocalOptions& o = options_;
  if (o.expert_size < 1 || o.max_points < 1 || o.max_experts < 0 || o.blend < 1) {
    throw Error(ErrorCode::usage, "local GP: expert_size, max_points and blend must be at least 1, max_experts at least 0");
  }
  if (!(o.overlap >= 0.0 && o.overlap <= 1.0)) throw Error(ErrorCode::usage, "local GP: the overlap must be in [0, 1]");
  const Eigen::Index nbar = o.expert_size, d = model_->input_dim(), m = model_->output_dim();
  slots_ = o.max_experts > 0 ? o.max_experts : (o.max_points + nbar - 1) / nbar;
  const double bytes = 8.0 * static_cast<double>(slots_) *
                       (static_cast<double>(nbar) * static_cast<double>(d) +
                        static_cast<double>(m) * (static_cast<double>(nbar) * (static_cast<double>(nbar) + 1.0) / 2.0 + 2.0 * static_cast<double>(nbar)));
  if (bytes > kLargestPool) {
    throw Error(ErrorCode::usage, "local GP: a pool of " + std::to_string(slots_) + " experts of " + std::to_string(nbar) +
                                      " points needs " + std::to_string(bytes / (1024.0 * 1024 * 1024)) +
                                      " GiB, more than 64 GiB: lower max_points, max_experts or expert_size");
  }
  points_ = Eigen::MatrixXd::Zero(nbar, d * slots_);
  count_.assign(static_cast<std::size_t>(slots_), 0);
  nodes_.resize(static_cast<std::size_t>(2 * slots_ - 1));
  nodes_[0].expert = 0;
  experts_ = 1;
  basis_evaluator_.emplace(model_->basis, &model_->rigid_body, d);
  z_.resize(d);
  row_targets_.resize(m);
  row_mean_.resize(m);
  row_variance_.resize(m);
  split_points_.resize(nbar, d);
  split_targets_.resize(nbar, m);
  split_point_.resize(d);
  rotation_cosines_.resize(nbar);
  rotation_sines_.resize(nbar);
  split_target_.resize(m);
  // Never more leaves to blend than slots.
  const auto blend_slots = static_cast<std::size_t>(std::min(o.blend, slots_) + 1);
  blend_nodes_.resize(blend_slots);
  blend_weights_.resize(blend_slots);
  expert_mean_.resize(blend_slots);
  expert_variance_.resize(blend_slots);
  mixture_weight_.resize(blend_slots);
  outputs_.resize(static_cast<std::size_t>(m));
  relevance_ = Eigen::VectorXd::Zero(d);
  for (std::size_t index = 0; index < outputs_.size(); ++index) {
    Output& out = outputs_[index];
    const OutputModel& om = model_->outputs[index];
    for (const KernelTerm& t : om.kernel.terms()) {
      if (t.stationary()) relevance_ = relevance_.cwiseMax(detail::inverse_length_scales(t, om.log_parameters.data(), d));
    }
    out.model = &om;
    out.kernel = detail::KernelRow(om, d, nbar);
    out.diagonal = om.noise_variance() + om.jitter;
    out.p = model_->basis_size(index);
    out.factors = Eigen::VectorXd::Zero(slots_ * triangle(nbar));
    out.u = Eigen::VectorXd::Zero(slots_ * nbar);
    out.targets = Eigen::VectorXd::Zero(slots_ * nbar);
    out.v = Eigen::VectorXd::Zero(nbar);
    out.h = Eigen::VectorXd::Zero(out.p);
    out.sigma_h = Eigen::VectorXd::Zero(out.p);
  }
  if (!(relevance_.maxCoeff() > 0.0)) relevance_.setOnes();  // no stationary term: the inputs' own units
  // The training rows' targets less the basis: y - H beta0 = Ky alpha = L (L^T alpha).
  if (model_->sparse() || !model_->has_variance()) return;
  Eigen::MatrixXd targets(model_->training_rows(), m);
  for (std::size_t index = 0; index < outputs_.size(); ++index) {
    const OutputModel& om = model_->outputs[index];
    const auto l = om.cholesky.triangularView<Eigen::Lower>();
    targets.col(static_cast<Eigen::Index>(index)) = l * (l.transpose() * om.alpha);
  }
  for (Eigen::Index i = 0; i < model_->training_rows(); ++i) {
    const Eigen::VectorXd z = model_->training_inputs.row(i).transpose(), y = targets.row(i).transpose();
    insert(z.data(), y.data());
  }
}

int LocalGp::route(const double* z) const noexcept {
  int node = 0;
  while (nodes_[static_cast<std::size_t>(node)].left >= 0) {
    const Node& n = nodes_[static_cast<std::size_t>(node)];
    node = z[n.dim] < n.split ? n.left : n.right;
  }
  return node;
}

Eigen::Index LocalGp::blend_weights(const double* z) noexcept {
  // Expand internal nodes into their children until only leaves are left, keeping the `blend`
  // heaviest entries (the lightest is dropped when one more would not fit).
  const std::size_t limit = blend_nodes_.size() - 1;
  std::size_t count = 1;
  blend_nodes_[0] = 0;
  blend_weights_[0] = 1.0;
  for (;;) {
    std::size_t open = count;
    for (std::size_t i = 0; i < count && open == count; ++i) {
      if (nodes_[static_cast<std::size_t>(blend_nodes_[i])].left >= 0) open = i;
    }
    if (open == count) break;
    const Node& n = nodes_[static_cast<std::size_t>(blend_nodes_[open])];
    const double w = blend_weights_[open], p = n.left_probability(z);
    if (p >= 1.0 || p <= 0.0) {
      blend_nodes_[open] = p >= 1.0 ? n.left : n.right;
      continue;
    }
    blend_nodes_[open] = n.left;
    blend_weights_[open] = w * p;
    blend_nodes_[count] = n.right;
    blend_weights_[count] = w * (1.0 - p);
    ++count;
    if (count > limit) {
      std::size_t lightest = 0;
      for (std::size_t i = 1; i < count; ++i) {
        if (blend_weights_[i] < blend_weights_[lightest]) lightest = i;
      }
      blend_nodes_[lightest] = blend_nodes_[count - 1];
      blend_weights_[lightest] = blend_weights_[count - 1];
      --count;
    }
  }
  double total = 0.0;
  for (std::size_t i = 0; i < count; ++i) total += blend_weights_[i];
  // Products over a very deep path can underflow: then the leaves count alike.
  for (std::size_t i = 0; i < count; ++i) blend_weights_[i] = total > 0.0 ? blend_weights_[i] / total : 1.0 / static_cast<double>(count);
  return static_cast<Eigen::Index>(count);
}

void LocalGp::blended(Eigen::Index leaves, Eigen::Index index, double& mean, double& latent) noexcept {
  Output& out = outputs_[static_cast<std::size_t>(index)];
  const Eigen::Index nbar = options_.expert_size, d = model_->input_dim();
  double total = 0.0;
  for (Eigen::Index k = 0; k < leaves; ++k) {
    const auto slot = static_cast<std::size_t>(k);
    const Eigen::Index e = nodes_[static_cast<std::size_t>(blend_nodes_[slot])].expert;
    const Eigen::Index n = count_[static_cast<std::size_t>(e)];
    out.prior_variance = out.kernel.evaluate(points_.middleCols(e * d, d), n, z_.data());
    auto v = out.v.head(n);
    v = out.kernel.column(n);
    const double explained = forward_substitute(out.factors.data() + e * triangle(nbar), n, v.data());
    expert_mean_[slot] = v.dot(out.u.segment(e * nbar, n));
    expert_variance_[slot] = std::max(0.0, out.prior_variance - explained);
    // The route's weight, times the expert's precision: an expert far from its points says little.
    mixture_weight_[slot] = blend_weights_[slot];
    if (options_.precision_weights) mixture_weight_[slot] /= expert_variance_[slot] + out.diagonal;
    total += mixture_weight_[slot];
  }
  double first = 0.0, second = 0.0;
  for (Eigen::Index k = 0; k < leaves; ++k) {
    const auto slot = static_cast<std::size_t>(k);
    const double w = mixture_weight_[slot] / total, mu = expert_mean_[slot];
    first += w * mu;
    second += w * (expert_variance_[slot] + mu * mu);
  }
  mean = first;
  latent = std::max(0.0, second - first * first);
}

void LocalGp::basis_share(Eigen::Index index, double& mean, double& variance) noexcept {
  Output& out = outputs_[static_cast<std::size_t>(index)];
  mean = variance = 0.0;
  if (out.p == 0) return;
  const OutputModel& om = *out.model;
  basis_evaluator_->output_basis(om.basis_joint, om.basis_columns, om.target_scale, out.h.data());
  mean = out.h.dot(om.basis_mean);
  out.sigma_h.noalias() = om.basis_covariance * out.h;
  variance = std::max(0.0, out.h.dot(out.sigma_h));
}

PredictStatus LocalGp::predict(const double* x, double* mean, double* variance) noexcept {
  if (const PredictStatus status = detail::query_status(*model_, x, mean); status != PredictStatus::ok) return status;
  detail::standardise_input(*model_, x, z_, *basis_evaluator_);
  const Eigen::Index leaves = blend_weights(z_.data());
  for (Eigen::Index o = 0; o < output_dim(); ++o) {
    const OutputModel& om = model_->outputs[static_cast<std::size_t>(o)];
    double m = 0.0, latent = 0.0, basis_mean = 0.0, basis_variance = 0.0;
    blended(leaves, o, m, latent);
    basis_share(o, basis_mean, basis_variance);
    detail::to_user_units(om, options_.variance, m + basis_mean, latent + basis_variance, row_mean_[o], row_variance_[o]);
  }
  std::copy(row_mean_.data(), row_mean_.data() + row_mean_.size(), mean);
  if (variance != nullptr) std::copy(row_variance_.data(), row_variance_.data() + row_variance_.size(), variance);
  return PredictStatus::ok;
}

AddResult LocalGp::add(const double* x, const double* y) noexcept {
  if (!detail::valid_observation(*model_, x, y)) return AddResult::bad_input;
  const Eigen::Index m = output_dim();
  detail::standardise_input(*model_, x, z_, *basis_evaluator_);
  const AddTrigger& trigger = options_.trigger;
  const bool test = trigger.kind != AddTrigger::Kind::always;
  const Eigen::Index leaves = test ? blend_weights(z_.data()) : 0;
  bool fire = !test;
  for (Eigen::Index o = 0; o < m; ++o) {
    Output& out = outputs_[static_cast<std::size_t>(o)];
    const OutputModel& om = *out.model;
    const double target = (y[o] - om.target_mean) / om.target_scale;
    double basis_mean = 0.0, basis_variance = 0.0;
    basis_share(o, basis_mean, basis_variance);
    row_targets_[o] = target - basis_mean;
    if (fire) continue;
    double mean = 0.0, latent = 0.0;  // of the experts: y - h^T beta0 is what they predict
    blended(leaves, o, mean, latent);
    fire = detail::trigger_fires(trigger, std::abs(row_targets_[o] - mean), latent + basis_variance, om.noise_variance(),
                                 out.prior_variance);
  }
  if (!fire) {
    ++skipped_;
    return AddResult::skipped;
  }
  return insert(z_.data(), row_targets_.data());
}

AddResult LocalGp::insert(const double* z, const double* targets) noexcept {
  int leaf = route(z);
  Eigen::Index expert = nodes_[static_cast<std::size_t>(leaf)].expert;
  if (count_[static_cast<std::size_t>(expert)] == options_.expert_size) {
    if (experts_ < slots_ && split(leaf)) {
      leaf = route(z);
      expert = nodes_[static_cast<std::size_t>(leaf)].expert;
    } else {
      drop_oldest(expert);
    }
  }
  if (size_ >= options_.max_points && count_[static_cast<std::size_t>(expert)] > 0) drop_oldest(expert);
  if (size_ >= options_.max_points || !append(expert, z, targets)) {
    ++rejected_;
    return AddResult::rejected;
  }
  ++added_;
  return AddResult::added;
}

bool LocalGp::append(Eigen::Index expert, const double* z, const double* targets) noexcept {
  const Eigen::Index nbar = options_.expert_size, d = input_dim();
  const Eigen::Index n = count_[static_cast<std::size_t>(expert)];
  auto points = points_.middleCols(expert * d, d);
  // Every output's v and pivot first, so that a refusal changes nothing; then the new rows.
  for (Output& out : outputs_) {
    const double prior = out.kernel.evaluate(points, n, z);
    auto v = out.v.head(n);
    v = out.kernel.column(n);
    double* factor = out.factors.data() + expert * triangle(nbar);
    const double explained = forward_substitute(factor, n, v.data());
    const double pivot = prior + out.diagonal - explained;
    if (!(pivot >= 0.5 * out.diagonal) || !std::isfinite(pivot)) return false;
    out.pivot = pivot;
  }
  for (std::size_t index = 0; index < outputs_.size(); ++index) {
    Output& out = outputs_[index];
    double* row = out.factors.data() + expert * triangle(nbar) + triangle(n);
    const double pivot = std::sqrt(out.pivot);
    std::copy(out.v.data(), out.v.data() + n, row);
    row[n] = pivot;
    double* u = out.u.data() + expert * nbar;
    u[n] = (targets[index] - out.v.head(n).dot(Eigen::Map<const Eigen::VectorXd>(u, n))) / pivot;
    out.targets[expert * nbar + n] = targets[index];
  }
  points.row(n) = Eigen::Map<const Eigen::RowVectorXd>(z, d);
  count_[static_cast<std::size_t>(expert)] = n + 1;
  ++size_;
  return true;
}

void LocalGp::drop_oldest(Eigen::Index expert) noexcept {
  const Eigen::Index nbar = options_.expert_size, d = input_dim();
  const Eigen::Index n = count_[static_cast<std::size_t>(expert)];
  if (n == 0) return;
  double* cosines = rotation_cosines_.data();
  double* sines = rotation_sines_.data();
  for (Output& out : outputs_) {
    // L = [l11 0; w L22]: without point 0, L22 L22^T + w w^T is the new Ky. Rotation k zeroes w's
    // entry k against L22's diagonal; the same rotations carry u (L22' u' = y_2 needs u_0's share).
    // Row by row: row i of L22 (old row i + 1) meets rotations 0 .. i - 1 with its own entry of w
    // carried along, then defines rotation i; the new row i, without the old first entry, is
    // written over the old row i, which has just the right length.
    double* l = out.factors.data() + expert * triangle(nbar);
    double* u = out.u.data() + expert * nbar;
    double carried_u = u[0];
    for (Eigen::Index i = 0; i + 1 < n; ++i) {
      const double* old_row = l + triangle(i + 1) + 1;  // L22's row i
      double* new_row = l + triangle(i);
      double w = old_row[-1];
      for (Eigen::Index k = 0; k < i; ++k) {
        const double a = old_row[k];
        new_row[k] = cosines[k] * a + sines[k] * w;
        w = cosines[k] * w - sines[k] * a;
      }
      const double diagonal = old_row[i], r = std::hypot(diagonal, w);
      cosines[i] = diagonal / r;
      sines[i] = w / r;
      new_row[i] = r;
      const double ui = u[i + 1];
      u[i] = cosines[i] * ui + sines[i] * carried_u;
      carried_u = cosines[i] * carried_u - sines[i] * ui;
    }
    double* targets = out.targets.data() + expert * nbar;
    std::copy(targets + 1, targets + n, targets);
  }
  auto points = points_.middleCols(expert * d, d);
  for (Eigen::Index k = 0; k < d; ++k) {
    double* column = points.col(k).data();
    std::copy(column + 1, column + n, column);
  }
  count_[static_cast<std::size_t>(expert)] = n - 1;
  --size_;
  ++dropped_;
}

bool LocalGp::split(int node) noexcept {
  const Eigen::Index nbar = options_.expert_size, d = input_dim();
  Node& leaf = nodes_[static_cast<std::size_t>(node)];
  const Eigen::Index expert = leaf.expert, n = count_[static_cast<std::size_t>(expert)];
  const auto points = points_.middleCols(expert * d, d).topRows(n);
  Eigen::Index dim = 0;
  double extent = 0.0, widest = 0.0;
  for (Eigen::Index k = 0; k < d; ++k) {
    const double e = points.col(k).maxCoeff() - points.col(k).minCoeff();
    if (e * relevance_[k] > widest) {
      widest = e * relevance_[k];
      extent = e;
      dim = k;
    }
  }
  // Points that do not spread (or spread by rounding only) cannot be divided by a mean.
  if (!(extent > 1e-12 * (1.0 + points.col(dim).cwiseAbs().maxCoeff()))) return false;
  // Both sides must get points: a mean rounded onto the smallest value would leave one child full.
  const auto left_count = [&](double at) { return (points.col(dim).array() < at).count(); };
  double at = points.col(dim).mean();
  if (left_count(at) == 0 || left_count(at) == n) at = 0.5 * (points.col(dim).minCoeff() + points.col(dim).maxCoeff());
  if (left_count(at) == 0 || left_count(at) == n) return false;
  split_points_.topRows(n) = points;
  for (std::size_t o = 0; o < outputs_.size(); ++o) {
    split_targets_.col(static_cast<Eigen::Index>(o)).head(n) = outputs_[o].targets.segment(expert * nbar, n);
  }
  const Eigen::Index other = experts_;
  const int left = 2 * static_cast<int>(experts_) - 1, right = left + 1;
  nodes_[static_cast<std::size_t>(left)] = Node{-1, -1, expert, 0, 0.0, 0.0};
  nodes_[static_cast<std::size_t>(right)] = Node{-1, -1, other, 0, 0.0, 0.0};
  leaf = Node{left, right, -1, dim, at, options_.overlap * extent / 2.0};
  ++experts_;
  ++splits_;
  size_ -= n;
  count_[static_cast<std::size_t>(expert)] = 0;
  count_[static_cast<std::size_t>(other)] = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    split_point_ = split_points_.row(i).transpose();  // contiguous
    split_target_ = split_targets_.row(i).transpose();
    if (!append(split_point_[dim] < at ? expert : other, split_point_.data(), split_target_.data())) ++dropped_;
  }
  return true;
}

Eigen::Index LocalGp::expert_for(const double* x) noexcept {
  detail::standardise_input(*model_, x, z_, *basis_evaluator_);
  return nodes_[static_cast<std::size_t>(route(z_.data()))].expert;
}

std::size_t LocalGp::pool_bytes() const noexcept {
  std::size_t bytes = static_cast<std::size_t>(points_.size()) * sizeof(double) + nodes_.size() * sizeof(Node) +
                      count_.size() * sizeof(Eigen::Index);
  for (const Output& out : outputs_) {
    bytes += static_cast<std::size_t>(out.factors.size() + out.u.size() + out.targets.size()) * sizeof(double);
  }
  return bytes;
}

std::size_t LocalGp::kept_bytes() const noexcept {
  std::size_t doubles = 0;
  const auto d = static_cast<std::size_t>(input_dim()), m = outputs_.size();
  for (Eigen::Index e = 0; e < experts_; ++e) {
    const auto n = static_cast<std::size_t>(count_[static_cast<std::size_t>(e)]);
    doubles += n * (d + m) + m * (n * (n + 1) / 2 + n);
  }
  return doubles * sizeof(double);
}

Eigen::Ref<const Eigen::MatrixXd> LocalGp::expert_inputs(Eigen::Index expert) const noexcept {
  return points_.middleCols(expert * input_dim(), input_dim()).topRows(count_[static_cast<std::size_t>(expert)]);
}

Eigen::Ref<const Eigen::VectorXd> LocalGp::expert_targets(Eigen::Index expert, Eigen::Index output) const noexcept {
  return outputs_[static_cast<std::size_t>(output)].targets.segment(expert * options_.expert_size,
                                                                    count_[static_cast<std::size_t>(expert)]);
}

}  // namespace gpcomp::runtime
