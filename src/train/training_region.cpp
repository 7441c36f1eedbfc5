#include "gpcomp/train/training_region.hpp"

#include <Eigen/Cholesky>

#include "gpcomp/runtime/error.hpp"

namespace gpcomp::train {

TrainingRegion make_training_region(const Eigen::Ref<const Eigen::MatrixXd>& z) {
  if (z.rows() < 1) throw Error(ErrorCode::too_few_rows, "training region: no rows");
  Eigen::MatrixXd r = (z.transpose() * z) / static_cast<double>(z.rows());
  r.diagonal().array() += 1e-9;
  const Eigen::LLT<Eigen::MatrixXd> llt(r);
  if (llt.info() != Eigen::Success) throw Error(ErrorCode::numerical, "training region: the input correlation is not positive definite");
  TrainingRegion region;
  region.cholesky = llt.matrixL();
  region.max_distance = training_region_distances(region, z).maxCoeff();
  return region;
}

Eigen::VectorXd training_region_distances(const TrainingRegion& region, const Eigen::Ref<const Eigen::MatrixXd>& z) {
  Eigen::MatrixXd scaled = z.transpose();  // d x rows
  region.cholesky.triangularView<Eigen::Lower>().solveInPlace(scaled);
  return scaled.colwise().norm().transpose();
}

}  // namespace gpcomp::train
