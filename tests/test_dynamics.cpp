// Tests of the URDF nominal model (gpcomp_dynamics): KDL's inverse dynamics of URDF chains against
// the analytic planar2 and pendulum models, every bundled robot description (datasets/urdf/) against
// physics it must satisfy, and the loader's errors.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <random>
#include <string>
#include <vector>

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

// ---------------------------------------------------------------- bundled robot descriptions

// Every URDF in datasets/urdf/, with what its sources publish: the joint count, the total mass of
// the chain's links, the chain's ends (the URDF's root and only leaf, so the defaults), the joint
// names base to tip, and the joints gravity cannot load in any pose (a vertical axis through the
// base, or a last link whose centre of mass lies on its own axis).
struct BundledRobot {
  std::string file;
  int dof;
  double total_mass;
  std::string base, tip;
  std::vector<std::string> joints;
  std::vector<int> gravity_free;
};

const std::vector<std::string> ur_joints = {"shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint",
                                            "wrist_1_joint",      "wrist_2_joint",       "wrist_3_joint"};

std::vector<BundledRobot> bundled_robots() {
  return {
      // Universal Robots: masses from "DH parameters for calculations of kinematics and dynamics";
      // joint 1 turns about the vertical, link 6's centre of mass is on joint 6's axis.
      {"ur3", 6, 2.0 + 3.42 + 1.26 + 0.8 + 0.8 + 0.35, "base_link", "flange", ur_joints, {0, 5}},
      {"ur5", 6, 3.7 + 8.393 + 2.33 + 1.219 + 1.219 + 0.1879, "base_link", "flange", ur_joints, {0, 5}},
      {"ur10", 6, 7.1 + 12.7 + 4.27 + 2.0 + 2.0 + 0.365, "base_link", "flange", ur_joints, {0, 5}},
      {"ur3e", 6, 1.98 + 3.4445 + 1.437 + 0.871 + 0.805 + 0.261, "base_link", "flange", ur_joints, {0, 5}},
      {"ur5e", 6, 3.761 + 8.058 + 2.846 + 1.37 + 1.3 + 0.365, "base_link", "flange", ur_joints, {0, 5}},
      {"ur10e", 6, 7.369 + 13.051 + 3.989 + 2.1 + 1.98 + 0.615, "base_link", "flange", ur_joints, {0, 5}},
      {"ur16e", 6, 7.369 + 10.45 + 4.321 + 2.18 + 2.033 + 0.907, "base_link", "flange", ur_joints, {0, 5}},
      // Franka Emika Panda, masses identified by Gaz et al. (RA-L 2019); joint 1 is vertical.
      {"panda", 7, 4.970684 + 0.646926 + 3.228604 + 3.587895 + 1.225946 + 1.666555 + 0.735522, "panda_link0", "panda_link8",
       {"panda_joint1", "panda_joint2", "panda_joint3", "panda_joint4", "panda_joint5", "panda_joint6", "panda_joint7"},
       {0}},
      // Baxter's left arm, Rethink's masses of the seven links and the hand; s0 is vertical in the mount frame.
      {"baxter_left_arm", 7, 5.70044 + 3.22698 + 4.31272 + 2.07206 + 2.24665 + 1.60979 + 0.35093 + 0.19125, "left_arm_mount",
       "left_hand", {"left_s0", "left_s1", "left_e0", "left_e1", "left_w0", "left_w1", "left_w2"}, {0}},
  };
}

std::string urdf_path(const BundledRobot& robot) {
  return std::string(GPCOMP_SOURCE_DIR) + "/datasets/urdf/" + robot.file + ".urdf";
}

class BundledUrdfDynamics : public ::testing::TestWithParam<BundledRobot> {
 protected:
  void SetUp() override {
    robot = UrdfChainModel::from_file(urdf_path(GetParam()));
    n = robot->dof();
  }
  std::unique_ptr<UrdfChainModel> robot;
  int n = 0;
};

TEST_P(BundledUrdfDynamics, LoadsAsTheChainWithThePublishedTotalMass) {
  const BundledRobot& expected = GetParam();
  ASSERT_EQ(robot->dof(), expected.dof);
  EXPECT_EQ(robot->joint_names(), expected.joints);
  EXPECT_EQ(robot->base_link(), expected.base);
  EXPECT_EQ(robot->tip_link(), expected.tip);
  EXPECT_NEAR(robot->total_mass(), expected.total_mass, 1e-12);
}

TEST_P(BundledUrdfDynamics, GravityTorqueIsTheGradientOfThePotentialEnergy) {
  std::mt19937_64 rng(11);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(n);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::VectorXd q = uniform(rng, n, 3.2);
    const Eigen::VectorXd g = robot->inverse_dynamics(q, zero, zero);
    ASSERT_TRUE(g.allFinite());
    for (int j = 0; j < n; ++j) {
      const double h = 1e-6;
      Eigen::VectorXd plus = q, minus = q;
      plus[j] += h;
      minus[j] -= h;
      const double gradient = (robot->potential_energy(plus) - robot->potential_energy(minus)) / (2 * h);
      EXPECT_NEAR(g[j], gradient, 1e-6 * (1.0 + std::abs(g[j]))) << "joint " << j << " trial " << trial;
    }
    for (const int j : GetParam().gravity_free) EXPECT_NEAR(g[j], 0.0, 1e-12) << "joint " << j << " trial " << trial;
  }
}

TEST_P(BundledUrdfDynamics, InertiaFromRecursiveNewtonEulerMatchesKdlsJointSpaceInertiaAndIsPositiveDefinite) {
  std::mt19937_64 rng(5);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(n);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd q = uniform(rng, n, 3.2);
    const Eigen::VectorXd g = robot->inverse_dynamics(q, zero, zero);
    const Eigen::MatrixXd m = robot->mass_matrix(q);
    const double scale = 1.0 + m.cwiseAbs().maxCoeff();
    for (int j = 0; j < n; ++j) {
      const Eigen::VectorXd column = robot->inverse_dynamics(q, zero, Eigen::VectorXd::Unit(n, j)) - g;
      EXPECT_LT((column - m.col(j)).cwiseAbs().maxCoeff(), 1e-10 * scale) << "column " << j << " trial " << trial;
    }
    EXPECT_LT((m - m.transpose()).cwiseAbs().maxCoeff(), 1e-12 * scale);
    EXPECT_EQ(Eigen::LLT<Eigen::MatrixXd>(m).info(), Eigen::Success) << "trial " << trial;
  }
}

TEST_P(BundledUrdfDynamics, VelocityTermsDoNoWork) {
  // dq' (M_dot / 2 - C) dq = 0, i.e. dq' C dq = dq' M_dot dq / 2 with M_dot by a central difference
  // along dq: the velocity-product torques conserve kinetic energy.
  std::mt19937_64 rng(9);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(n);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd q = uniform(rng, n, 3.2), dq = uniform(rng, n, 2.0);
    const Eigen::VectorXd c = robot->inverse_dynamics(q, dq, zero) - robot->inverse_dynamics(q, zero, zero);
    const double h = 1e-6;
    const Eigen::MatrixXd m_dot = (robot->mass_matrix(q + h * dq) - robot->mass_matrix(q - h * dq)) / (2 * h);
    EXPECT_NEAR(dq.dot(c), 0.5 * dq.dot(m_dot * dq), 1e-6 * (1.0 + std::abs(dq.dot(c)))) << "trial " << trial;
  }
}

INSTANTIATE_TEST_SUITE_P(Files, BundledUrdfDynamics, ::testing::ValuesIn(bundled_robots()),
                         [](const ::testing::TestParamInfo<BundledRobot>& info) { return info.param.file; });

TEST(BundledUrdfList, CoversEveryFileInDatasetsUrdf) {
  std::vector<std::string> listed, found;
  for (const BundledRobot& robot : bundled_robots()) listed.push_back(robot.file + ".urdf");
  for (const auto& entry : std::filesystem::directory_iterator(std::string(GPCOMP_SOURCE_DIR) + "/datasets/urdf")) {
    if (entry.path().extension() == ".urdf") found.push_back(entry.path().filename().string());
  }
  std::sort(listed.begin(), listed.end());
  std::sort(found.begin(), found.end());
  EXPECT_EQ(listed, found);
}

TEST(Ur5e, StretchedOutTheShoulderCarriesTheWholeArm) {
  // Stretched out horizontally (q = 0), the shoulder carries every link beyond it: more than
  // 30 N m for the 0.85 m, 14 kg arm.
  const auto robot = UrdfChainModel::from_file(ur5e_path);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(6);
  EXPECT_GT(std::abs(robot->inverse_dynamics(zero, zero, zero)[1]), 30.0);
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

// A one-link chain whose numbers the test replaces, one at a time.
std::string one_link(const std::string& axis, const std::string& mass, const std::string& ixx, const std::string& ixy,
                     const std::string& origin = "0 0 0.1", const std::string& limit = "") {
  return "<robot name='one'><link name='base'/><joint name='j' type='revolute'><parent link='base'/><child link='arm'/>"
         "<origin xyz='" + origin + "'/><axis xyz='" + axis + "'/>" +
         (limit.empty() ? std::string("<limit lower='-1' upper='1' effort='10' velocity='2'/>") : limit) +
         "</joint><link name='arm'><inertial><origin xyz='0.2 0 0'/><mass value='" + mass + "'/>"
         "<inertia ixx='" + ixx + "' ixy='" + ixy + "' ixz='0' iyy='0.01' iyz='0' izz='0.01'/></inertial></link></robot>";
}

// Numbers that would turn the dynamics into NaN or infinities, or that no body has, are refused
// by name before KDL sees them (fuzz_urdf_chain checks the same on fuzzer-made files).
TEST(UrdfChainErrors, BrokenNumbersAreRefusedByName) {
  EXPECT_EQ(UrdfChainModel::from_string(one_link("0 0 2", "1.5", "0.01", "0"))->dof(), 1);
  EXPECT_EQ(UrdfChainModel::from_string(one_link("0 0 1", "0", "0", "0"))->dof(), 1);  // massless is fine
  const struct {
    std::string xml, expected;
  } cases[] = {
      {one_link("0 0 0", "1", "0.01", "0"), "joint 'j': axis (0 0 0) must be a finite, non-zero direction"},
      {one_link("0 nan 1", "1", "0.01", "0"), "not a valid URDF (Malformed axis element for joint [j]"},
      // urdfdom logs these as errors, yet returns the link with mass 0 and inertia 0.
      {one_link("0 0 1", "nan", "0.01", "0"), "not a valid URDF (Inertial: mass [nan] is not a float"},
      {one_link("0 0 1", "1", "inf", "0"), "not a valid URDF (Inertial: inertia element ixx is not a valid double"},
      {one_link("0 0 1", "-2", "0.01", "0"), "link 'arm' <inertial>: mass -2 must be in [0, 1e+06] kg"},
      {one_link("0 0 1", "1e300", "0.01", "0"), "link 'arm' <inertial>: mass 1e+300 must be in [0, 1e+06] kg"},
      {one_link("0 0 1", "1", "1e12", "0"), "link 'arm' <inertial>: inertia entry 1e+12 must be finite and within 1e+09"},
      {one_link("0 0 1", "1", "-0.01", "0"), "is not positive semi-definite: no body has it"},
      {one_link("0 0 1", "1", "0.01", "0.05"), "is not positive semi-definite: no body has it"},
      {one_link("0 0 1", "1", "0.01", "0", "0 1e300 0"), "joint 'j': origin xyz (0 1e+300 0) must be finite and within"},
      {one_link("0 0 1", "1", "0.01", "0", "0 0 0", "<limit lower='1' upper='-1' effort='1' velocity='1'/>"),
       "joint 'j': limit lower 1 and upper -1 must be numbers with lower <= upper"},
      {one_link("0 0 1", "1", "0.01", "0", "0 0 0", "<limit lower='-1' upper='1' effort='-1' velocity='1'/>"),
       "joint 'j': limit effort -1 and velocity 1 must not be negative or NaN"},
  };
  for (const auto& c : cases) {
    std::string message;
    EXPECT_EQ(code_of([&] { UrdfChainModel::from_string(c.xml, {}, "arm.urdf"); }, message), ErrorCode::bad_model) << c.expected;
    EXPECT_TRUE(message.starts_with("arm.urdf: ")) << message;
    EXPECT_NE(message.find(c.expected), std::string::npos) << message;
  }
}

// urdfdom takes a loop of links beside a proper root (each has a parent, so there is one root):
// the walk from a tip in the loop up to the base must end with an error, not go round.
TEST(UrdfChainErrors, LoopsAreRefused) {
  const std::string loop = R"(<robot name="loop"><link name="base"/><link name="a"/><link name="b"/><link name="c"/>
    <joint name="ja" type="continuous"><parent link="base"/><child link="a"/><axis xyz="0 0 1"/></joint>
    <joint name="jb" type="continuous"><parent link="c"/><child link="b"/><axis xyz="0 0 1"/></joint>
    <joint name="jc" type="continuous"><parent link="b"/><child link="c"/><axis xyz="0 0 1"/></joint></robot>)";
  UrdfChainOptions options;
  options.tip = "b";
  std::string message;
  EXPECT_EQ(code_of([&] { UrdfChainModel::from_string(loop, options); }, message), ErrorCode::bad_model);
  EXPECT_NE(message.find("the links above 'b' form a loop"), std::string::npos) << message;
  EXPECT_EQ(UrdfChainModel::from_string(loop)->dof(), 1);  // the only leaf, a, is below the base
}

// TinyXML, under urdfdom, skips a multi-byte character by its lead byte: one cut short at the end
// of the text made it read past the buffer (a fuzz finding, fuzz/regressions/fuzz_urdf_chain/).
// Text that is not UTF-8, or holds a NUL (TinyXML would stop there), is refused by line and column.
TEST(UrdfChainErrors, TextMustBeUtf8WithoutNul) {
  const std::string good = "<robot name='r\xC3\xA9'><link name='a'/><link name='b'/><joint name='j' type='continuous'>"
                           "<parent link='a'/><child link='b'/><axis xyz='0 0 1'/></joint></robot>";
  EXPECT_EQ(UrdfChainModel::from_string(good)->dof(), 1);  // two-byte UTF-8 in a name is fine
  const struct {
    std::string text, expected;
  } cases[] = {
      {good + "\n<!-- \xF4", "arm.urdf:2:6: not a valid URDF: a byte that is not UTF-8"},
      {"<robot name='r\xC3'/>", "arm.urdf:1:15: not a valid URDF: a byte that is not UTF-8"},
      {"<robot name='\xC0\xAF'/>", "arm.urdf:1:14: not a valid URDF: a byte that is not UTF-8"},       // overlong '/'
      {"<robot name='\xED\xA0\x80'/>", "arm.urdf:1:14: not a valid URDF: a byte that is not UTF-8"},   // a surrogate
      {"<robot name='\xF4\x90\x80\x80'/>", "arm.urdf:1:14: not a valid URDF: a byte that is not UTF-8"},  // > U+10FFFF
      {good + std::string(1, '\0') + "<junk", "arm.urdf:1:" + std::to_string(good.size() + 1) + ": not a valid URDF: a NUL byte"},
  };
  for (const auto& c : cases) {
    std::string message;
    EXPECT_EQ(code_of([&] { UrdfChainModel::from_string(c.text, {}, "arm.urdf"); }, message), ErrorCode::bad_model);
    EXPECT_EQ(message, c.expected);
  }
}

TEST(UrdfChainErrors, WrongStateSize) {
  const auto urdf = UrdfChainModel::from_file(data_dir + "/planar2_nominal.urdf");
  std::string message;
  EXPECT_EQ(code_of([&] { urdf->inverse_dynamics(Eigen::VectorXd::Zero(3), Eigen::VectorXd::Zero(2), Eigen::VectorXd::Zero(2)); },
                    message),
            ErrorCode::usage);
}

}  // namespace
