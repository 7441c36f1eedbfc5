// The fit and cross-validation settings the way a user writes them: names and text ("auto",
// "normal:10", "noise_variance=1e-6:1") and numbers, each with its default. The command-line
// tools bind their flags to these fields, the Python package its keywords, so that defaults,
// parsing and checks have one definition. to_fit_options turns FitSettings into the typed
// gpcomp::train::FitOptions, checking every field; errors name the field ("FitSettings::basis_share
// must be ...") or, for what fit_gp checks, FitOptions' field. Plain structs; the functions are
// stateless and thread-safe.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "gpcomp/options/residual_settings.hpp"
#include "gpcomp/train/fit.hpp"

namespace gpcomp::options {

struct FitSettings {
  std::string objective = "lml";       // lml or loo (train::objective_from_name)
  std::string noise = "white";         // white or ou (train::noise_from_name)
  std::string method = "auto";         // auto, exact, sod, fitc, vfe
  long inducing = 0;                   // 0: the method's default (FitOptions::inducing)
  std::string inducing_init = "kmeans";
  std::string subset = "random";
  bool optimize_inducing = false;
  long block_rows = 256;
  std::string optimizer = "auto";
  int restarts = 0;
  std::uint64_t seed = 0;
  int max_iters = 1000;
  // parameter_values.hpp: name=lo:hi,... / name=spec,... / name=value,... or a JSON file's path.
  std::string bounds, prior, init;
  std::string basis = "none";          // none, constant, linear, rbd
  std::string basis_prior = "normal:10";
  // basis rbd: the nominal chain (URDF file; base and tip links, gravity) and how the data maps onto it.
  std::string urdf;
  ChainSettings chain;
  // v_c of the Coulomb columns: "learn" (by the LML, per joint, from 0.01), "learn:V0" (from V0),
  // "shared" or "shared:V0" (one for every joint), or a fixed "V" (> 0) [rad/s or m/s].
  std::string coulomb_velocity = "learn";
  // joint (a constant column per joint), run (that column and an offset per run, the exact GP's
  // random effect: needs a run or time column) or none
  std::string torque_offset = "joint";
  std::string basis_inputs;            // q=a,b;dq=c,d;ddq=e,f (parse_basis_inputs)
  std::string basis_share = "outputs"; // outputs or none
};

// Cross-validation's settings: K + 1 fits per kernel, each with the fit's defaults.
struct CvSettings {
  std::string kernels = "se_ard;matern52_ard;se_ard + linear";  // train::split_kernel_list
  int folds = 5;
  std::string scheme = "blocked";
  FitSettings fit;
};

// Every field but kernel, threads, keep_variance and progress, which the caller sets. With basis
// rbd it reads the URDF (errors name the file).
train::FitOptions to_fit_options(const FitSettings& settings);

// "q=a,b;dq=c,d;ddq=e,f" -> the inputs of each joint; throws gpcomp::Error(usage).
train::RigidBodyBasisOptions::Inputs parse_basis_inputs(const std::string& text);

}  // namespace gpcomp::options
