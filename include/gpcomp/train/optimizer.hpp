// Bounded minimisation of a smooth objective, behind interchangeable backends.
//
//   minimise f(x) subject to lower <= x <= upper          (x: log-hyperparameters)
//
// Backends, by name:
//   auto (default)            nlopt:lbfgs, then ceres:bfgs, each from x0; the lower end is kept
//                             (ties: nlopt:lbfgs's), evaluations and iterations are the sums. The
//                             two take different paths on ARD surfaces with many optima, and each
//                             finds optima the other misses (docs/benchmarks.md, "Optimisers").
//   ceres:bfgs, ceres:lbfgs   Ceres GradientProblemSolver (unconstrained); the bounds
//                             are honoured through x = lower + (upper - lower) / (1 + exp(-u))
//   nlopt:lbfgs, nlopt:slsqp, nlopt:mma, nlopt:tnewton   gradient-based, box bounds
//   nlopt:bobyqa              derivative-free, for comparison
//   none                      evaluates f at x0 and stops (cross-checks, fixed hyperparameters)
// The objective may decline a point (return false, e.g. when Ky cannot be factorised); the
// backends then see +inf (NLopt) or a failed evaluation (Ceres) and back off.
//
// Every gradient-based backend's stop is checked: "converged" only if the projected gradient
// step (|x - clamp(x - g)|, so a component pressing against a bound counts by its distance to it)
// is at most gradient_tolerance * max(1, |f|) at the best point; otherwise the start resumes from
// that point with a fresh state (at most 5 times, within max_iterations). stop_reason says which
// test ended the run and gives that gradient, so a line search that failed at round-off level
// near the optimum reads "converged", and one that failed far from it "stopped".
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace gpcomp::train {

// Returns false if f cannot be evaluated at x. gradient is nullptr when not needed.
using ObjectiveFunction = std::function<bool(const Eigen::VectorXd& x, double& value, Eigen::VectorXd* gradient)>;

struct OptimizerSettings {
  // auto: from one start, within 0.1 % of the best LML any setting reached on every dataset of
  // tools/bench/optimizer_benchmark.py but one (docs/benchmarks.md, "Optimisers").
  std::string name = "auto";
  int max_iterations = 1000;               // per backend run, resumes included (auto: each of its two); NLopt: evaluations
  double relative_function_tolerance = 1e-10;
  double gradient_tolerance = 1e-5;        // gradient backends, relative to max(1, |f|)
};

struct OptimizationResult {
  Eigen::VectorXd x;                 // best point visited
  double value = 0.0;                // f(x)
  int iterations = 0;                // Ceres: its iterations; NLopt: evaluations that improved f
  int evaluations = 0;
  bool ok = false;                   // f was evaluable at x
  bool hit_iteration_limit = false;
  std::string stop_reason;
};

const std::vector<std::string>& optimizer_names();
// Throws gpcomp::Error(usage) listing the valid names.
void check_optimizer_name(const std::string& name);

// The backends a name runs, in order: auto's two, else the name itself.
std::vector<std::string> optimizer_legs(const std::string& name);

// auto's rule over runs from one start (legs[k] ran backend names[k]): the lowest value that is
// ok wins, the earlier on a tie; evaluations and iterations are summed, and stop_reason names the
// winner and by how much each other leg's value was worse (or "no backend found an evaluable
// point"); hit_iteration_limit is the winner's. legs must not be empty.
OptimizationResult better_of(const std::vector<OptimizationResult>& legs, const std::vector<std::string>& names);

OptimizationResult minimize(const ObjectiveFunction& f, const Eigen::VectorXd& x0, const Eigen::VectorXd& lower,
                            const Eigen::VectorXd& upper, const OptimizerSettings& settings);

}  // namespace gpcomp::train
