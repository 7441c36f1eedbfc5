// The training region a model records (model.hpp, training_region.hpp): nearest-input distances
// against a brute-force loop (exact and sparse models), its edge, the split of an evaluation into
// rows inside and outside it, and its round trip through the model file.
#include "gpcomp/train/training_region.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "gpcomp/runtime/error.hpp"
#include "gpcomp/runtime/model_io.hpp"
#include "gpcomp/train/dataset.hpp"
#include "gpcomp/train/evaluation.hpp"
#include "gpcomp/train/fit.hpp"
#include "gpcomp/train/standardization.hpp"
#include "test_support.hpp"

namespace gpcomp::train {
using runtime::Model;
using runtime::ModelLoadOptions;
using runtime::TrainingRegion;
using runtime::load_model;
using runtime::model_from_json;
using runtime::model_to_json;
using runtime::save_model;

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

// min_j |z - s_j| by a plain loop, skipping row `skip` of s.
double nearest(const VectorXd& z, const MatrixXd& s, Index skip = -1) {
  double best = std::numeric_limits<double>::infinity();
  for (Index j = 0; j < s.rows(); ++j) {
    if (j != skip) best = std::min(best, (s.row(j).transpose() - z).norm());
  }
  return best;
}

TEST(TrainingRegion, DistancesAreToTheNearestStoredInput) {
  const MatrixXd x = correlated_inputs(300, 3);
  const MatrixXd y = x.col(0);
  const Dataset data = make_dataset(x, y, {"a", "b", "c"}, {"y"});
  const MatrixXd points = 2.0 * test_support::random_normal(7, 3, 8);
  for (const char* method : {"exact", "vfe"}) {
    SCOPED_TRACE(method);
    FitOptions options;
    options.optimizer.name = "none";
    options.method = method_from_name(method);
    options.inducing = 40;
    const Model model = fit_gp(data, options).model;
    ASSERT_TRUE(model.training_region.recorded);
    const bool exact = std::string(method) == "exact";
    const MatrixXd stored = exact ? model.training_inputs : model.outputs[0].inducing_inputs;
    const MatrixXd z = standardize(x, model.input_standardization);
    // The edge: the 95th percentile (nearest rank: the 285th of 300) of the training rows'
    // distances (to their nearest other row when exact).
    std::vector<double> own(static_cast<std::size_t>(z.rows()));
    for (Index i = 0; i < z.rows(); ++i) own[static_cast<std::size_t>(i)] = nearest(z.row(i).transpose(), stored, exact ? i : -1);
    std::sort(own.begin(), own.end());
    ASSERT_EQ(training_region_rank(300), 284);
    EXPECT_NEAR(model.training_region.max_distance, own[284], 1e-9 * own[284]);
    const VectorXd d = training_region_distances(model, points);
    for (Index i = 0; i < points.rows(); ++i) EXPECT_NEAR(d[i], nearest(points.row(i).transpose(), stored), 1e-9) << i;
  }
}

TEST(TrainingRegion, AnEvaluationSplitsItsRowsAtTheRegionsEdge) {
  const MatrixXd x = correlated_inputs(150, 5);
  MatrixXd y(150, 1);
  y.col(0) = x.col(0).array().sin() + 0.1 * x.col(2).array();
  FitOptions options;
  options.restarts = 0;
  const FitResult fit = fit_gp(make_dataset(x, y, {"a", "b", "c"}, {"y"}), options);
  ASSERT_TRUE(fit.model.training_region.recorded);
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
  EXPECT_TRUE(loaded->training_region.recorded);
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
  // Files without one (before it was stored) still load, with no region.
  document = model_to_json(model);
  document.erase("training_region");
  EXPECT_FALSE(model_from_json(document, "old.json", unchecked).training_region.recorded);
}

}  // namespace
}  // namespace gpcomp::train
