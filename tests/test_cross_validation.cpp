// Cross-validation (include/gpcomp/train/cross_validation.hpp): folds, thread-count independence, a
// clear kernel ranking, progress from the worker threads, closed-form leave-one-out against brute-force refits,
// and the tasks spread over processes (threads standing in for them) with the one-process result.
#include <algorithm>
#include <atomic>
#include <barrier>
#include <chrono>
#include <cmath>
#include <functional>
#include <memory>
#include <random>
#include <map>
#include <set>
#include <span>
#include <thread>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "gpcomp/train/cross_validation.hpp"
#include "gpcomp/train/evaluation.hpp"
#include "gpcomp/train/exact_gp.hpp"
#include "gpcomp/runtime/error.hpp"
#include "gpcomp/runtime/model_io.hpp"
#include "gpcomp/runtime/predictor.hpp"

namespace {

using gpcomp::train::FoldScheme;

gpcomp::ErrorCode error_code_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const gpcomp::Error& e) {
    return e.code();
  }
  ADD_FAILURE() << "no gpcomp::Error thrown";
  return gpcomp::ErrorCode::io;
}

// y = f(x) + noise on n rows of 2 inputs.
gpcomp::train::Dataset synthetic(int n, std::uint64_t seed, const std::function<double(double, double)>& f, double noise) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  std::normal_distribution<double> e(0.0, noise);
  Eigen::MatrixXd x(n, 2);
  Eigen::MatrixXd y(n, 1);
  for (int i = 0; i < n; ++i) {
    x(i, 0) = u(rng);
    x(i, 1) = u(rng);
    y(i, 0) = f(x(i, 0), x(i, 1)) + e(rng);
  }
  return gpcomp::train::make_dataset(x, y);
}

gpcomp::train::FitOptions quick_options() {
  gpcomp::train::FitOptions o;
  o.restarts = 0;
  o.optimizer.max_iterations = 200;
  return o;
}

// Runs are maximal stretches of one label: fold f takes runs [f R / K, (f+1) R / K) whole.
TEST(Folds, RunFoldsKeepEveryRunWhole) {
  Eigen::VectorXd labels(10);
  labels << 0, 0, 0, 1, 1, 2, 2, 2, 2, 0;  // four runs: a label may come back later
  using gpcomp::train::Fold;
  const std::vector<Fold> folds = gpcomp::train::make_run_folds(labels, 2);
  ASSERT_EQ(folds.size(), 2u);
  EXPECT_EQ(folds[0].test, (std::vector<Eigen::Index>{0, 1, 2, 3, 4}));
  EXPECT_EQ(folds[1].test, (std::vector<Eigen::Index>{5, 6, 7, 8, 9}));
  EXPECT_EQ(folds[0].train, folds[1].test);
  const std::vector<Fold> four = gpcomp::train::make_run_folds(labels, 4);
  EXPECT_EQ(four[3].test, (std::vector<Eigen::Index>{9}));
  EXPECT_EQ(error_code_of([&] { gpcomp::train::make_run_folds(labels, 5); }), gpcomp::ErrorCode::usage);
}

TEST(Folds, BlockedAreContiguousAndPartitionTheRows) {
  const auto folds = gpcomp::train::make_folds(23, 5, FoldScheme::blocked);
  ASSERT_EQ(folds.size(), 5u);
  Eigen::Index next = 0;
  for (const auto& f : folds) {
    ASSERT_FALSE(f.test.empty());
    for (Eigen::Index i : f.test) EXPECT_EQ(i, next++);  // contiguous, in order
    EXPECT_EQ(f.train.size() + f.test.size(), 23u);
    std::vector<Eigen::Index> all = f.train;
    all.insert(all.end(), f.test.begin(), f.test.end());
    std::sort(all.begin(), all.end());
    for (Eigen::Index i = 0; i < 23; ++i) EXPECT_EQ(all[static_cast<std::size_t>(i)], i);
    EXPECT_GE(f.test.size(), 4u);
    EXPECT_LE(f.test.size(), 5u);
  }
  EXPECT_EQ(next, 23);
}

TEST(Folds, RandomArePermutationDeterministicBySeed) {
  const auto a = gpcomp::train::make_folds(40, 4, FoldScheme::random, 7);
  const auto b = gpcomp::train::make_folds(40, 4, FoldScheme::random, 7);
  const auto c = gpcomp::train::make_folds(40, 4, FoldScheme::random, 8);
  std::multiset<Eigen::Index> seen;
  bool contiguous = true, differs = false;
  for (std::size_t f = 0; f < a.size(); ++f) {
    EXPECT_EQ(a[f].test, b[f].test);
    EXPECT_EQ(a[f].train, b[f].train);
    if (a[f].test != c[f].test) differs = true;
    EXPECT_EQ(a[f].test.size(), 10u);
    EXPECT_TRUE(std::is_sorted(a[f].test.begin(), a[f].test.end()));
    if (a[f].test.back() - a[f].test.front() != 9) contiguous = false;
    seen.insert(a[f].test.begin(), a[f].test.end());
  }
  EXPECT_TRUE(differs);
  EXPECT_FALSE(contiguous);
  ASSERT_EQ(seen.size(), 40u);
  Eigen::Index i = 0;
  for (Eigen::Index s : seen) EXPECT_EQ(s, i++);  // each row exactly once
}

TEST(Folds, BadCountsAreUsageErrors) {
  EXPECT_EQ(error_code_of([] { gpcomp::train::make_folds(10, 1); }), gpcomp::ErrorCode::usage);
  EXPECT_EQ(error_code_of([] { gpcomp::train::make_folds(10, 11); }), gpcomp::ErrorCode::usage);
  EXPECT_NO_THROW(gpcomp::train::make_folds(10, 10));
  EXPECT_EQ(error_code_of([] { gpcomp::train::fold_scheme_from_name("shuffled"); }), gpcomp::ErrorCode::usage);
}

// Two runs of 10 rows, 0.1 s apart, in 4 blocked folds of 5 rows: a guard of 0.25 s drops the two
// training rows beside a test block inside its run (0.1 and 0.2 s away), none across the runs.
TEST(Folds, GuardGapDropsTrainingRowsNearTheTestBlockInItsRun) {
  Eigen::VectorXd time(20);
  for (Eigen::Index i = 0; i < 20; ++i) time[i] = 0.1 * static_cast<double>(i % 10);
  const gpcomp::train::TimeRuns runs = gpcomp::train::time_runs(time, Eigen::VectorXd());
  ASSERT_EQ(runs.runs.size(), 2u);
  const std::vector<gpcomp::train::Fold> folds = gpcomp::train::make_folds(20, 4);
  const std::vector<gpcomp::train::Fold> guarded = gpcomp::train::guard_folds(folds, time, runs, 0.25);
  ASSERT_EQ(guarded.size(), 4u);
  // Fold 1 tests rows 5-9 (the end of run 0): rows 3 and 4 go; run 1 (rows 10-19) stays whole.
  std::vector<Eigen::Index> expected = {0, 1, 2};
  for (Eigen::Index i = 10; i < 20; ++i) expected.push_back(i);
  EXPECT_EQ(guarded[1].train, expected);
  EXPECT_EQ(guarded[1].test, folds[1].test);
  // Fold 2 tests rows 10-14 (the start of run 1): rows 15 and 16 go, run 0 stays whole.
  expected.clear();
  for (Eigen::Index i = 0; i < 10; ++i) expected.push_back(i);
  for (Eigen::Index i = 17; i < 20; ++i) expected.push_back(i);
  EXPECT_EQ(guarded[2].train, expected);
  // No guard: the folds as they were.
  EXPECT_EQ(gpcomp::train::guard_folds(folds, time, runs, 0.0)[1].train, folds[1].train);
  // subset_rows keeps each row's time and run label with it.
  gpcomp::train::Dataset data = gpcomp::train::make_dataset(Eigen::MatrixXd::Zero(20, 1), Eigen::MatrixXd::Zero(20, 1));
  data.time = time;
  data.run_labels = Eigen::VectorXd::LinSpaced(20, 0.0, 19.0);
  const gpcomp::train::Dataset picked = gpcomp::train::subset_rows(data, {3, 12});
  EXPECT_EQ(picked.time, Eigen::Vector2d(time[3], time[12]));
  EXPECT_EQ(picked.run_labels, Eigen::Vector2d(3.0, 12.0));
  EXPECT_EQ(gpcomp::train::subset_rows(gpcomp::train::make_dataset(Eigen::MatrixXd::Zero(20, 1), Eigen::MatrixXd::Zero(20, 1)), {3})
                .time.size(),
            0);
  // Runs that leave rows out of every run cannot guard them.
  const gpcomp::train::TimeRuns first_run_only{{runs.runs[0]}, runs.step};
  try {
    gpcomp::train::guard_folds(folds, time, first_run_only, 0.25);
    ADD_FAILURE() << "guard_folds took rows that are in no run";
  } catch (const gpcomp::Error& e) {
    EXPECT_EQ(e.code(), gpcomp::ErrorCode::usage);
    EXPECT_NE(std::string(e.what()).find("is in no run of the time column"), std::string::npos) << e.what();
  }
}

TEST(KernelList, SplitsAndTrims) {
  EXPECT_EQ(gpcomp::train::split_kernel_list("se_ard; matern52_ard ;se_ard + linear"),
            (std::vector<std::string>{"se_ard", "matern52_ard", "se_ard + linear"}));
  EXPECT_EQ(error_code_of([] { gpcomp::train::split_kernel_list("se;;linear"); }), gpcomp::ErrorCode::usage);
}

TEST(CrossValidate, UnknownKernelIsBadKernelSpec) {
  const auto data = synthetic(20, 1, [](double a, double b) { return a + b; }, 0.1);
  EXPECT_EQ(error_code_of([&] {
              gpcomp::train::cross_validate(data, {"se_ard", "nope"}, quick_options(), gpcomp::train::make_folds(20, 2));
            }),
            gpcomp::ErrorCode::bad_kernel_spec);
}

TEST(CrossValidate, IdenticalForOneAndTwoThreads) {
  const auto data = synthetic(60, 2, [](double a, double b) { return std::sin(a) + 0.5 * b; }, 0.05);
  gpcomp::train::FitOptions base = quick_options();
  base.restarts = 1;
  const auto folds = gpcomp::train::make_folds(60, 3);
  gpcomp::train::CrossValidationOptions one, two;
  one.threads = 1;
  two.threads = 2;
  one.with_loo = two.with_loo = true;
  const auto a = gpcomp::train::cross_validate(data, {"se_ard", "matern52_ard + linear"}, base, folds, one);
  const auto b = gpcomp::train::cross_validate(data, {"se_ard", "matern52_ard + linear"}, base, folds, two);
  ASSERT_EQ(a.kernels.size(), b.kernels.size());
  EXPECT_EQ(a.best, b.best);
  for (std::size_t k = 0; k < a.kernels.size(); ++k) {
    const auto& x = a.kernels[k];
    const auto& y = b.kernels[k];
    EXPECT_EQ(x.kernel, y.kernel);
    EXPECT_EQ(x.msll.mean, y.msll.mean);
    EXPECT_EQ(x.msll.sd, y.msll.sd);
    EXPECT_EQ(x.smse.mean, y.smse.mean);
    EXPECT_EQ(x.log_marginal_likelihood, y.log_marginal_likelihood);
    EXPECT_EQ(x.loo_msll, y.loo_msll);
    for (std::size_t f = 0; f < x.folds.size(); ++f) {
      EXPECT_EQ(x.folds[f][0].rmse, y.folds[f][0].rmse);
      EXPECT_EQ(x.folds[f][0].nlpd, y.folds[f][0].nlpd);
    }
  }
}

// K "processes" as K threads: share() posts each one's bytes and waits until all have posted.
class ThreadTaskSplit final : public gpcomp::train::TaskSplit {
 public:
  struct Board {
    explicit Board(int k) : posted(static_cast<std::size_t>(k)), sync(k) {}
    std::vector<std::string> posted;
    std::barrier<> sync;
  };
  ThreadTaskSplit(Board& board, int process) : board_(board), process_(process) {}
  int process() const override { return process_; }
  int processes() const override { return static_cast<int>(board_.posted.size()); }
  std::vector<std::string> share(const std::string& mine) const override {
    board_.posted[static_cast<std::size_t>(process_)] = mine;
    board_.sync.arrive_and_wait();
    std::vector<std::string> all = board_.posted;
    board_.sync.arrive_and_wait();  // nobody posts again before everyone has read
    return all;
  }

 private:
  Board& board_;
  int process_;
};

// Runs cross_validate as process p of k for every p, each on its own thread; what each returned
// (or the error each threw).
struct ProcessRun {
  gpcomp::train::CrossValidationResult result;
  std::exception_ptr error;
};
std::vector<ProcessRun> cross_validate_as_processes(int k, const gpcomp::train::Dataset& data,
                                                    const std::vector<std::string>& kernels,
                                                    const gpcomp::train::FitOptions& base,
                                                    const std::vector<gpcomp::train::Fold>& folds,
                                                    gpcomp::train::CrossValidationOptions options) {
  ThreadTaskSplit::Board board(k);
  std::vector<ProcessRun> runs(static_cast<std::size_t>(k));
  std::vector<std::thread> processes;
  for (int p = 0; p < k; ++p) {
    processes.emplace_back([&, p, options]() mutable {
      const ThreadTaskSplit split(board, p);
      options.split = &split;
      try {
        runs[static_cast<std::size_t>(p)].result = gpcomp::train::cross_validate(data, kernels, base, folds, options);
      } catch (...) {
        runs[static_cast<std::size_t>(p)].error = std::current_exception();
      }
    });
  }
  for (std::thread& t : processes) t.join();
  return runs;
}

TEST(CrossValidate, TasksSpreadOverProcessesGiveTheOneProcessResultBitForBit) {
  const auto data = synthetic(60, 4, [](double a, double b) { return std::cos(a) - 0.3 * b * b; }, 0.05);
  gpcomp::train::FitOptions base = quick_options();
  base.restarts = 1;
  const std::vector<std::string> kernels = {"se_ard", "matern52_ard + linear"};
  const auto folds = gpcomp::train::make_folds(60, 3);
  gpcomp::train::CrossValidationOptions options;
  options.with_loo = true;  // from the all-data models, which reach most processes as bytes
  const auto one = gpcomp::train::cross_validate(data, kernels, base, folds, options);
  const std::string one_json = gpcomp::train::cross_validation_to_json(one).dump();
  for (const int k : {2, 3, 9}) {  // 8 tasks: 9 leaves a process without any
    const auto runs = cross_validate_as_processes(k, data, kernels, base, folds, options);
    for (int p = 0; p < k; ++p) {
      SCOPED_TRACE("process " + std::to_string(p) + " of " + std::to_string(k));
      const ProcessRun& run = runs[static_cast<std::size_t>(p)];
      ASSERT_FALSE(run.error);
      EXPECT_EQ(gpcomp::train::cross_validation_to_json(run.result).dump(), one_json);
      ASSERT_EQ(run.result.kernels.size(), one.kernels.size());
      for (std::size_t i = 0; i < one.kernels.size(); ++i) {
        const auto& x = one.kernels[i];
        const auto& y = run.result.kernels[i];
        // Every member but fitted_at, the clock's second when the fit ended.
        gpcomp::runtime::Model mx = x.model, my = y.model;
        mx.provenance.fitted_at = my.provenance.fitted_at = "";
        EXPECT_EQ(gpcomp::runtime::model_to_bytes(my, gpcomp::runtime::ModelEncoding::cbor),
                  gpcomp::runtime::model_to_bytes(mx, gpcomp::runtime::ModelEncoding::cbor));
        EXPECT_EQ(y.log_marginal_likelihood, x.log_marginal_likelihood);
        EXPECT_EQ(y.loo_msll, x.loo_msll);
        ASSERT_EQ(y.loo_means.size(), x.loo_means.size());
        for (std::size_t o = 0; o < x.loo_means.size(); ++o) EXPECT_EQ(y.loo_means[o], x.loo_means[o]);
        for (std::size_t f = 0; f < x.folds.size(); ++f) {
          EXPECT_EQ(y.folds[f][0].nlpd, x.folds[f][0].nlpd);
          EXPECT_EQ(y.folds[f][0].name, x.folds[f][0].name);
          EXPECT_EQ(y.folds[f][0].count, x.folds[f][0].count);
          ASSERT_EQ(y.folds[f][0].calibration.size(), x.folds[f][0].calibration.size());
          for (std::size_t c = 0; c < x.folds[f][0].calibration.size(); ++c) {
            EXPECT_EQ(y.folds[f][0].calibration[c].empirical, x.folds[f][0].calibration[c].empirical);
          }
        }
      }
    }
  }
}

TEST(CrossValidate, TaskSpreadOverProcessesFailsEveryProcessWithTheFirstTasksError) {
  // 50 inducing points on folds with 60, 40 and 45 training rows: tasks 1 and 2 fail, with
  // different messages. With 2 processes, task 1 is process 1's and task 2 process 0's: every
  // process must throw task 1's error (task order), not the lowest process's.
  const auto data = synthetic(70, 5, [](double a, double) { return a; }, 0.05);
  gpcomp::train::FitOptions base = quick_options();
  base.method = gpcomp::runtime::ModelMethod::vfe;
  base.inducing = 50;
  const auto rows = [](Eigen::Index begin, Eigen::Index end) {
    std::vector<Eigen::Index> r;
    for (Eigen::Index i = begin; i < end; ++i) r.push_back(i);
    return r;
  };
  const std::vector<gpcomp::train::Fold> folds = {
      {rows(0, 60), rows(60, 70)}, {rows(0, 40), rows(40, 70)}, {rows(0, 45), rows(45, 70)}};
  std::string message;
  gpcomp::ErrorCode code{};
  try {
    gpcomp::train::cross_validate(data, {"se_ard"}, base, folds);
    FAIL() << "the folds' fits did not fail";
  } catch (const gpcomp::Error& e) {
    message = e.what();
    code = e.code();
  }
  EXPECT_NE(message.find("40 rows"), std::string::npos) << message;
  const auto runs = cross_validate_as_processes(2, data, {"se_ard"}, base, folds, {});
  for (const ProcessRun& run : runs) {
    ASSERT_TRUE(run.error);
    try {
      std::rethrow_exception(run.error);
    } catch (const gpcomp::Error& e) {
      EXPECT_EQ(e.code(), code);
      EXPECT_EQ(std::string(e.what()), message);
    }
  }
}

// Process 0 of 2 whose partner sends `other` (nothing, garbage, a task that is not its own).
class FakePartner final : public gpcomp::train::TaskSplit {
 public:
  explicit FakePartner(std::string other) : other_(std::move(other)) {}
  int process() const override { return 0; }
  int processes() const override { return 2; }
  std::vector<std::string> share(const std::string& mine) const override { return {mine, other_}; }

 private:
  std::string other_;
};

TEST(CrossValidate, ResultsThatAreNotTheTasksAreRefused) {
  const auto data = synthetic(30, 6, [](double a, double) { return a; }, 0.05);
  const auto folds = gpcomp::train::make_folds(30, 2);  // 3 tasks: process 1 owes task 1
  const auto message_for = [&](const std::string& other) {
    const FakePartner partner(other);
    gpcomp::train::CrossValidationOptions options;
    options.split = &partner;
    try {
      gpcomp::train::cross_validate(data, {"se_ard"}, quick_options(), folds, options);
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const auto u64 = [](std::uint64_t v) { return std::string(reinterpret_cast<const char*>(&v), sizeof v); };
  EXPECT_NE(message_for("").find("did not arrive"), std::string::npos);
  EXPECT_NE(message_for("abc").find("truncated"), std::string::npos);
  EXPECT_NE(message_for(u64(2) + u64(1)).find("not one"), std::string::npos);  // task 2 is process 0's
  EXPECT_NE(message_for(u64(1) + u64(1)).find("not one"), std::string::npos);  // a fold sent as an all-data fit
  EXPECT_NE(message_for(u64(1) + u64(0) + u64(1000)).find("truncated"), std::string::npos);  // 1000 outputs, no bytes
}

// evaluate() is what gp-eval used to compute itself: Predictor (observation variance) and
// compute_output_metrics against the model's training moments.
TEST(Evaluate, MatchesPredictorAndMetricsComputedByHand) {
  const auto data = synthetic(60, 8, [](double a, double b) { return std::sin(a) + 0.5 * b; }, 0.05);
  const auto model = std::make_shared<const gpcomp::runtime::Model>(gpcomp::train::fit_gp(data, quick_options()).model);
  const auto test = synthetic(25, 9, [](double a, double b) { return std::sin(a) + 0.5 * b; }, 0.05);
  const gpcomp::train::ModelEvaluation ev = gpcomp::train::evaluate(model, test);

  gpcomp::runtime::Predictor predictor(model, gpcomp::runtime::VarianceKind::observation);
  Eigen::MatrixXd means(25, 1), variances(25, 1);
  ASSERT_EQ(predictor.predict_batch(test.inputs, means, variances), gpcomp::runtime::PredictStatus::ok);
  const Eigen::VectorXd y = test.outputs.col(0), m = means.col(0), s = variances.col(0).cwiseSqrt();
  const auto& o = model->outputs[0];
  const gpcomp::train::OutputMetrics expected = gpcomp::train::compute_output_metrics(
      std::span<const double>(y.data(), 25), std::span<const double>(m.data(), 25), std::span<const double>(s.data(), 25),
      gpcomp::train::TrainingMoments{o.target_mean, o.target_scale * o.target_scale}, o.name);
  ASSERT_EQ(ev.metrics.size(), 1u);
  EXPECT_EQ(ev.metrics[0].rmse, expected.rmse);
  EXPECT_EQ(ev.metrics[0].msll, expected.msll);
  EXPECT_EQ(ev.metrics[0].nlpd, expected.nlpd);
  EXPECT_EQ(ev.metrics[0].coverage_2sigma, expected.coverage_2sigma);
  EXPECT_TRUE((ev.means.col(0).array() == m.array()).all());
  EXPECT_TRUE((ev.stds.col(0).array() == s.array()).all());
  EXPECT_TRUE(ev.notes.empty());

  // Given moments replace the model's; the wrong columns are refused by name.
  const gpcomp::train::ModelEvaluation other = gpcomp::train::evaluate(model, test, {gpcomp::train::TrainingMoments{0.0, 4.0}});
  EXPECT_NE(other.metrics[0].msll, ev.metrics[0].msll);
  EXPECT_EQ(other.metrics[0].rmse, ev.metrics[0].rmse);
  gpcomp::train::Dataset renamed = test;
  renamed.output_names = {"other"};
  EXPECT_EQ(error_code_of([&] { gpcomp::train::evaluate(model, renamed); }), gpcomp::ErrorCode::usage);

  // Without variances: means only, and a note.
  gpcomp::train::FitOptions no_variance = quick_options();
  no_variance.keep_variance = false;
  const auto means_only = std::make_shared<const gpcomp::runtime::Model>(gpcomp::train::fit_gp(data, no_variance).model);
  const gpcomp::train::ModelEvaluation mean_ev = gpcomp::train::evaluate(means_only, test);
  EXPECT_EQ(mean_ev.stds.size(), 0);
  EXPECT_EQ(mean_ev.notes.size(), 1u);
  EXPECT_TRUE(std::isnan(mean_ev.metrics[0].nlpd));
}

// cross_validate ranks: by CV MSLL, best first, and `best` is the head of the ranking.
TEST(CrossValidate, ReturnsItsRanking) {
  const auto data = synthetic(60, 4, [](double a, double b) { return 2.0 * a - b; }, 0.05);
  const auto cv = gpcomp::train::cross_validate(data, {"se", "linear", "matern32"}, quick_options(), gpcomp::train::make_folds(60, 3));
  ASSERT_EQ(cv.ranking.size(), 3u);
  EXPECT_EQ(cv.best, cv.ranking.front());
  EXPECT_EQ(std::set<int>(cv.ranking.begin(), cv.ranking.end()), (std::set<int>{0, 1, 2}));
  for (std::size_t r = 1; r < cv.ranking.size(); ++r) {
    EXPECT_LE(cv.kernels[static_cast<std::size_t>(cv.ranking[r - 1])].msll.mean,
              cv.kernels[static_cast<std::size_t>(cv.ranking[r])].msll.mean);
  }
  // LOO needs an exact GP; asked with a sparse method it is refused before any fit, by field.
  gpcomp::train::FitOptions vfe = quick_options();
  vfe.method = gpcomp::runtime::ModelMethod::vfe;
  vfe.inducing = 10;
  gpcomp::train::CrossValidationOptions loo;
  loo.with_loo = true;
  try {
    gpcomp::train::cross_validate(data, {"se"}, vfe, gpcomp::train::make_folds(60, 3), loo);
    ADD_FAILURE() << "no error";
  } catch (const gpcomp::Error& e) {
    EXPECT_EQ(e.code(), gpcomp::ErrorCode::usage);
    EXPECT_NE(std::string(e.what()).find("CrossValidationOptions::with_loo needs an exact GP"), std::string::npos) << e.what();
  }
}

TEST(CrossValidate, LinearTruthPrefersLinearKernel) {
  // y = 2 x0 - x1 + small noise. With the rows sorted by x0 and two blocked folds, each fold
  // predicts the other half of the x0 range: SE bends back towards the mean away from its data,
  // the linear kernel extrapolates exactly (SMSE about 4x lower here with the default optimiser,
  // whose SE optimum has long length scales; 60x lower at nlopt:lbfgs's shorter ones).
  const auto data = synthetic(80, 3, [](double a, double b) { return 2.0 * a - b; }, 0.05);
  // Sort rows by x0 so blocked folds hold out whole ranges of the input: extrapolation.
  std::vector<Eigen::Index> order(80);
  for (Eigen::Index i = 0; i < 80; ++i) order[static_cast<std::size_t>(i)] = i;
  std::sort(order.begin(), order.end(), [&](Eigen::Index p, Eigen::Index q) { return data.inputs(p, 0) < data.inputs(q, 0); });
  const auto sorted = gpcomp::train::subset_rows(data, order);
  const auto cv = gpcomp::train::cross_validate(sorted, {"se", "linear"}, quick_options(), gpcomp::train::make_folds(80, 2));
  const auto& se = cv.kernels[0];
  const auto& linear = cv.kernels[1];
  EXPECT_EQ(cv.best, 1);
  EXPECT_LT(linear.smse.mean, 0.5 * se.smse.mean);
  EXPECT_LT(linear.msll.mean, se.msll.mean);
  EXPECT_LT(linear.smse.mean, 0.01);
  ASSERT_EQ(linear.outputs.size(), 1u);
  EXPECT_EQ(linear.outputs[0].name, "y1");
  EXPECT_TRUE(std::isfinite(linear.outputs[0].rmse.mean));
  EXPECT_TRUE(std::isfinite(linear.outputs[0].nlpd.mean));
}

TEST(CrossValidate, ProgressReportsEvaluationsOfEveryFitOneCallAtATime) {
  const auto data = synthetic(40, 5, [](double a, double b) { return std::sin(a) + b; }, 0.05);
  gpcomp::train::FitOptions base = quick_options();
  base.restarts = 1;
  gpcomp::train::CrossValidationOptions options;
  options.threads = 2;
  std::atomic<int> inside{0};
  bool overlapped = false;
  int finished_events = 0, last_finished = 0, total = 0;
  std::map<std::pair<int, int>, int> evaluation_events;  // (kernel index, fold) -> count
  std::set<std::pair<int, int>> finished_fits;
  bool finished_in_order = true, progress_after_finish = false;
  options.progress = [&](const gpcomp::train::CvProgress& p) {
    if (inside.fetch_add(1) != 0) overlapped = true;
    // Linger a little, so that a second thread calling at the same time would be caught.
    std::this_thread::sleep_for(std::chrono::microseconds(50));
    const std::pair<int, int> fit{p.kernel_index, p.fold};
    total = p.total;
    if (p.event == gpcomp::train::CvProgress::Event::fit_progress) {
      ++evaluation_events[fit];
      if (finished_fits.count(fit) != 0) progress_after_finish = true;
      if (p.fit.starts != 2 || p.fit.output_name != "y1") ADD_FAILURE() << "fit progress of another fit";
    } else {
      ++finished_events;
      if (p.finished != last_finished + 1) finished_in_order = false;
      last_finished = p.finished;
      finished_fits.insert(fit);
    }
    inside.fetch_sub(1);
  };
  const auto cv = gpcomp::train::cross_validate(data, {"se_ard", "matern52_ard"}, base, gpcomp::train::make_folds(40, 3), options);
  EXPECT_FALSE(overlapped) << "the progress callback ran on two threads at once";
  EXPECT_EQ(total, 8);  // 2 kernels x (3 folds + all data)
  EXPECT_EQ(finished_events, 8);
  EXPECT_TRUE(finished_in_order);
  EXPECT_FALSE(progress_after_finish);
  EXPECT_EQ(finished_fits.size(), 8u);
  // Every fit, fold or all-data, reported its evaluations (at least the end of each start).
  for (int k = 0; k < 2; ++k) {
    for (int f = -1; f < 3; ++f) {
      EXPECT_GE(evaluation_events[std::make_pair(k, f)], 2) << "kernel " << k << ", fold " << f;
    }
  }
  ASSERT_EQ(cv.kernels.size(), 2u);
}

TEST(CrossValidate, LooMatchesBruteForceAtFixedHyperparameters) {
  const auto data = synthetic(25, 4, [](double a, double b) { return std::cos(a) * b; }, 0.1);
  gpcomp::train::FitOptions base = quick_options();
  base.optimizer.name = "none";
  gpcomp::train::CrossValidationOptions options;
  options.with_kfold = false;
  options.with_loo = true;
  const auto cv = gpcomp::train::cross_validate(data, {"matern52_ard"}, base, {}, options);
  const gpcomp::train::KernelCvResult& r = cv.kernels[0];
  const gpcomp::runtime::Model& full = r.model;
  const gpcomp::runtime::OutputModel& om = full.outputs[0];
  ASSERT_EQ(r.loo_means.size(), 1u);
  const Eigen::Index n = data.rows();
  // K = N folds, each refitted (factorised) on the other N - 1 rows at the all-data
  // hyperparameters and standardisation, predicted through the Predictor.
  for (const gpcomp::train::Fold& fold : gpcomp::train::make_folds(n, static_cast<int>(n))) {
    ASSERT_EQ(fold.test.size(), 1u);
    const Eigen::Index i = fold.test[0];
    gpcomp::runtime::Model model = full;
    model.training_inputs.resize(n - 1, data.input_dim());
    Eigen::VectorXd z(n - 1);
    for (std::size_t p = 0; p < fold.train.size(); ++p) {
      const Eigen::Index row = fold.train[p];
      model.training_inputs.row(static_cast<Eigen::Index>(p)) = full.training_inputs.row(row);
      z[static_cast<Eigen::Index>(p)] = (data.outputs(row, 0) - om.target_mean) / om.target_scale;
    }
    gpcomp::train::ExactGpOptions gp_options;
    gp_options.threads = 1;
    gpcomp::train::ExactGp gp(om.kernel, model.training_inputs, z, gp_options);
    const gpcomp::train::ExactPosterior post = gp.posterior(om.log_parameters);
    ASSERT_EQ(post.jitter, 0.0);
    model.outputs[0].alpha = post.alpha;
    model.outputs[0].cholesky = post.cholesky;
    model.outputs[0].jitter = post.jitter;
    gpcomp::runtime::Predictor predictor(std::make_shared<const gpcomp::runtime::Model>(model), gpcomp::runtime::VarianceKind::observation);
    const Eigen::VectorXd x = data.inputs.row(i).transpose();
    double mean = 0.0, var = 0.0;
    ASSERT_EQ(predictor.predict(x.data(), &mean, &var), gpcomp::runtime::PredictStatus::ok);
    EXPECT_NEAR(r.loo_means[0][i], mean, 1e-8 * std::max(1.0, std::abs(mean))) << "row " << i;
    EXPECT_NEAR(r.loo_variances[0][i], var, 1e-8 * std::max(1.0, var)) << "row " << i;
  }
  // The metrics are those of the LOO predictions.
  ASSERT_EQ(r.loo.size(), 1u);
  EXPECT_EQ(r.loo[0].count, static_cast<std::size_t>(n));
  EXPECT_TRUE(std::isfinite(r.loo_msll));
  EXPECT_DOUBLE_EQ(r.loo_smse, r.loo[0].smse);
}

}  // namespace
