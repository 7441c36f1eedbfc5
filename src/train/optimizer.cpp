#include "gpcomp/train/optimizer.hpp"

#include <algorithm>
#include <cstdio>
#include <cmath>
#include <functional>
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
  Eigen::VectorXd best_x, best_gradient;  // best_gradient: empty until a gradient was evaluated there
  double best_value = std::numeric_limits<double>::infinity();
  int evaluations = 0;
  int improvements = 0;

  bool evaluate(const Eigen::VectorXd& x, double& value, Eigen::VectorXd* gradient) {
    ++evaluations;
    const bool ok = f(x, value, gradient) && std::isfinite(value) && (gradient == nullptr || gradient->allFinite());
    if (ok && value < best_value) {
      best_value = value;
      best_x = x;
      if (gradient != nullptr) {
        best_gradient = *gradient;
      } else {
        best_gradient.resize(0);
      }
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

// The largest entry of the projected gradient step, |x - clamp(x - g, lower, upper)|: a
// component that pushes x out through a bound counts by no more than its distance to that bound.
// So a parameter on its bound (NLopt) or pressed against it (the sigmoid of the Ceres backends
// approaches a bound only asymptotically) is not mistaken for a steep descent direction.
double projected_gradient_max(const Eigen::VectorXd& x, const Eigen::VectorXd& g, const Eigen::VectorXd& lower,
                              const Eigen::VectorXd& upper) {
  double largest = 0.0;
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    largest = std::max(largest, std::abs(x[i] - std::clamp(x[i] - g[i], lower[i], upper[i])));
  }
  return largest;
}

std::string scientific(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.1e", v);
  return text;
}

// How one run of a backend from a fresh state ended.
struct RunEnd {
  std::string text;         // what ended it, in words
  bool limit = false;       // the budget (NLopt: evaluations, Ceres: iterations) ran out
  bool no_descent = false;  // the line search found no decrease
  int used = 0;             // budget units spent
};

// One run of `from` with a fresh state, a relative function tolerance and a budget.
using RunOnce = std::function<RunEnd(const Eigen::VectorXd& from, double relative_function_tolerance, int budget)>;

RunEnd run_nlopt_once(Tracker& tracker, const Eigen::VectorXd& x0, const Eigen::VectorXd& lower,
                      const Eigen::VectorXd& upper, const std::string& name, double relative_function_tolerance,
                      int max_evaluations) {
  const auto n = static_cast<unsigned>(x0.size());
  nlopt::opt opt(nlopt_algorithm(name), n);
  opt.set_lower_bounds(std::vector<double>(lower.data(), lower.data() + lower.size()));
  opt.set_upper_bounds(std::vector<double>(upper.data(), upper.data() + upper.size()));
  opt.set_maxeval(max_evaluations);
  opt.set_ftol_rel(relative_function_tolerance);
  opt.set_xtol_rel(1e-10);
  // Vector storage stays NLopt's default, min(maxeval, 1310720 / n) pairs: nearly full-memory
  // BFGS here. Ten pairs (L-BFGS-B's usual) reached lower LMLs on the optimiser benchmark.
  if (name == "nlopt:bobyqa") opt.set_initial_step(std::vector<double>(n, 0.5));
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
  double value = 0.0;
  const int evaluations_before = tracker.evaluations;
  RunEnd end;
  try {
    switch (opt.optimize(x, value)) {
      case nlopt::FTOL_REACHED: end.text = "relative change of the objective below tolerance"; break;
      case nlopt::XTOL_REACHED: end.text = "relative step below tolerance"; break;
      case nlopt::MAXEVAL_REACHED: end = {"evaluation limit reached", true}; break;
      default: end.text = "NLopt reports success"; break;
    }
  } catch (const nlopt::roundoff_limited&) {
    end.text = "round-off limited";
  } catch (const std::runtime_error&) {
    // NLOPT_FAILURE: in L-BFGS, the line search found no decrease along the quasi-Newton
    // direction nor along steepest descent.
    end = {"the line search found no decrease", false, true};
  }
  end.used = tracker.evaluations - evaluations_before;
  return end;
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

RunEnd run_ceres_once(Tracker& tracker, const Eigen::VectorXd& x0, const Eigen::VectorXd& lower,
                      const Eigen::VectorXd& upper, const std::string& name, double relative_function_tolerance,
                      int max_iterations) {
  auto* function = new BoundedFunction(tracker, lower, upper);  // owned by the problem
  Eigen::VectorXd u = function->to_unconstrained(x0);
  const ceres::GradientProblem problem(function);
  ceres::GradientProblemSolver::Options options;
  options.line_search_direction_type = name == "ceres:bfgs" ? ceres::BFGS : ceres::LBFGS;
  options.max_num_iterations = max_iterations;
  options.function_tolerance = relative_function_tolerance;
  options.gradient_tolerance = 1e-10;
  options.parameter_tolerance = 1e-12;
  options.logging_type = ceres::SILENT;
  options.minimizer_progress_to_stdout = false;
  ceres::GradientProblemSolver::Summary summary;
  ceres::Solve(options, problem, u.data(), &summary);
  RunEnd end;
  end.text = summary.message;
  while (!end.text.empty() && (end.text.back() == '.' || end.text.back() == ' ')) end.text.pop_back();
  end.limit = summary.termination_type == ceres::NO_CONVERGENCE;
  end.no_descent = summary.termination_type == ceres::FAILURE;
  end.used = std::max(1, static_cast<int>(summary.iterations.size()) - 1);  // entry 0 is the start
  return end;
}

// No backend proves a stationary point when it stops (NLopt on a small relative change of f or
// a failed line search; Ceres likewise, and its sigmoid flattens f near the bounds). So each stop
// is checked against the projected gradient at the best point: a start that is not stationary
// resumes from there with a fresh quasi-Newton memory and a function tolerance 100 times tighter
// (the loose one is what stopped it; at most kMaxResumes times, within the budget). A resume
// that gains nothing means the objective is flat to round-off there, or not smooth: reported as
// such, not as convergence.
constexpr int kMaxResumes = 5;

OptimizationResult minimize_checked(Tracker& tracker, const Eigen::VectorXd& x0, const Eigen::VectorXd& lower,
                                    const Eigen::VectorXd& upper, const OptimizerSettings& settings,
                                    const RunOnce& run_once) {
  OptimizationResult result;
  Eigen::VectorXd from = x0;
  double ftol = settings.relative_function_tolerance;
  int used = 0;
  for (int round = 0;; ++round) {
    const double before = tracker.best_value;
    const RunEnd end = run_once(from, ftol, settings.max_iterations - used);
    used += end.used;
    result.iterations += end.used;
    std::string reason = end.text;
    if (round > 0) reason.append(", after ").append(std::to_string(round)).append(round == 1 ? " resume" : " resumes");
    if (end.limit) {
      result.hit_iteration_limit = true;
      result.stop_reason = "stopped: " + reason;
      break;
    }
    if (tracker.best_gradient.size() == 0) {  // a derivative-free backend (bobyqa): no gradient to check
      result.stop_reason = (end.no_descent ? "stopped: " : "converged: ") + reason;
      break;
    }
    const double g = projected_gradient_max(tracker.best_x, tracker.best_gradient, lower, upper);
    const double tolerance = settings.gradient_tolerance * std::max(1.0, std::abs(tracker.best_value));
    reason.append("; projected gradient max ").append(scientific(g));
    if (g <= tolerance) {
      result.stop_reason = "converged: " + reason;
      break;
    }
    reason.append(", above the tolerance ").append(scientific(tolerance));
    const bool progressed = !std::isfinite(before) || tracker.best_value < before - 1e-12 * std::max(1.0, std::abs(before));
    if (!progressed) {
      result.stop_reason = "stopped: " + reason +
                           "; resuming from the best point gained nothing: the objective is flat to round-off "
                           "there (a parameter near a bound, the noise at its floor?) or not smooth";
      break;
    }
    if (used >= settings.max_iterations) {
      result.hit_iteration_limit = true;
      result.stop_reason = "stopped: " + reason + "; max_iterations reached";
      break;
    }
    if (round == kMaxResumes) {
      result.stop_reason = "stopped: " + reason;
      break;
    }
    from = tracker.best_x;
    ftol = std::max(1e-2 * ftol, 1e-15);
  }
  return result;
}

}  // namespace

const std::vector<std::string>& optimizer_names() {
  static const std::vector<std::string> names = {"auto", "nlopt:lbfgs", "nlopt:slsqp", "nlopt:mma", "nlopt:tnewton",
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

std::vector<std::string> optimizer_legs(const std::string& name) {
  if (name == "auto") return {"nlopt:lbfgs", "ceres:bfgs"};
  return {name};
}

OptimizationResult better_of(const std::vector<OptimizationResult>& legs, const std::vector<std::string>& names) {
  if (legs.empty() || legs.size() != names.size()) {
    throw Error(ErrorCode::bad_parameter, "better_of: one name per leg, and at least one leg");
  }
  std::size_t best = 0;
  for (std::size_t k = 1; k < legs.size(); ++k) {
    if (legs[k].ok && (!legs[best].ok || legs[k].value < legs[best].value)) best = k;
  }
  OptimizationResult result = legs[best];
  if (legs.size() == 1) return result;
  result.iterations = 0;
  result.evaluations = 0;
  if (legs[best].ok) {
    result.stop_reason = legs[best].stop_reason;
    result.stop_reason.append("; kept ").append(names[best]).append("'s end");
  } else {
    result.stop_reason = "no backend found an evaluable point; " + names[best] + ": " + legs[best].stop_reason;
  }
  for (std::size_t k = 0; k < legs.size(); ++k) {
    result.iterations += legs[k].iterations;
    result.evaluations += legs[k].evaluations;
    if (k == best) continue;
    result.stop_reason.append("; ").append(names[k]);
    if (legs[k].ok) {  // the values are minimised: a higher one is a worse end
      result.stop_reason.append(" ended ").append(scientific(legs[k].value - legs[best].value)).append(" worse");
    } else {
      result.stop_reason.append(" found no evaluable point");
    }
    result.stop_reason.append(": ").append(legs[k].stop_reason);
  }
  return result;
}

OptimizationResult minimize(const ObjectiveFunction& f, const Eigen::VectorXd& x0, const Eigen::VectorXd& lower,
                            const Eigen::VectorXd& upper, const OptimizerSettings& settings) {
  check_optimizer_name(settings.name);
  if (const std::vector<std::string> names = optimizer_legs(settings.name); names.size() > 1) {
    std::vector<OptimizationResult> legs;
    for (const std::string& name : names) {
      OptimizerSettings leg = settings;
      leg.name = name;
      legs.push_back(minimize(f, x0, lower, upper, leg));
    }
    return better_of(legs, names);
  }
  Tracker tracker{f, x0, Eigen::VectorXd(), std::numeric_limits<double>::infinity(), 0, 0};
  OptimizationResult result;
  if (settings.name == "none") {
    double value = 0.0;
    tracker.evaluate(x0, value, nullptr);
    result.stop_reason = "evaluated at the initial values";
  } else {
    const bool ceres = settings.name.rfind("ceres:", 0) == 0;
    const auto run = ceres ? run_ceres_once : run_nlopt_once;
    result = minimize_checked(tracker, x0, lower, upper, settings,
                              [&](const Eigen::VectorXd& from, double ftol, int budget) {
                                return run(tracker, from, lower, upper, settings.name, ftol, budget);
                              });
    // NLopt counts no iterations: there they are the evaluations that improved f.
    if (!ceres) result.iterations = tracker.improvements;
  }
  result.evaluations = tracker.evaluations;
  result.ok = std::isfinite(tracker.best_value);
  result.x = tracker.best_x;
  result.value = tracker.best_value;
  return result;
}

}  // namespace gpcomp::train
