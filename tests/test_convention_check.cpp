// The convention check (gpcomp/dynamics/convention_check.hpp) on torques made so on purpose:
// right, swapped, sign-flipped, in other units, delayed, with a bias that changes by run.
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "gpcomp/dynamics/convention_check.hpp"
#include "test_support.hpp"

namespace {

namespace dyn = gpcomp::dynamics;

const std::vector<std::string> kJoints = {"shoulder", "elbow"};
const std::vector<std::string> kColumns = {"tau_a", "tau_b"};
constexpr double kStep = 0.02;

// Two joints whose nominal torques differ in kind: u_1 = 8 sin(q_1) + 2 dq_1 (gravity and
// viscous), u_2 = 3 cos(q_2) - 1 + 0.5 ddq_2.
class TwoJoints final : public dyn::NominalModel {
 public:
  int dof() const override { return 2; }
  const std::vector<std::string>& joint_names() const override { return kJoints; }
  void inverse_dynamics(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& dq,
                        const Eigen::Ref<const Eigen::VectorXd>& ddq, Eigen::Ref<Eigen::VectorXd> tau) const override {
    tau[0] = 8.0 * std::sin(q[0]) + 2.0 * dq[0];
    tau[1] = 3.0 * std::cos(q[1]) - 1.0 + 0.5 * ddq[1];
  }
};
const TwoJoints kModel;

// Recomputes the nominal torques from the table's motion.
void renominal(dyn::ResidualTable& t) {
  Eigen::VectorXd u(2);
  for (Eigen::Index i = 0; i < t.q.rows(); ++i) {
    kModel.inverse_dynamics(t.q.row(i).transpose(), t.dq.row(i).transpose(), t.ddq.row(i).transpose(), u);
    t.nominal_torque.row(i) = u.transpose();
  }
}

// Two runs of 400 rows; measured torques = nominal + a small deterministic ripple (what a GP
// would learn).
dyn::ResidualTable table() {
  dyn::ResidualTable t;
  const Eigen::Index rows = 800;
  t.table.column_names = {"t"};
  t.table.values.resize(rows, 1);
  for (Eigen::MatrixXd* m : {&t.q, &t.dq, &t.ddq}) m->resize(rows, 2);
  for (Eigen::Index i = 0; i < rows; ++i) {
    const double time = static_cast<double>(i % 400) * kStep + (i < 400 ? 0.0 : 100.0);
    t.table.values(i, 0) = time;
    t.q(i, 0) = 1.2 * std::sin(1.3 * time);
    t.dq(i, 0) = 1.2 * 1.3 * std::cos(1.3 * time);
    t.ddq(i, 0) = -1.2 * 1.69 * std::sin(1.3 * time);
    t.q(i, 1) = 0.9 * std::cos(2.1 * time + 0.4);
    t.dq(i, 1) = -0.9 * 2.1 * std::sin(2.1 * time + 0.4);
    t.ddq(i, 1) = -0.9 * 4.41 * std::cos(2.1 * time + 0.4);
  }
  t.nominal_torque.resize(rows, 2);
  renominal(t);
  t.torque = t.nominal_torque;
  for (Eigen::Index i = 0; i < rows; ++i) t.torque(i, 0) += 0.2 * std::sin(31.0 * static_cast<double>(i) * kStep);
  t.run_begin = {0, 400};
  return t;
}

dyn::ResidualLogOptions log_options(std::vector<double> tau_scale = {}) {
  dyn::ResidualLogOptions log;
  log.q = {"q_a", "q_b"};
  log.tau = kColumns;
  log.tau_scale = std::move(tau_scale);
  return log;
}

// Whether one of the findings contains `text`.
::testing::AssertionResult said(const std::vector<std::string>& findings, const std::string& text) {
  for (const std::string& f : findings) {
    if (f.find(text) != std::string::npos) return ::testing::AssertionSuccess();
  }
  std::string all;
  for (const std::string& f : findings) all += "\n  " + f;
  return ::testing::AssertionFailure() << "no finding contains \"" << text << "\":" << all;
}

dyn::ConventionReport check(const dyn::ResidualTable& t, std::vector<double> tau_scale = {}) {
  return dyn::check_conventions(t, kModel, log_options(std::move(tau_scale)), dyn::ConventionCheckOptions{});
}

TEST(ConventionCheck, RightColumnsSayNothingAlarming) {
  const dyn::ConventionReport r = check(table());
  EXPECT_TRUE(r.explained);
  EXPECT_TRUE(r.advice.empty());
  for (const dyn::JointConvention& j : r.joints) {
    EXPECT_GT(j.r2, 0.99) << j.name;
    EXPECT_NEAR(j.gain, 1.0, 0.01) << j.name;
    EXPECT_EQ(j.best_column, j.torque_column);
    EXPECT_EQ(j.shift, 0);
    EXPECT_TRUE(j.findings.empty()) << j.findings.front();
  }
}

TEST(ConventionCheck, NamesASwappedPair) {
  dyn::ResidualTable t = table();
  t.torque.col(0).swap(t.torque.col(1));
  const dyn::ConventionReport r = check(t);
  EXPECT_FALSE(r.explained);
  EXPECT_EQ(r.joints[0].best_column, "tau_b");
  EXPECT_EQ(r.joints[1].best_column, "tau_a");
  EXPECT_TRUE(said(r.joints[0].findings, "tau_b explains it better"));
  ASSERT_EQ(r.advice.size(), 1u);
  EXPECT_EQ(r.advice[0], "try ResidualLogOptions::tau tau_b,tau_a");
  EXPECT_EQ(r.suggested_tau, (std::vector<std::string>{"tau_b", "tau_a"}));
  EXPECT_EQ(r.suggested_tau_scale, (std::vector<double>{1.0, 1.0}));
}

TEST(ConventionCheck, NamesAFlippedSign) {
  dyn::ResidualTable t = table();
  t.torque.col(1) *= -1.0;
  const dyn::ConventionReport r = check(t);
  EXPECT_TRUE(r.joints[0].explained);
  EXPECT_FALSE(r.joints[1].explained);
  EXPECT_LT(r.joints[1].r2, -1.0);
  EXPECT_NEAR(r.joints[1].gain, -1.0, 1e-12);
  EXPECT_TRUE(said(r.joints[1].findings, "with the sign flipped"));
  EXPECT_EQ(r.suggested_torque, table().torque);
  EXPECT_EQ(r.suggested_nominal_torque, t.nominal_torque);
  EXPECT_EQ(r.advice.at(0), "try ResidualLogOptions::tau_scale 1,-1");
  // A log already scaled by -1 on that joint (the table's torques carry it): the suggestion is the total.
  const dyn::ConventionReport again = check(t, {2.0, -1.0});
  EXPECT_EQ(again.suggested_tau_scale, (std::vector<double>{2.0, 1.0}));
  EXPECT_EQ(again.advice.at(0), "try ResidualLogOptions::tau_scale 2,1");
}

TEST(ConventionCheck, AColumnTwoJointsWouldTakeStaysWithItsOwnJoint) {
  // Joint 2's nominal torque follows joint 1's, joint 1's torque is flipped, joint 2's is noise:
  // both fit tau_a best. Joint 1 keeps it, and its sign is still suggested.
  dyn::ResidualTable t = table();
  t.nominal_torque.col(1) = 0.5 * t.nominal_torque.col(0);
  t.torque.col(0) = -t.nominal_torque.col(0);
  for (Eigen::Index i = 0; i < t.torque.rows(); ++i) t.torque(i, 1) = std::sin(1.7e3 * static_cast<double>(i));
  const dyn::ConventionReport r = check(t);
  EXPECT_EQ(r.joints[1].best_column, "tau_a");
  EXPECT_EQ(r.suggested_tau, (std::vector<std::string>{"tau_a", "tau_b"}));
  ASSERT_EQ(r.suggested_tau_scale.size(), 2u);
  EXPECT_EQ(r.suggested_tau_scale[0], -1.0);
  EXPECT_EQ(r.advice.at(0), "try ResidualLogOptions::tau_scale -1,1");
}

TEST(ConventionCheck, HintsAtUnits) {
  dyn::ResidualTable t = table();
  t.torque.col(0) *= 1000.0;  // mN m
  const dyn::ConventionReport r = check(t);
  EXPECT_FALSE(r.joints[0].explained);
  EXPECT_TRUE(said(r.joints[0].findings, "mN m rather than N m"));
  EXPECT_EQ(r.advice.at(0), "try ResidualLogOptions::tau_scale 0.001,1");
  t = table();
  t.torque.col(1) *= 50.0;  // a gear ratio
  EXPECT_TRUE(said(check(t).joints[1].findings, "a gear ratio or a motor constant"));
}

TEST(ConventionCheck, FindsADelayedTorque) {
  dyn::ResidualTable t = table();
  const Eigen::MatrixXd on_time = t.torque;
  // The torque 6 samples (120 ms) late in each run: y(r) = u(r - 6).
  for (Eigen::Index run : {0, 400}) {
    for (Eigen::Index r = 6; r < 400; ++r) t.torque(run + r, 0) = on_time(run + r - 6, 0);
  }
  const dyn::ConventionReport r = check(t);
  EXPECT_EQ(r.joints[0].shift, 6);
  EXPECT_NEAR(r.joints[0].shift_seconds, 6 * kStep, 1e-12);
  EXPECT_GT(r.joints[0].shift_r2, r.joints[0].fit_r2);
  EXPECT_TRUE(said(r.joints[0].findings, "120 ms after the motion"));
}

TEST(ConventionCheck, ReportsOffsetsByRun) {
  dyn::ResidualTable t = table();
  t.torque.col(1).tail(400).array() += 0.9;
  const dyn::ConventionReport r = check(t);
  ASSERT_EQ(r.joints[1].run_offsets.size(), 2u);
  EXPECT_NEAR(r.joints[1].run_offsets[0], 0.0, 1e-12);
  EXPECT_NEAR(r.joints[1].run_offsets[1], 0.9, 1e-12);
  EXPECT_TRUE(said(r.joints[1].findings, "changes between runs"));
  EXPECT_TRUE(r.joints[0].findings.empty());
}

TEST(ConventionCheck, NamesWholeJointsInAnotherOrder) {
  // The log's joint a is the URDF's elbow and b its shoulder: motion and torque swapped together,
  // so the nominal model (at the swapped motion) explains neither torque column.
  const dyn::ResidualTable right = table();
  dyn::ResidualTable t = right;
  for (Eigen::MatrixXd* m : {&t.q, &t.dq, &t.ddq, &t.torque}) m->col(0).swap(m->col(1));
  renominal(t);
  const dyn::ConventionReport r = check(t);
  EXPECT_FALSE(r.explained);
  ASSERT_EQ(r.advice.size(), 1u);
  EXPECT_EQ(r.advice[0], "the log's joints look like another order of the URDF's: try ResidualLogOptions::q q_b,q_a ResidualLogOptions::tau tau_b,tau_a");
  EXPECT_EQ(r.suggested_q, (std::vector<std::string>{"q_b", "q_a"}));
  EXPECT_TRUE(r.suggested_dq.empty());  // not logged
  EXPECT_EQ(r.suggested_tau, (std::vector<std::string>{"tau_b", "tau_a"}));
  // Under the suggestion, the torques (for the plots) are those of the log in the right order.
  EXPECT_EQ(r.suggested_torque, right.torque);
  EXPECT_EQ(r.suggested_nominal_torque, right.nominal_torque);
}

TEST(ConventionCheck, RefusesSizesThatDoNotMatch) {
  dyn::ResidualLogOptions log = log_options();
  log.tau = {"one"};
  gpcomp::test_support::error_message([&] { dyn::check_conventions(table(), kModel, log, dyn::ConventionCheckOptions{}); },
                                      gpcomp::ErrorCode::usage);
}

}  // namespace
