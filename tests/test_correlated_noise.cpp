// Noise correlated within a run (train/correlated_noise.hpp): the covariance against its
// definition, the exact GP's LML and LOO with it against an independent dense computation and
// finite differences, the per-run offset against indicator basis columns with the same prior, and
// fit_gp with FitOptions::Noise::ornstein_uhlenbeck: what the model stores, its provenance round
// trip, and the errors for what it cannot do.
#include "gpcomp/train/correlated_noise.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <numbers>
#include <random>
#include <span>
#include <string>

#include <Eigen/Cholesky>

#include "gpcomp/runtime/error.hpp"
#include "gpcomp/runtime/local_gp.hpp"
#include "gpcomp/runtime/model_io.hpp"
#include "gpcomp/runtime/online_gp.hpp"
#include "gpcomp/train/cross_validation.hpp"
#include "gpcomp/train/error_bound.hpp"
#include "gpcomp/train/exact_gp.hpp"
#include "gpcomp/train/online_retraining.hpp"
#include "gpcomp/train/fit.hpp"
#include "test_support.hpp"

namespace gpcomp::train {
namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;
using runtime::Kernel;

// Through the model file's JSON bytes and back.
runtime::Model round_trip(const runtime::Model& model) {
  const std::string bytes = runtime::model_to_bytes(model, runtime::ModelEncoding::json);
  return runtime::model_from_bytes(std::span(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()),
                                   runtime::ModelEncoding::json);
}

// Two runs (labels 1 and 2) of `per_run` rows, `step` seconds apart, with a jittered clock.
CorrelatedNoise two_runs(Index per_run, double step) {
  VectorXd time(2 * per_run), labels(2 * per_run);
  for (Index i = 0; i < 2 * per_run; ++i) {
    labels[i] = i < per_run ? 1.0 : 2.0;
    time[i] = step * (static_cast<double>(i % per_run) + 0.1 * std::sin(static_cast<double>(i)));
  }
  return correlated_noise_of(time, labels);
}

// C by its definition, pair by pair.
MatrixXd reference_c(const CorrelatedNoise& noise, double variance, double scale) {
  const Index n = noise.time.size();
  MatrixXd c = MatrixXd::Zero(n, n);
  for (const TimeRun& a : noise.runs.runs) {
    for (Index i = a.begin; i < a.end; ++i) {
      for (Index j = a.begin; j < a.end; ++j) c(i, j) = variance * std::exp(-std::abs(noise.time[i] - noise.time[j]) / scale);
    }
  }
  return c;
}

TEST(CorrelatedNoise, CovarianceMatchesItsDefinitionAndIsZeroAcrossRuns) {
  const CorrelatedNoise noise = two_runs(6, 0.01);
  ASSERT_EQ(noise.runs.runs.size(), 2u);
  MatrixXd lower = MatrixXd::Constant(12, 12, 0.5);
  add_correlated_noise(noise, Eigen::Vector2d(std::log(0.3), std::log(0.02)), lower);
  const MatrixXd expected = reference_c(noise, 0.3, 0.02);
  for (Index j = 0; j < 12; ++j) {
    for (Index i = j; i < 12; ++i) EXPECT_NEAR(lower(i, j), 0.5 + expected(i, j), 1e-15) << i << "," << j;
  }
  EXPECT_EQ(lower(7, 2), 0.5);  // rows of different runs
  EXPECT_DOUBLE_EQ(lower(3, 3), 0.8);
  EXPECT_EQ(lower(0, 5), 0.5);  // the strict upper triangle is left alone
}

// A fold's rows (subset_rows) carry their times and run labels, so the noise of a fold's fit has
// the fold's runs.
TEST(CorrelatedNoise, RowsOfASubsetKeepTheirTimesAndRuns) {
  const CorrelatedNoise noise = two_runs(5, 0.01);
  VectorXd labels(10);
  for (Index i = 0; i < 10; ++i) labels[i] = i < 5 ? 1.0 : 2.0;
  Dataset data = make_dataset(MatrixXd::Zero(10, 1), MatrixXd::Zero(10, 1), {"x"}, {"y"});
  data.time = noise.time;
  data.run_labels = labels;
  const Dataset rows = subset_rows(data, {0, 2, 4, 5, 9});
  const CorrelatedNoise kept = correlated_noise_of(rows.time, rows.run_labels);
  ASSERT_EQ(kept.time.size(), 5);
  EXPECT_EQ(kept.time[3], noise.time[5]);
  ASSERT_EQ(kept.runs.runs.size(), 2u);
  EXPECT_EQ(kept.runs.runs[1].begin, 3);
}

// LML of y under K + C + s_n^2 I, dense and independent of the engine's kernel matrices.
double reference_lml(const Kernel& kernel, const VectorXd& theta, const MatrixXd& z, const VectorXd& y,
                     const CorrelatedNoise& noise) {
  const Index n = z.rows(), p = kernel.parameter_count();
  const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> rz = z;
  MatrixXd ky = reference_c(noise, std::exp(theta[p + 1]), std::exp(theta[p + 2]));
  for (Index i = 0; i < n; ++i) {
    for (Index j = 0; j < n; ++j) ky(i, j) += kernel.evaluate(theta.data(), rz.row(i).data(), rz.row(j).data());
  }
  ky.diagonal().array() += std::exp(theta[p]);
  const Eigen::LLT<MatrixXd> llt(ky);
  const double half_log_det = MatrixXd(llt.matrixL()).diagonal().array().log().sum();
  return -0.5 * y.dot(llt.solve(y)) - half_log_det - 0.5 * static_cast<double>(n) * std::log(2.0 * std::numbers::pi);
}

struct Problem {
  Kernel kernel;
  MatrixXd z;
  VectorXd y;
  VectorXd theta;
  std::shared_ptr<const CorrelatedNoise> noise;
};

Problem small_problem() {
  Problem p{Kernel::parse("se_ard", 2), test_support::random_normal(30, 2, 5), test_support::random_normal(30, 1, 6).col(0),
            VectorXd(6), std::make_shared<const CorrelatedNoise>(two_runs(15, 0.01))};
  p.theta << std::log(0.8), std::log(0.9), std::log(1.3), std::log(0.05), std::log(0.4), std::log(0.03);
  return p;
}

double central_difference(const std::function<double(const VectorXd&)>& f, const VectorXd& x, Index k) {
  const double h = 1e-5;
  VectorXd a = x, b = x;
  a[k] += h;
  b[k] -= h;
  return (f(a) - f(b)) / (2.0 * h);
}

TEST(CorrelatedNoise, ExactLmlMatchesDenseComputationAndItsGradientFiniteDifferences) {
  const Problem p = small_problem();
  ExactGpOptions options;
  options.correlated_noise = p.noise;
  for (const bool with_basis : {false, true}) {
    MatrixXd h;
    if (with_basis) {
      h.resize(30, 2);
      h.col(0).setOnes();
      h.col(1) = p.z.col(0);
    }
    ExactGp gp(p.kernel, p.z, p.y, options, h);
    ASSERT_EQ(gp.parameter_count(), 6);
    const LmlEvaluation e = gp.log_marginal_likelihood(p.theta, true);
    ASSERT_TRUE(e.ok) << e.failure;
    if (!with_basis) {
      EXPECT_NEAR(e.value, reference_lml(p.kernel, p.theta, p.z, p.y, *p.noise), 1e-10 * std::abs(e.value));
    }
    const auto lml = [&](const VectorXd& t) { return gp.log_marginal_likelihood(t, false).value; };
    for (Index k = 0; k < 6; ++k) {
      EXPECT_NEAR(e.gradient[k], central_difference(lml, p.theta, k), 1e-6 * std::max(1.0, std::abs(e.gradient[k])))
          << "parameter " << k << (with_basis ? " with a basis" : "");
    }
  }
  // The correlated part changes the value: it is not ignored.
  ExactGp white(p.kernel, p.z, p.y);
  EXPECT_GT(std::abs(white.log_marginal_likelihood(p.theta.head(4), false).value -
                     ExactGp(p.kernel, p.z, p.y, options).log_marginal_likelihood(p.theta, false).value),
            1e-3);
}

TEST(CorrelatedNoise, LooGradientMatchesFiniteDifferences) {
  const Problem p = small_problem();
  ExactGpOptions options;
  options.correlated_noise = p.noise;
  ExactGp gp(p.kernel, p.z, p.y, options);
  const LmlEvaluation e = gp.loo_log_probability(p.theta, true);
  ASSERT_TRUE(e.ok) << e.failure;
  const auto loo = [&](const VectorXd& t) { return gp.loo_log_probability(t, false).value; };
  for (Index k = 0; k < 6; ++k) {
    EXPECT_NEAR(e.gradient[k], central_difference(loo, p.theta, k), 1e-6 * std::max(1.0, std::abs(e.gradient[k]))) << k;
  }
}

TEST(CorrelatedNoise, MatricesOfAnotherSizeAreRefused) {
  const CorrelatedNoise noise = two_runs(3, 0.01);
  MatrixXd wrong = MatrixXd::Zero(5, 5);
  EXPECT_THROW(add_correlated_noise(noise, Eigen::Vector2d::Zero(), wrong), Error);
  EXPECT_THROW(correlated_noise_contraction(noise, Eigen::Vector2d::Zero(), wrong), Error);
  // As many log-parameters as its terms have.
  MatrixXd right = MatrixXd::Zero(6, 6);
  EXPECT_THROW(add_correlated_noise(noise, Eigen::Vector3d::Zero(), right), Error);
  EXPECT_THROW(correlated_noise_values(noise, VectorXd::Zero(1)), Error);
  EXPECT_THROW(correlated_noise_of(noise.time, VectorXd(), false, false), Error);
}

// Three recordings; the first has a gap, which cuts C_t's runs but not C_b's recordings.
CorrelatedNoise three_recordings(bool in_time) {
  VectorXd time(12), labels(12);
  for (Index i = 0; i < 12; ++i) {
    labels[i] = static_cast<double>(i / 4);
    time[i] = 0.01 * static_cast<double>(i % 4) + (i == 3 ? 0.5 : 0.0);
  }
  return correlated_noise_of(time, labels, in_time, true);
}

TEST(CorrelatedNoise, TheRunOffsetIsConstantInsideARecordingGapsIncluded) {
  const CorrelatedNoise noise = three_recordings(true);
  ASSERT_EQ(noise.parameter_count(), 3);
  EXPECT_EQ(noise.runs.runs.size(), 4u);
  ASSERT_EQ(noise.recordings.runs.size(), 3u);
  MatrixXd lower = MatrixXd::Zero(12, 12);
  const Eigen::Vector3d theta(std::log(0.3), std::log(0.02), std::log(0.7));
  add_correlated_noise(noise, theta, lower);
  const MatrixXd in_time = reference_c(noise, 0.3, 0.02);
  for (Index j = 0; j < 12; ++j) {
    for (Index i = j; i < 12; ++i) {
      const double offset = i / 4 == j / 4 ? 0.7 : 0.0;
      EXPECT_NEAR(lower(i, j), in_time(i, j) + offset, 1e-15) << i << "," << j;
    }
  }
  EXPECT_NEAR(lower(3, 0), 0.7, 1e-15);  // across the gap: the offset, no C_t
  const CorrelatedNoiseValues values = correlated_noise_values(noise, theta);
  EXPECT_DOUBLE_EQ(values.new_observation_variance(), 0.3 + 0.7);
  EXPECT_DOUBLE_EQ(values.time_scale, 0.02);
  EXPECT_DOUBLE_EQ(values.run_offset_variance, 0.7);
  // Without labels a recording ends where the time goes back.
  const CorrelatedNoise unlabelled = correlated_noise_of(noise.time, VectorXd(), false, true);
  EXPECT_EQ(unlabelled.recordings.runs.size(), 3u);
  EXPECT_EQ(unlabelled.parameter_count(), 1);
}

// A per-run offset b_r ~ N(0, s_b^2) integrated out is one indicator column per recording with
// prior N(0, s_b^2 I) (R&W sec. 2.7): the two give one LML, to rounding.
TEST(CorrelatedNoise, TheRunOffsetIsIndicatorColumnsWithTheirPriorIntegratedOut) {
  const CorrelatedNoise noise = three_recordings(false);
  const Kernel kernel = Kernel::parse("se", 1);
  const MatrixXd z = test_support::random_normal(12, 1, 21);
  const VectorXd y = test_support::random_normal(12, 1, 22).col(0);
  const double sb2 = 0.6;
  VectorXd theta(4);
  theta << std::log(0.8), std::log(1.1), std::log(0.05), std::log(sb2);
  ExactGpOptions random_effect;
  random_effect.correlated_noise = std::make_shared<const CorrelatedNoise>(noise);
  ExactGp a(kernel, z, y, random_effect);
  ExactGpOptions indicator;
  indicator.basis_prior.kind = BasisPrior::Kind::normal;
  indicator.basis_prior.sd = std::sqrt(sb2);
  MatrixXd h = MatrixXd::Zero(12, 3);
  for (Index i = 0; i < 12; ++i) h(i, i / 4) = 1.0;
  ExactGp b(kernel, z, y, indicator, h);
  const LmlEvaluation ea = a.log_marginal_likelihood(theta, false), eb = b.log_marginal_likelihood(theta.head(3), false);
  ASSERT_TRUE(ea.ok && eb.ok);
  EXPECT_NEAR(ea.value, eb.value, 1e-10 * std::abs(eb.value));
}

// Both terms at once, with and without a basis: the LML's and LOO's gradients are the finite
// differences of their values.
TEST(CorrelatedNoise, GradientsWithTheRunOffsetMatchFiniteDifferences) {
  const Kernel kernel = Kernel::parse("se", 1);
  const MatrixXd z = test_support::random_normal(12, 1, 23);
  const VectorXd y = test_support::random_normal(12, 1, 24).col(0);
  for (const bool in_time : {true, false}) {
    ExactGpOptions options;
    options.correlated_noise = std::make_shared<const CorrelatedNoise>(three_recordings(in_time));
    VectorXd theta(in_time ? 6 : 4);
    if (in_time) {
      theta << std::log(0.8), std::log(1.1), std::log(0.05), std::log(0.3), std::log(0.02), std::log(0.4);
    } else {
      theta << std::log(0.8), std::log(1.1), std::log(0.05), std::log(0.4);
    }
    for (const bool with_basis : {false, true}) {
      const MatrixXd h = with_basis ? MatrixXd(z) : MatrixXd();
      ExactGp gp(kernel, z, y, options, h);
      ASSERT_EQ(gp.parameter_count(), theta.size());
      const LmlEvaluation e = gp.log_marginal_likelihood(theta, true);
      ASSERT_TRUE(e.ok) << e.failure;
      const auto lml = [&](const VectorXd& t) { return gp.log_marginal_likelihood(t, false).value; };
      for (Index k = 0; k < theta.size(); ++k) {
        EXPECT_NEAR(e.gradient[k], central_difference(lml, theta, k), 1e-6 * std::max(1.0, std::abs(e.gradient[k])))
            << "parameter " << k << (in_time ? " in time" : "") << (with_basis ? " with a basis" : "");
      }
    }
    ExactGp gp(kernel, z, y, options);
    const LmlEvaluation loo = gp.loo_log_probability(theta, true);
    ASSERT_TRUE(loo.ok) << loo.failure;
    const auto value = [&](const VectorXd& t) { return gp.loo_log_probability(t, false).value; };
    for (Index k = 0; k < theta.size(); ++k) {
      EXPECT_NEAR(loo.gradient[k], central_difference(value, theta, k), 1e-6 * std::max(1.0, std::abs(loo.gradient[k]))) << k;
    }
  }
}

TEST(CorrelatedNoise, ExactGpRefusesTimesOfAnotherRowCount) {
  const Problem p = small_problem();
  ExactGpOptions options;
  options.correlated_noise = std::make_shared<const CorrelatedNoise>(two_runs(4, 0.01));
  EXPECT_THROW(ExactGp(p.kernel, p.z, p.y, options), Error);
}

// Two runs of a smooth function of x plus white noise and AR(1) noise (a correlated disturbance
// of standard deviation 0.3, correlation time 0.1 s at 10 ms rows).
Dataset disturbed_log(Index per_run, unsigned seed) {
  const Index n = 2 * per_run;
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  MatrixXd x(n, 1), y(n, 1);
  VectorXd time(n), runs(n);
  const double phi = std::exp(-0.01 / 0.1);
  double ar = 0.0;
  for (Index i = 0; i < n; ++i) {
    if (i % per_run == 0) ar = 0.3 * normal(rng);
    ar = phi * ar + 0.3 * std::sqrt(1.0 - phi * phi) * normal(rng);
    time[i] = 0.01 * static_cast<double>(i % per_run);
    runs[i] = i < per_run ? 1.0 : 2.0;
    x(i, 0) = std::sin(0.7 * time[i] + static_cast<double>(i / per_run)) * 2.0;
    y(i, 0) = std::sin(2.0 * x(i, 0)) + ar + 0.05 * normal(rng);
  }
  Dataset data = make_dataset(x, y, {"x"}, {"y"});
  data.time = time;
  data.run_labels = runs;
  return data;
}

// An SE kernel with correlated noise, `restarts` random restarts.
FitOptions correlated_noise_options(int restarts) {
  FitOptions options;
  options.kernel = "se";
  options.noise = FitOptions::Noise::ornstein_uhlenbeck;
  options.restarts = restarts;
  return options;
}

TEST(CorrelatedNoiseFit, FindsTheDisturbanceAndStoresTheNoiseOfANewObservation) {
  const Dataset data = disturbed_log(200, 11);
  FitOptions options = correlated_noise_options(1);
  const FitResult fit = fit_gp(data, options);
  const OutputFitReport& r = fit.outputs[0];
  ASSERT_EQ(r.parameter_names.size(), 5u);
  EXPECT_EQ(r.parameter_names[3], kCorrelatedNoiseVarianceName);
  EXPECT_EQ(r.parameter_names[4], kCorrelatedNoiseTimeScaleName);
  // The disturbance's time scale (0.1 s) and its share of the standardised variance.
  const double scale = std::exp(r.log_parameters[4]);
  EXPECT_GT(scale, 0.03);
  EXPECT_LT(scale, 0.4);
  const double sn2 = std::exp(r.log_parameters[2]), sc2 = std::exp(r.log_parameters[3]);
  EXPECT_GT(sc2, 5.0 * sn2);
  // The model predicts without C: its parameters are the kernel's and s_n^2 + s_c^2.
  const runtime::OutputModel& m = fit.model.outputs[0];
  ASSERT_EQ(m.log_parameters.size(), 3);
  EXPECT_NEAR(m.noise_variance(), sn2 + sc2, 1e-12 * (sn2 + sc2));
  EXPECT_EQ(m.alpha.size(), data.rows());
  const runtime::OutputProvenance& prov = fit.model.provenance.outputs[0];
  EXPECT_DOUBLE_EQ(prov.correlated_noise_variance, sc2);
  EXPECT_DOUBLE_EQ(prov.correlated_noise_time_scale, scale);
  const runtime::Model back = round_trip(fit.model);
  EXPECT_DOUBLE_EQ(back.provenance.outputs[0].correlated_noise_time_scale, scale);
  EXPECT_DOUBLE_EQ(back.provenance.outputs[0].correlated_noise_variance, sc2);

  // A white-noise fit of the same rows reads the disturbance as signal or noise, never as C.
  FitOptions white = options;
  white.noise = FitOptions::Noise::white;
  const FitResult plain = fit_gp(data, white);
  EXPECT_EQ(plain.outputs[0].parameter_names.size(), 3u);
  EXPECT_EQ(plain.model.provenance.outputs[0].correlated_noise_time_scale, 0.0);
  const runtime::Model plain_back = round_trip(plain.model);
  EXPECT_EQ(plain_back.provenance.outputs[0].correlated_noise_time_scale, 0.0);

  // What assumes white noise refuses the model; the white one is taken.
  const auto model = std::make_shared<const runtime::Model>(fit.model);
  EXPECT_TRUE(test_support::contains(
      test_support::error_message([&] { runtime::OnlineGp online(model, {}); }, ErrorCode::usage), "correlated noise"));
  EXPECT_NO_THROW(runtime::OnlineGp(std::make_shared<const runtime::Model>(plain.model), {}));
  EXPECT_TRUE(test_support::contains(
      test_support::error_message([&] { runtime::LocalGp local(model, {}); }, ErrorCode::usage), "correlated noise"));
  EXPECT_NO_THROW(runtime::LocalGp(std::make_shared<const runtime::Model>(plain.model), {}));
  EXPECT_TRUE(test_support::contains(
      test_support::error_message([&] { uniform_error_bound(fit.model, 0.95); }, ErrorCode::usage), "independent noise"));
}

// The same data give the same model, fit after fit and whatever the thread count (the start of
// the correlated noise's parameters once read past the end of the kernel's).
TEST(CorrelatedNoiseFit, TheFitIsRepeatable) {
  const Dataset data = disturbed_log(80, 14);
  FitOptions options = correlated_noise_options(1);
  // The first start, as documented: a tenth of the (standardised) targets' variance, ten steps.
  FitOptions start = options;
  start.optimizer.name = "none";
  const VectorXd theta = fit_gp(data, start).outputs[0].log_parameters;
  ASSERT_EQ(theta.size(), 5);
  EXPECT_NEAR(std::exp(theta[3]), 0.1, 1e-3);
  EXPECT_NEAR(std::exp(theta[4]), 0.1, 1e-12);
  const VectorXd first = fit_gp(data, options).outputs[0].log_parameters;
  for (const int threads : {1, 2, 1}) {
    options.threads = threads;
    EXPECT_EQ(fit_gp(data, options).outputs[0].log_parameters, first) << threads << " threads";
  }
}

TEST(CorrelatedNoiseFit, BoundsAndInitialValuesByName) {
  const Dataset data = disturbed_log(60, 12);
  FitOptions options = correlated_noise_options(0);
  options.optimizer.name = "none";
  options.initial_values = {{kCorrelatedNoiseTimeScaleName, 0.05}, {kCorrelatedNoiseVarianceName, 0.2}};
  const FitResult fit = fit_gp(data, options);
  EXPECT_NEAR(std::exp(fit.outputs[0].log_parameters[4]), 0.05, 1e-12);
  EXPECT_NEAR(std::exp(fit.outputs[0].log_parameters[3]), 0.2, 1e-12);
  options.optimizer.name = "ceres:bfgs";
  options.initial_values.clear();
  options.bounds = {{kCorrelatedNoiseTimeScaleName, {0.2, 0.3}}};
  const FitResult bounded = fit_gp(data, options);
  const double scale = std::exp(bounded.outputs[0].log_parameters[4]);
  EXPECT_GE(scale, 0.2 * (1 - 1e-9));
  EXPECT_LE(scale, 0.3 * (1 + 1e-9));
  // The true 0.1 s is below the box: a bound hit, reported as information, not as a warning.
  const OutputFitReport& r = bounded.outputs[0];
  EXPECT_NE(std::find(r.bound_hits.begin(), r.bound_hits.end(), std::string(kCorrelatedNoiseTimeScaleName) + " (lower)"),
            r.bound_hits.end());
  for (const std::string& hit : r.suspicious_bound_hits) EXPECT_EQ(hit.find("correlated_noise"), std::string::npos) << hit;
}

TEST(CorrelatedNoiseFit, ClearErrorsForWhatItCannotDo) {
  Dataset data = disturbed_log(60, 13);
  FitOptions options;
  options.noise = FitOptions::Noise::ornstein_uhlenbeck;
  options.method = runtime::ModelMethod::vfe;
  options.inducing = 10;
  EXPECT_TRUE(test_support::contains(test_support::error_message([&] { fit_gp(data, options); }, ErrorCode::usage), "needs the exact method"));
  options.method = runtime::ModelMethod::exact;
  EXPECT_TRUE(test_support::contains(test_support::error_message([&] { fit_gp(without_time(data), options); }, ErrorCode::usage), "needs the rows' times"));
  // Every run one row long: no time scale to fit.
  Dataset single = data;
  for (Index i = 0; i < single.rows(); ++i) single.run_labels[i] = static_cast<double>(i);
  EXPECT_TRUE(test_support::contains(test_support::error_message([&] { fit_gp(single, options); }, ErrorCode::usage),
                                     "runs of two or more rows"));
  options.objective = FitOptions::Objective::loo;
  EXPECT_TRUE(test_support::contains(test_support::error_message([&] { fit_gp(data, options); }, ErrorCode::usage),
                                     "is fitted by objective lml"));
  options.objective = FitOptions::Objective::lml;
  CrossValidationOptions cv;
  cv.with_loo = true;
  EXPECT_TRUE(test_support::contains(
      test_support::error_message([&] { cross_validate(data, {"se"}, options, make_folds(data.rows(), 3, FoldScheme::blocked), cv); }, ErrorCode::usage), "takes white noise"));
  RetrainingOptions retraining;
  retraining.fit = options;
  EXPECT_TRUE(test_support::contains(
      test_support::error_message([&] { Retrainer r(std::make_shared<const runtime::Model>(), retraining); }, ErrorCode::usage),
      "take white noise"));
  // A white-noise fit ignores the correlated noise's settings (the selection's white candidates).
  options.bounds = {{kCorrelatedNoiseTimeScaleName, {0.2, 0.3}}};
  options.initial_values = {{kCorrelatedNoiseVarianceName, 0.2}};
  EXPECT_NO_THROW(fit_gp(data, with_noise(options, FitOptions::Noise::white)));
  EXPECT_EQ(with_noise(options, FitOptions::Noise::ornstein_uhlenbeck).bounds.size(), 1u);
  EXPECT_EQ(noise_from_name("ou"), FitOptions::Noise::ornstein_uhlenbeck);
  EXPECT_STREQ(noise_name(FitOptions::Noise::white), "white");
  EXPECT_TRUE(test_support::contains(test_support::error_message([] { noise_from_name("pink"); }, ErrorCode::usage), "expected white or ou"));
}

}  // namespace
}  // namespace gpcomp::train
