// Nominal rigid-body inverse dynamics behind one small interface, shared by gp-residual (labels
// from robot logs) and gp-sim --urdf (the controller's model):
//
//   tau_nom = M0(q) ddq + C0(q, dq) dq + g0(q)
//
// UrdfChainModel loads a URDF (urdfdom), takes the serial chain from a base link to a tip link
// (both by name) and evaluates it with orocos KDL's recursive Newton-Euler solver
// (KDL::ChainIdSolver_RNE). Nothing of KDL or urdfdom appears in this header: the library
// gpcomp_dynamics links them privately, and the runtime predictor library knows nothing of it.
//
// URDF to KDL follows kdl_parser's mapping: each link below the base becomes a KDL segment whose
// joint is the link's parent joint (revolute and continuous: rotation about the axis; prismatic:
// translation; fixed: none) placed at the joint's <origin>, and whose inertia is the link's
// <inertial> (mass, centre of mass at the inertial origin, rotational inertia about the centre of
// mass in the inertial frame, rotated into the link frame). Floating and planar joints, and joints
// with <mimic>, are rejected.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "gpcomp/runtime/rigid_body_regressor.hpp"

namespace gpcomp::dynamics {

class NominalModel {
 public:
  virtual ~NominalModel() = default;

  // Number of moving joints n (fixed joints do not count).
  virtual int dof() const = 0;
  // Names of the moving joints, base to tip.
  virtual const std::vector<std::string>& joint_names() const = 0;
  // tau = M0(q) ddq + C0(q, dq) dq + g0(q); q, dq, ddq and tau have n entries. Throws
  // gpcomp::Error (usage) on a size mismatch, (numerical) if the solver fails.
  virtual void inverse_dynamics(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& dq,
                                const Eigen::Ref<const Eigen::VectorXd>& ddq, Eigen::Ref<Eigen::VectorXd> tau) const = 0;
  // Convenience form that allocates its result.
  Eigen::VectorXd inverse_dynamics(const Eigen::VectorXd& q, const Eigen::VectorXd& dq, const Eigen::VectorXd& ddq) const;
};

struct UrdfChainOptions {
  std::string base;  // base link name; empty: the URDF's root link
  std::string tip;   // tip link name; empty: the only leaf of the tree (an error if there are several)
  Eigen::Vector3d gravity = Eigen::Vector3d(0.0, 0.0, -9.81);  // [m/s^2], in the base link's frame
};

// A serial chain of a URDF evaluated by KDL. Not thread-safe (it owns the solver's scratch): use
// one per thread.
class UrdfChainModel final : public NominalModel {
 public:
  // Throws gpcomp::Error: file_not_found (cannot read the file), bad_model (the URDF does not parse,
  // names an unknown link, base is not above tip, an unsupported joint type, no moving joint).
  static std::unique_ptr<UrdfChainModel> from_file(const std::string& path, const UrdfChainOptions& options = {});
  static std::unique_ptr<UrdfChainModel> from_string(const std::string& xml, const UrdfChainOptions& options = {},
                                                     const std::string& source_name = "<string>");
  ~UrdfChainModel() override;

  int dof() const override;
  const std::vector<std::string>& joint_names() const override;
  using NominalModel::inverse_dynamics;
  void inverse_dynamics(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& dq,
                        const Eigen::Ref<const Eigen::VectorXd>& ddq, Eigen::Ref<Eigen::VectorXd> tau) const override;

  const std::string& base_link() const;
  const std::string& tip_link() const;
  const Eigen::Vector3d& gravity() const;
  // Joint-space inertia matrix M0(q), from KDL::ChainDynParam (a second KDL algorithm, for checks).
  Eigen::MatrixXd mass_matrix(const Eigen::VectorXd& q) const;
  // Potential energy V(q) = -sum_i m_i gravity . p_com,i (base frame), from forward kinematics;
  // g0(q) = dV/dq.
  double potential_energy(const Eigen::VectorXd& q) const;
  // Sum of the link masses of the chain [kg].
  double total_mass() const;
  // The chain as the regressor sees it (moving joints only; fixed links folded into the body
  // above them), with this model's gravity, and the nominal inertial parameters pi (10 n, in
  // the regressor's order): Y(q, dq, ddq) pi with zero friction equals inverse_dynamics.
  runtime::RigidBodyChain rigid_body_chain() const;
  Eigen::VectorXd inertial_parameters() const;

 private:
  struct Impl;
  explicit UrdfChainModel(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace gpcomp::dynamics
