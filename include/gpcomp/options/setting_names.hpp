// The library's messages name the field they are about: "FitOptions::restarts must be at least
// 0", "FitSettings::bounds noise_variance: need 0 < lo < hi". A front end shows them in its own
// spelling: with_setting_names replaces every FitOptions, CrossValidationOptions,
// dynamics::ResidualLogOptions and UrdfChainOptions field by the setting that fills it
// (FitOptions::optimizer.max_iterations -> max_iters, FitOptions::priors -> prior,
// CrossValidationOptions::with_loo -> loo, ResidualLogOptions::lowpass_hz -> lowpass), and a
// settings struct's field (FitSettings, CvSettings, ChainSettings, ResidualSettings,
// TrackingSettings, SeriesSettings) by itself, and the time-series options' fields
// (ThinningOptions, SelectionOptions, SeriesFitOptions) by the SeriesSettings that fill them;
// then writes each setting as `spell` returns it: "--max-iters" for a command line, "max_iters"
// for a Python keyword. Stateless and thread-safe.
#pragma once

#include <functional>
#include <string>

namespace gpcomp::options {

std::string with_setting_names(std::string message, const std::function<std::string(const std::string& setting)>& spell);

}  // namespace gpcomp::options
