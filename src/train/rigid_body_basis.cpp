#include "gpcomp/train/rigid_body_basis.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <random>

#include <Eigen/QR>

#include "gpcomp/runtime/error.hpp"
#include "gpcomp/table/table.hpp"

namespace gpcomp::train {
using runtime::RigidBodyBasis;
using runtime::RigidBodyChain;
using runtime::RigidBodyJoint;
using runtime::RigidBodyRegressor;
using runtime::kOffsetColumnsPerJoint;
using runtime::kFrictionColumnsPerJoint;
using runtime::kInertialParametersPerBody;
using runtime::rigid_body_chain_problem;
using runtime::rigid_body_regressor_column_names;

namespace {

using Eigen::Index;

std::string joined(const std::vector<std::string>& names) {
  std::string out;
  for (const std::string& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

std::vector<std::string> joint_names(const RigidBodyChain& chain) {
  std::vector<std::string> names;
  for (const RigidBodyJoint& j : chain.joints) names.push_back(j.name);
  return names;
}

std::optional<Index> find(const std::vector<std::string>& names, const std::string& name) {
  const auto it = std::find(names.begin(), names.end(), name);
  if (it == names.end()) return std::nullopt;
  return static_cast<Index>(it - names.begin());
}

// The model inputs of one kind (q, dq or ddq) for every joint.
std::vector<Index> map_inputs(const std::string& kind, const std::vector<std::string>& given,
                              const RigidBodyChain& chain, const std::vector<std::string>& input_names) {
  const std::vector<std::string> joints = joint_names(chain);
  const auto complain = [&](const std::string& what) {
    throw Error(ErrorCode::usage, "rbd basis: " + what + "; the chain's joints are " + joined(joints) +
                                      "; the model's inputs are " + joined(input_names) +
                                      "; map them explicitly as q=a,b;dq=c,d;ddq=e,f");
  };
  std::vector<Index> indices;
  if (!given.empty()) {
    if (given.size() != joints.size()) {
      complain(std::to_string(given.size()) + " " + kind + " inputs given for a chain of " + std::to_string(joints.size()) + " joints");
    }
    for (const std::string& name : given) {
      const std::optional<Index> at = find(input_names, name);
      if (!at) complain(kind + " input '" + name + "' is not among the model's inputs");
      indices.push_back(*at);
    }
    return indices;
  }
  for (std::size_t k = 0; k < joints.size(); ++k) {
    // The column convention (table.hpp): q_<URDF joint name>, else q_<k>, k from 1 (under its
    // other spellings too: q<k>, a single joint's bare q).
    const std::string by_name = table::joint_column(kind, joints[k]);
    const std::string by_number = table::joint_column(kind, static_cast<int>(k) + 1);
    std::optional<Index> at = find(input_names, by_name);
    if (!at) {
      if (const std::optional<std::size_t> found = table::find_column(input_names, by_number)) at = static_cast<Index>(*found);
    }
    if (!at) complain("no input " + by_name + " or " + by_number + " for joint '" + joints[k] + "'");
    indices.push_back(*at);
  }
  return indices;
}

std::vector<Index> map_outputs(const RigidBodyChain& chain, const std::vector<std::string>& output_names) {
  const std::vector<std::string> joints = joint_names(chain);
  std::vector<Index> out;
  for (std::size_t o = 0; o < output_names.size(); ++o) {
    const std::string& name = output_names[o];
    std::optional<Index> joint;
    for (std::size_t k = 0; k < joints.size() && !joint; ++k) {
      const bool by_number = table::find_column({name}, table::joint_column("residual", static_cast<int>(k) + 1)).has_value();
      if (name == table::joint_column("residual", joints[k]) || by_number) joint = static_cast<Index>(k);
    }
    if (!joint && o < joints.size()) joint = static_cast<Index>(o);
    if (!joint) {
      throw Error(ErrorCode::usage, "rbd basis: output '" + name + "' is neither residual_<joint> nor residual_<k>, and its position " +
                                        std::to_string(o + 1) + " is past the chain's " + std::to_string(joints.size()) +
                                        " joints (" + joined(joints) + "); the model's outputs are " + joined(output_names));
    }
    for (std::size_t earlier = 0; earlier < o; ++earlier) {
      if (out[earlier] == *joint) {
        throw Error(ErrorCode::usage, "rbd basis: outputs '" + output_names[earlier] + "' and '" + name + "' both model joint '" +
                                          joints[static_cast<std::size_t>(*joint)] + "'");
      }
    }
    out.push_back(*joint);
  }
  return out;
}

// The identifiable columns among `candidates` of a stacked regressor (rows: states), scaled to unit
// RMS first; increasing.
std::vector<Index> identifiable_columns(const Eigen::MatrixXd& stacked, double tolerance) {
  const Eigen::VectorXd rms = (stacked.colwise().squaredNorm() / static_cast<double>(stacked.rows())).cwiseSqrt().transpose();
  const double largest = rms.size() > 0 ? rms.maxCoeff() : 0.0;
  std::vector<Index> nonzero;
  for (Index c = 0; c < stacked.cols(); ++c) {
    if (rms[c] > 1e-12 * largest) nonzero.push_back(c);
  }
  Eigen::MatrixXd scaled(stacked.rows(), static_cast<Index>(nonzero.size()));
  for (std::size_t k = 0; k < nonzero.size(); ++k) scaled.col(static_cast<Index>(k)) = stacked.col(nonzero[k]) / rms[nonzero[k]];
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(scaled);
  qr.setThreshold(tolerance);
  std::vector<Index> kept;
  for (Index k = 0; k < qr.rank(); ++k) kept.push_back(nonzero[static_cast<std::size_t>(qr.colsPermutation().indices()[k])]);
  std::sort(kept.begin(), kept.end());
  return kept;
}

}  // namespace

void check_rigid_body_basis_options(const RigidBodyBasisOptions& options, const std::vector<std::string>& input_names,
                                    const std::vector<std::string>& output_names) {
  if (!(options.coulomb_velocity > 0.0) || !std::isfinite(options.coulomb_velocity)) {
    throw Error(ErrorCode::usage, "rbd basis: the Coulomb velocity must be positive and finite");
  }
  if (options.states < 1) throw Error(ErrorCode::usage, "rbd basis: at least one identification state is needed");
  // What validate_model would refuse after the fit, refused before it.
  if (const std::string problem = rigid_body_chain_problem(options.chain); !problem.empty()) {
    throw Error(ErrorCode::usage, "rbd basis: " + problem);
  }
  map_inputs("q", options.inputs.q, options.chain, input_names);
  map_inputs("dq", options.inputs.dq, options.chain, input_names);
  map_inputs("ddq", options.inputs.ddq, options.chain, input_names);
  map_outputs(options.chain, output_names);
}

RigidBodyBasisPlan plan_rigid_body_basis(const RigidBodyBasisOptions& options, const std::vector<std::string>& input_names,
                                         const std::vector<std::string>& output_names,
                                         const Eigen::Ref<const Eigen::MatrixXd>& inputs, std::uint64_t seed) {
  const RigidBodyChain& chain = options.chain;
  check_rigid_body_basis_options(options, input_names, output_names);
  if (inputs.rows() < 1) throw Error(ErrorCode::too_few_rows, "rbd basis: no rows");
  RigidBodyBasisPlan plan;
  RigidBodyBasis& basis = plan.basis;
  basis.chain = chain;
  const auto n = static_cast<Index>(chain.joints.size());
  basis.coulomb_velocity = Eigen::VectorXd::Constant(n, options.coulomb_velocity);
  basis.q_inputs = map_inputs("q", options.inputs.q, chain, input_names);
  basis.dq_inputs = map_inputs("dq", options.inputs.dq, chain, input_names);
  basis.ddq_inputs = map_inputs("ddq", options.inputs.ddq, chain, input_names);
  plan.output_joint = map_outputs(chain, output_names);

  // The regressor's rows of the outputs' joints over random states in the data's box.
  RigidBodyRegressor regressor(chain);
  const Index total = regressor.matrix().cols();
  const Eigen::RowVectorXd low = inputs.colwise().minCoeff(), high = inputs.colwise().maxCoeff();
  std::mt19937_64 rng(seed ^ 0x9e3779b97f4a7c15ULL);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const auto outputs = plan.output_joint.size();
  std::vector<Eigen::MatrixXd> rows(outputs, Eigen::MatrixXd(options.states, total));
  Eigen::VectorXd q(n), dq(n), ddq(n);
  const auto draw = [&](const std::vector<Index>& columns, Eigen::VectorXd& into) {
    for (Index i = 0; i < n; ++i) {
      const Index c = columns[static_cast<std::size_t>(i)];
      into[i] = low[c] + (high[c] - low[c]) * unit(rng);
    }
  };
  for (Index s = 0; s < options.states; ++s) {
    draw(basis.q_inputs, q);
    draw(basis.dq_inputs, dq);
    draw(basis.ddq_inputs, ddq);
    regressor.evaluate(q.data(), dq.data(), ddq.data(), basis.coulomb_velocity.data());
    for (std::size_t o = 0; o < outputs; ++o) rows[o].row(s) = regressor.matrix().row(plan.output_joint[o]);
  }
  if (options.torque_offset == RigidBodyBasisOptions::TorqueOffset::none) {  // zero columns are never kept
    for (Eigen::MatrixXd& r : rows) r.rightCols(n * kOffsetColumnsPerJoint).setZero();
  }
  Eigen::MatrixXd stacked(options.states * static_cast<Index>(outputs), total);
  for (std::size_t o = 0; o < outputs; ++o) stacked.middleRows(static_cast<Index>(o) * options.states, options.states) = rows[o];

  // The model's columns, and each output's among them.
  std::vector<std::vector<Index>> per_output(outputs);
  std::vector<Index> columns;
  if (options.share == RigidBodyBasisOptions::Share::none) {
    for (std::size_t o = 0; o < outputs; ++o) {
      per_output[o] = identifiable_columns(rows[o], options.rank_tolerance);
      columns.insert(columns.end(), per_output[o].begin(), per_output[o].end());
    }
    std::sort(columns.begin(), columns.end());
    columns.erase(std::unique(columns.begin(), columns.end()), columns.end());
  } else {
    columns = identifiable_columns(stacked, options.rank_tolerance);
    for (std::size_t o = 0; o < outputs; ++o) {  // an output keeps the shared columns its row depends on
      const double largest = rows[o].cwiseAbs().maxCoeff();
      for (Index c : columns) {
        if (rows[o].col(c).cwiseAbs().maxCoeff() > 1e-12 * largest) per_output[o].push_back(c);
      }
    }
  }
  const std::vector<std::string> all_names = rigid_body_regressor_column_names(chain);
  basis.columns = columns;
  basis.column_scale.resize(static_cast<Index>(columns.size()));
  for (std::size_t k = 0; k < columns.size(); ++k) {
    plan.column_names.push_back(all_names[static_cast<std::size_t>(columns[k])]);
    const double rms = std::sqrt(stacked.col(columns[k]).squaredNorm() / static_cast<double>(stacked.rows()));
    basis.column_scale[static_cast<Index>(k)] = rms > 0.0 ? rms : 1.0;
  }
  for (std::size_t o = 0; o < outputs; ++o) {
    std::vector<Index> positions;
    for (Index c : per_output[o]) {
      positions.push_back(static_cast<Index>(std::lower_bound(columns.begin(), columns.end(), c) - columns.begin()));
    }
    plan.output_columns.push_back(std::move(positions));
  }
  return plan;
}

Index coulomb_column_position(const RigidBodyBasisPlan& plan, std::size_t output, const std::vector<Index>& columns) {
  const auto n = static_cast<Index>(plan.basis.chain.joints.size());
  const Index wanted = n * kInertialParametersPerBody + kFrictionColumnsPerJoint * plan.output_joint[output] + 1;
  for (std::size_t k = 0; k < columns.size(); ++k) {
    if (plan.basis.columns[static_cast<std::size_t>(columns[k])] == wanted) return static_cast<Index>(k);
  }
  return -1;
}

double coulomb_basis_column(const Eigen::Ref<const Eigen::VectorXd>& velocity, double log_velocity, double target_scale,
                            Eigen::VectorXd& values, Eigen::VectorXd* log_derivative) {
  const double v_c = std::exp(log_velocity);
  const Index n = velocity.size();
  values.resize(n);
  for (Index i = 0; i < n; ++i) values[i] = runtime::coulomb_friction_column(velocity[i], v_c);
  const double mean_square = n > 0 ? values.squaredNorm() / static_cast<double>(n) : 0.0;
  const double r = mean_square > 0.0 ? std::sqrt(mean_square) : 1.0;
  if (log_derivative != nullptr) {
    Eigen::VectorXd& d = *log_derivative;
    d.resize(n);
    for (Index i = 0; i < n; ++i) d[i] = runtime::coulomb_friction_column_log_derivative(velocity[i], v_c);
    if (mean_square > 0.0) d -= values * (values.dot(d) / (static_cast<double>(n) * mean_square));
    d /= r * target_scale;
  }
  values /= r * target_scale;
  return r;
}

CoulombVelocityBounds coulomb_velocity_bounds(double start, const Eigen::Ref<const Eigen::VectorXd>& velocity) {
  const double fastest = velocity.size() > 0 ? velocity.cwiseAbs().maxCoeff() : 0.0;
  return {std::min(1e-4, 0.5 * start), std::max(fastest, 2.0 * start)};
}

}  // namespace gpcomp::train
