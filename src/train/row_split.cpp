#include "gpcomp/train/row_split.hpp"

#include <algorithm>
#include <limits>
#include <string>

#include "gpcomp/runtime/error.hpp"

namespace gpcomp::train {
namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

// At least 8 groups (the threads of a workstation), and about 64 blocks each beyond 512 blocks,
// so that processes of a large job still get whole groups to share.
constexpr Index kMinimumGroups = 8;
constexpr Index kBlocksPerGroup = 64;

class SingleProcess final : public RowSplit {
 public:
  int process() const override { return 0; }
  int processes() const override { return 1; }
  Index total(Index local) const override { return local; }
  VectorXd sum_groups(const Eigen::Ref<const MatrixXd>& partials, int) const override {
    VectorXd sum = partials.cols() > 0 ? VectorXd(partials.col(0)) : VectorXd::Zero(partials.rows());
    for (Index g = 1; g < partials.cols(); ++g) sum += partials.col(g);
    return sum;
  }
  void min_max(VectorXd&, VectorXd&) const override {}
  MatrixXd gather_rows(const Eigen::Ref<const MatrixXd>& local) const override { return local; }
  void broadcast(Eigen::Ref<MatrixXd>) const override {}
};

// Per-group column sums of f(row block), one column per group held.
template <class Term>
MatrixXd group_column_sums(const Eigen::Ref<const MatrixXd>& local, const RowGroups& rg, const GroupRange& own,
                           Term&& term) {
  MatrixXd partials = MatrixXd::Zero(local.cols(), own.count());
  for (int g = own.first; g < own.last; ++g) {
    auto sum = partials.col(g - own.first);
    for (Index b = rg.first_block(g); b < rg.first_block(g + 1); ++b) {
      const Index r0 = b * rg.block_rows, nb = std::min(rg.block_rows, rg.rows - r0);
      // A copy: laid out alike whichever process holds the block, so Eigen's vectorised sums
      // peel the same leading elements for alignment (a direct block would not be).
      const MatrixXd block = local.middleRows(r0 - own.first_row, nb);
      sum += term(block).colwise().sum().transpose();
    }
  }
  return partials;
}

}  // namespace

RowGroups row_groups(Index rows, Index block_rows) {
  if (block_rows < 1) throw Error(ErrorCode::usage, "row groups: block_rows must be at least 1");
  RowGroups rg;
  rg.rows = std::max<Index>(0, rows);
  rg.block_rows = block_rows;
  rg.blocks = (rg.rows + block_rows - 1) / block_rows;
  rg.groups = static_cast<int>(std::min(rg.blocks, std::max(kMinimumGroups, rg.blocks / kBlocksPerGroup)));
  return rg;
}

GroupRange owned_groups(const RowGroups& rg, int process, int processes) {
  GroupRange own;
  const auto g = static_cast<Index>(rg.groups);
  own.first = static_cast<int>(g * process / processes);
  own.last = static_cast<int>(g * (process + 1) / processes);
  own.first_row = rg.groups > 0 ? rg.first_row(own.first) : 0;
  own.last_row = rg.groups > 0 ? rg.first_row(own.last) : 0;
  return own;
}

void check_process_count(const RowGroups& rg, int processes) {
  if (rg.groups < processes) {
    throw Error(ErrorCode::usage, std::to_string(rg.rows) + " rows in blocks of " + std::to_string(rg.block_rows) + " make " +
                                      std::to_string(rg.groups) + " row groups, fewer than the " + std::to_string(processes) +
                                      " processes: run at most " + std::to_string(rg.groups) +
                                      " (or a smaller FitOptions::block_rows)");
  }
}

GroupRange held_groups(Index rows, Index block_rows, const RowSplit& split) {
  return owned_groups(row_groups(rows, block_rows), split.process(), split.processes());
}

const RowSplit& single_process() {
  static const SingleProcess instance;  // stateless
  return instance;
}

ColumnMoments column_moments(const Eigen::Ref<const MatrixXd>& local, Index block_rows, const RowSplit& split) {
  ColumnMoments moments;
  moments.rows = split.total(local.rows());
  const RowGroups rg = row_groups(moments.rows, block_rows);
  const GroupRange own = held_groups(moments.rows, block_rows, split);
  if (own.rows() != local.rows()) {
    throw Error(ErrorCode::bad_parameter, "column moments: this process holds " + std::to_string(local.rows()) +
                                              " rows, its row groups have " + std::to_string(own.rows()));
  }
  const double n = static_cast<double>(std::max<Index>(1, moments.rows));
  moments.mean = split.sum_groups(group_column_sums(local, rg, own, [](const auto& x) { return x; }), own.first) / n;
  const VectorXd& mean = moments.mean;
  moments.variance = split.sum_groups(group_column_sums(local, rg, own,
                                                        [&](const auto& x) {
                                                          return (x.rowwise() - mean.transpose()).array().square().matrix();
                                                        }),
                                      own.first) /
                     n;
  return moments;
}

void column_range(const Eigen::Ref<const MatrixXd>& local, const RowSplit& split, VectorXd& low, VectorXd& high) {
  constexpr double inf = std::numeric_limits<double>::infinity();
  low = VectorXd::Constant(local.cols(), inf);
  high = VectorXd::Constant(local.cols(), -inf);
  if (local.rows() > 0) {
    low = local.colwise().minCoeff().transpose();
    high = local.colwise().maxCoeff().transpose();
  }
  split.min_max(low, high);
}

}  // namespace gpcomp::train
