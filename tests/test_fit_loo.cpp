// Fitting with the leave-one-out objective (FitOptions::Objective::loo, gp-fit --objective loo):
// it maximises L_LOO, the reports carry both L_LOO and the LML, and it stays deterministic.
#include <cctype>
#include <cmath>
#include <limits>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "gpcomp/train/dataset.hpp"
#include "gpcomp/train/exact_gp.hpp"
#include "gpcomp/train/fit.hpp"
#include "gpcomp/train/prior.hpp"
#include "test_support.hpp"
#include "gpcomp/runtime/error.hpp"
#include "gpcomp/train/standardization.hpp"

namespace {

using gpcomp::train::FitOptions;
using gpcomp::train::FitResult;

// A smooth 2-input function with noise; the second output has heavier, uneven noise, where the
// two objectives are more likely to disagree.
gpcomp::train::Dataset synthetic(int n, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.05);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  Eigen::MatrixXd x(n, 2), y(n, 2);
  for (int i = 0; i < n; ++i) {
    x(i, 0) = u(rng);
    x(i, 1) = u(rng);
    y(i, 0) = std::sin(1.5 * x(i, 0)) + 0.3 * x(i, 1) + noise(rng);
    y(i, 1) = std::abs(x(i, 0)) + (1.0 + std::abs(x(i, 1))) * 3.0 * noise(rng);
  }
  return gpcomp::train::make_dataset(x, y, {"a", "b"}, {"first", "second"});
}

// L_LOO and the LML of one output at the fitted hyperparameters, recomputed from scratch.
struct Measures {
  double loo = 0.0;
  double lml = 0.0;
};

Measures measure(const gpcomp::train::Dataset& data, const FitResult& fit, Eigen::Index output, const std::string& kernel) {
  const gpcomp::runtime::Standardization xs = gpcomp::train::fit_standardization(data.inputs);
  const gpcomp::runtime::Standardization ys = gpcomp::train::fit_standardization(data.outputs.col(output));
  gpcomp::train::ExactGp gp(gpcomp::runtime::Kernel::parse(kernel, static_cast<int>(data.input_dim())),
                     gpcomp::train::standardize(data.inputs, xs), gpcomp::train::standardize(data.outputs.col(output), ys).col(0));
  const Eigen::VectorXd& theta = fit.outputs[static_cast<std::size_t>(output)].log_parameters;
  Measures m;
  m.loo = gp.leave_one_out(theta).log_predictive_probability;
  m.lml = gp.log_marginal_likelihood(theta, false).value;
  return m;
}

FitOptions options_for(FitOptions::Objective objective, const std::string& kernel, int restarts = 3) {
  FitOptions options;
  options.kernel = kernel;
  options.objective = objective;
  options.restarts = restarts;
  options.seed = 5;
  options.threads = 2;
  return options;
}

class LooFit : public ::testing::TestWithParam<const char*> {};

// Each objective wins on its own measure. L_LOO is more multimodal than the LML: on the second
// output a LOO fit with 3 restarts ends in a local optimum below the L_LOO of the LML optimum (and
// "matern52_ard + linear" needs some 40 restarts); with 8 restarts se_ard finds the better one.
// FromTheLmlOptimum... below checks the version of the claim that holds for any surface.
TEST(LooFit, BeatsTheLmlFitOnLeaveOneOutProbability) {
  const gpcomp::train::Dataset data = synthetic(60, 17);
  const FitResult lml_fit = gpcomp::train::fit_gp(data, options_for(FitOptions::Objective::lml, "se_ard", 8));
  const FitResult loo_fit = gpcomp::train::fit_gp(data, options_for(FitOptions::Objective::loo, "se_ard", 8));
  for (Eigen::Index o = 0; o < 2; ++o) {
    SCOPED_TRACE("output " + std::to_string(o));
    const Measures at_lml = measure(data, lml_fit, o, "se_ard");
    const Measures at_loo = measure(data, loo_fit, o, "se_ard");
    EXPECT_GE(at_loo.loo, at_lml.loo - 1e-6 * std::abs(at_lml.loo));
    EXPECT_GE(at_lml.lml, at_loo.lml - 1e-6 * std::abs(at_loo.lml));
  }
}

TEST_P(LooFit, ReportsBothMeasuresWhateverTheObjective) {
  const gpcomp::train::Dataset data = synthetic(60, 17);
  const FitResult lml_fit = gpcomp::train::fit_gp(data, options_for(FitOptions::Objective::lml, GetParam()));
  const FitResult loo_fit = gpcomp::train::fit_gp(data, options_for(FitOptions::Objective::loo, GetParam()));
  for (Eigen::Index o = 0; o < 2; ++o) {
    SCOPED_TRACE("output " + std::to_string(o));
    const auto& lml_report = lml_fit.outputs[static_cast<std::size_t>(o)];
    const auto& loo_report = loo_fit.outputs[static_cast<std::size_t>(o)];
    const Measures at_lml = measure(data, lml_fit, o, GetParam());
    const Measures at_loo = measure(data, loo_fit, o, GetParam());
    // The reports give both measures, whatever the objective, and they match a recomputation.
    EXPECT_NEAR(loo_report.loo_log_probability, at_loo.loo, 1e-9 * std::abs(at_loo.loo));
    EXPECT_NEAR(loo_report.log_marginal_likelihood, at_loo.lml, 1e-9 * std::abs(at_loo.lml));
    EXPECT_NEAR(lml_report.loo_log_probability, at_lml.loo, 1e-9 * std::abs(at_lml.loo));
    EXPECT_NEAR(lml_report.log_marginal_likelihood, at_lml.lml, 1e-9 * std::abs(at_lml.lml));
    // Without priors J is the objective's data term.
    EXPECT_EQ(loo_report.log_prior, 0.0);
    EXPECT_NEAR(loo_report.starts[static_cast<std::size_t>(loo_report.best_start)].objective,
                loo_report.loo_log_probability, 1e-12 * std::abs(loo_report.loo_log_probability));
    // The model stores the LML of its posterior, as for an LML fit.
    EXPECT_NEAR(loo_fit.model.outputs[static_cast<std::size_t>(o)].log_marginal_likelihood, at_loo.lml,
                1e-9 * std::abs(at_loo.lml));
  }
  EXPECT_EQ(loo_fit.model.provenance.objective, "loo");
  EXPECT_EQ(lml_fit.model.provenance.objective, "lml");
}

// Started at the LML optimum, a LOO fit can only go uphill in L_LOO (the optimiser returns the
// best point it visited), whatever the shape of the surface.
TEST_P(LooFit, FromTheLmlOptimumNeverEndsLowerInLeaveOneOutProbability) {
  const gpcomp::train::Dataset data = synthetic(60, 17);
  const FitResult lml_fit = gpcomp::train::fit_gp(data, options_for(FitOptions::Objective::lml, GetParam()));
  for (Eigen::Index o = 0; o < 2; ++o) {
    SCOPED_TRACE("output " + std::to_string(o));
    const auto& lml_report = lml_fit.outputs[static_cast<std::size_t>(o)];
    FitOptions options = options_for(FitOptions::Objective::loo, GetParam(), 0);
    for (std::size_t i = 0; i < lml_report.parameter_names.size(); ++i) {
      options.initial_values[lml_report.parameter_names[i]] = std::exp(lml_report.log_parameters[static_cast<Eigen::Index>(i)]);
    }
    const gpcomp::train::Dataset one = gpcomp::train::make_dataset(data.inputs, data.outputs.col(o));
    const FitResult loo_fit = gpcomp::train::fit_gp(one, options);
    // exp then log round-trips the start to within an ulp or two.
    EXPECT_GE(loo_fit.outputs[0].loo_log_probability,
              lml_report.loo_log_probability - 1e-12 * std::abs(lml_report.loo_log_probability));
    EXPECT_LE(loo_fit.outputs[0].log_marginal_likelihood,
              lml_report.log_marginal_likelihood + 1e-6 * std::abs(lml_report.log_marginal_likelihood));
  }
}

INSTANTIATE_TEST_SUITE_P(Kernels, LooFit, ::testing::Values("se_ard", "matern52_ard + linear"),
                         [](const auto& info) { return gpcomp::test_support::test_name(info.param); });

TEST(LooFit, SameModelWhateverTheThreadCountAndWithCeres) {
  const gpcomp::train::Dataset data = synthetic(50, 23);
  FitOptions options = options_for(FitOptions::Objective::loo, "se_ard");
  options.threads = 1;
  const FitResult one = gpcomp::train::fit_gp(data, options);
  options.threads = 3;
  const FitResult many = gpcomp::train::fit_gp(data, options);
  options.optimizer.name = "ceres:lbfgs";
  const FitResult ceres = gpcomp::train::fit_gp(data, options);
  for (std::size_t o = 0; o < 2; ++o) {
    EXPECT_EQ(one.outputs[o].best_start, many.outputs[o].best_start);
    EXPECT_TRUE((one.outputs[o].log_parameters.array() == many.outputs[o].log_parameters.array()).all());
    EXPECT_EQ(one.outputs[o].loo_log_probability, many.outputs[o].loo_log_probability);
    EXPECT_NEAR(one.outputs[o].loo_log_probability, ceres.outputs[o].loo_log_probability,
                1e-5 * std::abs(one.outputs[o].loo_log_probability));
  }
}

TEST(LooFit, PriorsAddToTheLeaveOneOutObjective) {
  const gpcomp::train::Dataset data = synthetic(40, 29);
  FitOptions options = options_for(FitOptions::Objective::loo, "se_ard");
  options.priors["length_scale[0]"] = gpcomp::train::parse_prior("lognormal:1.5:0.001");
  const FitResult fit = gpcomp::train::fit_gp(data, options);
  const auto& r = fit.outputs[0];
  EXPECT_NEAR(r.log_parameters[1], 1.5, 0.01);
  EXPECT_NE(r.log_prior, 0.0);
  EXPECT_NEAR(r.starts[static_cast<std::size_t>(r.best_start)].objective, r.loo_log_probability + r.log_prior,
              1e-9 * std::abs(r.loo_log_probability));
}

TEST(LooFit, ProgressCarriesTheLeaveOneOutValue) {
  const gpcomp::train::Dataset data = synthetic(30, 31);
  FitOptions options = options_for(FitOptions::Objective::loo, "se_ard");
  options.restarts = 1;
  int evaluations = 0, finished = 0;
  options.progress = [&](const gpcomp::train::FitProgress& p) {
    if (p.event == gpcomp::train::FitProgress::Event::evaluation) {
      ++evaluations;
      EXPECT_TRUE(std::isnan(p.log_marginal_likelihood));
      EXPECT_TRUE(std::isfinite(p.loo_log_probability));
    } else {
      ++finished;
      EXPECT_TRUE(std::isfinite(p.log_marginal_likelihood));
      EXPECT_TRUE(std::isfinite(p.loo_log_probability));
    }
  };
  const FitResult fit = gpcomp::train::fit_gp(data, options);
  EXPECT_GT(evaluations, 0);
  EXPECT_EQ(finished, 4);  // 2 outputs x 2 starts
}

TEST(LooFit, ObjectiveNames) {
  EXPECT_EQ(gpcomp::train::objective_from_name("lml"), FitOptions::Objective::lml);
  EXPECT_EQ(gpcomp::train::objective_from_name("loo"), FitOptions::Objective::loo);
  EXPECT_STREQ(gpcomp::train::objective_name(FitOptions::Objective::loo), "loo");
  EXPECT_STREQ(gpcomp::train::objective_name(FitOptions::Objective::lml), "lml");
  try {
    gpcomp::train::objective_from_name("cv");
    ADD_FAILURE() << "no error";
  } catch (const gpcomp::Error& e) {
    EXPECT_EQ(e.code(), gpcomp::ErrorCode::usage);
    EXPECT_NE(std::string(e.what()).find("'cv'"), std::string::npos) << e.what();
  }
  EXPECT_EQ(FitOptions{}.objective, FitOptions::Objective::lml);
}

}  // namespace
