#include "gpcomp/dynamics/nominal_model.hpp"

#include <fstream>
#include <sstream>
#include <utility>

#include "gpcomp/runtime/error.hpp"
#include "kdl_chain.hpp"

namespace gpcomp::dynamics {
using runtime::RigidBodyChain;
using runtime::RigidBodyJoint;
using runtime::kInertialParametersPerBody;


Eigen::VectorXd NominalModel::inverse_dynamics(const Eigen::VectorXd& q, const Eigen::VectorXd& dq,
                                               const Eigen::VectorXd& ddq) const {
  Eigen::VectorXd tau(dof());
  inverse_dynamics(q, dq, ddq, tau);
  return tau;
}

struct UrdfChainModel::Impl {
  std::string source;
  Eigen::Vector3d gravity;
  std::unique_ptr<detail::KdlChain> chain;
  // Contiguous copies of the arguments (an Eigen::Ref may have a stride).
  mutable Eigen::VectorXd q, dq, ddq, tau;
};

UrdfChainModel::UrdfChainModel(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
UrdfChainModel::~UrdfChainModel() = default;

std::unique_ptr<UrdfChainModel> UrdfChainModel::from_file(const std::string& path, const UrdfChainOptions& options) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(ErrorCode::file_not_found, path + ": cannot open the URDF file");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw Error(ErrorCode::file_not_found, path + ": cannot read the URDF file");
  return from_string(text.str(), options, path);
}

std::unique_ptr<UrdfChainModel> UrdfChainModel::from_string(const std::string& xml, const UrdfChainOptions& options,
                                                            const std::string& source) {
  if (!options.gravity.allFinite()) throw Error(ErrorCode::usage, source + ": the gravity vector must be finite");
  const double gravity[3] = {options.gravity[0], options.gravity[1], options.gravity[2]};
  auto impl = std::make_unique<Impl>();
  impl->source = source;
  impl->gravity = options.gravity;
  impl->chain = detail::KdlChain::from_urdf(xml, options.base, options.tip, gravity, source);
  const Eigen::Index n = impl->chain->dof();
  impl->q.resize(n);
  impl->dq.resize(n);
  impl->ddq.resize(n);
  impl->tau.resize(n);
  return std::unique_ptr<UrdfChainModel>(new UrdfChainModel(std::move(impl)));
}

int UrdfChainModel::dof() const { return static_cast<int>(impl_->chain->dof()); }
const std::vector<std::string>& UrdfChainModel::joint_names() const { return impl_->chain->joint_names(); }
const std::string& UrdfChainModel::base_link() const { return impl_->chain->base(); }
const std::string& UrdfChainModel::tip_link() const { return impl_->chain->tip(); }
const Eigen::Vector3d& UrdfChainModel::gravity() const { return impl_->gravity; }

void UrdfChainModel::inverse_dynamics(const Eigen::Ref<const Eigen::VectorXd>& q,
                                      const Eigen::Ref<const Eigen::VectorXd>& dq,
                                      const Eigen::Ref<const Eigen::VectorXd>& ddq, Eigen::Ref<Eigen::VectorXd> tau) const {
  const Eigen::Index n = dof();
  if (q.size() != n || dq.size() != n || ddq.size() != n || tau.size() != n) {
    throw Error(ErrorCode::usage, impl_->source + ": inverse dynamics of a " + std::to_string(n) +
                                      "-joint chain needs q, dq, ddq and tau of size " + std::to_string(n));
  }
  impl_->q = q;
  impl_->dq = dq;
  impl_->ddq = ddq;
  const int status = impl_->chain->inverse_dynamics(impl_->q.data(), impl_->dq.data(), impl_->ddq.data(), impl_->tau.data());
  if (status < 0) {
    throw Error(ErrorCode::numerical, impl_->source + ": KDL's inverse dynamics failed: " + impl_->chain->error_text(status));
  }
  tau = impl_->tau;
}

Eigen::MatrixXd UrdfChainModel::mass_matrix(const Eigen::VectorXd& q) const {
  const Eigen::Index n = dof();
  if (q.size() != n) throw Error(ErrorCode::usage, impl_->source + ": mass_matrix: q has the wrong size");
  Eigen::MatrixXd m(n, n);
  if (impl_->chain->mass_matrix(q.data(), m.data()) < 0) {
    throw Error(ErrorCode::numerical, impl_->source + ": KDL's joint-space inertia failed");
  }
  return m;
}

double UrdfChainModel::potential_energy(const Eigen::VectorXd& q) const {
  if (q.size() != dof()) throw Error(ErrorCode::usage, impl_->source + ": potential_energy: q has the wrong size");
  return impl_->chain->potential_energy(q.data());
}

double UrdfChainModel::total_mass() const { return impl_->chain->total_mass(); }

RigidBodyChain UrdfChainModel::rigid_body_chain() const {
  RigidBodyChain chain;
  chain.gravity = impl_->gravity;
  for (const detail::KdlChain::Body& body : impl_->chain->bodies()) {
    RigidBodyJoint joint;
    joint.name = body.joint;
    joint.type = body.prismatic ? RigidBodyJoint::Type::prismatic : RigidBodyJoint::Type::revolute;
    joint.rotation = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(body.rotation);
    joint.translation = Eigen::Map<const Eigen::Vector3d>(body.translation);
    joint.axis = Eigen::Map<const Eigen::Vector3d>(body.axis);
    chain.joints.push_back(std::move(joint));
  }
  return chain;
}

Eigen::VectorXd UrdfChainModel::inertial_parameters() const {
  const std::vector<detail::KdlChain::Body> bodies = impl_->chain->bodies();
  Eigen::VectorXd pi(static_cast<Eigen::Index>(bodies.size()) * kInertialParametersPerBody);
  for (std::size_t j = 0; j < bodies.size(); ++j) {
    pi.segment<kInertialParametersPerBody>(static_cast<Eigen::Index>(j) * kInertialParametersPerBody) =
        Eigen::Map<const Eigen::Matrix<double, kInertialParametersPerBody, 1>>(bodies[j].inertial);
  }
  return pi;
}

}  // namespace gpcomp::dynamics
