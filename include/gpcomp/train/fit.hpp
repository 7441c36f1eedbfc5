// Fitting GP hyperparameters by maximising the log marginal likelihood (or, on request, the
// leave-one-out log predictive probability), one GP per output.
//
// For each output: standardise inputs (shared) and the output, then maximise
//   J(theta) = LML(theta) + sum_p log prior_p(theta_p)         theta = log-hyperparameters
// (with Objective::loo, L_LOO(theta) in place of LML(theta); see exact_gp.hpp) inside box
// bounds, from several starts: a data-driven first start (or the user's initial values) and
// `restarts` log-uniform draws inside the bounds. The best J wins; its posterior
// (alpha, Cholesky factor) goes into the Model. The draws depend only on (seed, output index),
// and each start runs the same single-threaded arithmetic, so the result is identical whatever
// the thread count.
//
// Methods (FitOptions::method): exact (above); sod, the exact GP on a subset of M rows; fitc and
// vfe, sparse GPs with M inducing inputs (sparse_gp.hpp) whose objective J replaces the LML,
// optionally optimised over the inducing inputs too; none (automatic) picks exact up to
// automatic_exact_rows rows and vfe beyond, and says why (FitResult::method_reason). An exact
// fit whose matrices would not fit in the machine's memory fails before it starts.
//
// With FitOptions::basis (every method, objective lml), the LML (sparse: the method's objective) is that of the semi-parametric
// model with beta integrated out (basis.hpp, exact_gp.hpp), and the Model carries beta's posterior.
// Basis rbd (rigid_body_basis.hpp) shares one beta across the outputs by default: the joint LML
// of all outputs is then maximised by block coordinate ascent over the outputs.
// Every Model records its training region (training_region.hpp), for the evaluation's split.
//
// Every objective (exact LML, exact LOO, FITC, VFE) runs through one multi-start driver
// (one objective interface for all four). Each start runs every backend of the optimizer (auto:
// nlopt:lbfgs and ceres:bfgs, the better end kept; optimizer.hpp), each as a task. Exact tasks
// run concurrently on `threads` threads, each with single-threaded arithmetic; sparse tasks run
// one after the other, each evaluation on
// `threads` threads over a fixed number of row groups. Either way the result does not depend on
// the thread count.
//
// Options are checked before any work on the rows (the kernel, names, bounds and priors, the method
// and its counts, the basis and how the rbd chain maps onto the data's names); errors name the
// field ("FitOptions::restarts must be at least 0"), which the command-line tools translate into
// their flags. The stages then are: select rows (sod), set up (standardisation, basis plan,
// inducing inputs), fit each output, post-process, record provenance. fit_gp is thread-safe
// (concurrent calls share nothing); `progress` is called from worker threads, one call at a time.
#pragma once

#include <chrono>
#include <cstdint>
#include <ctime>
#include <functional>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "gpcomp/train/basis.hpp"
#include "gpcomp/train/rigid_body_basis.hpp"
#include "gpcomp/train/cholesky.hpp"
#include "gpcomp/train/dataset.hpp"
#include "gpcomp/train/row_split.hpp"
#include "gpcomp/train/time_series.hpp"
#include "gpcomp/train/optimizer.hpp"
#include "gpcomp/train/prior.hpp"
#include "gpcomp/runtime/kernel.hpp"
#include "gpcomp/runtime/model.hpp"

namespace gpcomp::train {

// What a fit reports while it runs (from worker threads, one call at a time).
struct FitProgress {
  enum class Event { evaluation, start_finished };
  Event event = Event::evaluation;
  int output = 0;            // index into the dataset's outputs
  std::string output_name;
  int start = 0;             // 0 = the first start, 1..restarts the random ones
  int starts = 1;
  int evaluations = 0;       // of this start, so far
  double log_marginal_likelihood = 0.0;  // current (evaluation) or final (start_finished)
  double best_objective = 0.0;           // best J over this output's finished starts so far
  double elapsed_seconds = 0.0;          // since the fit began
  // L_LOO, current or final, when the objective is loo. Evaluation events of a loo fit do not
  // compute the LML: there log_marginal_likelihood is NaN.
  double loo_log_probability = 0.0;
};

struct FitOptions {
  enum class InducingInit { kmeans, random };  // k-means++ and Lloyd steps, or random rows
  enum class Subset { random, greedy };        // sod rows (inducing.hpp)
  std::optional<runtime::ModelMethod> method;  // none: automatic (see above)
  // M for sod, fitc and vfe; 0: automatic, min(N, 2000) rows for sod, min(N, 512) inducing inputs otherwise.
  Eigen::Index inducing = 0;
  InducingInit inducing_init = InducingInit::kmeans;
  Subset subset = Subset::random;
  bool optimize_inducing = false;  // fitc / vfe: also move the inducing inputs
  Eigen::Index block_rows = kDefaultBlockRows;  // fitc / vfe: rows per block of the sufficient statistics
  Eigen::Index automatic_exact_rows = 5000;
  // lml: maximise the log marginal likelihood; loo: the leave-one-out log predictive
  // probability (R&W sec. 5.4.2), more robust to a misspecified kernel, about twice as costly.
  enum class Objective { lml, loo };
  std::string kernel = "se_ard";
  // Explicit basis functions (basis.hpp; R&W sec. 2.7), beta integrated out: every method, LML
  // objective only.
  runtime::BasisFamily basis = runtime::BasisFamily::none;
  BasisPrior basis_prior;
  RigidBodyBasisOptions rigid_body;  // basis rbd: the nominal chain and how the data maps onto it
  Objective objective = Objective::lml;
  // white: i.i.d. noise s_n^2 I. ornstein_uhlenbeck: also noise correlated in time over the rows'
  // times (Dataset::time, runs by Dataset::run_labels), s_c^2 exp(-|t - t'| / l_c) inside a run
  // (correlated_noise.hpp), with the parameters correlated_noise_variance and
  // correlated_noise_time_scale [s]. Exact method only; left out at prediction, where the model's
  // noise variance is s_n^2 + s_c^2.
  // With basis rbd and RigidBodyBasisOptions::TorqueOffset::run, the training covariance also
  // holds a per-run offset, s_b^2 inside one recording (Dataset::run_labels, or where the time
  // goes back), with the parameter run_offset_variance: the joint's offset column is the mean over
  // runs and s_b the spread between them. Exact method only; left out at prediction, where it is
  // part of the model's noise variance.
  enum class Noise { white, ornstein_uhlenbeck };
  Noise noise = Noise::white;
  OptimizerSettings optimizer;
  // Optimizer auto runs both its backends from each start up to this many rows (N, over every
  // process), nlopt:lbfgs alone beyond: there an evaluation costs seconds, and on the 10^5-row
  // benchmark nlopt:lbfgs reached the best LML in 57 evaluations where ceres:bfgs stopped 12 % short.
  Eigen::Index auto_optimizer_pair_rows = 50000;
  int restarts = 0;
  std::uint64_t seed = 0;
  // Threads, as everywhere in gpcomp: this many, 0 = all hardware threads (resolve_threads).
  int threads = 1;
  // By GP parameter name (gp_parameter_names), natural units; unnamed ones keep the defaults.
  std::map<std::string, runtime::ParameterBounds> bounds;
  std::map<std::string, Prior> priors;
  std::map<std::string, double> initial_values;  // replace the data-driven first start's values
  bool keep_variance = true;                     // store Cholesky factors in the model
  JitterPolicy jitter;
  std::function<void(const FitProgress&)> progress;
};

struct StartReport {
  int start = 0;
  bool ok = false;
  double objective = 0.0;               // J at the start's optimum
  double log_marginal_likelihood = 0.0;
  double loo_log_probability = 0.0;     // L_LOO at the start's optimum
  int iterations = 0;
  int evaluations = 0;
  std::string stop_reason;
  bool hit_iteration_limit = false;
};

struct OutputFitReport {
  std::string output;
  std::vector<std::string> parameter_names;  // gp_parameter_names of the kernel
  // Explicit basis: column names and beta's posterior mean and standard deviation; empty
  // without a basis. constant and linear: standardised units (targets standardised, inputs
  // z-scored). rbd: physical units, the correction to each base parameter (the named inertial
  // parameter or friction coefficient with those it stands for: kg, kg m, kg m^2; N m s/rad and
  // N m for revolute joints).
  std::vector<std::string> basis_names;
  Eigen::VectorXd basis_mean, basis_sd;
  std::string basis_units;  // "standardised" or "physical"; empty without a basis
  // rbd: the v_c of this output's joint's Coulomb column [rad/s or m/s], and whether the fit
  // learned it (RigidBodyBasisOptions::coulomb); NaN without the rbd basis.
  double coulomb_velocity = std::numeric_limits<double>::quiet_NaN();
  bool coulomb_velocity_learned = false;
  // TorqueOffset::run: s_b, the sd of the offset between runs, in the output's units (N m);
  // NaN otherwise.
  double run_offset_sd = std::numeric_limits<double>::quiet_NaN();
  Eigen::VectorXd log_parameters;            // best, standardised units
  // Of the standardised data at the best start. With the rbd basis shared across outputs it is
  // log p(y_o | the other outputs): these do not add up to the joint LML, which the stop reason
  // gives.
  double log_marginal_likelihood = 0.0;
  double loo_log_probability = 0.0;          // L_LOO there (standardised data), whatever the objective
  double log_prior = 0.0;                    // sum of log priors there (0 without priors)
  int best_start = 0;
  int iterations = 0;   // of the best start
  int evaluations = 0;  // of all starts
  std::string stop_reason;
  bool hit_iteration_limit = false;
  std::vector<std::string> bound_hits;  // "name (lower)" / "name (upper)", every hit
  // ARD length scales on or near (within a factor 2) their upper bound, by what they mean for
  // their input k. Across the
  // input's span in the (standardised) data a term changes by about sqrt(signal_variance) *
  // span_k / l_k output standard deviations (first order, for the stationary families):
  //  - inputs_without_effect: below 0.1 in every term, and no isotropic or linear term reads the
  //    inputs: ARD switched the input off (information, not a fault);
  //  - inputs_nearly_linear: 0.1 or more in some term: a long length scale with a large signal
  //    variance imitates a linear trend, and the bound caps it ("+ linear" models it directly).
  std::vector<std::string> inputs_without_effect;
  std::vector<std::string> inputs_nearly_linear;
  // The hits that point at a problem: every hit but ARD length scales on their upper bound (which
  // the two lists above explain). For example a noise variance at its floor, a signal variance at
  // its ceiling, a length scale at its floor.
  std::vector<std::string> suspicious_bound_hits;
  double jitter = 0.0;
  double seconds = 0.0;
  std::vector<StartReport> starts;
  // With the rows' times (Dataset::time, one process): the autocorrelation time of the residual
  // the basis alone leaves (least squares over every row; without a basis, the targets less their
  // mean), over the time column's runs (time_series.hpp, threshold 0.1). Noise correlated over
  // more than the rows' spacing is what an i.i.d. noise term reads as signal.
  std::optional<AutocorrelationTime> residual_autocorrelation;
};

struct FitResult {
  runtime::ModelMethod method = runtime::ModelMethod::exact;  // what was run
  std::string method_reason;  // why, when the method was chosen automatically (else empty)
  Eigen::Index inducing = 0;  // M (sod: subset rows), 0 for exact
  // The optimizer that ran: FitOptions::optimizer.name, or nlopt:lbfgs where auto was asked above
  // auto_optimizer_pair_rows rows. The model's provenance records the same.
  std::string optimizer;
  runtime::Model model;
  std::vector<OutputFitReport> outputs;
  double seconds = 0.0;
};

// Names of the enums, and back; the *_from_name functions throw gpcomp::Error(usage) listing
// the valid names. A method choice is "auto" (nullopt) or a model method's name (model.hpp).
const char* method_choice_name(std::optional<runtime::ModelMethod> method);
std::optional<runtime::ModelMethod> method_from_name(const std::string& name);
FitOptions::InducingInit inducing_init_from_name(const std::string& name);
FitOptions::Subset subset_from_name(const std::string& name);

// Bytes an exact fit of n rows needs for its n x n matrices, per concurrent start.
double exact_fit_bytes(Eigen::Index n, const runtime::Kernel& kernel);

// "lml" / "loo", and back; objective_from_name throws gpcomp::Error(usage) on other names.
const char* objective_name(FitOptions::Objective objective);
FitOptions::Objective objective_from_name(const std::string& name);
// "white" / "ou", and back; noise_from_name throws gpcomp::Error(usage) on other names.
const char* noise_name(FitOptions::Noise noise);
FitOptions::Noise noise_from_name(const std::string& name);

// Whether the fit has a per-run offset: basis rbd with RigidBodyBasisOptions::TorqueOffset::run.
bool fits_run_offset(const FitOptions& options);

// The rows as a fit with `options` needs them: with their times and run labels for noise
// ornstein_uhlenbeck or a per-run offset, without them otherwise (given times, fit_gp measures the
// residual's autocorrelation for its report, which a caller that already measured it does not
// need).
Dataset rows_for_fit(Dataset data, const FitOptions& options);

// `options` with `noise`; for white noise without the bounds, priors and initial values of the
// correlated noise's parameters (correlated_noise.hpp), which a white-noise fit does not have.
FitOptions with_noise(FitOptions options, FitOptions::Noise noise);

// Closed-form leave-one-out (objective loo, cross-validation's LOO) needs an exact GP: throws
// gpcomp::Error(usage) "<what> needs an exact GP ..." for any other method. The one such check.
void require_exact_gp(runtime::ModelMethod method, const std::string& what);

// Throws gpcomp::Error: bad_kernel_spec, bad_parameter (unknown names, bad bounds or initial
// values), usage (a field out of range, named: "FitOptions::restarts ..."), too_few_rows,
// numerical (no start could be evaluated).
FitResult fit_gp(const Dataset& data, const FitOptions& options);

// The same fit with the rows split over processes (row_split.hpp): `data` holds this process's
// rows, aligned to the row groups of (N, options.block_rows), and every process calls fit_gp
// together. The result, identical on every process, is bit for bit the one-process fit of all
// rows. With more than one process the options must pass check_split_options; inducing inputs
// start from k-means++ on at most 65536 rows (detail::kmeans_sample_rows), gathered to every process.
FitResult fit_gp(const Dataset& data, const FitOptions& options, const RowSplit& split);

// What a fit split over `processes` > 1 supports (usage errors otherwise): FitOptions::method
// given as fitc or vfe, objective lml, basis not rbd. fit_gp checks it; a tool can check it
// before it reads any data.
void check_split_options(const FitOptions& options, int processes);

// Provenance::fitted_at's format (ISO 8601, UTC, whole seconds) of a time.
std::string utc_timestamp(std::time_t when);

}  // namespace gpcomp::train
