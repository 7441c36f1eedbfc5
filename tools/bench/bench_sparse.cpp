// Cost of one sparse objective evaluation (value and full hyperparameter gradient) for SE-ARD,
// VFE and FITC, on the sizes of issue 6: N = 44,484 rows, d = 21 (the SARCOS size), M = 512
// inducing inputs, and smaller N and M for the scaling. The dominant cost is O(N M^2) of BLAS-3
// (two triangular solves, one symmetric rank-k update and one matrix product per block of rows).
//
// Inputs standard normal (as after z-scoring), targets a smooth function plus noise, inducing
// inputs the first M rows; hyperparameters fixed (length scales sqrt(d) * (0.7 .. 1.3)).
// Threads over row groups: $GPCOMP_BENCH_THREADS (default 0, all hardware threads); BLAS
// single-threaded inside, as in fit_gp.
//
//   BM_SparseValue/N/M/method      objective only (one pass over the blocks)
//   BM_SparseGradient/N/M/method   objective and gradient (two passes)
//   BM_SparseInducing/N/M/method   objective, gradient and the gradient in the inducing inputs
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdlib>
#include <map>
#include <memory>
#include <random>
#include <tuple>

#include "gpcomp/train/cholesky.hpp"
#include "gpcomp/train/sparse_gp.hpp"

namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

constexpr int kDim = 21;

int bench_threads() {
  const char* env = std::getenv("GPCOMP_BENCH_THREADS");
  return env != nullptr ? std::atoi(env) : 0;
}

struct Problem {
  std::unique_ptr<gpcomp::train::SparseGp> gp;
  VectorXd theta;
};

Problem& problem(Index n, Index m, int method) {
  static std::map<std::tuple<Index, Index, int>, Problem> cache;
  Problem& p = cache[{n, m, method}];
  if (p.gp) return p;
  const gpcomp::runtime::Kernel kernel = gpcomp::runtime::Kernel::parse("se_ard", kDim);
  std::mt19937 rng(20261215u + static_cast<unsigned>(n));
  std::normal_distribution<double> normal;
  MatrixXd x(n, kDim);
  for (Index i = 0; i < n; ++i)
    for (Index k = 0; k < kDim; ++k) x(i, k) = normal(rng);
  VectorXd y(n);
  for (Index i = 0; i < n; ++i) y[i] = std::sin(x(i, 0)) + 0.5 * x.row(i).tail(kDim - 1).sum() / std::sqrt(kDim) + 0.3 * normal(rng);
  std::uniform_real_distribution<double> spread(0.7, 1.3);
  p.theta.resize(kernel.parameter_count() + 1);
  p.theta[0] = 0.0;
  for (int k = 0; k < kDim; ++k) p.theta[1 + k] = std::log(std::sqrt(static_cast<double>(kDim)) * spread(rng));
  p.theta[p.theta.size() - 1] = std::log(0.1);
  gpcomp::train::SparseGpOptions options;
  options.method = method == 0 ? gpcomp::runtime::ModelMethod::vfe : gpcomp::runtime::ModelMethod::fitc;
  options.threads = bench_threads();
  const MatrixXd u = x.topRows(m);
  p.gp = std::make_unique<gpcomp::train::SparseGp>(kernel, std::move(x), std::move(y), u, options);
  return p;
}

void run(benchmark::State& state, bool gradient, bool inducing) {
  const gpcomp::train::SingleThreadedLinearAlgebra single;  // threads over row groups, as in fit_gp
  Problem& p = problem(state.range(0), state.range(1), static_cast<int>(state.range(2)));
  for (auto _ : state) {
    const gpcomp::train::SparseEvaluation e = p.gp->objective(p.theta, gradient, inducing);
    if (!e.ok) state.SkipWithError(e.failure.c_str());
    benchmark::DoNotOptimize(e.value);
  }
  state.SetLabel(state.range(2) == 0 ? "vfe" : "fitc");
}

void BM_SparseValue(benchmark::State& state) { run(state, false, false); }
void BM_SparseGradient(benchmark::State& state) { run(state, true, false); }
void BM_SparseInducing(benchmark::State& state) { run(state, true, true); }

void sizes(benchmark::internal::Benchmark* b) {
  for (const auto& [n, m] : {std::pair<Index, Index>{44484, 512}, {44484, 256}, {20000, 256}, {20000, 1024}}) {
    for (int method : {0, 1}) b->Args({n, m, method});
  }
  b->Unit(benchmark::kMillisecond)->UseRealTime();
}

BENCHMARK(BM_SparseValue)->Apply(sizes);
BENCHMARK(BM_SparseGradient)->Apply(sizes);
BENCHMARK(BM_SparseInducing)->Args({44484, 512, 0})->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
