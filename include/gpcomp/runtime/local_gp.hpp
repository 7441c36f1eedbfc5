// Local GP experts that learn while the robot runs and keep what it does not revisit: a binary
// tree over the input space with an exact GP in each leaf (LoG-GP: Lederer, Conejo, Maier,
// Hirche et al., ICML 2021; local models after Nguyen-Tuong, Seeger & Peters, 2009), updated in
// the control loop with no heap allocation, no locks, no exceptions and bounded time.
//
// Every expert has the frozen Model's hyperparameters (per output) and at most N-bar points
// (LocalOptions::expert_size). Per output, in the model's standardised units, for expert e with
// points X_e and Ky = K(X_e, X_e) + (noise + jitter) I:
//   L L^T = Ky,   u = L^-1 (y - H beta0),   v = L^-1 k(X_e, z)
//   mean_e = h^T beta0 + v^T u,   var_e = k(z, z) - |v|^2 + h^T Sigma_beta h
// beta0, Sigma_beta: the model's basis posterior, frozen (without a basis both terms are 0; the
// h^T Sigma_beta h term ignores the training rows' correlation with beta, so it errs high).
//
// The tree. An internal node splits along dimension j at s; the probability of its left child is
//   p(z) = clamp((s + o - z_j) / (2 o), 0, 1)
// linear across the overlap band [s - o, s + o], o = overlap * (extent of the split points along
// j) / 2. The route's weight r_e of an expert is the product of the probabilities on its path
// (LoG-GP's weight). predict blends the experts of positive r_e (at most `blend`: walking down
// the tree, the lightest entry is dropped whenever one more would not fit), each weighted also
// by its precision at z, so that an expert asked far from its own points counts less than one
// asked among them (var_e here without the basis term, which all experts share):
//   w_e = r_e / (var_e + noise + jitter) / sum_f (...)     (precision_weights = false: w_e = r_e / sum_f r_f)
//   mean = sum_e w_e mean_e,   var = sum_e w_e (var_e + mean_e^2) - mean^2
// the variance of the mixture, so that two experts that disagree between their regions make the
// prediction less sure, not more.
//
// add(x, y): the trigger test (AddTrigger, on the blended prediction); then the point goes to the
// leaf of its most probable path (z_j < s: left) and extends that leaf's factor by one row,
// O(N-bar^2 + N-bar d) per output. A full leaf first splits, along the dimension where its points
// spread widest in length scales (extent_k / l_k, with l_k the shortest length scale of input k
// over the outputs' stationary terms: where the kernel changes fastest), at their mean; its points go to the two children by side, in their order, and
// each child is factorised by appends, O(N-bar^3) per output once per split.
// Memory is a pool of max_experts slots of N-bar points (and, per output, an N-bar x N-bar
// packed lower factor), allocated by the constructor. When there is no room the receiving leaf
// drops its oldest point (Givens rotations downdate its factor, O(N-bar^2)): when it is full and
// cannot split (no free slot, or its points do not spread), and when max_points points are kept.
// So a region the robot revisits keeps its newest N-bar points, and a region it left keeps its
// own. A new point whose pivot rounding brought under half of noise + jitter is refused
// (rejected()); a point a split cannot re-add for that reason is dropped (dropped()).
//
// An error bound |d - mean_e| <= beta sigma_e that holds for every expert (each is a GP posterior
// at the model's hyperparameters) holds for the blend too: |d - mean| <= sum_e w_e |d - mean_e|
// <= beta sum_e w_e sigma_e <= beta sqrt(sum_e w_e sigma_e^2) <= beta sigma (Jensen; the mixture's
// variance adds the spread of the means). So compensation_error_bound (error_bound.hpp) applies
// to predict()'s mean and variance, with the caveat that the model's beta was derived for its
// own training rows, not for the points the experts hold.
//
// It starts from the model's training rows (exact and sod models with their Cholesky factors; the
// experts of a sparse model, or of one saved without factors, start empty, at the prior), added
// as the loop would add them, without the trigger. A point refused for its pivot may already
// have made room (the oldest dropped first).
//
// Not thread-safe: one thread calls add and predict (the control loop). The Model is shared
// read-only; a LocalGp copies what it updates.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "gpcomp/runtime/model.hpp"
#include "gpcomp/runtime/online_gp.hpp"
#include "gpcomp/runtime/predictor.hpp"

namespace gpcomp::runtime {

struct LocalOptions {
  Eigen::Index expert_size = 100;  // N-bar, the most points an expert holds
  Eigen::Index max_points = 10000;  // the most points kept over all experts
  Eigen::Index max_experts = 0;     // slots in the pool; 0: ceil(max_points / expert_size)
  double overlap = 0.1;             // the band's width as a share of a split's extent, in [0, 1]
  Eigen::Index blend = 4;           // the most experts one prediction blends
  bool precision_weights = true;    // weigh the route's weights by each expert's precision
  AddTrigger trigger;
  VarianceKind variance = VarianceKind::latent;  // what predict() returns
};

class LocalGp {
 public:
  // Throws gpcomp::Error(usage) for a model fitted with correlated noise, or options out of range
  // (expert_size, max_points and blend at least 1, max_experts at least 0, overlap in [0, 1]; a
  // pool over 64 GiB). Allocates everything add and predict will use, then adds the model's
  // training rows.
  LocalGp(std::shared_ptr<const Model> model, const LocalOptions& options);

  const Model& model() const noexcept { return *model_; }
  const LocalOptions& options() const noexcept { return options_; }
  Eigen::Index input_dim() const noexcept { return model_->input_dim(); }
  Eigen::Index output_dim() const noexcept { return model_->output_dim(); }
  Eigen::Index size() const noexcept { return size_; }       // points kept
  Eigen::Index experts() const noexcept { return experts_; }  // leaves of the tree

  // x: input_dim() raw values; mean, variance: output_dim() values (variance may be nullptr).
  PredictStatus predict(const double* x, double* mean, double* variance = nullptr) noexcept;
  // One observation y (output_dim() raw values) at x.
  AddResult add(const double* x, const double* y) noexcept;

  // The expert that add() would give x to (x: input_dim() raw, finite values).
  Eigen::Index expert_for(const double* x) noexcept;

  // Counts since construction (the training rows included).
  std::uint64_t added() const noexcept { return added_; }
  std::uint64_t skipped() const noexcept { return skipped_; }
  std::uint64_t rejected() const noexcept { return rejected_; }
  // Points removed to make room, and points a split could not re-add (their pivot).
  std::uint64_t dropped() const noexcept { return dropped_; }
  std::uint64_t splits() const noexcept { return splits_; }

  // Bytes of the pool and the tree, fixed at construction; and of what is kept now: the points
  // (d + outputs doubles each) and, per output and expert of n points, its packed factor
  // (n (n + 1) / 2 doubles) and u (n).
  std::size_t pool_bytes() const noexcept;
  std::size_t kept_bytes() const noexcept;

  // An expert's standardised points (n x d, oldest first) and one output's targets y - H beta0,
  // for tests and reports; expert in [0, experts()). Views valid until the next add.
  Eigen::Ref<const Eigen::MatrixXd> expert_inputs(Eigen::Index expert) const noexcept;
  Eigen::Ref<const Eigen::VectorXd> expert_targets(Eigen::Index expert, Eigen::Index output) const noexcept;

  struct Output;  // per-output state, private
  struct Node;
  ~LocalGp();
  LocalGp(LocalGp&&) noexcept;
  LocalGp& operator=(LocalGp&&) noexcept;

 private:
  int route(const double* z) const noexcept;  // the leaf node of the most probable path
  Eigen::Index blend_weights(const double* z) noexcept;  // fills blend_nodes_, blend_weights_
  // The experts' blend for one output (standardised, y - h^T beta0), and the frozen basis's share.
  void blended(Eigen::Index leaves, Eigen::Index output, double& mean, double& latent) noexcept;
  void basis_share(Eigen::Index output, double& mean, double& variance) noexcept;
  bool append(Eigen::Index expert, const double* z, const double* targets) noexcept;
  void drop_oldest(Eigen::Index expert) noexcept;
  bool split(int node) noexcept;
  AddResult insert(const double* z, const double* targets) noexcept;

  std::shared_ptr<const Model> model_;
  LocalOptions options_;
  Eigen::Index size_ = 0, experts_ = 0, slots_ = 0;
  Eigen::MatrixXd points_;          // N-bar x (d * slots): expert e's points in columns [e d, e d + d)
  std::vector<Eigen::Index> count_;  // points per slot
  std::vector<Node> nodes_;
  std::vector<Output> outputs_;
  std::optional<BasisEvaluator> basis_evaluator_;
  Eigen::VectorXd relevance_;  // per input, the largest 1 / length scale over the outputs' terms
  Eigen::VectorXd z_, row_targets_, row_mean_, row_variance_;
  Eigen::MatrixXd split_points_, split_targets_;  // a splitting expert's points and targets
  Eigen::VectorXd split_point_, split_target_;    // one of them, contiguous
  Eigen::VectorXd rotation_cosines_, rotation_sines_;  // drop_oldest's Givens rotations
  std::vector<int> blend_nodes_;
  std::vector<double> blend_weights_;                                  // the route's, per blended leaf
  std::vector<double> expert_mean_, expert_variance_, mixture_weight_;  // per blended leaf, one output
  std::uint64_t added_ = 0, skipped_ = 0, rejected_ = 0, dropped_ = 0, splits_ = 0;
};

}  // namespace gpcomp::runtime
