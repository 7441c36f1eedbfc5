// Kernel selection by cross-validation: K-fold with hyperparameters refitted on every training
// fold, and closed-form leave-one-out at the all-data hyperparameters.
//
// Folds. `blocked` folds are contiguous ranges of rows (fold f holds rows [f N / K, (f+1) N / K)):
// robot logs are time series, neighbouring rows are nearly duplicates, and random folds put
// those neighbours on both sides of the split, so they overstate accuracy. `blocked` is the
// default; `random` deals a seeded permutation of the rows into K near-equal folds. With run
// labels (make_run_folds, gp-cv --groups COLUMN, e.g. gp-residual's `trajectory`), folds hold
// whole runs instead: with R runs (maximal stretches of equal consecutive labels), fold f holds
// runs [f R / K, (f+1) R / K), so no run is split between training and test.
//
// For every kernel and fold, fit_gp runs on the training rows (FitOptions as given, threads = 1),
// and the held-out rows are scored by evaluate (evaluation.hpp: gpcomp::runtime::Predictor with
// VarianceKind::observation, metrics.hpp), with the training fold's mean and population variance
// as MSLL's trivial model. The (kernel, fold) fits and the all-data fits run as independent tasks on a pool of
// `threads` threads; each writes its own slot, so the result does not depend on the thread count.
// With a TaskSplit (task_split.hpp, gp-cv under mpirun), this process runs only its share of the
// tasks; the results travel as bytes (the model in its CBOR file encoding, which keeps every
// double) and every process ends with the same result, bit for bit, as one process would.
//
// Leave-one-out (with_loo): ExactGp::leave_one_out at each output's all-data hyperparameters,
// converted to user units (mean * scale + offset, variance * scale^2), scored against the
// all-data mean and variance (MSLL).
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "gpcomp/train/dataset.hpp"
#include "gpcomp/train/fit.hpp"
#include "gpcomp/train/metrics.hpp"
#include "gpcomp/train/task_split.hpp"
#include "gpcomp/train/time_series.hpp"
#include "gpcomp/runtime/model.hpp"

namespace gpcomp::train {

enum class FoldScheme { blocked, random };

// "blocked" / "random", and back (other names: gpcomp::Error(usage)).
const char* fold_scheme_name(FoldScheme scheme);
FoldScheme fold_scheme_from_name(const std::string& name);

struct Fold {
  std::vector<Eigen::Index> train;  // ascending row indices
  std::vector<Eigen::Index> test;   // ascending row indices
};

// K folds whose test sets partition 0..rows-1. Throws gpcomp::Error(usage) unless 2 <= k <= rows.
// The seed matters for `random` only.
std::vector<Fold> make_folds(Eigen::Index rows, int k, FoldScheme scheme = FoldScheme::blocked,
                             std::uint64_t seed = 0);

// Folds of whole runs from one label per row (see above). Throws gpcomp::Error(usage) unless
// 2 <= k <= number of runs.
std::vector<Fold> make_run_folds(const Eigen::VectorXd& run_labels, int k);

// The folds with a guard gap (time_series.hpp): each fold's training rows lose those closer than
// `guard` seconds to one of its test rows in the same run, so that noise correlated over `guard`
// does not tie the held-out rows to the training rows. guard <= 0 keeps the folds. Throws
// gpcomp::Error(usage) when the runs do not cover the folds' rows.
std::vector<Fold> guard_folds(std::vector<Fold> folds, const Eigen::Ref<const Eigen::VectorXd>& time, const TimeRuns& runs,
                              double guard);

// "se_ard; matern52_ard ;se_ard + linear" -> {"se_ard", "matern52_ard", "se_ard + linear"};
// an empty item throws gpcomp::Error(usage).
std::vector<std::string> split_kernel_list(std::string_view semicolon_separated);

// The rows `rows` of data, in that order.
Dataset subset_rows(const Dataset& data, const std::vector<Eigen::Index>& rows);

struct Spread {
  double mean = 0.0;
  double sd = 0.0;  // sample standard deviation over folds (n - 1); 0 for a single value
};

// Mean and sample standard deviation of the values (NaN if any value is NaN).
Spread spread_of(const std::vector<double>& values);

struct OutputCvSummary {
  std::string name;
  Spread msll, smse, rmse, nlpd;  // over folds
};

struct KernelCvResult {
  std::string kernel;                                // canonical spec
  std::vector<std::vector<OutputMetrics>> folds;     // [fold][output], empty without K-fold
  std::vector<OutputCvSummary> outputs;              // per output, over folds
  Spread msll, smse;  // of the per-fold averages over outputs
  // All-data fit: sum over outputs of the LML of the standardised data at the best start.
  double log_marginal_likelihood = 0.0;
  runtime::Model model;  // the all-data fit
  // Leave-one-out (with_loo only): per output, metrics and the predictions in user units.
  std::vector<OutputMetrics> loo;
  std::vector<Eigen::VectorXd> loo_means, loo_variances;
  double loo_msll = 0.0, loo_smse = 0.0;  // averaged over outputs
};

// What cross_validate reports while it runs. fit_progress: a fit's own FitProgress (every few
// optimiser evaluations and at the end of every start, as fit_gp reports it), for the fit of
// (kernel, fold); fit_finished: that fit is done, `finished` of `total` fits are.
struct CvProgress {
  enum class Event { fit_progress, fit_finished };
  Event event = Event::fit_finished;
  std::string kernel;    // canonical spec
  int kernel_index = 0;  // into the kernels given
  int fold = -1;         // -1: the all-data fit
  int finished = 0;      // fits done so far
  int total = 0;         // fits in all: kernels x (folds + 1); with a split, this process's
  FitProgress fit;       // fit_progress only
};

struct CrossValidationOptions {
  int threads = 1;        // pool over (kernel, fold) tasks; 0 = all hardware threads (threads.hpp)
  bool with_kfold = true;
  bool with_loo = false;
  // The all-data fit of every kernel (KernelCvResult::model and log_marginal_likelihood); needed
  // by with_loo. Without it only the folds are fitted.
  bool with_all_data_fit = true;
  // Called one call at a time (under a lock), from the worker threads; keep it short. With a
  // split, for this process's fits only (`total` counts them).
  std::function<void(const CvProgress&)> progress;
  // The processes the tasks are spread over; nullptr: all of them here. Leave-one-out runs on
  // every process (it needs every all-data model, and is one factorisation per output).
  const TaskSplit* split = nullptr;
};

struct CrossValidationResult {
  std::vector<KernelCvResult> kernels;  // in the order given
  std::vector<Fold> folds;
  // Indices into kernels, best first: by mean K-fold MSLL (LOO MSLL without K-fold), lowest
  // first, ties in the given order, kernels without a finite score last.
  std::vector<int> ranking;
  int best = 0;  // ranking.front()
};

// Throws gpcomp::Error: bad_kernel_spec (before any fit), usage (no kernels, no folds, a bad
// option field, with_loo and a method other than exact: require_exact_gp), and
// whatever fit_gp or the metrics throw (the first failing task in (kernel, fold) order; with a
// split, on every process, as a gpcomp::Error of the same code and message, or a
// std::runtime_error for an error of another type).
CrossValidationResult cross_validate(const Dataset& data, const std::vector<std::string>& kernels,
                                     const FitOptions& base, const std::vector<Fold>& folds,
                                     const CrossValidationOptions& options = {});

// The ranking as gp-cv --json prints it (and gpcomp.cross_validate in Python returns it):
// {"best": spec, "fold_sizes": [...], "kernels": [best first: {"kernel", "rank", "best", "msll",
// "smse" ({"mean", "sd"} over folds), "log_marginal_likelihood", "outputs", "folds" (per fold, per
// output, metrics_to_json), "loo"? {"msll", "smse", "outputs"}}]}.
nlohmann::json cross_validation_to_json(const CrossValidationResult& result);

}  // namespace gpcomp::train
