// The runtime's joint-torque regressor against KDL's recursive Newton-Euler solver: with the
// URDF's nominal inertial parameters and no friction, Y(q, dq, ddq) pi must be KDL's torque.
#include <gtest/gtest.h>

#include <random>
#include <string>

#include "gpcomp/dynamics/nominal_model.hpp"
#include "gpcomp/runtime/rigid_body_regressor.hpp"

namespace {

using gpcomp::runtime::RigidBodyRegressor;
using gpcomp::dynamics::UrdfChainModel;

// A 3-joint chain with a prismatic joint, tilted axes, off-axis centres of mass, products of
// inertia and a fixed link in the middle: every term of the regressor has something to do.
const char* kMixedChain = R"(<?xml version="1.0"?>
<robot name="mixed">
  <link name="base"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="l1"/>
    <origin xyz="0.1 -0.05 0.3" rpy="0.2 -0.1 0.4"/><axis xyz="0 0.6 0.8"/>
    <limit lower="-3" upper="3" effort="10" velocity="3"/>
  </joint>
  <link name="l1">
    <inertial><origin xyz="0.05 0.02 0.11" rpy="0.3 0.1 -0.2"/><mass value="2.1"/>
      <inertia ixx="0.02" ixy="0.001" ixz="-0.002" iyy="0.03" iyz="0.0015" izz="0.015"/></inertial>
  </link>
  <joint name="j2" type="prismatic">
    <parent link="l1"/><child link="l2"/>
    <origin xyz="0 0.2 0.1" rpy="-0.3 0.5 0"/><axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" effort="10" velocity="1"/>
  </joint>
  <link name="l2">
    <inertial><origin xyz="0.1 -0.03 0.02" rpy="0 0 0.5"/><mass value="1.3"/>
      <inertia ixx="0.01" ixy="-0.0005" ixz="0.0007" iyy="0.012" iyz="0.0" izz="0.009"/></inertial>
  </link>
  <joint name="bracket" type="fixed">
    <parent link="l2"/><child link="l2b"/>
    <origin xyz="0.15 0.0 -0.05" rpy="0.1 0.2 0.3"/>
  </joint>
  <link name="l2b">
    <inertial><origin xyz="0.02 0.01 0.0" rpy="0 0 0"/><mass value="0.4"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.0015"/></inertial>
  </link>
  <joint name="j3" type="continuous">
    <parent link="l2b"/><child link="l3"/>
    <origin xyz="0.0 0.05 0.2" rpy="0 0 0"/><axis xyz="0 0 1"/>
  </joint>
  <link name="l3">
    <inertial><origin xyz="0.0 0.07 0.03" rpy="0 0 0"/><mass value="0.8"/>
      <inertia ixx="0.004" ixy="0.0002" ixz="0" iyy="0.003" iyz="0.0001" izz="0.002"/></inertial>
  </link>
</robot>)";

void expect_matches_kdl(const UrdfChainModel& model, unsigned seed) {
  RigidBodyRegressor regressor(model.rigid_body_chain());
  const Eigen::VectorXd pi = model.inertial_parameters();
  const Eigen::Index n = model.dof();
  ASSERT_EQ(regressor.dof(), n);
  ASSERT_EQ(regressor.matrix().cols(), 13 * n);
  const Eigen::VectorXd coulomb_velocity = Eigen::VectorXd::Constant(n, 0.01);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 200; ++trial) {
    Eigen::VectorXd q(n), dq(n), ddq(n);
    for (Eigen::Index i = 0; i < n; ++i) {
      q[i] = 3.0 * u(rng);
      dq[i] = 2.0 * u(rng);
      ddq[i] = 5.0 * u(rng);
    }
    const Eigen::VectorXd tau = model.inverse_dynamics(q, dq, ddq);
    regressor.evaluate(q.data(), dq.data(), ddq.data(), coulomb_velocity.data());
    const Eigen::VectorXd from_regressor = regressor.matrix().leftCols(10 * n) * pi;
    for (Eigen::Index i = 0; i < n; ++i) {
      EXPECT_NEAR(from_regressor[i], tau[i], 1e-9 * (1.0 + std::abs(tau[i]))) << "joint " << i << ", trial " << trial;
    }
  }
}

TEST(RigidBodyRegressor, MatchesKdlOnMixedChainWithPrismaticAndFixedJoints) {
  const auto model = UrdfChainModel::from_string(kMixedChain, {.base = "", .tip = "", .gravity = Eigen::Vector3d(0.3, -1.0, -9.6)});
  ASSERT_EQ(model->dof(), 3);
  expect_matches_kdl(*model, 1);
}

class BundledUrdf : public ::testing::TestWithParam<const char*> {};

TEST_P(BundledUrdf, RegressorTimesNominalParametersIsKdlTorque) {
  const auto model = UrdfChainModel::from_file(std::string(GPCOMP_SOURCE_DIR) + "/" + GetParam());
  expect_matches_kdl(*model, 7);
}

INSTANTIATE_TEST_SUITE_P(Files, BundledUrdf,
                         ::testing::Values("datasets/urdf/ur5e.urdf", "datasets/urdf/ur3.urdf", "datasets/urdf/ur5.urdf",
                                           "datasets/urdf/ur10.urdf", "datasets/urdf/ur3e.urdf", "datasets/urdf/ur10e.urdf",
                                           "datasets/urdf/ur16e.urdf", "datasets/urdf/panda.urdf",
                                           "datasets/urdf/baxter_left_arm.urdf", "tests/data/planar2_nominal.urdf",
                                           "tests/data/pendulum_nominal.urdf"));

TEST(RigidBodyRegressor, FrictionAndOffsetColumnsSitOnTheirOwnRowWithEachJointsCoulombVelocity) {
  const auto model = UrdfChainModel::from_string(kMixedChain);
  RigidBodyRegressor regressor(model->rigid_body_chain());
  const Eigen::Vector3d q(0.1, 0.2, 0.3), dq(0.5, -0.02, 0.003), ddq(1.0, 2.0, 3.0), v_c(0.04, 0.01, 0.002);
  regressor.evaluate(q.data(), dq.data(), ddq.data(), v_c.data());
  const Eigen::MatrixXd& y = regressor.matrix();
  ASSERT_EQ(y.cols(), 39);
  for (Eigen::Index i = 0; i < 3; ++i) {
    for (Eigen::Index r = 0; r < 3; ++r) {
      EXPECT_EQ(y(r, 30 + 2 * i), r == i ? dq[i] : 0.0);
      EXPECT_EQ(y(r, 31 + 2 * i), r == i ? std::tanh(dq[i] / v_c[i]) : 0.0);
      EXPECT_EQ(y(r, 36 + i), r == i ? 1.0 : 0.0);
    }
  }
  // Row i does not depend on the bodies below joint i.
  EXPECT_EQ(y.block(1, 0, 2, 10).norm(), 0.0);
  EXPECT_EQ(y.block(2, 10, 1, 10).norm(), 0.0);
  const std::vector<std::string> names = gpcomp::runtime::rigid_body_regressor_column_names(model->rigid_body_chain());
  ASSERT_EQ(names.size(), 39u);
  EXPECT_EQ(names[0], "m_j1");
  EXPECT_EQ(names[19], "Izz_j2");
  EXPECT_EQ(names[35], "fc_j3");
  EXPECT_EQ(names[36], "tau0_j1");
  EXPECT_EQ(names[38], "tau0_j3");
}

TEST(RigidBodyRegressor, CoulombColumnsLogDerivativeIsTheFiniteDifference) {
  for (const double v : {-0.3, -0.01, 0.0, 0.004, 0.02, 1.5}) {
    for (const double v_c : {0.002, 0.01, 0.05}) {
      const double h = 1e-6;
      const double numeric = (gpcomp::runtime::coulomb_friction_column(v, v_c * std::exp(h)) -
                              gpcomp::runtime::coulomb_friction_column(v, v_c * std::exp(-h))) / (2.0 * h);
      EXPECT_NEAR(gpcomp::runtime::coulomb_friction_column_log_derivative(v, v_c), numeric, 1e-7) << v << " " << v_c;
    }
  }
}

}  // namespace
