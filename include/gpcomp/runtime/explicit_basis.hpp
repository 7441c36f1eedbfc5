// Explicit basis functions h of the semi-parametric GP (Rasmussen & Williams sec. 2.7),
//   y = h(x)^T beta + f(z) + noise,
// the one definition of each family, used by the trainer to build H and by the predictor at run
// time. Constant and linear act on the model's standardised inputs z (d of them), the same for
// every output:
//   none       p = 0
//   constant   h = [1]                    p = 1
//   linear     h = [1, z_1, ..., z_d]     p = d + 1
// rbd acts on the raw inputs x: the joint-torque regressor of a nominal chain
// (rigid_body_regressor.hpp) read at each joint's q, dq and ddq inputs. Output o models joint
// j_o's torque residual, and its basis is row j_o of Y on the output's columns c (indices into
// RigidBodyBasis::columns), in the output's standardised units:
//   rbd        h_k = Y(x)[j_o, columns[c_k]] / (column_scale[c_k] * target_scale_o)
// so that target_scale_o h^T beta = sum_k Y_k beta_k / column_scale_k: beta_k / column_scale_k is
// the correction to base parameter k, in physical units, whichever output it is seen from (the
// named inertial parameter or friction coefficient, plus the dropped ones that act through the
// same column, e.g. an outer link's mass through an inner link's first moment).
#pragma once

#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "gpcomp/runtime/rigid_body_regressor.hpp"

namespace gpcomp::runtime {

enum class BasisFamily { none, constant, linear, rbd };

const char* basis_family_name(BasisFamily family) noexcept;
// nullopt for any name but "none", "constant", "linear", "rbd".
std::optional<BasisFamily> basis_family_from_name(std::string_view name) noexcept;

// p, the number of basis columns of the input-only families for d inputs (none, constant,
// linear); rbd's are per output (OutputModel::basis_columns).
Eigen::Index basis_size(BasisFamily family, Eigen::Index input_dim) noexcept;

// h(z) into h[0 .. p) for none, constant and linear: no allocation.
void evaluate_basis(BasisFamily family, const double* z, Eigen::Index input_dim, double* h) noexcept;

// What the rbd family needs at run time.
struct RigidBodyBasis {
  RigidBodyChain chain;           // the nominal chain's kinematics and gravity (n joints)
  Eigen::VectorXd coulomb_velocity; // v_c of each joint's Coulomb column, n entries [rad/s or m/s]
  // The model inputs that hold each joint's q, dq and ddq (n indices each).
  std::vector<Eigen::Index> q_inputs, dq_inputs, ddq_inputs;
  std::vector<Eigen::Index> columns;  // the model's basis columns, as regressor columns (0 .. 13 n)
  Eigen::VectorXd column_scale;       // s_k > 0 per basis column
};

// Evaluates any family for one input point, for every output in turn: set_input computes what the
// outputs share (for rbd, the regressor), output_basis reads one output's h. Owns its scratch
// (allocated by the constructor); set_input and output_basis allocate nothing. One per thread;
// `rigid_body` (rbd only) must outlive it.
class BasisEvaluator {
 public:
  BasisEvaluator(BasisFamily family, const RigidBodyBasis* rigid_body, Eigen::Index input_dim);

  BasisFamily family() const noexcept { return family_; }
  // x: the raw input (d entries), z: the standardised one.
  void set_input(const double* x, const double* z) noexcept;
  // h of one output into h[0 .. p): rbd uses joint and columns (OutputModel::basis_joint,
  // basis_columns) and the output's target scale; the other families ignore them.
  void output_basis(Eigen::Index joint, std::span<const Eigen::Index> columns, double target_scale,
                    double* h) const noexcept;

 private:
  BasisFamily family_;
  const RigidBodyBasis* rigid_body_;
  Eigen::Index input_dim_;
  const double* z_ = nullptr;
  std::optional<RigidBodyRegressor> regressor_;
  Eigen::VectorXd q_, dq_, ddq_;
};

}  // namespace gpcomp::runtime

#ifndef GPCOMP_NO_DEPRECATED_NAMES
// The names before the move to gpcomp::runtime, kept so that consumers do not break.
namespace gpcomp {
using runtime::BasisFamily;
using runtime::basis_family_name;
using runtime::basis_family_from_name;
using runtime::basis_size;
using runtime::evaluate_basis;
using runtime::RigidBodyBasis;
using runtime::BasisEvaluator;
}  // namespace gpcomp
#endif
