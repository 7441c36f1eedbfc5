#include "gpcomp/train/series_fit.hpp"

#include <chrono>

#include "gpcomp/runtime/error.hpp"
#include "gpcomp/train/cross_validation.hpp"

namespace gpcomp::train {
namespace {

// Why no selection runs on these rows, or "" when one does.
std::string no_selection_because(const Dataset& rows, const FitOptions& options, const SeriesFitOptions& series) {
  if (series.select_blocks == 0) return "no selection (as asked)";
  if (rows.time.size() == 0) return "no selection: no time column";
  const std::vector<Candidate> candidates = selection_candidates(options);
  if (candidates.size() == 1) return "no selection: one candidate, the " + candidates.front().name;
  const bool sparse = options.method ? runtime::is_sparse(*options.method) : rows.rows() > options.automatic_exact_rows;
  if (sparse) return "no selection: a sparse fit (the basis alone is an exact model)";
  return "";
}

}  // namespace

SeriesFitResult fit_series(const Dataset& data, const FitOptions& options, const SeriesFitOptions& series) {
  if (series.select_blocks < 0 || series.select_blocks == 1) {
    throw Error(ErrorCode::usage, "SeriesFitOptions::select_blocks must be 0 (no selection) or at least 2");
  }
  const auto begin = std::chrono::steady_clock::now();
  const std::vector<std::optional<AutocorrelationTime>> measured = residual_autocorrelation(data, options);
  SeriesFitResult out;
  out.thinning = choose_thinning(data, options, series.thinning, measured);
  const bool thinned = static_cast<Eigen::Index>(out.thinning.kept.size()) < data.rows();
  const Dataset rows = thinned ? subset_rows(data, out.thinning.kept) : data;

  out.selection_note = no_selection_because(rows, options, series);
  if (out.selection_note.empty()) {
    SelectionOptions selection;
    selection.blocks = series.select_blocks;
    selection.guard = guard_gap(measured, options);
    selection.threads = options.threads;
    SelectedFit selected = select_by_blocks(rows, options, selection);
    out.fit = std::move(selected.fit);
    out.selection = std::move(selected.selection);
  } else {
    out.fit = fit_gp(rows_for_fit(rows, options), options);
  }

  runtime::Provenance& prov = out.fit.model.provenance;
  prov.dataset.rows = data.rows();
  if (out.thinning.spacing > 0.0) prov.thinning = {out.thinning.spacing, rows.rows()};
  if (out.selection.blocks > 0) prov.selection = {out.selection.blocks, out.selection.guard};
  for (std::size_t o = 0; o < out.fit.outputs.size(); ++o) {
    out.fit.outputs[o].residual_autocorrelation = measured[o];
    if (out.selection.blocks == 0) continue;
    const OutputSelection& s = out.selection.outputs[o];
    for (const CandidateScore& c : s.candidates) prov.outputs[o].candidates.push_back({c.name, c.kernel, c.nlpd});
    prov.outputs[o].chosen = s.candidates[s.chosen].name;
  }
  out.fit.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
  return out;
}

}  // namespace gpcomp::train
