#include "gpcomp/train/fit.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <ctime>
#include <functional>
#include <iomanip>
#include <sstream>
#include <limits>
#include <mutex>
#include <numeric>
#include <random>
#include <thread>
#include <tuple>
#include <utility>

#include <unistd.h>

#include <Eigen/Cholesky>

#include "detail/fit_objective.hpp"
#include "detail/golden_section.hpp"
#include "gpcomp/train/detail/fit_starts.hpp"
#include "gpcomp/train/cholesky.hpp"
#include "gpcomp/train/correlated_noise.hpp"
#include "gpcomp/train/exact_gp.hpp"
#include "gpcomp/train/kernel_matrix.hpp"
#include "gpcomp/train/inducing.hpp"
#include "gpcomp/runtime/error.hpp"
#include "gpcomp/runtime/version.hpp"
#include "gpcomp/train/standardization.hpp"
#include "gpcomp/train/thinning.hpp"
#include "gpcomp/train/threads.hpp"
#include "gpcomp/train/training_region.hpp"

namespace gpcomp::train {
using runtime::BasisEvaluator;
using runtime::BasisFamily;
using runtime::Kernel;
using runtime::KernelTerm;
using runtime::Model;
using runtime::ModelMethod;
using runtime::OutputModel;
using runtime::ParameterBounds;
using runtime::Provenance;
using runtime::Standardization;
using runtime::basis_size;
using runtime::gp_default_bounds;
using runtime::gp_parameter_names;
using runtime::is_sparse;
using runtime::method_name;
using runtime::model_method_from_name;
using runtime::validate_model;

namespace {

using Clock = std::chrono::steady_clock;
using detail::data_driven_start;
using detail::FitMeasures;
using detail::kmeans_sample_rows;
using detail::random_starts;
using detail::resolve_log_bounds;
using detail::FitObjective;
using ParameterSetup = detail::FitParameters;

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

std::string utc_now() { return utc_timestamp(std::time(nullptr)); }


void check_common_options(Eigen::Index rows, const FitOptions& options) {
  if (rows < 1) throw Error(ErrorCode::too_few_rows, "cannot fit a GP to a dataset without rows");
  if (options.restarts < 0) throw Error(ErrorCode::usage, "FitOptions::restarts must be at least 0");
  if (options.threads < 0) throw Error(ErrorCode::usage, "FitOptions::threads must be at least 0 (0: all hardware threads)");
  if (options.optimizer.max_iterations < 1) {
    throw Error(ErrorCode::usage, "FitOptions::optimizer.max_iterations must be at least 1");
  }
  if (options.inducing < 0) throw Error(ErrorCode::usage, "FitOptions::inducing must be at least 1 (or 0 for the default)");
  if (options.block_rows < 1) throw Error(ErrorCode::usage, "FitOptions::block_rows must be at least 1");
  if (options.auto_optimizer_pair_rows < 0) throw Error(ErrorCode::usage, "FitOptions::auto_optimizer_pair_rows must be at least 0");
  check_optimizer_name(options.optimizer.name);
}

// The optimizer that runs on `rows` rows: auto is nlopt:lbfgs alone above auto_optimizer_pair_rows.
std::string optimizer_for(const FitOptions& options, Eigen::Index rows) {
  if (options.optimizer.name == "auto" && rows > options.auto_optimizer_pair_rows) return "nlopt:lbfgs";
  return options.optimizer.name;
}

double log_prior_of(const std::vector<Prior>& priors, const Eigen::Ref<const Eigen::VectorXd>& x) {
  double total = 0.0;
  for (std::size_t i = 0; i < priors.size(); ++i) total += priors[i].log_density(x[static_cast<Eigen::Index>(i)]);
  return total;
}

void subtract_prior_gradient(const std::vector<Prior>& priors, const Eigen::Ref<const Eigen::VectorXd>& x,
                             Eigen::VectorXd& gradient) {
  for (std::size_t i = 0; i < priors.size(); ++i) {
    gradient[static_cast<Eigen::Index>(i)] -= priors[i].log_density_derivative(x[static_cast<Eigen::Index>(i)]);
  }
}

// Within 1e-4 in log units (0.01 %) of a bound counts as on it.
bool at_lower(const ParameterSetup& setup, const Eigen::VectorXd& x, Eigen::Index i) { return x[i] - setup.lower[i] < 1e-4; }
bool at_upper(const ParameterSetup& setup, const Eigen::VectorXd& x, Eigen::Index i) { return setup.upper[i] - x[i] < 1e-4; }

// What an ARD length scale on or near its upper bound means for its input (see OutputFitReport):
// the term changes by about sqrt(s2) * span / l across the input's span in the data, in output
// standard deviations; below 0.1 counts as no effect.
constexpr double kNoEffect = 0.1;
// "Near": within a factor 2. The Ceres backends' sigmoid approaches a bound only
// asymptotically, and flattens the objective on the way, so a length scale the bound caps may
// stop short of it.
constexpr double kNearUpperLog = 0.6931471805599453;  // log 2

void report_bounds(const ParameterSetup& setup, const Eigen::VectorXd& x, const Eigen::VectorXd& z_low,
                   const Eigen::VectorXd& z_high, const std::vector<std::string>& input_names, OutputFitReport& report) {
  const Kernel& kernel = setup.kernel;
  std::vector<int> input_of(static_cast<std::size_t>(x.size()), -1);  // ARD length scale -> input
  for (const KernelTerm& t : kernel.terms()) {
    if (!t.ard) continue;
    for (int k = 0; k < t.length_scale_count; ++k) input_of[static_cast<std::size_t>(t.first_length_scale() + k)] = k;
  }
  bool only_ard = !kernel.terms().empty();
  for (const KernelTerm& t : kernel.terms()) only_ard = only_ard && t.ard;
  std::vector<bool> off(static_cast<std::size_t>(kernel.input_dim()), only_ard), capped(off.size(), false);
  for (int k = 0; k < kernel.input_dim(); ++k) {
    const double span = z_high[k] >= z_low[k] ? z_high[k] - z_low[k] : 0.0;
    for (const KernelTerm& t : kernel.terms()) {
      if (!t.ard) continue;
      const Eigen::Index l = t.first_length_scale() + k;
      const bool on_upper = setup.upper[l] - x[l] < kNearUpperLog;
      const bool small = std::exp(0.5 * x[t.first_parameter] - x[l]) * span < kNoEffect;
      off[static_cast<std::size_t>(k)] = off[static_cast<std::size_t>(k)] && on_upper && small;
      if (on_upper && !small) capped[static_cast<std::size_t>(k)] = true;
    }
  }
  // Correlated noise at a bound is that term switched off (no variance, or a time scale at which
  // it is white or constant): information, not a fault.
  const Eigen::Index own = kernel.parameter_count() + 1;
  for (Eigen::Index i = 0; i < setup.lower.size(); ++i) {
    const std::string& name = setup.names[static_cast<std::size_t>(i)];
    const int k = input_of[static_cast<std::size_t>(i)];
    if (at_lower(setup, x, i)) {
      report.bound_hits.push_back(name + " (lower)");
      if (i < own) report.suspicious_bound_hits.push_back(name + " (lower)");
    }
    if (at_upper(setup, x, i)) {
      report.bound_hits.push_back(name + " (upper)");
      if (k < 0 && i < own) report.suspicious_bound_hits.push_back(name + " (upper)");
    }
  }
  for (int k = 0; k < kernel.input_dim(); ++k) {
    if (off[static_cast<std::size_t>(k)]) report.inputs_without_effect.push_back(input_names[static_cast<std::size_t>(k)]);
    if (capped[static_cast<std::size_t>(k)]) report.inputs_nearly_linear.push_back(input_names[static_cast<std::size_t>(k)]);
  }
}

double physical_memory_bytes() {
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
  return pages > 0 && page > 0 ? static_cast<double>(pages) * static_cast<double>(page) : 0.0;
}

// Correlated noise over rows with these times and run labels (either may be empty): without times,
// the row numbers stand for them, so that only the labels cut recordings.
std::shared_ptr<const CorrelatedNoise> correlated_noise_over(const Eigen::VectorXd& time, const Eigen::VectorXd& labels, bool in_time,
                                                             bool run_offset) {
  const Eigen::Index rows = std::max(time.size(), labels.size());
  const Eigen::VectorXd t =
      time.size() > 0 ? time : Eigen::VectorXd::LinSpaced(rows, 0.0, static_cast<double>(std::max<Eigen::Index>(rows - 1, 0)));
  return std::make_shared<const CorrelatedNoise>(correlated_noise_of(t, labels, in_time, run_offset));
}

// Correlated noise's default bounds: its variance up to the white noise's limit; its time scale from
// half the rows' usual step (below it C is white) to ten times the longest run.
std::vector<ParameterBounds> correlated_noise_bounds(const CorrelatedNoise& noise) {
  double longest = 0.0;
  for (const TimeRun& run : noise.runs.runs) longest = std::max(longest, noise.time[run.end - 1] - noise.time[run.begin]);
  if (!(noise.runs.step > 0.0)) {
    throw Error(ErrorCode::usage, "FitOptions::noise ou needs runs of two or more rows (every run has one row)");
  }
  return {{1e-6, 10.0}, {0.5 * noise.runs.step, std::max(10.0 * longest, noise.runs.step)}};
}

// The default bounds of the correlated noise's parameters, by name, in its order (correlated_noise.hpp).
std::vector<std::pair<const char*, ParameterBounds>> correlated_noise_defaults(const CorrelatedNoise& noise) {
  std::vector<std::pair<const char*, ParameterBounds>> defaults;
  if (noise.in_time) {
    const std::vector<ParameterBounds> b = correlated_noise_bounds(noise);
    defaults = {{kCorrelatedNoiseVarianceName, b[0]}, {kCorrelatedNoiseTimeScaleName, b[1]}};
  }
  // An offset's variance up to the white noise's limit, like C_t's.
  if (noise.run_offset) defaults.emplace_back(kRunOffsetVarianceName, ParameterBounds{1e-6, 10.0});
  return defaults;
}

ParameterSetup make_parameter_setup(const Dataset& data, const FitOptions& options) {
  ParameterSetup setup;
  setup.kernel = Kernel::parse(options.kernel, static_cast<int>(data.input_dim()));
  setup.names = gp_parameter_names(setup.kernel);
  std::map<std::string, ParameterBounds> kernel_bounds = options.bounds;
  std::vector<ParameterBounds> noise_bounds;
  const bool in_time = options.noise == FitOptions::Noise::ornstein_uhlenbeck, run_offset = fits_run_offset(options);
  if (in_time && data.time.size() == 0) {
    throw Error(ErrorCode::usage, "FitOptions::noise ou needs the rows' times (a time column)");
  }
  if (run_offset && data.time.size() == 0 && data.run_labels.size() == 0) {
    throw Error(ErrorCode::usage, "FitOptions::rigid_body.torque_offset run needs the rows' runs (a run or a time column)");
  }
  if (in_time || run_offset) {
    setup.correlated_noise = correlated_noise_over(data.time, data.run_labels, in_time, run_offset);
    // With one run the offset's spread and the joint's offset column are one and the same.
    if (run_offset && setup.correlated_noise->recordings.runs.size() < 2) {
      throw Error(ErrorCode::usage, "FitOptions::rigid_body.torque_offset run needs rows of two or more runs (these are one run): "
                                    "use joint");
    }
    for (const auto& [name, bounds] : correlated_noise_defaults(*setup.correlated_noise)) {
      const auto given = kernel_bounds.find(name);
      noise_bounds.push_back(given != kernel_bounds.end() ? given->second : bounds);
      if (given != kernel_bounds.end()) kernel_bounds.erase(given);
      setup.names.emplace_back(name);
    }
  }
  check_known_names(keys_of(options.priors), setup.names, "FitOptions::priors");
  check_known_names(keys_of(options.initial_values), setup.names, "FitOptions::initial_values");
  resolve_log_bounds(setup.kernel, kernel_bounds, setup.lower, setup.upper);
  const Eigen::Index own = setup.lower.size();
  setup.lower.conservativeResize(own + static_cast<Eigen::Index>(noise_bounds.size()));
  setup.upper.conservativeResize(setup.lower.size());
  for (std::size_t i = 0; i < noise_bounds.size(); ++i) {
    detail::set_log_bounds(setup.names[static_cast<std::size_t>(own) + i], noise_bounds[i], own + static_cast<Eigen::Index>(i),
                           setup.lower, setup.upper);
  }
  setup.priors.resize(setup.names.size());
  for (std::size_t i = 0; i < setup.names.size(); ++i) {
    if (const auto it = options.priors.find(setup.names[i]); it != options.priors.end()) setup.priors[i] = it->second;
  }
  return setup;
}

// The data-driven start (with the user's initial values) and the random restarts.
std::vector<Eigen::VectorXd> make_starts(const ParameterSetup& setup, const Eigen::VectorXd& z_low,
                                         const Eigen::VectorXd& z_high, double y_variance, const FitOptions& options,
                                         int output) {
  std::vector<Eigen::VectorXd> starts;
  // The kernel's and the noise's; then correlated noise's, if any.
  const Eigen::Index own = setup.kernel.parameter_count() + 1;
  starts.push_back(data_driven_start(setup.kernel, z_low, z_high, y_variance, setup.lower.head(own), setup.upper.head(own)));
  if (const auto& c = setup.correlated_noise) {
    // A tenth of the targets' variance, correlated over ten steps; an offset of a tenth too.
    Eigen::Index p = own;
    const double tenth = std::log(0.1 * (y_variance > 0.0 ? y_variance : 1.0));
    starts[0].conservativeResize(p + c->parameter_count());
    if (c->in_time) {
      starts[0][p++] = tenth;
      starts[0][p++] = std::log(10.0 * c->runs.step);
    }
    if (c->run_offset) starts[0][p] = tenth;
    starts[0] = starts[0].cwiseMax(setup.lower).cwiseMin(setup.upper);
  }
  for (std::size_t i = 0; i < setup.names.size(); ++i) {
    if (const auto it = options.initial_values.find(setup.names[i]); it != options.initial_values.end()) {
      if (!(std::isfinite(it->second) && it->second > 0.0)) {
        throw Error(ErrorCode::bad_parameter, "FitOptions::initial_values: '" + setup.names[i] + "' must be positive and finite");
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

const char* noise_name(FitOptions::Noise noise) { return noise == FitOptions::Noise::ornstein_uhlenbeck ? "ou" : "white"; }

FitOptions::Noise noise_from_name(const std::string& name) {
  if (name == "white") return FitOptions::Noise::white;
  if (name == "ou") return FitOptions::Noise::ornstein_uhlenbeck;
  throw Error(ErrorCode::usage, "unknown noise '" + name + "' (expected white or ou)");
}

bool fits_run_offset(const FitOptions& options) {
  return options.basis == BasisFamily::rbd && options.rigid_body.torque_offset == RigidBodyBasisOptions::TorqueOffset::run;
}

Dataset rows_for_fit(Dataset data, const FitOptions& options) {
  const bool timed = options.noise == FitOptions::Noise::ornstein_uhlenbeck || fits_run_offset(options);
  return timed ? data : without_time(std::move(data));
}

FitOptions with_noise(FitOptions options, FitOptions::Noise noise) {
  options.noise = noise;
  if (noise == FitOptions::Noise::white) {
    for (const char* name : {kCorrelatedNoiseVarianceName, kCorrelatedNoiseTimeScaleName}) {
      options.bounds.erase(name);
      options.priors.erase(name);
      options.initial_values.erase(name);
    }
  }
  return options;
}

FitOptions::Objective objective_from_name(const std::string& name) {
  if (name == "lml") return FitOptions::Objective::lml;
  if (name == "loo") return FitOptions::Objective::loo;
  throw Error(ErrorCode::usage, std::string("unknown objective '").append(name).append("' (expected lml or loo)"));
}

namespace detail {

void resolve_log_bounds(const Kernel& kernel, const std::map<std::string, ParameterBounds>& overrides,
                        Eigen::VectorXd& lower, Eigen::VectorXd& upper) {
  const std::vector<std::string> names = gp_parameter_names(kernel);
  check_known_names(keys_of(overrides), names, "FitOptions::bounds");
  const std::vector<ParameterBounds> defaults = gp_default_bounds(kernel);
  const auto p = static_cast<Eigen::Index>(names.size());
  lower.resize(p);
  upper.resize(p);
  for (Eigen::Index i = 0; i < p; ++i) {
    ParameterBounds b = defaults[static_cast<std::size_t>(i)];
    if (const auto it = overrides.find(names[static_cast<std::size_t>(i)]); it != overrides.end()) b = it->second;
    set_log_bounds(names[static_cast<std::size_t>(i)], b, i, lower, upper);
  }
}

void set_log_bounds(const std::string& name, const ParameterBounds& b, Eigen::Index i, Eigen::VectorXd& lower,
                    Eigen::VectorXd& upper) {
  if (!(std::isfinite(b.lower) && std::isfinite(b.upper) && b.lower > 0.0 && b.upper > b.lower)) {
    throw Error(ErrorCode::bad_parameter, "bounds of '" + name + "' must satisfy 0 < lower < upper < inf, got " +
                                              std::to_string(b.lower) + ":" + std::to_string(b.upper));
  }
  lower[i] = std::log(b.lower);
  upper[i] = std::log(b.upper);
}

Eigen::VectorXd data_driven_start(const Kernel& kernel, const Eigen::MatrixXd& z, const Eigen::VectorXd& y,
                                  const Eigen::VectorXd& lower, const Eigen::VectorXd& upper) {
  Eigen::VectorXd low, high;
  column_range(z, single_process(), low, high);
  const double variance = y.size() > 0 ? column_moments(y, kDefaultBlockRows).variance[0] : 1.0;
  return data_driven_start(kernel, low, high, variance, lower, upper);
}

Eigen::VectorXd data_driven_start(const Kernel& kernel, const Eigen::VectorXd& low, const Eigen::VectorXd& high,
                                  double variance, const Eigen::VectorXd& lower, const Eigen::VectorXd& upper) {
  if (lower.size() != kernel.parameter_count() + 1 || upper.size() != lower.size()) {
    throw Error(ErrorCode::bad_parameter, "data_driven_start: bounds for " + std::to_string(lower.size()) +
                                              " parameters, the kernel and the noise have " +
                                              std::to_string(kernel.parameter_count() + 1));
  }
  const Eigen::Index d = low.size();
  // Half the range of each input: a length scale over which the function can turn once.
  Eigen::VectorXd spread(d);
  for (Eigen::Index k = 0; k < d; ++k) {
    const double range = high[k] >= low[k] ? high[k] - low[k] : 0.0;
    spread[k] = range > 0.0 ? 0.5 * range : 1.0;
  }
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

}  // namespace detail

namespace {

// Everything one output's fit produced.
struct FittedOutput {
  OutputModel model;
  OutputFitReport report;
  Eigen::VectorXd point;  // the winner's variables: theta, then any extra ones (log v_c)
};

// The multi-start driver: minimises -(F(x) + log prior(theta)) from every start, picks the best
// (ties go to the earlier start, so the choice does not depend on timing), reports and freezes.
FittedOutput fit_from_starts(FitObjective& objective, const std::vector<Eigen::VectorXd>& starts, const ParameterSetup& setup,
                     const FitOptions& options, int output, const std::string& output_name, Clock::time_point fit_begin) {
  const auto output_begin = Clock::now();
  const Eigen::Index p = objective.parameter_count();
  const int start_count = static_cast<int>(starts.size());
  // Each start runs every backend of the optimizer (auto: two), as tasks of their own so that
  // exact fits run them concurrently; a start ends when its last leg does (better_of).
  const std::vector<std::string> leg_names = optimizer_legs(options.optimizer.name);
  const int leg_count = static_cast<int>(leg_names.size());
  const int task_count = start_count * leg_count;
  std::vector<OptimizationResult> leg_optima(static_cast<std::size_t>(task_count));
  std::vector<int> legs_left(starts.size(), leg_count);
  // Evaluations per start, both legs together, for the progress events.
  const std::unique_ptr<std::atomic<int>[]> start_evaluations(new std::atomic<int>[starts.size()]());
  std::vector<OptimizationResult> optima(starts.size());
  std::vector<FitMeasures> measures(starts.size());
  std::mutex progress_mutex;
  double best_so_far = -std::numeric_limits<double>::infinity();
  const auto elapsed = [&] { return std::chrono::duration<double>(Clock::now() - fit_begin).count(); };

  const auto run_task = [&](FitObjective& f, int task) {
    const int s = task / leg_count;
    const std::size_t leg = static_cast<std::size_t>(task % leg_count);
    std::atomic<int>& evaluations = start_evaluations[static_cast<std::size_t>(s)];
    const ObjectiveFunction minimised = [&](const Eigen::VectorXd& x, double& value, Eigen::VectorXd* gradient) {
      double F = 0.0;
      if (!f.evaluate(x, F, gradient)) return false;
      value = -(F + log_prior_of(setup.priors, x.head(p)));
      if (gradient != nullptr) {
        *gradient = -*gradient;
        Eigen::VectorXd head = gradient->head(p);
        subtract_prior_gradient(setup.priors, x.head(p), head);
        gradient->head(p) = head;
      }
      const int done = ++evaluations;
      if (options.progress && done % f.progress_every() == 0) {
        const std::lock_guard lock(progress_mutex);
        FitProgress event{FitProgress::Event::evaluation, output, output_name, s, start_count, done, 0.0,
                          best_so_far, elapsed()};
        f.describe(F, event);
        options.progress(event);
      }
      return true;
    };
    const std::size_t k = static_cast<std::size_t>(s);
    OptimizerSettings settings = options.optimizer;
    settings.name = leg_names[leg];
    leg_optima[static_cast<std::size_t>(task)] = minimize(minimised, f.initial_point(starts[k]), f.lower, f.upper, settings);
    {
      const std::lock_guard lock(progress_mutex);
      if (--legs_left[k] > 0) return;
    }
    const auto first = leg_optima.begin() + s * leg_count;
    optima[k] = better_of(std::vector<OptimizationResult>(first, first + leg_count), leg_names);
    const OptimizationResult& opt = optima[k];
    measures[k] = f.at_optimum(opt, opt.ok ? log_prior_of(setup.priors, opt.x.head(p)) : 0.0);
    const std::lock_guard lock(progress_mutex);
    if (opt.ok) best_so_far = std::max(best_so_far, -opt.value);
    if (options.progress) {
      FitProgress event{FitProgress::Event::start_finished, output, output_name, s, start_count, opt.evaluations,
                        measures[k].log_marginal_likelihood, best_so_far, elapsed()};
      event.loo_log_probability = measures[k].loo_log_probability;
      options.progress(event);
    }
  };

  if (objective.concurrent_starts()) {
    std::atomic<int> next_task{0};
    const auto worker = [&] {
      const std::unique_ptr<FitObjective> local = objective.clone();
      for (int t = next_task++; t < task_count; t = next_task++) run_task(*local, t);
    };
    const int thread_count = std::min(resolve_threads(options.threads), task_count);
    std::vector<std::thread> pool;
    for (int t = 1; t < thread_count; ++t) pool.emplace_back(worker);
    worker();
    for (std::thread& t : pool) t.join();
  } else {
    for (int t = 0; t < task_count; ++t) run_task(objective, t);
  }

  FittedOutput fit;
  OutputFitReport& report = fit.report;
  report.output = output_name;
  report.parameter_names = objective.names;
  int best = -1;
  for (int s = 0; s < start_count; ++s) {
    const OptimizationResult& opt = optima[static_cast<std::size_t>(s)];
    const FitMeasures& m = measures[static_cast<std::size_t>(s)];
    StartReport sr;
    sr.start = s;
    sr.ok = opt.ok;
    sr.objective = opt.ok ? -opt.value : 0.0;
    sr.log_marginal_likelihood = m.log_marginal_likelihood;
    sr.loo_log_probability = m.loo_log_probability;
    sr.iterations = opt.iterations;
    sr.evaluations = opt.evaluations;
    sr.stop_reason = opt.stop_reason;
    sr.hit_iteration_limit = opt.hit_iteration_limit;
    report.starts.push_back(std::move(sr));
    report.evaluations += opt.evaluations;
    if (opt.ok && (best < 0 || opt.value < optima[static_cast<std::size_t>(best)].value)) best = s;
  }
  if (best < 0) throw Error(ErrorCode::numerical, "output '" + output_name + "': " + objective.failure_text());
  const OptimizationResult& winner = optima[static_cast<std::size_t>(best)];
  FitMeasures reported = measures[static_cast<std::size_t>(best)];
  fit.model = objective.freeze(winner.x, options.keep_variance, reported);
  fit.model.name = output_name;
  const Eigen::VectorXd theta = winner.x.head(p);
  fit.point = winner.x;
  report.best_start = best;
  report.log_parameters = theta;
  report.log_marginal_likelihood = reported.log_marginal_likelihood;
  report.loo_log_probability = reported.loo_log_probability;
  report.log_prior = log_prior_of(setup.priors, theta);
  report.iterations = winner.iterations;
  report.stop_reason = winner.stop_reason;
  report.hit_iteration_limit = winner.hit_iteration_limit;
  report.jitter = fit.model.jitter;
  report.seconds = std::chrono::duration<double>(Clock::now() - output_begin).count();
  return fit;
}


// The joint LML of all outputs with beta ~ N(0, sd^2 I) shared: sum of the plain LMLs, then
// + 1/2 b^T A^-1 b - 1/2 log |A| - p log sd, A = I / sd^2 + sum gram, b = sum projection.
// (The sweeps compare it plus the hyperparameters' log priors, which each step maximises too.)
double shared_log_marginal_likelihood(const std::vector<BasisEvidence>& evidence, double sd) {
  const Eigen::Index p = evidence.front().gram.rows();
  Eigen::MatrixXd a = Eigen::MatrixXd::Identity(p, p) / (sd * sd);
  Eigen::VectorXd b = Eigen::VectorXd::Zero(p);
  double value = -static_cast<double>(p) * std::log(sd);
  for (const BasisEvidence& e : evidence) {
    a += e.gram;
    b += e.projection;
    value += e.plain;
  }
  const Eigen::LLT<Eigen::MatrixXd> llt(a);
  return value + 0.5 * b.dot(llt.solve(b)) - llt.matrixLLT().diagonal().array().log().sum();
}

// The prior of output `o`'s beta given the other outputs' data (BasisPrior::Kind::information).
BasisPrior prior_from_others(const std::vector<BasisEvidence>& evidence, std::size_t o, double sd) {
  const Eigen::Index p = evidence.front().gram.rows();
  BasisPrior prior;
  prior.kind = BasisPrior::Kind::information;
  prior.precision = Eigen::MatrixXd::Identity(p, p) / (sd * sd);
  prior.information = Eigen::VectorXd::Zero(p);
  for (std::size_t other = 0; other < evidence.size(); ++other) {
    if (other == o) continue;
    prior.precision += evidence[other].gram;
    prior.information += evidence[other].projection;
  }
  return prior;
}

// The rbd basis shared by every output (rigid_body_basis.hpp): one beta ~ N(0, sd^2 I), integrated
// out jointly. The outputs' hyperparameters meet only in beta's posterior, so the joint LML is
// maximised by block coordinate ascent: each output in turn is refitted from where it stands with
// the other outputs' evidence about beta as its prior,
//   Lambda_-o = B^-1 + sum_{o' != o} H_o'^T K_o'^-1 H_o',   b_-o = sum_{o' != o} H_o'^T K_o'^-1 y_o',
// which makes its objective log p(y_o | y_-o): the joint LML less terms that do not depend on its
// hyperparameters. No step lowers the joint LML; the sweeps stop when it rises by less than
// 1e-6 (relative), or after kSweeps. Every output starts from its own fit with the plain prior (the
// restarts are spent there), and ends with the joint posterior at the final hyperparameters.
// objective_for(o, prior) builds output o's objective with its H on all p shared columns (zero
// where its joint's row does not depend on one).
using ObjectiveFactory = std::function<std::unique_ptr<FitObjective>(std::size_t output, const BasisPrior& prior)>;

std::vector<FittedOutput> fit_shared_basis(const ParameterSetup& setup, const Eigen::MatrixXd& z,
                                        const std::vector<Eigen::VectorXd>& y, const ObjectiveFactory& objective_for,
                                        const std::vector<std::string>& names, const FitOptions& options,
                                        Clock::time_point fit_begin) {
  constexpr int kSweeps = 4;
  const std::size_t outputs = y.size();
  const double sd = options.basis_prior.sd;
  std::vector<FittedOutput> fits;
  std::vector<Eigen::VectorXd> theta;  // each output's variables (theta, then any log v_c)
  std::vector<BasisEvidence> evidence;
  for (std::size_t o = 0; o < outputs; ++o) {
    const std::unique_ptr<FitObjective> objective = objective_for(o, options.basis_prior);
    Eigen::VectorXd low, high;
    column_range(z, single_process(), low, high);
    const double variance = column_moments(y[o], options.block_rows).variance[0];
    const std::vector<Eigen::VectorXd> starts = make_starts(setup, low, high, variance, options, static_cast<int>(o));
    fits.push_back(fit_from_starts(*objective, starts, setup, options, static_cast<int>(o), names[o], fit_begin));
    theta.push_back(fits.back().point);
    evidence.push_back(objective->basis_evidence(theta.back()));
  }
  FitOptions step = options;
  step.restarts = 0;
  const auto objective_with_priors = [&] {
    double total = shared_log_marginal_likelihood(evidence, sd);
    for (const Eigen::VectorXd& t : theta) total += log_prior_of(setup.priors, t.head(static_cast<Eigen::Index>(setup.names.size())));
    return total;
  };
  double joint = objective_with_priors();
  int sweeps = 0;
  for (; sweeps < kSweeps; ++sweeps) {
    for (std::size_t o = 0; o < outputs; ++o) {
      const std::unique_ptr<FitObjective> objective = objective_for(o, prior_from_others(evidence, o, sd));
      const FittedOutput refit = fit_from_starts(*objective, {theta[o]}, setup, step, static_cast<int>(o), names[o], fit_begin);
      fits[o].report.evaluations += refit.report.evaluations;
      theta[o] = refit.point;
      evidence[o] = objective->basis_evidence(theta[o]);
    }
    const double previous = joint;
    joint = objective_with_priors();
    if (joint - previous <= 1e-6 * std::max(1.0, std::abs(joint))) {
      ++sweeps;
      break;
    }
  }
  // Freeze every output at the final hyperparameters with the joint posterior of beta.
  FitOptions frozen = options;
  frozen.restarts = 0;
  frozen.optimizer.name = "none";
  for (std::size_t o = 0; o < outputs; ++o) {
    const std::unique_ptr<FitObjective> objective = objective_for(o, prior_from_others(evidence, o, sd));
    FittedOutput final_fit = fit_from_starts(*objective, {theta[o]}, setup, frozen, static_cast<int>(o), names[o], fit_begin);
    OutputFitReport& report = final_fit.report;
    report.starts = std::move(fits[o].report.starts);
    report.best_start = fits[o].report.best_start;
    report.evaluations += fits[o].report.evaluations;
    report.iterations = fits[o].report.iterations;
    report.stop_reason = fits[o].report.stop_reason + "; shared basis: " + std::to_string(sweeps) +
                         " sweep(s) of block coordinate ascent, joint LML " + std::to_string(joint);
    report.seconds = std::chrono::duration<double>(Clock::now() - fit_begin).count();
    fits[o] = std::move(final_fit);
  }
  return fits;
}

}  // namespace

const char* method_choice_name(std::optional<ModelMethod> method) { return method ? method_name(*method) : "auto"; }

std::optional<ModelMethod> method_from_name(const std::string& name) {
  if (name == "auto") return std::nullopt;
  if (const std::optional<ModelMethod> m = model_method_from_name(name)) return m;
  throw Error(ErrorCode::usage, std::string("unknown method '").append(name).append("' (expected auto, exact, sod, fitc or vfe)"));
}

void require_exact_gp(ModelMethod method, const std::string& what) {
  if (method == ModelMethod::exact) return;
  throw Error(ErrorCode::usage, what + " needs an exact GP (closed-form leave-one-out from one Cholesky factor); method " +
                                    method_name(method) + (is_sparse(method) ? " maximises its own objective" : " fits a subset"));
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

namespace {

// The rows at the increasing global indices `rows`, from every process, in order; this process
// holds rows [first_row, first_row + z.rows()).
Eigen::MatrixXd gather_selected_rows(const Eigen::MatrixXd& z, Eigen::Index first_row,
                                     const std::vector<Eigen::Index>& rows, const RowSplit& split) {
  std::vector<Eigen::Index> mine;
  for (const Eigen::Index r : rows) {
    if (r >= first_row && r < first_row + z.rows()) mine.push_back(r - first_row);
  }
  return split.gather_rows(select_rows(z, mine));
}

// M inducing inputs: random rows, or k-means++ on every row (at most kmeans_sample_rows of them,
// else that many drawn at random), run by process 0 and broadcast.
Eigen::MatrixXd initial_inducing(const Eigen::MatrixXd& z, Eigen::Index n, Eigen::Index m, const FitOptions& options,
                                 const RowSplit& split) {
  const Eigen::Index first_row = held_groups(n, options.block_rows, split).first_row;
  if (options.inducing_init == FitOptions::InducingInit::random) {
    return gather_selected_rows(z, first_row, random_subset(n, m, options.seed), split);
  }
  std::vector<Eigen::Index> sample;
  if (n <= kmeans_sample_rows) {
    sample.resize(static_cast<std::size_t>(n));
    std::iota(sample.begin(), sample.end(), Eigen::Index{0});
  } else {
    sample = random_subset(n, kmeans_sample_rows, options.seed ^ 0x9e3779b97f4a7c15ULL);  // a stream of its own
  }
  const Eigen::MatrixXd rows = gather_selected_rows(z, first_row, sample, split);
  Eigen::MatrixXd inducing(m, z.cols());
  if (split.process() == 0) inducing = kmeans_inducing(rows, m, options.seed);
  split.broadcast(inducing);
  return inducing;
}

}  // namespace

double exact_fit_bytes(Eigen::Index n, const Kernel& kernel) {
  // Ky and its factor, one weight matrix, and the kernel matrix workspace.
  const int matrices = 3 + kernel_matrix_count(kernel);
  return 8.0 * static_cast<double>(n) * static_cast<double>(n) * matrices;
}

FitResult fit_gp(const Dataset& data, const FitOptions& options) { return fit_gp(data, options, single_process()); }

std::string utc_timestamp(std::time_t when) {
  std::tm parts{};
  gmtime_r(&when, &parts);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &parts);
  return text;
}

void check_split_options(const FitOptions& options, int processes) {
  if (processes <= 1) return;
  const std::string k = " (" + std::to_string(processes) + " processes)";
  if (!options.method || !is_sparse(*options.method)) {
    throw Error(ErrorCode::usage, "a fit split over processes" + k + " is sparse: give FitOptions::method vfe or fitc");
  }
  if (options.objective != FitOptions::Objective::lml) {
    throw Error(ErrorCode::usage, "a fit split over processes" + k + " maximises FitOptions::objective lml");
  }
  if (options.basis == BasisFamily::rbd) {
    throw Error(ErrorCode::usage, "FitOptions::basis rbd is fitted in one process only, not split" + k);
  }
}

namespace {

constexpr Eigen::Index kDefaultInducing = 512, kDefaultSubset = 2000;

// The fit as the options and the data's size decide it (stage 1 of fit_gp).
struct FitPlan {
  ParameterSetup setup;  // kernel, parameter names, bounds, priors
  ModelMethod method = ModelMethod::exact;
  std::string method_reason;  // when chosen automatically
  Eigen::Index rows = 0;      // N, over every process
  Eigen::Index inducing = 0;  // M: inducing inputs (fitc, vfe) or subset rows (sod)
  std::string optimizer;      // what runs (optimizer_for the rows fitted: sod's subset, else N)
  bool rbd = false;
  bool shared_basis = false;  // rbd with one beta for every output
};

// The given method, or exact up to automatic_exact_rows rows and vfe beyond, and why.
std::pair<ModelMethod, std::string> choose_method(Eigen::Index n, const FitOptions& options, const Kernel& kernel) {
  if (options.method) return {*options.method, ""};
  if (n <= options.automatic_exact_rows) {
    return {ModelMethod::exact, "exact: " + std::to_string(n) + " rows (exact up to " + std::to_string(options.automatic_exact_rows) + ")"};
  }
  std::ostringstream text;
  text << "vfe: " << n << " rows is above " << options.automatic_exact_rows << ", where an exact GP costs O(N^3) time"
       << " and " << std::setprecision(3) << exact_fit_bytes(n, kernel) / 1073741824.0
       << " GiB; VFE with M inducing inputs costs O(N M^2) and keeps the exact GP's noise model";
  return {ModelMethod::vfe, text.str()};
}

// The kernel none and explicit-basis options against the method and the data's names.
void check_basis_options(const Dataset& data, const FitOptions& options, const FitPlan& plan) {
  if (plan.setup.kernel.is_zero()) {
    if (options.basis == BasisFamily::none) {
      throw Error(ErrorCode::usage, "FitOptions::kernel none needs explicit basis functions (FitOptions::basis): "
                                    "without them the model is noise alone");
    }
    if (is_sparse(plan.method)) {
      throw Error(ErrorCode::usage, std::string("FitOptions::kernel none leaves a sparse GP nothing to approximate: use method "
                                                "exact or sod (method ") + method_name(plan.method) + ")");
    }
  }
  if (options.basis == BasisFamily::none) return;
  if (options.objective == FitOptions::Objective::loo) {
    throw Error(ErrorCode::usage, "FitOptions::basis with objective loo is not supported yet (use objective lml)");
  }
  if (options.basis_prior.kind == BasisPrior::Kind::normal && !(options.basis_prior.sd > 0.0 && std::isfinite(options.basis_prior.sd))) {
    throw Error(ErrorCode::usage, "FitOptions::basis_prior.sd must be positive and finite");
  }
  if (!plan.rbd) return;
  if (options.rigid_body.chain.joints.empty()) {
    throw Error(ErrorCode::usage, "FitOptions::basis rbd needs the nominal chain (FitOptions::rigid_body.chain, from the URDF)");
  }
  check_rigid_body_basis_options(options.rigid_body, data.input_names, data.output_names);
  if (plan.shared_basis && is_sparse(plan.method) && options.optimize_inducing) {
    throw Error(ErrorCode::usage, "FitOptions::basis rbd shared across outputs does not move inducing inputs "
                                  "(FitOptions::optimize_inducing); share none, or keep them fixed");
  }
  if (plan.shared_basis && options.basis_prior.kind != BasisPrior::Kind::normal) {
    throw Error(ErrorCode::usage, "FitOptions::basis rbd shared across outputs needs a normal basis prior (FitOptions::basis_prior.sd); "
                                  "with a vague prior, share none");
  }
}

// An exact fit whose matrices would not fit in 80 % of the machine's memory fails before it starts.
void check_exact_fit_memory(Eigen::Index n, const FitOptions& options, const std::string& optimizer, const Kernel& kernel) {
  const auto tasks = static_cast<int>(optimizer_legs(optimizer).size()) * (options.restarts + 1);
  const double concurrent = std::min(resolve_threads(options.threads), tasks);
  const double needed = exact_fit_bytes(n, kernel) * concurrent;
  const double available = physical_memory_bytes();
  if (available > 0.0 && needed > 0.8 * available) {
    std::ostringstream text;
    text << "an exact GP on " << n << " rows needs about " << std::setprecision(3) << needed / 1073741824.0
         << " GiB for its " << n << " x " << n << " matrices, and this machine has " << available / 1073741824.0
         << " GiB: use a sparse method (FitOptions::method vfe, FitOptions::inducing 512) or fewer rows "
            "(FitOptions::method sod)";
    throw Error(ErrorCode::usage, text.str());
  }
}

// Stage 1: every option checked against the data's size and names, before any work.
FitPlan plan_fit(const Dataset& data, const FitOptions& options, const RowSplit& split) {
  FitPlan plan;
  const Eigen::Index n = plan.rows = split.total(data.rows());
  check_common_options(n, options);
  check_split_options(options, split.processes());
  if (split.processes() > 1) check_process_count(row_groups(n, options.block_rows), split.processes());
  plan.setup = make_parameter_setup(data, options);
  std::tie(plan.method, plan.method_reason) = choose_method(n, options, plan.setup.kernel);
  if (options.objective == FitOptions::Objective::loo) require_exact_gp(plan.method, "FitOptions::objective loo");
  if (plan.setup.correlated_noise) {
    const std::string what = options.noise == FitOptions::Noise::ornstein_uhlenbeck ? "FitOptions::noise ou"
                                                                                     : "FitOptions::rigid_body.torque_offset run";
    if (plan.method != ModelMethod::exact) {
      throw Error(ErrorCode::usage, what + " needs the exact method, which keeps every row's time and run (method " +
                                        method_name(plan.method) + (options.method ? "" : ", chosen for the row count") +
                                        "): use FitOptions::method exact, or fewer rows");
    }
    // A row's neighbours in time would predict its correlated noise, which prediction leaves out.
    if (options.objective == FitOptions::Objective::loo) {
      throw Error(ErrorCode::usage, what + " is fitted by objective lml: leave-one-out would predict each row from its "
                                           "neighbours' correlated noise");
    }
  }
  plan.rbd = options.basis == BasisFamily::rbd;
  plan.shared_basis = plan.rbd && options.rigid_body.share == RigidBodyBasisOptions::Share::outputs && data.output_dim() > 1;
  check_basis_options(data, options, plan);
  Eigen::Index m = options.inducing;
  if (m == 0) m = std::min(n, plan.method == ModelMethod::sod ? kDefaultSubset : kDefaultInducing);
  if (plan.method != ModelMethod::exact && m > n) {
    throw Error(ErrorCode::usage, "FitOptions::inducing " + std::to_string(m) + " is more than the " + std::to_string(n) + " rows");
  }
  plan.inducing = m;
  plan.optimizer = optimizer_for(options, plan.method == ModelMethod::sod ? m : n);
  if (plan.method == ModelMethod::exact) check_exact_fit_memory(n, options, plan.optimizer, plan.setup.kernel);
  return plan;
}

// Stage 2, sod only: the subset of M rows (random, or greedy on the standardised inputs).
Dataset select_subset(const Dataset& data, const FitPlan& plan, const FitOptions& options) {
  const Eigen::MatrixXd z = standardize(data.inputs, fit_standardization(data.inputs));
  const Eigen::Index m = plan.inducing;
  const std::vector<Eigen::Index> rows = options.subset == FitOptions::Subset::greedy ? greedy_subset(z, m, options.seed)
                                                                                       : random_subset(plan.rows, m, options.seed);
  Dataset subset;
  subset.input_names = data.input_names;
  subset.output_names = data.output_names;
  subset.inputs = select_rows(data.inputs, rows);
  subset.outputs = select_rows(data.outputs, rows);
  subset.source = data.source;
  return subset;
}

// What the outputs' fits share: the standardised inputs and their box, the basis and the sparse
// objective's setup (stage 3), then each output's standardised targets and basis matrix.
struct FitInputs {
  Eigen::MatrixXd z;
  Eigen::VectorXd z_low, z_high;
  RigidBodyBasisPlan rigid_body;
  detail::SparseObjectiveSetup sparse;
  std::vector<Standardization> target_standardization;
  std::vector<Eigen::VectorXd> targets;
  std::vector<Eigen::MatrixXd> bases;
  std::vector<std::vector<Eigen::Index>> columns;  // rbd: each output's columns of the model's basis
  std::vector<detail::CoulombColumn> coulomb;      // rbd: each output's Coulomb column, when v_c is learned
};

// Stage 3a: input standardisation, the basis plan and the inducing inputs; fills the model's
// inputs, standardisation and basis.
FitInputs set_up_inputs(const Dataset& fitted, const FitPlan& plan, const FitOptions& options, const RowSplit& split,
                        Model& model) {
  FitInputs in;
  model.method = plan.method;
  model.input_names = fitted.input_names;
  model.input_standardization = fit_standardization(column_moments(fitted.inputs, options.block_rows, split));
  in.z = standardize(fitted.inputs, model.input_standardization);
  column_range(in.z, split, in.z_low, in.z_high);
  model.basis = options.basis;
  model.basis_names = basis_column_names(options.basis, fitted.input_names);
  if (plan.rbd) {
    in.rigid_body = plan_rigid_body_basis(options.rigid_body, fitted.input_names, fitted.output_names, fitted.inputs, options.seed);
    model.rigid_body = in.rigid_body.basis;
    model.basis_names = in.rigid_body.column_names;
  }
  if (is_sparse(plan.method)) {
    detail::SparseObjectiveSetup& sparse = in.sparse;
    sparse.method = plan.method;
    sparse.inducing = initial_inducing(in.z, plan.rows, plan.inducing, options, split);
    sparse.split = &split;
    sparse.input_low = in.z_low;
    sparse.input_high = in.z_high;
    sparse.optimize_inducing = options.optimize_inducing;
    sparse.threads = options.threads;
    sparse.block_rows = options.block_rows;
    sparse.jitter = options.jitter;
    model.training_inputs.resize(0, in.z.cols());
  } else {
    model.training_inputs = in.z;
  }
  return in;
}

// The Coulomb column of output o's H (fitted_columns: H's columns, into the model's) with log v_c
// as a variable, when RigidBodyBasisOptions::coulomb learns it, boxed by coulomb_velocity_bounds
// and kept at unit RMS over the data (coulomb_basis_column; the model's column scale follows it).
// None when the plan did not keep it (each joint has one output at most: plan_rigid_body_basis).
detail::CoulombColumn coulomb_column(const Dataset& fitted, const RigidBodyBasisOptions& options, const RigidBodyBasisPlan& plan,
                                     std::size_t o, const std::vector<Eigen::Index>& fitted_columns, double target_scale) {
  detail::CoulombColumn coulomb;
  if (options.coulomb == RigidBodyBasisOptions::CoulombVelocity::fixed) return coulomb;
  const Eigen::Index joint = plan.output_joint[o];
  const Eigen::Index k = coulomb_column_position(plan, o, fitted_columns);
  if (k < 0) return coulomb;
  coulomb.column = k;
  coulomb.velocity = fitted.inputs.col(plan.basis.dq_inputs[static_cast<std::size_t>(joint)]);
  coulomb.model_column = fitted_columns[static_cast<std::size_t>(k)];
  coulomb.target_scale = target_scale;
  const CoulombVelocityBounds bounds = coulomb_velocity_bounds(options.coulomb_velocity, coulomb.velocity);
  coulomb.initial = std::log(options.coulomb_velocity);
  coulomb.lower = std::log(bounds.lower);
  coulomb.upper = std::log(bounds.upper);
  return coulomb;
}

// Stage 3b: each output's standardised targets and basis matrix H. With the rbd basis the targets
// are only scaled (by their RMS), not centred: the physics (and the torque offset column, when
// there is one) explains the residual's mean too, and the GP keeps a zero mean. Shared: every output's H spans
// all of the model's columns, to fit; its own columns are kept after.
void set_up_targets(const Dataset& fitted, const FitPlan& plan, const FitOptions& options, const RowSplit& split,
                    const Model& model, FitInputs& in) {
  BasisEvaluator basis_evaluator(model.basis, &model.rigid_body, in.z.cols());
  const auto output_count = static_cast<std::size_t>(fitted.output_dim());
  in.columns.resize(output_count);
  for (std::size_t o = 0; o < output_count; ++o) {
    const auto col = static_cast<Eigen::Index>(o);
    in.target_standardization.push_back(fit_standardization(column_moments(fitted.outputs.col(col), options.block_rows, split)));
    Standardization& ts = in.target_standardization.back();
    if (plan.rbd) {
      ts.scale[0] = std::sqrt(fitted.outputs.col(col).squaredNorm() / static_cast<double>(fitted.rows()));
      if (!(ts.scale[0] > 0.0)) ts.scale[0] = 1.0;
      ts.mean[0] = 0.0;
    }
    in.targets.push_back(standardize(fitted.outputs.col(col), ts).col(0));
    const Eigen::Index joint = plan.rbd ? in.rigid_body.output_joint[o] : 0;
    std::vector<Eigen::Index> fitted_columns;
    if (plan.rbd) {
      in.columns[o] = in.rigid_body.output_columns[o];
      fitted_columns = in.columns[o];
      if (plan.shared_basis) {
        fitted_columns.resize(model.basis_names.size());
        std::iota(fitted_columns.begin(), fitted_columns.end(), Eigen::Index{0});
      }
    }
    const Eigen::Index p = plan.rbd ? static_cast<Eigen::Index>(fitted_columns.size()) : basis_size(options.basis, in.z.cols());
    in.bases.push_back(basis_matrix(basis_evaluator, p, joint, fitted_columns, ts.scale[0], fitted.inputs, in.z));
    in.coulomb.push_back(plan.rbd ? coulomb_column(fitted, options.rigid_body, in.rigid_body, o, fitted_columns, ts.scale[0])
                                  : detail::CoulombColumn{});
    if (in.coulomb.back().learned()) in.bases.back().col(in.coulomb.back().column) = in.coulomb.back().values(in.coulomb.back().initial);
  }
}

// Stage 4a, for sparse methods and a v_c shared by every joint: the sparse objectives have no
// gradient in H yet, and one v_c couples outputs that are otherwise fitted one by one. So each
// output's v_c first maximises the exact LML of an evenly spaced subset of at most
// kCoulombSubsetRows rows, with that subset's own hyperparameters; shared: then the one v_c that
// maximises the sum of those LMLs at those hyperparameters (golden sections in log v_c between
// the smallest and the largest of them). The fit then holds v_c there (H is rebuilt).
constexpr Eigen::Index kCoulombSubsetRows = 1000;

// Whether v_c is learned by learn_coulomb_on_subsets and then held, rather than with the fit.
bool holds_coulomb_velocity(const FitPlan& plan, const FitOptions& options) {
  return plan.rbd && (is_sparse(plan.method) || options.rigid_body.coulomb == RigidBodyBasisOptions::CoulombVelocity::shared);
}

void learn_coulomb_on_subsets(const Dataset& fitted, const FitPlan& plan, const FitOptions& options, FitInputs& in,
                              Clock::time_point fit_begin) {
  const Eigen::Index rows = in.z.rows();
  const Eigen::Index step = std::max<Eigen::Index>(1, (rows + kCoulombSubsetRows - 1) / kCoulombSubsetRows);
  std::vector<Eigen::Index> picked;
  for (Eigen::Index i = 0; i < rows; i += step) picked.push_back(i);
  const Eigen::MatrixXd z = in.z(picked, Eigen::all);
  Eigen::VectorXd low, high;
  column_range(z, single_process(), low, high);
  FitOptions quiet = options;
  quiet.progress = nullptr;
  detail::FitParameters setup = plan.setup;  // with correlated noise, over the subset's times
  if (const auto& c = setup.correlated_noise) {
    setup.correlated_noise = correlated_noise_over(
        fitted.time.size() > 0 ? Eigen::VectorXd(fitted.time(picked)) : Eigen::VectorXd(),
        fitted.run_labels.size() > 0 ? Eigen::VectorXd(fitted.run_labels(picked)) : Eigen::VectorXd(), c->in_time, c->run_offset);
  }
  std::vector<std::unique_ptr<FitObjective>> objectives;
  std::vector<Eigen::VectorXd> points;
  for (std::size_t o = 0; o < in.coulomb.size(); ++o) {
    detail::CoulombColumn& coulomb = in.coulomb[o];
    if (!coulomb.learned()) continue;
    detail::CoulombColumn subset = coulomb;
    subset.velocity = coulomb.velocity(picked);
    const Eigen::VectorXd y = in.targets[o](picked);
    const Eigen::MatrixXd h = in.bases[o](picked, Eigen::all);
    objectives.push_back(
        detail::make_exact_objective(setup, z, y, FitOptions::Objective::lml, options.jitter, h, options.basis_prior, subset));
    const double variance = column_moments(y, options.block_rows).variance[0];
    const std::vector<Eigen::VectorXd> starts = make_starts(setup, low, high, variance, quiet, static_cast<int>(o));
    points.push_back(fit_from_starts(*objectives.back(), starts, setup, quiet, static_cast<int>(o), fitted.output_names[o], fit_begin).point);
    coulomb.initial = points.back()[points.back().size() - 1];
  }
  if (options.rigid_body.coulomb == RigidBodyBasisOptions::CoulombVelocity::shared && !points.empty()) {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (const Eigen::VectorXd& x : points) lo = std::min(lo, x[x.size() - 1]), hi = std::max(hi, x[x.size() - 1]);
    const auto total = [&](double log_velocity) {
      double sum = 0.0;
      for (std::size_t k = 0; k < points.size(); ++k) {
        Eigen::VectorXd x = points[k];
        x[x.size() - 1] = log_velocity;
        double value = 0.0;
        sum += objectives[k]->evaluate(x, value, nullptr) ? value : -std::numeric_limits<double>::infinity();
      }
      return sum;
    };
    const double shared = hi - lo < 1e-3 ? lo : detail::golden_section_minimum([&](double v) { return -total(v); }, lo, hi, 1e-3);
    for (detail::CoulombColumn& coulomb : in.coulomb) {
      if (coulomb.learned()) coulomb.initial = shared;
    }
  }
  for (std::size_t o = 0; o < in.coulomb.size(); ++o) {
    if (in.coulomb[o].learned()) in.bases[o].col(in.coulomb[o].column) = in.coulomb[o].values(in.coulomb[o].initial);
  }
}

// Stage 4: every output's hyperparameters, one output after another, or jointly with the shared
// rbd basis.
std::vector<FittedOutput> fit_outputs(const Dataset& fitted, const FitPlan& plan, const FitInputs& in, const FitOptions& options,
                                   const RowSplit& split, Clock::time_point fit_begin) {
  const ObjectiveFactory objective_for = [&](std::size_t o, const BasisPrior& prior) {
    if (!is_sparse(plan.method)) {
      return detail::make_exact_objective(plan.setup, in.z, in.targets[o], options.objective, options.jitter, in.bases[o], prior,
                                          holds_coulomb_velocity(plan, options) ? detail::CoulombColumn{} : in.coulomb[o]);
    }
    detail::SparseObjectiveSetup own = in.sparse;
    own.basis = in.bases[o];
    own.basis_prior = prior;
    return detail::make_sparse_objective(plan.setup, in.z, in.targets[o], own);
  };
  if (plan.shared_basis) return fit_shared_basis(plan.setup, in.z, in.targets, objective_for, fitted.output_names, options, fit_begin);
  std::vector<FittedOutput> fits;
  for (std::size_t o = 0; o < in.targets.size(); ++o) {
    const std::unique_ptr<FitObjective> objective = objective_for(o, options.basis_prior);
    const double variance = column_moments(in.targets[o], options.block_rows, split).variance[0];
    const std::vector<Eigen::VectorXd> starts = make_starts(plan.setup, in.z_low, in.z_high, variance, options, static_cast<int>(o));
    fits.push_back(fit_from_starts(*objective, starts, plan.setup, options, static_cast<int>(o), fitted.output_names[o], fit_begin));
  }
  return fits;
}

// Beta's posterior restricted to `keep`, the columns an output's row depends on (h is zero on the
// others), after a fit over all of the shared basis's columns.
void keep_basis_columns(const std::vector<Eigen::Index>& keep, OutputModel& model) {
  const auto count = static_cast<Eigen::Index>(keep.size());
  const auto at = [&](Eigen::Index i) { return keep[static_cast<std::size_t>(i)]; };
  Eigen::VectorXd mean(count);
  Eigen::MatrixXd covariance(count, count), solve(model.basis_solve.rows(), model.basis_solve.size() ? count : 0);
  for (Eigen::Index i = 0; i < count; ++i) {
    mean[i] = model.basis_mean[at(i)];
    for (Eigen::Index j = 0; j < count; ++j) covariance(i, j) = model.basis_covariance(at(i), at(j));
    if (solve.cols() > 0) solve.col(i) = model.basis_solve.col(at(i));
  }
  model.basis_mean = std::move(mean);
  model.basis_covariance = std::move(covariance);
  model.basis_solve = std::move(solve);
}

// Stage 5a, rbd: output o's joint's v_c, learned (the last variable of an exact fit, or the
// subset's: learn_coulomb_on_subsets) or fixed, into the model and the report.
void record_coulomb_velocity(std::size_t o, const FitPlan& plan, const FitOptions& options, const FitInputs& in, FittedOutput& fit,
                             Model& model) {
  if (!plan.rbd) return;
  const Eigen::Index joint = in.rigid_body.output_joint[o];
  const detail::CoulombColumn& coulomb = in.coulomb[o];
  if (coulomb.learned()) {
    const double log_velocity = holds_coulomb_velocity(plan, options) ? coulomb.initial : fit.point[fit.point.size() - 1];
    model.rigid_body.coulomb_velocity[joint] = std::exp(log_velocity);
    Eigen::VectorXd column;
    model.rigid_body.column_scale[coulomb.model_column] = coulomb_basis_column(coulomb.velocity, log_velocity, 1.0, column);
    // At a bound: information (at the upper one the column is nearly the viscous one).
    if (log_velocity - coulomb.lower < 1e-4) fit.report.bound_hits.emplace_back("coulomb_velocity (lower)");
    if (coulomb.upper - log_velocity < 1e-4) fit.report.bound_hits.emplace_back("coulomb_velocity (upper)");
  }
  fit.report.coulomb_velocity = model.rigid_body.coulomb_velocity[joint];
  fit.report.coulomb_velocity_learned = coulomb.learned();
}

// Stage 5, per output: the bound report, the target standardisation, the basis columns and
// beta's report (rbd: in physical units, beta_k / s_k, explicit_basis.hpp).
void finish_output(std::size_t o, const Dataset& fitted, const FitPlan& plan, const FitInputs& in, const Model& model,
                   FittedOutput& fit) {
  report_bounds(plan.setup, fit.report.log_parameters, in.z_low, in.z_high, fitted.input_names, fit.report);
  fit.model.target_mean = in.target_standardization[o].mean[0];
  fit.model.target_scale = in.target_standardization[o].scale[0];
  if (const auto& c = plan.setup.correlated_noise; c && c->run_offset) {
    const CorrelatedNoiseValues values = correlated_noise_values(*c, fit.report.log_parameters.tail(c->parameter_count()));
    fit.report.run_offset_sd = std::sqrt(values.run_offset_variance) * fit.model.target_scale;
  }
  if (plan.shared_basis) keep_basis_columns(in.columns[o], fit.model);
  fit.model.basis_joint = plan.rbd ? in.rigid_body.output_joint[o] : 0;
  fit.model.basis_columns = in.columns[o];
  const Eigen::Index p = fit.model.basis_mean.size();
  OutputFitReport& report = fit.report;
  report.basis_mean = fit.model.basis_mean;
  report.basis_sd = fit.model.basis_covariance.diagonal().cwiseMax(0.0).cwiseSqrt();
  if (p > 0) report.basis_units = plan.rbd ? "physical" : "standardised";
  if (!plan.rbd) {
    report.basis_names = model.basis_names;
    return;
  }
  for (Eigen::Index k = 0; k < p; ++k) {
    const Eigen::Index c = in.columns[o][static_cast<std::size_t>(k)];
    report.basis_names.push_back(model.basis_names[static_cast<std::size_t>(c)]);
    report.basis_mean[k] /= model.rigid_body.column_scale[c];
    report.basis_sd[k] /= model.rigid_body.column_scale[c];
  }
}

// Stage 6: what the model records of how it was made.
void write_provenance(const Dataset& data, const FitPlan& plan, const FitOptions& options, const FitResult& result,
                      Provenance& prov) {
  prov.tool = std::string("gpcomp ") + version();
  prov.fitted_at = utc_now();
  prov.kernel = plan.setup.kernel.spec();
  prov.objective = objective_name(options.objective);
  prov.optimizer = options.optimizer.name;
  prov.restarts = options.restarts;
  prov.seed = options.seed;
  prov.dataset.source = data.source;
  prov.dataset.rows = plan.rows;
  prov.dataset.inputs = data.input_names;
  prov.dataset.outputs = data.output_names;
  if (is_sparse(plan.method)) {
    prov.inducing = {plan.inducing, options.inducing_init == FitOptions::InducingInit::kmeans ? "kmeans++" : "random",
                     options.optimize_inducing};
  }
  if (plan.method == ModelMethod::sod) {
    prov.subset = {plan.inducing, options.subset == FitOptions::Subset::greedy ? "greedy" : "random"};
  }
  for (const OutputFitReport& r : result.outputs) {
    runtime::OutputProvenance& o = prov.outputs.emplace_back();
    o.name = r.output;
    o.log_marginal_likelihood = r.log_marginal_likelihood;
    o.loo_log_probability = r.loo_log_probability;
    o.best_start = r.best_start;
    if (const auto& c = plan.setup.correlated_noise) {
      const CorrelatedNoiseValues values = correlated_noise_values(*c, r.log_parameters.tail(c->parameter_count()));
      o.correlated_noise_variance = values.variance;
      o.correlated_noise_time_scale = values.time_scale;
      o.run_offset_variance = values.run_offset_variance;
    }
  }
}

}  // namespace

FitResult fit_gp(const Dataset& data, const FitOptions& given, const RowSplit& split) {
  const auto fit_begin = Clock::now();
  const FitPlan plan = plan_fit(data, given, split);
  FitOptions options = given;  // the stages run the plan's optimizer
  options.optimizer.name = plan.optimizer;
  const Dataset subset = plan.method == ModelMethod::sod ? select_subset(data, plan, options) : Dataset{};
  const Dataset& fitted = plan.method == ModelMethod::sod ? subset : data;

  FitResult result;
  result.method = plan.method;
  result.method_reason = plan.method_reason;
  result.inducing = plan.method == ModelMethod::exact ? 0 : plan.inducing;
  result.optimizer = plan.optimizer;
  Model& model = result.model;
  FitInputs in = set_up_inputs(fitted, plan, options, split, model);
  // Exact starts run concurrently with single-threaded arithmetic each; sparse evaluations thread
  // over row groups. Either way BLAS stays single-threaded, and is set back when the last fit ends.
  const SingleThreadedLinearAlgebra single_threaded_blas;
  set_up_targets(fitted, plan, options, split, model, in);
  if (holds_coulomb_velocity(plan, options)) learn_coulomb_on_subsets(fitted, plan, options, in, fit_begin);
  std::vector<FittedOutput> fits = fit_outputs(fitted, plan, in, options, split, fit_begin);
  for (std::size_t o = 0; o < fits.size(); ++o) {
    record_coulomb_velocity(o, plan, options, in, fits[o], model);
    finish_output(o, fitted, plan, in, model, fits[o]);
    model.outputs.push_back(std::move(fits[o].model));
    result.outputs.push_back(std::move(fits[o].report));
  }
  // Stage 5b: each output's residual autocorrelation time over every row of `data` (thinning.hpp),
  // skipped over several processes, which each hold only their own rows.
  if (split.processes() == 1) {
    const std::vector<std::optional<AutocorrelationTime>> measured = residual_autocorrelation(data, options);
    for (std::size_t o = 0; o < measured.size(); ++o) result.outputs[o].residual_autocorrelation = measured[o];
  }
  write_provenance(data, plan, options, result, model.provenance);
  model.training_region = make_training_region(model, in.z, split, held_groups(plan.rows, options.block_rows, split).first_row);
  validate_model(model);
  result.seconds = std::chrono::duration<double>(Clock::now() - fit_begin).count();
  return result;
}

}  // namespace gpcomp::train
