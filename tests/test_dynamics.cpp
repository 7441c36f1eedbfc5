// Tests of the URDF nominal model (gpcomp_dynamics): KDL's inverse dynamics of URDF chains against
// the analytic planar2 and pendulum models, the bundled UR5e against physics it must satisfy, and
// the loader's errors.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "gpcomp/dynamics/nominal_model.hpp"
#include "gpcomp/runtime/error.hpp"
#include "gpcomp/sim/pendulum.hpp"
#include "gpcomp/sim/planar2.hpp"

namespace {

using gpcomp::ErrorCode;
using gpcomp::dynamics::UrdfChainModel;
using gpcomp::dynamics::UrdfChainOptions;

const std::string data_dir = GPCOMP_TEST_DATA_DIR;
const std::string ur5e_path = std::string(GPCOMP_SOURCE_DIR) + "/datasets/urdf/ur5e.urdf";

Eigen::VectorXd uniform(std::mt19937_64& rng, int n, double bound) {
  std::uniform_real_distribution<double> u(-bound, bound);
  Eigen::VectorXd v(n);
  for (int i = 0; i < n; ++i) v[i] = u(rng);
  return v;
}

// The worst |KDL - analytic| over random states.
double planar2_worst_difference(const UrdfChainModel& urdf, const gpcomp::sim::Planar2Model& analytic) {
  std::mt19937_64 rng(7);
  double worst = 0.0;
  for (int trial = 0; trial < 500; ++trial) {
    const Eigen::VectorXd q = uniform(rng, 2, 3.2), dq = uniform(rng, 2, 6.0), ddq = uniform(rng, 2, 30.0);
    const Eigen::Vector2d expected =
        analytic.inverse_dynamics(Eigen::Vector2d(q[0], q[1]), Eigen::Vector2d(dq[0], dq[1]), Eigen::Vector2d(ddq[0], ddq[1]));
    const Eigen::VectorXd tau = urdf.inverse_dynamics(q, dq, ddq);
    worst = std::max({worst, std::abs(tau[0] - expected[0]), std::abs(tau[1] - expected[1])});
  }
  return worst;
}

TEST(UrdfChain, Planar2NominalMatchesTheAnalyticModel) {
  const auto urdf = UrdfChainModel::from_file(data_dir + "/planar2_nominal.urdf");
  ASSERT_EQ(urdf->dof(), 2);
  EXPECT_EQ(urdf->joint_names(), (std::vector<std::string>{"joint1", "joint2"}));
  EXPECT_EQ(urdf->base_link(), "base_link");
  EXPECT_EQ(urdf->tip_link(), "tool");
  EXPECT_LT(planar2_worst_difference(*urdf, gpcomp::sim::nominal_planar2()), 1e-9);
}

TEST(UrdfChain, Planar2WithPayloadOnAFixedJointMatchesTheTruePlantsRigidBodyPart) {
  const auto urdf = UrdfChainModel::from_file(data_dir + "/planar2_true_rigid.urdf");
  gpcomp::sim::Planar2Model rigid = gpcomp::sim::true_planar2();
  rigid.viscous_friction.setZero();
  rigid.coulomb_friction.setZero();
  EXPECT_LT(planar2_worst_difference(*urdf, rigid), 1e-9);
  EXPECT_NEAR(urdf->total_mass(), 2.0 + 1.5 + 0.3, 1e-12);
}

TEST(UrdfChain, ChoosingTheTipShortensTheChain) {
  UrdfChainOptions options;
  options.tip = "link1";
  const auto one = UrdfChainModel::from_file(data_dir + "/planar2_nominal.urdf", options);
  ASSERT_EQ(one->dof(), 1);
  // Link 1 alone: (m1 lc1^2 + I1) ddq + m1 g lc1 cos q.
  const double m = 1.8, lc = 0.24, inertia = 1.8 * 0.48 * 0.48 / 12.0;
  const Eigen::VectorXd q = Eigen::VectorXd::Constant(1, 0.4), dq = Eigen::VectorXd::Constant(1, 1.0),
                        ddq = Eigen::VectorXd::Constant(1, 2.0);
  EXPECT_NEAR(one->inverse_dynamics(q, dq, ddq)[0], (m * lc * lc + inertia) * 2.0 + m * 9.81 * lc * std::cos(0.4), 1e-12);
}

TEST(UrdfChain, PendulumMatchesTheOneDofFormula) {
  const auto urdf = UrdfChainModel::from_file(data_dir + "/pendulum_nominal.urdf");
  ASSERT_EQ(urdf->dof(), 1);
  const gpcomp::sim::PendulumModel nominal = gpcomp::sim::nominal_pendulum();
  std::mt19937_64 rng(3);
  double worst = 0.0;
  for (int trial = 0; trial < 500; ++trial) {
    const Eigen::VectorXd q = uniform(rng, 1, 3.2), dq = uniform(rng, 1, 6.0), ddq = uniform(rng, 1, 30.0);
    worst = std::max(worst, std::abs(urdf->inverse_dynamics(q, dq, ddq)[0] - nominal.inverse_dynamics(q[0], dq[0], ddq[0])));
  }
  EXPECT_LT(worst, 1e-9);
}

TEST(UrdfChain, GravityIsConfigurable) {
  UrdfChainOptions options;
  options.gravity = Eigen::Vector3d(0.0, 0.0, -1.62);  // the Moon
  const auto moon = UrdfChainModel::from_file(data_dir + "/pendulum_nominal.urdf", options);
  const Eigen::VectorXd q = Eigen::VectorXd::Constant(1, 0.5), zero = Eigen::VectorXd::Zero(1);
  EXPECT_NEAR(moon->inverse_dynamics(q, zero, zero)[0], 0.9 * 1.62 * 0.45 * std::sin(0.5), 1e-12);
  options.gravity = Eigen::Vector3d::Zero();
  const auto space = UrdfChainModel::from_file(data_dir + "/pendulum_nominal.urdf", options);
  EXPECT_EQ(space->inverse_dynamics(q, zero, zero)[0], 0.0);
}

class Ur5e : public ::testing::Test {
 protected:
  void SetUp() override { robot = UrdfChainModel::from_file(ur5e_path); }
  std::unique_ptr<UrdfChainModel> robot;
};

TEST_F(Ur5e, LoadsAsASixJointChain) {
  ASSERT_EQ(robot->dof(), 6);
  EXPECT_EQ(robot->joint_names(), (std::vector<std::string>{"shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint",
                                                            "wrist_1_joint", "wrist_2_joint", "wrist_3_joint"}));
  EXPECT_EQ(robot->tip_link(), "flange");
  EXPECT_NEAR(robot->total_mass(), 3.761 + 8.058 + 2.846 + 1.37 + 1.3 + 0.365, 1e-12);
}

TEST_F(Ur5e, GravityTorqueIsTheGradientOfThePotentialEnergy) {
  std::mt19937_64 rng(11);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(6);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::VectorXd q = uniform(rng, 6, 3.2);
    const Eigen::VectorXd g = robot->inverse_dynamics(q, zero, zero);
    ASSERT_TRUE(g.allFinite());
    for (int j = 0; j < 6; ++j) {
      const double h = 1e-6;
      Eigen::VectorXd plus = q, minus = q;
      plus[j] += h;
      minus[j] -= h;
      const double gradient = (robot->potential_energy(plus) - robot->potential_energy(minus)) / (2 * h);
      EXPECT_NEAR(g[j], gradient, 1e-6 * (1.0 + std::abs(g[j]))) << "joint " << j << " trial " << trial;
    }
    // Joint 1 turns about the vertical and joint 6's link has its centre of mass on its axis:
    // gravity exerts no torque on either.
    EXPECT_NEAR(g[0], 0.0, 1e-12);
    EXPECT_NEAR(g[5], 0.0, 1e-12);
  }
  // Stretched out horizontally (q = 0), the shoulder carries every link beyond it: more than
  // 30 N m for the 0.85 m, 14 kg arm.
  EXPECT_GT(std::abs(robot->inverse_dynamics(zero, zero, zero)[1]), 30.0);
}

TEST_F(Ur5e, InertiaFromRecursiveNewtonEulerMatchesKdlsJointSpaceInertiaAndIsPositiveDefinite) {
  std::mt19937_64 rng(5);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(6);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd q = uniform(rng, 6, 3.2);
    const Eigen::VectorXd g = robot->inverse_dynamics(q, zero, zero);
    const Eigen::MatrixXd m = robot->mass_matrix(q);
    for (int j = 0; j < 6; ++j) {
      const Eigen::VectorXd column = robot->inverse_dynamics(q, zero, Eigen::VectorXd::Unit(6, j)) - g;
      EXPECT_LT((column - m.col(j)).cwiseAbs().maxCoeff(), 1e-10);
    }
    EXPECT_LT((m - m.transpose()).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_EQ(Eigen::LLT<Eigen::MatrixXd>(m).info(), Eigen::Success);
  }
}

TEST_F(Ur5e, VelocityTermsDoNoWork) {
  // dq' (M_dot / 2 - C) dq = 0, i.e. dq' C dq = dq' M_dot dq / 2 with M_dot by a central difference
  // along dq: the velocity-product torques conserve kinetic energy.
  std::mt19937_64 rng(9);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(6);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd q = uniform(rng, 6, 3.2), dq = uniform(rng, 6, 2.0);
    const Eigen::VectorXd c = robot->inverse_dynamics(q, dq, zero) - robot->inverse_dynamics(q, zero, zero);
    const double h = 1e-6;
    const Eigen::MatrixXd m_dot = (robot->mass_matrix(q + h * dq) - robot->mass_matrix(q - h * dq)) / (2 * h);
    EXPECT_NEAR(dq.dot(c), 0.5 * dq.dot(m_dot * dq), 1e-6 * (1.0 + std::abs(dq.dot(c))));
  }
}

// ---------------------------------------------------------------- errors

ErrorCode code_of(const std::function<void()>& f, std::string& message) {
  try {
    f();
  } catch (const gpcomp::Error& e) {
    message = e.what();
    return e.code();
  }
  ADD_FAILURE() << "no error";
  return ErrorCode::usage;
}

TEST(UrdfChainErrors, MissingFile) {
  std::string message;
  EXPECT_EQ(code_of([] { UrdfChainModel::from_file(data_dir + "/no_such.urdf"); }, message), ErrorCode::file_not_found);
  EXPECT_NE(message.find("no_such.urdf"), std::string::npos) << message;
}

TEST(UrdfChainErrors, NotAUrdf) {
  std::string message;
  EXPECT_EQ(code_of([] { UrdfChainModel::from_string("<robot name='x'><link name='a'/><joint", {}, "bad.urdf"); }, message),
            ErrorCode::bad_model);
  EXPECT_NE(message.find("bad.urdf: not a valid URDF"), std::string::npos) << message;
}

TEST(UrdfChainErrors, UnknownLinkNamesTheLinks) {
  std::string message;
  UrdfChainOptions options;
  options.tip = "gripper";
  EXPECT_EQ(code_of([&] { UrdfChainModel::from_file(data_dir + "/planar2_nominal.urdf", options); }, message),
            ErrorCode::bad_model);
  EXPECT_NE(message.find("no tip link 'gripper'; the links are: base_link, link1, link2, tool"), std::string::npos) << message;
}

TEST(UrdfChainErrors, BaseMustBeAboveTip) {
  std::string message;
  UrdfChainOptions options;
  options.base = "link2";
  options.tip = "link1";
  EXPECT_EQ(code_of([&] { UrdfChainModel::from_file(data_dir + "/planar2_nominal.urdf", options); }, message),
            ErrorCode::bad_model);
  EXPECT_NE(message.find("'link2' is not above link 'link1'"), std::string::npos) << message;
}

TEST(UrdfChainErrors, TreeNeedsATipAndFloatingJointsAreRejected) {
  const std::string tree = R"(<robot name="t"><link name="b"/><link name="l"/><link name="r"/>
    <joint name="jl" type="continuous"><parent link="b"/><child link="l"/><axis xyz="0 0 1"/></joint>
    <joint name="jr" type="floating"><parent link="b"/><child link="r"/></joint></robot>)";
  std::string message;
  EXPECT_EQ(code_of([&] { UrdfChainModel::from_string(tree); }, message), ErrorCode::bad_model);
  EXPECT_NE(message.find("several leaf links (l, r)"), std::string::npos) << message;
  UrdfChainOptions options;
  options.tip = "r";
  EXPECT_EQ(code_of([&] { UrdfChainModel::from_string(tree, options); }, message), ErrorCode::bad_model);
  EXPECT_NE(message.find("joint 'jr' is floating"), std::string::npos) << message;
  options.tip = "l";
  EXPECT_EQ(UrdfChainModel::from_string(tree, options)->dof(), 1);
}

TEST(UrdfChainErrors, WrongStateSize) {
  const auto urdf = UrdfChainModel::from_file(data_dir + "/planar2_nominal.urdf");
  std::string message;
  EXPECT_EQ(code_of([&] { urdf->inverse_dynamics(Eigen::VectorXd::Zero(3), Eigen::VectorXd::Zero(2), Eigen::VectorXd::Zero(2)); },
                    message),
            ErrorCode::usage);
}

}  // namespace
