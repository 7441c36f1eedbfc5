// The fit settings (gpcomp/options/fit_settings.hpp) as command-line flags, shared by gp-fit and
// gp-cv so that both accept the same ones: add_fit_flags binds them (defaults: whatever
// `settings` holds when it is called), and with_flag_names runs a tool's work, rewriting the
// library's field names in its errors ("FitOptions::restarts must be ...",
// "FitSettings::bounds ...") into the flags a user typed ("--restarts must be ...").
// --seed is the shared one of conventions.hpp; the kernel, thread and output flags stay with each
// tool (what they apply to differs), spelled by conventions.hpp too.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>

#include "gpcomp/options/fit_settings.hpp"

namespace gpcomp::tools {

void add_fit_flags(CLI::App& app, options::FitSettings& settings);

// SOURCE_DATE_EPOCH (reproducible builds' convention) as a model's fitted_at, so that reruns
// write identical files; "" when unset; a usage error when it is not whole seconds since 1970.
std::string fixed_fitted_at();

// "FitOptions::restarts" -> "--restarts", "FitSettings::basis_share" -> "--basis-share", and the
// other fields the flags stand for.
std::string with_flag_names(std::string message);

// Runs `work`; a gpcomp::Error leaving it is rethrown with its text through with_flag_names.
int with_flag_names(const std::function<int()>& work);

}  // namespace gpcomp::tools
