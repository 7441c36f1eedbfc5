// Choosing inducing inputs and data subsets for the sparse methods (sparse_gp.hpp, fit.hpp).
//
// All work on standardised inputs Z (N x d) and depend only on (Z, m, seed):
//   kmeans_inducing    k-means++ seeding (Arthur & Vassilvitskii 2007: each new centre drawn
//                      with probability proportional to its squared distance to the nearest
//                      centre so far), then `iterations` Lloyd steps; returns m x d centres.
//   random_subset      m distinct row indices, uniformly at random, in increasing order.
//   greedy_subset      farthest-point traversal: start from a random row, then repeatedly add
//                      the row farthest (Euclidean, standardised units) from the rows chosen so
//                      far. It covers the input region evenly, so rarely visited states (the
//                      ends of a trajectory, fast motions) are kept, which a random subset of a
//                      robot log, dominated by its slow common states, tends to drop.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace gpcomp::train {

Eigen::MatrixXd kmeans_inducing(const Eigen::MatrixXd& z, Eigen::Index m, std::uint64_t seed, int iterations = 10);
std::vector<Eigen::Index> random_subset(Eigen::Index n, Eigen::Index m, std::uint64_t seed);
std::vector<Eigen::Index> greedy_subset(const Eigen::MatrixXd& z, Eigen::Index m, std::uint64_t seed);

// Rows of z at the given indices.
Eigen::MatrixXd select_rows(const Eigen::MatrixXd& z, const std::vector<Eigen::Index>& rows);

}  // namespace gpcomp::train
