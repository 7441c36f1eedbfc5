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

// Throws gpcomp::Error (usage) unless gravity has three finite values.
dynamics::UrdfChainOptions to_urdf_chain_options(const ChainSettings& settings);

// Parses differentiate and features and copies the rest; every check that does not need the
// chain is made here (dynamics::check_options), so a bad setting is refused before the URDF or
// the log is read.
dynamics::ResidualLogOptions to_residual_log_options(const ResidualSettings& settings);

}  // namespace gpcomp::options
