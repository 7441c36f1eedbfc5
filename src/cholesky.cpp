#include "gpcomp/cholesky.hpp"

// The _work variants skip LAPACKE's O(N^2) NaN scan of the input; callers check finiteness.
#include <lapacke.h>

#include <cmath>

namespace gpcomp {

bool cholesky_in_place(Eigen::MatrixXd& a) {
  const lapack_int n = static_cast<lapack_int>(a.rows());
  if (n == 0) return true;
  return LAPACKE_dpotrf_work(LAPACK_COL_MAJOR, 'L', n, a.data(), n) == 0;
}

CholeskyReport factorize_with_jitter(const Eigen::MatrixXd& a_lower, double shift,
                                     Eigen::MatrixXd& factor, const JitterPolicy& policy) {
  CholeskyReport report;
  const Eigen::Index n = a_lower.rows();
  if (factor.rows() != n || factor.cols() != n) factor.resize(n, n);
  const double scale = n > 0 ? a_lower.diagonal().mean() + shift : 1.0;
  const double unit = std::isfinite(scale) && scale > 0.0 ? scale : 1.0;
  double jitter = 0.0;
  for (;;) {
    ++report.attempts;
    factor.triangularView<Eigen::Lower>() = a_lower.triangularView<Eigen::Lower>();
    factor.diagonal().array() += shift + jitter;
    if (cholesky_in_place(factor)) {
      report.ok = true;
      report.jitter = jitter;
      return report;
    }
    // On failure, report the largest jitter that was actually tried.
    report.jitter = jitter;
    jitter = jitter == 0.0 ? policy.first_relative * unit : jitter * 10.0;
    if (jitter > policy.max_relative * unit * (1.0 + 1e-12)) return report;
  }
}

bool invert_from_cholesky(Eigen::MatrixXd& factor) {
  const lapack_int n = static_cast<lapack_int>(factor.rows());
  if (n == 0) return true;
  return LAPACKE_dpotri_work(LAPACK_COL_MAJOR, 'L', n, factor.data(), n) == 0;
}

void solve_with_cholesky(const Eigen::MatrixXd& factor, Eigen::Ref<Eigen::MatrixXd> b) {
  const lapack_int n = static_cast<lapack_int>(factor.rows());
  if (n == 0) return;
  LAPACKE_dpotrs_work(LAPACK_COL_MAJOR, 'L', n, static_cast<lapack_int>(b.cols()), factor.data(), n,
                 b.data(), static_cast<lapack_int>(b.outerStride()));
}

}  // namespace gpcomp

extern "C" {
// OpenBLAS's own controls (declared in its cblas.h, which would clash with other BLAS headers).
void openblas_set_num_threads(int num_threads);
int openblas_get_num_threads(void);
}

namespace gpcomp {

int linear_algebra_threads() { return openblas_get_num_threads(); }
void set_linear_algebra_threads(int threads) { openblas_set_num_threads(threads < 1 ? 1 : threads); }

}  // namespace gpcomp
