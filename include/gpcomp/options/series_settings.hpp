// How a log's rows lie in time, the way a user writes it: the time and run columns, the thinning
// and the model selection (train/series_fit.hpp). gp-fit and the Python fit take all four, gp-cv
// the first three. Plain struct; the functions are stateless and thread-safe and throw
// gpcomp::Error(usage) naming the field ("SeriesSettings::thin must be ...").
#pragma once

#include <string>
#include <vector>

#include "gpcomp/train/dataset.hpp"
#include "gpcomp/train/series_fit.hpp"

namespace gpcomp::options {

struct SeriesSettings {
  std::string time = "auto";          // a column [s]; auto: t when the file has one; none: no time
  std::string run;                    // a column labelling the runs; empty: none
  std::string thin = "auto";          // auto, none, or a spacing in seconds
  std::string select = "blocked:5";   // blocked:K (K >= 2 held-out time blocks) or none
};

// The time and run columns of a file with this header row.
train::TimeColumns time_columns(const SeriesSettings& settings, const std::vector<std::string>& header);

// "auto" / "none" / "0.04".
train::ThinningOptions thinning_options(const SeriesSettings& settings);

// thinning_options, and select: "blocked:K" -> K, "none" -> 0.
train::SeriesFitOptions to_series_fit_options(const SeriesSettings& settings);

}  // namespace gpcomp::options
