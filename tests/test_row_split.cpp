// Row groups and the one-process RowSplit (row_split.hpp). The group-order sums across MPI
// processes are checked end to end by tests/cli/gp_fit_mpi.sh (the same model bytes for any K).
#include "gpcomp/train/row_split.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

#include "gpcomp/runtime/error.hpp"
#include "gpcomp/train/fit.hpp"
#include "gpcomp/train/standardization.hpp"

namespace gpcomp::train {
using runtime::BasisFamily;
using runtime::ModelMethod;
using runtime::Standardization;

namespace {

TEST(RowGroups, DependOnlyOnTheRowCountAndTileTheBlocks) {
  EXPECT_EQ(row_groups(0, 256).groups, 0);
  EXPECT_EQ(row_groups(1, 256).groups, 1);
  EXPECT_EQ(row_groups(5 * 256, 256).groups, 5);               // fewer blocks than 8: a block each
  EXPECT_EQ(row_groups(1000000, 256).groups, 61);              // 3907 blocks / 64
  EXPECT_EQ(row_groups(100000000, 256).groups, 390625 / 64);   // 10^8 rows: 6103 groups
  EXPECT_THROW(row_groups(10, 0), Error);
  for (const Eigen::Index n : {1, 7, 255, 256, 257, 5000, 1000000}) {
    const RowGroups rg = row_groups(n, 256);
    EXPECT_EQ(rg.first_row(0), 0);
    EXPECT_EQ(rg.first_row(rg.groups), n);
    for (int g = 0; g < rg.groups; ++g) EXPECT_LT(rg.first_block(g), rg.first_block(g + 1)) << "empty group " << g;
    // Any process count up to G: contiguous, non-empty, covering every group once.
    for (int k = 1; k <= rg.groups; ++k) {
      int next = 0;
      for (int r = 0; r < k; ++r) {
        const GroupRange own = owned_groups(rg, r, k);
        EXPECT_EQ(own.first, next);
        EXPECT_GT(own.count(), 0) << n << " rows, process " << r << " of " << k;
        EXPECT_EQ(own.first_row, rg.first_row(own.first));
        next = own.last;
      }
      EXPECT_EQ(next, rg.groups);
    }
  }
}

TEST(RowGroups, AProcessWithoutGroupsIsAUsageError) {
  EXPECT_NO_THROW(check_process_count(row_groups(2000, 1000), 2));
  try {
    check_process_count(row_groups(2000, 1000), 3);
    ADD_FAILURE() << "3 processes on 2 row groups were accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::usage);
    EXPECT_NE(std::string(e.what()).find("make 2 row groups, fewer than the 3 processes"), std::string::npos) << e.what();
  }
  const GroupRange own = held_groups(2000, 1000, single_process());
  EXPECT_EQ(own.first, 0);
  EXPECT_EQ(own.rows(), 2000);
}

TEST(SplitOptions, OnlySparseLmlFitsWithoutRbdSplit) {
  FitOptions options;
  EXPECT_NO_THROW(check_split_options(options, 1));  // one process: anything
  EXPECT_THROW(check_split_options(options, 2), Error);  // auto: the method must be given
  options.method = ModelMethod::exact;
  EXPECT_THROW(check_split_options(options, 2), Error);
  options.method = ModelMethod::fitc;
  EXPECT_NO_THROW(check_split_options(options, 2));
  options.objective = FitOptions::Objective::loo;
  EXPECT_THROW(check_split_options(options, 2), Error);
  options.objective = FitOptions::Objective::lml;
  options.basis = BasisFamily::rbd;
  EXPECT_THROW(check_split_options(options, 2), Error);
  options.basis = BasisFamily::linear;
  EXPECT_NO_THROW(check_split_options(options, 2));
}

TEST(RowSplit, OneProcessSumsGroupsInOrder) {
  const RowSplit& one = single_process();
  EXPECT_EQ(one.processes(), 1);
  EXPECT_EQ(one.total(42), 42);
  Eigen::MatrixXd partials(2, 3);
  partials << 1e16, 1.0, 1.0,  //
      -1.0, 1e-17, 1.0;
  // ((1e16 + 1) + 1) is 1e16 in doubles, the other order would not be: the order is the groups'.
  const Eigen::VectorXd sum = one.sum_groups(partials, 0);
  EXPECT_EQ(sum[0], 1e16);
  EXPECT_NE(sum[0], 1e16 + (1.0 + 1.0));
  EXPECT_EQ(sum[1], (-1.0 + 1e-17) + 1.0);
  EXPECT_EQ(one.sum_groups(Eigen::MatrixXd(4, 0), 0), Eigen::VectorXd::Zero(4));
}

TEST(ColumnMoments, MatchTheTwoPassFormulaAndStandardise) {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::MatrixXd x(3001, 3);
  for (Eigen::Index i = 0; i < x.rows(); ++i) x.row(i) << 5.0 + 2.0 * normal(rng), -1e3 + normal(rng), 7.0;
  for (const Eigen::Index block : {1, 32, 256, 5000}) {
    const ColumnMoments m = column_moments(x, block);
    EXPECT_EQ(m.rows, x.rows());
    for (Eigen::Index k = 0; k < 3; ++k) {
      const double mean = x.col(k).mean();
      const double variance = (x.col(k).array() - mean).square().mean();
      EXPECT_NEAR(m.mean[k], mean, 1e-13 * (1.0 + std::abs(mean))) << "block " << block;
      EXPECT_NEAR(m.variance[k], variance, 1e-12 * (1.0 + variance)) << "block " << block;
    }
  }
  std::vector<Eigen::Index> constant;
  const Standardization s = fit_standardization(x, &constant);
  EXPECT_EQ(constant, std::vector<Eigen::Index>{2});
  EXPECT_EQ(s.scale[2], 1.0);
  const Eigen::MatrixXd z = standardize(x, s);
  EXPECT_NEAR(z.col(0).mean(), 0.0, 1e-12);
  EXPECT_NEAR(std::sqrt(z.col(1).squaredNorm() / static_cast<double>(z.rows())), 1.0, 1e-12);
}

TEST(ColumnRange, IsTheColumnsMinimumAndMaximum) {
  Eigen::MatrixXd x(3, 2);
  x << 1, -2,  //
      -3, 5,   //
      2, 0;
  Eigen::VectorXd low, high;
  column_range(x, single_process(), low, high);
  EXPECT_EQ(low, Eigen::Vector2d(-3, -2));
  EXPECT_EQ(high, Eigen::Vector2d(2, 5));
  column_range(Eigen::MatrixXd(0, 2), single_process(), low, high);
  EXPECT_TRUE(std::isinf(low[0]) && low[0] > 0 && std::isinf(high[1]) && high[1] < 0);
}

}  // namespace
}  // namespace gpcomp::train
