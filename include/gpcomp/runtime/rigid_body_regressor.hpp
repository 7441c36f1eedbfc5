// The joint-torque regressor of a serial chain of rigid bodies, with no KDL: inverse dynamics is
// linear in each body's 10 inertial parameters,
//
//   tau = Y(q, dq, ddq) pi,   pi_j = [m, m c_x, m c_y, m c_z, I_xx, I_xy, I_xz, I_yy, I_yz, I_zz]
//
// with c the centre of mass and I the rotational inertia about the origin of body j's frame, both
// in that frame. Body j's frame is its joint's frame: the parent's frame, then the fixed
// transform (rotation, translation), then the joint's motion about (or along) `axis`. Y comes from
// the recursive Newton-Euler algorithm in regressor form (Atkeson, An and Hollerbach 1986): the
// forward pass gives each frame's angular velocity and acceleration and the linear acceleration
// of its origin (gravity as an upward acceleration of the base); each body's wrench is linear in
// its parameters; the backward pass carries the wrenches to every joint below.
// After the 10 n inertial columns come 2 friction columns per joint i, non-zero in row i only:
//   dq_i (viscous) and tanh(dq_i / v_ci) (Coulomb, smoothed over joint i's v_ci),
// then 1 offset column per joint, 1 in row i (a constant torque: a sensor's bias). The offsets
// come last so that the column indices of models written before them keep their meaning.
// RigidBodyRegressor owns its scratch: evaluate() allocates nothing and cannot fail. One per
// thread.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace gpcomp::runtime {

struct RigidBodyJoint {
  enum class Type { revolute, prismatic };
  std::string name;
  Type type = Type::revolute;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  // this frame (at q = 0) in the parent's
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();   // this frame's origin in the parent's
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();         // unit, in this frame
};

struct RigidBodyChain {
  std::vector<RigidBodyJoint> joints;  // the moving joints, base to tip
  Eigen::Vector3d gravity = Eigen::Vector3d(0.0, 0.0, -9.81);  // in the base frame [m/s^2]
};

constexpr Eigen::Index kInertialParametersPerBody = 10;
// The most joints a chain may have: model files are refused beyond it (a crafted file must not
// make the predictor allocate n x 13 n doubles for any n).
constexpr Eigen::Index kMaxRigidBodyJoints = 64;
constexpr Eigen::Index kFrictionColumnsPerJoint = 2;
constexpr Eigen::Index kOffsetColumnsPerJoint = 1;

// The Coulomb column's value tanh(v / v_c) at velocity v, and its derivative in log v_c,
// -(v / v_c) sech^2(v / v_c): the one definition the regressor and the fit of v_c share.
inline double coulomb_friction_column(double velocity, double coulomb_velocity) noexcept {
  return std::tanh(velocity / coulomb_velocity);
}
inline double coulomb_friction_column_log_derivative(double velocity, double coulomb_velocity) noexcept {
  const double u = velocity / coulomb_velocity, t = std::tanh(u);
  return -u * (1.0 - t * t);
}

// What is wrong with a chain, or "" if nothing: joints (1 .. kMaxRigidBodyJoints), finite
// values, unit axes, proper rotation matrices, finite gravity. The one check the model file's
// reader and the trainer's plan both apply.
std::string rigid_body_chain_problem(const RigidBodyChain& chain);

// 13 n: the inertial columns of every body, the friction columns of every joint, then the offsets.
Eigen::Index rigid_body_regressor_columns(const RigidBodyChain& chain) noexcept;
// "m_<joint>", "mcx_<joint>", ..., "Izz_<joint>" per body, then "fv_<joint>", "fc_<joint>", then
// "tau0_<joint>".
std::vector<std::string> rigid_body_regressor_column_names(const RigidBodyChain& chain);

class RigidBodyRegressor {
 public:
  explicit RigidBodyRegressor(RigidBodyChain chain);  // allocates the scratch

  Eigen::Index dof() const noexcept { return static_cast<Eigen::Index>(chain_.joints.size()); }
  const RigidBodyChain& chain() const noexcept { return chain_; }
  // Y at (q, dq, ddq) with joint i's Coulomb velocity coulomb_velocity[i], n entries each, into
  // matrix(): n x 13 n. No allocation.
  void evaluate(const double* q, const double* dq, const double* ddq, const double* coulomb_velocity) noexcept;
  const Eigen::MatrixXd& matrix() const noexcept { return y_; }

 private:
  using Block = Eigen::Matrix<double, 6, kInertialParametersPerBody>;  // force (3), moment (3)
  RigidBodyChain chain_;
  std::vector<Eigen::Matrix3d> rotation_;  // body i in its parent, at q
  std::vector<Eigen::Vector3d> position_;
  std::vector<Block> wrench_;  // body j's wrench per parameter, carried down the chain
  Eigen::MatrixXd y_;
};

}  // namespace gpcomp::runtime

#ifndef GPCOMP_NO_DEPRECATED_NAMES
// The names before the move to gpcomp::runtime, kept so that consumers do not break.
namespace gpcomp {
using runtime::RigidBodyJoint;
using runtime::RigidBodyChain;
using runtime::kInertialParametersPerBody;
using runtime::kMaxRigidBodyJoints;
using runtime::kFrictionColumnsPerJoint;
using runtime::kOffsetColumnsPerJoint;
using runtime::rigid_body_chain_problem;
using runtime::rigid_body_regressor_columns;
using runtime::rigid_body_regressor_column_names;
using runtime::RigidBodyRegressor;
}  // namespace gpcomp
#endif
