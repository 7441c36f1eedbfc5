#include "gpcomp/train/cholesky.hpp"

// The _work variants skip LAPACKE's O(N^2) NaN scan of the input; callers check finiteness.
#include <lapacke.h>

#include <cmath>
#include <mutex>

extern "C" {
// BLAS symmetric rank-k update, as OpenBLAS exports it (its f77blas.h has the same prototype,
// without Fortran's hidden string lengths, which OpenBLAS does not read).
void dsyrk_(const char* uplo, const char* trans, const lapack_int* n, const lapack_int* k, const double* alpha,
            const double* a, const lapack_int* lda, const double* beta, double* c, const lapack_int* ldc);
void dtrsm_(const char* side, const char* uplo, const char* transa, const char* diag, const lapack_int* m,
            const lapack_int* n, const double* alpha, const double* a, const lapack_int* lda, double* b,
            const lapack_int* ldb);
void dgemm_(const char* transa, const char* transb, const lapack_int* m, const lapack_int* n, const lapack_int* k,
            const double* alpha, const double* a, const lapack_int* lda, const double* b, const lapack_int* ldb,
            const double* beta, double* c, const lapack_int* ldc);
}

namespace gpcomp::train {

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

void symmetric_rank_k_lower(const Eigen::MatrixXd& a, double scale, Eigen::MatrixXd& c) {
  symmetric_rank_k_update_lower(a, scale, 0.0, c);
}

void symmetric_rank_k_update_lower(const Eigen::Ref<const Eigen::MatrixXd>& a, double scale, double beta,
                                   Eigen::MatrixXd& c) {
  const lapack_int n = static_cast<lapack_int>(a.rows());
  const lapack_int k = static_cast<lapack_int>(a.cols());
  if (c.rows() != a.rows() || c.cols() != a.rows()) c.resize(a.rows(), a.rows());
  if (n == 0) return;
  if (k == 0) {
    if (beta == 0.0) c.triangularView<Eigen::Lower>().setZero();
    if (beta != 0.0 && beta != 1.0) c.triangularView<Eigen::Lower>() *= beta;
    return;
  }
  const char uplo = 'L', trans = 'N';
  const lapack_int lda = static_cast<lapack_int>(a.outerStride()), ldc = static_cast<lapack_int>(c.outerStride());
  dsyrk_(&uplo, &trans, &n, &k, &scale, a.data(), &lda, &beta, c.data(), &ldc);
}

void triangular_solve_lower(const Eigen::MatrixXd& lower, bool transpose, Eigen::Ref<Eigen::MatrixXd> b) {
  const lapack_int m = static_cast<lapack_int>(b.rows()), n = static_cast<lapack_int>(b.cols());
  if (m == 0 || n == 0) return;
  const char side = 'L', uplo = 'L', trans = transpose ? 'T' : 'N', diag = 'N';
  const double one = 1.0;
  const lapack_int lda = static_cast<lapack_int>(lower.outerStride()), ldb = static_cast<lapack_int>(b.outerStride());
  dtrsm_(&side, &uplo, &trans, &diag, &m, &n, &one, lower.data(), &lda, b.data(), &ldb);
}

void matrix_product(const Eigen::Ref<const Eigen::MatrixXd>& a, const Eigen::Ref<const Eigen::MatrixXd>& b,
                    double scale, double beta, Eigen::Ref<Eigen::MatrixXd> c) {
  const lapack_int m = static_cast<lapack_int>(a.rows()), n = static_cast<lapack_int>(b.cols()),
                   k = static_cast<lapack_int>(a.cols());
  if (m == 0 || n == 0) return;
  if (k == 0) {
    c *= beta;
    return;
  }
  const char no = 'N';
  const lapack_int lda = static_cast<lapack_int>(a.outerStride()), ldb = static_cast<lapack_int>(b.outerStride()),
                   ldc = static_cast<lapack_int>(c.outerStride());
  dgemm_(&no, &no, &m, &n, &k, &scale, a.data(), &lda, b.data(), &ldb, &beta, c.data(), &ldc);
}

}  // namespace gpcomp::train

extern "C" {
// OpenBLAS's own controls (declared in its cblas.h, which would clash with other BLAS headers).
void openblas_set_num_threads(int num_threads);
int openblas_get_num_threads(void);
}

namespace gpcomp::train {

int linear_algebra_threads() { return openblas_get_num_threads(); }
void set_linear_algebra_threads(int threads) { openblas_set_num_threads(threads < 1 ? 1 : threads); }

namespace {
std::mutex single_threaded_mutex;
int single_threaded_holders = 0;
int threads_before_single = 1;
}  // namespace

SingleThreadedLinearAlgebra::SingleThreadedLinearAlgebra() {
  const std::lock_guard lock(single_threaded_mutex);
  if (single_threaded_holders++ == 0) {
    threads_before_single = linear_algebra_threads();
    set_linear_algebra_threads(1);
  }
}

SingleThreadedLinearAlgebra::~SingleThreadedLinearAlgebra() {
  const std::lock_guard lock(single_threaded_mutex);
  if (--single_threaded_holders == 0) set_linear_algebra_threads(threads_before_single);
}

}  // namespace gpcomp::train
