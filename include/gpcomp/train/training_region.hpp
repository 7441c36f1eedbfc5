// The training region of a model's inputs (gpcomp::runtime::TrainingRegion in model.hpp). With S the
// inputs the model stores (standardised: the training rows, or for fitc / vfe every output's
// inducing inputs) and Z the standardised rows it was fitted on,
//   d(z)         = min over s in S of |z - s|          (Euclidean, standardised units)
//   max_distance = the 95th percentile (nearest rank) of d(z_i) over the fitted rows z_i, with
//                  z_i itself left out of S for exact and sod models (whose S is Z), so that a
//                  training row is not at distance 0 from itself.
// A test row is outside when d > max_distance. A percentile, not the maximum: in 21 inputs one
// isolated row (a spike in a differentiated acceleration) lies far from all others and would
// put every test row inside. The distance follows the data's shape (a trajectory's tube, not
// its bounding ellipsoid); it is in z-scored units, so an input the GP ignores still counts.
#pragma once

#include <Eigen/Core>

#include "gpcomp/runtime/model.hpp"
#include "gpcomp/train/row_split.hpp"

namespace gpcomp::train {

inline constexpr double kTrainingRegionQuantile = 0.95;
// The 0-based index of that percentile among `rows` sorted distances.
Eigen::Index training_region_rank(Eigen::Index rows);

// From a model whose stored inputs are set, and the rows it was fitted on.
runtime::TrainingRegion make_training_region(const runtime::Model& model, const Eigen::Ref<const Eigen::MatrixXd>& fitted_rows);
// The same when the fitted rows are split over processes (row_split.hpp; collective): this
// process holds rows first_row, first_row + 1, ... of them.
runtime::TrainingRegion make_training_region(const runtime::Model& model, const Eigen::Ref<const Eigen::MatrixXd>& fitted_rows,
                                             const RowSplit& split, Eigen::Index first_row);

// d(z_i) for every row of z (standardised like the model's inputs). Cost: rows x |S| x d.
Eigen::VectorXd training_region_distances(const runtime::Model& model, const Eigen::Ref<const Eigen::MatrixXd>& z);

}  // namespace gpcomp::train
