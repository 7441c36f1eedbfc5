// A GP that learns while the robot runs (an exact GP over a sliding window, or a sparse GP's
// statistics), updated in the control loop with no heap allocation, no locks, no exceptions and
// bounded time.
//
// It starts from a frozen Model, whose hyperparameters it keeps. Exact and sod models: it holds the
// latest n <= C observations, the window W (at first the model's training rows: the last C of
// them when there are more). Per output, in the model's standardised units, with
// Ky = K(W, W) + (noise + jitter) I:
//   L L^T = Ky,   u = L^-1 y,   V = L^-1 H                       (H: the explicit basis, n x p)
//   mean = target_mean + target_scale (v^T (u - V beta) + h^T beta),   v = L^-1 k(z, W)
//   var  = target_scale^2 (k(z, z) - |v|^2 + |R^-1 (h - V^T v)|^2)  [+ noise: observation]
// Explicit basis functions: beta's posterior is updated with every add, as in recursive least
// squares, in information form:
//   A = R R^T = w P0 + V^T V,   beta = A^-1 (w b0 + V^T u),   w = lambda^adds
// (P0, b0) is the prior the model was fitted with, in information form (recovered from the frozen
// posterior by the constructor; for a shared rbd fit it holds the other outputs' evidence too).
// The forgetting factor lambda in (0, 1] fades it, so that beta can follow a changed plant, e.g.
// a new payload, everywhere at once; lambda = 1 is exactly the batch GP with basis on the window
// and the model's prior. Outputs update their beta independently.
//
// add(x, y), O(C^2) per output: the trigger test (AddTrigger), then append (one triangular
// solve, the solve the test needed anyway, and a new row of L), then, with the window full,
// remove the oldest point: deleting the first row and column of L leaves a rank-1 update of the
// rest, done by Givens rotations that carry u and V along (V^T V and V^T u lose the rotated-out
// row; every C adds they are recomputed from V and u, O(C p^2), so rounding cannot accumulate).
// A removal keeps Ky positive definite by construction. An append cannot lose definiteness
// in exact arithmetic (the new pivot is at least noise + jitter); when rounding brings the pivot
// under half of that, or the new row overflows, the point is refused (AddResult::rejected,
// counted in rejected()), which costs the trigger test's solve and nothing else. refactor()
// rebuilds L, u and V from the stored window in O(C^3); it is not for the loop (Eigen's blocked
// factorisation may allocate).
// beta's update keeps the last beta (counted in basis_failures()) when A is not positive definite
// or its factor's pivots spread over more than 1e8 (condition number over about 1e16).
//
// Sparse models (fitc, vfe; no explicit basis) keep no window: with fixed inducing inputs U and
// Lu Lu^T = K(U, U) + jitter I, the state is the whitened posterior (sparse_gp.hpp)
//   B = I + sum_i x_i x_i^T = Lb Lb^T,   c = Lb^-1 sum_i x_i a_i,   x_i = Lu^-1 k(U, z_i) / sqrt(g_i),
//   a_i = y_i / sqrt(g_i),  g_i = noise (vfe) or noise + k(z_i, z_i) - |Lu^-1 k(U, z_i)|^2 (fitc)
//   mean = target_mean + target_scale s^T c,   var = target_scale^2 (k(z, z) - |v|^2 + |s|^2),
//   v = Lu^-1 k(U, z), s = Lb^-1 v
// and add is the rank-1 update B <- lambda B + x x^T (Givens rotations carrying c), O(M^2), which
// never loses definiteness. With lambda < 1 every term fades, the prior I and the training data
// with it (exponentially weighted recursive least squares on the features v): B = lambda^t B_0 +
// sum_i lambda^(t - i) x_i x_i^T. Directions the data do not excite shrink; once a pivot of Lb
// would fall under 1e-8 the add does not scale (lambda = 1 for it; counted in basis_failures()),
// so B stays positive definite and the variances finite. size() is 0 and refactor() has nothing
// to rebuild.
//
// Not thread-safe: one thread calls add and predict (the control loop). The Model is shared
// read-only; an OnlineGp copies what it updates.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "gpcomp/runtime/model.hpp"
#include "gpcomp/runtime/predictor.hpp"

namespace gpcomp::runtime {

// When add() takes a point. The tests use each output's prediction at x before the point enters:
//   error     |y - mean| > kappa * sqrt(var_observation)     (Umlauft & Hirche, IEEE TAC 2020)
//   variance  var_latent > variance_ratio * prior_var          (the model is unsure at x)
// and a point is taken when any output passes. always: every point.
struct AddTrigger {
  enum class Kind { always, error, variance, error_or_variance };
  Kind kind = Kind::always;
  double kappa = 2.0;
  double variance_ratio = 0.5;
};

struct OnlineOptions {
  Eigen::Index capacity = 500;  // C, the most points the window holds
  // lambda in (0, 1], per add: exact models scale the prior information on beta by it; sparse
  // models every statistic (see above).
  double forgetting = 1.0;
  AddTrigger trigger;
  VarianceKind variance = VarianceKind::latent;  // what predict() returns
};

enum class AddResult : int {
  added = 0,     // the point is in the window (and the oldest left, if it was full)
  skipped = 1,   // the trigger did not fire
  rejected = 2,  // the new pivot lost definiteness to rounding: the window is unchanged
  bad_input = 3, // wrong pointer, non-finite values, or a target beyond 1e100 in the model's
                 // standardised units: the window is unchanged
};

class OnlineGp {
 public:
  // Throws gpcomp::Error(usage) for a sparse model with a basis, a model without Cholesky
  // factors, or capacity < 1 or forgetting outside (0, 1]. Allocates everything add and predict
  // will use.
  OnlineGp(std::shared_ptr<const Model> model, const OnlineOptions& options);

  const Model& model() const noexcept { return *model_; }
  const OnlineOptions& options() const noexcept { return options_; }
  Eigen::Index input_dim() const noexcept { return model_->input_dim(); }
  Eigen::Index output_dim() const noexcept { return model_->output_dim(); }
  Eigen::Index capacity() const noexcept { return options_.capacity; }
  Eigen::Index size() const noexcept { return size_; }  // n, the points in the window

  // x: input_dim() raw values; mean, variance: output_dim() values (variance may be nullptr).
  PredictStatus predict(const double* x, double* mean, double* variance = nullptr) noexcept;
  // One observation y (output_dim() raw values) at x.
  AddResult add(const double* x, const double* y) noexcept;
  // Rebuilds every output's L, u, V and beta from the stored window: O(C^3), not for the loop (it
  // may allocate). Returns false (and changes nothing) when a factor fails.
  bool refactor() noexcept;

  // Counts since construction.
  std::uint64_t added() const noexcept { return added_; }
  std::uint64_t skipped() const noexcept { return skipped_; }
  std::uint64_t rejected() const noexcept { return rejected_; }
  // Updates where beta's precision A was not usable (beta and R kept their last values) or, for a
  // sparse model, where forgetting was skipped to keep B positive definite.
  std::uint64_t basis_failures() const noexcept { return basis_failures_; }
  double prior_weight() const noexcept { return prior_weight_; }  // w = lambda^adds

  // The window, for tests and reports: standardised inputs (n x d, oldest first) and one output's
  // standardised targets (n). Views into the object, valid until the next add.
  Eigen::Ref<const Eigen::MatrixXd> window_inputs() const noexcept;
  Eigen::Ref<const Eigen::VectorXd> window_targets(Eigen::Index output) const noexcept;
  // beta's posterior mean of one output (p entries, standardised units; empty without a basis).
  Eigen::Ref<const Eigen::VectorXd> basis_mean(Eigen::Index output) const noexcept;
  // The prior (P0, b0) of one output, as recovered from the model.
  const Eigen::MatrixXd& basis_prior_precision(Eigen::Index output) const noexcept;
  const Eigen::VectorXd& basis_prior_information(Eigen::Index output) const noexcept;

  struct Output;  // per-output state, private
  ~OnlineGp();
  OnlineGp(OnlineGp&&) noexcept;
  OnlineGp& operator=(OnlineGp&&) noexcept;

 private:
  // Fills each output's v (L^-1 k), prior variance and pivot at standardised z_ (and h when the
  // model has a basis; s = Lb^-1 v for a sparse model when for_prediction); the caller sets z_
  // and the basis input.
  void prepare_point(bool for_prediction) noexcept;
  void output_prediction(Eigen::Index o, double& mean, double& latent_variance) noexcept;
  void remove_oldest() noexcept;
  void init_sparse();
  void add_sparse(const double* y) noexcept;
  bool update_basis(Eigen::Index o, bool refresh) noexcept;

  std::shared_ptr<const Model> model_;
  OnlineOptions options_;
  Eigen::Index size_ = 0;
  Eigen::MatrixXd inputs_;  // (C + 1) x d, standardised, oldest first
  std::vector<Output> outputs_;
  std::optional<BasisEvaluator> basis_evaluator_;
  Eigen::VectorXd z_, row_mean_, row_variance_;
  double prior_weight_ = 1.0;
  std::uint64_t added_ = 0, skipped_ = 0, rejected_ = 0, basis_failures_ = 0;
  std::uint64_t adds_since_refresh_ = 0;  // exact with a basis: V^T V and V^T u recomputed every C adds
};

}  // namespace gpcomp::runtime

#ifndef GPCOMP_NO_DEPRECATED_NAMES
// The names before the move to gpcomp::runtime, kept so that consumers do not break.
namespace gpcomp {
using runtime::AddTrigger;
using runtime::OnlineOptions;
using runtime::AddResult;
using runtime::OnlineGp;
}  // namespace gpcomp
#endif
