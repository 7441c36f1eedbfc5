// Hyperparameter fitting: the scikit-learn optimum, backends agreeing, deterministic restarts,
// priors, bounds and the reports.
#include <cmath>
#include <fstream>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "gpcomp/train/dataset.hpp"
#include "gpcomp/train/exact_gp.hpp"
#include "gpcomp/train/fit.hpp"
#include "gpcomp/train/detail/fit_starts.hpp"
#include "gpcomp/train/prior.hpp"
#include "gpcomp/runtime/error.hpp"
#include "gpcomp/train/standardization.hpp"
#include "gpcomp/train/threads.hpp"

namespace {

using gpcomp::Error;
using gpcomp::ErrorCode;
using gpcomp::train::FitOptions;
using gpcomp::train::FitResult;

nlohmann::json golden() {
  std::ifstream in(GPCOMP_TEST_DATA_DIR "/sklearn_golden.json");
  return nlohmann::json::parse(in);
}

gpcomp::train::Dataset golden_dataset(const nlohmann::json& g) {
  const auto& rows = g["dataset"]["inputs"];
  const auto& y = g["dataset"]["output"];
  Eigen::MatrixXd x(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(rows[0].size()));
  Eigen::MatrixXd out(x.rows(), 1);
  for (Eigen::Index i = 0; i < x.rows(); ++i) {
    for (Eigen::Index k = 0; k < x.cols(); ++k) x(i, k) = rows[static_cast<std::size_t>(i)][static_cast<std::size_t>(k)];
    out(i, 0) = y[static_cast<std::size_t>(i)];
  }
  return gpcomp::train::make_dataset(x, out);
}

FitOptions golden_options(const nlohmann::json& g, const std::string& optimizer) {
  FitOptions options;
  options.kernel = "se_ard";
  options.optimizer.name = optimizer;
  options.restarts = 5;
  options.seed = 7;
  for (const auto& [name, range] : g["optimum"]["bounds_natural"].items()) {
    options.bounds[name] = {range[0].get<double>(), range[1].get<double>()};
  }
  return options;
}

// A smooth 2-input function with noise, two outputs.
gpcomp::train::Dataset synthetic(int n, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.05);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  Eigen::MatrixXd x(n, 2), y(n, 2);
  for (int i = 0; i < n; ++i) {
    x(i, 0) = u(rng);
    x(i, 1) = u(rng);
    y(i, 0) = std::sin(1.5 * x(i, 0)) + 0.3 * x(i, 1) + noise(rng);
    y(i, 1) = 5.0 * std::cos(x(i, 1)) * x(i, 0) + 10.0 + 3.0 * noise(rng);
  }
  return gpcomp::train::make_dataset(x, y, {"a", "b"}, {"first", "second"});
}

class GoldenOptimum : public ::testing::TestWithParam<std::string> {};

TEST_P(GoldenOptimum, ReachesScikitLearnsLogMarginalLikelihood) {
  const nlohmann::json g = golden();
  const double sklearn_lml = g["optimum"]["log_marginal_likelihood"];
  const FitResult fit = gpcomp::train::fit_gp(golden_dataset(g), golden_options(g, GetParam()));
  ASSERT_EQ(fit.outputs.size(), 1u);
  EXPECT_GE(fit.outputs[0].log_marginal_likelihood, sklearn_lml - 1e-6 * std::abs(sklearn_lml))
      << GetParam() << " stopped: " << fit.outputs[0].stop_reason;
  // The optimum itself, not only its value: the LML surface is well curved here.
  const auto expected = g["optimum"]["log_parameters"].get<std::vector<double>>();
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_NEAR(fit.outputs[0].log_parameters[static_cast<Eigen::Index>(i)], expected[i], 2e-3) << GetParam() << " " << i;
  }
  EXPECT_TRUE(fit.outputs[0].bound_hits.empty());
}

INSTANTIATE_TEST_SUITE_P(Backends, GoldenOptimum,
                         ::testing::Values("auto", "nlopt:lbfgs", "nlopt:slsqp", "nlopt:mma", "nlopt:tnewton",
                                           "ceres:lbfgs", "ceres:bfgs"),
                         [](const auto& info) {
                           std::string name = info.param;
                           for (char& c : name) {
                             if (c == ':') c = '_';
                           }
                           return name;
                         });

TEST(Fit, DerivativeFreeBobyqaGetsClose) {
  const nlohmann::json g = golden();
  const double sklearn_lml = g["optimum"]["log_marginal_likelihood"];
  const FitResult fit = gpcomp::train::fit_gp(golden_dataset(g), golden_options(g, "nlopt:bobyqa"));
  EXPECT_GE(fit.outputs[0].log_marginal_likelihood, sklearn_lml - 1e-3 * std::abs(sklearn_lml));
}

TEST(Fit, NloptAndCeresAgree) {
  const gpcomp::train::Dataset data = synthetic(80, 3);
  FitOptions options;
  options.kernel = "se_ard";
  options.restarts = 2;
  options.optimizer.name = "nlopt:lbfgs";
  const FitResult a = gpcomp::train::fit_gp(data, options);
  options.optimizer.name = "ceres:lbfgs";
  const FitResult b = gpcomp::train::fit_gp(data, options);
  for (std::size_t o = 0; o < 2; ++o) {
    EXPECT_NEAR(a.outputs[o].log_marginal_likelihood, b.outputs[o].log_marginal_likelihood,
                1e-6 * std::abs(a.outputs[o].log_marginal_likelihood));
    EXPECT_LT((a.outputs[o].log_parameters - b.outputs[o].log_parameters).cwiseAbs().maxCoeff(), 1e-2);
  }
}

// One fit with optimizer auto (the default) and one with each of its two backends alone.
struct AutoAndItsLegs {
  FitResult both, lbfgs, bfgs;
};

AutoAndItsLegs fit_auto_and_its_legs(const gpcomp::train::Dataset& data, FitOptions options) {
  EXPECT_EQ(options.optimizer.name, "auto");
  AutoAndItsLegs fits;
  fits.both = gpcomp::train::fit_gp(data, options);
  options.optimizer.name = "nlopt:lbfgs";
  fits.lbfgs = gpcomp::train::fit_gp(data, options);
  options.optimizer.name = "ceres:bfgs";
  fits.bfgs = gpcomp::train::fit_gp(data, options);
  return fits;
}

// auto is its two backends from the same starts: each start keeps the better leg's end, with
// the legs' evaluations summed; above auto_optimizer_pair_rows rows it is nlopt:lbfgs alone.
TEST(Fit, AutoKeepsTheBetterOfItsTwoBackendsFromEachStart) {
  const gpcomp::train::Dataset data = synthetic(70, 9);
  FitOptions options;
  options.kernel = "se_ard";
  options.restarts = 2;
  options.seed = 3;
  options.threads = 2;
  const auto [both, lbfgs, bfgs] = fit_auto_and_its_legs(data, options);
  for (std::size_t o = 0; o < 2; ++o) {
    ASSERT_EQ(both.outputs[o].starts.size(), 3u);
    for (std::size_t s = 0; s < 3; ++s) {
      const auto& a = lbfgs.outputs[o].starts[s];
      const auto& b = bfgs.outputs[o].starts[s];
      const auto& kept = both.outputs[o].starts[s];
      EXPECT_EQ(kept.evaluations, a.evaluations + b.evaluations) << o << " " << s;
      EXPECT_EQ(kept.objective, std::max(a.objective, b.objective)) << o << " " << s;
      const std::string winner = b.objective > a.objective ? "kept ceres:bfgs's end" : "kept nlopt:lbfgs's end";
      EXPECT_NE(kept.stop_reason.find(winner), std::string::npos) << kept.stop_reason;
    }
    EXPECT_GE(both.outputs[o].log_marginal_likelihood,
              std::max(lbfgs.outputs[o].log_marginal_likelihood, bfgs.outputs[o].log_marginal_likelihood) - 1e-9);
  }
  EXPECT_EQ(both.optimizer, "auto");
  EXPECT_EQ(both.model.provenance.optimizer, "auto");
  // At the row limit still the pair; above it exactly nlopt:lbfgs, and the fit says so.
  options.auto_optimizer_pair_rows = 70;
  EXPECT_EQ(gpcomp::train::fit_gp(data, options).outputs[0].evaluations, both.outputs[0].evaluations);
  options.auto_optimizer_pair_rows = 69;
  const FitResult single = gpcomp::train::fit_gp(data, options);
  for (std::size_t o = 0; o < 2; ++o) {
    EXPECT_EQ(single.outputs[o].evaluations, lbfgs.outputs[o].evaluations);
    EXPECT_TRUE((single.outputs[o].log_parameters.array() == lbfgs.outputs[o].log_parameters.array()).all());
  }
  EXPECT_EQ(single.optimizer, "nlopt:lbfgs");
  EXPECT_EQ(single.model.provenance.optimizer, "nlopt:lbfgs");
  options.auto_optimizer_pair_rows = -1;
  EXPECT_THROW(gpcomp::train::fit_gp(data, options), Error);
}

// A sparse fit runs the two legs one after the other, to the same result; sod counts its
// subset's rows against the limit, VFE all rows.
TEST(Fit, AutoInSparseFitsAndTheSubsetsRows) {
  const gpcomp::train::Dataset data = synthetic(70, 4);
  FitOptions options;
  options.method = gpcomp::runtime::ModelMethod::vfe;
  options.inducing = 12;
  const auto [both, lbfgs, bfgs] = fit_auto_and_its_legs(data, options);
  for (std::size_t o = 0; o < 2; ++o) {
    EXPECT_EQ(both.outputs[o].evaluations, lbfgs.outputs[o].evaluations + bfgs.outputs[o].evaluations);
    EXPECT_EQ(both.outputs[o].starts[0].objective,
              std::max(lbfgs.outputs[o].starts[0].objective, bfgs.outputs[o].starts[0].objective));
  }
  options.auto_optimizer_pair_rows = 40;
  EXPECT_EQ(gpcomp::train::fit_gp(data, options).optimizer, "nlopt:lbfgs");  // 70 rows
  options.method = gpcomp::runtime::ModelMethod::sod;
  options.inducing = 30;
  EXPECT_EQ(gpcomp::train::fit_gp(data, options).optimizer, "auto");  // a subset of 30 rows
}

TEST(Fit, RestartsGiveTheSameModelWhateverTheThreadCount) {
  const gpcomp::train::Dataset data = synthetic(60, 5);
  FitOptions options;
  options.kernel = "matern52_ard + linear";
  options.restarts = 4;
  options.seed = 11;
  options.threads = 1;
  const FitResult one = gpcomp::train::fit_gp(data, options);
  for (int threads : {2, 3, 5}) {
    options.threads = threads;
    const FitResult many = gpcomp::train::fit_gp(data, options);
    for (std::size_t o = 0; o < 2; ++o) {
      EXPECT_EQ(one.outputs[o].best_start, many.outputs[o].best_start);
      EXPECT_TRUE((one.outputs[o].log_parameters.array() == many.outputs[o].log_parameters.array()).all()) << threads;
      EXPECT_TRUE((one.model.outputs[o].alpha.array() == many.model.outputs[o].alpha.array()).all()) << threads;
      for (std::size_t s = 0; s < one.outputs[o].starts.size(); ++s) {
        EXPECT_EQ(one.outputs[o].starts[s].log_marginal_likelihood, many.outputs[o].starts[s].log_marginal_likelihood);
      }
    }
  }
}

TEST(Fit, EachOutputHasItsOwnHyperparametersInOrder) {
  const gpcomp::train::Dataset data = synthetic(60, 9);
  FitOptions options;
  const FitResult both = gpcomp::train::fit_gp(data, options);
  ASSERT_EQ(both.model.outputs.size(), 2u);
  EXPECT_EQ(both.model.outputs[0].name, "first");
  EXPECT_EQ(both.model.outputs[1].name, "second");
  EXPECT_GT((both.outputs[0].log_parameters - both.outputs[1].log_parameters).cwiseAbs().maxCoeff(), 0.1);
  // Without restarts the first output's fit does not depend on the second output being there.
  const FitResult first_only = gpcomp::train::fit_gp(gpcomp::train::make_dataset(data.inputs, data.outputs.col(0)), options);
  EXPECT_TRUE((first_only.outputs[0].log_parameters.array() == both.outputs[0].log_parameters.array()).all());
  EXPECT_NEAR(both.model.outputs[1].target_mean, data.outputs.col(1).mean(), 1e-12);
}

TEST(Fit, RandomStartsAreInsideTheBoundsAndReproducible) {
  const Eigen::VectorXd lower = Eigen::VectorXd::Constant(4, -3.0), upper = Eigen::VectorXd::Constant(4, 2.0);
  const auto a = gpcomp::train::detail::random_starts(lower, upper, 50, 42, 0);
  const auto b = gpcomp::train::detail::random_starts(lower, upper, 50, 42, 0);
  const auto c = gpcomp::train::detail::random_starts(lower, upper, 50, 42, 1);
  ASSERT_EQ(a.size(), 50u);
  double mean = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_TRUE((a[i].array() >= lower.array()).all() && (a[i].array() <= upper.array()).all());
    EXPECT_TRUE((a[i].array() == b[i].array()).all());
    EXPECT_FALSE((a[i].array() == c[i].array()).all());
    mean += a[i].mean() / 50.0;
  }
  EXPECT_NEAR(mean, -0.5, 0.3);  // log-uniform: uniform in log space
}

TEST(Fit, NoneEvaluatesAtTheInitialValues) {
  const nlohmann::json g = golden();
  FitOptions options = golden_options(g, "none");
  options.restarts = 0;
  const auto names = g["optimum"]["parameter_names"].get<std::vector<std::string>>();
  const auto theta = g["optimum"]["log_parameters"].get<std::vector<double>>();
  for (std::size_t i = 0; i < names.size(); ++i) options.initial_values[names[i]] = std::exp(theta[i]);
  const FitResult fit = gpcomp::train::fit_gp(golden_dataset(g), options);
  EXPECT_NEAR(fit.outputs[0].log_marginal_likelihood, g["optimum"]["log_marginal_likelihood"].get<double>(), 1e-8);
  EXPECT_EQ(fit.outputs[0].evaluations, 1);
  for (std::size_t i = 0; i < names.size(); ++i) {
    EXPECT_NEAR(fit.outputs[0].log_parameters[static_cast<Eigen::Index>(i)], theta[i], 1e-12);
  }
}

TEST(Fit, DataDrivenStartUsesTheSpreadAndVariance) {
  const gpcomp::runtime::Kernel kernel = gpcomp::runtime::Kernel::parse("se_ard + linear", 2);
  Eigen::MatrixXd z(3, 2);
  z << -1, 0, 0, 2, 1, 4;
  const Eigen::VectorXd y = Eigen::Vector3d(-1.0, 0.0, 1.0);
  Eigen::VectorXd lower, upper;
  gpcomp::train::detail::resolve_log_bounds(kernel, {}, lower, upper);
  const Eigen::VectorXd start = gpcomp::train::detail::data_driven_start(kernel, z, y, lower, upper);
  const double variance = 2.0 / 3.0;
  EXPECT_NEAR(start[0], std::log(variance / 2.0), 1e-12);  // two terms share the variance
  EXPECT_NEAR(start[1], std::log(1.0), 1e-12);              // half of the range 2
  EXPECT_NEAR(start[2], std::log(2.0), 1e-12);              // half of the range 4
  EXPECT_NEAR(start[start.size() - 1], std::log(0.01 * variance), 1e-12);
}

TEST(Fit, ReportsBoundHitsAndIterationLimits) {
  const gpcomp::train::Dataset data = synthetic(40, 1);
  FitOptions options;
  options.bounds["noise_variance"] = {1e-8, 1e-6};  // far below the real noise
  const FitResult pinned = gpcomp::train::fit_gp(gpcomp::train::make_dataset(data.inputs, data.outputs.col(0)), options);
  ASSERT_FALSE(pinned.outputs[0].bound_hits.empty());
  EXPECT_EQ(pinned.outputs[0].bound_hits.back(), "noise_variance (upper)");

  FitOptions short_run;
  short_run.optimizer.max_iterations = 3;
  for (const char* name : {"nlopt:lbfgs", "ceres:lbfgs"}) {
    short_run.optimizer.name = name;
    const FitResult fit = gpcomp::train::fit_gp(gpcomp::train::make_dataset(data.inputs, data.outputs.col(0)), short_run);
    EXPECT_TRUE(fit.outputs[0].hit_iteration_limit) << name << ": " << fit.outputs[0].stop_reason;
  }
}

TEST(Fit, ArdSwitchingInputsOffIsReportedAsInformationNotAsSuspiciousBounds) {
  // y = sin(1.5 a) + noise: b and c do not matter, so their length scales go to the upper bound.
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  std::normal_distribution<double> noise(0.0, 0.05);
  Eigen::MatrixXd x(200, 3), y(200, 1);
  for (Eigen::Index i = 0; i < x.rows(); ++i) {
    for (Eigen::Index k = 0; k < 3; ++k) x(i, k) = u(rng);
    y(i, 0) = std::sin(1.5 * x(i, 0)) + noise(rng);
  }
  FitOptions options;
  options.restarts = 3;
  const FitResult fit = gpcomp::train::fit_gp(gpcomp::train::make_dataset(x, y, {"a", "b", "c"}, {"y"}), options);
  const auto& r = fit.outputs[0];
  // b's length scale reaches the bound (c's stays long but finite here); each such hit is b's or
  // c's and makes its input "without effect", none is suspicious.
  ASSERT_FALSE(r.bound_hits.empty());
  EXPECT_EQ(r.bound_hits.size(), r.inputs_without_effect.size());
  EXPECT_EQ(r.bound_hits[0], "length_scale[1] (upper)");
  EXPECT_EQ(r.inputs_without_effect[0], "b");
  for (const std::string& input : r.inputs_without_effect) EXPECT_NE(input, "a");
  EXPECT_TRUE(r.inputs_nearly_linear.empty());
  EXPECT_TRUE(r.suspicious_bound_hits.empty());
  EXPECT_TRUE(r.stop_reason.rfind("converged", 0) == 0) << r.stop_reason;

  // With a linear term beside the ARD one, the linear term still reads b and c: not "no effect".
  options.kernel = "se_ard + linear";
  const FitResult mixed = gpcomp::train::fit_gp(gpcomp::train::make_dataset(x, y, {"a", "b", "c"}, {"y"}), options);
  EXPECT_TRUE(mixed.outputs[0].inputs_without_effect.empty());
}

TEST(Fit, ALongLengthScaleWithALargeSignalVarianceIsANearlyLinearInput) {
  // The noise-free pendulum residual is linear in dq and ddq; SE-ARD imitates that with length
  // scales on the upper bound and a large signal variance. The noise floor is a real warning.
  const gpcomp::train::Dataset data =
      gpcomp::train::load_dataset(GPCOMP_SOURCE_DIR "/datasets/pendulum_clean.csv", {"q_1", "dq_1", "ddq_1"}, {"residual_1"});
  FitOptions options;
  options.restarts = 0;
  const FitResult fit = gpcomp::train::fit_gp(data, options);
  const auto& r = fit.outputs[0];
  EXPECT_EQ(r.inputs_nearly_linear, (std::vector<std::string>{"dq_1", "ddq_1"}));
  EXPECT_TRUE(r.inputs_without_effect.empty());
  EXPECT_EQ(r.suspicious_bound_hits, (std::vector<std::string>{"noise_variance (lower)"}));
}

TEST(Fit, ATightLogNormalPriorPinsItsParameter) {
  const gpcomp::train::Dataset data = synthetic(40, 2);
  FitOptions options;
  options.priors["length_scale[0]"] = gpcomp::train::parse_prior("lognormal:1.5:0.001");
  const FitResult fit = gpcomp::train::fit_gp(gpcomp::train::make_dataset(data.inputs, data.outputs.col(0)), options);
  EXPECT_NEAR(fit.outputs[0].log_parameters[1], 1.5, 0.01);
  EXPECT_NE(fit.outputs[0].log_prior, 0.0);
  const FitResult free_fit = gpcomp::train::fit_gp(gpcomp::train::make_dataset(data.inputs, data.outputs.col(0)), FitOptions{});
  EXPECT_GT(free_fit.outputs[0].log_marginal_likelihood, fit.outputs[0].log_marginal_likelihood);
}

TEST(Prior, DensitiesAndDerivatives) {
  const gpcomp::train::Prior ln = gpcomp::train::parse_prior("lognormal:0.5:2");
  const gpcomp::train::Prior gamma = gpcomp::train::parse_prior("gamma:2:3");
  // Closed forms: Normal(0.5, 2) at u = 1; for Gamma(2, 3) on x = e^u, p(u) = 9 x^2 e^{-3x}.
  EXPECT_NEAR(ln.log_density(1.0), -0.5 * 0.0625 - std::log(2.0) - 0.5 * std::log(2.0 * M_PI), 1e-14);
  EXPECT_NEAR(gamma.log_density(0.0), std::log(9.0) - 3.0, 1e-14);
  for (const gpcomp::train::Prior& p : {ln, gamma}) {
    for (double u : {-1.0, 0.3, 2.0}) {
      const double h = 1e-6;
      const double fd = (p.log_density(u + h) - p.log_density(u - h)) / (2 * h);
      EXPECT_NEAR(p.log_density_derivative(u), fd, 1e-7 * (1 + std::abs(fd)));
    }
  }
  EXPECT_EQ(ln.describe(), "lognormal:0.5:2");
  for (const char* bad : {"lognormal:1", "normal:0:1", "gamma:-1:2", "lognormal:0:x", "lognormal:0:0"}) {
    EXPECT_THROW(gpcomp::train::parse_prior(bad), Error) << bad;
  }
}

TEST(Fit, BadRequestsNameWhatIsWrong) {
  const gpcomp::train::Dataset data = synthetic(20, 4);
  const auto message = [&](FitOptions options, ErrorCode code) {
    try {
      gpcomp::train::fit_gp(data, options);
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), code) << e.what();
      return std::string(e.what());
    }
    ADD_FAILURE() << "no error";
    return std::string();
  };
  FitOptions o;
  o.bounds["length_scale[7]"] = {1.0, 2.0};
  EXPECT_NE(message(o, ErrorCode::bad_parameter).find("length_scale[7]"), std::string::npos);
  o = {};
  o.bounds["noise_variance"] = {2.0, 1.0};
  EXPECT_NE(message(o, ErrorCode::bad_parameter).find("noise_variance"), std::string::npos);
  o = {};
  o.priors["alpha"] = gpcomp::train::parse_prior("gamma:1:1");
  EXPECT_NE(message(o, ErrorCode::bad_parameter).find("'alpha'"), std::string::npos);
  o = {};
  o.initial_values["signal_variance"] = -1.0;
  EXPECT_NE(message(o, ErrorCode::bad_parameter).find("signal_variance"), std::string::npos);
  o = {};
  o.optimizer.name = "nlopt:magic";
  EXPECT_NE(message(o, ErrorCode::usage).find("nlopt:magic"), std::string::npos);
  o = {};
  o.kernel = "se_ard + +";
  EXPECT_NE(message(o, ErrorCode::bad_kernel_spec).find("'+'"), std::string::npos);
}

// The library speaks of its own fields, never of a tool's flags (the tools translate).
TEST(Fit, BadOptionFieldsAreNamedByField) {
  const gpcomp::train::Dataset data = synthetic(20, 4);
  const auto message = [&](FitOptions options) {
    try {
      gpcomp::train::fit_gp(data, options);
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::usage) << e.what();
      EXPECT_EQ(std::string(e.what()).find("--"), std::string::npos) << e.what();
      return std::string(e.what());
    }
    ADD_FAILURE() << "no error";
    return std::string();
  };
  FitOptions o;
  o.restarts = -1;
  EXPECT_NE(message(o).find("FitOptions::restarts must be at least 0"), std::string::npos);
  o = {};
  o.threads = -2;
  EXPECT_NE(message(o).find("FitOptions::threads"), std::string::npos);
  o = {};
  o.optimizer.max_iterations = 0;
  EXPECT_NE(message(o).find("FitOptions::optimizer.max_iterations"), std::string::npos);
  o = {};
  o.inducing = -3;
  EXPECT_NE(message(o).find("FitOptions::inducing must be at least 1"), std::string::npos);
  o = {};
  o.block_rows = 0;
  EXPECT_NE(message(o).find("FitOptions::block_rows must be at least 1"), std::string::npos);
  o = {};
  o.method = gpcomp::runtime::ModelMethod::vfe;
  o.inducing = 21;
  EXPECT_NE(message(o).find("FitOptions::inducing 21 is more than the 20 rows"), std::string::npos);
  for (const gpcomp::runtime::ModelMethod m : {gpcomp::runtime::ModelMethod::sod, gpcomp::runtime::ModelMethod::fitc, gpcomp::runtime::ModelMethod::vfe}) {
    o = {};
    o.method = m;
    o.inducing = 5;
    o.objective = FitOptions::Objective::loo;
    EXPECT_NE(message(o).find("FitOptions::objective loo needs an exact GP"), std::string::npos) << gpcomp::runtime::method_name(m);
  }
  // Unknown names in the maps name the map.
  o = {};
  o.priors["alpha"] = gpcomp::train::parse_prior("gamma:1:1");
  try {
    gpcomp::train::fit_gp(data, o);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("in FitOptions::priors"), std::string::npos) << e.what();
  }
}

// threads = 0 means all hardware threads, as everywhere, and changes nothing in the result.
TEST(Fit, ZeroThreadsMeansAllAndGivesTheSameModel) {
  const gpcomp::train::Dataset data = synthetic(40, 6);
  FitOptions o;
  o.restarts = 2;
  o.threads = 1;
  const FitResult one = gpcomp::train::fit_gp(data, o);
  o.threads = 0;
  const FitResult all = gpcomp::train::fit_gp(data, o);
  EXPECT_TRUE((one.model.outputs[0].log_parameters.array() == all.model.outputs[0].log_parameters.array()).all());
  EXPECT_TRUE((one.model.outputs[0].alpha.array() == all.model.outputs[0].alpha.array()).all());
  EXPECT_EQ(gpcomp::train::resolve_threads(0), static_cast<int>(std::max(1u, std::thread::hardware_concurrency())));
  EXPECT_EQ(gpcomp::train::resolve_threads(3), 3);
}

TEST(Fit, NeverEmitsANanModelOnDegenerateData) {
  // Duplicated rows and a constant output: the fit works (with jitter if needed), stays finite.
  Eigen::MatrixXd x(6, 1);
  x << 1, 1, 1, 2, 2, 2;
  const Eigen::MatrixXd y = Eigen::MatrixXd::Constant(6, 1, 3.0);
  const FitResult fit = gpcomp::train::fit_gp(gpcomp::train::make_dataset(x, y), FitOptions{});
  EXPECT_TRUE(fit.model.outputs[0].alpha.allFinite());
  EXPECT_TRUE(std::isfinite(fit.outputs[0].log_marginal_likelihood));
}

}  // namespace
