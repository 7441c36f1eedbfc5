#include "gpcomp/runtime/rigid_body_regressor.hpp"

#include <cmath>
#include <utility>

#include <Eigen/Geometry>
#include <Eigen/LU>

namespace gpcomp::runtime {
namespace {

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d s;
  s << 0.0, -v.z(), v.y(),  //
      v.z(), 0.0, -v.x(),   //
      -v.y(), v.x(), 0.0;
  return s;
}

// I v = inertia_product(v) [I_xx, I_xy, I_xz, I_yy, I_yz, I_zz] for a symmetric I.
Eigen::Matrix<double, 3, 6> inertia_product(const Eigen::Vector3d& v) {
  Eigen::Matrix<double, 3, 6> l;
  l << v.x(), v.y(), v.z(), 0.0, 0.0, 0.0,  //
      0.0, v.x(), 0.0, v.y(), v.z(), 0.0,   //
      0.0, 0.0, v.x(), 0.0, v.y(), v.z();
  return l;
}

}  // namespace

std::string rigid_body_chain_problem(const RigidBodyChain& chain) {
  const auto n = static_cast<Eigen::Index>(chain.joints.size());
  if (n == 0) return "the chain has no joints";
  if (n > kMaxRigidBodyJoints) {
    return "the chain has " + std::to_string(n) + " joints, more than " + std::to_string(kMaxRigidBodyJoints);
  }
  if (!chain.gravity.allFinite()) return "the chain's gravity is not finite";
  for (const RigidBodyJoint& j : chain.joints) {
    if (!j.rotation.allFinite() || !j.translation.allFinite() || !j.axis.allFinite()) return "joint '" + j.name + "' is not finite";
    if (!(std::abs(j.axis.norm() - 1.0) < 1e-9)) return "joint '" + j.name + "': the axis is not a unit vector";
    if (!((j.rotation.transpose() * j.rotation - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < 1e-9) ||
        !(j.rotation.determinant() > 0.0)) {
      return "joint '" + j.name + "': the rotation is not a rotation matrix";
    }
  }
  return "";
}

Eigen::Index rigid_body_regressor_columns(const RigidBodyChain& chain) noexcept {
  return static_cast<Eigen::Index>(chain.joints.size()) * (kInertialParametersPerBody + kFrictionColumnsPerJoint +
                                                                    kOffsetColumnsPerJoint);
}

std::vector<std::string> rigid_body_regressor_column_names(const RigidBodyChain& chain) {
  static constexpr const char* kInertial[kInertialParametersPerBody] = {"m",   "mcx", "mcy", "mcz", "Ixx",
                                                                        "Ixy", "Ixz", "Iyy", "Iyz", "Izz"};
  std::vector<std::string> names;
  for (const RigidBodyJoint& joint : chain.joints) {
    for (const char* parameter : kInertial) names.push_back(std::string(parameter) + "_" + joint.name);
  }
  for (const RigidBodyJoint& joint : chain.joints) {
    names.push_back("fv_" + joint.name);
    names.push_back("fc_" + joint.name);
  }
  for (const RigidBodyJoint& joint : chain.joints) names.push_back("tau0_" + joint.name);
  return names;
}

RigidBodyRegressor::RigidBodyRegressor(RigidBodyChain chain)
    : chain_(std::move(chain)),
      rotation_(chain_.joints.size()),
      position_(chain_.joints.size()),
      wrench_(chain_.joints.size()),
      y_(Eigen::MatrixXd::Zero(dof(), rigid_body_regressor_columns(chain_))) {
  const Eigen::Index offsets = dof() * (kInertialParametersPerBody + kFrictionColumnsPerJoint);
  for (Eigen::Index i = 0; i < dof(); ++i) y_(i, offsets + i) = 1.0;
}

void RigidBodyRegressor::evaluate(const double* q, const double* dq, const double* ddq,
                                  const double* coulomb_velocity) noexcept {
  const Eigen::Index n = dof();
  // Forward: motion of each frame, in that frame. The base accelerates upwards against gravity.
  Eigen::Vector3d omega = Eigen::Vector3d::Zero(), domega = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel = -chain_.gravity;
  for (Eigen::Index i = 0; i < n; ++i) {
    const RigidBodyJoint& joint = chain_.joints[static_cast<std::size_t>(i)];
    Eigen::Matrix3d& r = rotation_[static_cast<std::size_t>(i)];
    Eigen::Vector3d& p = position_[static_cast<std::size_t>(i)];
    const Eigen::Vector3d& z = joint.axis;
    p = joint.translation;
    if (joint.type == RigidBodyJoint::Type::revolute) {
      r = joint.rotation * Eigen::AngleAxisd(q[i], z).toRotationMatrix();
    } else {
      r = joint.rotation;
      p += joint.rotation * (z * q[i]);
    }
    // The parent's origin acceleration moved to this origin, then all of it in this frame.
    const Eigen::Vector3d origin_accel = accel + domega.cross(p) + omega.cross(omega.cross(p));
    const Eigen::Vector3d omega_here = r.transpose() * omega;
    accel = r.transpose() * origin_accel;
    domega = r.transpose() * domega;
    omega = omega_here;
    if (joint.type == RigidBodyJoint::Type::revolute) {
      omega += dq[i] * z;
      domega += ddq[i] * z + omega_here.cross(dq[i] * z);
    } else {
      accel += ddq[i] * z + 2.0 * omega.cross(dq[i] * z);
    }
    // Body i's wrench about its origin, per parameter:
    //   f = m a + dw x mc + w x (w x mc),   n = I dw + w x (I w) + mc x a.
    Block& w = wrench_[static_cast<std::size_t>(i)];
    w.setZero();
    w.block<3, 1>(0, 0) = accel;
    const Eigen::Matrix3d sw = skew(omega);
    w.block<3, 3>(0, 1) = skew(domega) + sw * sw;
    w.block<3, 3>(3, 1) = -skew(accel);
    w.block<3, 6>(3, 4) = inertia_product(domega) + sw * inertia_product(omega);
  }
  // Backward: at joint i, the wrenches of bodies i..n-1 (each already in frame i) give row i;
  // then each moves to the parent's frame: f' = R f, n' = R n + p x R f.
  y_.leftCols(n * kInertialParametersPerBody).setZero();
  for (Eigen::Index i = n - 1; i >= 0; --i) {
    const RigidBodyJoint& joint = chain_.joints[static_cast<std::size_t>(i)];
    const bool revolute = joint.type == RigidBodyJoint::Type::revolute;
    for (Eigen::Index j = i; j < n; ++j) {
      Block& w = wrench_[static_cast<std::size_t>(j)];
      y_.block(i, j * kInertialParametersPerBody, 1, kInertialParametersPerBody).noalias() =
          joint.axis.transpose() * (revolute ? w.bottomRows<3>() : w.topRows<3>());
      if (i > 0) {
        const Eigen::Matrix3d& r = rotation_[static_cast<std::size_t>(i)];
        const Eigen::Matrix<double, 3, kInertialParametersPerBody> force = r * w.topRows<3>();
        w.bottomRows<3>() = r * w.bottomRows<3>() + skew(position_[static_cast<std::size_t>(i)]) * force;
        w.topRows<3>() = force;
      }
    }
  }
  const Eigen::Index friction = n * kInertialParametersPerBody;
  for (Eigen::Index i = 0; i < n; ++i) {
    y_(i, friction + 2 * i) = dq[i];
    y_(i, friction + 2 * i + 1) = coulomb_friction_column(dq[i], coulomb_velocity[i]);
  }
  // The offset columns are constant: set once, by the constructor.
}

}  // namespace gpcomp::runtime
