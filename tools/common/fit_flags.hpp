// The fit options as command-line flags, shared by gp-fit and gp-cv so that both accept the
// same ones: add_fit_flags binds them (defaults: whatever `flags` holds when it is called),
// to_fit_options parses them into gpcomp::train::FitOptions (errors name the flag), and
// with_flag_names runs a tool's work, rewriting the library's field names in its errors
// ("FitOptions::restarts must be ...") into the flags a user typed ("--restarts must be ...").
// The kernel, thread count and output flags stay with each tool: their meanings differ.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>

#include "gpcomp/train/fit.hpp"

namespace gpcomp::tools {

struct FitFlags {
  std::string objective = "lml";
  std::string method = "auto";
  long inducing = 0;
  std::string inducing_init = "kmeans";
  std::string subset = "random";
  bool optimize_inducing = false;
  long block_rows = 256;
  std::string optimizer = "ceres:bfgs";
  int restarts = 3;
  std::uint64_t seed = 0;
  int max_iters = 1000;
  std::string bounds, prior, init;  // name=lo:hi,... / name=spec,... / name=value,... or a JSON file
  std::string basis = "none";
  std::string basis_prior = "normal:10";
  // --basis rbd: the nominal chain and how the data maps onto it.
  std::string urdf, base, tip;
  std::vector<double> gravity{0.0, 0.0, -9.81};
  double coulomb_velocity = 0.01;
  std::string basis_inputs;  // q=a,b;dq=c,d;ddq=e,f
  std::string basis_share = "outputs";
};

// gp-cv's defaults: its own flags, and one restart per fit (K + 1 fits per kernel). The Python
// package's cross_validate reads them too.
struct CvFlags {
  std::string kernels = "se_ard;matern52_ard;se_ard + linear";
  int folds = 5;
  std::string scheme = "blocked";
  FitFlags fit = [] {
    FitFlags f;
    f.restarts = 1;
    return f;
  }();
};

void add_fit_flags(CLI::App& app, FitFlags& flags);

// Everything but kernel, threads, keep_variance and progress, which the tool sets. With --basis
// rbd it reads the URDF (errors name the file).
train::FitOptions to_fit_options(const FitFlags& flags);

// "q=a,b;dq=c,d;ddq=e,f" -> the inputs of each joint; throws gpcomp::Error(usage).
train::RigidBodyBasisOptions::Inputs parse_basis_inputs(const std::string& text);

// SOURCE_DATE_EPOCH (reproducible builds' convention) as a model's fitted_at, so that reruns
// write identical files; "" when unset; a usage error when it is not whole seconds since 1970.
std::string fixed_fitted_at();

// "FitOptions::restarts" -> "--restarts", and the other fields the flags stand for.
std::string with_flag_names(std::string message);

// Runs `work`; a gpcomp::Error leaving it is rethrown with its text through with_flag_names.
int with_flag_names(const std::function<int()>& work);

}  // namespace gpcomp::tools
