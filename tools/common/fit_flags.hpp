// The fit settings (gpcomp/options/fit_settings.hpp) as command-line flags, shared by gp-fit and
// gp-cv so that both accept the same ones: add_fit_flags binds them (defaults: whatever
// `settings` holds when it is called). Errors naming the settings reach the user as flags
// through run_command_line (flag_names.hpp).
// --seed is the shared one of conventions.hpp; the kernel, thread and output flags stay with each
// tool (what they apply to differs), spelled by conventions.hpp too.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>

#include "common/flag_names.hpp"
#include "gpcomp/options/fit_settings.hpp"
#include "gpcomp/options/series_settings.hpp"

namespace gpcomp::tools {

void add_fit_flags(CLI::App& app, options::FitSettings& settings);

// --time, --run and --thin; with with_select, --select too (gp-fit; gp-cv is the selection itself).
void add_series_flags(CLI::App& app, options::SeriesSettings& settings, bool with_select);

// SOURCE_DATE_EPOCH (reproducible builds' convention) as a model's fitted_at, so that reruns
// write identical files; "" when unset; a usage error when it is not whole seconds since 1970.
std::string fixed_fitted_at();

}  // namespace gpcomp::tools
