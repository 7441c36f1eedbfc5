// The text forms of per-hyperparameter values, as a user writes them after a flag or keyword:
//   bounds  "name=lo:hi,..."     natural units, 0 < lo < hi
//   priors  "name=spec,..."      spec as gpcomp::train::parse_prior reads it ("gamma:2:1")
//   initial values "name=value,..."  or else the path of a JSON file {"name": value, ...}
// Names are GP parameter names (gp_parameter_names), which contain no ',' or '='; whether a name
// belongs to the kernel is checked by fit_gp. Every failure throws gpcomp::Error naming the
// field of FitSettings it came from ("FitSettings::bounds noise_variance: ..."). Stateless and
// thread-safe.
#pragma once

#include <map>
#include <string>
#include <string_view>

#include "gpcomp/runtime/kernel.hpp"
#include "gpcomp/train/prior.hpp"

namespace gpcomp::options {

std::map<std::string, runtime::ParameterBounds> parse_bounds(const std::string& text);
std::map<std::string, train::Prior> parse_priors(const std::string& text);

// "name=value,..." when the text holds '=', otherwise a JSON file's path (file_not_found when it
// cannot be opened).
std::map<std::string, double> parse_initial_values(const std::string& text);
// The text of such a JSON file; `source` names it in errors.
std::map<std::string, double> parse_initial_values_json(std::string_view text, const std::string& source);

}  // namespace gpcomp::options
