// Random test inputs shared by the benchmarks: one definition, so that two benchmarks seeded alike
// draw the same matrices.
#pragma once

#include <random>

#include <Eigen/Core>

namespace gpcomp::bench {

// rows x cols standard normal draws, filled row by row.
inline Eigen::MatrixXd random_normal(Eigen::Index rows, Eigen::Index cols, std::mt19937_64& rng) {
  std::normal_distribution<double> normal;
  Eigen::MatrixXd m(rows, cols);
  for (Eigen::Index i = 0; i < rows; ++i)
    for (Eigen::Index k = 0; k < cols; ++k) m(i, k) = normal(rng);
  return m;
}

}  // namespace gpcomp::bench
