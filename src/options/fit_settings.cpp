#include "gpcomp/options/fit_settings.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "gpcomp/dynamics/nominal_model.hpp"
#include "gpcomp/options/parameter_values.hpp"
#include "gpcomp/runtime/error.hpp"

namespace gpcomp::options {
using runtime::BasisFamily;

namespace {

struct CoulombVelocitySetting {
  train::RigidBodyBasisOptions::CoulombVelocity mode = train::RigidBodyBasisOptions::CoulombVelocity::learn;
  double value = 0.01;  // the fixed value, or where learning starts
};

// "learn", "learn:V0", "shared", "shared:V0" or "V", V and V0 positive and finite.
CoulombVelocitySetting parse_coulomb_velocity(const std::string& text) {
  using Mode = train::RigidBodyBasisOptions::CoulombVelocity;
  const auto fail = [&] {
    throw Error(ErrorCode::usage, "FitSettings::coulomb_velocity '" + text +
                                      "' is not learn, learn:V0, shared, shared:V0 or a velocity V > 0 (rad/s or m/s)");
  };
  CoulombVelocitySetting setting;
  std::string number = text;
  for (const auto& [word, mode] : {std::pair{std::string("learn"), Mode::learn}, std::pair{std::string("shared"), Mode::shared}}) {
    if (text == word) {
      setting.mode = mode;
      return setting;
    }
    if (text.rfind(word + ":", 0) == 0) {
      setting.mode = mode;
      number = text.substr(word.size() + 1);
    }
  }
  if (number == text) setting.mode = Mode::fixed;
  std::size_t used = 0;
  try {
    setting.value = std::stod(number, &used);
  } catch (const std::exception&) {
    fail();
  }
  if (used != number.size() || !(setting.value > 0.0) || !std::isfinite(setting.value)) fail();
  return setting;
}

// The checks a command line's parser would make, for callers without one (Python).
void check_rigid_body_fields(const FitSettings& f, bool rbd) {
  if (f.basis_share != "none" && f.basis_share != "outputs") {
    throw Error(ErrorCode::usage, "FitSettings::basis_share must be outputs or none, got '" + f.basis_share + "'");
  }
  to_urdf_chain_options(f.chain);
  parse_coulomb_velocity(f.coulomb_velocity);
  if (f.torque_offset != "joint" && f.torque_offset != "none" && f.torque_offset != "run") {
    throw Error(ErrorCode::usage, "FitSettings::torque_offset must be joint, run or none, got '" + f.torque_offset + "'");
  }
  if (rbd && f.urdf.empty()) throw Error(ErrorCode::usage, "FitSettings::basis rbd needs FitSettings::urdf (the nominal model's URDF)");
  if (!rbd && (!f.urdf.empty() || !f.basis_inputs.empty())) {
    throw Error(ErrorCode::usage, std::string(f.urdf.empty() ? "FitSettings::basis_inputs" : "FitSettings::urdf") +
                                      " belongs to FitSettings::basis rbd");
  }
}

train::RigidBodyBasisOptions rigid_body_options(const FitSettings& f) {
  train::RigidBodyBasisOptions o;
  o.chain = dynamics::UrdfChainModel::from_file(f.urdf, to_urdf_chain_options(f.chain))->rigid_body_chain();
  const CoulombVelocitySetting coulomb = parse_coulomb_velocity(f.coulomb_velocity);
  o.coulomb_velocity = coulomb.value;
  o.coulomb = coulomb.mode;
  using TorqueOffset = train::RigidBodyBasisOptions::TorqueOffset;
  o.torque_offset = f.torque_offset == "none" ? TorqueOffset::none : f.torque_offset == "run" ? TorqueOffset::run : TorqueOffset::joint;
  o.share = f.basis_share == "none" ? train::RigidBodyBasisOptions::Share::none : train::RigidBodyBasisOptions::Share::outputs;
  if (!f.basis_inputs.empty()) o.inputs = parse_basis_inputs(f.basis_inputs);
  return o;
}

}  // namespace

train::FitOptions to_fit_options(const FitSettings& f) {
  train::FitOptions o;
  o.objective = train::objective_from_name(f.objective);
  o.noise = train::noise_from_name(f.noise);
  o.method = train::method_from_name(f.method);
  o.inducing = f.inducing;
  o.inducing_init = train::inducing_init_from_name(f.inducing_init);
  o.subset = train::subset_from_name(f.subset);
  o.optimize_inducing = f.optimize_inducing;
  o.block_rows = f.block_rows;
  o.optimizer.name = f.optimizer;
  o.optimizer.max_iterations = f.max_iters;
  o.restarts = f.restarts;
  o.seed = f.seed;
  if (!f.bounds.empty()) o.bounds = parse_bounds(f.bounds);
  if (!f.prior.empty()) o.priors = parse_priors(f.prior);
  if (!f.init.empty()) o.initial_values = parse_initial_values(f.init);
  o.basis = train::parse_basis_family(f.basis);
  o.basis_prior = train::parse_basis_prior(f.basis_prior);
  const bool rbd = o.basis == BasisFamily::rbd;
  check_rigid_body_fields(f, rbd);
  if (rbd) o.rigid_body = rigid_body_options(f);
  return o;
}

train::RigidBodyBasisOptions::Inputs parse_basis_inputs(const std::string& text) {
  train::RigidBodyBasisOptions::Inputs inputs;
  const auto fail = [&](const std::string& what) -> void {
    throw Error(ErrorCode::usage, "FitSettings::basis_inputs '" + text + "': " + what + " (expected q=a,b;dq=c,d;ddq=e,f)");
  };
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t end = std::min(text.find(';', start), text.size());
    const std::string part = text.substr(start, end - start);
    const std::size_t equals = part.find('=');
    if (equals == std::string::npos) fail("'" + part + "' has no '='");
    const std::string kind = part.substr(0, equals);
    std::vector<std::string>* into = kind == "q" ? &inputs.q : kind == "dq" ? &inputs.dq : kind == "ddq" ? &inputs.ddq : nullptr;
    if (into == nullptr) fail("'" + kind + "' is not q, dq or ddq");
    if (!into->empty()) fail(kind + " is given twice");
    std::size_t at = equals + 1;
    while (at <= part.size()) {
      const std::size_t comma = std::min(part.find(',', at), part.size());
      const std::string name = part.substr(at, comma - at);
      if (name.empty()) fail("an empty column name in " + kind);
      into->push_back(name);
      at = comma + 1;
    }
    start = end + 1;
  }
  if (inputs.q.empty() || inputs.dq.empty() || inputs.ddq.empty()) fail("q, dq and ddq must all be given");
  return inputs;
}

}  // namespace gpcomp::options
