#include "gpcomp/train/standardization.hpp"

#include <cmath>

namespace gpcomp::train {
using runtime::Standardization;


Standardization fit_standardization(const Eigen::Ref<const Eigen::MatrixXd>& data,
                                    std::vector<Eigen::Index>* constant_columns) {
  return fit_standardization(column_moments(data, kDefaultBlockRows), constant_columns);
}

Standardization fit_standardization(const ColumnMoments& moments, std::vector<Eigen::Index>* constant_columns) {
  Standardization s;
  s.mean = moments.mean;
  s.scale.resize(s.mean.size());
  for (Eigen::Index k = 0; k < s.mean.size(); ++k) {
    const double sd = std::sqrt(moments.variance[k]);
    // A spread at rounding level of the mean is no spread: treat the column as constant.
    const bool constant = !(sd > 1e-12 * std::max(1.0, std::abs(s.mean[k])));
    s.scale[k] = constant ? 1.0 : sd;
    if (constant && constant_columns) constant_columns->push_back(k);
  }
  return s;
}

Eigen::MatrixXd standardize(const Eigen::Ref<const Eigen::MatrixXd>& data, const Standardization& s) {
  return (data.rowwise() - s.mean.transpose()).array().rowwise() / s.scale.transpose().array();
}

}  // namespace gpcomp::train
