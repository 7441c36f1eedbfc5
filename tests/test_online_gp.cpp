// OnlineGp against batch recomputation: after thousands of adds and removals, the online model
// must predict what a frozen GP fitted (at the same hyperparameters) on the same window predicts.
#include <gtest/gtest.h>

#include "test_support.hpp"

#include <algorithm>
#include <chrono>
#include <thread>
#include <cmath>
#include <iostream>
#include <memory>
#include <random>
#include <string>

#include "gpcomp/runtime/error.hpp"
#include "gpcomp/runtime/local_gp.hpp"
#include "gpcomp/runtime/online_gp.hpp"
#include "gpcomp/runtime/predictor.hpp"
#include "gpcomp/train/basis.hpp"
#include "gpcomp/train/exact_gp.hpp"
#include "gpcomp/train/online_retraining.hpp"
#include "gpcomp/train/sparse_gp.hpp"
#include "gpcomp/train/standardization.hpp"

namespace gpcomp::train {
using runtime::AddResult;
using runtime::AddTrigger;
using runtime::BasisFamily;
using runtime::Kernel;
using runtime::LocalGp;
using runtime::LocalOptions;
using runtime::Model;
using runtime::ModelMethod;
using runtime::OnlineGp;
using runtime::OnlineOptions;
using runtime::OutputModel;
using runtime::PredictStatus;
using runtime::Predictor;
using runtime::Standardization;
using runtime::VarianceKind;
using runtime::method_name;

namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;
using test_support::random_normal;

double truth(const Eigen::Ref<const VectorXd>& x, Index output) {
  return std::sin(x[0]) + 0.5 * std::cos(2.0 * x[1]) + 0.3 * x.sum() + 0.2 * static_cast<double>(output) * x[0];
}

struct Scenario {
  Index d = 3;
  std::vector<std::string> specs = {"se_ard", "matern52_ard + linear"};
  BasisFamily basis = BasisFamily::none;
  double prior_sd = 2.0;  // normal prior on beta
};

// The model of one window: standardised inputs z (n x d) and targets (n x outputs), posterior at
// the fixed hyperparameters theta_o, beta's normal prior with the given sd.
std::shared_ptr<Model> batch_model(const Scenario& s, const Standardization& input_standardization,
                                   const std::vector<Standardization>& target_standardization, const MatrixXd& z,
                                   const MatrixXd& targets, double prior_sd) {
  auto model = std::make_shared<Model>();
  for (Index k = 0; k < s.d; ++k) model->input_names.push_back(std::string("x").append(std::to_string(k)));
  model->input_standardization = input_standardization;
  model->training_inputs = z;
  model->basis = s.basis;
  model->basis_names = basis_column_names(s.basis, model->input_names);
  const MatrixXd h = basis_matrix(s.basis, z);
  for (std::size_t o = 0; o < s.specs.size(); ++o) {
    const Kernel kernel = Kernel::parse(s.specs[o], static_cast<int>(s.d));
    VectorXd theta = VectorXd::Constant(kernel.parameter_count() + 1, -0.3 + 0.2 * static_cast<double>(o));
    theta[theta.size() - 1] = std::log(0.01);
    ExactGpOptions options;
    options.basis_prior.kind = BasisPrior::Kind::normal;
    options.basis_prior.sd = prior_sd;
    ExactGp gp(kernel, z, targets.col(static_cast<Index>(o)), options, h);
    const ExactPosterior post = gp.posterior(theta);
    OutputModel out = test_support::output_model(std::string("y").append(std::to_string(o)), kernel, theta,
                                                 target_standardization[o].mean[0], target_standardization[o].scale[0],
                                                 post);
    if (s.basis != BasisFamily::none) {
      out.basis_mean = post.basis.mean;
      out.basis_covariance = post.basis.covariance;
      out.basis_solve = post.basis_solve;
    }
    model->outputs.push_back(std::move(out));
  }
  return model;
}

struct Problem {
  Scenario setup;
  Standardization inputs;
  std::vector<Standardization> targets;
  std::shared_ptr<Model> model;
};

Problem make_problem(const Scenario& s, Index rows) {
  Problem p;
  p.setup = s;
  const MatrixXd raw = 1.5 * random_normal(rows, s.d, 3).array() + 0.5;
  p.inputs = fit_standardization(raw);
  MatrixXd y(rows, static_cast<Index>(s.specs.size())), ys(rows, y.cols());
  for (Index o = 0; o < y.cols(); ++o) {
    for (Index i = 0; i < rows; ++i) y(i, o) = truth(raw.row(i).transpose(), o);
    y.col(o) += 0.05 * random_normal(rows, 1, 5 + static_cast<unsigned>(o)).col(0);
    p.targets.push_back(fit_standardization(y.col(o)));
    ys.col(o) = standardize(y.col(o), p.targets.back()).col(0);
  }
  p.model = batch_model(s, p.inputs, p.targets, standardize(raw, p.inputs), ys, s.prior_sd);
  return p;
}

// Largest relative difference of means and variances over test points: online vs. a frozen GP on
// the online model's window (prior sd scaled by the forgetting weight: w P0 = (sd^2 / w)^-1 I).
double worst_difference(const Problem& p, OnlineGp& online, const MatrixXd& test) {
  const Index m = online.output_dim();
  MatrixXd targets(online.size(), m);
  for (Index o = 0; o < m; ++o) targets.col(o) = online.window_targets(o);
  auto reference = batch_model(p.setup, p.inputs, p.targets, online.window_inputs(), targets,
                               p.setup.prior_sd / std::sqrt(online.prior_weight()));
  Predictor frozen(reference);
  double worst = 0.0;
  VectorXd mean_online(m), var_online(m), mean_batch(m), var_batch(m);
  for (Index i = 0; i < test.rows(); ++i) {
    const VectorXd x = test.row(i).transpose();
    EXPECT_EQ(online.predict(x.data(), mean_online.data(), var_online.data()), PredictStatus::ok);
    EXPECT_EQ(frozen.predict(x.data(), mean_batch.data(), var_batch.data()), PredictStatus::ok);
    for (Index o = 0; o < m; ++o) {
      worst = std::max(worst, std::abs(mean_online[o] - mean_batch[o]) / std::max(1.0, std::abs(mean_batch[o])));
      worst = std::max(worst, std::abs(var_online[o] - var_batch[o]) / std::max(1e-3, var_batch[o]));
    }
  }
  return worst;
}

OnlineOptions online_options(Index capacity, double forgetting = 1.0, AddTrigger trigger = {}) {
  OnlineOptions o;
  o.capacity = capacity;
  o.forgetting = forgetting;
  o.trigger = trigger;
  return o;
}

AddTrigger trigger_of(AddTrigger::Kind kind, double kappa, double variance_ratio) {
  AddTrigger t;
  t.kind = kind;
  t.kappa = kappa;
  t.variance_ratio = variance_ratio;
  return t;
}

MatrixXd test_points(Index d, unsigned seed) { return 1.5 * random_normal(20, d, seed).array() + 0.5; }

// A stream of observations: inputs drifting through the space, noisy targets.
struct Stream {
  std::mt19937 rng{17};
  std::normal_distribution<double> normal;
  VectorXd x, y;
  Stream(Index d, Index m) : x(d), y(m) {}
  void next(Index step) {
    for (Index k = 0; k < x.size(); ++k) x[k] = 0.5 + 1.5 * std::sin(0.003 * static_cast<double>(step) * (k + 1)) + 0.5 * normal(rng);
    for (Index o = 0; o < y.size(); ++o) y[o] = truth(x, o) + 0.05 * normal(rng);
  }
};

TEST(OnlineGp, StartsAsTheFrozenModel) {
  for (BasisFamily basis : {BasisFamily::none, BasisFamily::linear}) {
    Scenario s;
    s.basis = basis;
    const Problem p = make_problem(s, 60);
    OnlineGp online(p.model, online_options(100));
    EXPECT_EQ(online.size(), 60);
    Predictor frozen(p.model);
    const MatrixXd test = test_points(s.d, 9);
    VectorXd m1(2), v1(2), m2(2), v2(2);
    for (Index i = 0; i < test.rows(); ++i) {
      const VectorXd x = test.row(i).transpose();
      ASSERT_EQ(online.predict(x.data(), m1.data(), v1.data()), PredictStatus::ok);
      ASSERT_EQ(frozen.predict(x.data(), m2.data(), v2.data()), PredictStatus::ok);
      for (Index o = 0; o < 2; ++o) {
        EXPECT_NEAR(m1[o], m2[o], 1e-9 * std::max(1.0, std::abs(m2[o])));
        EXPECT_NEAR(v1[o], v2[o], 1e-9 * std::max(1e-3, v2[o]));
      }
    }
  }
}

TEST(OnlineGp, RecoversTheFitsPriorOnBeta) {
  Scenario s;
  s.basis = BasisFamily::linear;
  s.prior_sd = 2.0;
  const Problem p = make_problem(s, 80);
  OnlineGp online(p.model, online_options(100));
  for (Index o = 0; o < 2; ++o) {
    const MatrixXd expected = MatrixXd::Identity(s.d + 1, s.d + 1) / (s.prior_sd * s.prior_sd);
    EXPECT_LT((online.basis_prior_precision(o) - expected).norm(), 1e-8);
    EXPECT_LT(online.basis_prior_information(o).norm(), 1e-8);  // prior mean 0
  }
}

TEST(OnlineGp, KeepsTheLastTrainingRowsWhenTheModelHasMore) {
  Scenario s;
  const Problem p = make_problem(s, 80);
  OnlineGp online(p.model, online_options(30));
  EXPECT_EQ(online.size(), 30);
  EXPECT_EQ(online.window_inputs(), p.model->training_inputs.bottomRows(30));
  EXPECT_LT(worst_difference(p, online, test_points(s.d, 4)), 1e-9);
}

// The equivalence test: 10,000 adds through a window of 50 (9,950 removals).
void run_equivalence(BasisFamily basis, double forgetting, const char* label) {
  Scenario s;
  s.basis = basis;
  const Problem p = make_problem(s, 40);
  OnlineGp online(p.model, online_options(50, forgetting));
  Stream stream(s.d, 2);
  const MatrixXd test = test_points(s.d, 21);
  double worst = 0.0;
  for (Index step = 0; step < 10000; ++step) {
    stream.next(step);
    ASSERT_EQ(online.add(stream.x.data(), stream.y.data()), AddResult::added) << "step " << step;
    if ((step + 1) % 2500 == 0) worst = std::max(worst, worst_difference(p, online, test));
  }
  EXPECT_EQ(online.size(), 50);
  EXPECT_EQ(online.added(), 10000u);
  EXPECT_EQ(online.rejected(), 0u);
  EXPECT_EQ(online.basis_failures(), 0u);
  EXPECT_LT(worst, 1e-8);
  std::cout << "[ drift ] " << label << ": worst relative difference to the batch GP after 10,000 adds: " << worst
            << "\n";
  ::testing::Test::RecordProperty("worst_relative_difference", std::to_string(worst));
}

TEST(OnlineGp, TenThousandAddsMatchTheBatchGp) { run_equivalence(BasisFamily::none, 1.0, "no basis"); }
TEST(OnlineGp, TenThousandAddsMatchTheBatchGpWithABasis) { run_equivalence(BasisFamily::linear, 1.0, "linear basis"); }
TEST(OnlineGp, ForgettingScalesThePriorOnBeta) {
  run_equivalence(BasisFamily::linear, 0.9995, "linear basis, forgetting 0.9995");
}

TEST(OnlineGp, RefactorGivesTheSamePredictions) {
  Scenario s;
  s.basis = BasisFamily::linear;
  const Problem p = make_problem(s, 40);
  OnlineGp online(p.model, online_options(50));
  Stream stream(s.d, 2);
  for (Index step = 0; step < 3000; ++step) {
    stream.next(step);
    online.add(stream.x.data(), stream.y.data());
  }
  const MatrixXd test = test_points(s.d, 8);
  MatrixXd before(test.rows(), 4);
  VectorXd m(2), v(2);
  for (Index i = 0; i < test.rows(); ++i) {
    online.predict(test.row(i).transpose().eval().data(), m.data(), v.data());
    before.row(i) << m.transpose(), v.transpose();
  }
  ASSERT_TRUE(online.refactor());
  for (Index i = 0; i < test.rows(); ++i) {
    online.predict(test.row(i).transpose().eval().data(), m.data(), v.data());
    for (Index o = 0; o < 2; ++o) {
      EXPECT_NEAR(m[o], before(i, o), 1e-9 * std::max(1.0, std::abs(m[o])));
      EXPECT_NEAR(v[o], before(i, 2 + o), 1e-9 * std::max(1e-3, v[o]));
    }
  }
}

TEST(OnlineGp, ErrorTriggerAddsOnlyWhereTheModelIsWrong) {
  Scenario s;
  const Problem p = make_problem(s, 60);
  OnlineGp online(p.model, online_options(100, 1.0, trigger_of(AddTrigger::Kind::error, 3.0, 0.5)));
  // While nothing is added the online model is the frozen one, so the test knows which points fire.
  Predictor frozen(p.model, VarianceKind::observation);
  VectorXd x(3), mean(2), variance(2), y(2);
  std::mt19937 rng(5);
  std::normal_distribution<double> normal;
  for (int step = 0; step < 50; ++step) {
    for (Index k = 0; k < 3; ++k) x[k] = 0.5 + 1.5 * normal(rng);
    frozen.predict(x.data(), mean.data(), variance.data());
    const bool last = step == 49;  // off by 5 sigma on one output; the others by 2.9 sigma
    for (Index o = 0; o < 2; ++o) y[o] = mean[o] + (last && o == 1 ? 5.0 : 2.9) * std::sqrt(variance[o]);
    EXPECT_EQ(online.add(x.data(), y.data()), last ? AddResult::added : AddResult::skipped) << "step " << step;
  }
  EXPECT_EQ(online.added(), 1u);
  EXPECT_EQ(online.skipped(), 49u);
  EXPECT_EQ(online.size(), 61);
}

TEST(OnlineGp, VarianceTriggerAddsFarFromTheData) {
  Scenario s;
  const Problem p = make_problem(s, 60);
  OnlineGp online(p.model, online_options(100, 1.0, trigger_of(AddTrigger::Kind::variance, 2.0, 0.5)));
  VectorXd y = VectorXd::Zero(2);
  const VectorXd inside = p.model->input_standardization.mean;  // the data's centre
  const VectorXd far = inside.array() + 50.0;
  EXPECT_EQ(online.add(inside.data(), y.data()), AddResult::skipped);
  EXPECT_EQ(online.add(far.data(), y.data()), AddResult::added);
  EXPECT_EQ(online.add(far.data(), y.data()), AddResult::skipped);  // now known there
  EXPECT_EQ(online.added(), 1u);
  EXPECT_EQ(online.skipped(), 2u);
}

TEST(OnlineGp, BadInputLeavesTheWindowUnchanged) {
  Scenario s;
  const Problem p = make_problem(s, 20);
  OnlineGp online(p.model, online_options(30));
  VectorXd x = VectorXd::Constant(3, 0.1), y = VectorXd::Zero(2);
  x[1] = std::nan("");
  EXPECT_EQ(online.add(x.data(), y.data()), AddResult::bad_input);
  x[1] = 0.0;
  y[0] = INFINITY;
  EXPECT_EQ(online.add(x.data(), y.data()), AddResult::bad_input);
  EXPECT_EQ(online.add(nullptr, y.data()), AddResult::bad_input);
  y[0] = 1e300;  // finite, but beyond 1e100 standardised: its products could overflow
  EXPECT_EQ(online.add(x.data(), y.data()), AddResult::bad_input);
  EXPECT_EQ(online.size(), 20);
  VectorXd m(2);
  x[1] = std::nan("");
  EXPECT_EQ(online.predict(x.data(), m.data()), PredictStatus::non_finite_input);
}

TEST(OnlineGp, RefusesWhatItCannotUpdate) {
  Scenario s;
  const Problem p = make_problem(s, 20);
  const auto message = [&](const OnlineOptions& o) {
    return test_support::error_message([&] { OnlineGp online(p.model, o); }, ErrorCode::usage);
  };
  EXPECT_TRUE(test_support::contains(message(online_options(0)), "capacity"));
  EXPECT_TRUE(test_support::contains(message(online_options(10, 0.0)), "forgetting"));
  EXPECT_TRUE(test_support::contains(message(online_options(10, 1.5)), "forgetting"));
  auto no_variance = std::make_shared<Model>(*p.model);
  for (OutputModel& o : no_variance->outputs) o.cholesky.resize(0, 0);
  EXPECT_TRUE(test_support::contains(
      test_support::error_message([&] { OnlineGp online(no_variance, {}); }, ErrorCode::usage), "Cholesky"));
}


// Retrainer (the swap itself is counted for allocations in test_predictor_allocation.cpp; here
// under ThreadSanitizer too): a loop that feeds a plant whose output jumps, at 1 kHz.
struct LoopResult {
  int accepted = 0;
  double final_error = 0.0;  // |mean - truth| at the last step
};

// Runs `steps` steps at 1 kHz, then, as a slow build (sanitizers) may still be fitting, keeps
// stepping until `published` models were published and accepted (at most 120 s more).
LoopResult run_loop(Retrainer& retrainer, int steps, double jump_time, double jump, int request_at = -1,
                    std::uint64_t published = 0) {
  LoopResult result;
  VectorXd x(3), y(2), mean(2);
  auto tick = std::chrono::steady_clock::now();
  const int most = steps + 120000;
  for (int k = 0; k < most; ++k) {
    if (k >= steps && retrainer.published() >= published && static_cast<std::uint64_t>(result.accepted) >= published) break;
    tick += std::chrono::milliseconds(1);
    if (retrainer.accept()) ++result.accepted;
    if (k == request_at) retrainer.request();
    const double t = 1e-3 * k;
    x << 0.5 + std::sin(0.9 * t), 0.5 + std::cos(0.4 * t), 0.5 + std::sin(1.3 * t);
    for (Index o = 0; o < 2; ++o) y[o] = truth(x, o) + (t >= jump_time ? jump : 0.0);
    retrainer.online().predict(x.data(), mean.data());
    result.final_error = std::abs(mean[0] - y[0]);
    retrainer.online().add(x.data(), y.data());
    retrainer.offer(x.data(), y.data());
    std::this_thread::sleep_until(tick);
  }
  return result;
}

RetrainingOptions retraining(double period, double drift_threshold) {
  RetrainingOptions options;
  options.period = period;
  options.max_rows = 200;
  options.online.capacity = 200;
  options.online.trigger.kind = AddTrigger::Kind::error;  // the loop's own model adds sparingly
  options.online.trigger.kappa = 3.0;
  options.fit.kernel = "se_ard";
  options.drift_threshold = drift_threshold;
  options.drift_window = 100;
  return options;
}

TEST(Retraining, PeriodicRefitsAreSwappedIn) {
  Scenario s;
  const Problem p = make_problem(s, 60);
  RetrainingOptions options = retraining(0.5, 0.0);
  // The worker drains the queue between fits only, and a fit under the sanitizers on a loaded
  // 2-core machine has taken longer than the default 4096 records last at 1 kHz (one fresh-clone
  // run dropped 193). This test is about the swap: the queue holds the whole run (3000 steps and
  // at most 120000 more), so a drop here is miscounting.
  options.queue_capacity = 124000;
  Retrainer retrainer(p.model, options);
  const LoopResult r = run_loop(retrainer, 3000, 1.0, 0.8, -1, 2);
  EXPECT_GE(retrainer.published(), 2u) << retrainer.last_failure();
  EXPECT_GE(r.accepted, 2);
  EXPECT_EQ(retrainer.dropped(), 0u);
  EXPECT_EQ(retrainer.failed_refits(), 0u) << retrainer.last_failure();
  EXPECT_LT(r.final_error, 0.4);  // the jump of 0.8 is (mostly) learned: the frozen model misses all of it
}

TEST(Retraining, DriftTriggersARefit) {
  Scenario s;
  const Problem p = make_problem(s, 60);
  Retrainer retrainer(p.model, retraining(1000.0, 9.0));  // only drift refits
  run_loop(retrainer, 2000, 0.8, 1.0, -1, 1);
  EXPECT_GE(retrainer.drift_refits(), 1u);
  EXPECT_GE(retrainer.published(), 1u) << retrainer.last_failure();
}

TEST(Retraining, RequestTriggersARefit) {
  Scenario s;
  const Problem p = make_problem(s, 60);
  Retrainer retrainer(p.model, retraining(1000.0, 0.0));
  const LoopResult r = run_loop(retrainer, 800, 1e9, 0.0, 100, 1);
  EXPECT_EQ(retrainer.published(), 1u) << retrainer.last_failure();
  EXPECT_EQ(retrainer.drift_refits(), 0u);
  EXPECT_EQ(r.accepted, 1);
}


// ---------------------------------------------------------------- sparse models

struct SparseProblem {
  Standardization inputs;
  std::vector<Standardization> targets;
  MatrixXd u;  // inducing inputs, standardised
  std::vector<Kernel> kernels;
  std::vector<VectorXd> thetas;
  ModelMethod method = ModelMethod::vfe;
};

// A sparse model of standardised rows z and targets (columns), at the problem's fixed U and theta.
std::shared_ptr<Model> sparse_model(const SparseProblem& p, const MatrixXd& z, const MatrixXd& targets) {
  auto model = std::make_shared<Model>();
  model->method = p.method;
  for (Index k = 0; k < z.cols(); ++k) model->input_names.push_back(std::string("x").append(std::to_string(k)));
  model->input_standardization = p.inputs;
  model->training_inputs = MatrixXd(0, z.cols());
  for (std::size_t o = 0; o < p.kernels.size(); ++o) {
    SparseGpOptions options;
    options.method = p.method;
    SparseGp gp(p.kernels[o], z, targets.col(static_cast<Index>(o)), p.u, options);
    const SparsePosterior post = gp.posterior(p.thetas[o]);
    OutputModel out;
    out.name = std::string("y").append(std::to_string(o));
    out.kernel = p.kernels[o];
    out.log_parameters = p.thetas[o];
    out.target_mean = p.targets[o].mean[0];
    out.target_scale = p.targets[o].scale[0];
    out.alpha = post.alpha;
    out.cholesky = post.inducing_cholesky;
    out.posterior_cholesky = post.posterior_cholesky;
    out.inducing_inputs = p.u;
    out.jitter = post.jitter;
    model->outputs.push_back(std::move(out));
  }
  return model;
}

SparseProblem sparse_problem(ModelMethod method, const MatrixXd& raw, const MatrixXd& y) {
  SparseProblem p;
  p.method = method;
  p.inputs = fit_standardization(raw);
  for (Index o = 0; o < y.cols(); ++o) p.targets.push_back(fit_standardization(y.col(o)));
  p.u = standardize(raw, p.inputs).topRows(20);
  for (const char* spec : {"se_ard", "matern52_ard"}) {
    p.kernels.push_back(Kernel::parse(spec, static_cast<int>(raw.cols())));
    VectorXd theta = VectorXd::Constant(p.kernels.back().parameter_count() + 1, 0.1);
    theta[theta.size() - 1] = std::log(0.02);
    p.thetas.push_back(theta);
  }
  return p;
}

MatrixXd standardized_targets(const SparseProblem& p, const MatrixXd& y) {
  MatrixXd out(y.rows(), y.cols());
  for (Index o = 0; o < y.cols(); ++o) out.col(o) = standardize(y.col(o), p.targets[static_cast<std::size_t>(o)]).col(0);
  return out;
}

double worst_sparse_difference(OnlineGp& online, Predictor& reference, const MatrixXd& test) {
  double worst = 0.0;
  VectorXd m1(2), v1(2), m2(2), v2(2);
  for (Index i = 0; i < test.rows(); ++i) {
    const VectorXd x = test.row(i).transpose();
    EXPECT_EQ(online.predict(x.data(), m1.data(), v1.data()), PredictStatus::ok);
    EXPECT_EQ(reference.predict(x.data(), m2.data(), v2.data()), PredictStatus::ok);
    for (Index o = 0; o < 2; ++o) {
      worst = std::max(worst, std::abs(m1[o] - m2[o]) / std::max(1.0, std::abs(m2[o])));
      worst = std::max(worst, std::abs(v1[o] - v2[o]) / std::max(1e-3, v2[o]));
    }
  }
  return worst;
}

// The equivalence for sparse models: 10,000 adds (lambda = 1) give the posterior of a
// sparse GP fitted on the training rows and the added ones, at the same U and hyperparameters.
TEST(OnlineSparseGp, TenThousandAddsMatchTheBatchSparseGp) {
  for (ModelMethod method : {ModelMethod::vfe, ModelMethod::fitc}) {
    SCOPED_TRACE(method_name(method));
    const MatrixXd raw = 1.5 * random_normal(40, 3, 3).array() + 0.5;
    MatrixXd y(40, 2);
    for (Index i = 0; i < 40; ++i)
      for (Index o = 0; o < 2; ++o) y(i, o) = truth(raw.row(i).transpose(), o);
    const SparseProblem p = sparse_problem(method, raw, y);
    const auto model = sparse_model(p, standardize(raw, p.inputs), standardized_targets(p, y));
    OnlineGp online(model, online_options(1));
    const MatrixXd test = test_points(3, 31);
    {
      Predictor frozen(model);
      EXPECT_LT(worst_sparse_difference(online, frozen, test), 1e-9);  // starts as the frozen model
    }
    Stream stream(3, 2);
    MatrixXd all_raw(40 + 10000, 3), all_y(40 + 10000, 2);
    all_raw.topRows(40) = raw;
    all_y.topRows(40) = y;
    for (Index step = 0; step < 10000; ++step) {
      stream.next(step);
      ASSERT_EQ(online.add(stream.x.data(), stream.y.data()), AddResult::added);
      all_raw.row(40 + step) = stream.x.transpose();
      all_y.row(40 + step) = stream.y.transpose();
    }
    const auto batch = sparse_model(p, standardize(all_raw, p.inputs), standardized_targets(p, all_y));
    Predictor reference(batch);
    const double worst = worst_sparse_difference(online, reference, test);
    EXPECT_LT(worst, 1e-8);
    std::cout << "[ drift ] " << method_name(method) << ": worst relative difference to the batch sparse GP after 10,000 adds: "
              << worst << "\n";
    EXPECT_EQ(online.size(), 0);
  }
}

// Forgetting: B = lambda^t B_0 + sum_i lambda^(t - i) x_i x_i^T and the same weights on c's
// information, recomputed densely from the kernel's reference evaluation.
TEST(OnlineSparseGp, ForgettingWeighsEveryTerm) {
  const MatrixXd raw = 1.5 * random_normal(40, 3, 4).array() + 0.5;
  MatrixXd y(40, 2);
  for (Index i = 0; i < 40; ++i)
    for (Index o = 0; o < 2; ++o) y(i, o) = truth(raw.row(i).transpose(), o);
  const SparseProblem p = sparse_problem(ModelMethod::fitc, raw, y);
  const auto model = sparse_model(p, standardize(raw, p.inputs), standardized_targets(p, y));
  const double lambda = 0.999;
  OnlineGp online(model, online_options(1, lambda));
  std::vector<MatrixXd> b;
  std::vector<VectorXd> w;
  for (Index o = 0; o < 2; ++o) {
    const OutputModel& out = model->outputs[static_cast<std::size_t>(o)];
    const MatrixXd lb = out.posterior_cholesky.triangularView<Eigen::Lower>();
    b.push_back(lb * lb.transpose());
    w.push_back(lb * (lb.transpose() * (out.cholesky.triangularView<Eigen::Lower>().transpose() * out.alpha)));
  }
  Stream stream(3, 2);
  for (Index step = 0; step < 3000; ++step) {
    stream.next(step);
    ASSERT_EQ(online.add(stream.x.data(), stream.y.data()), AddResult::added);
    const VectorXd z = standardize(stream.x.transpose(), p.inputs).row(0).transpose();
    for (Index o = 0; o < 2; ++o) {
      const OutputModel& out = model->outputs[static_cast<std::size_t>(o)];
      VectorXd k(p.u.rows());
      for (Index j = 0; j < p.u.rows(); ++j) k[j] = out.kernel.evaluate(out.log_parameters.data(), p.u.row(j).transpose().eval().data(), z.data());
      const VectorXd v = out.cholesky.triangularView<Eigen::Lower>().solve(k);
      const double g = out.noise_variance() + out.kernel.evaluate(out.log_parameters.data(), z.data(), z.data()) - v.squaredNorm();
      const double target = (stream.y[o] - out.target_mean) / out.target_scale;
      b[static_cast<std::size_t>(o)] = lambda * b[static_cast<std::size_t>(o)] + v * v.transpose() / g;
      w[static_cast<std::size_t>(o)] = lambda * w[static_cast<std::size_t>(o)] + v * target / g;
    }
  }
  EXPECT_NEAR(online.prior_weight(), std::pow(lambda, 3000), 1e-12);
  const MatrixXd test = test_points(3, 33);
  double worst = 0.0;
  VectorXd mean(2), variance(2);
  for (Index i = 0; i < test.rows(); ++i) {
    const VectorXd x = test.row(i).transpose();
    online.predict(x.data(), mean.data(), variance.data());
    const VectorXd z = standardize(x.transpose(), p.inputs).row(0).transpose();
    for (Index o = 0; o < 2; ++o) {
      const OutputModel& out = model->outputs[static_cast<std::size_t>(o)];
      VectorXd k(p.u.rows());
      for (Index j = 0; j < p.u.rows(); ++j) k[j] = out.kernel.evaluate(out.log_parameters.data(), p.u.row(j).transpose().eval().data(), z.data());
      const VectorXd v = out.cholesky.triangularView<Eigen::Lower>().solve(k);
      const Eigen::LLT<MatrixXd> llt(b[static_cast<std::size_t>(o)]);
      const double m = v.dot(llt.solve(w[static_cast<std::size_t>(o)]));
      const double var = out.kernel.evaluate(out.log_parameters.data(), z.data(), z.data()) - v.squaredNorm() + v.dot(llt.solve(v));
      const double expected_mean = out.target_mean + out.target_scale * m;
      const double expected_var = out.target_scale * out.target_scale * var;
      worst = std::max(worst, std::abs(mean[o] - expected_mean) / std::max(1.0, std::abs(expected_mean)));
      worst = std::max(worst, std::abs(variance[o] - expected_var) / std::max(1e-3, expected_var));
    }
  }
  EXPECT_LT(worst, 1e-8);
}

// Strong forgetting with data at one point: the directions it does not excite would shrink to
// singular; the floor keeps B positive definite and every prediction finite.
TEST(OnlineSparseGp, ForgettingStopsBeforeBLosesDefiniteness) {
  const MatrixXd raw = 1.5 * random_normal(40, 3, 7).array() + 0.5;
  MatrixXd y(40, 2);
  for (Index i = 0; i < 40; ++i)
    for (Index o = 0; o < 2; ++o) y(i, o) = truth(raw.row(i).transpose(), o);
  const SparseProblem p = sparse_problem(ModelMethod::vfe, raw, y);
  OnlineGp online(sparse_model(p, standardize(raw, p.inputs), standardized_targets(p, y)), online_options(1, 0.9));
  const VectorXd x = raw.row(0).transpose(), target = y.row(0).transpose();
  for (int step = 0; step < 2000; ++step) ASSERT_EQ(online.add(x.data(), target.data()), AddResult::added);
  EXPECT_GT(online.basis_failures(), 0u);
  VectorXd mean(2), variance(2);
  const MatrixXd test = test_points(3, 35);
  for (Index i = 0; i < test.rows(); ++i) {
    ASSERT_EQ(online.predict(test.row(i).transpose().eval().data(), mean.data(), variance.data()), PredictStatus::ok);
    EXPECT_TRUE(mean.allFinite() && variance.allFinite());
  }
  online.predict(x.data(), mean.data(), variance.data());
  EXPECT_NEAR(mean[0], target[0], 0.05);  // where the data are, the fit follows them
}

TEST(OnlineSparseGp, RefusesABasis) {
  const MatrixXd raw = random_normal(40, 3, 5);
  const MatrixXd y = random_normal(40, 2, 6);
  const SparseProblem p = sparse_problem(ModelMethod::vfe, raw, y);
  auto model = sparse_model(p, standardize(raw, p.inputs), standardized_targets(p, y));
  model->basis = BasisFamily::constant;
  for (OutputModel& o : model->outputs) {
    o.basis_mean = VectorXd::Zero(1);
    o.basis_covariance = MatrixXd::Identity(1, 1);
    o.basis_solve = MatrixXd::Zero(o.inducing_inputs.rows(), 1);
  }
  model->basis_names = {"1"};
  EXPECT_TRUE(test_support::contains(
      test_support::error_message([&] { OnlineGp online(model, online_options(10)); }, ErrorCode::usage), "basis"));
}

TEST(OnlineSparseGp, RefusesAHugeTarget) {
  const MatrixXd raw = random_normal(40, 3, 5);
  const MatrixXd y = random_normal(40, 2, 6);
  const SparseProblem p = sparse_problem(ModelMethod::fitc, raw, y);
  OnlineGp online(sparse_model(p, standardize(raw, p.inputs), standardized_targets(p, y)), online_options(1));
  const VectorXd x = raw.row(0).transpose();
  VectorXd target = y.row(0).transpose(), before(2), after(2);
  online.predict(x.data(), before.data());
  target[1] = 1e300;
  EXPECT_EQ(online.add(x.data(), target.data()), AddResult::bad_input);
  online.predict(x.data(), after.data());
  EXPECT_EQ(before, after);
  EXPECT_EQ(online.added(), 0u);
}

// ---------------------------------------------------------------- LocalGp

LocalOptions local_options(Index expert_size, Index max_points, double overlap = 0.1, Index max_experts = 0) {
  LocalOptions o;
  o.expert_size = expert_size;
  o.max_points = max_points;
  o.overlap = overlap;
  o.max_experts = max_experts;
  return o;
}

// The frozen GP (at the model's hyperparameters) of one expert's points.
std::shared_ptr<Model> expert_batch_model(const Problem& p, const LocalGp& local, Index expert) {
  const Index m = local.output_dim();
  MatrixXd targets(local.expert_inputs(expert).rows(), m);
  for (Index o = 0; o < m; ++o) targets.col(o) = local.expert_targets(expert, o);
  return batch_model(p.setup, p.inputs, p.targets, local.expert_inputs(expert), targets, p.setup.prior_sd);
}

// Largest difference (relative as in worst_difference) between the local GP and the batch GP of
// the expert each test point routes to; overlap 0, so that one expert predicts.
double worst_expert_difference(const Problem& p, LocalGp& local, const MatrixXd& test) {
  const Index m = local.output_dim();
  double worst = 0.0;
  VectorXd mean_local(m), var_local(m), mean_batch(m), var_batch(m);
  for (Index i = 0; i < test.rows(); ++i) {
    const VectorXd x = test.row(i).transpose();
    Predictor frozen(expert_batch_model(p, local, local.expert_for(x.data())));
    EXPECT_EQ(local.predict(x.data(), mean_local.data(), var_local.data()), PredictStatus::ok);
    EXPECT_EQ(frozen.predict(x.data(), mean_batch.data(), var_batch.data()), PredictStatus::ok);
    for (Index o = 0; o < m; ++o) {
      worst = std::max(worst, std::abs(mean_local[o] - mean_batch[o]) / std::max(1.0, std::abs(mean_batch[o])));
      worst = std::max(worst, std::abs(var_local[o] - var_batch[o]) / std::max(1e-3, var_batch[o]));
    }
  }
  return worst;
}

TEST(LocalGp, StartsAsTheFrozenModelInOneExpert) {
  const Problem p = make_problem(Scenario{}, 60);
  LocalGp local(p.model, local_options(100, 100));
  EXPECT_EQ(local.size(), 60);
  EXPECT_EQ(local.experts(), 1);
  EXPECT_EQ(local.added(), 60u);
  Predictor frozen(p.model);
  const MatrixXd test = test_points(3, 9);
  VectorXd m1(2), v1(2), m2(2), v2(2);
  for (Index i = 0; i < test.rows(); ++i) {
    const VectorXd x = test.row(i).transpose();
    ASSERT_EQ(local.predict(x.data(), m1.data(), v1.data()), PredictStatus::ok);
    ASSERT_EQ(frozen.predict(x.data(), m2.data(), v2.data()), PredictStatus::ok);
    for (Index o = 0; o < 2; ++o) {
      EXPECT_NEAR(m1[o], m2[o], 1e-9 * std::max(1.0, std::abs(m2[o])));
      EXPECT_NEAR(v1[o], v2[o], 1e-9 * std::max(1e-3, v2[o]));
    }
  }
}

// The equivalence test: 10,000 adds through one expert of 200 points (9,860 removals of
// the oldest by Givens rotations), against the batch GP of the points it keeps.
TEST(LocalGp, TenThousandAddsThroughOneExpertMatchTheBatchGp) {
  const Problem p = make_problem(Scenario{}, 60);
  LocalGp local(p.model, local_options(200, 200, 0.1, 1));
  Stream stream(3, 2);
  const MatrixXd test = test_points(3, 21);
  double worst = 0.0;
  for (Index step = 0; step < 10000; ++step) {
    stream.next(step);
    ASSERT_EQ(local.add(stream.x.data(), stream.y.data()), AddResult::added) << "step " << step;
    if ((step + 1) % 2500 == 0) worst = std::max(worst, worst_expert_difference(p, local, test));
  }
  EXPECT_EQ(local.size(), 200);
  EXPECT_EQ(local.experts(), 1);
  EXPECT_EQ(local.splits(), 0u);
  EXPECT_EQ(local.dropped(), 60u + 10000u - 200u);
  EXPECT_EQ(local.rejected(), 0u);
  EXPECT_LT(worst, 1e-9);
  std::cout << "[ drift ] one expert of 200: worst relative difference to the batch GP after 10,000 adds: " << worst << "\n";
  ::testing::Test::RecordProperty("worst_relative_difference", std::to_string(worst));
}

TEST(LocalGp, EachExpertIsTheBatchGpOfItsPoints) {
  const Problem p = make_problem(Scenario{}, 40);
  LocalGp local(p.model, local_options(30, 5000, 0.0));
  Stream stream(3, 2);
  for (Index step = 0; step < 1500; ++step) {
    stream.next(step);
    ASSERT_EQ(local.add(stream.x.data(), stream.y.data()), AddResult::added);
  }
  EXPECT_EQ(local.size(), 1540);
  EXPECT_GT(local.experts(), 40);
  EXPECT_EQ(local.splits(), static_cast<std::uint64_t>(local.experts() - 1));
  EXPECT_EQ(local.dropped(), 0u);
  Index kept = 0;
  for (Index e = 0; e < local.experts(); ++e) {
    EXPECT_LE(local.expert_inputs(e).rows(), 30);
    kept += local.expert_inputs(e).rows();
  }
  EXPECT_EQ(kept, local.size());
  EXPECT_LT(worst_expert_difference(p, local, test_points(3, 23)), 1e-9);
}

// One split of the training rows' expert: across the band the prediction is the two experts'
// mixture, with the route's weight linear in the split coordinate, times each expert's precision
// (or alone).
void expect_blend_across_the_band(bool precision_weights) {
  const Problem p = make_problem(Scenario{}, 60);
  const double overlap = 0.5;
  LocalOptions options = local_options(60, 1000, overlap);
  options.precision_weights = precision_weights;
  LocalGp local(p.model, options);
  const MatrixXd& z = p.model->training_inputs;
  Index dim = 0;
  double extent = 0.0;
  for (Index k = 0; k < z.cols(); ++k) {
    // The widest in length scales: both outputs' kernels have one length scale for every input.
    const double e = z.col(k).maxCoeff() - z.col(k).minCoeff();
    if (e > extent) {
      extent = e;
      dim = k;
    }
  }
  const double at = z.col(dim).mean(), band = overlap * extent / 2.0;
  // A point far on the left adds to the left expert after the split.
  VectorXd x = p.inputs.mean + p.inputs.scale.cwiseProduct(z.row(0).transpose());
  x[dim] = p.inputs.mean[dim] + p.inputs.scale[dim] * (at - 3.0 * band);
  const VectorXd y = VectorXd::Constant(2, 0.1);
  ASSERT_EQ(local.add(x.data(), y.data()), AddResult::added);
  ASSERT_EQ(local.splits(), 1u);
  ASSERT_EQ(local.experts(), 2);
  EXPECT_EQ(local.expert_inputs(0).rows() + local.expert_inputs(1).rows(), 61);
  EXPECT_TRUE((local.expert_inputs(0).col(dim).array() < at).all());
  EXPECT_TRUE((local.expert_inputs(1).col(dim).array() >= at).all());
  Predictor left(expert_batch_model(p, local, 0)), right(expert_batch_model(p, local, 1));
  VectorXd ml(2), vl(2), mr(2), vr(2), mean(2), var(2);
  int inside = 0;
  for (int i = 0; i <= 20; ++i) {
    const double zj = at - 2.0 * band + 4.0 * band * i / 20.0;
    x[dim] = p.inputs.mean[dim] + p.inputs.scale[dim] * zj;
    const double route = std::clamp((at + band - zj) / (2.0 * band), 0.0, 1.0);
    inside += route > 0.0 && route < 1.0;
    ASSERT_EQ(local.predict(x.data(), mean.data(), var.data()), PredictStatus::ok);
    left.predict(x.data(), ml.data(), vl.data());
    right.predict(x.data(), mr.data(), vr.data());
    for (Index o = 0; o < 2; ++o) {
      double wl = route, wr = 1.0 - route;
      if (precision_weights) {  // in standardised units, as the experts hold them
        const OutputModel& om = p.model->outputs[static_cast<std::size_t>(o)];
        const double scale2 = om.target_scale * om.target_scale, diagonal = om.noise_variance() + om.jitter;
        wl /= vl[o] / scale2 + diagonal;
        wr /= vr[o] / scale2 + diagonal;
      }
      const double total = wl + wr;
      wl /= total;
      wr /= total;
      const double expected = wl * ml[o] + wr * mr[o];
      const double expected_var = wl * (vl[o] + ml[o] * ml[o]) + wr * (vr[o] + mr[o] * mr[o]) - expected * expected;
      EXPECT_NEAR(mean[o], expected, 1e-9) << "z_j " << zj;
      EXPECT_NEAR(var[o], expected_var, 1e-9) << "z_j " << zj;
    }
  }
  EXPECT_GE(inside, 9);
}

TEST(LocalGp, BlendsTwoExpertsAcrossTheBand) { expect_blend_across_the_band(true); }
TEST(LocalGp, BlendsTwoExpertsByTheRouteAlone) { expect_blend_across_the_band(false); }

// A region the stream leaves keeps its experts while the pool is full and another region is
// learned: the receiving leaves make room, the others are untouched.
TEST(LocalGp, KeepsARegionItDoesNotRevisit) {
  const Problem p = make_problem(Scenario{}, 1);
  LocalGp local(p.model, local_options(20, 100, 0.0));
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  std::normal_distribution<double> normal;
  VectorXd x(3), y(2);
  const auto point = [&](double low, double high) {
    x << low + (high - low) * uniform(rng), 0.3 * normal(rng), 0.3 * normal(rng);
    for (Index o = 0; o < 2; ++o) y[o] = truth(x, o) + 0.05 * normal(rng);
  };
  for (int i = 0; i < 300; ++i) {
    point(-3.0, -1.0);
    local.add(x.data(), y.data());
  }
  EXPECT_EQ(local.experts(), 5);
  EXPECT_EQ(local.size(), 100);
  point(1.0, 3.0);
  const Index receiving = local.expert_for(x.data());
  MatrixXd test(0, 3);
  std::vector<VectorXd> before;
  for (int i = 0; i < 40; ++i) {
    point(-3.0, -1.0);
    if (local.expert_for(x.data()) == receiving) continue;
    test.conservativeResize(test.rows() + 1, 3);
    test.row(test.rows() - 1) = x.transpose();
    VectorXd mean(4);
    local.predict(x.data(), mean.data(), mean.data() + 2);
    before.push_back(mean);
  }
  ASSERT_GE(test.rows(), 20);
  const std::uint64_t dropped = local.dropped();
  for (int i = 0; i < 3000; ++i) {
    point(1.0, 3.0);
    local.add(x.data(), y.data());
  }
  EXPECT_GE(local.dropped(), dropped + 3000u);
  EXPECT_EQ(local.size(), 100);
  for (Index i = 0; i < test.rows(); ++i) {
    x = test.row(i).transpose();
    VectorXd mean(4);
    local.predict(x.data(), mean.data(), mean.data() + 2);
    EXPECT_EQ(mean, before[static_cast<std::size_t>(i)]) << "test point " << i;
  }
  // The new region is learned where its points went.
  point(1.0, 3.0);
  VectorXd mean(2);
  local.predict(x.data(), mean.data());
  for (Index o = 0; o < 2; ++o) EXPECT_NEAR(mean[o], truth(x, o), 0.2);
}

TEST(LocalGp, MakesRoomWhenThePoolIsFull) {
  const Problem p = make_problem(Scenario{}, 40);
  LocalGp local(p.model, local_options(20, 60, 0.0, 3));
  Stream stream(3, 2);
  std::uint64_t rejected = 0;
  for (Index step = 0; step < 1000; ++step) {
    stream.next(step);
    rejected += local.add(stream.x.data(), stream.y.data()) == AddResult::rejected;
  }
  EXPECT_EQ(local.experts(), 3);
  EXPECT_EQ(local.splits(), 2u);
  EXPECT_EQ(local.size(), 60);
  EXPECT_EQ(local.rejected(), rejected);
  EXPECT_EQ(local.added(), 1040u - rejected);
  EXPECT_EQ(local.dropped() + 60u, local.added());
  EXPECT_LE(local.kept_bytes(), local.pool_bytes());
  EXPECT_LT(worst_expert_difference(p, local, test_points(3, 25)), 1e-9);
}

TEST(LocalGp, ErrorTriggerSkipsWhatItPredicts) {
  const Problem p = make_problem(Scenario{}, 40);
  LocalOptions options = local_options(50, 2000);
  options.trigger = trigger_of(AddTrigger::Kind::error, 3.0, 0.5);
  LocalGp local(p.model, options);
  Stream stream(3, 2);
  std::vector<VectorXd> xs, ys;
  for (Index step = 0; step < 600; ++step) {
    stream.next(step);
    xs.push_back(stream.x);
    ys.push_back(stream.y);
    local.add(stream.x.data(), stream.y.data());
  }
  const std::uint64_t first = local.added();
  for (std::size_t i = 0; i < xs.size(); ++i) local.add(xs[i].data(), ys[i].data());
  EXPECT_LT(local.added() - first, 30u) << "the second pass over the same points";
  EXPECT_EQ(local.added() + local.skipped(), 40u + 1200u);
  options.trigger = trigger_of(AddTrigger::Kind::variance, 2.0, 0.5);
  LocalGp variance(p.model, options);
  const VectorXd far = VectorXd::Constant(3, 40.0), near = p.inputs.mean, y = VectorXd::Zero(2);
  EXPECT_EQ(variance.add(near.data(), y.data()), AddResult::skipped);
  EXPECT_EQ(variance.add(far.data(), y.data()), AddResult::added);
}

TEST(LocalGp, BadInputChangesNothing) {
  const Problem p = make_problem(Scenario{}, 40);
  LocalGp local(p.model, local_options(30, 100));
  VectorXd x = p.inputs.mean, y = VectorXd::Zero(2), before(2), after(2);
  local.predict(x.data(), before.data());
  VectorXd bad = x;
  bad[1] = std::numeric_limits<double>::infinity();
  EXPECT_EQ(local.add(bad.data(), y.data()), AddResult::bad_input);
  EXPECT_EQ(local.predict(bad.data(), after.data()), PredictStatus::non_finite_input);
  y[0] = 1e300;
  EXPECT_EQ(local.add(x.data(), y.data()), AddResult::bad_input);
  EXPECT_EQ(local.add(nullptr, y.data()), AddResult::bad_input);
  local.predict(x.data(), after.data());
  EXPECT_EQ(before, after);
  EXPECT_EQ(local.size(), 40);
  EXPECT_EQ(local.added(), 40u);
}

TEST(LocalGp, RefusesOptionsOutOfRange) {
  const Problem p = make_problem(Scenario{}, 10);
  const auto refused = [&](const LocalOptions& o, const char* what) {
    EXPECT_TRUE(test_support::contains(
        test_support::error_message([&] { LocalGp local(p.model, o); }, ErrorCode::usage), what)) << what;
  };
  refused(local_options(0, 100), "expert_size");
  refused(local_options(10, 0), "max_points");
  refused(local_options(10, 100, 1.5), "overlap");
  refused(local_options(10, 100, -0.1), "overlap");
  LocalOptions blend = local_options(10, 100);
  blend.blend = 0;
  refused(blend, "blend");
  refused(local_options(100000, 100000000), "GiB");
  refused(local_options(10, 100, 0.1, -1), "max_experts at least 0");
  LocalOptions trigger = local_options(10, 100);
  trigger.trigger.kappa = -1.0;
  refused(trigger, "kappa");
}

}  // namespace
}  // namespace gpcomp::train
