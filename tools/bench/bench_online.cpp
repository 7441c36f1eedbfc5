// Time of the online GP's steps (gpcomp::runtime::OnlineGp), SE-ARD kernel:
//   BM_OnlineAdd/C/d/outputs      add() on a full window: the trigger test's solve, the append,
//                                 and the removal of the oldest point (target: C = 500, d = 6,
//                                 median <= 50 us); counters median_us and p99_us from per-call
//                                 clocks (steady_clock around each add)
//   BM_OnlinePredict/C/d/outputs  predict() with the latent variance on the same window
//   BM_FrozenPredict/C/d/outputs  gpcomp::runtime::Predictor on the frozen model the online one starts
//                                 from (the same C rows): predict's target is "as fast as frozen"
//   BM_OnlineSparseAdd/M/d/outputs, BM_OnlineSparsePredict/M/d/outputs, BM_FrozenSparsePredict:
//                                 the same for a VFE model with M inducing inputs (the first M of
//                                 4 M rows), add every point (target: M = 256, median <= 20 us)
//   BM_LocalAddPredict/NBAR/d/outputs/points
//                                 gpcomp::runtime::LocalGp: add() then predict() with the variance, per
//                                 iteration, of fresh random points (x ~ N(0, I)), starting from a
//                                 model of 200 rows; experts of NBAR points, `points` kept at most.
//                                 One run of 10^6 iterations (targets at d = 21: p99 <= 100 us, worst
//                                 <= 300 us, pool / kept memory <= 1.2); counters median_us, p99_us,
//                                 max_us, over_300us (calls over 300 us), memory_ratio (pool_bytes /
//                                 kept_bytes at the end), experts, splits, dropped
// The model: C rows of raw inputs x ~ N(0, I), y = sum_k sin(x_k) / sqrt(d) + noise, fixed
// hyperparameters (signal variance 1, length scales sqrt(d), noise 0.01), posterior through
// ExactGp as fit_gp stores it. The stream of added points comes from the same distribution.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "gpcomp/runtime/local_gp.hpp"
#include "gpcomp/runtime/model.hpp"
#include "gpcomp/runtime/online_gp.hpp"
#include "gpcomp/runtime/predictor.hpp"
#include "gpcomp/train/exact_gp.hpp"
#include "gpcomp/train/sparse_gp.hpp"
#include "gpcomp/train/standardization.hpp"
#include "random_matrix.hpp"

namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

using gpcomp::bench::random_normal;

VectorXd target(const MatrixXd& x, std::mt19937_64& rng) {
  std::normal_distribution<double> normal;
  VectorXd y = x.array().sin().rowwise().sum() / std::sqrt(static_cast<double>(x.cols()));
  for (Index i = 0; i < y.size(); ++i) y[i] += 0.1 * normal(rng);
  return y;
}

// One builder for both benchmark models: `rows` raw inputs, d of them, standardised; SE-ARD at
// fixed hyperparameters; each output's posterior from `posterior(kernel, theta, z, y_standardised)`
// written into an OutputModel by `store`.
template <class Fit>
std::shared_ptr<const gpcomp::runtime::Model> build_model(Index rows, Index d, Index outputs, unsigned long long seed,
                                                 gpcomp::runtime::ModelMethod method, Fit&& fit) {
  std::mt19937_64 rng(seed + static_cast<unsigned long long>(rows) * 31 + static_cast<unsigned long long>(d));
  auto model = std::make_shared<gpcomp::runtime::Model>();
  model->method = method;
  const MatrixXd raw = random_normal(rows, d, rng);
  for (Index k = 0; k < d; ++k) model->input_names.push_back(std::string("x").append(std::to_string(k)));
  model->input_standardization = gpcomp::train::fit_standardization(raw);
  const MatrixXd z = gpcomp::train::standardize(raw, model->input_standardization);
  model->training_inputs = gpcomp::runtime::is_sparse(method) ? MatrixXd(0, d) : z;
  const gpcomp::runtime::Kernel kernel = gpcomp::runtime::Kernel::parse("se_ard", static_cast<int>(d));
  VectorXd theta = VectorXd::Constant(kernel.parameter_count() + 1, 0.5 * std::log(static_cast<double>(d)));
  theta[0] = 0.0;
  theta[theta.size() - 1] = std::log(0.01);
  for (Index o = 0; o < outputs; ++o) {
    const VectorXd y = target(raw, rng);
    const gpcomp::runtime::Standardization t = gpcomp::train::fit_standardization(y);
    gpcomp::runtime::OutputModel out;
    out.name = std::string("y").append(std::to_string(o));
    out.kernel = kernel;
    out.log_parameters = theta;
    out.target_mean = t.mean[0];
    out.target_scale = t.scale[0];
    fit(kernel, theta, z, gpcomp::train::standardize(y, t).col(0).eval(), out);
    model->outputs.push_back(std::move(out));
  }
  return model;
}

std::shared_ptr<const gpcomp::runtime::Model> make_model(Index rows, Index d, Index outputs) {
  return build_model(rows, d, outputs, 7, gpcomp::runtime::ModelMethod::exact,
                     [](const gpcomp::runtime::Kernel& kernel, const VectorXd& theta, const MatrixXd& z, const VectorXd& y,
                        gpcomp::runtime::OutputModel& out) {
                       gpcomp::train::ExactGp gp(kernel, z, y);
                       const gpcomp::train::ExactPosterior post = gp.posterior(theta);
                       out.alpha = post.alpha;
                       out.cholesky = post.cholesky;
                       out.jitter = post.jitter;
                     });
}

// VFE with the first M of 4 M rows as inducing inputs.
std::shared_ptr<const gpcomp::runtime::Model> make_sparse_model(Index m, Index d, Index outputs) {
  return build_model(4 * m, d, outputs, 11, gpcomp::runtime::ModelMethod::vfe,
                     [m](const gpcomp::runtime::Kernel& kernel, const VectorXd& theta, const MatrixXd& z, const VectorXd& y,
                         gpcomp::runtime::OutputModel& out) {
                       gpcomp::train::SparseGp gp(kernel, z, y, z.topRows(m));
                       const gpcomp::train::SparsePosterior post = gp.posterior(theta);
                       out.alpha = post.alpha;
                       out.cholesky = post.inducing_cholesky;
                       out.posterior_cholesky = post.posterior_cholesky;
                       out.inducing_inputs = z.topRows(m);
                       out.jitter = post.jitter;
                     });
}

struct Stream {
  MatrixXd x, y;  // 4096 points to cycle through
  explicit Stream(Index d, Index outputs) {
    std::mt19937_64 rng(99);
    x = random_normal(4096, d, rng);
    y.resize(4096, outputs);
    for (Index o = 0; o < outputs; ++o) y.col(o) = target(x, rng);
    x.transposeInPlace();  // one point per column
    y.transposeInPlace();
  }
};

void time_adds(benchmark::State& state, gpcomp::runtime::OnlineGp& online, Index d, Index outputs) {
  const Stream stream(d, outputs);
  std::vector<double> seconds;
  seconds.reserve(1 << 16);
  Index i = 0;
  for (auto _ : state) {
    const auto begin = std::chrono::steady_clock::now();
    const gpcomp::runtime::AddResult r = online.add(stream.x.col(i).data(), stream.y.col(i).data());
    const auto end = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(r);
    if (seconds.size() < seconds.capacity()) seconds.push_back(std::chrono::duration<double>(end - begin).count());
    i = (i + 1) % stream.x.cols();
  }
  if (online.rejected() != 0) state.SkipWithError("an add was rejected");
  std::sort(seconds.begin(), seconds.end());
  if (!seconds.empty()) {
    state.counters["median_us"] = 1e6 * seconds[seconds.size() / 2];
    state.counters["p99_us"] = 1e6 * seconds[std::min(seconds.size() - 1, seconds.size() * 99 / 100)];
    state.counters["max_us"] = 1e6 * seconds.back();
  }
}

// The windowed online GP of range (C, d, outputs): a window of C points, starting full.
gpcomp::runtime::OnlineGp window_online(const benchmark::State& state) {
  const Index c = state.range(0);
  gpcomp::runtime::OnlineOptions options;
  options.capacity = c;
  return gpcomp::runtime::OnlineGp(make_model(c, state.range(1), state.range(2)), options);
}

void BM_OnlineAdd(benchmark::State& state) {
  gpcomp::runtime::OnlineGp online = window_online(state);
  time_adds(state, online, state.range(1), state.range(2));
}

void BM_OnlineSparseAdd(benchmark::State& state) {
  const Index m = state.range(0), d = state.range(1), outputs = state.range(2);
  gpcomp::runtime::OnlineGp online(make_sparse_model(m, d, outputs), gpcomp::runtime::OnlineOptions{});
  time_adds(state, online, d, outputs);
}

void predict_loop(benchmark::State& state, auto& predictor, Index d, Index outputs) {
  const Stream stream(d, outputs);
  VectorXd mean(outputs), variance(outputs);
  Index i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(predictor.predict(stream.x.col(i).data(), mean.data(), variance.data()));
    benchmark::ClobberMemory();
    i = (i + 1) % 16;
  }
}

void BM_OnlineSparsePredict(benchmark::State& state) {
  const Index m = state.range(0), d = state.range(1), outputs = state.range(2);
  gpcomp::runtime::OnlineGp online(make_sparse_model(m, d, outputs), gpcomp::runtime::OnlineOptions{});
  predict_loop(state, online, d, outputs);
}

void BM_FrozenSparsePredict(benchmark::State& state) {
  const Index m = state.range(0), d = state.range(1), outputs = state.range(2);
  gpcomp::runtime::Predictor predictor(make_sparse_model(m, d, outputs));
  predict_loop(state, predictor, d, outputs);
}

void BM_OnlinePredict(benchmark::State& state) {
  gpcomp::runtime::OnlineGp online = window_online(state);
  predict_loop(state, online, state.range(1), state.range(2));
}

void BM_FrozenPredict(benchmark::State& state) {
  const Index c = state.range(0), d = state.range(1), outputs = state.range(2);
  gpcomp::runtime::Predictor predictor(make_model(c, d, outputs));
  predict_loop(state, predictor, d, outputs);
}

}  // namespace

void BM_LocalAddPredict(benchmark::State& state) {
  const Index nbar = state.range(0), d = state.range(1), outputs = state.range(2);
  gpcomp::runtime::LocalOptions options;
  options.expert_size = nbar;
  options.max_points = state.range(3);
  gpcomp::runtime::LocalGp local(make_model(200, d, outputs), options);
  std::mt19937_64 rng(123);
  std::normal_distribution<double> normal;
  VectorXd x(d), y(outputs), mean(outputs), variance(outputs);
  std::vector<double> seconds;
  seconds.reserve(static_cast<std::size_t>(state.max_iterations));
  for (auto _ : state) {
    state.PauseTiming();
    for (Index k = 0; k < d; ++k) x[k] = normal(rng);
    for (Index o = 0; o < outputs; ++o) y[o] = x.array().sin().sum() / std::sqrt(static_cast<double>(d)) + 0.1 * normal(rng);
    state.ResumeTiming();
    const auto begin = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(local.add(x.data(), y.data()));
    benchmark::DoNotOptimize(local.predict(x.data(), mean.data(), variance.data()));
    benchmark::ClobberMemory();
    seconds.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count());
  }
  std::sort(seconds.begin(), seconds.end());
  state.counters["median_us"] = 1e6 * seconds[seconds.size() / 2];
  state.counters["p99_us"] = 1e6 * seconds[std::min(seconds.size() - 1, seconds.size() * 99 / 100)];
  state.counters["max_us"] = 1e6 * seconds.back();
  // How many calls the worst-case target (300 us) would miss: a handful is the shared machine's
  // preemption, a share of the splits would be the method.
  state.counters["over_300us"] = static_cast<double>(seconds.end() - std::upper_bound(seconds.begin(), seconds.end(), 300e-6));
  state.counters["memory_ratio"] = static_cast<double>(local.pool_bytes()) / static_cast<double>(local.kept_bytes());
  state.counters["pool_MiB"] = static_cast<double>(local.pool_bytes()) / (1024.0 * 1024.0);
  state.counters["experts"] = static_cast<double>(local.experts());
  state.counters["splits"] = static_cast<double>(local.splits());
  state.counters["dropped"] = static_cast<double>(local.dropped());
  if (local.rejected() != 0) state.SkipWithError("an add was rejected");
}

BENCHMARK(BM_LocalAddPredict)
    ->Args({100, 21, 1, 1000000})
    ->Args({100, 21, 7, 100000})
    ->Args({100, 21, 1, 100000})
    ->ArgNames({"NBAR", "d", "outputs", "points"})
    ->Iterations(1000000)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_OnlineAdd)->ArgsProduct({{100, 250, 500, 1000}, {6}, {1, 2}})->ArgNames({"C", "d", "outputs"})->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_OnlinePredict)->ArgsProduct({{500}, {6}, {1, 2}})->ArgNames({"C", "d", "outputs"})->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_FrozenPredict)->ArgsProduct({{500}, {6}, {1, 2}})->ArgNames({"C", "d", "outputs"})->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_OnlineSparseAdd)->ArgsProduct({{128, 256, 512}, {6}, {1, 2}})->ArgNames({"M", "d", "outputs"})->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_OnlineSparsePredict)->ArgsProduct({{256}, {6}, {1, 2}})->ArgNames({"M", "d", "outputs"})->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_FrozenSparsePredict)->ArgsProduct({{256}, {6}, {1, 2}})->ArgNames({"M", "d", "outputs"})->Unit(benchmark::kMicrosecond);
BENCHMARK_MAIN();
