// Where a fit's training rows live, and how sums over them are formed.
//
// Rows are cut into blocks of `block_rows` and the blocks into G row groups that depend only on
// the row count N (row_groups): G = min(blocks, max(8, blocks / 64)). Every sum over rows that a
// fit forms (standardisation, the sparse objective and its gradient) is computed per group, from
// zero, block by block in row order, and the groups' partial sums are then added in group order:
//   total = ((p_0 + p_1) + p_2) + ... + p_{G-1}.
// Which thread or which process computed p_g does not enter the result, so a fit is bit-identical
// for any thread count and any process count.
//
// A RowSplit says which groups this process holds and combines what the processes computed. One
// process holding every row is single_process(); an MPI job (tools/common/mpi_row_split.hpp)
// gives process r of K the groups [G r / K, G (r + 1) / K) (owned_groups), i.e. a contiguous run
// of rows. The functions are collective: every process calls them in the same order with
// matching shapes. A RowSplit is owned by the caller, which keeps it alive while a fit uses it.
#pragma once

#include <algorithm>

#include <Eigen/Core>

namespace gpcomp::train {

struct RowGroups {
  Eigen::Index rows = 0;        // N
  Eigen::Index block_rows = 1;  // rows per block (the last block may be shorter)
  Eigen::Index blocks = 0;
  int groups = 0;               // G; 0 only when N = 0

  Eigen::Index first_block(int group) const { return blocks * group / groups; }
  Eigen::Index first_row(int group) const { return std::min(rows, first_block(group) * block_rows); }
};

// FitOptions::block_rows' and SparseGpOptions::block_rows' default.
inline constexpr Eigen::Index kDefaultBlockRows = 256;

// block_rows < 1 is a usage error.
RowGroups row_groups(Eigen::Index rows, Eigen::Index block_rows);

// The groups [first, last) of process `process` of `processes`, and their rows.
struct GroupRange {
  int first = 0, last = 0;
  Eigen::Index first_row = 0, last_row = 0;
  int count() const { return last - first; }
  Eigen::Index rows() const { return last_row - first_row; }
};
GroupRange owned_groups(const RowGroups& groups, int process, int processes);

// Usage error when the groups are fewer than the processes (a process would hold no rows).
void check_process_count(const RowGroups& groups, int processes);

class RowSplit {
 public:
  virtual ~RowSplit() = default;
  virtual int process() const = 0;    // 0 .. processes() - 1
  virtual int processes() const = 0;  // K

  // Sum of every process's count.
  virtual Eigen::Index total(Eigen::Index local) const = 0;

  // partials: one column per group this process holds, groups first_group, first_group + 1, ...
  // Returns, on every process, the sum over all groups' columns added in group order.
  virtual Eigen::VectorXd sum_groups(const Eigen::Ref<const Eigen::MatrixXd>& partials, int first_group) const = 0;

  // Element-wise minimum and maximum over the processes, in place.
  virtual void min_max(Eigen::VectorXd& low, Eigen::VectorXd& high) const = 0;

  // Every process's rows (same column count), stacked in process order, on every process.
  virtual Eigen::MatrixXd gather_rows(const Eigen::Ref<const Eigen::MatrixXd>& local) const = 0;

  // Process 0's values into every process's `values` (same shape everywhere).
  virtual void broadcast(Eigen::Ref<Eigen::MatrixXd> values) const = 0;
};

// All rows in this process. Thread-safe (it holds nothing).
const RowSplit& single_process();

// The groups (and rows) of N = `rows` that this process of `split` holds.
GroupRange held_groups(Eigen::Index rows, Eigen::Index block_rows, const RowSplit& split);

// Column means and population variances (ddof = 0) of the rows split by `split`, each sum formed
// by row groups as above: a first pass for the means, a second for the centred squares.
struct ColumnMoments {
  Eigen::Index rows = 0;  // N over all processes
  Eigen::VectorXd mean, variance;
};
ColumnMoments column_moments(const Eigen::Ref<const Eigen::MatrixXd>& local_rows, Eigen::Index block_rows,
                             const RowSplit& split = single_process());

// Element-wise minimum and maximum of each column over every process's rows (+-infinity with no
// rows).
void column_range(const Eigen::Ref<const Eigen::MatrixXd>& local_rows, const RowSplit& split, Eigen::VectorXd& low,
                  Eigen::VectorXd& high);

}  // namespace gpcomp::train
