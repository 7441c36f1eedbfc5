#include "gpcomp/train/standardization.hpp"

#include <cmath>

namespace gpcomp::train {

Standardization fit_standardization(const Eigen::Ref<const Eigen::MatrixXd>& data,
                                    std::vector<Eigen::Index>* constant_columns) {
  Standardization s;
  const Eigen::Index n = data.rows();
  s.mean = data.colwise().mean().transpose();
  s.scale.resize(data.cols());
  for (Eigen::Index k = 0; k < data.cols(); ++k) {
    const double var = (data.col(k).array() - s.mean[k]).square().sum() / static_cast<double>(n);
    const double sd = std::sqrt(var);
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
