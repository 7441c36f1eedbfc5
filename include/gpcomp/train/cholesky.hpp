// Cholesky factorisation with a jitter that grows only when it must (LAPACK from OpenBLAS).
//
// factorize_with_jitter computes the lower factor L of  A + (shift + jitter) I = L L^T  from the
// lower triangle of A. The jitter starts at zero; only if LAPACK reports that the matrix is not
// positive definite does it become first_relative * mean(diag A) and grow tenfold per attempt, up
// to max_relative * mean(diag A). The jitter used is returned so callers can report it.
#pragma once

#include <Eigen/Core>

namespace gpcomp::train {

struct JitterPolicy {
  double first_relative = 1e-10;
  double max_relative = 1e-4;
};

struct CholeskyReport {
  bool ok = false;
  double jitter = 0.0;  // added to the diagonal on top of `shift`
  int attempts = 0;
};

// a_lower: symmetric matrix, lower triangle read. factor: output, lower triangle holds L
// (strict upper left as it was). Never throws; report.ok says whether it succeeded.
CholeskyReport factorize_with_jitter(const Eigen::MatrixXd& a_lower, double shift,
                                     Eigen::MatrixXd& factor, const JitterPolicy& policy = {});

// In place: from the lower Cholesky factor L, the lower triangle of (L L^T)^-1 (LAPACK dpotri).
bool invert_from_cholesky(Eigen::MatrixXd& factor);

// In place: b <- (L L^T)^-1 b (LAPACK dpotrs), for one or more right-hand sides.
void solve_with_cholesky(const Eigen::MatrixXd& factor, Eigen::Ref<Eigen::MatrixXd> b);

// Lower triangle of c <- scale * a a^T (BLAS dsyrk, about n^2 k flops for a of n x k); c is
// resized to n x n if needed and its strict upper triangle is left as it was.
void symmetric_rank_k_lower(const Eigen::MatrixXd& a, double scale, Eigen::MatrixXd& c);

// Lower triangle of c <- scale * a a^T + beta * c (BLAS dsyrk); c must be rows(a) x rows(a)
// when beta != 0, and is resized otherwise.
void symmetric_rank_k_update_lower(const Eigen::Ref<const Eigen::MatrixXd>& a, double scale, double beta,
                                   Eigen::MatrixXd& c);

// In place: b <- L^-1 b, or L^-T b when transpose (BLAS dtrsm), L lower triangular.
void triangular_solve_lower(const Eigen::MatrixXd& lower, bool transpose, Eigen::Ref<Eigen::MatrixXd> b);

// c <- scale * a b + beta * c (BLAS dgemm); c must already have the right shape.
void matrix_product(const Eigen::Ref<const Eigen::MatrixXd>& a, const Eigen::Ref<const Eigen::MatrixXd>& b,
                    double scale, double beta, Eigen::Ref<Eigen::MatrixXd> c);

// Lower Cholesky factor of the lower triangle of a, in place (LAPACK dpotrf). Returns false if a
// is not positive definite. The bare factorisation, used by the benchmarks as the yardstick.
bool cholesky_in_place(Eigen::MatrixXd& a);

}  // namespace gpcomp::train

namespace gpcomp::train {
// Threads OpenBLAS may use inside one LAPACK call (process-wide setting of the BLAS library).
int linear_algebra_threads();
void set_linear_algebra_threads(int threads);

// While at least one of these lives, BLAS runs single-threaded; the last one to go restores the
// thread count the first one found. Nests and overlaps safely across threads, so concurrent fits
// (gp-cv runs several) cannot switch BLAS back under one another.
class SingleThreadedLinearAlgebra {
 public:
  SingleThreadedLinearAlgebra();
  ~SingleThreadedLinearAlgebra();
  SingleThreadedLinearAlgebra(const SingleThreadedLinearAlgebra&) = delete;
  SingleThreadedLinearAlgebra& operator=(const SingleThreadedLinearAlgebra&) = delete;
};
}  // namespace gpcomp::train
