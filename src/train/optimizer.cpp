#include "gpcomp/train/optimizer.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

#include <ceres/gradient_problem.h>
#include <ceres/gradient_problem_solver.h>
#include <nlopt.hpp>

#include "gpcomp/runtime/error.hpp"

namespace gpcomp::train {
namespace {

// Remembers the best evaluable point, whatever the backend reports at the end.
struct Tracker {
  const ObjectiveFunction& f;
  Eigen::VectorXd best_x;
  double best_value = std::numeric_limits<double>::infinity();
  int evaluations = 0;
  int improvements = 0;

  bool evaluate(const Eigen::VectorXd& x, double& value, Eigen::VectorXd* gradient) {
    ++evaluations;
    const bool ok = f(x, value, gradient) && std::isfinite(value) && (gradient == nullptr || gradient->allFinite());
    if (ok && value < best_value) {
      best_value = value;
      best_x = x;
      ++improvements;
    }
    return ok;
  }
};

nlopt::algorithm nlopt_algorithm(const std::string& name) {
  if (name == "nlopt:lbfgs") return nlopt::LD_LBFGS;
  if (name == "nlopt:slsqp") return nlopt::LD_SLSQP;
  if (name == "nlopt:mma") return nlopt::LD_MMA;
  if (name == "nlopt:tnewton") return nlopt::LD_TNEWTON_PRECOND_RESTART;
  return nlopt::LN_BOBYQA;
}

const char* nlopt_result_text(nlopt::result r) {
  switch (r) {
    case nlopt::SUCCESS: return "success";
    case nlopt::STOPVAL_REACHED: return "stop value reached";
    case nlopt::FTOL_REACHED: return "converged (relative function tolerance)";
    case nlopt::XTOL_REACHED: return "converged (parameter tolerance)";
    case nlopt::MAXEVAL_REACHED: return "evaluation limit reached";
    case nlopt::MAXTIME_REACHED: return "time limit reached";
    default: return "stopped";
  }
}

OptimizationResult minimize_nlopt(Tracker& tracker, const Eigen::VectorXd& x0, const Eigen::VectorXd& lower,
                                  const Eigen::VectorXd& upper, const OptimizerSettings& settings) {
  const auto n = static_cast<unsigned>(x0.size());
  nlopt::opt opt(nlopt_algorithm(settings.name), n);
  opt.set_lower_bounds(std::vector<double>(lower.data(), lower.data() + lower.size()));
  opt.set_upper_bounds(std::vector<double>(upper.data(), upper.data() + upper.size()));
  opt.set_maxeval(settings.max_iterations);
  opt.set_ftol_rel(settings.relative_function_tolerance);
  opt.set_xtol_rel(1e-10);
  if (settings.name == "nlopt:bobyqa") opt.set_initial_step(std::vector<double>(n, 0.5));
  struct Context {
    Tracker* tracker;
    Eigen::VectorXd x, gradient;
  } context{&tracker, Eigen::VectorXd(x0.size()), Eigen::VectorXd(x0.size())};
  opt.set_min_objective(
      [](unsigned dim, const double* x, double* grad, void* data) -> double {
        auto& c = *static_cast<Context*>(data);
        c.x = Eigen::Map<const Eigen::VectorXd>(x, dim);
        double value = 0.0;
        if (!c.tracker->evaluate(c.x, value, grad != nullptr ? &c.gradient : nullptr)) {
          if (grad != nullptr) std::fill(grad, grad + dim, 0.0);
          return std::numeric_limits<double>::infinity();
        }
        if (grad != nullptr) std::copy(c.gradient.data(), c.gradient.data() + dim, grad);
        return value;
      },
      &context);
  std::vector<double> x(x0.data(), x0.data() + x0.size());
  for (unsigned i = 0; i < n; ++i) x[i] = std::clamp(x[i], lower[i], upper[i]);
  OptimizationResult result;
  double value = 0.0;
  try {
    const nlopt::result r = opt.optimize(x, value);
    result.stop_reason = nlopt_result_text(r);
    result.hit_iteration_limit = (r == nlopt::MAXEVAL_REACHED);
  } catch (const nlopt::roundoff_limited&) {
    result.stop_reason = "converged (round-off limited)";
  } catch (const std::exception& e) {
    // NLopt gives up (e.g. a line search that found no descent); the best point so far stands.
    result.stop_reason = std::string("stopped: ") + e.what();
  }
  result.iterations = tracker.improvements;
  return result;
}

// f(lower + (upper - lower) sigmoid(u)), which Ceres minimises without constraints.
class BoundedFunction final : public ceres::FirstOrderFunction {
 public:
  BoundedFunction(Tracker& tracker, const Eigen::VectorXd& lower, const Eigen::VectorXd& upper)
      : tracker_(tracker), lower_(lower), width_(upper - lower), x_(lower.size()), gradient_(lower.size()) {}

  bool Evaluate(const double* u, double* cost, double* gradient) const override {
    const Eigen::Index n = lower_.size();
    Eigen::VectorXd sigmoid(n);
    for (Eigen::Index i = 0; i < n; ++i) {
      sigmoid[i] = 1.0 / (1.0 + std::exp(-u[i]));
      x_[i] = lower_[i] + width_[i] * sigmoid[i];
    }
    if (!tracker_.evaluate(x_, *cost, gradient != nullptr ? &gradient_ : nullptr)) return false;
    if (gradient != nullptr) {
      for (Eigen::Index i = 0; i < n; ++i) gradient[i] = gradient_[i] * width_[i] * sigmoid[i] * (1.0 - sigmoid[i]);
    }
    return true;
  }
  int NumParameters() const override { return static_cast<int>(lower_.size()); }

  Eigen::VectorXd to_unconstrained(const Eigen::VectorXd& x) const {
    Eigen::VectorXd u(x.size());
    for (Eigen::Index i = 0; i < x.size(); ++i) {
      // Start strictly inside: at the bound itself the sigmoid would need u = +-inf.
      const double s = std::clamp((x[i] - lower_[i]) / width_[i], 1e-6, 1.0 - 1e-6);
      u[i] = std::log(s / (1.0 - s));
    }
    return u;
  }

 private:
  Tracker& tracker_;
  Eigen::VectorXd lower_, width_;
  mutable Eigen::VectorXd x_, gradient_;
};

OptimizationResult minimize_ceres(Tracker& tracker, const Eigen::VectorXd& x0, const Eigen::VectorXd& lower,
                                  const Eigen::VectorXd& upper, const OptimizerSettings& settings) {
  auto* function = new BoundedFunction(tracker, lower, upper);  // owned by the problem
  Eigen::VectorXd u = function->to_unconstrained(x0);
  const ceres::GradientProblem problem(function);
  ceres::GradientProblemSolver::Options options;
  options.line_search_direction_type = settings.name == "ceres:bfgs" ? ceres::BFGS : ceres::LBFGS;
  options.max_num_iterations = settings.max_iterations;
  options.function_tolerance = settings.relative_function_tolerance;
  options.gradient_tolerance = 1e-10;
  options.parameter_tolerance = 1e-12;
  options.logging_type = ceres::SILENT;
  options.minimizer_progress_to_stdout = false;
  ceres::GradientProblemSolver::Summary summary;
  ceres::Solve(options, problem, u.data(), &summary);
  OptimizationResult result;
  result.iterations = static_cast<int>(summary.iterations.size()) - 1;  // entry 0 is the start
  result.hit_iteration_limit = summary.termination_type == ceres::NO_CONVERGENCE;
  result.stop_reason = (summary.termination_type == ceres::CONVERGENCE ? "converged: " : "stopped: ") + summary.message;
  return result;
}

}  // namespace

const std::vector<std::string>& optimizer_names() {
  static const std::vector<std::string> names = {"nlopt:lbfgs", "nlopt:slsqp", "nlopt:mma", "nlopt:tnewton",
                                                 "nlopt:bobyqa", "ceres:lbfgs", "ceres:bfgs", "none"};
  return names;
}

void check_optimizer_name(const std::string& name) {
  const auto& names = optimizer_names();
  if (std::find(names.begin(), names.end(), name) != names.end()) return;
  std::string list;
  for (const std::string& n : names) list.append(list.empty() ? "" : ", ").append(n);
  throw Error(ErrorCode::usage, "unknown optimizer '" + name + "' (choose one of: " + list + ")");
}

OptimizationResult minimize(const ObjectiveFunction& f, const Eigen::VectorXd& x0, const Eigen::VectorXd& lower,
                            const Eigen::VectorXd& upper, const OptimizerSettings& settings) {
  check_optimizer_name(settings.name);
  Tracker tracker{f, x0, std::numeric_limits<double>::infinity(), 0, 0};
  OptimizationResult result;
  if (settings.name == "none") {
    double value = 0.0;
    tracker.evaluate(x0, value, nullptr);
    result.stop_reason = "evaluated at the initial values";
  } else if (settings.name.rfind("ceres:", 0) == 0) {
    result = minimize_ceres(tracker, x0, lower, upper, settings);
  } else {
    result = minimize_nlopt(tracker, x0, lower, upper, settings);
  }
  result.evaluations = tracker.evaluations;
  result.ok = std::isfinite(tracker.best_value);
  result.x = tracker.best_x;
  result.value = tracker.best_value;
  return result;
}

}  // namespace gpcomp::train
