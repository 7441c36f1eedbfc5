#include "gpcomp/train/training_region.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>

#include "gpcomp/runtime/error.hpp"

namespace gpcomp::train {
using runtime::Model;
using runtime::OutputModel;
using runtime::TrainingRegion;

namespace {

// S: the training rows, or every output's inducing inputs stacked.
Eigen::MatrixXd stored_inputs(const Model& model) {
  if (!model.sparse()) return model.training_inputs;
  Eigen::Index rows = 0;
  for (const OutputModel& o : model.outputs) rows += o.inducing_inputs.rows();
  Eigen::MatrixXd s(rows, model.input_dim());
  Eigen::Index at = 0;
  for (const OutputModel& o : model.outputs) {
    s.middleRows(at, o.inducing_inputs.rows()) = o.inducing_inputs;
    at += o.inducing_inputs.rows();
  }
  return s;
}

// Nearest distance from each row of z to the rows of s; with skip_same, row i of z skips row i
// of s (z is s). z's rows are rows first_row, first_row + 1, ... of all: the products run over
// blocks of all rows (a row's place in its block picks the matrix product's code path, and with
// it the last bits), whichever process holds them.
Eigen::VectorXd nearest_distances(const Eigen::Ref<const Eigen::MatrixXd>& z, const Eigen::MatrixXd& s, bool skip_same,
                                  Eigen::Index first_row = 0) {
  const Eigen::VectorXd s_norms = s.rowwise().squaredNorm();
  Eigen::VectorXd out(z.rows());
  constexpr Eigen::Index kBlock = 256;  // rows of z per product, to bound the scratch matrix
  for (Eigen::Index r0 = 0; r0 < z.rows();) {
    const Eigen::Index len = std::min(kBlock - (first_row + r0) % kBlock, z.rows() - r0);
    // |z - s|^2 = |z|^2 - 2 z.s + |s|^2, one matrix product per block.
    const Eigen::MatrixXd cross = z.middleRows(r0, len) * s.transpose();
    for (Eigen::Index i = 0; i < len; ++i) {
      const double z_norm = z.row(r0 + i).squaredNorm();
      double best = std::numeric_limits<double>::infinity();
      for (Eigen::Index j = 0; j < s.rows(); ++j) {
        if (skip_same && j == r0 + i) continue;
        best = std::min(best, z_norm - 2.0 * cross(i, j) + s_norms[j]);
      }
      out[r0 + i] = std::sqrt(std::max(0.0, best));
    }
    r0 += len;
  }
  return out;
}

// The k-th smallest (0-based) of every process's values, all finite and >= 0, without gathering
// them: non-negative doubles order as their bit patterns do, so bisection over the 64-bit
// patterns finds it exactly, with one collective count per bit.
double order_statistic(const Eigen::VectorXd& local, Eigen::Index k, const RowSplit& split) {
  const auto bits = [](double v) { return v > 0.0 ? std::bit_cast<std::uint64_t>(v) : std::uint64_t{0}; };
  Eigen::VectorXd low, high;
  column_range(local, split, low, high);
  std::uint64_t lo = bits(low[0]), hi = bits(high[0]);  // the answer lies in [lo, hi]
  while (lo < hi) {
    const std::uint64_t mid = lo + (hi - lo) / 2;
    Eigen::Index at_most = 0;
    for (const double v : local) at_most += bits(v) <= mid ? 1 : 0;
    if (split.total(at_most) > k) {
      hi = mid;
    } else {
      lo = mid + 1;
    }
  }
  return std::bit_cast<double>(lo);
}

}  // namespace

Eigen::Index training_region_rank(Eigen::Index rows) {
  const auto rank = static_cast<Eigen::Index>(std::ceil(kTrainingRegionQuantile * static_cast<double>(rows)));
  return std::clamp<Eigen::Index>(rank - 1, 0, rows - 1);
}

TrainingRegion make_training_region(const Model& model, const Eigen::Ref<const Eigen::MatrixXd>& fitted_rows) {
  return make_training_region(model, fitted_rows, single_process(), 0);
}

TrainingRegion make_training_region(const Model& model, const Eigen::Ref<const Eigen::MatrixXd>& fitted_rows,
                                    const RowSplit& split, Eigen::Index first_row) {
  const Eigen::MatrixXd s = stored_inputs(model);
  TrainingRegion region;
  region.recorded = true;
  const Eigen::Index rows = split.total(fitted_rows.rows());
  if (rows < 2 && !model.sparse()) return region;  // one row: the region is that point
  const Eigen::VectorXd d = nearest_distances(fitted_rows, s, !model.sparse(), first_row);
  if (!d.allFinite()) throw Error(ErrorCode::numerical, "training region: distances are not finite");
  region.max_distance = order_statistic(d, training_region_rank(rows), split);
  return region;
}

Eigen::VectorXd training_region_distances(const Model& model, const Eigen::Ref<const Eigen::MatrixXd>& z) {
  return nearest_distances(z, stored_inputs(model), false);
}

}  // namespace gpcomp::train
