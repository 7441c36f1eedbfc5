#include "gpcomp/options/residual_settings.hpp"

#include <algorithm>
#include <cmath>

#include "gpcomp/table/table.hpp"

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
  o.tau_scale = s.tau_scale;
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

bag::JointStateLogOptions to_joint_state_log_options(const BagSettings& s, const std::vector<std::string>& joints) {
  if (s.topic.empty()) throw Error(ErrorCode::usage, "BagSettings::topic: no topic");
  for (std::size_t i = 0; i < s.topic.size(); ++i) {
    if (s.topic[i].empty()) throw Error(ErrorCode::usage, "BagSettings::topic: an empty topic name");
    if (std::find(s.topic.begin(), s.topic.begin() + static_cast<std::ptrdiff_t>(i), s.topic[i]) != s.topic.begin() + static_cast<std::ptrdiff_t>(i)) {
      throw Error(ErrorCode::usage, "BagSettings::topic: " + s.topic[i] + " twice");
    }
  }
  bag::JointStateLogOptions o;
  o.topics = s.topic;
  o.time = bag::time_source_from_name(s.time_source);
  o.joints = joints;
  return o;
}

void use_bag_columns(ResidualSettings& s, const bag::JointStateLog& log) {
  if (!s.q.empty() || !s.dq.empty() || !s.ddq.empty() || !s.tau.empty() || !s.time.empty() || s.dt != 0.0 || !s.run.empty()) {
    throw Error(ErrorCode::usage, "ResidualSettings: a bag's columns come from its joint names; name no columns, time step or run");
  }
  s.time = std::string(bag::kTimeColumn);  // a temporary: assigning the literal trips GCC 12's false -Wrestrict (bug 105329)
  for (const std::string& joint : log.joints) {
    s.q.push_back(table::joint_column("q", joint));
    if (log.velocity) s.dq.push_back(table::joint_column("dq", joint));
    s.tau.push_back(table::joint_column("tau", joint));
  }
}

}  // namespace gpcomp::options
