// Single-point prediction time of gpcomp::runtime::Predictor, SE-ARD kernel, one output:
//   BM_PredictMean/N/d          mean only                 (target: N = 1000, d = 21 <= 5 us)
//   BM_PredictMeanVariance/N/d  mean + latent variance    (target: N = 1000 <= 150 us)
//   BM_SparsePredictMean/M/d, BM_SparsePredictMeanVariance/M/d: the same for a VFE model with M
//       inducing inputs (target: M = 512, d = 21, with variance <= 20 us), fitted by fit_gp on 4 M
//       rows of the same data at its data-driven start (optimizer "none")
// for N = 250, 500, 1000, 2000 training rows and d = 3, 6, 21 inputs. The models are built at
// fixed hyperparameters (no optimisation: prediction cost does not depend on their values) from
// deterministic random data, through ExactGp::posterior, exactly as fit_gp stores them.
//   BM_BasisPredictMean/N/d/basis, BM_BasisPredictMeanVariance/N/d/basis: the exact problem with
//       an explicit basis (0 none, 1 linear), fitted by fit_gp at its data-driven start
//   BM_PredictBatch/N/d/variance/threads, BM_SparsePredictBatch/M/d/variance/threads: one
//       predict_batch call on 10,000 rows (the same N = 1000 or M = 512 models), mean only (0) or
//       mean + latent variance (1), on 1 or 2 threads (targets, N = 1000, d = 21, 2 threads:
//       mean + variance <= 150 ms and <= 2x the floor of its L^-1 K*^T solve)
//   BM_RigidBodyBasisPredictMean/outputs/basis: an SE-ARD model of N = 1000 rows on the 18
//       inputs (q, dq, ddq) of the UR5e (datasets/urdf/ur5e.urdf), with (basis 1) or without
//       (0) the rbd basis shared by its outputs (1: joint 1 alone, or 6: every joint); mean only
//       (target: 6-DOF rbd basis plus the GP mean, N = 1000, at most 10 us per point)
//
// Two extra modes, handled before Google Benchmark sees the command line:
//   bench_predict --export-model=PATH --rows=N --dims=D
//       writes the model that BM_*/N/D uses to PATH (a gpcomp model file) and prints one JSON
//       object to stdout: a raw test input "x" and gpcomp's "mean", "latent_variance" and
//       "observation_variance" there. tools/bench/compare_sklearn_predict.py rebuilds the same GP
//       in scikit-learn from the file and checks it against these numbers.
//   bench_predict --write-fixture=PATH
//       writes the small fitted model of tests/data/c_api_model.json (used by the C API test and
//       the ctypes example): 40 rows of a synthetic 3-input, 2-output function, fitted with
//       fit_gp (nlopt:lbfgs, LML). The inputs and outputs are described in tests/test_c_api.c.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "gpcomp/dynamics/nominal_model.hpp"
#include "gpcomp/train/dataset.hpp"
#include "gpcomp/train/exact_gp.hpp"
#include "gpcomp/train/fit.hpp"
#include "gpcomp/runtime/kernel.hpp"
#include "gpcomp/runtime/model.hpp"
#include "gpcomp/runtime/model_io.hpp"
#include "gpcomp/runtime/predictor.hpp"
#include "gpcomp/train/standardization.hpp"
#include "random_matrix.hpp"

namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

constexpr int kTestPoints = 16;  // the timed loop cycles through these inputs

using gpcomp::bench::random_normal;

struct BenchProblem {
  std::shared_ptr<const gpcomp::runtime::Model> model;
  MatrixXd test_inputs;  // kTestPoints x d, raw units
};

// Raw inputs x = centre + spread * z with z ~ N(0, I); y = sum_k sin(z_k) / sqrt(d) + noise.
// Hyperparameters (standardised units): signal variance 1, every length scale sqrt(d) (so that
// points at typical distances are correlated whatever d), noise variance 0.01.
BenchProblem make_problem(Index n, Index d) {
  std::mt19937_64 rng(1000003ULL * static_cast<unsigned long long>(n) + static_cast<unsigned long long>(d));
  const MatrixXd z = random_normal(n, d, rng);
  VectorXd centre(d), spread(d);
  for (Index k = 0; k < d; ++k) {
    centre[k] = 0.5 * static_cast<double>(k) - 1.0;
    spread[k] = 1.0 + 0.25 * static_cast<double>(k % 4);
  }
  MatrixXd raw(n, d);
  for (Index i = 0; i < n; ++i) raw.row(i) = (centre + spread.cwiseProduct(z.row(i).transpose())).transpose();
  VectorXd y = z.array().sin().rowwise().sum() / std::sqrt(static_cast<double>(d));
  y += 0.1 * random_normal(n, 1, rng).col(0);

  auto model = std::make_shared<gpcomp::runtime::Model>();
  for (Index k = 0; k < d; ++k) model->input_names.push_back(std::string("x").append(std::to_string(k)));
  model->input_standardization = gpcomp::train::fit_standardization(raw);
  model->training_inputs = gpcomp::train::standardize(raw, model->input_standardization);
  const gpcomp::runtime::Standardization ts = gpcomp::train::fit_standardization(y);
  const VectorXd ys = gpcomp::train::standardize(y, ts).col(0);

  const gpcomp::runtime::Kernel kernel = gpcomp::runtime::Kernel::parse("se_ard", static_cast<int>(d));
  VectorXd theta(kernel.parameter_count() + 1);
  theta[0] = 0.0;
  theta.segment(1, d).setConstant(0.5 * std::log(static_cast<double>(d)));
  theta[d + 1] = std::log(0.01);
  gpcomp::train::ExactGp gp(kernel, model->training_inputs, ys);
  const gpcomp::train::ExactPosterior post = gp.posterior(theta);

  gpcomp::runtime::OutputModel out;
  out.name = "y";
  out.kernel = kernel;
  out.log_parameters = theta;
  out.target_mean = ts.mean[0];
  out.target_scale = ts.scale[0];
  out.alpha = post.alpha;
  out.cholesky = post.cholesky;
  out.jitter = post.jitter;
  out.log_marginal_likelihood = post.log_marginal_likelihood;
  model->outputs.push_back(std::move(out));
  model->provenance.tool = "bench_predict";
  model->provenance.dataset.rows = n;

  BenchProblem p;
  p.model = std::move(model);
  p.test_inputs.resize(kTestPoints, d);
  const MatrixXd zt = random_normal(kTestPoints, d, rng);
  for (Index i = 0; i < kTestPoints; ++i) {
    p.test_inputs.row(i) = (centre + spread.cwiseProduct(zt.row(i).transpose())).transpose();
  }
  return p;
}

// The exact problem's data (n rows: raw inputs, y = sum_k sin(z_k) / sqrt(d) + noise) refitted
// by fit_gp with `options` at its data-driven start (optimizer "none").
BenchProblem refit_problem(Index n, Index d, gpcomp::train::FitOptions options) {
  BenchProblem exact = make_problem(n, d);
  const gpcomp::runtime::Model& full = *exact.model;
  const MatrixXd raw = (full.training_inputs.array().rowwise() * full.input_standardization.scale.transpose().array())
                           .rowwise() + full.input_standardization.mean.transpose().array();
  std::mt19937_64 rng(7);
  MatrixXd y(raw.rows(), 1);
  y.col(0) = full.training_inputs.array().sin().rowwise().sum() / std::sqrt(static_cast<double>(d));
  y.col(0) += 0.1 * random_normal(raw.rows(), 1, rng).col(0);
  options.optimizer.name = "none";
  BenchProblem p;
  p.model = std::make_shared<gpcomp::runtime::Model>(
      gpcomp::train::fit_gp(gpcomp::train::make_dataset(raw, y, full.input_names, {"y"}), options).model);
  p.test_inputs = exact.test_inputs;
  return p;
}

// A VFE model with m inducing inputs on 4 m rows.
BenchProblem make_sparse_problem(Index m, Index d) {
  gpcomp::train::FitOptions options;
  options.method = gpcomp::runtime::ModelMethod::vfe;
  options.inducing = m;
  return refit_problem(4 * m, d, options);
}

// An exact model with an explicit basis.
BenchProblem make_basis_problem(Index n, Index d, gpcomp::runtime::BasisFamily basis) {
  gpcomp::train::FitOptions options;
  options.method = gpcomp::runtime::ModelMethod::exact;
  options.basis = basis;
  return refit_problem(n, d, options);
}

// N = 1000 random UR5e states (q, dq, ddq), `outputs` residuals, with or without the rbd basis.
BenchProblem make_rigid_body_problem(Index outputs, bool with_basis) {
  const auto arm = gpcomp::dynamics::UrdfChainModel::from_file(GPCOMP_UR5E_URDF);
  const Index joints = arm->dof(), n = 1000;
  std::mt19937_64 rng(11);
  const MatrixXd x = random_normal(n + kTestPoints, 3 * joints, rng);
  std::vector<std::string> inputs, names;
  for (const char* kind : {"q", "dq", "ddq"}) {
    for (Index j = 0; j < joints; ++j) inputs.push_back(std::string(kind) + std::to_string(j + 1));
  }
  for (Index o = 0; o < outputs; ++o) names.push_back("residual" + std::to_string(o + 1));
  MatrixXd y(n, outputs);
  for (Index o = 0; o < outputs; ++o) y.col(o) = x.topRows(n).col(o).array().sin();
  gpcomp::train::FitOptions options;
  options.method = gpcomp::runtime::ModelMethod::exact;
  options.optimizer.name = "none";
  if (with_basis) {
    options.basis = gpcomp::runtime::BasisFamily::rbd;
    options.rigid_body.chain = arm->rigid_body_chain();
  }
  BenchProblem p;
  p.model = std::make_shared<gpcomp::runtime::Model>(
      gpcomp::train::fit_gp(gpcomp::train::make_dataset(x.topRows(n), y, inputs, names), options).model);
  p.test_inputs = x.bottomRows(kTestPoints);
  return p;
}

const BenchProblem& problem(Index n, Index d, bool sparse = false) {
  static std::map<std::tuple<Index, Index, bool>, BenchProblem> cache;  // built once per (N, d)
  auto it = cache.find({n, d, sparse});
  if (it == cache.end()) {
    it = cache.emplace(std::make_tuple(n, d, sparse), sparse ? make_sparse_problem(n, d) : make_problem(n, d)).first;
  }
  return it->second;
}

void run_predict(benchmark::State& state, bool with_variance, bool sparse = false) {
  const BenchProblem& p = problem(state.range(0), state.range(1), sparse);
  gpcomp::runtime::Predictor predictor(p.model);
  // Row-major copies, so that each test input is contiguous.
  std::vector<double> inputs(p.test_inputs.size());
  for (Index i = 0; i < p.test_inputs.rows(); ++i)
    for (Index k = 0; k < p.test_inputs.cols(); ++k) inputs[static_cast<std::size_t>(i * p.test_inputs.cols() + k)] = p.test_inputs(i, k);
  double mean = 0.0, variance = 0.0;
  int point = 0;
  for (auto _ : state) {
    const double* x = inputs.data() + point * p.test_inputs.cols();
    const gpcomp::runtime::PredictStatus s = predictor.predict(x, &mean, with_variance ? &variance : nullptr);
    benchmark::DoNotOptimize(s);
    benchmark::DoNotOptimize(mean);
    benchmark::DoNotOptimize(variance);
    benchmark::ClobberMemory();
    point = (point + 1) % kTestPoints;
  }
  state.counters["N"] = static_cast<double>(state.range(0));
  state.counters["d"] = static_cast<double>(state.range(1));
}

// Time per call of predict() (all outputs) on the problem's test points.
void time_predict(benchmark::State& state, const BenchProblem& p, bool with_variance) {
  gpcomp::runtime::Predictor predictor(p.model);
  const Index d = p.test_inputs.cols(), outputs = p.model->output_dim();
  std::vector<double> inputs(p.test_inputs.size());
  for (Index i = 0; i < p.test_inputs.rows(); ++i)
    for (Index k = 0; k < d; ++k) inputs[static_cast<std::size_t>(i * d + k)] = p.test_inputs(i, k);
  std::vector<double> mean(static_cast<std::size_t>(outputs)), variance(static_cast<std::size_t>(outputs));
  int point = 0;
  for (auto _ : state) {
    const gpcomp::runtime::PredictStatus s =
        predictor.predict(inputs.data() + point * d, mean.data(), with_variance ? variance.data() : nullptr);
    benchmark::DoNotOptimize(s);
    benchmark::DoNotOptimize(mean.data());
    benchmark::DoNotOptimize(variance.data());
    benchmark::ClobberMemory();
    point = (point + 1) % kTestPoints;
  }
}

void run_basis_predict(benchmark::State& state, bool with_variance) {
  static std::map<std::tuple<Index, Index, Index>, BenchProblem> cache;
  const auto key = std::make_tuple(state.range(0), state.range(1), state.range(2));
  auto it = cache.find(key);
  if (it == cache.end()) {
    const gpcomp::runtime::BasisFamily basis = state.range(2) == 0 ? gpcomp::runtime::BasisFamily::none : gpcomp::runtime::BasisFamily::linear;
    it = cache.emplace(key, make_basis_problem(state.range(0), state.range(1), basis)).first;
  }
  time_predict(state, it->second, with_variance);
}

void BM_BasisPredictMean(benchmark::State& state) { run_basis_predict(state, false); }
void BM_BasisPredictMeanVariance(benchmark::State& state) { run_basis_predict(state, true); }

void BM_RigidBodyBasisPredictMean(benchmark::State& state) {
  static std::map<std::pair<Index, Index>, BenchProblem> cache;
  const auto key = std::make_pair(state.range(0), state.range(1));
  auto it = cache.find(key);
  if (it == cache.end()) it = cache.emplace(key, make_rigid_body_problem(state.range(0), state.range(1) != 0)).first;
  time_predict(state, it->second, false);
}

void BM_PredictMean(benchmark::State& state) { run_predict(state, false); }
void BM_PredictMeanVariance(benchmark::State& state) { run_predict(state, true); }

void BM_SparsePredictMean(benchmark::State& state) { run_predict(state, false, true); }
void BM_SparsePredictMeanVariance(benchmark::State& state) { run_predict(state, true, true); }

// One predict_batch call on kBatchRows rows: the whole batch per iteration.
constexpr Index kBatchRows = 10000;

void run_predict_batch(benchmark::State& state, bool sparse) {
  const BenchProblem& p = problem(state.range(0), state.range(1), sparse);
  gpcomp::runtime::Predictor predictor(p.model);
  const Index d = p.test_inputs.cols();
  std::mt19937_64 rng(17);
  const MatrixXd inputs = p.model->input_standardization.scale.replicate(1, kBatchRows).transpose().cwiseProduct(
                              random_normal(kBatchRows, d, rng)) +
                          p.model->input_standardization.mean.transpose().replicate(kBatchRows, 1);
  MatrixXd means(kBatchRows, 1), variances(kBatchRows, 1);
  const bool with_variance = state.range(2) != 0;
  const int threads = static_cast<int>(state.range(3));
  for (auto _ : state) {
    const gpcomp::runtime::PredictStatus s = with_variance ? predictor.predict_batch(inputs, means, variances, threads)
                                                           : predictor.predict_batch(inputs, means, threads);
    benchmark::DoNotOptimize(s);
    benchmark::DoNotOptimize(means.data());
    benchmark::DoNotOptimize(variances.data());
    benchmark::ClobberMemory();
  }
  state.counters["rows"] = static_cast<double>(kBatchRows);
}

void BM_PredictBatch(benchmark::State& state) { run_predict_batch(state, false); }
void BM_SparsePredictBatch(benchmark::State& state) { run_predict_batch(state, true); }

BENCHMARK(BM_PredictBatch)->ArgsProduct({{1000}, {21}, {0, 1}, {1, 2}})->ArgNames({"N", "d", "variance", "threads"})
    ->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_SparsePredictBatch)->ArgsProduct({{512}, {21}, {0, 1}, {1, 2}})->ArgNames({"M", "d", "variance", "threads"})
    ->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_SparsePredictMean)->ArgsProduct({{128, 256, 512, 1024}, {21}})->ArgNames({"M", "d"})->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_SparsePredictMeanVariance)->ArgsProduct({{128, 256, 512, 1024}, {21}})->ArgNames({"M", "d"})->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_PredictMean)->ArgsProduct({{250, 500, 1000, 2000}, {3, 6, 21}})->ArgNames({"N", "d"})->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_PredictMeanVariance)->ArgsProduct({{250, 500, 1000, 2000}, {3, 6, 21}})->ArgNames({"N", "d"})->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_BasisPredictMean)->ArgsProduct({{1000}, {21}, {0, 1}})->ArgNames({"N", "d", "basis"})->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_BasisPredictMeanVariance)->ArgsProduct({{1000}, {21}, {0, 1}})->ArgNames({"N", "d", "basis"})->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_RigidBodyBasisPredictMean)->ArgsProduct({{1, 6}, {0, 1}})->ArgNames({"outputs", "basis"})->Unit(benchmark::kMicrosecond);

// ------------------------------------------------------------------ extra modes

const char* flag_value(int argc, char** argv, const char* name) {
  const std::size_t len = std::strlen(name);
  for (int i = 1; i < argc; ++i) {
    if (std::strncmp(argv[i], name, len) == 0 && argv[i][len] == '=') return argv[i] + len + 1;
  }
  return nullptr;
}

int export_model(const std::string& path, Index n, Index d) {
  const BenchProblem& p = problem(n, d);
  gpcomp::runtime::save_model(*p.model, path);
  const VectorXd x = p.test_inputs.row(0).transpose();
  double mean = 0.0, latent = 0.0, observation = 0.0;
  gpcomp::runtime::Predictor latent_predictor(p.model, gpcomp::runtime::VarianceKind::latent);
  gpcomp::runtime::Predictor observation_predictor(p.model, gpcomp::runtime::VarianceKind::observation);
  if (latent_predictor.predict(x.data(), &mean, &latent) != gpcomp::runtime::PredictStatus::ok ||
      observation_predictor.predict(x.data(), &mean, &observation) != gpcomp::runtime::PredictStatus::ok) {
    std::fprintf(stderr, "bench_predict: prediction failed\n");
    return 1;
  }
  const nlohmann::json out = {{"model", path},
                              {"rows", n},
                              {"dims", d},
                              {"x", std::vector<double>(x.data(), x.data() + x.size())},
                              {"mean", {mean}},
                              {"latent_variance", {latent}},
                              {"observation_variance", {observation}}};
  std::printf("%s\n", out.dump().c_str());
  return 0;
}

// The C API fixture: q in [-1.5, 1.5], dq in [-2, 2], u in [-3, 3] on a fixed pseudo-random design;
//   tau_a = sin(q) + 0.3 dq       tau_b = 0.5 q dq - 0.2 u
// plus 0.01 Gaussian noise; SE-ARD per output, hyperparameters by maximum LML.
int write_fixture(const std::string& path) {
  constexpr Index n = 40;
  std::mt19937_64 rng(20240611ULL);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::normal_distribution<double> noise(0.0, 0.01);
  MatrixXd x(n, 3), y(n, 2);
  for (Index i = 0; i < n; ++i) {
    x(i, 0) = 1.5 * unit(rng);
    x(i, 1) = 2.0 * unit(rng);
    x(i, 2) = 3.0 * unit(rng);
    y(i, 0) = std::sin(x(i, 0)) + 0.3 * x(i, 1) + noise(rng);
    y(i, 1) = 0.5 * x(i, 0) * x(i, 1) - 0.2 * x(i, 2) + noise(rng);
  }
  const gpcomp::train::Dataset data = gpcomp::train::make_dataset(x, y, {"q", "dq", "u"}, {"tau_a", "tau_b"});
  gpcomp::train::FitOptions options;
  options.kernel = "se_ard";
  options.optimizer.name = "nlopt:lbfgs";
  gpcomp::train::FitResult fit = gpcomp::train::fit_gp(data, options);
  fit.model.provenance.tool = "bench_predict --write-fixture";
  fit.model.provenance.dataset.source = "synthetic: tau_a = sin(q) + 0.3 dq, tau_b = 0.5 q dq - 0.2 u, noise 0.01";
  gpcomp::runtime::save_model(fit.model, path);
  std::printf("wrote %s\n", path.c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    if (const char* path = flag_value(argc, argv, "--write-fixture")) return write_fixture(path);
    if (const char* path = flag_value(argc, argv, "--export-model")) {
      const char* rows = flag_value(argc, argv, "--rows");
      const char* dims = flag_value(argc, argv, "--dims");
      if (rows == nullptr || dims == nullptr) {
        std::fprintf(stderr, "bench_predict: --export-model needs --rows=N and --dims=D\n");
        return 2;
      }
      return export_model(path, std::atol(rows), std::atol(dims));
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_predict: %s\n", e.what());
    return 1;
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
