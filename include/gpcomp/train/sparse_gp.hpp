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
// computed in parallel over a fixed number of row groups, so the result does not depend on the
// thread count, and no N x N matrix is formed: O(N M^2) time, O(M^2 + threads M block) memory.
//
// The gradient (derived in sparse_gp.cpp) is contracted in a second pass over the blocks against
// dK(U, X)/dtheta, dk(x, x)/dtheta and, once, dK(U, U)/dtheta; with inducing gradients also
// against the derivatives in U. Prediction at x* (see runtime/model.hpp), with v = Lu^-1 k*u:
//   mean = k*u^T alpha,  alpha = Lu^-T Lb^-T c
//   var  = k** - |v|^2 + |Lb^-1 v|^2
// (Lu Lb)(Lu Lb)^T = Kuu + Kuf G^-1 Kfu. B is whitened: its eigenvalues are >= 1, so it stays well
// conditioned when Kuu is not, which is why the model keeps Lb rather than Lu Lb.
#pragma once

#include <string>

#include <Eigen/Core>

#include "gpcomp/train/cholesky.hpp"
#include "gpcomp/runtime/kernel.hpp"
#include "gpcomp/runtime/model.hpp"

namespace gpcomp::train {


struct SparseGpOptions {
  ModelMethod method = ModelMethod::vfe;  // fitc or vfe (others: gpcomp::Error(usage))
  JitterPolicy jitter;          // for Kuu only; B = I + ... needs none
  int threads = 1;              // row groups evaluated concurrently (0: all hardware threads)
  Eigen::Index block_rows = 256;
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
};

// Owns one output's training data and inducing inputs. Not thread-safe itself (it runs its own
// threads): one SparseGp per concurrent fit.
class SparseGp {
 public:
  SparseGp(Kernel kernel, Eigen::MatrixXd inputs, Eigen::VectorXd targets, Eigen::MatrixXd inducing,
           SparseGpOptions options = {});

  const Kernel& kernel() const { return kernel_; }
  Eigen::Index parameter_count() const { return kernel_.parameter_count() + 1; }
  Eigen::Index rows() const { return inputs_.rows(); }
  const Eigen::MatrixXd& inducing() const { return inducing_; }
  void set_inducing(const Eigen::MatrixXd& inducing);
  ModelMethod method() const { return options_.method; }

  // Never throws for numerical trouble: ok = false with the failure text.
  SparseEvaluation objective(const Eigen::Ref<const Eigen::VectorXd>& log_parameters, bool with_gradient,
                             bool with_inducing_gradient = false);

  // alpha and the two factors at theta; throws gpcomp::Error(numerical) on failure.
  SparsePosterior posterior(const Eigen::Ref<const Eigen::VectorXd>& log_parameters);

 private:
  Kernel kernel_;
  Eigen::MatrixXd inputs_;
  Eigen::VectorXd targets_;
  Eigen::MatrixXd inducing_;
  SparseGpOptions options_;
  // Lu, Lb and c of the last successful objective() call, for posterior().
  Eigen::MatrixXd last_lu_, last_lb_;
  Eigen::VectorXd last_c_;
};

// Latent mean and variance at the rows of x from a sparse posterior (standardised units): the
// reference the runtime predictor is tested against.
void sparse_predict(const Kernel& kernel, const Eigen::Ref<const Eigen::VectorXd>& log_parameters,
                    const Eigen::MatrixXd& inducing, const SparsePosterior& posterior, const Eigen::MatrixXd& x,
                    Eigen::VectorXd& mean, Eigen::VectorXd& variance);

}  // namespace gpcomp::train
