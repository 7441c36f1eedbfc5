// Explicit basis functions in the exact GP (R&W sec. 2.7): the marginal likelihood with beta
// integrated out, its gradient, beta's posterior and the prediction, against golden values from
// a dense numpy implementation of eq. 2.42 - 2.45 (tools/golden/make_basis_golden.py), finite
// differences, the vague-prior limit of the normal prior, and bad basis input.
#include "gpcomp/train/basis.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <numbers>
#include <string>

#include <nlohmann/json.hpp>

#include "gpcomp/runtime/error.hpp"
#include "gpcomp/runtime/kernel.hpp"
#include "gpcomp/runtime/model_io.hpp"
#include "gpcomp/runtime/predictor.hpp"
#include "gpcomp/train/cross_kernel.hpp"
#include "gpcomp/train/dataset.hpp"
#include "gpcomp/train/exact_gp.hpp"
#include "gpcomp/train/fit.hpp"
#include "test_support.hpp"

namespace gpcomp::train {
using runtime::BasisFamily;
using runtime::Kernel;
using runtime::Model;
using runtime::ModelLoadOptions;
using runtime::ModelMethod;
using runtime::OutputModel;
using runtime::PredictStatus;
using runtime::Predictor;
using runtime::basis_family_name;
using runtime::gp_parameter_names;
using runtime::load_model;
using runtime::model_from_json;
using runtime::model_to_json;
using runtime::save_model;

namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

MatrixXd matrix(const nlohmann::json& rows) {
  MatrixXd m(static_cast<Index>(rows.size()), static_cast<Index>(rows.at(0).size()));
  for (Index i = 0; i < m.rows(); ++i)
    for (Index k = 0; k < m.cols(); ++k) m(i, k) = rows.at(i).at(k).get<double>();
  return m;
}

VectorXd vector(const nlohmann::json& values) {
  VectorXd v(static_cast<Index>(values.size()));
  for (Index i = 0; i < v.size(); ++i) v[i] = values.at(i).get<double>();
  return v;
}

nlohmann::json golden() {
  std::ifstream file(std::string(GPCOMP_TEST_DATA_DIR) + "/basis_golden.json");
  EXPECT_TRUE(file) << "cannot open basis_golden.json";
  return nlohmann::json::parse(file);
}

BasisPrior prior_of(const nlohmann::json& c) {
  return c.at("prior") == "vague" ? parse_basis_prior("vague")
                                  : parse_basis_prior("normal:" + std::to_string(c.at("sd").get<double>()));
}

ExactGp gp_with_basis(const MatrixXd& z, const VectorXd& y, BasisFamily family, BasisPrior prior) {
  ExactGpOptions options;
  options.threads = 1;
  options.basis_prior = prior;
  return ExactGp(Kernel::parse("se_ard", static_cast<int>(z.cols())), z, y, options, basis_matrix(family, z));
}

void expect_near_relative(const VectorXd& actual, const VectorXd& expected, double tolerance, const char* what) {
  ASSERT_EQ(actual.size(), expected.size()) << what;
  for (Index i = 0; i < actual.size(); ++i) {
    EXPECT_NEAR(actual[i], expected[i], tolerance * std::max(1.0, std::abs(expected[i]))) << what << " [" << i << "]";
  }
}

TEST(Basis, LikelihoodGradientAndPosteriorMatchTheDenseFormulas) {
  const nlohmann::json g = golden();
  const MatrixXd z = matrix(g.at("inputs"));
  const VectorXd y = vector(g.at("targets"));
  const MatrixXd zs = matrix(g.at("test_inputs"));
  const VectorXd theta = vector(g.at("log_parameters"));
  ASSERT_EQ(g.at("cases").size(), 2u);
  for (const nlohmann::json& c : g.at("cases")) {
    SCOPED_TRACE(c.at("prior").get<std::string>());
    ExactGp gp = gp_with_basis(z, y, BasisFamily::linear, prior_of(c));
    const LmlEvaluation e = gp.log_marginal_likelihood(theta, true);
    ASSERT_TRUE(e.ok) << e.failure;
    EXPECT_NEAR(e.value, c.at("lml").get<double>(), 1e-9 * std::abs(c.at("lml").get<double>()));
    expect_near_relative(e.gradient, vector(c.at("gradient")), 1e-8, "gradient");

    const ExactPosterior post = gp.posterior(theta);
    EXPECT_NEAR(post.log_marginal_likelihood, e.value, 1e-12 * std::abs(e.value));
    expect_near_relative(post.basis.mean, vector(c.at("beta_mean")), 1e-9, "beta mean");
    const MatrixXd cov = matrix(c.at("beta_covariance"));
    EXPECT_LT((post.basis.covariance - cov).cwiseAbs().maxCoeff(), 1e-9 * cov.cwiseAbs().maxCoeff());

    // Prediction by the header's formula from the posterior's parts.
    const Kernel kernel = Kernel::parse("se_ard", 2);
    CrossKernelWorkspace ws;
    const MatrixXd ks = compute_cross_kernel(kernel, theta.head(kernel.parameter_count()), z, zs, ws);  // N x 5
    const MatrixXd hs = basis_matrix(BasisFamily::linear, zs);
    const VectorXd mean = ks.transpose() * post.alpha + hs * post.basis.mean;
    const MatrixXd v = post.cholesky.triangularView<Eigen::Lower>().solve(ks);
    const MatrixXd r = hs.transpose() - post.basis_solve.transpose() * ks;  // p x 5
    VectorXd variance(zs.rows());
    for (Index j = 0; j < zs.rows(); ++j) {
      variance[j] = std::exp(theta[0]) - v.col(j).squaredNorm() + r.col(j).dot(post.basis.covariance * r.col(j));
    }
    expect_near_relative(mean, vector(c.at("mean")), 1e-9, "predictive mean");
    expect_near_relative(variance, vector(c.at("latent_variance")), 1e-8, "predictive variance");
  }
}

TEST(Basis, GradientMatchesFiniteDifferencesAwayFromTheGoldenPoint) {
  const nlohmann::json g = golden();
  const MatrixXd z = matrix(g.at("inputs"));
  const VectorXd y = vector(g.at("targets"));
  VectorXd theta = vector(g.at("log_parameters"));
  theta += VectorXd::LinSpaced(theta.size(), -0.3, 0.4);
  for (BasisFamily family : {BasisFamily::constant, BasisFamily::linear}) {
    for (const char* prior : {"normal:0.5", "vague"}) {
      SCOPED_TRACE(std::string(basis_family_name(family)) + " " + prior);
      ExactGp gp = gp_with_basis(z, y, family, parse_basis_prior(prior));
      const LmlEvaluation e = gp.log_marginal_likelihood(theta, true);
      ASSERT_TRUE(e.ok) << e.failure;
      for (Index j = 0; j < theta.size(); ++j) {
        const double step = 1e-5;
        VectorXd up = theta, down = theta;
        up[j] += step;
        down[j] -= step;
        const double fd = (gp.log_marginal_likelihood(up, false).value - gp.log_marginal_likelihood(down, false).value) / (2 * step);
        EXPECT_NEAR(e.gradient[j], fd, 1e-6 * std::max(1.0, std::abs(fd))) << "parameter " << j;
      }
    }
  }
}

TEST(Basis, AWideNormalPriorApproachesTheVagueLimit) {
  // LML_normal(sd) = LML_vague - p log sd - p/2 log(2 pi) + O(1 / sd^2): the normaliser of
  // beta's prior is the only term that diverges (R&W eq. 2.44 - 2.45).
  const nlohmann::json g = golden();
  const MatrixXd z = matrix(g.at("inputs"));
  const VectorXd y = vector(g.at("targets"));
  const VectorXd theta = vector(g.at("log_parameters"));
  ExactGp vague = gp_with_basis(z, y, BasisFamily::linear, parse_basis_prior("vague"));
  const LmlEvaluation limit = vague.log_marginal_likelihood(theta, true);
  ASSERT_TRUE(limit.ok) << limit.failure;
  const double sd = 1e4;
  ExactGp wide = gp_with_basis(z, y, BasisFamily::linear, parse_basis_prior("normal:10000"));
  const LmlEvaluation e = wide.log_marginal_likelihood(theta, true);
  ASSERT_TRUE(e.ok) << e.failure;
  const double p = 3.0;
  EXPECT_NEAR(e.value + p * std::log(sd) + 0.5 * p * std::log(2.0 * std::numbers::pi), limit.value, 1e-6);
  expect_near_relative(e.gradient, limit.gradient, 1e-6, "gradient");
  EXPECT_LT((wide.posterior(theta).basis.mean - vague.posterior(theta).basis.mean).cwiseAbs().maxCoeff(), 1e-6);
}

TEST(Basis, DependentColumnsUnderAVaguePriorAreRefusedWithAReason) {
  const nlohmann::json g = golden();
  const MatrixXd z = matrix(g.at("inputs"));
  const VectorXd y = vector(g.at("targets"));
  MatrixXd h(z.rows(), 2);
  h.col(0).setOnes();
  h.col(1).setConstant(2.0);  // a multiple of the first
  ExactGpOptions options;
  options.basis_prior = parse_basis_prior("vague");
  ExactGp gp(Kernel::parse("se_ard", 2), z, y, options, h);
  const LmlEvaluation e = gp.log_marginal_likelihood(vector(g.at("log_parameters")), true);
  EXPECT_FALSE(e.ok);
  EXPECT_NE(e.failure.find("linearly dependent"), std::string::npos) << e.failure;
  // A proper prior regularises the same columns.
  options.basis_prior = parse_basis_prior("normal:1");
  ExactGp regularised(Kernel::parse("se_ard", 2), z, y, options, h);
  EXPECT_TRUE(regularised.log_marginal_likelihood(vector(g.at("log_parameters")), true).ok);
}

TEST(Basis, BadNamesPriorsAndShapesGetClearErrors) {
  const auto usage = [](const std::function<void()>& call, const std::string& expected) {
    try {
      call();
      ADD_FAILURE() << "no error; expected " << expected;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
    }
  };
  usage([] { parse_basis_family("quadratic"); }, "choose one of: none, constant, linear");
  for (const char* text : {"normal:", "normal:-1", "normal:0", "normal:1x", "normal:nan", "uniform", ""}) {
    usage([&] { parse_basis_prior(text); }, "expected 'vague' or 'normal:SD'");
  }
  EXPECT_EQ(parse_basis_prior("normal:2.5").sd, 2.5);
  const MatrixXd z = MatrixXd::Random(5, 2);
  usage([&] { ExactGp(Kernel::parse("se_ard", 2), z, VectorXd::Zero(5), {}, MatrixXd::Ones(4, 1)); },
        "4 basis rows but 5 input rows");
  ExactGp gp(Kernel::parse("se_ard", 2), z, VectorXd::Zero(5), {}, MatrixXd::Ones(5, 1));
  usage([&] { gp.leave_one_out(VectorXd::Zero(4)); }, "not supported yet");
  EXPECT_EQ(basis_column_names(BasisFamily::linear, {"q", "dq"}), (std::vector<std::string>{"1", "q", "dq"}));
  EXPECT_EQ(basis_matrix(BasisFamily::none, z).cols(), 0);
}

TEST(Basis, ThePredictorReproducesTheDenseFormulas) {
  // A model built from ExactGp's posterior on the golden data, identity standardisation, so the
  // Predictor's latent mean and variance are R&W eq. 2.42's.
  const nlohmann::json g = golden();
  const MatrixXd z = matrix(g.at("inputs"));
  const VectorXd y = vector(g.at("targets"));
  const MatrixXd zs = matrix(g.at("test_inputs"));
  const VectorXd theta = vector(g.at("log_parameters"));
  for (const nlohmann::json& c : g.at("cases")) {
    SCOPED_TRACE(c.at("prior").get<std::string>());
    ExactGp gp = gp_with_basis(z, y, BasisFamily::linear, prior_of(c));
    const ExactPosterior post = gp.posterior(theta);
    auto model = std::make_shared<Model>();
    model->input_names = {"a", "b"};
    model->input_standardization = {VectorXd::Zero(2), VectorXd::Ones(2)};
    model->training_inputs = z;
    model->basis = BasisFamily::linear;
    model->basis_names = basis_column_names(BasisFamily::linear, model->input_names);
    OutputModel out = test_support::output_model("y", Kernel::parse("se_ard", 2), theta, 0.0, 1.0, post);
    out.basis_mean = post.basis.mean;
    out.basis_covariance = post.basis.covariance;
    out.basis_solve = post.basis_solve;
    model->outputs.push_back(out);
    Predictor predictor(model);
    MatrixXd mean(zs.rows(), 1), variance(zs.rows(), 1);
    ASSERT_EQ(predictor.predict_batch(zs, mean, variance), PredictStatus::ok);
    expect_near_relative(mean.col(0), vector(c.at("mean")), 1e-9, "predictor mean");
    expect_near_relative(variance.col(0), vector(c.at("latent_variance")), 1e-8, "predictor variance");
  }
}

// y = 3 + 2 a - b + a bump at the origin + noise on (-1, 1)^2; tests far outside, |a| up to 3,
// where the bump is gone and only the trend is left.
double bump(double a, double b) { return 0.5 * std::exp(-4.0 * (a * a + b * b)); }

Dataset linear_trend_data(Index n, unsigned seed) {
  const MatrixXd x = test_support::random_normal(n, 2, seed).unaryExpr([](double v) { return std::tanh(v); });
  const MatrixXd e = test_support::random_normal(n, 1, seed + 1);
  MatrixXd y(n, 1);
  for (Index i = 0; i < n; ++i) y(i, 0) = 3.0 + 2.0 * x(i, 0) - x(i, 1) + bump(x(i, 0), x(i, 1)) + 0.02 * e(i, 0);
  return make_dataset(x, y, {"a", "b"}, {"y"});
}

TEST(Basis, ALinearBasisExtrapolatesATrendTheGpAloneForgets) {
  const Dataset data = linear_trend_data(120, 5);
  MatrixXd far(4, 2);
  far << 3.0, 0.0, -3.0, 0.5, 2.5, -2.5, 0.0, 3.0;
  const auto truth = [](double a, double b) { return 3.0 + 2.0 * a - b + bump(a, b); };
  double error[2] = {0.0, 0.0};
  for (int with_basis = 0; with_basis < 2; ++with_basis) {
    FitOptions options;
    options.kernel = "matern52_ard";  // forgets a trend outside the data, unlike a long SE
    options.restarts = 1;
    options.basis = with_basis ? BasisFamily::linear : BasisFamily::none;
    const FitResult fit = fit_gp(data, options);
    const OutputFitReport& r = fit.outputs[0];
    if (with_basis) {
      EXPECT_EQ(r.basis_names, (std::vector<std::string>{"1", "a", "b"}));
      ASSERT_EQ(r.basis_mean.size(), 3);
      EXPECT_TRUE((r.basis_sd.array() > 0.0).all()) << r.basis_sd.transpose();
      EXPECT_TRUE(std::isnan(r.loo_log_probability));  // no closed-form LOO with a basis yet
    }
    Predictor predictor(std::make_shared<Model>(fit.model));
    MatrixXd mean(far.rows(), 1);
    ASSERT_EQ(predictor.predict_batch(far, mean), PredictStatus::ok);
    for (Index i = 0; i < far.rows(); ++i) error[with_basis] += std::pow(mean(i, 0) - truth(far(i, 0), far(i, 1)), 2);
  }
  EXPECT_LT(error[1], 1e-3 * error[0]) << "squared error far out: GP alone " << error[0] << ", with the basis " << error[1];
}

TEST(Basis, AModelWithABasisRoundTripsAsVersion4AndOneWithoutStaysVersion3) {
  const Dataset data = linear_trend_data(60, 9);
  FitOptions options;
  options.optimizer.name = "none";
  options.basis = BasisFamily::linear;
  options.basis_prior = parse_basis_prior("vague");
  const FitResult fit = fit_gp(data, options);
  const std::string dir = std::string(GPCOMP_BINARY_DIR) + "/tests";
  MatrixXd points = test_support::random_normal(7, 2, 3);
  MatrixXd expected_mean(7, 1), expected_variance(7, 1);
  Predictor original(std::make_shared<Model>(fit.model));
  ASSERT_EQ(original.predict_batch(points, expected_mean, expected_variance), PredictStatus::ok);
  for (const char* name : {"basis_model.json", "basis_model.cbor"}) {
    SCOPED_TRACE(name);
    const std::string path = dir + "/" + name;
    save_model(fit.model, path);
    const std::shared_ptr<const Model> loaded = load_model(path);
    EXPECT_EQ(loaded->basis, BasisFamily::linear);
    EXPECT_EQ(loaded->basis_names, fit.model.basis_names);
    Predictor predictor(loaded);
    MatrixXd mean(7, 1), variance(7, 1);
    ASSERT_EQ(predictor.predict_batch(points, mean, variance), PredictStatus::ok);
    EXPECT_EQ(mean, expected_mean);
    EXPECT_EQ(variance, expected_variance);
  }
  EXPECT_EQ(model_to_json(fit.model).at("version"), 4);
  options.basis = BasisFamily::none;
  EXPECT_EQ(model_to_json(fit_gp(data, options).model).at("version"), 3);

  // A basis the file's column names do not match is refused, naming the member.
  nlohmann::json document = model_to_json(fit.model);
  document["basis_columns"] = {"1", "a"};
  ModelLoadOptions unchecked;
  unchecked.verify_checksum = false;
  try {
    model_from_json(document, "edited.json", unchecked);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::bad_model);
    EXPECT_NE(std::string(e.what()).find("basis_columns has 2 names, basis 'linear' has 3 columns"), std::string::npos) << e.what();
  }
}

TEST(Basis, TheLooObjectiveRefusesABasisForNow) {
  const Dataset data = linear_trend_data(60, 11);
  FitOptions options;
  options.basis = BasisFamily::constant;
  options.method = ModelMethod::exact;
  options.objective = FitOptions::Objective::loo;
  try {
    fit_gp(data, options);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("FitOptions::basis with objective loo is not supported yet"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace gpcomp::train

namespace gpcomp::train {
namespace {

TEST(KernelNone, IsAWholeSpecWithNoParametersAndZeroCovariance) {
  const Kernel none = Kernel::parse(" none ", 3);
  EXPECT_TRUE(none.is_zero());
  EXPECT_EQ(none.spec(), "none");
  EXPECT_EQ(none.parameter_count(), 0);
  EXPECT_EQ(gp_parameter_names(none), std::vector<std::string>{"noise_variance"});
  const double x[3] = {0.1, 0.2, 0.3};
  EXPECT_EQ(none.evaluate(nullptr, x, x), 0.0);
  for (const char* bad : {"none + se", "se * none", "(none)"}) {
    EXPECT_EQ(test_support::error_message([&] { Kernel::parse(bad, 3); }, ErrorCode::bad_kernel_spec).empty(), false) << bad;
  }
}

// kernel none with a basis under the vague prior is ordinary least squares for the mean, the
// restricted-likelihood (REML) noise RSS / (N - p), and the textbook variance of the fitted line
// s2 h*^T (H^T H)^-1 h*.
TEST(KernelNone, WithAVaguePriorIsOrdinaryLeastSquares) {
  const Index n = 60;
  const MatrixXd x = test_support::random_normal(n, 2, 41);
  const VectorXd e = test_support::random_normal(n, 1, 42).col(0);
  MatrixXd y(n, 1);
  y.col(0) = (1.0 + 2.0 * x.col(0).array() - x.col(1).array()).matrix() + 0.3 * e;
  FitOptions options;
  options.kernel = "none";
  options.basis = BasisFamily::linear;
  options.basis_prior = parse_basis_prior("vague");
  const FitResult fit = fit_gp(make_dataset(x, y, {"a", "b"}, {"y"}), options);
  const auto model = std::make_shared<const Model>(fit.model);
  ASSERT_TRUE(model->outputs[0].kernel.is_zero());
  MatrixXd h(n, 3);
  h << MatrixXd::Ones(n, 1), x;
  const MatrixXd gram_inverse = (h.transpose() * h).inverse();
  const VectorXd beta = gram_inverse * h.transpose() * y.col(0);
  const double rss = (y.col(0) - h * beta).squaredNorm();
  const double reml_noise = rss / static_cast<double>(n - 3);
  const OutputModel& o = model->outputs[0];
  EXPECT_NEAR(o.noise_variance() * o.target_scale * o.target_scale, reml_noise, 1e-5 * reml_noise);
  Predictor predictor(model);
  const MatrixXd test = 2.0 * test_support::random_normal(5, 2, 43);
  for (Index i = 0; i < test.rows(); ++i) {
    const VectorXd xi = test.row(i).transpose();
    double mean = 0.0, variance = 0.0;
    ASSERT_EQ(predictor.predict(xi.data(), &mean, &variance), PredictStatus::ok);
    const Eigen::Vector3d hi(1.0, xi[0], xi[1]);
    EXPECT_NEAR(mean, hi.dot(beta), 1e-9 * (1.0 + std::abs(mean)));
    const double ols_variance = reml_noise * hi.dot(gram_inverse * hi);
    EXPECT_NEAR(variance, ols_variance, 1e-5 * ols_variance);
  }
  // Without a basis, or in a sparse GP, there is nothing to fit.
  options.basis = BasisFamily::none;
  EXPECT_TRUE(test_support::contains(
      test_support::error_message([&] { fit_gp(make_dataset(x, y, {"a", "b"}, {"y"}), options); }, ErrorCode::usage),
      "needs explicit basis functions"));
  options.basis = BasisFamily::linear;
  options.method = ModelMethod::vfe;
  options.inducing = 10;
  EXPECT_TRUE(test_support::contains(
      test_support::error_message([&] { fit_gp(make_dataset(x, y, {"a", "b"}, {"y"}), options); }, ErrorCode::usage),
      "nothing to approximate"));
}

// With the rows' times, fit_gp reports the autocorrelation time of the residual the basis alone
// leaves: the same as autocorrelation_time of the least-squares residual on [1, x] computed here,
// over the runs the time and run columns give; without a basis, of y less its mean. Times change
// nothing of the model.
TEST(FitTime, ReportsTheResidualAutocorrelationTimeOfTheBasisAlone) {
  const Index n = 240;
  const MatrixXd x = test_support::random_normal(n, 1, 51);
  const VectorXd w = test_support::random_normal(n, 1, 52).col(0);
  VectorXd noise(n), time(n), runs(n);
  for (Index i = 0; i < n; ++i) {
    runs[i] = i < 120 ? 1.0 : 2.0;
    time[i] = 0.01 * static_cast<double>(i % 120);
    noise[i] = i % 120 == 0 ? w[i] : 0.8 * noise[i - 1] + 0.6 * w[i];  // AR(1), rho(k) = 0.8^k
  }
  MatrixXd y(n, 1);
  y.col(0) = (3.0 + 2.0 * x.col(0).array()).matrix() + 0.2 * noise;
  Dataset data = make_dataset(x, y, {"a"}, {"y"});
  FitOptions options;
  options.basis = BasisFamily::linear;
  options.restarts = 0;
  const FitResult without_time = fit_gp(data, options);
  EXPECT_FALSE(without_time.outputs[0].residual_autocorrelation.has_value());
  data.time = time;
  data.run_labels = runs;
  const FitResult fit = fit_gp(data, options);
  ASSERT_TRUE(fit.outputs[0].residual_autocorrelation.has_value());
  const AutocorrelationTime& reported = *fit.outputs[0].residual_autocorrelation;
  MatrixXd h(n, 2);
  h << MatrixXd::Ones(n, 1), x;
  const VectorXd residual = y.col(0) - h * (h.transpose() * h).ldlt().solve(h.transpose() * y.col(0));
  const TimeRuns time_runs_of_data = time_runs(time, runs);
  ASSERT_EQ(time_runs_of_data.runs.size(), 2u);
  const AutocorrelationTime expected = autocorrelation_time(residual, time_runs_of_data);
  EXPECT_TRUE(expected.reached);
  EXPECT_GT(expected.steps, 3);  // correlated: 0.8^k falls below 0.1 near k = 10
  EXPECT_EQ(reported.steps, expected.steps);
  EXPECT_NEAR(reported.seconds, expected.seconds, 1e-12);
  EXPECT_EQ(fit.model.outputs[0].alpha, without_time.model.outputs[0].alpha);
  // No basis: y less its mean, where the line in x dominates and x is white: uncorrelated.
  options.basis = BasisFamily::none;
  const FitResult plain = fit_gp(data, options);
  const VectorXd centred = y.col(0).array() - y.mean();
  EXPECT_EQ(plain.outputs[0].residual_autocorrelation->steps, autocorrelation_time(centred, time_runs_of_data).steps);
}

}  // namespace
}  // namespace gpcomp::train
