// The training region of a model's inputs (gpcomp::TrainingRegion in model.hpp): built by fit_gp
// from the standardised training inputs Z (N x d, columns of mean 0 and unit variance),
//   R = Z^T Z / N + 1e-9 I = L L^T   (the correlation; the ridge keeps a constant input from
//                                     making R singular),
//   d(z) = |L^-1 z|,  max_distance = max_i d(z_i),
// and used by the evaluation to tell test rows inside it (d <= max_distance) from those outside.
#pragma once

#include <Eigen/Core>

#include "gpcomp/runtime/model.hpp"

namespace gpcomp::train {

TrainingRegion make_training_region(const Eigen::Ref<const Eigen::MatrixXd>& z);

// d(z_i) for every row of z (standardised like the model's inputs).
Eigen::VectorXd training_region_distances(const TrainingRegion& region, const Eigen::Ref<const Eigen::MatrixXd>& z);

}  // namespace gpcomp::train
