// A fit's report as JSON, and its warnings: what `gp-fit --json` prints and what the Python
// package's model.report holds, from one definition.
//
// fit_report_to_json gives {"kernel", "objective", "method", "method_reason", "inducing",
// "optimizer", "restarts", "seed", "seconds", "outputs": [per output: hyperparameters (natural
// values), basis posterior, LML, LOO, iterations, stop reason, bound hits, starts...],
// "warnings"}; the caller adds what only it knows (tool, data path, model path, threads).
// series_report_to_json adds a time-series fit's (series_fit.hpp) "thinning" {"spacing", "rows",
// "rows_kept", "reason"} and "selection" {"blocks", "guard", "note", "outputs": [{"output",
// "chosen", "candidates": [{"name", "kernel", "nlpd", "smse", "coverage_2sigma"}]}]}.
// fit_warnings names the fit's options by their FitOptions fields ("FitOptions::bounds"), which
// each front end rewrites into its own spelling (a flag, a keyword argument).
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "gpcomp/train/fit.hpp"
#include "gpcomp/train/series_fit.hpp"

namespace gpcomp::train {

// One line per suspicious bound hit, iteration limit or Cholesky jitter, "<output>: ...".
std::vector<std::string> fit_warnings(const FitResult& fit);

nlohmann::json fit_report_to_json(const FitResult& fit, const FitOptions& options);
nlohmann::json series_report_to_json(const SeriesFitResult& fit, const FitOptions& options);

}  // namespace gpcomp::train
