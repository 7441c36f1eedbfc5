// The rbd basis of a fit: the joint-torque regressor of the nominal chain as explicit basis
// functions (explicit_basis.hpp, rigid_body_regressor.hpp), so that
//   residual_j(x) = Y_j(q, dq, ddq) (pi_true - pi_nominal) + friction_j + f_j(x) + noise.
// plan_rigid_body_basis decides, before any hyperparameter is fitted:
//  - which model inputs are each joint's q, dq and ddq: RigidBodyBasisOptions::inputs, or by name,
//    q_<joint> / dq_<joint> / ddq_<joint> (gp-residual's, <joint> the URDF name), else
//    q_<k> / dq_<k> / ddq_<k> (joint k, from 1; gp-sim's), found as table::find_column finds a
//    column (so also under the deprecated q<k>, and a single joint's bare q);
//  - which joint each output models: residual_<joint>, else residual_<k> (or its other
//    spellings), else its position;
//  - the identifiable (base) columns: Y's columns (without the offsets if torque_offset is
//    none), each scaled to unit RMS, over `states` random
//    states drawn uniformly in the data's range of every q, dq and ddq, then QR with column
//    pivoting; a column is kept while its pivot exceeds `rank_tolerance` times the largest.
//    share none: per output, on its joint's row; share outputs: on the stacked rows of every
//    output's joint (what one set of inertial parameters must explain);
//  - each kept column's scale s_k (its RMS over the stacked rows of every output's joint, in
//    either mode), so that beta is of order one.
// Names of the options are the library's; the tools map their flags onto them.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "gpcomp/runtime/explicit_basis.hpp"

namespace gpcomp::train {

struct RigidBodyBasisOptions {
  runtime::RigidBodyChain chain;   // the nominal chain, e.g. dynamics::UrdfChainModel::rigid_body_chain()
  double coulomb_velocity = 0.01;  // v_c of the Coulomb columns tanh(dq / v_c), or where its fit starts
  // learn: each joint's v_c maximises the LML with the hyperparameters; shared: one v_c for every
  // joint, by the evidence of all outputs (fit.hpp says how); fixed: as given.
  enum class CoulombVelocity { learn, shared, fixed } coulomb = CoulombVelocity::learn;
  // joint: a constant column per joint, the torque sensor's offset (tau0_<joint>); none: no
  // offset; run: that column, the offset's mean over runs, and an offset per run around it, a
  // random effect in the exact GP's training covariance (fit.hpp, correlated_noise.hpp).
  enum class TorqueOffset { joint, none, run } torque_offset = TorqueOffset::joint;
  struct Inputs {                  // the model inputs of each joint, base to tip; empty: by name
    std::vector<std::string> q, dq, ddq;
  } inputs;
  // outputs: one beta (one set of inertial parameters) for every output, integrated out jointly;
  // none: one beta per output.
  enum class Share { outputs, none } share = Share::outputs;
  Eigen::Index states = 1000;
  double rank_tolerance = 1e-8;
};

struct RigidBodyBasisPlan {
  runtime::RigidBodyBasis basis;        // for Model::rigid_body
  std::vector<std::string> column_names;  // for Model::basis_names
  std::vector<Eigen::Index> output_joint;                 // per output
  std::vector<std::vector<Eigen::Index>> output_columns;  // per output, into column_names
};

// The checks of plan_rigid_body_basis that need no data: throws gpcomp::Error(usage) for options
// out of range and for inputs or outputs that do not map onto the chain, naming the chain's joints
// and the model's columns. fit_gp calls it before any work.
void check_rigid_body_basis_options(const RigidBodyBasisOptions& options, const std::vector<std::string>& input_names,
                                    const std::vector<std::string>& output_names);

// Throws as check_rigid_body_basis_options does, and too_few_rows without rows.
RigidBodyBasisPlan plan_rigid_body_basis(const RigidBodyBasisOptions& options,
                                         const std::vector<std::string>& input_names,
                                         const std::vector<std::string>& output_names,
                                         const Eigen::Ref<const Eigen::MatrixXd>& inputs, std::uint64_t seed);

// Where output o's Coulomb column sits in `columns` (indices into plan.column_names: the output's
// own, or all of them), or -1 when the plan did not keep it.
Eigen::Index coulomb_column_position(const RigidBodyBasisPlan& plan, std::size_t output,
                                     const std::vector<Eigen::Index>& columns);

// The Coulomb column of a fit that learns v_c, over one joint's velocities v (N rows):
//   g_i = tanh(v_i / v_c),   r = sqrt(mean g^2),   h_i = g_i / (r * target_scale)
// i.e. kept at unit RMS over the data whatever v_c (r is its column scale), so that the evidence
// for v_c weighs the column's shape, not its size under beta's prior. values = h; with
// log_derivative, dh/dlog v_c = (g' - g mean(g g') / r^2) / (r * target_scale), g' = dg/dlog v_c.
// Returns r (1 where every g is 0).
double coulomb_basis_column(const Eigen::Ref<const Eigen::VectorXd>& velocity, double log_velocity, double target_scale,
                            Eigen::VectorXd& values, Eigen::VectorXd* log_derivative = nullptr);

// The box of a learned v_c, from its start v0 and the joint's velocities v: [min(1e-4, v0 / 2),
// max(max |v|, 2 v0)] (beyond the fastest motion the column is the viscous one).
struct CoulombVelocityBounds {
  double lower = 0.0, upper = 0.0;
};
CoulombVelocityBounds coulomb_velocity_bounds(double start, const Eigen::Ref<const Eigen::VectorXd>& velocity);

}  // namespace gpcomp::train
