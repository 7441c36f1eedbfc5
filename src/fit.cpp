#include "gpcomp/fit.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <ctime>
#include <iomanip>
#include <sstream>
#include <limits>
#include <mutex>
#include <random>
#include <thread>

#include <unistd.h>

#include "gpcomp/exact_gp.hpp"
#include "gpcomp/kernel_matrix.hpp"
#include "gpcomp/inducing.hpp"
#include "gpcomp/sparse_gp.hpp"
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


// What every method shares: the kernel, the parameter names, log bounds and priors.
struct ParameterSetup {
  Kernel kernel;
  std::vector<std::string> names;
  Eigen::VectorXd lower, upper;
  std::vector<Prior> priors;
};

void check_common_options(const Dataset& data, const FitOptions& options) {
  if (data.rows() < 1) throw Error(ErrorCode::too_few_rows, "cannot fit a GP to a dataset without rows");
  if (options.restarts < 0) throw Error(ErrorCode::usage, "--restarts must be at least 0");
  if (options.threads < 1) throw Error(ErrorCode::usage, "--threads must be at least 1");
  if (options.optimizer.max_iterations < 1) throw Error(ErrorCode::usage, "--max-iters must be at least 1");
  check_optimizer_name(options.optimizer.name);
}

double log_prior_of(const std::vector<Prior>& priors, const Eigen::VectorXd& x) {
  double total = 0.0;
  for (std::size_t i = 0; i < priors.size(); ++i) total += priors[i].log_density(x[static_cast<Eigen::Index>(i)]);
  return total;
}

void subtract_prior_gradient(const std::vector<Prior>& priors, const Eigen::VectorXd& x, Eigen::VectorXd& gradient) {
  for (std::size_t i = 0; i < priors.size(); ++i) {
    gradient[static_cast<Eigen::Index>(i)] -= priors[i].log_density_derivative(x[static_cast<Eigen::Index>(i)]);
  }
}

std::vector<std::string> bound_hits(const ParameterSetup& setup, const Eigen::VectorXd& x) {
  std::vector<std::string> hits;
  for (Eigen::Index i = 0; i < setup.lower.size(); ++i) {
    const std::string& name = setup.names[static_cast<std::size_t>(i)];
    // Within 1e-4 in log units (0.01 %) of a bound counts as on it.
    if (x[i] - setup.lower[i] < 1e-4) hits.push_back(name + " (lower)");
    if (setup.upper[i] - x[i] < 1e-4) hits.push_back(name + " (upper)");
  }
  return hits;
}

StartReport start_report(int start, const OptimizationResult& opt, double log_marginal_likelihood,
                         double loo_log_probability) {
  StartReport sr;
  sr.start = start;
  sr.ok = opt.ok;
  sr.objective = opt.ok ? -opt.value : 0.0;
  sr.log_marginal_likelihood = log_marginal_likelihood;
  sr.loo_log_probability = loo_log_probability;
  sr.iterations = opt.iterations;
  sr.evaluations = opt.evaluations;
  sr.stop_reason = opt.stop_reason;
  sr.hit_iteration_limit = opt.hit_iteration_limit;
  return sr;
}

nlohmann::json base_provenance(const FitResult& result, const Kernel& kernel, const Dataset& data,
                               const FitOptions& options) {
  nlohmann::json outputs = nlohmann::json::array();
  for (const OutputFitReport& r : result.outputs) {
    outputs.push_back({{"name", r.output},
                       {"log_marginal_likelihood", r.log_marginal_likelihood},
                       {"loo_log_probability", r.loo_log_probability},
                       {"best_start", r.best_start}});
  }
  return {{"tool", std::string("gpcomp ") + version()},
          {"fitted_at", utc_now()},
          {"kernel", kernel.spec()},
          {"objective", objective_name(options.objective)},
          {"optimizer", options.optimizer.name},
          {"restarts", options.restarts},
          {"seed", options.seed},
          {"dataset", {{"source", data.source}, {"rows", data.rows()}}},
          {"outputs", std::move(outputs)}};
}

double physical_memory_bytes() {
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
  return pages > 0 && page > 0 ? static_cast<double>(pages) * static_cast<double>(page) : 0.0;
}

ParameterSetup make_parameter_setup(const Dataset& data, const FitOptions& options) {
  ParameterSetup setup;
  setup.kernel = Kernel::parse(options.kernel, static_cast<int>(data.input_dim()));
  setup.names = gp_parameter_names(setup.kernel);
  check_known_names(keys_of(options.priors), setup.names, "--prior");
  check_known_names(keys_of(options.initial_values), setup.names, "--init");
  resolve_log_bounds(setup.kernel, options.bounds, setup.lower, setup.upper);
  setup.priors.resize(setup.names.size());
  for (std::size_t i = 0; i < setup.names.size(); ++i) {
    if (const auto it = options.priors.find(setup.names[i]); it != options.priors.end()) setup.priors[i] = it->second;
  }
  return setup;
}

// The data-driven start (with the user's initial values) and the random restarts.
std::vector<Eigen::VectorXd> make_starts(const ParameterSetup& setup, const Eigen::MatrixXd& z, const Eigen::VectorXd& y,
                                         const FitOptions& options, int output) {
  std::vector<Eigen::VectorXd> starts;
  starts.push_back(data_driven_start(setup.kernel, z, y, setup.lower, setup.upper));
  for (std::size_t i = 0; i < setup.names.size(); ++i) {
    if (const auto it = options.initial_values.find(setup.names[i]); it != options.initial_values.end()) {
      if (!(std::isfinite(it->second) && it->second > 0.0)) {
        throw Error(ErrorCode::bad_parameter, "initial value of '" + setup.names[i] + "' must be positive and finite");
      }
      starts[0][static_cast<Eigen::Index>(i)] = std::log(it->second);
    }
  }
  // "none" evaluates the initial values only.
  const int restarts = options.optimizer.name == "none" ? 0 : options.restarts;
  for (Eigen::VectorXd& x : random_starts(setup.lower, setup.upper, restarts, options.seed, output)) {
    starts.push_back(std::move(x));
  }
  return starts;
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
    if (term.has_own_parameter()) theta[term.own_parameter()] = 0.0;  // alpha = 1, offset = 1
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

namespace {

FitResult fit_exact(const Dataset& data, const FitOptions& options, const ParameterSetup& setup) {
  const auto fit_begin = Clock::now();
  const Kernel& kernel = setup.kernel;
  const std::vector<std::string>& names = setup.names;
  const Eigen::VectorXd& lower = setup.lower;
  const Eigen::VectorXd& upper = setup.upper;
  const std::vector<Prior>& priors = setup.priors;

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

    const std::vector<Eigen::VectorXd> starts = make_starts(setup, z, y, options, static_cast<int>(o));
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
          value = -(e.value + log_prior_of(priors, x));
          if (gradient != nullptr) {
            *gradient = -e.gradient;
            subtract_prior_gradient(priors, x, *gradient);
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
      report.evaluations += opt.evaluations;
      report.starts.push_back(start_report(s, opt, lml_at_optimum[static_cast<std::size_t>(s)],
                                           loo_at_optimum[static_cast<std::size_t>(s)]));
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
    report.bound_hits = bound_hits(setup, winner.x);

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

  model.provenance = base_provenance(result, kernel, data, options);
  model.method = "exact";
  result.method = "exact";
  validate_model(model);
  result.seconds = std::chrono::duration<double>(Clock::now() - fit_begin).count();
  return result;
}

// fitc / vfe: one SparseGp per output, starts one after the other (each evaluation already runs
// on options.threads threads over row groups).
FitResult fit_sparse(const Dataset& data, const FitOptions& options, const ParameterSetup& setup,
                     SparseMethod method, Eigen::Index m) {
  const auto fit_begin = Clock::now();
  const Kernel& kernel = setup.kernel;
  const Eigen::Index p = static_cast<Eigen::Index>(setup.names.size());
  FitResult result;
  Model& model = result.model;
  model.method = sparse_method_name(method);
  model.input_names = data.input_names;
  model.input_standardization = fit_standardization(data.inputs);
  const Eigen::MatrixXd z = standardize(data.inputs, model.input_standardization);
  model.training_inputs.resize(0, z.cols());
  const Eigen::MatrixXd initial_inducing = options.inducing_init == FitOptions::InducingInit::kmeans
                                               ? kmeans_inducing(z, m, options.seed)
                                               : select_rows(z, random_subset(z.rows(), m, options.seed));
  const Eigen::Index inducing_size = options.optimize_inducing ? initial_inducing.size() : 0;
  // Inducing inputs may move up to half the data's range beyond it, per input.
  Eigen::VectorXd lower(p + inducing_size), upper(p + inducing_size);
  lower.head(p) = setup.lower;
  upper.head(p) = setup.upper;
  for (Eigen::Index k = 0; k < (options.optimize_inducing ? z.cols() : 0); ++k) {
    const double lo = z.col(k).minCoeff(), hi = z.col(k).maxCoeff();
    const double margin = 0.5 * std::max(hi - lo, 1e-3);
    lower.segment(p + k * m, m).setConstant(lo - margin);
    upper.segment(p + k * m, m).setConstant(hi + margin);
  }
  SparseGpOptions sparse_options;
  sparse_options.method = method;
  sparse_options.jitter = options.jitter;
  sparse_options.threads = options.threads;
  sparse_options.block_rows = options.block_rows;
  const SingleThreadedLinearAlgebra single_threaded_blas;  // threads over row groups instead

  for (Eigen::Index o = 0; o < data.output_dim(); ++o) {
    const auto output_begin = Clock::now();
    const std::string& output_name = data.output_names[static_cast<std::size_t>(o)];
    const Standardization ys = fit_standardization(data.outputs.col(o));
    const Eigen::VectorXd y = standardize(data.outputs.col(o), ys).col(0);
    SparseGp gp(kernel, z, y, initial_inducing, sparse_options);
    const std::vector<Eigen::VectorXd> starts = make_starts(setup, z, y, options, static_cast<int>(o));
    const int start_count = static_cast<int>(starts.size());
    const auto inducing_of = [&](const Eigen::VectorXd& x) -> Eigen::MatrixXd {
      if (!options.optimize_inducing) return initial_inducing;
      return Eigen::Map<const Eigen::MatrixXd>(x.data() + p, m, z.cols());
    };
    OutputFitReport report;
    report.output = output_name;
    report.parameter_names = setup.names;
    std::vector<OptimizationResult> optima;
    double best_so_far = -std::numeric_limits<double>::infinity();
    int best = -1;
    for (int s = 0; s < start_count; ++s) {
      Eigen::VectorXd x0(p + inducing_size);
      x0.head(p) = starts[static_cast<std::size_t>(s)];
      if (options.optimize_inducing) x0.tail(inducing_size) = Eigen::Map<const Eigen::VectorXd>(initial_inducing.data(), inducing_size);
      int evaluations = 0;
      const ObjectiveFunction objective = [&](const Eigen::VectorXd& x, double& value, Eigen::VectorXd* gradient) {
        const Eigen::VectorXd theta = x.head(p);
        if (options.optimize_inducing) gp.set_inducing(inducing_of(x));
        const SparseEvaluation e = gp.objective(theta, gradient != nullptr, options.optimize_inducing && gradient != nullptr);
        if (!e.ok) return false;
        value = -(e.value + log_prior_of(setup.priors, theta));
        if (gradient != nullptr) {
          gradient->resize(x.size());
          gradient->head(p) = -e.gradient;
          Eigen::VectorXd head = gradient->head(p);
          subtract_prior_gradient(setup.priors, theta, head);
          gradient->head(p) = head;
          if (options.optimize_inducing) {
            gradient->tail(inducing_size) = -Eigen::Map<const Eigen::VectorXd>(e.inducing_gradient.data(), inducing_size);
          }
        }
        ++evaluations;
        if (options.progress) {
          options.progress(FitProgress{FitProgress::Event::evaluation, static_cast<int>(o), output_name, s, start_count,
                                       evaluations, e.value, best_so_far,
                                       std::chrono::duration<double>(Clock::now() - fit_begin).count()});
        }
        return true;
      };
      optima.push_back(minimize(objective, x0, lower, upper, options.optimizer));
      const OptimizationResult& opt = optima.back();
      if (opt.ok) best_so_far = std::max(best_so_far, -opt.value);
      // The sparse objective (VFE bound, FITC LML) stands in for the LML; no LOO for sparse GPs.
      const StartReport sr =
          start_report(s, opt, opt.ok ? -opt.value - log_prior_of(setup.priors, opt.x.head(p)) : 0.0,
                       std::numeric_limits<double>::quiet_NaN());
      report.evaluations += opt.evaluations;
      report.starts.push_back(sr);
      if (opt.ok && (best < 0 || opt.value < optima[static_cast<std::size_t>(best)].value)) best = s;
      if (options.progress) {
        FitProgress event{FitProgress::Event::start_finished, static_cast<int>(o), output_name, s, start_count,
                          opt.evaluations, sr.log_marginal_likelihood, best_so_far,
                          std::chrono::duration<double>(Clock::now() - fit_begin).count()};
        event.loo_log_probability = sr.loo_log_probability;
        options.progress(event);
      }
    }
    if (best < 0) {
      throw Error(ErrorCode::numerical, "output '" + output_name + "': the " + model.method +
                                            " objective could not be evaluated at any start (K(U, U) is not "
                                            "positive definite even with jitter)");
    }
    const OptimizationResult& winner = optima[static_cast<std::size_t>(best)];
    const Eigen::VectorXd theta = winner.x.head(p);
    gp.set_inducing(inducing_of(winner.x));
    SparsePosterior posterior = gp.posterior(theta);
    report.best_start = best;
    report.log_parameters = theta;
    report.log_marginal_likelihood = posterior.objective;
    report.loo_log_probability = std::numeric_limits<double>::quiet_NaN();
    report.log_prior = log_prior_of(setup.priors, theta);
    report.iterations = winner.iterations;
    report.stop_reason = winner.stop_reason;
    report.hit_iteration_limit = winner.hit_iteration_limit;
    report.bound_hits = bound_hits(setup, theta);
    report.jitter = posterior.jitter;

    OutputModel out;
    out.name = output_name;
    out.kernel = kernel;
    out.log_parameters = theta;
    out.target_mean = ys.mean[0];
    out.target_scale = ys.scale[0];
    out.inducing_inputs = gp.inducing();
    out.alpha = std::move(posterior.alpha);
    if (options.keep_variance) {
      out.cholesky = std::move(posterior.inducing_cholesky);
      out.posterior_cholesky = std::move(posterior.posterior_cholesky);
    }
    out.jitter = posterior.jitter;
    out.log_marginal_likelihood = posterior.objective;
    report.seconds = std::chrono::duration<double>(Clock::now() - output_begin).count();
    model.outputs.push_back(std::move(out));
    result.outputs.push_back(std::move(report));
  }
  model.provenance = base_provenance(result, kernel, data, options);
  model.provenance["method"] = model.method;
  model.provenance["inducing"] = {{"count", m},
                                  {"initialisation", options.inducing_init == FitOptions::InducingInit::kmeans ? "kmeans++" : "random"},
                                  {"optimized", options.optimize_inducing}};
  result.method = model.method;
  result.inducing = m;
  validate_model(model);
  result.seconds = std::chrono::duration<double>(Clock::now() - fit_begin).count();
  return result;
}

}  // namespace

const char* method_name(FitOptions::Method method) {
  switch (method) {
    case FitOptions::Method::automatic: return "auto";
    case FitOptions::Method::exact: return "exact";
    case FitOptions::Method::sod: return "sod";
    case FitOptions::Method::fitc: return "fitc";
    case FitOptions::Method::vfe: return "vfe";
  }
  return "auto";
}

FitOptions::Method method_from_name(const std::string& name) {
  for (FitOptions::Method m : {FitOptions::Method::automatic, FitOptions::Method::exact, FitOptions::Method::sod,
                               FitOptions::Method::fitc, FitOptions::Method::vfe}) {
    if (name == method_name(m)) return m;
  }
  throw Error(ErrorCode::usage, std::string("unknown method '").append(name).append("' (expected auto, exact, sod, fitc or vfe)"));
}

FitOptions::InducingInit inducing_init_from_name(const std::string& name) {
  if (name == "kmeans") return FitOptions::InducingInit::kmeans;
  if (name == "random") return FitOptions::InducingInit::random;
  throw Error(ErrorCode::usage, std::string("unknown inducing initialisation '").append(name).append("' (expected kmeans or random)"));
}

FitOptions::Subset subset_from_name(const std::string& name) {
  if (name == "random") return FitOptions::Subset::random;
  if (name == "greedy") return FitOptions::Subset::greedy;
  throw Error(ErrorCode::usage, std::string("unknown subset selection '").append(name).append("' (expected random or greedy)"));
}

double exact_fit_bytes(Eigen::Index n, const Kernel& kernel) {
  // Ky and its factor, one weight matrix, and the kernel matrix workspace.
  const int matrices = 3 + kernel_matrix_count(kernel);
  return 8.0 * static_cast<double>(n) * static_cast<double>(n) * matrices;
}

FitResult fit_gp(const Dataset& data, const FitOptions& options) {
  check_common_options(data, options);
  const ParameterSetup setup = make_parameter_setup(data, options);
  const Eigen::Index n = data.rows();
  constexpr Eigen::Index kDefaultInducing = 512, kDefaultSubset = 2000;
  FitOptions::Method method = options.method;
  std::string reason;
  if (method == FitOptions::Method::automatic) {
    if (n <= options.automatic_exact_rows) {
      method = FitOptions::Method::exact;
      reason = "exact: " + std::to_string(n) + " rows (exact up to " + std::to_string(options.automatic_exact_rows) + ")";
    } else {
      method = FitOptions::Method::vfe;
      std::ostringstream text;
      text << "vfe: " << n << " rows is above " << options.automatic_exact_rows << ", where an exact GP costs O(N^3) time"
           << " and " << std::setprecision(3) << exact_fit_bytes(n, setup.kernel) / 1073741824.0
           << " GiB; VFE with M inducing inputs costs O(N M^2) and keeps the exact GP's noise model";
      reason = text.str();
    }
  }
  const bool sparse = method == FitOptions::Method::fitc || method == FitOptions::Method::vfe;
  if ((sparse || method == FitOptions::Method::sod) && options.objective == FitOptions::Objective::loo) {
    throw Error(ErrorCode::usage, std::string("--objective loo needs an exact GP; method ").append(method_name(method)).append(" maximises its own objective"));
  }
  if (options.inducing < 0) throw Error(ErrorCode::usage, "--inducing must be at least 1 (or 0 for the default)");
  Eigen::Index m = options.inducing;
  if (m == 0) m = std::min(n, method == FitOptions::Method::sod ? kDefaultSubset : kDefaultInducing);
  if ((sparse || method == FitOptions::Method::sod) && m > n) {
    throw Error(ErrorCode::usage, "--inducing " + std::to_string(m) + " is more than the " + std::to_string(n) + " rows");
  }
  if (options.block_rows < 1) throw Error(ErrorCode::usage, "--block-rows must be at least 1");

  FitResult result;
  if (method == FitOptions::Method::exact) {
    const double concurrent = std::min(options.threads, options.restarts + 1);
    const double needed = exact_fit_bytes(n, setup.kernel) * concurrent;
    const double available = physical_memory_bytes();
    if (available > 0.0 && needed > 0.8 * available) {
      std::ostringstream text;
      text << "an exact GP on " << n << " rows needs about " << std::setprecision(3) << needed / 1073741824.0
           << " GiB for its " << n << " x " << n << " matrices, and this machine has " << available / 1073741824.0
           << " GiB: use a sparse method (--method vfe --inducing 512) or fewer rows (--method sod)";
      throw Error(ErrorCode::usage, text.str());
    }
    result = fit_exact(data, options, setup);
  } else if (method == FitOptions::Method::sod) {
    const Eigen::MatrixXd z = standardize(data.inputs, fit_standardization(data.inputs));
    const std::vector<Eigen::Index> rows = options.subset == FitOptions::Subset::greedy ? greedy_subset(z, m, options.seed)
                                                                                         : random_subset(n, m, options.seed);
    Dataset subset;
    subset.input_names = data.input_names;
    subset.output_names = data.output_names;
    subset.inputs = select_rows(data.inputs, rows);
    subset.outputs = select_rows(data.outputs, rows);
    subset.source = data.source;
    result = fit_exact(subset, options, setup);
    result.model.method = "sod";
    result.method = "sod";
    result.inducing = m;
    result.model.provenance["method"] = "sod";
    result.model.provenance["dataset"]["rows"] = n;
    result.model.provenance["subset"] = {{"rows", m},
                                         {"selection", options.subset == FitOptions::Subset::greedy ? "greedy" : "random"}};
  } else {
    result = fit_sparse(data, options, setup, method == FitOptions::Method::fitc ? SparseMethod::fitc : SparseMethod::vfe, m);
  }
  result.method_reason = reason;
  return result;
}

}  // namespace gpcomp
