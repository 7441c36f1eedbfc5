#include "gpcomp/options/residual_settings.hpp"

#include <cmath>

#include "gpcomp/runtime/error.hpp"

namespace gpcomp::options {

dynamics::UrdfChainOptions to_urdf_chain_options(const ChainSettings& s) {
  if (s.gravity.size() != 3) {
    throw Error(ErrorCode::usage, "ChainSettings::gravity needs 3 values, got " + std::to_string(s.gravity.size()));
  }
  for (const double g : s.gravity) {
    if (!std::isfinite(g)) throw Error(ErrorCode::usage, "ChainSettings::gravity must be finite");
  }
  dynamics::UrdfChainOptions chain;
  chain.base = s.base;
  chain.tip = s.tip;
  chain.gravity = Eigen::Vector3d(s.gravity[0], s.gravity[1], s.gravity[2]);
  return chain;
}

dynamics::ResidualLogOptions to_residual_log_options(const ResidualSettings& s) {
  dynamics::ResidualLogOptions o;
  o.q = s.q;
  o.dq = s.dq;
  o.ddq = s.ddq;
  o.tau = s.tau;
  o.time = s.time;
  o.dt = s.dt;
  o.run = s.run;
  o.differentiation = dynamics::DifferentiationMethod::parse(s.differentiate);
  o.lowpass_hz = s.lowpass;
  o.max_gap = s.max_gap;
  o.trim = s.trim;
  o.features = dynamics::parse_features(s.features);
  dynamics::check_log_options(o);
  return o;
}

}  // namespace gpcomp::options
