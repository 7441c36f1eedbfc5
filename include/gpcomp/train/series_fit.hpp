// Fitting a log sampled in time: thin it, choose each output's model on held-out time blocks,
// refit the choice on the rows kept.
//
//   1. residual_autocorrelation over every row (thinning.hpp): the noise's correlation time;
//   2. choose_thinning: keep rows that far apart within each run (SeriesFitOptions::thinning);
//   3. with a time column, an explicit basis, a kernel and an exact or sod fit: select_by_blocks
//      (model_selection.hpp) on the rows kept, with the longest autocorrelation time as the guard
//      gap; otherwise fit_gp as asked, and the result says why nothing was chosen.
// The model's provenance records the rows before and after thinning, the spacing, the blocks and
// every candidate's score; each output's report carries the autocorrelation time of step 1.
// Without a time column, this is fit_gp. Stateless and thread-safe, as fit_gp is.
#pragma once

#include <string>

#include "gpcomp/train/dataset.hpp"
#include "gpcomp/train/fit.hpp"
#include "gpcomp/train/model_selection.hpp"
#include "gpcomp/train/thinning.hpp"

namespace gpcomp::train {

struct SeriesFitOptions {
  ThinningOptions thinning;
  int select_blocks = 5;  // K held-out blocks; 0: no selection (the basis + the kernel, as given)
};

struct SeriesFitResult {
  FitResult fit;  // seconds: the whole of it, measuring, scoring and refitting
  Thinning thinning;
  ModelSelection selection;   // blocks = 0: none ran
  std::string selection_note;  // why none ran, when none did
};

// Throws what choose_thinning, select_by_blocks and fit_gp throw.
SeriesFitResult fit_series(const Dataset& data, const FitOptions& options, const SeriesFitOptions& series);

}  // namespace gpcomp::train
