// Thinning a densely sampled log to rows about one noise correlation time apart.
//
// The residual a fit must explain is signal plus noise. At 0.5-1 kHz the noise of neighbouring
// rows is nearly the same, and an i.i.d. noise term reads that shared noise as signal: more rows
// then make the fit worse. Keeping rows at least the noise's autocorrelation time apart within
// each run (thin_rows, time_series.hpp) leaves rows whose noise is nearly independent.
//
// The measure (residual_autocorrelation): for each output, the autocorrelation time
// (time_series.hpp, threshold 0.1) of the residual the explicit basis alone leaves, fitted by
// rank-revealing least squares over every row, y - H (H^T H)^+ H^T y (with an rbd basis whose
// v_c is learned, at the v_c that minimises its sum of squares); without a basis, of
// y - mean(y). With a basis that residual is mostly noise. Without one it is the signal itself,
// whose autocorrelation says how smooth the signal is along the trajectory, not how correlated
// the noise is: automatic thinning then keeps every row and says so.
//
// Automatic spacing: the shortest over the outputs of the time where the residual's
// autocorrelation crosses the threshold (crossing_time, time_series.hpp: interpolated between
// lags, so that denser rows give the same spacing). One model shares its training rows across
// outputs. The shortest, not the longest: on a real arm's log (the Baxter log) the residual the
// basis leaves on some joints is mostly slow unmodelled signal, correlated over seconds, and
// rows that far apart would leave the basis too few rows to fit; an output whose kernel still
// overfits its correlated noise is caught by the selection on guarded blocks
// (model_selection.hpp), which keeps the basis alone there. Stateless and thread-safe.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "gpcomp/train/dataset.hpp"
#include "gpcomp/train/fit.hpp"
#include "gpcomp/train/time_series.hpp"

namespace gpcomp::train {

struct ThinningOptions {
  enum class Mode { automatic, none, spacing };
  Mode mode = Mode::automatic;
  double spacing = 0.0;  // seconds, Mode::spacing only (> 0)
};

struct Thinning {
  double spacing = 0.0;         // seconds between kept rows; 0: every row kept
  Eigen::Index rows = 0;        // before
  std::vector<Eigen::Index> kept;  // row indices kept, increasing (every row when not thinned)
  std::string reason;           // how the spacing was chosen, or why every row was kept
};

// One entry per output; nullopt for all of them when the data have no time.
std::vector<std::optional<AutocorrelationTime>> residual_autocorrelation(const Dataset& data, const FitOptions& options);

// The guard gap between held-out and training rows: the longest autocorrelation time that reached
// the threshold; 0 without a basis (the measure is then the signal's own) or without times.
double guard_gap(const std::vector<std::optional<AutocorrelationTime>>& measured, const FitOptions& options);

// The rows to keep. `measured` is residual_autocorrelation's answer (used by Mode::automatic).
// Throws gpcomp::Error(usage): Mode::spacing without a time column or with a spacing that is not
// positive and finite ("ThinningOptions::spacing must be ...").
Thinning choose_thinning(const Dataset& data, const FitOptions& options, const ThinningOptions& thinning,
                         const std::vector<std::optional<AutocorrelationTime>>& measured);

}  // namespace gpcomp::train
