// Thread counts. Every `threads` option in gpcomp (FitOptions, CrossValidationOptions,
// ExactGpOptions, SparseGpOptions, KernelMatrixWorkspace) means: this many threads, and 0 = all
// hardware threads. Negative counts are rejected where options are validated (fit_gp,
// cross_validate). Results never depend on the count.
#pragma once

#include <thread>

namespace gpcomp::train {

// The number of threads `requested` stands for: itself if positive, else all hardware threads
// (at least 1).
inline int resolve_threads(int requested) {
  if (requested > 0) return requested;
  const unsigned hw = std::thread::hardware_concurrency();
  return hw == 0 ? 1 : static_cast<int>(hw);
}

}  // namespace gpcomp::train
