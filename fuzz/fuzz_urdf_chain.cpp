// The URDF to chain conversion (UrdfChainModel::from_string: urdfdom, then gpcomp's checks of
// masses, inertias, axes, origins and limits, then KDL) on arbitrary text. A chain that loads
// must give finite inverse dynamics, mass matrix, potential energy and regressor chain at a few
// states of moderate size: a file whose numbers would make them NaN or infinite must be refused.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include "fuzz_support.hpp"
#include "gpcomp/dynamics/nominal_model.hpp"
#include "gpcomp/runtime/error.hpp"

namespace {

namespace dyn = gpcomp::dynamics;

void check_finite_dynamics(const dyn::UrdfChainModel& chain) {
  const Eigen::Index n = chain.dof();
  if (n <= 0 || chain.joint_names().size() != static_cast<std::size_t>(n)) gpcomp::fuzz::finding("chain without joints");
  for (const double scale : {0.0, 1.0, -30.0}) {
    const Eigen::VectorXd q = Eigen::VectorXd::LinSpaced(n, scale, -scale);
    const Eigen::VectorXd dq = Eigen::VectorXd::Constant(n, scale);
    const Eigen::VectorXd ddq = Eigen::VectorXd::Constant(n, -scale);
    if (!chain.inverse_dynamics(q, dq, ddq).allFinite()) gpcomp::fuzz::finding("inverse dynamics not finite");
    if (!chain.mass_matrix(q).allFinite()) gpcomp::fuzz::finding("mass matrix not finite");
    if (!std::isfinite(chain.potential_energy(q))) gpcomp::fuzz::finding("potential energy not finite");
  }
  if (!std::isfinite(chain.total_mass()) || chain.total_mass() < 0.0) gpcomp::fuzz::finding("total mass not valid");
  // The regressor's view of the chain refuses (bad_model) an axis that does not pass through its
  // frame's origin; the KDL model above has no such limit.
  gpcomp::runtime::RigidBodyChain bodies;
  try {
    bodies = chain.rigid_body_chain();
  } catch (const gpcomp::Error& e) {
    if (e.code() != gpcomp::ErrorCode::bad_model) throw;
    return;
  }
  if (!chain.inertial_parameters().allFinite()) gpcomp::fuzz::finding("inertial parameters not finite");
  if (bodies.joints.size() != static_cast<std::size_t>(n)) gpcomp::fuzz::finding("regressor chain of the wrong size");
  for (const gpcomp::runtime::RigidBodyJoint& joint : bodies.joints) {
    if (!joint.rotation.allFinite() || !joint.translation.allFinite() || !joint.axis.allFinite()) {
      gpcomp::fuzz::finding("regressor chain not finite");
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string xml(reinterpret_cast<const char*>(data), size);
  std::unique_ptr<dyn::UrdfChainModel> chain;
  try {
    chain = dyn::UrdfChainModel::from_string(xml, {}, "fuzz.urdf");
  } catch (const gpcomp::Error&) {
    return 0;
  }
  // A KDL failure (gpcomp::Error, numerical) on a chain that loaded is a finding too: it leaves.
  check_finite_dynamics(*chain);
  return 0;
}
