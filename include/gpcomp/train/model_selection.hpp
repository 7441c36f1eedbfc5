// Choosing each output's model by its held-out log predictive density on contiguous time blocks.
//
// Candidates (selection_candidates): with an explicit basis, the basis alone (kernel "none") and
// the basis + the kernel, both with white noise, and with FitOptions::noise ornstein_uhlenbeck
// also the basis + the kernel with noise correlated in time (correlated_noise.hpp), which is
// then kept only where its blocks score best; without a basis, the kernel alone (one candidate,
// with the options' noise: nothing to choose). Each
// candidate is cross-validated (cross_validation.hpp) on K contiguous blocks of rows, each block
// held out in turn, its training rows losing those within `guard` seconds of it in the same run
// (guard_folds), so that noise correlated over the guard does not tie the held-out rows to the
// training rows. An output's score is the mean over blocks of its held-out NLPD
//   NLPD = mean over held-out rows of 1/2 log(2 pi s^2) + (y - m)^2 / (2 s^2)
// (metrics.hpp), and per output the lowest score wins; ties go to the simpler candidate (the
// basis alone). The winners are then refitted on every row, each candidate once (with the rbd
// basis shared across outputs, jointly over every output as that candidate), and put together
// into one Model: every output keeps its own kernel. Stateless and thread-safe.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "gpcomp/train/dataset.hpp"
#include "gpcomp/train/fit.hpp"

namespace gpcomp::train {

struct SelectionOptions {
  int blocks = 5;       // K >= 2
  double guard = 0.0;   // seconds; 0: no guard gap
  int threads = 1;      // the cross-validation's pool (threads.hpp)
};

struct CandidateScore {
  std::string name;    // "basis alone", "basis + kernel", "basis + kernel + correlated noise", "kernel alone"
  std::string kernel;  // canonical spec
  double nlpd = 0.0;   // mean over blocks of the held-out NLPD (user units)
  double smse = 0.0;   // mean over blocks of the held-out SMSE
  double coverage_2sigma = 0.0;  // mean over blocks
};

struct OutputSelection {
  std::string output;
  std::vector<CandidateScore> candidates;  // in selection_candidates' order
  std::size_t chosen = 0;                  // into candidates
};

struct ModelSelection {
  int blocks = 0;      // 0: no selection was run
  double guard = 0.0;  // seconds
  std::vector<OutputSelection> outputs;
};

// The candidates' names, kernel specs and noise models, simplest first.
struct Candidate {
  std::string name;
  std::string kernel;
  FitOptions::Noise noise = FitOptions::Noise::white;
};
std::vector<Candidate> selection_candidates(const FitOptions& options);

struct SelectedFit {
  FitResult fit;  // the winners' all-data fits, put together
  ModelSelection selection;
};

// Throws gpcomp::Error(usage): fewer than two blocks, a negative guard, more blocks than rows, a
// sparse method (fitc, vfe: the basis alone is an exact model); and whatever fit_gp throws.
SelectedFit select_by_blocks(const Dataset& data, const FitOptions& options, const SelectionOptions& selection);

}  // namespace gpcomp::train
