// Real-time prediction from a frozen Model.
//
// A Predictor shares an immutable Model and owns every scratch buffer prediction needs, allocated
// in its constructor. predict() then computes, for all outputs at once,
//   mean_o = target_mean_o + target_scale_o * k_o(z, Z)^T alpha_o                    O(N d)
//   var_o  = target_scale_o^2 * max(0, k_o(z, z) - |L_o^-1 k_o(z, Z)|^2) [+ noise]   O(N^2)
// and for sparse outputs (inducing inputs U, M rows) the same with Z = U and the variance
//   k(z, z) - |T k(z, U)|^2,  T^T T = Lu^-T (I - (Lb Lb^T)^-1) Lu^-1, T upper triangular, built
//   by the constructor from the model's stable factorisations                               O(M^2)
// and with explicit basis functions the terms of model.hpp added                           O(N p + p^2)
// (the rbd basis evaluates the chain's regressor once per call, for all outputs           O(n^2))
// with no heap allocation, no locks and no exceptions; its time depends only on the model size.
// prior_variance() gives each output's variance before any data, target_scale_o^2 * k_o(z, z),
// under the same guarantees, in O(d) per kernel term.
// predict_batch() is the path for many rows (evaluation, offline use): the same numbers, through
// blocked matrix operations on several threads, with work buffers allocated per call.
// Bad input (wrong dimension, non-finite values) returns a status and leaves the outputs
// untouched. One Predictor per thread (predict_batch starts its own threads and joins them
// before it returns); any number of Predictors may share one Model.
#pragma once

#include <cstddef>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "gpcomp/runtime/model.hpp"
#include "gpcomp/runtime/variance_kind.hpp"

namespace gpcomp::runtime {

enum class PredictStatus : int {
  ok = 0,
  wrong_input_dimension = 1,
  wrong_output_dimension = 2,
  non_finite_input = 3,
  no_variance = 4,  // variance asked of a model exported without Cholesky factors
  out_of_memory = 6,  // predict_batch only: its work buffers could not be allocated
};

const char* predict_status_message(PredictStatus status) noexcept;

class Predictor {
 public:
  explicit Predictor(std::shared_ptr<const Model> model, VarianceKind kind = VarianceKind::latent);

  const Model& model() const { return *model_; }
  std::size_t input_dim() const { return static_cast<std::size_t>(model_->input_dim()); }
  std::size_t output_dim() const { return static_cast<std::size_t>(model_->output_dim()); }

  // x: input_dim() values; mean: output_dim() values; variance: output_dim() values or nullptr.
  PredictStatus predict(const double* x, double* mean, double* variance = nullptr) noexcept;
  // Checked form: sizes must match the model exactly (variance may be empty).
  PredictStatus predict(std::span<const double> x, std::span<double> mean,
                        std::span<double> variance = {}) noexcept;
  // Rows of inputs (B x d) -> rows of means (B x m) and, when given, variances (B x m): the batch
  // path, for evaluation and offline use. Blocks of kBatchRows rows are predicted at once:
  //   K*^T = k(Z, Z*) (N x B), column by column as predict() forms k(z, Z), means K* alpha,
  //   V = L^-1 K*^T by one blocked triangular solve (BLAS-3), var = k(z, z) - |V's column|^2
  // (sparse: T K*^T, panel by panel), on `threads` threads (0 or less: all hardware threads), each
  // block on one thread, so the results do not depend on the thread count. The means are
  // predict()'s, bit for bit; the variances agree with predict()'s to 1e-12 relative to
  // target_scale^2 times the prior variance (the solve's rounding differs). Unlike predict(),
  // it allocates (O(threads kBatchRows N) scratch per call), so it is no real-time path; a
  // failed allocation returns out_of_memory. Every row is checked before any output is
  // written, and the outputs are written only on success.
  static constexpr Eigen::Index kBatchRows = 256;
  PredictStatus predict_batch(const Eigen::Ref<const Eigen::MatrixXd>& inputs, Eigen::Ref<Eigen::MatrixXd> means,
                              int threads = 1) noexcept;
  PredictStatus predict_batch(const Eigen::Ref<const Eigen::MatrixXd>& inputs, Eigen::Ref<Eigen::MatrixXd> means,
                              Eigen::Ref<Eigen::MatrixXd> variances, int threads = 1) noexcept;
  // The same in C order (row after row, as numpy and C hold them), read in place: inputs rows x
  // d, means rows x m, variances rows x m or nullptr for the means only.
  PredictStatus predict_batch(const double* inputs, Eigen::Index rows, double* means, double* variances,
                              int threads = 1) noexcept;

  // Each output's prior variance at x, in output units: prior_o = target_scale_o^2 * k_o(z, z),
  // z = (x - input mean) / input scale: the variance of the latent function before any data. It
  // holds neither the noise (whatever the VarianceKind) nor an explicit basis's term (beta's
  // uncertainty), so a latent predict() approaches it far from the data only without a basis; a
  // confidence weight 1 - var / prior compares the two. Needs no Cholesky factors (a mean-only
  // model has it). x: input_dim() values; prior: output_dim() values. Bad input returns a
  // status, as predict() does, and leaves prior untouched.
  PredictStatus prior_variance(const double* x, double* prior) noexcept;
  PredictStatus prior_variance(std::span<const double> x, std::span<double> prior) noexcept;

 private:
  struct PreparedTerm {
    KernelFamily family = KernelFamily::squared_exponential;
    double signal_variance = 1.0;
    double own = 0.0;               // rq alpha or linear offset
    Eigen::VectorXd inverse_length_scales;  // 1 / l_k, d entries (stationary terms)
    // Stationary terms: Z / l in panels of 16 rows (detail/panel_distances.hpp); linear: Z itself.
    Eigen::MatrixXd inputs;
  };
  struct PreparedOutput {
    std::vector<PreparedTerm> terms;
    std::vector<bool> used_nodes;
    Eigen::Index rows = 0;             // N (exact) or M (sparse): the length of k(z, .)
    Eigen::VectorXd variance_weights;  // sparse: T, stored in row panels
  };

  // The largest N (or M), node count and basis size over the outputs: what scratch is sized for.
  struct Sizes {
    Eigen::Index rows = 1, nodes = 1, basis = 0;
  };
  static Sizes sizes_of(const Model& model);  // validates the model first
  // What predicting one row needs: the single-point path's (scratch_) and each batch thread's.
  struct RowScratch {
    RowScratch(const Model& model, const Sizes& sizes);
    Eigen::VectorXd z;             // the standardised input
    Eigen::VectorXd scaled_z;
    Eigen::VectorXd r2;
    Eigen::MatrixXd node_buffers;  // N x (largest node count)
    Eigen::VectorXd node_scalars;  // k(z, z) per node
    Eigen::VectorXd solve;
    std::optional<BasisEvaluator> basis;  // explicit basis of every output
    Eigen::VectorXd h, r, product;        // h, r, cov r (largest p)
  };
  struct BatchBuffers;

  PredictStatus check(const double* x) const noexcept;
  void standardize(const double* x, RowScratch& s) const noexcept;                     // x -> s.z
  void cross_covariance(std::size_t output, RowScratch& s) const noexcept;             // root = k(z, Z)
  double self_covariance(std::size_t output, RowScratch& s) const noexcept;            // k(z, z)
  // Output o's mean from k = k(z, Z) and its basis row h (p values; unread when p = 0).
  double output_mean(std::size_t output, const double* k, const double* h) const noexcept;
  // Output o's variance from latent = k(z, z) - |L^-1 k|^2 (or the sparse form), k and h.
  double output_variance(std::size_t output, double latent, const double* k, const double* h,
                         RowScratch& s) const noexcept;
  void predict_unchecked(const double* x, double* mean, double* variance, RowScratch& s) const noexcept;
  // Rows [first, first + count) of inputs into the same rows of means (and variances).
  // The caller's rows in either storage order.
  using BatchInputs = Eigen::Map<const Eigen::MatrixXd, 0, Eigen::Stride<Eigen::Dynamic, Eigen::Dynamic>>;
  template <class Write>
  PredictStatus predict_batch_checked(const BatchInputs& inputs, Write&& write, bool want_variance,
                                      int threads) noexcept;
  void predict_block(const BatchInputs& inputs, Eigen::Index first, Eigen::Index count,
                     Eigen::MatrixXd& means, Eigen::MatrixXd* variances, BatchBuffers& buffers) const;
  void predict_blocks(const BatchInputs& inputs, Eigen::MatrixXd& means,
                      Eigen::MatrixXd* variances, int threads) const;

  std::shared_ptr<const Model> model_;
  VarianceKind variance_kind_;
  std::vector<PreparedOutput> prepared_;
  Sizes sizes_;
  RowScratch scratch_;  // sized in the constructor
  Eigen::VectorXd row_mean_;
  Eigen::VectorXd row_variance_;
};

}  // namespace gpcomp::runtime

#ifndef GPCOMP_NO_DEPRECATED_NAMES
// The names before the move to gpcomp::runtime, kept so that consumers do not break.
namespace gpcomp {
using runtime::PredictStatus;
using runtime::predict_status_message;
using runtime::Predictor;
}  // namespace gpcomp
#endif
