// Cost of the exact GP's log marginal likelihood (LML) and its full gradient for SE-ARD, beside
// the bare LAPACK Cholesky (dpotrf) of the same Ky = K + s_n^2 I: the yardstick of the issue's
// target (LML + gradient at most 4x the Cholesky at N = 2000, d = 21).
//
// Inputs are standard normal (as after z-scoring), N x d with a fixed seed; the targets are a
// smooth function of the inputs plus noise. Hyperparameters are fixed: signal variance 1, length
// scales sqrt(d) * (0.7 .. 1.3) (so the kernel matrix is neither diagonal nor rank-deficient),
// noise variance 0.1. Each benchmark reuses one ExactGp (its workspaces are warmed up before
// timing), as the optimiser would.
//
// Threads: the kernel passes use ExactGpOptions::threads = $GPCOMP_BENCH_THREADS (default 0, all
// hardware threads); LAPACK/BLAS follow OpenBLAS's own setting (OPENBLAS_NUM_THREADS). For a
// single-threaded comparison run with GPCOMP_BENCH_THREADS=1 OPENBLAS_NUM_THREADS=1.
//
//   BM_Cholesky/N/d        dpotrf of a copy of Ky (the copy is not timed)
//   BM_LmlValue/N/d        K, Cholesky, alpha, LML
//   BM_LmlGradient/N/d     the same plus Ky^-1 (dpotri), W and every gradient component
//   BM_LmlGradientRigidBodyBasis/N/d   BM_LmlGradient with the rbd basis of a 7-joint chain
//       (d = 21: the inputs read as q, dq, ddq), beta integrated out (target: at most 1.1x
//       BM_LmlGradient at N = 2000). The chain has random joint frames and axes; its basis
//       columns are the base parameters plan_rigid_body_basis keeps for joint 1's row (the
//       longest: every body acts on it).
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdlib>
#include <map>
#include <memory>
#include <random>
#include <utility>

#include <Eigen/Geometry>

#include "gpcomp/train/basis.hpp"
#include "gpcomp/train/cholesky.hpp"
#include "gpcomp/train/exact_gp.hpp"
#include "gpcomp/train/rigid_body_basis.hpp"
#include "gpcomp/train/kernel_matrix.hpp"
#include "gpcomp/runtime/kernel.hpp"

namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

constexpr unsigned kSeed = 20240611;

struct Problem {
  gpcomp::runtime::Kernel kernel;
  MatrixXd inputs;
  VectorXd targets;
  VectorXd theta;  // kernel's log parameters, then log noise variance
};

Problem make_problem(Index n, int d) {
  Problem p;
  p.kernel = gpcomp::runtime::Kernel::parse("se_ard", d);
  std::mt19937 rng(kSeed + static_cast<unsigned>(n) * 31u + static_cast<unsigned>(d));
  std::normal_distribution<double> normal;
  p.inputs.resize(n, d);
  for (Index i = 0; i < n; ++i)
    for (Index k = 0; k < d; ++k) p.inputs(i, k) = normal(rng);
  p.targets.resize(n);
  for (Index i = 0; i < n; ++i) {
    p.targets[i] = std::sin(p.inputs(i, 0)) + 0.5 * p.inputs.row(i).tail(d - 1).sum() / std::sqrt(d) +
                   0.3 * normal(rng);
  }
  p.targets = (p.targets.array() - p.targets.mean()) / std::sqrt((p.targets.array() - p.targets.mean()).square().mean());
  std::uniform_real_distribution<double> spread(0.7, 1.3);
  p.theta.resize(p.kernel.parameter_count() + 1);
  p.theta[0] = 0.0;
  for (int k = 0; k < d; ++k) p.theta[1 + k] = std::log(std::sqrt(static_cast<double>(d)) * spread(rng));
  p.theta[p.theta.size() - 1] = std::log(0.1);
  return p;
}

// Built once per (N, d): the N = 4000 inputs are reused by all three benchmarks.
const Problem& problem(Index n, int d) {
  static std::map<std::pair<Index, int>, std::unique_ptr<Problem>> cache;
  auto& slot = cache[{n, d}];
  if (!slot) slot = std::make_unique<Problem>(make_problem(n, d));
  return *slot;
}

void BM_Cholesky(benchmark::State& state) {
  const Index n = state.range(0);
  const int d = static_cast<int>(state.range(1));
  const Problem& p = problem(n, d);
  gpcomp::train::KernelMatrixWorkspace ws;
  const Index kp = p.kernel.parameter_count();
  gpcomp::train::compute_kernel_matrix(p.kernel, p.theta.head(kp), p.inputs, ws);
  MatrixXd ky = gpcomp::train::kernel_matrix(p.kernel, ws);
  ky.diagonal().array() += std::exp(p.theta[kp]);
  MatrixXd work(n, n);
  for (auto _ : state) {
    state.PauseTiming();
    work.triangularView<Eigen::Lower>() = ky.triangularView<Eigen::Lower>();
    state.ResumeTiming();
    if (!gpcomp::train::cholesky_in_place(work)) state.SkipWithError("Ky is not positive definite");
    benchmark::DoNotOptimize(work.data());
    benchmark::ClobberMemory();
  }
}

int bench_threads() {
  const char* text = std::getenv("GPCOMP_BENCH_THREADS");
  return text != nullptr ? std::atoi(text) : 0;
}

void run_lml(benchmark::State& state, bool with_gradient) {
  const Index n = state.range(0);
  const int d = static_cast<int>(state.range(1));
  const Problem& p = problem(n, d);
  gpcomp::train::ExactGpOptions options;
  options.threads = bench_threads();
  gpcomp::train::ExactGp gp(p.kernel, p.inputs, p.targets, options);
  if (!gp.log_marginal_likelihood(p.theta, with_gradient).ok) {  // warm-up: sizes the workspaces
    state.SkipWithError("LML evaluation failed");
    return;
  }
  for (auto _ : state) {
    gpcomp::train::LmlEvaluation e = gp.log_marginal_likelihood(p.theta, with_gradient);
    if (!e.ok || e.jitter != 0.0) state.SkipWithError("LML evaluation failed or needed jitter");
    benchmark::DoNotOptimize(e.value);
    benchmark::DoNotOptimize(e.gradient.data());
  }
}

// H for joint 1 of a random 7-joint chain, on the problem's inputs read as (q, dq, ddq).
MatrixXd rigid_body_basis(const Problem& p) {
  constexpr int joints = 7;
  std::mt19937 rng(kSeed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  gpcomp::train::RigidBodyBasisOptions options;
  for (int j = 0; j < joints; ++j) {
    gpcomp::runtime::RigidBodyJoint joint;
    joint.name = std::string("j").append(std::to_string(j + 1));
    joint.rotation = Eigen::AngleAxisd(1.5 * u(rng), Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized()).toRotationMatrix();
    joint.translation = Eigen::Vector3d(0.3 * u(rng), 0.3 * u(rng), 0.3 * u(rng));
    joint.axis = Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized();
    options.chain.joints.push_back(joint);
  }
  std::vector<std::string> names;
  for (const char* kind : {"q", "dq", "ddq"}) {
    for (int j = 0; j < joints; ++j) names.push_back(std::string(kind) + std::to_string(j + 1));
  }
  options.share = gpcomp::train::RigidBodyBasisOptions::Share::none;
  const gpcomp::train::RigidBodyBasisPlan plan = gpcomp::train::plan_rigid_body_basis(options, names, {"residual1"}, p.inputs, 1);
  gpcomp::runtime::BasisEvaluator evaluator(gpcomp::runtime::BasisFamily::rbd, &plan.basis, p.inputs.cols());
  const auto& columns = plan.output_columns.front();
  return gpcomp::train::basis_matrix(evaluator, static_cast<Index>(columns.size()), 0, columns, 1.0, p.inputs, p.inputs);
}

void BM_LmlGradientRigidBodyBasis(benchmark::State& state) {
  const Problem& p = problem(state.range(0), static_cast<int>(state.range(1)));
  gpcomp::train::ExactGpOptions options;
  options.threads = bench_threads();
  const MatrixXd h = rigid_body_basis(p);
  gpcomp::train::ExactGp gp(p.kernel, p.inputs, p.targets, options, h);
  if (!gp.log_marginal_likelihood(p.theta, true).ok) {
    state.SkipWithError("LML evaluation failed");
    return;
  }
  for (auto _ : state) {
    gpcomp::train::LmlEvaluation e = gp.log_marginal_likelihood(p.theta, true);
    if (!e.ok || e.jitter != 0.0) state.SkipWithError("LML evaluation failed or needed jitter");
    benchmark::DoNotOptimize(e.value);
    benchmark::DoNotOptimize(e.gradient.data());
  }
  state.counters["p"] = static_cast<double>(h.cols());
}

void BM_LmlValue(benchmark::State& state) { run_lml(state, false); }
void BM_LmlGradient(benchmark::State& state) { run_lml(state, true); }

void sizes(benchmark::internal::Benchmark* b) {
  for (const int n : {500, 1000, 2000, 4000}) {
    for (const int d : {3, 21}) b->Args({n, d});
  }
  b->ArgNames({"N", "d"})->Unit(benchmark::kMillisecond)->UseRealTime();
}

BENCHMARK(BM_Cholesky)->Apply(sizes);
BENCHMARK(BM_LmlValue)->Apply(sizes);
BENCHMARK(BM_LmlGradient)->Apply(sizes);
BENCHMARK(BM_LmlGradientRigidBodyBasis)->Args({500, 21})->Args({2000, 21})->ArgNames({"N", "d"})->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
