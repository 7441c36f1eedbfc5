// The log -> residual settings (gp-residual, gpcomp.residuals) the way a user writes them: column
// names, the differentiation and feature lists as text ("savgol:31:3", "q,dq,ddq"), the chain as
// link names and three gravity numbers, each with its default. to_residual_log_options and
// to_urdf_chain_options parse them into dynamics' typed options; what needs the chain's joints
// (column counts) dynamics::check_options checks once the URDF is read. Errors name the field
// (ChainSettings::gravity, ResidualLogOptions::lowpass_hz), which with_setting_names turns into a
// front end's spelling. Plain structs; the functions are stateless and thread-safe.
#pragma once

#include <string>
#include <vector>

#include "gpcomp/bag/joint_state_log.hpp"
#include "gpcomp/dynamics/nominal_model.hpp"
#include "gpcomp/dynamics/residual_log.hpp"

namespace gpcomp::options {

// A chain out of a URDF: base and tip links (empty: the root, the only leaf) and gravity in the
// base frame [m/s^2]. gp-fit's FitSettings carries the same three fields for --basis rbd.
struct ChainSettings {
  std::string base, tip;
  std::vector<double> gravity{0.0, 0.0, -9.81};
};

struct ResidualSettings {
  std::vector<std::string> q, dq, ddq, tau;  // column names, one per joint, base to tip
  std::vector<double> tau_scale;             // per joint, multiplies tau (a sign, units); empty: 1
  std::string time;                          // time column, or empty with dt > 0
  double dt = 0.0;                           // [s]
  std::string run;                           // optional run column
  std::string differentiate = "central";     // central or savgol:W:P (DifferentiationMethod::parse)
  double lowpass = 0.0;                      // [Hz], 0: none
  double max_gap = 2.0;
  int trim = 0;
  std::string features = "q,dq,ddq";         // dynamics::parse_features
  ChainSettings chain;
};

// A ROS 2 bag as the log: its JointState topics and which time to use.
struct BagSettings {
  std::vector<std::string> topic{"/joint_states"};  // JointState topics, in order of precedence
  std::string time_source = "header";  // header or receive (bag::time_source_from_name)
};

// Throws gpcomp::Error (usage) for no topic, an empty or repeated one, or another time source.
// `joints`: those to read (a chain's), or empty for all.
bag::JointStateLogOptions to_joint_state_log_options(const BagSettings& settings, const std::vector<std::string>& joints);

// The column settings of a log read from a bag (bag::JointStateLog's columns): time "t", q_,
// dq_ (when the bag has velocities) and tau_ of each joint; the others are left as they are.
// Throws usage when `settings` already names columns, a time step or a run column: a bag's
// columns come from its joint names.
void use_bag_columns(ResidualSettings& settings, const bag::JointStateLog& log);

// Throws gpcomp::Error (usage) unless gravity has three finite values.
dynamics::UrdfChainOptions to_urdf_chain_options(const ChainSettings& settings);

// Parses differentiate and features and copies the rest; every check that does not need the
// chain is made here (dynamics::check_options), so a bad setting is refused before the URDF or
// the log is read.
dynamics::ResidualLogOptions to_residual_log_options(const ResidualSettings& settings);

}  // namespace gpcomp::options
