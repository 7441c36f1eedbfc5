#include "gpcomp/fit.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <ctime>
#include <limits>
#include <mutex>
#include <random>
#include <thread>

#include "gpcomp/exact_gp.hpp"
#include "gpcomp/runtime/error.hpp"
#include "gpcomp/runtime/version.hpp"
#include "gpcomp/standardization.hpp"

namespace gpcomp {
namespace {

using Clock = std::chrono::steady_clock;

std::string join_names(const std::vector<std::string>& names) {
  std::string out;
  for (const std::string& n : names) out.append(out.empty() ? "" : ", ").append(n);
  return out;
}

void check_known_names(const std::vector<std::string>& names, const std::vector<std::string>& known,
                       const char* what) {
  for (const std::string& name : names) {
    if (std::find(known.begin(), known.end(), name) == known.end()) {
      throw Error(ErrorCode::bad_parameter, std::string("unknown hyperparameter '") + name + "' in " + what +
                                                " (this kernel has: " + join_names(known) + ")");
    }
  }
}

template <class Map>
std::vector<std::string> keys_of(const Map& map) {
  std::vector<std::string> keys;
  for (const auto& [key, value] : map) keys.push_back(key);
  return keys;
}

// Uniform in [0, 1) from the top 53 bits: the same on every platform, unlike
// std::uniform_real_distribution.
double unit_uniform(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

std::string utc_now() {
  const std::time_t now = std::time(nullptr);
  std::tm parts{};
  gmtime_r(&now, &parts);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &parts);
  return text;
}

}  // namespace

const char* objective_name(FitOptions::Objective objective) {
  return objective == FitOptions::Objective::loo ? "loo" : "lml";
}

FitOptions::Objective objective_from_name(const std::string& name) {
  if (name == "lml") return FitOptions::Objective::lml;
  if (name == "loo") return FitOptions::Objective::loo;
  throw Error(ErrorCode::usage, std::string("unknown objective '").append(name).append("' (expected lml or loo)"));
}

void resolve_log_bounds(const Kernel& kernel, const std::map<std::string, ParameterBounds>& overrides,
                        Eigen::VectorXd& lower, Eigen::VectorXd& upper) {
  const std::vector<std::string> names = gp_parameter_names(kernel);
  check_known_names(keys_of(overrides), names, "--bounds");
  const std::vector<ParameterBounds> defaults = gp_default_bounds(kernel);
  const auto p = static_cast<Eigen::Index>(names.size());
  lower.resize(p);
  upper.resize(p);
  for (Eigen::Index i = 0; i < p; ++i) {
    ParameterBounds b = defaults[static_cast<std::size_t>(i)];
    if (const auto it = overrides.find(names[static_cast<std::size_t>(i)]); it != overrides.end()) b = it->second;
    if (!(std::isfinite(b.lower) && std::isfinite(b.upper) && b.lower > 0.0 && b.upper > b.lower)) {
      throw Error(ErrorCode::bad_parameter, "bounds of '" + names[static_cast<std::size_t>(i)] +
                                                "' must satisfy 0 < lower < upper < inf, got " +
                                                std::to_string(b.lower) + ":" + std::to_string(b.upper));
    }
    lower[i] = std::log(b.lower);
    upper[i] = std::log(b.upper);
  }
}

Eigen::VectorXd data_driven_start(const Kernel& kernel, const Eigen::MatrixXd& z, const Eigen::VectorXd& y,
                                  const Eigen::VectorXd& lower, const Eigen::VectorXd& upper) {
  const Eigen::Index d = z.cols();
  // Half the range of each input: a length scale over which the function can turn once.
  Eigen::VectorXd spread(d);
  for (Eigen::Index k = 0; k < d; ++k) {
    const double range = z.rows() > 0 ? z.col(k).maxCoeff() - z.col(k).minCoeff() : 0.0;
    spread[k] = range > 0.0 ? 0.5 * range : 1.0;
  }
  const double mean = y.size() > 0 ? y.mean() : 0.0;
  double variance = y.size() > 0 ? (y.array() - mean).square().mean() : 1.0;
  if (!(variance > 0.0)) variance = 1.0;
  const auto terms = static_cast<double>(kernel.terms().size());
  Eigen::VectorXd theta(kernel.parameter_count() + 1);
  // Repeated stationary terms ("se_ard + se_ard") start at different scales, each a fifth of the
  // one before: identical starts would have identical gradients and never separate.
  double scale = 1.0;
  for (const KernelTerm& term : kernel.terms()) {
    theta[term.first_parameter] = std::log(variance / terms);
    for (int k = 0; k < term.length_scale_count; ++k) {
      theta[term.first_length_scale() + k] = std::log(scale * (term.ard ? spread[k] : spread.mean()));
    }
    if (term.stationary()) scale *= 0.2;
    if (term.family == KernelFamily::rational_quadratic || term.family == KernelFamily::linear) {
      theta[term.extra_parameter()] = 0.0;  // alpha = 1, offset = 1
    }
  }
  theta[kernel.parameter_count()] = std::log(0.01 * variance);
  return theta.cwiseMax(lower).cwiseMin(upper);
}

std::vector<Eigen::VectorXd> random_starts(const Eigen::VectorXd& lower, const Eigen::VectorXd& upper, int count,
                                           std::uint64_t seed, int output) {
  // One stream per output, so adding an output does not change the others' starts.
  std::seed_seq sequence{static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32),
                         static_cast<std::uint32_t>(output)};
  std::mt19937_64 rng(sequence);
  std::vector<Eigen::VectorXd> starts;
  for (int r = 0; r < count; ++r) {
    Eigen::VectorXd x(lower.size());
    for (Eigen::Index i = 0; i < x.size(); ++i) x[i] = lower[i] + (upper[i] - lower[i]) * unit_uniform(rng);
    starts.push_back(std::move(x));
  }
  return starts;
}

FitResult fit_gp(const Dataset& data, const FitOptions& options) {
  const auto fit_begin = Clock::now();
  if (data.rows() < 1) throw Error(ErrorCode::too_few_rows, "cannot fit a GP to a dataset without rows");
  if (options.restarts < 0) throw Error(ErrorCode::usage, "--restarts must be at least 0");
  if (options.threads < 1) throw Error(ErrorCode::usage, "--threads must be at least 1");
  if (options.optimizer.max_iterations < 1) throw Error(ErrorCode::usage, "--max-iters must be at least 1");
  check_optimizer_name(options.optimizer.name);
  const Kernel kernel = Kernel::parse(options.kernel, static_cast<int>(data.input_dim()));
  const std::vector<std::string> names = gp_parameter_names(kernel);
  check_known_names(keys_of(options.priors), names, "--prior");
  check_known_names(keys_of(options.initial_values), names, "--init");
  Eigen::VectorXd lower, upper;
  resolve_log_bounds(kernel, options.bounds, lower, upper);
  const auto p = static_cast<Eigen::Index>(names.size());
  std::vector<Prior> priors(names.size());
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (const auto it = options.priors.find(names[i]); it != options.priors.end()) priors[i] = it->second;
  }

  FitResult result;
  Model& model = result.model;
  model.input_names = data.input_names;
  model.input_standardization = fit_standardization(data.inputs);
  model.training_inputs = standardize(data.inputs, model.input_standardization);
  const Eigen::MatrixXd& z = model.training_inputs;

  // Starts run concurrently; inside each, the arithmetic is single-threaded and so identical
  // whatever the thread count; BLAS is set back when the last concurrent fit ends.
  const SingleThreadedLinearAlgebra single_threaded_blas;
  std::mutex progress_mutex;

  for (Eigen::Index o = 0; o < data.output_dim(); ++o) {
    const auto output_begin = Clock::now();
    const std::string& output_name = data.output_names[static_cast<std::size_t>(o)];
    const Standardization ys = fit_standardization(data.outputs.col(o));
    const Eigen::VectorXd y = standardize(data.outputs.col(o), ys).col(0);

    std::vector<Eigen::VectorXd> starts;
    starts.push_back(data_driven_start(kernel, z, y, lower, upper));
    for (std::size_t i = 0; i < names.size(); ++i) {
      if (const auto it = options.initial_values.find(names[i]); it != options.initial_values.end()) {
        if (!(std::isfinite(it->second) && it->second > 0.0)) {
          throw Error(ErrorCode::bad_parameter, "initial value of '" + names[i] + "' must be positive and finite");
        }
        starts[0][static_cast<Eigen::Index>(i)] = std::log(it->second);
      }
    }
    // "none" evaluates the initial values only.
    const int restarts = options.optimizer.name == "none" ? 0 : options.restarts;
    for (Eigen::VectorXd& x : random_starts(lower, upper, restarts, options.seed, static_cast<int>(o))) {
      starts.push_back(std::move(x));
    }
    const int start_count = static_cast<int>(starts.size());
    std::vector<OptimizationResult> optima(starts.size());
    std::vector<double> lml_at_optimum(starts.size(), 0.0);
    std::vector<double> loo_at_optimum(starts.size(), 0.0);
    const bool loo_objective = options.objective == FitOptions::Objective::loo;
    double best_so_far = -std::numeric_limits<double>::infinity();
    std::atomic<int> next_start{0};

    const auto worker = [&] {
      ExactGpOptions gp_options;
      gp_options.jitter = options.jitter;
      gp_options.threads = 1;
      ExactGp gp(kernel, z, y, gp_options);
      for (int s = next_start++; s < start_count; s = next_start++) {
        int evaluations = 0;
        const ObjectiveFunction objective = [&](const Eigen::VectorXd& x, double& value, Eigen::VectorXd* gradient) {
          const LmlEvaluation e = loo_objective ? gp.loo_log_probability(x, gradient != nullptr)
                                                : gp.log_marginal_likelihood(x, gradient != nullptr);
          if (!e.ok) return false;
          double log_prior = 0.0;
          for (Eigen::Index i = 0; i < p; ++i) log_prior += priors[static_cast<std::size_t>(i)].log_density(x[i]);
          value = -(e.value + log_prior);
          if (gradient != nullptr) {
            *gradient = -e.gradient;
            for (Eigen::Index i = 0; i < p; ++i) {
              (*gradient)[i] -= priors[static_cast<std::size_t>(i)].log_density_derivative(x[i]);
            }
          }
          if (options.progress && (++evaluations % 5 == 0)) {
            const std::lock_guard lock(progress_mutex);
            FitProgress event{FitProgress::Event::evaluation, static_cast<int>(o), output_name, s, start_count,
                              evaluations, e.value, best_so_far,
                              std::chrono::duration<double>(Clock::now() - fit_begin).count()};
            if (loo_objective) {
              event.log_marginal_likelihood = std::numeric_limits<double>::quiet_NaN();
              event.loo_log_probability = e.value;
            }
            options.progress(event);
          }
          return true;
        };
        optima[static_cast<std::size_t>(s)] =
            minimize(objective, starts[static_cast<std::size_t>(s)], lower, upper, options.optimizer);
        const OptimizationResult& opt = optima[static_cast<std::size_t>(s)];
        // Both measures at every start's optimum: one extra evaluation of each, against the
        // optimiser's tens to hundreds.
        if (opt.ok) {
          lml_at_optimum[static_cast<std::size_t>(s)] = gp.log_marginal_likelihood(opt.x, false).value;
          const LmlEvaluation loo = gp.loo_log_probability(opt.x, false);
          // NaN (null in JSON) if only the LML could be evaluated there.
          loo_at_optimum[static_cast<std::size_t>(s)] = loo.ok ? loo.value : std::numeric_limits<double>::quiet_NaN();
        }
        if (options.progress) {
          const std::lock_guard lock(progress_mutex);
          if (opt.ok) best_so_far = std::max(best_so_far, -opt.value);
          FitProgress event{FitProgress::Event::start_finished, static_cast<int>(o), output_name, s, start_count,
                            opt.evaluations, lml_at_optimum[static_cast<std::size_t>(s)], best_so_far,
                            std::chrono::duration<double>(Clock::now() - fit_begin).count()};
          event.loo_log_probability = loo_at_optimum[static_cast<std::size_t>(s)];
          options.progress(event);
        }
      }
    };
    const int thread_count = std::min(options.threads, start_count);
    std::vector<std::thread> pool;
    for (int t = 1; t < thread_count; ++t) pool.emplace_back(worker);
    worker();
    for (std::thread& t : pool) t.join();

    // The best start; ties go to the earlier start, so the choice does not depend on timing.
    OutputFitReport report;
    report.output = output_name;
    report.parameter_names = names;
    int best = -1;
    for (int s = 0; s < start_count; ++s) {
      const OptimizationResult& opt = optima[static_cast<std::size_t>(s)];
      StartReport sr;
      sr.start = s;
      sr.ok = opt.ok;
      sr.objective = opt.ok ? -opt.value : 0.0;
      sr.log_marginal_likelihood = lml_at_optimum[static_cast<std::size_t>(s)];
      sr.loo_log_probability = loo_at_optimum[static_cast<std::size_t>(s)];
      sr.iterations = opt.iterations;
      sr.evaluations = opt.evaluations;
      sr.stop_reason = opt.stop_reason;
      sr.hit_iteration_limit = opt.hit_iteration_limit;
      report.evaluations += opt.evaluations;
      report.starts.push_back(sr);
      if (opt.ok && (best < 0 || opt.value < optima[static_cast<std::size_t>(best)].value)) best = s;
    }
    if (best < 0) {
      throw Error(ErrorCode::numerical, "output '" + output_name + "': the " +
                                            (loo_objective ? "leave-one-out log probability" : "marginal likelihood") +
                                            " could not be evaluated at any start "
                                            "(the kernel matrix is not positive definite even with jitter)");
    }
    const OptimizationResult& winner = optima[static_cast<std::size_t>(best)];
    report.best_start = best;
    report.log_parameters = winner.x;
    report.log_marginal_likelihood = lml_at_optimum[static_cast<std::size_t>(best)];
    report.loo_log_probability = loo_at_optimum[static_cast<std::size_t>(best)];
    report.log_prior = -winner.value - (loo_objective ? report.loo_log_probability : report.log_marginal_likelihood);
    report.iterations = winner.iterations;
    report.stop_reason = winner.stop_reason;
    report.hit_iteration_limit = winner.hit_iteration_limit;
    for (Eigen::Index i = 0; i < p; ++i) {
      // Within 1e-4 in log units (0.01 %) of a bound counts as on it.
      if (winner.x[i] - lower[i] < 1e-4) report.bound_hits.push_back(names[static_cast<std::size_t>(i)] + " (lower)");
      if (upper[i] - winner.x[i] < 1e-4) report.bound_hits.push_back(names[static_cast<std::size_t>(i)] + " (upper)");
    }

    ExactGpOptions gp_options;
    gp_options.jitter = options.jitter;
    gp_options.threads = 1;
    ExactGp gp(kernel, z, y, gp_options);
    ExactPosterior posterior = gp.posterior(winner.x);
    OutputModel out;
    out.name = output_name;
    out.kernel = kernel;
    out.log_parameters = winner.x;
    out.target_mean = ys.mean[0];
    out.target_scale = ys.scale[0];
    out.alpha = std::move(posterior.alpha);
    if (options.keep_variance) out.cholesky = std::move(posterior.cholesky);
    out.jitter = posterior.jitter;
    out.log_marginal_likelihood = posterior.log_marginal_likelihood;
    report.jitter = posterior.jitter;
    report.seconds = std::chrono::duration<double>(Clock::now() - output_begin).count();
    model.outputs.push_back(std::move(out));
    result.outputs.push_back(std::move(report));
  }

  nlohmann::json outputs = nlohmann::json::array();
  for (const OutputFitReport& r : result.outputs) {
    outputs.push_back({{"name", r.output},
                       {"log_marginal_likelihood", r.log_marginal_likelihood},
                       {"loo_log_probability", r.loo_log_probability},
                       {"best_start", r.best_start}});
  }
  model.provenance = {{"tool", std::string("gpcomp ") + version()},
                      {"fitted_at", utc_now()},
                      {"kernel", kernel.spec()},
                      {"objective", objective_name(options.objective)},
                      {"optimizer", options.optimizer.name},
                      {"restarts", options.restarts},
                      {"seed", options.seed},
                      {"dataset", {{"source", data.source}, {"rows", data.rows()}}},
                      {"outputs", std::move(outputs)}};
  validate_model(model);
  result.seconds = std::chrono::duration<double>(Clock::now() - fit_begin).count();
  return result;
}

}  // namespace gpcomp
