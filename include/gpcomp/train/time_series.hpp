// Rows in time: the runs of a densely sampled log, the autocorrelation time of a residual, and
// thinning to rows that far apart.
//
// A robot logs at 0.5-1 kHz, so neighbouring rows carry nearly the same residual noise: noise
// correlated in time, which a likelihood with i.i.d. noise reads as signal. Knowing the time of
// each row lets a fit keep rows about one correlation time apart and hold out whole stretches.
//
// Runs. A run is a block of consecutive rows whose time increases. A new run starts where the run
// label changes (when there is a label column), where the time does not increase, and where a
// step is longer than gap_factor x the median step of the block it is in.
//
// Autocorrelation, pooled over runs, of residuals r in time order (m: the mean of all rows):
//   rho(k) = c(k) / c(0),  c(k) = mean over the pairs (i, i + k) inside one run of (r_i - m)(r_{i+k} - m),
// and the autocorrelation time is the first lag, in steps and in seconds (steps x the median step
// of all runs), at which rho falls below `threshold`. Functions are stateless and thread-safe;
// they throw gpcomp::Error (usage) on a non-finite time, mismatched sizes or bad arguments.
#pragma once

#include <vector>

#include <Eigen/Core>

namespace gpcomp::train {

struct TimeRun {
  Eigen::Index begin = 0, end = 0;  // rows [begin, end)
};

struct TimeRuns {
  std::vector<TimeRun> runs;  // in row order, covering every row
  double step = 0.0;          // the median step inside runs [s]; 0 when every run has one row
};

// `labels` may be empty (no run column); otherwise one value per row. gap_factor > 1; infinity
// cuts no gaps.
TimeRuns time_runs(const Eigen::Ref<const Eigen::VectorXd>& time, const Eigen::Ref<const Eigen::VectorXd>& labels,
                   double gap_factor = 2.0);

// The threshold every gpcomp report uses.
inline constexpr double kAutocorrelationThreshold = 0.1;

struct AutocorrelationTime {
  Eigen::Index steps = 0;      // the first lag with rho < threshold (max_lag + 1 if none up to max_lag)
  double seconds = 0.0;        // steps x TimeRuns::step
  bool reached = false;        // rho fell below the threshold within max_lag
  std::vector<double> rho;     // rho(0) = 1, rho(1), ..., up to the lag that reached it
};

// The autocorrelation time of `residual` (one value per row, rows as `runs` cut them). max_lag
// bounds the search (0: half the longest run). A constant residual has none: steps 1, reached.
AutocorrelationTime autocorrelation_time(const Eigen::Ref<const Eigen::VectorXd>& residual, const TimeRuns& runs,
                                         double threshold = kAutocorrelationThreshold, Eigen::Index max_lag = 0);

// Where rho crosses `threshold`, in seconds: linear between the last lag above it and the first
// below it (`a` as autocorrelation_time found it with that threshold). Unlike the first lag below
// it, this hardly depends on how far apart the rows are. a.seconds when it did not fall below.
double crossing_time(const AutocorrelationTime& a, double threshold = kAutocorrelationThreshold);

// The rows kept when rows must be at least `spacing` seconds apart inside a run: each run's
// first row, then each next row at least `spacing` after the last one kept. spacing <= 0 keeps
// every row. Row indices, increasing.
std::vector<Eigen::Index> thin_rows(const Eigen::Ref<const Eigen::VectorXd>& time, const TimeRuns& runs, double spacing);

}  // namespace gpcomp::train
