// Cholesky factorisation of an N x N kernel matrix: ScaLAPACK's pdpotrf on a 1 x P process grid
// (block-cyclic, NB x NB blocks) against LAPACK's dpotrf on one process. The planning number of
// issue 17, part 3: what a distributed exact GP would pay per factorisation.
//
//   mpirun -np P scalapack_potrf [N] [NB]        (default N = 8000, NB = 128)
//
// The matrix is an SE kernel on N points of a line plus 0.1 I (well conditioned), filled by each
// rank for the entries it owns. Rank 0 also factorises the whole matrix with LAPACKE_dpotrf when
// P = 1. Prints one line: P, N, NB, seconds, GFLOP/s (N^3 / 3 flops), log det (sum 2 log L_ii),
// and for P = 1 the LAPACK time and the two log dets' relative difference. Exit 1 on failure.
// Build and run: tools/bench/scalapack_potrf.sh (not part of the test command).
#include <mpi.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include <lapacke.h>

extern "C" {
void Cblacs_pinfo(int* rank, int* processes);
void Cblacs_get(int context, int what, int* value);
void Cblacs_gridinit(int* context, const char* order, int rows, int cols);
void Cblacs_gridinfo(int context, int* rows, int* cols, int* row, int* col);
void Cblacs_gridexit(int context);
int numroc_(const int* n, const int* nb, const int* iproc, const int* isrcproc, const int* nprocs);
void descinit_(int* desc, const int* m, const int* n, const int* mb, const int* nb, const int* irsrc, const int* icsrc,
               const int* context, const int* lld, int* info);
void pdpotrf_(const char* uplo, const int* n, double* a, const int* ia, const int* ja, const int* desc, int* info);
}

namespace {

double entry(long i, long j, long n) {
  const double scale = 10.0 / static_cast<double>(n);  // points on [0, 10), length scale 1
  const double d = static_cast<double>(i - j) * scale;
  return std::exp(-0.5 * d * d) + (i == j ? 0.1 : 0.0);
}

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  const int n = argc > 1 ? std::atoi(argv[1]) : 8000;
  const int nb = argc > 2 ? std::atoi(argv[2]) : 128;
  int rank = 0, processes = 1;
  Cblacs_pinfo(&rank, &processes);
  int context = 0;
  Cblacs_get(-1, 0, &context);
  Cblacs_gridinit(&context, "Row", 1, processes);  // 1 x P: each rank holds block columns
  int grid_rows = 0, grid_cols = 0, my_row = 0, my_col = 0;
  Cblacs_gridinfo(context, &grid_rows, &grid_cols, &my_row, &my_col);

  const int zero = 0;
  const int local_rows = numroc_(&n, &nb, &my_row, &zero, &grid_rows);
  const int local_cols = numroc_(&n, &nb, &my_col, &zero, &grid_cols);
  const int lld = local_rows > 1 ? local_rows : 1;
  int desc[9];
  int info = 0;
  descinit_(desc, &n, &n, &nb, &nb, &zero, &zero, &context, &lld, &info);
  std::vector<double> local(static_cast<std::size_t>(lld) * static_cast<std::size_t>(local_cols));
  for (int lj = 0; lj < local_cols; ++lj) {  // local column lj -> global column (block-cyclic)
    const long gj = (static_cast<long>(lj / nb) * grid_cols + my_col) * nb + lj % nb;
    for (int li = 0; li < local_rows; ++li) {
      const long gi = (static_cast<long>(li / nb) * grid_rows + my_row) * nb + li % nb;
      local[static_cast<std::size_t>(lj) * lld + li] = entry(gi, gj, n);
    }
  }
  MPI_Barrier(MPI_COMM_WORLD);
  const auto start = std::chrono::steady_clock::now();
  const int one = 1;
  pdpotrf_("L", &n, local.data(), &one, &one, desc, &info);
  MPI_Barrier(MPI_COMM_WORLD);
  const double pd_seconds = seconds_since(start);
  int failed = info != 0;
  // log det from the diagonal entries each rank owns.
  double log_det = 0.0;
  for (int lj = 0; lj < local_cols; ++lj) {
    const long gj = (static_cast<long>(lj / nb) * grid_cols + my_col) * nb + lj % nb;
    for (int li = 0; li < local_rows; ++li) {
      const long gi = (static_cast<long>(li / nb) * grid_rows + my_row) * nb + li % nb;
      if (gi == gj) log_det += 2.0 * std::log(local[static_cast<std::size_t>(lj) * lld + li]);
    }
  }
  double total_log_det = 0.0;
  int any_failed = 0;
  MPI_Reduce(&log_det, &total_log_det, 1, MPI_DOUBLE, MPI_SUM, 0, MPI_COMM_WORLD);
  MPI_Reduce(&failed, &any_failed, 1, MPI_INT, MPI_MAX, 0, MPI_COMM_WORLD);
  if (rank == 0) {
    const double gflops = static_cast<double>(n) * n * n / 3.0 / pd_seconds * 1e-9;
    std::printf("pdpotrf P=%d N=%d NB=%d: %.3f s, %.1f GFLOP/s, log det %.10e%s\n", processes, n, nb, pd_seconds, gflops,
                total_log_det, any_failed ? " (FAILED)" : "");
    if (processes == 1) {
      std::vector<double> full(static_cast<std::size_t>(n) * n);
      for (long j = 0; j < n; ++j) {
        for (long i = 0; i < n; ++i) full[static_cast<std::size_t>(j) * n + i] = entry(i, j, n);
      }
      const auto lapack_start = std::chrono::steady_clock::now();
      const int lapack_info = LAPACKE_dpotrf(LAPACK_COL_MAJOR, 'L', n, full.data(), n);
      const double lapack_seconds = seconds_since(lapack_start);
      double lapack_log_det = 0.0;
      for (long i = 0; i < n; ++i) lapack_log_det += 2.0 * std::log(full[static_cast<std::size_t>(i) * n + i]);
      const double difference = std::abs(lapack_log_det - total_log_det) / std::abs(lapack_log_det);
      std::printf("dpotrf (LAPACK) N=%d: %.3f s, %.1f GFLOP/s, log det relative difference %.1e\n", n, lapack_seconds,
                  static_cast<double>(n) * n * n / 3.0 / lapack_seconds * 1e-9, difference);
      any_failed |= lapack_info != 0 || !(difference < 1e-10);
    }
  }
  Cblacs_gridexit(context);
  MPI_Bcast(&any_failed, 1, MPI_INT, 0, MPI_COMM_WORLD);
  MPI_Finalize();
  return any_failed ? 1 : 0;
}
