// The training region a model records (model.hpp, training_region.hpp): the Mahalanobis distance
// against a dense computation, its edge, the split of an evaluation into rows inside and outside
// it, and its round trip through the model file.
#include "gpcomp/train/training_region.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include <nlohmann/json.hpp>

#include "gpcomp/runtime/error.hpp"
#include "gpcomp/runtime/model_io.hpp"
#include "gpcomp/train/dataset.hpp"
#include "gpcomp/train/evaluation.hpp"
#include "gpcomp/train/fit.hpp"
#include "gpcomp/train/standardization.hpp"
#include "test_support.hpp"

namespace gpcomp::train {
namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

// Correlated inputs: x1 follows x0, so the region is a tilted ellipse, not a box.
MatrixXd correlated_inputs(Index n, unsigned seed) {
  MatrixXd x = test_support::random_normal(n, 3, seed);
  x.col(1) = 0.9 * x.col(0) + 0.3 * x.col(1);
  x.col(2) = (2.0 * x.col(2).array() + 5.0).matrix();
  return x;
}

TEST(TrainingRegion, DistancesAreMahalanobisUnderTheTrainingCorrelation) {
  const MatrixXd z = standardize(correlated_inputs(200, 3), fit_standardization(correlated_inputs(200, 3)));
  const TrainingRegion region = make_training_region(z);
  const MatrixXd r = z.transpose() * z / 200.0 + 1e-9 * MatrixXd::Identity(3, 3);
  const MatrixXd r_inverse = r.inverse();
  MatrixXd points = test_support::random_normal(6, 3, 8);
  points.row(0) << 1.0, -1.0, 0.0;  // against the correlation: far in Mahalanobis terms
  const VectorXd d = training_region_distances(region, points);
  for (Index i = 0; i < points.rows(); ++i) {
    const VectorXd p = points.row(i).transpose();
    EXPECT_NEAR(d[i], std::sqrt(p.dot(r_inverse * p)), 1e-10) << "row " << i;
  }
  EXPECT_GT(d[0], 2.5 * points.row(0).norm());  // the tilted ellipse is thin across its axis
  const VectorXd training = training_region_distances(region, z);
  EXPECT_DOUBLE_EQ(region.max_distance, training.maxCoeff());
}

TEST(TrainingRegion, AnEvaluationSplitsItsRowsAtTheRegionsEdge) {
  const MatrixXd x = correlated_inputs(150, 5);
  MatrixXd y(150, 1);
  y.col(0) = x.col(0).array().sin() + 0.1 * x.col(2).array();
  FitOptions options;
  options.restarts = 0;
  const FitResult fit = fit_gp(make_dataset(x, y, {"a", "b", "c"}, {"y"}), options);
  ASSERT_TRUE(fit.model.training_region.recorded());
  const auto model = std::make_shared<const Model>(fit.model);

  // The training rows are all inside; rows far along the correlation's thin axis all outside.
  const ModelEvaluation on_training = evaluate(model, make_dataset(x, y, {"a", "b", "c"}, {"y"}));
  ASSERT_TRUE(on_training.region.has_value());
  EXPECT_EQ(on_training.region->rows_outside, 0);
  EXPECT_EQ(on_training.region->inside[0].count, 150u);
  EXPECT_EQ(on_training.region->outside[0].count, 0u);
  EXPECT_TRUE(std::isnan(on_training.region->outside[0].rmse));

  MatrixXd test(10, 3), truth(10, 1);
  for (Index i = 0; i < 10; ++i) {
    const double s = i < 4 ? 0.1 * static_cast<double>(i) : 3.0 + 0.2 * static_cast<double>(i);  // 4 near, 6 far
    test.row(i) << s, (i < 4 ? 0.9 * s : -s), 5.0;
    truth(i, 0) = std::sin(test(i, 0)) + 0.5;
  }
  const ModelEvaluation ev = evaluate(model, make_dataset(test, truth, {"a", "b", "c"}, {"y"}));
  ASSERT_TRUE(ev.region.has_value());
  EXPECT_EQ(ev.region->rows_outside, 6);
  EXPECT_EQ(ev.region->inside[0].count + ev.region->outside[0].count, 10u);
  for (Index i = 0; i < 10; ++i) EXPECT_EQ(ev.region->distances[i] > ev.region->max_distance, i >= 4) << "row " << i;
  // The parts' squared errors add up to the whole's.
  const double whole = ev.metrics[0].mse * 10.0;
  const double parts = ev.region->inside[0].mse * 4.0 + ev.region->outside[0].mse * 6.0;
  EXPECT_NEAR(parts, whole, 1e-9 * whole);
}

TEST(TrainingRegion, RoundTripsThroughTheModelFileAndBadOnesAreRefused) {
  const MatrixXd x = correlated_inputs(40, 7);
  const MatrixXd y = x.col(0);
  FitOptions options;
  options.optimizer.name = "none";
  const Model model = fit_gp(make_dataset(x, y, {"a", "b", "c"}, {"y"}), options).model;
  const std::string path = std::string(GPCOMP_BINARY_DIR) + "/tests/region_model.cbor";
  save_model(model, path);
  const std::shared_ptr<const Model> loaded = load_model(path);
  EXPECT_EQ(loaded->training_region.cholesky, model.training_region.cholesky);
  EXPECT_EQ(loaded->training_region.max_distance, model.training_region.max_distance);

  ModelLoadOptions unchecked;
  unchecked.verify_checksum = false;
  const auto refused = [&](nlohmann::json document, const std::string& expected) {
    try {
      model_from_json(document, "edited.json", unchecked);
      ADD_FAILURE() << "no error; expected " << expected;
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::bad_model);
      EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
    }
  };
  nlohmann::json document = model_to_json(model);
  document["training_region"]["definition"] = "box";
  refused(document, "training_region.definition 'box' is unknown");
  document = model_to_json(model);
  document["training_region"]["max_distance"] = -1.0;
  refused(document, "training_region.max_distance is negative");
  document = model_to_json(model);
  document["training_region"]["cholesky"]["n"] = 2;
  refused(document, "training_region.cholesky.n is 2, expected 3");
  // Files without one (before it was stored) still load, with no region.
  document = model_to_json(model);
  document.erase("training_region");
  EXPECT_FALSE(model_from_json(document, "old.json", unchecked).training_region.recorded());
}

}  // namespace
}  // namespace gpcomp::train
