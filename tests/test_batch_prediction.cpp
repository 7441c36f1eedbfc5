// Predictor::predict_batch (blocks of rows through matrix products and one triangular solve)
// against Predictor::predict (one row at a time), for every kernel family and expression shape,
// exact and sparse models, explicit basis functions, both variance kinds and several outputs:
// the means are the same bits, and the variances agree to 1e-12 relative to target_scale^2 times
// the prior variance, as the header states. The batch results do not
// depend on the thread count, bit for bit.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "test_support.hpp"

#include "gpcomp/runtime/c_api.h"
#include "gpcomp/runtime/model.hpp"
#include "gpcomp/runtime/model_io.hpp"
#include "gpcomp/runtime/predictor.hpp"
#include "gpcomp/train/dataset.hpp"
#include "gpcomp/train/fit.hpp"

namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;
using gpcomp::runtime::BasisFamily;
using gpcomp::runtime::Model;
using gpcomp::runtime::ModelMethod;
using gpcomp::runtime::Predictor;
using gpcomp::runtime::PredictStatus;
using gpcomp::runtime::VarianceKind;
using gpcomp::train::FitOptions;

constexpr double kBound = 1e-12;

// Two outputs of a smooth function of three inputs, with noise.
gpcomp::train::Dataset data(Index rows, unsigned seed) {
  const MatrixXd x = gpcomp::test_support::random_normal(rows, 3, seed);
  MatrixXd y(rows, 2);
  const MatrixXd noise = 0.05 * gpcomp::test_support::random_normal(rows, 2, seed + 1);
  for (Index i = 0; i < rows; ++i) {
    y(i, 0) = 2.0 + std::sin(x(i, 0)) + 0.5 * x(i, 1) * x(i, 2) + noise(i, 0);
    y(i, 1) = -1.0 + 3.0 * std::cos(x(i, 1) + x(i, 2)) + noise(i, 1);
  }
  return gpcomp::train::make_dataset(x, y, {"a", "b", "c"}, {"y0", "y1"});
}

std::shared_ptr<const Model> fitted(const std::string& kernel, ModelMethod method, BasisFamily basis, Index rows = 150) {
  FitOptions options;
  options.kernel = kernel;
  options.method = method;
  options.basis = basis;
  options.optimizer.max_iterations = 30;  // any hyperparameters do: the test compares two paths
  if (method != ModelMethod::exact) options.inducing = 40;
  return std::make_shared<const Model>(gpcomp::train::fit_gp(data(rows, 7), options).model);
}

// Query rows: fresh points, the training inputs themselves (the variance cancels there) and
// duplicates, 600 in all (three blocks, the last one partial).
MatrixXd queries(const Model& model) {
  MatrixXd q(600, 3);
  q.topRows(300) = 1.3 * gpcomp::test_support::random_normal(300, 3, 11);
  const Index n = std::min<Index>(200, model.training_inputs.rows());
  MatrixXd raw = model.training_inputs.topRows(n);
  for (Index k = 0; k < 3; ++k) {
    raw.col(k) = raw.col(k).array() * model.input_standardization.scale[k] + model.input_standardization.mean[k];
  }
  q.middleRows(300, n) = raw;
  q.bottomRows(300 - n) = q.topRows(300 - n);
  return q;
}

void expect_batch_agrees(const std::shared_ptr<const Model>& model, VarianceKind kind) {
  const MatrixXd x = queries(*model);
  const Index rows = x.rows(), m = model->output_dim();
  Predictor single(model, kind), batch(model, kind);
  MatrixXd means(rows, m), variances(rows, m), means_only(rows, m);
  ASSERT_EQ(batch.predict_batch(x, means, variances, 1), PredictStatus::ok);
  ASSERT_EQ(batch.predict_batch(x, means_only, 1), PredictStatus::ok);
  Index different_means = 0;
  double worst_variance = 0.0;
  for (Index i = 0; i < rows; ++i) {
    const VectorXd xi = x.row(i).transpose();
    VectorXd mean(m), variance(m), prior(m);
    ASSERT_EQ(single.predict(xi.data(), mean.data(), variance.data()), PredictStatus::ok);
    ASSERT_EQ(single.prior_variance(xi.data(), prior.data()), PredictStatus::ok);
    for (Index o = 0; o < m; ++o) {
      different_means += (means(i, o) != mean[o]) + (means_only(i, o) != mean[o]);
      worst_variance = std::max(worst_variance, std::abs(variances(i, o) - variance[o]) / prior[o]);
    }
  }
  EXPECT_EQ(different_means, 0);
  EXPECT_LE(worst_variance, kBound);
  // The thread count changes nothing: each block runs on one thread.
  for (int threads : {2, 3, 0}) {
    MatrixXd t_means(rows, m), t_variances(rows, m);
    ASSERT_EQ(batch.predict_batch(x, t_means, t_variances, threads), PredictStatus::ok);
    EXPECT_TRUE(t_means == means) << threads << " threads";
    EXPECT_TRUE(t_variances == variances) << threads << " threads";
  }
}

class BatchPredictionKernels : public ::testing::TestWithParam<const char*> {};

TEST_P(BatchPredictionKernels, ExactModelAgreesWithTheSinglePointPath) {
  const auto model = fitted(GetParam(), ModelMethod::exact, BasisFamily::none);
  expect_batch_agrees(model, VarianceKind::latent);
  expect_batch_agrees(model, VarianceKind::observation);
}

INSTANTIATE_TEST_SUITE_P(AllSpecs, BatchPredictionKernels, ::testing::ValuesIn(gpcomp::test_support::kKernelSpecs),
                         [](const auto& info) { return gpcomp::test_support::test_name(info.param); });

TEST(BatchPrediction, SparseModelsAgreeWithTheSinglePointPath) {
  for (ModelMethod method : {ModelMethod::vfe, ModelMethod::fitc, ModelMethod::sod}) {
    SCOPED_TRACE(gpcomp::runtime::method_name(method));
    const auto model = fitted("matern52_ard + linear", method, BasisFamily::none, 300);
    expect_batch_agrees(model, VarianceKind::latent);
    expect_batch_agrees(model, VarianceKind::observation);
  }
}

TEST(BatchPrediction, ExplicitBasisAgreesWithTheSinglePointPath) {
  for (BasisFamily basis : {BasisFamily::constant, BasisFamily::linear}) {
    expect_batch_agrees(fitted("se_ard", ModelMethod::exact, basis), VarianceKind::latent);
    expect_batch_agrees(fitted("matern32_ard", ModelMethod::vfe, basis, 300), VarianceKind::observation);
  }
}

TEST(BatchPrediction, RowMajorInputsAndAnEmptyBatch) {
  const auto model = fitted("se_ard", ModelMethod::exact, BasisFamily::none);
  const MatrixXd x = queries(*model);
  Predictor predictor(model);
  MatrixXd means(x.rows(), 2), variances(x.rows(), 2), rm_means(x.rows(), 2), rm_variances(x.rows(), 2);
  ASSERT_EQ(predictor.predict_batch(x, means, variances), PredictStatus::ok);
  const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> rm = x;
  ASSERT_EQ(predictor.predict_batch(rm, rm_means, rm_variances), PredictStatus::ok);
  EXPECT_TRUE(rm_means == means);
  EXPECT_TRUE(rm_variances == variances);
  MatrixXd none(0, 3), none_means(0, 2), none_variances(0, 2);
  EXPECT_EQ(predictor.predict_batch(none, none_means, none_variances), PredictStatus::ok);
}

// The C-order form: the same numbers as the Eigen form; bad arguments give a status and leave the
// outputs untouched.
TEST(BatchPrediction, COrderFormMatchesAndRefusesBadArguments) {
  const auto model = fitted("se_ard", ModelMethod::exact, BasisFamily::none);
  const MatrixXd x = queries(*model);
  const Index rows = x.rows();
  Predictor predictor(model);
  MatrixXd means(rows, 2), variances(rows, 2);
  ASSERT_EQ(predictor.predict_batch(x, means, variances, 2), PredictStatus::ok);
  const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> rm = x;
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> mean(rows, 2), variance(rows, 2);
  ASSERT_EQ(predictor.predict_batch(rm.data(), rows, mean.data(), variance.data(), -1), PredictStatus::ok);
  EXPECT_TRUE(MatrixXd(mean) == means);
  EXPECT_TRUE(MatrixXd(variance) == variances);
  mean.setConstant(-7.0);
  EXPECT_EQ(predictor.predict_batch(rm.data(), -1, mean.data(), nullptr), PredictStatus::wrong_input_dimension);
  EXPECT_EQ(predictor.predict_batch(nullptr, rows, mean.data(), nullptr), PredictStatus::wrong_input_dimension);
  EXPECT_EQ(predictor.predict_batch(rm.data(), rows, nullptr, variance.data()), PredictStatus::wrong_input_dimension);
  EXPECT_TRUE((mean.array() == -7.0).all());
  // A model saved without its Cholesky factors gives means but refuses variances.
  auto means_only = std::make_shared<Model>(*model);
  for (auto& o : means_only->outputs) o.cholesky.resize(0, 0);
  Predictor mean_predictor(means_only);
  EXPECT_EQ(mean_predictor.predict_batch(rm.data(), rows, mean.data(), variance.data()), PredictStatus::no_variance);
  EXPECT_TRUE((mean.array() == -7.0).all());
  ASSERT_EQ(mean_predictor.predict_batch(rm.data(), rows, mean.data(), nullptr), PredictStatus::ok);
  EXPECT_TRUE(MatrixXd(mean) == means);
}

// gpcomp_predict_batch: C order in and out, the same numbers as the C++ batch, statuses as
// gpcomp_predict's, and nothing written on failure.
TEST(BatchPrediction, CApiMatchesTheCppBatch) {
  const auto model = fitted("se_ard + linear", ModelMethod::exact, BasisFamily::none);
  const std::string path = ::testing::TempDir() + "batch_model.json";
  gpcomp::runtime::save_model(*model, path);
  gpcomp_model* handle = gpcomp_model_load(path.c_str());
  ASSERT_NE(handle, nullptr) << gpcomp_last_error();
  const MatrixXd x = queries(*model);
  const Index rows = x.rows();
  Predictor predictor(model);
  MatrixXd means(rows, 2), variances(rows, 2);
  ASSERT_EQ(predictor.predict_batch(x, means, variances), PredictStatus::ok);
  const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> rm = x;
  std::vector<double> mean(static_cast<std::size_t>(rows * 2)), variance(mean.size());
  ASSERT_EQ(gpcomp_predict_batch(handle, rm.data(), static_cast<size_t>(rows), mean.data(), variance.data(), 2), GPCOMP_OK);
  for (Index i = 0; i < rows; ++i) {
    for (Index o = 0; o < 2; ++o) {
      EXPECT_EQ(mean[static_cast<std::size_t>(i * 2 + o)], means(i, o));
      EXPECT_EQ(variance[static_cast<std::size_t>(i * 2 + o)], variances(i, o));
    }
  }
  std::vector<double> mean_only(mean.size(), -7.0);
  ASSERT_EQ(gpcomp_predict_batch(handle, rm.data(), static_cast<size_t>(rows), mean_only.data(), nullptr, 0), GPCOMP_OK);
  EXPECT_EQ(mean_only, mean);
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> bad = rm;
  bad(rows - 1, 2) = std::nan("");
  std::vector<double> untouched(mean.size(), -7.0);
  EXPECT_EQ(gpcomp_predict_batch(handle, bad.data(), static_cast<size_t>(rows), untouched.data(), nullptr, 1),
            GPCOMP_NON_FINITE_INPUT);
  EXPECT_TRUE(std::all_of(untouched.begin(), untouched.end(), [](double v) { return v == -7.0; }));
  EXPECT_EQ(gpcomp_predict_batch(handle, nullptr, 3, untouched.data(), nullptr, 1), GPCOMP_WRONG_INPUT_DIMENSION);
  EXPECT_EQ(gpcomp_predict_batch(nullptr, rm.data(), 3, untouched.data(), nullptr, 1), GPCOMP_INVALID_HANDLE);
  EXPECT_EQ(gpcomp_predict_batch(handle, rm.data(), 0, untouched.data(), nullptr, 1), GPCOMP_OK);
  EXPECT_STREQ(gpcomp_status_message(GPCOMP_OUT_OF_MEMORY), "out of memory for the batch's work buffers");
  gpcomp_model_free(handle);
}

}  // namespace
