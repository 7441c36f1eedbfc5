// Scoring a frozen model on a dataset: the one implementation behind gp-eval and the held-out
// folds of cross-validation.
//
// Every row of data.inputs is predicted through gpcomp::runtime::Predictor::predict_batch with VarianceKind::observation
// (the variance of a noisy measurement, which is what measured targets scatter with), and each
// output is scored against data.outputs with compute_output_metrics (metrics.hpp). MSLL's trivial
// model is, per output, `training[o]` when given, else the model's own training moments
// (target_mean, target_scale^2). A model without variances gets means only, the metrics that
// need a standard deviation are NaN, and a note says so.
//
// When the model records its training region (model.hpp), the rows are also split into inside
// and outside it and each part is scored alone (`region`), so that a model whose intervals are
// too narrow away from its data shows it.
//
// Thread-safe: evaluate builds its own Predictor; the model is shared read-only.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "gpcomp/train/dataset.hpp"
#include "gpcomp/train/metrics.hpp"
#include "gpcomp/runtime/model.hpp"

namespace gpcomp::train {

struct RegionSplit {
  Eigen::VectorXd distances;  // d(z) per row: to the nearest stored input (training_region.hpp)
  double max_distance = 0.0;  // the region's edge
  Eigen::Index rows_outside = 0;
  // Per output, the metrics of the rows inside and outside; count 0 (and NaN) for an empty part.
  std::vector<OutputMetrics> inside, outside;
};

struct ModelEvaluation {
  Eigen::MatrixXd means;  // rows x outputs, user units
  Eigen::MatrixXd stds;   // rows x outputs, of a new observation; empty without variances
  std::vector<OutputMetrics> metrics;  // per output, in the model's order
  std::vector<std::string> notes;      // what was left out, and why
  std::optional<RegionSplit> region;   // when the model records its training region
};

// data's input and output names must be the model's, in its order (gpcomp::Error(usage)
// otherwise); `training` is empty or has one entry per output. Throws gpcomp::Error(numerical)
// if a prediction fails, and what compute_output_metrics throws. threads: the batch prediction's
// (Predictor::predict_batch; 0: all hardware threads); the results do not depend on it.
ModelEvaluation evaluate(const std::shared_ptr<const runtime::Model>& model, const Dataset& data,
                         const std::vector<TrainingMoments>& training = {}, int threads = 1);

}  // namespace gpcomp::train
