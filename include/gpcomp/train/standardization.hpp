// Fitting z-score standardisations (the struct itself is in runtime/model.hpp).
//
// mean = column mean, scale = population standard deviation (ddof = 0, as scikit-learn's
// StandardScaler and normalize_y), summed by row groups (row_split.hpp) so that a fit split over
// processes standardises bit for bit as one process does. A constant column gets scale 1, so it standardises to zeros
// instead of dividing by zero.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "gpcomp/runtime/model.hpp"
#include "gpcomp/train/row_split.hpp"

namespace gpcomp::train {

// constant_columns, if given, receives the indices of columns with zero spread.
runtime::Standardization fit_standardization(const Eigen::Ref<const Eigen::MatrixXd>& data,
                                             std::vector<Eigen::Index>* constant_columns = nullptr);
// The same from moments already formed (column_moments, with a fit's block_rows and RowSplit).
runtime::Standardization fit_standardization(const ColumnMoments& moments, std::vector<Eigen::Index>* constant_columns = nullptr);

// (data - mean) / scale, row by row.
Eigen::MatrixXd standardize(const Eigen::Ref<const Eigen::MatrixXd>& data, const runtime::Standardization& s);

}  // namespace gpcomp::train
