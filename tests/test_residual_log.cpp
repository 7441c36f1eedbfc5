// Tests of the log -> residual step (gpcomp/dynamics/residual_log.hpp) on synthetic pendulum logs
// whose true residual is known in closed form.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include <Eigen/Core>

#include "gpcomp/dynamics/nominal_model.hpp"
#include "gpcomp/dynamics/residual_log.hpp"
#include "gpcomp/runtime/error.hpp"
#include "gpcomp/sim/pendulum.hpp"

namespace {

using namespace gpcomp::dynamics;
using gpcomp::ErrorCode;

const std::string pendulum_urdf = std::string(GPCOMP_TEST_DATA_DIR) + "/pendulum_nominal.urdf";

double q_of(double t) { return 0.4 * std::sin(2.0 * t) + 0.1 * std::sin(5.0 * t); }
double dq_of(double t) { return 0.8 * std::cos(2.0 * t) + 0.5 * std::cos(5.0 * t); }
double ddq_of(double t) { return -1.6 * std::sin(2.0 * t) - 2.5 * std::sin(5.0 * t); }

// A log t,q,dq,ddq,tau of the true pendulum following q_of, at 1 kHz, possibly in several runs
// (time restarting at 0).
LogColumns pendulum_log(int rows_per_run, int runs, bool with_time = true) {
  const gpcomp::sim::PendulumModel plant = gpcomp::sim::true_pendulum();
  LogColumns log;
  log.path = "log.csv";
  if (with_time) log.column_names.push_back("t");
  for (const char* n : {"q", "dq", "ddq", "tau"}) log.column_names.emplace_back(n);
  const Eigen::Index c0 = with_time ? 1 : 0;
  log.values.resize(rows_per_run * runs, c0 + 4);
  for (int r = 0; r < runs; ++r) {
    for (int k = 0; k < rows_per_run; ++k) {
      const Eigen::Index row = r * rows_per_run + k;
      const double t = 0.001 * k + 0.3 * r;  // each run covers another stretch of the motion
      if (with_time) log.values(row, 0) = 0.001 * k;
      log.values(row, c0) = q_of(t);
      log.values(row, c0 + 1) = dq_of(t);
      log.values(row, c0 + 2) = ddq_of(t);
      log.values(row, c0 + 3) = plant.inverse_dynamics(q_of(t), dq_of(t), ddq_of(t));
      log.line_numbers.push_back(static_cast<std::size_t>(row + 2));
    }
  }
  return log;
}

// Keeps only the named columns (as gp-residual would request them).
LogColumns select(const LogColumns& log, const std::vector<std::string>& names) {
  LogColumns out;
  out.path = log.path;
  out.column_names = names;
  out.line_numbers = log.line_numbers;
  out.values.resize(log.values.rows(), static_cast<Eigen::Index>(names.size()));
  for (std::size_t j = 0; j < names.size(); ++j) {
    const auto at = std::find(log.column_names.begin(), log.column_names.end(), names[j]) - log.column_names.begin();
    out.values.col(static_cast<Eigen::Index>(j)) = log.values.col(at);
  }
  return out;
}

double true_residual(double t) {
  return gpcomp::sim::pendulum_unmodelled_torque(gpcomp::sim::true_pendulum(), gpcomp::sim::nominal_pendulum(), q_of(t),
                                                 dq_of(t), ddq_of(t));
}

ResidualLogOptions options_q_tau() {
  ResidualLogOptions o;
  o.q = {"q"};
  o.tau = {"tau"};
  o.time = std::string(1, 't');  // not = "t": GCC 12 warns falsely (-Wrestrict)
  return o;
}

TEST(ResidualLog, WithEverythingLoggedTheResidualIsExact) {
  const auto model = UrdfChainModel::from_file(pendulum_urdf);
  ResidualLogOptions o = options_q_tau();
  o.dq = {"dq"};
  o.ddq = {"ddq"};
  const LogColumns log = select(pendulum_log(200, 1), required_columns(o));
  const ResidualTable table = build_residuals(log, o, *model);
  EXPECT_EQ(table.table.column_names, (std::vector<std::string>{"t", "q_hinge", "dq_hinge", "ddq_hinge", "residual_hinge"}));
  EXPECT_FALSE(table.derived_dq);
  EXPECT_FALSE(table.derived_ddq);
  for (Eigen::Index k = 0; k < table.table.values.rows(); ++k) EXPECT_NEAR(table.table.values(k, 4), true_residual(0.001 * k), 1e-9);
}

TEST(ResidualLog, FromPositionsAndTorquesOnlyTheDerivedResidualIsClose) {
  const auto model = UrdfChainModel::from_file(pendulum_urdf);
  for (const char* spec : {"central", "savgol:11:3"}) {
    ResidualLogOptions o = options_q_tau();
    o.differentiation = DifferentiationMethod::parse(spec);
    const LogColumns log = select(pendulum_log(1000, 1), required_columns(o));
    const ResidualTable table = build_residuals(log, o, *model);
    EXPECT_TRUE(table.derived_dq && table.derived_ddq);
    double worst = 0.0, worst_ddq = 0.0;
    for (Eigen::Index k = 0; k < table.table.values.rows(); ++k) {
      worst = std::max(worst, std::abs(table.table.values(k, 4) - true_residual(0.001 * k)));
      worst_ddq = std::max(worst_ddq, std::abs(table.table.values(k, 3) - ddq_of(0.001 * k)));
    }
    // Truncation error of the stencils (no noise): O(h) at the one-sided ends, O(h^2) inside.
    EXPECT_LT(worst_ddq, 0.1) << spec;
    EXPECT_LT(worst, 0.02) << spec;
  }
}

TEST(ResidualLog, ATimeRestartStartsANewRunAndAddsTheTrajectoryColumn) {
  const auto model = UrdfChainModel::from_file(pendulum_urdf);
  const ResidualLogOptions o = options_q_tau();
  const ResidualTable table = build_residuals(select(pendulum_log(100, 3), required_columns(o)), o, *model);
  EXPECT_EQ(table.runs, 3);
  ASSERT_EQ(table.table.column_names.back(), "trajectory");
  for (Eigen::Index k = 0; k < 300; ++k) EXPECT_EQ(table.table.values(k, table.table.values.cols() - 1), static_cast<double>(k / 100));
  // Differentiated per run: no stencil spans two runs, so the first rows of run 2 stay accurate.
  EXPECT_NEAR(table.table.values(200, 4), true_residual(0.6), 0.05);
}

TEST(ResidualLog, TrimLeavesOutTheEndsOfEveryRun) {
  const auto model = UrdfChainModel::from_file(pendulum_urdf);
  ResidualLogOptions o = options_q_tau();
  o.trim = 10;
  const ResidualTable table = build_residuals(select(pendulum_log(100, 3), required_columns(o)), o, *model);
  ASSERT_EQ(table.table.values.rows(), 3 * 80);
  EXPECT_DOUBLE_EQ(table.table.values(0, 0), 0.010);
  EXPECT_DOUBLE_EQ(table.table.values(79, 0), 0.089);
  EXPECT_DOUBLE_EQ(table.table.values(80, 0), 0.010);
  EXPECT_EQ(table.table.values(80, table.table.values.cols() - 1), 1.0);
  o.trim = 50;
  EXPECT_THROW(build_residuals(select(pendulum_log(100, 3), required_columns(o)), o, *model), gpcomp::Error);
}

TEST(ResidualLog, ARunColumnSplitsWithAFixedStep) {
  const auto model = UrdfChainModel::from_file(pendulum_urdf);
  LogColumns log = pendulum_log(50, 2, /*with_time=*/false);
  log.column_names.insert(log.column_names.begin(), "run");
  Eigen::MatrixXd values(log.values.rows(), log.values.cols() + 1);
  values.col(0).head(50).setConstant(7.0);
  values.col(0).tail(50).setConstant(3.0);
  values.rightCols(log.values.cols()) = log.values;
  log.values = values;
  ResidualLogOptions o = options_q_tau();
  o.time.clear();
  o.dt = 0.001;
  o.run = "run";
  o.features = parse_features("q,ddq");
  const ResidualTable table = build_residuals(select(log, required_columns(o)), o, *model);
  EXPECT_EQ(table.runs, 2);
  EXPECT_EQ(table.table.column_names, (std::vector<std::string>{"t", "q_hinge", "ddq_hinge", "residual_hinge", "trajectory"}));
  EXPECT_DOUBLE_EQ(table.table.values(50, 0), 0.0);  // time restarts with each run
  EXPECT_EQ(table.table.values(49, 4), 0.0);
  EXPECT_EQ(table.table.values(50, 4), 1.0);
}

std::string message_of(const LogColumns& log, const ResidualLogOptions& o, ErrorCode expected) {
  const auto model = UrdfChainModel::from_file(pendulum_urdf);
  try {
    build_residuals(log, o, *model);
  } catch (const gpcomp::Error& e) {
    EXPECT_EQ(e.code(), expected) << e.what();
    return e.what();
  }
  ADD_FAILURE() << "no error";
  return {};
}

TEST(ResidualLogErrors, TimeMustIncreaseWithoutGapsAndTheLineIsNamed) {
  const ResidualLogOptions o = options_q_tau();
  LogColumns log = select(pendulum_log(100, 1), required_columns(o));
  log.values(40, 0) = log.values(39, 0);  // row 40 is line 42
  EXPECT_NE(message_of(log, o, ErrorCode::bad_time).find("log.csv:42: time "), std::string::npos);
  EXPECT_NE(message_of(log, o, ErrorCode::bad_time).find(" repeats the time of line 41"), std::string::npos);
  log = select(pendulum_log(100, 1), required_columns(o));
  log.values(40, 0) = 0.0385;
  EXPECT_NE(message_of(log, o, ErrorCode::bad_time).find("log.csv:42: time goes backwards, 0.0385 after "),
            std::string::npos);
  log = select(pendulum_log(100, 1), required_columns(o));
  for (Eigen::Index k = 40; k < 100; ++k) log.values(k, 0) += 0.01;
  EXPECT_NE(message_of(log, o, ErrorCode::bad_time).find("log.csv:42: gap in the log"), std::string::npos);
}

TEST(ResidualLogErrors, ColumnCountsMustMatchTheJoints) {
  ResidualLogOptions o = options_q_tau();
  o.q = {"q", "dq"};
  const auto model = UrdfChainModel::from_file(pendulum_urdf);
  try {
    check_options(o, *model);
    ADD_FAILURE() << "no error";
  } catch (const gpcomp::Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::usage);
    EXPECT_NE(std::string(e.what()).find("ResidualLogOptions::q names 2 columns (q, dq), but the chain has 1 joint (hinge)"), std::string::npos)
        << e.what();
  }
}

TEST(ResidualLogErrors, ARunTooShortForTheFilter) {
  ResidualLogOptions o = options_q_tau();
  o.differentiation = DifferentiationMethod::parse("savgol:21:3");
  LogColumns log = select(pendulum_log(100, 1), required_columns(o));
  for (Eigen::Index k = 90; k < 100; ++k) log.values(k, 0) = 0.001 * static_cast<double>(k - 90);  // a second run of 10 rows
  EXPECT_NE(message_of(log, o, ErrorCode::too_few_rows).find("log.csv:92-101: run 1 has 10 rows"), std::string::npos);
}

// A finite position of 1e300 between ordinary ones differentiates to dq = 5e302 beside it, whose
// square overflows in the model's Coriolis term: refused at the first such row with the column,
// never written out as NaN.
TEST(ResidualLogErrors, ValuesThatOverflowAreRefusedByLineAndColumn) {
  const ResidualLogOptions o = options_q_tau();
  LogColumns log = select(pendulum_log(100, 1), required_columns(o));
  log.values(60, 1) = 1e300;  // row 60 is line 62; the central difference reaches rows 59 to 61
  const std::string message = message_of(log, o, ErrorCode::non_finite);
  EXPECT_TRUE(message.starts_with("log.csv:61: residual_hinge is not finite (")) << message;
  EXPECT_NE(message.find("overflow"), std::string::npos) << message;
}

}  // namespace
