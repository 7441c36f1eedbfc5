// Sparse GPs with M inducing inputs U: FITC (Snelson & Ghahramani 2006) and VFE (Titsias 2009).
//
// On standardised inputs X (N x d) and targets y, with Kuu = K(U, U) + jitter I = Lu Lu^T,
// Kuf = K(U, X), A = Lu^-1 Kuf, Qff = A^T A, qff_i = |A_:i|^2, kff_i = k(x_i, x_i):
//   G    = diag(g),  g_i = s_n^2 (VFE)  or  s_n^2 + kff_i - qff_i (FITC)
//   B    = I + A G^-1 A^T = Lb Lb^T,   c = Lb^-1 A G^-1 y
//   F    = log N(y | 0, Qff + G)
//        = -1/2 (y^T G^-1 y - c^T c) - 1/2 sum log g_i - sum log (Lb)_jj - N/2 log 2 pi
//   VFE subtracts the trace term 1/(2 s_n^2) sum (kff_i - qff_i); its F is a lower bound on the
//   exact LML, equal to it when U = X. FITC's F is the LML of a different (FITC) model.
// Everything is a sum over blocks of data rows (A_b G_b^-1 A_b^T, A_b G_b^-1 y_b and scalars),
// computed in parallel over the row groups of row_split.hpp and added in group order, so the
// result does not depend on the thread count or on how many processes hold the rows, and no
// N x N matrix is formed: O(N M^2) time, O(M^2 threads + threads M block) memory in one process
// (O(M^2) per group held when split, until the groups' sums are chained in order).
// Split over K processes (SparseGpOptions::split), each process holds its groups' rows and every
// evaluation is collective; theta and U are process 0's (broadcast).
//
// The gradient (its derivation is in the implementation) is contracted in a second pass over the blocks against
// dK(U, X)/dtheta, dk(x, x)/dtheta and, once, dK(U, U)/dtheta; with inducing gradients also
// against the derivatives in U. Prediction at x* (see runtime/model.hpp), with v = Lu^-1 k*u:
//   mean = k*u^T alpha,  alpha = Lu^-T Lb^-T c
//   var  = k** - |v|^2 + |Lb^-1 v|^2
// (Lu Lb)(Lu Lb)^T = Kuu + Kuf G^-1 Kfu. B is whitened: its eigenvalues are >= 1, so it stays well
// conditioned when Kuu is not, which is why the model keeps Lb rather than Lu Lb.
//
// With explicit basis columns H (N x p, basis.hpp), beta integrated out: Sigma = Qff + G takes
// Ky's place in R&W eq. 2.43 (basis.hpp's integrate_basis), with
//   H^T Sigma^-1 H = H^T G^-1 H - Ch^T Ch,  H^T Sigma^-1 y = H^T G^-1 y - Ch^T c,  Ch = Lb^-1 A G^-1 H
// (the blocks add up H^T G^-1 H, A G^-1 H and H^T G^-1 y in the same pass), and c becomes
// Lb^-1 A G^-1 (y - H beta_mean). The gradient keeps its form with R = Sigma^-1 (y - H beta)(...)^T
// + V V^T - Sigma^-1, V = Sigma^-1 H R_A^-T (A = R_A R_A^T): every vector the data term carried is
// now a matrix of 1 + p columns. Prediction adds h*^T beta_mean to the mean and
// r^T A^-1 r to the variance, r = h* - S^T k(U, x*), S = Kuu^-1 Kuf Sigma^-1 H = Lu^-T Lb^-T Ch.
#pragma once

#include <string>

#include <Eigen/Core>

#include "gpcomp/train/basis.hpp"
#include "gpcomp/train/cholesky.hpp"
#include "gpcomp/train/row_split.hpp"
#include "gpcomp/runtime/kernel.hpp"
#include "gpcomp/runtime/model.hpp"

namespace gpcomp::train {


struct SparseGpOptions {
  runtime::ModelMethod method = runtime::ModelMethod::vfe;  // fitc or vfe (others: gpcomp::Error(usage))
  JitterPolicy jitter;          // for Kuu only; B = I + ... needs none
  BasisPrior basis_prior;       // used when the GP has basis columns
  int threads = 1;              // row groups evaluated concurrently (0: all hardware threads)
  Eigen::Index block_rows = kDefaultBlockRows;
  const RowSplit* split = nullptr;  // not owned; nullptr: this process holds every row
};

struct SparseEvaluation {
  bool ok = false;
  double value = 0.0;                  // F: VFE bound or FITC log marginal likelihood
  Eigen::VectorXd gradient;            // dF/dtheta (kernel, then log noise), when asked for
  Eigen::MatrixXd inducing_gradient;   // dF/dU (M x d), when asked for
  double jitter = 0.0;                 // added to Kuu's diagonal
  std::string failure;
};

struct SparsePosterior {
  Eigen::VectorXd alpha;                // M entries
  Eigen::MatrixXd inducing_cholesky;    // Lu, lower
  Eigen::MatrixXd posterior_cholesky;   // Lb (B = I + A G^-1 A^T = Lb Lb^T), lower
  double jitter = 0.0;
  double objective = 0.0;
  BasisPosterior basis;         // empty without a basis
  Eigen::MatrixXd basis_solve;  // S = Kuu^-1 Kuf Sigma^-1 H (M x p)
};

// Owns one output's training data and inducing inputs. Not thread-safe itself (it runs its own
// threads): one SparseGp per concurrent fit.
class SparseGp {
 public:
  // basis: H (N x p), one row per input row; none when empty. Split over processes, the inputs,
  // targets and basis are this process's rows (owned_groups), and construction is collective.
  SparseGp(runtime::Kernel kernel, Eigen::MatrixXd inputs, Eigen::VectorXd targets, Eigen::MatrixXd inducing,
           SparseGpOptions options = {}, Eigen::MatrixXd basis = {});

  const runtime::Kernel& kernel() const { return kernel_; }
  Eigen::Index parameter_count() const { return kernel_.parameter_count() + 1; }
  Eigen::Index rows() const { return total_rows_; }  // N, over every process
  const Eigen::MatrixXd& inducing() const { return inducing_; }
  void set_inducing(const Eigen::MatrixXd& inducing);
  runtime::ModelMethod method() const { return options_.method; }

  // Never throws for numerical trouble: ok = false with the failure text.
  SparseEvaluation objective(const Eigen::Ref<const Eigen::VectorXd>& log_parameters, bool with_gradient,
                             bool with_inducing_gradient = false);

  // alpha and the two factors at theta; throws gpcomp::Error(numerical) on failure.
  SparsePosterior posterior(const Eigen::Ref<const Eigen::VectorXd>& log_parameters);

  // What the data say about beta at theta (basis.hpp): H^T Sigma^-1 H, H^T Sigma^-1 y and the
  // objective without the basis. Throws gpcomp::Error(numerical) like posterior().
  BasisEvidence basis_evidence(const Eigen::Ref<const Eigen::VectorXd>& log_parameters);

  const Eigen::MatrixXd& basis() const { return basis_; }
  const Eigen::VectorXd& targets() const { return targets_; }
  const Eigen::MatrixXd& inputs() const { return inputs_; }
  const SparseGpOptions& options() const { return options_; }

 private:
  // objective() at process 0's theta and U (already broadcast), on this process's rows.
  SparseEvaluation evaluate(const Eigen::VectorXd& theta, bool with_gradient, bool with_inducing_gradient,
                            const RowSplit& split);

  runtime::Kernel kernel_;
  Eigen::MatrixXd inputs_;
  Eigen::VectorXd targets_;
  Eigen::MatrixXd inducing_;
  SparseGpOptions options_;
  Eigen::MatrixXd basis_;  // H
  Eigen::Index total_rows_ = 0;
  // Of the last successful objective() call, for posterior() and basis_evidence(): Lu, Lb, c,
  // and with a basis Ch = Lb^-1 A G^-1 H, beta's integral and the evidence before the prior.
  Eigen::MatrixXd last_lu_, last_lb_;
  Eigen::VectorXd last_c_;
  Eigen::MatrixXd last_ch_;
  BasisIntegral last_integral_;
  BasisEvidence last_evidence_;
  bool evidence_ready_ = false;  // last_evidence_ belongs to the last objective() call
};

// Latent mean and variance at the rows of x from a sparse posterior (standardised units): the
// reference the runtime predictor is tested against.
void sparse_predict(const runtime::Kernel& kernel, const Eigen::Ref<const Eigen::VectorXd>& log_parameters,
                    const Eigen::MatrixXd& inducing, const SparsePosterior& posterior, const Eigen::MatrixXd& x,
                    Eigen::VectorXd& mean, Eigen::VectorXd& variance);

}  // namespace gpcomp::train
