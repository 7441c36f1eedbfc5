#include "gpcomp/train/inducing.hpp"

#include <algorithm>
#include <limits>
#include <numeric>
#include <random>

#include "gpcomp/runtime/error.hpp"

namespace gpcomp::train {
namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

// Uniform in [0, 1) from the top 53 bits: the same on every platform.
double unit_uniform(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

void check_count(Index n, Index m) {
  if (m < 1 || m > n) {
    throw Error(ErrorCode::bad_parameter, "cannot choose " + std::to_string(m) + " of " + std::to_string(n) +
                                              " rows (need 1 <= M <= N)");
  }
}

// Index drawn with probability proportional to weights (not all zero: then uniform).
Index draw_weighted(const VectorXd& weights, std::mt19937_64& rng) {
  const double total = weights.sum();
  if (!(total > 0.0)) return static_cast<Index>(unit_uniform(rng) * static_cast<double>(weights.size()));
  const double target = unit_uniform(rng) * total;
  double running = 0.0;
  for (Index i = 0; i < weights.size(); ++i) {
    running += weights[i];
    if (running > target) return i;
  }
  return weights.size() - 1;
}

// Squared distances from every row of z to one point.
void distances_to(const MatrixXd& z, const Eigen::RowVectorXd& point, VectorXd& out) {
  out = (z.rowwise() - point).rowwise().squaredNorm();
}

}  // namespace

MatrixXd select_rows(const MatrixXd& z, const std::vector<Index>& rows) {
  MatrixXd out(static_cast<Index>(rows.size()), z.cols());
  for (std::size_t i = 0; i < rows.size(); ++i) out.row(static_cast<Index>(i)) = z.row(rows[i]);
  return out;
}

std::vector<Index> random_subset(Index n, Index m, std::uint64_t seed) {
  check_count(n, m);
  std::mt19937_64 rng(seed);
  std::vector<Index> all(static_cast<std::size_t>(n));
  std::iota(all.begin(), all.end(), Index{0});
  // Partial Fisher-Yates with our own uniform draws (std::shuffle differs between libraries).
  for (Index i = 0; i < m; ++i) {
    const Index j = i + static_cast<Index>(unit_uniform(rng) * static_cast<double>(n - i));
    std::swap(all[static_cast<std::size_t>(i)], all[static_cast<std::size_t>(std::min(j, n - 1))]);
  }
  std::vector<Index> chosen(all.begin(), all.begin() + m);
  std::sort(chosen.begin(), chosen.end());
  return chosen;
}

std::vector<Index> greedy_subset(const MatrixXd& z, Index m, std::uint64_t seed) {
  check_count(z.rows(), m);
  std::mt19937_64 rng(seed);
  std::vector<Index> chosen{static_cast<Index>(unit_uniform(rng) * static_cast<double>(z.rows()))};
  VectorXd nearest, d;
  distances_to(z, z.row(chosen[0]), nearest);
  while (static_cast<Index>(chosen.size()) < m) {
    Index far = 0;
    nearest.maxCoeff(&far);  // first maximum: deterministic
    chosen.push_back(far);
    distances_to(z, z.row(far), d);
    nearest = nearest.cwiseMin(d);
  }
  std::sort(chosen.begin(), chosen.end());
  return chosen;
}

MatrixXd kmeans_inducing(const MatrixXd& z, Index m, std::uint64_t seed, int iterations) {
  check_count(z.rows(), m);
  const Index n = z.rows(), d = z.cols();
  std::mt19937_64 rng(seed);
  MatrixXd centres(m, d);
  VectorXd nearest, dist;
  centres.row(0) = z.row(static_cast<Index>(unit_uniform(rng) * static_cast<double>(n)));
  distances_to(z, centres.row(0), nearest);
  for (Index c = 1; c < m; ++c) {
    centres.row(c) = z.row(draw_weighted(nearest, rng));
    distances_to(z, centres.row(c), dist);
    nearest = nearest.cwiseMin(dist);
  }
  // Lloyd steps, assignments by blocks: |z|^2 - 2 z.c + |c|^2 from one matrix product.
  constexpr Index kBlock = 1024;
  std::vector<Index> assignment(static_cast<std::size_t>(n), 0);
  for (int it = 0; it < iterations; ++it) {
    const VectorXd centre_norms = centres.rowwise().squaredNorm();
    for (Index r0 = 0; r0 < n; r0 += kBlock) {
      const Index nb = std::min(kBlock, n - r0);
      MatrixXd scores = -2.0 * centres * z.middleRows(r0, nb).transpose();  // m x nb
      scores.colwise() += centre_norms;
      for (Index j = 0; j < nb; ++j) {
        Index best = 0;
        scores.col(j).minCoeff(&best);
        assignment[static_cast<std::size_t>(r0 + j)] = best;
      }
    }
    MatrixXd sums = MatrixXd::Zero(m, d);
    VectorXd counts = VectorXd::Zero(m);
    for (Index i = 0; i < n; ++i) {
      const Index a = assignment[static_cast<std::size_t>(i)];
      sums.row(a) += z.row(i);
      counts[a] += 1.0;
    }
    for (Index c = 0; c < m; ++c) {
      if (counts[c] > 0.0) centres.row(c) = sums.row(c) / counts[c];  // an empty cluster keeps its centre
    }
  }
  return centres;
}

}  // namespace gpcomp::train
