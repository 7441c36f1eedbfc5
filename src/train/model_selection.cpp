#include "gpcomp/train/model_selection.hpp"

#include <cmath>
#include <limits>
#include <utility>

#include "gpcomp/runtime/error.hpp"
#include "gpcomp/train/cross_validation.hpp"
#include "gpcomp/train/time_series.hpp"

namespace gpcomp::train {
using runtime::BasisFamily;
using runtime::Kernel;

namespace {

// NaN scores (a block the candidate could not predict) lose to any number.
double comparable(double score) { return std::isnan(score) ? std::numeric_limits<double>::infinity() : score; }

std::vector<Fold> guarded_blocks(const Dataset& data, const SelectionOptions& selection) {
  std::vector<Fold> folds = make_folds(data.rows(), selection.blocks, FoldScheme::blocked);
  if (selection.guard > 0.0 && data.time.size() > 0) {
    folds = guard_folds(std::move(folds), data.time, time_runs(data.time, data.run_labels), selection.guard);
  }
  for (std::size_t f = 0; f < folds.size(); ++f) {
    if (folds[f].train.empty()) {
      throw Error(ErrorCode::too_few_rows, "block " + std::to_string(f + 1) + " of " + std::to_string(folds.size()) +
                                               " leaves no training rows outside its guard gap: use fewer blocks "
                                               "(SelectionOptions::blocks) or a shorter guard");
    }
  }
  return folds;
}

}  // namespace

std::vector<Candidate> selection_candidates(const FitOptions& options) {
  using Noise = FitOptions::Noise;
  if (options.basis == BasisFamily::none) return {{"kernel alone", options.kernel, options.noise}};
  // The kernel spec's own parser decides whether it is "none" (any input count will do for that).
  if (Kernel::parse(options.kernel, 1).is_zero()) return {{"basis alone", "none", options.noise}};
  std::vector<Candidate> candidates = {{"basis alone", "none", Noise::white}, {"basis + kernel", options.kernel, Noise::white}};
  if (options.noise == Noise::ornstein_uhlenbeck) {
    candidates.push_back({"basis + kernel + correlated noise", options.kernel, Noise::ornstein_uhlenbeck});
  }
  return candidates;
}

SelectedFit select_by_blocks(const Dataset& data, const FitOptions& options, const SelectionOptions& selection) {
  if (selection.blocks < 2) throw Error(ErrorCode::usage, "SelectionOptions::blocks must be at least 2");
  if (!(selection.guard >= 0.0 && std::isfinite(selection.guard))) {
    throw Error(ErrorCode::usage, "SelectionOptions::guard must be at least 0 and finite (seconds)");
  }
  if (selection.blocks > data.rows()) {
    throw Error(ErrorCode::usage, "SelectionOptions::blocks " + std::to_string(selection.blocks) + " is more than the " +
                                      std::to_string(data.rows()) + " rows");
  }
  if (options.method && runtime::is_sparse(*options.method)) {
    throw Error(ErrorCode::usage, "a selection by blocks compares the basis alone, an exact model, with the kernel: "
                                  "use FitOptions::method exact or sod");
  }
  const std::vector<Candidate> candidates = selection_candidates(options);
  CrossValidationOptions cv_options;
  cv_options.threads = selection.threads;
  cv_options.with_all_data_fit = false;
  const std::vector<Fold> folds = guarded_blocks(data, selection);
  // One cross-validation per noise model, over its candidates' kernels; results in candidate order.
  std::vector<KernelCvResult> scored(candidates.size());
  for (const FitOptions::Noise noise : {FitOptions::Noise::white, FitOptions::Noise::ornstein_uhlenbeck}) {
    std::vector<std::string> kernels;
    std::vector<std::size_t> which;
    for (std::size_t c = 0; c < candidates.size(); ++c) {
      if (candidates[c].noise != noise) continue;
      kernels.push_back(candidates[c].kernel);
      which.push_back(c);
    }
    if (kernels.empty()) continue;
    FitOptions base = with_noise(options, noise);
    base.progress = nullptr;
    CrossValidationResult cv = cross_validate(rows_for_fit(data, base), kernels, base, folds, cv_options);
    for (std::size_t k = 0; k < which.size(); ++k) scored[which[k]] = std::move(cv.kernels[k]);
  }

  SelectedFit out;
  out.selection.blocks = selection.blocks;
  out.selection.guard = selection.guard;
  std::vector<bool> used(candidates.size(), false);
  for (Eigen::Index o = 0; o < data.output_dim(); ++o) {
    OutputSelection s;
    s.output = data.output_names[static_cast<std::size_t>(o)];
    for (std::size_t c = 0; c < candidates.size(); ++c) {
      const KernelCvResult& k = scored[c];
      CandidateScore score{candidates[c].name, k.kernel, k.outputs[static_cast<std::size_t>(o)].nlpd.mean,
                           k.outputs[static_cast<std::size_t>(o)].smse.mean, 0.0};
      for (const auto& fold : k.folds) score.coverage_2sigma += fold[static_cast<std::size_t>(o)].coverage_2sigma;
      score.coverage_2sigma /= static_cast<double>(k.folds.size());
      if (comparable(score.nlpd) < comparable(s.candidates.empty() ? score.nlpd : s.candidates[s.chosen].nlpd)) {
        s.chosen = c;
      }
      s.candidates.push_back(std::move(score));
    }
    used[s.chosen] = true;
    out.selection.outputs.push_back(std::move(s));
  }

  // Each chosen candidate's all-data fit, then every output from its winner's.
  std::vector<FitResult> fits(candidates.size());
  double seconds = 0.0;
  for (std::size_t c = 0; c < candidates.size(); ++c) {
    if (!used[c]) continue;
    FitOptions candidate = with_noise(options, candidates[c].noise);
    candidate.kernel = candidates[c].kernel;
    fits[c] = fit_gp(rows_for_fit(data, candidate), candidate);
    seconds += fits[c].seconds;
  }
  const std::size_t first = out.selection.outputs.front().chosen;
  out.fit = fits[first];
  for (std::size_t o = 0; o < out.selection.outputs.size(); ++o) {
    const std::size_t c = out.selection.outputs[o].chosen;
    out.fit.model.outputs[o] = fits[c].model.outputs[o];
    out.fit.model.provenance.outputs[o] = fits[c].model.provenance.outputs[o];
    out.fit.outputs[o] = fits[c].outputs[o];
  }
  out.fit.seconds = seconds;
  return out;
}

}  // namespace gpcomp::train
