#include "gpcomp/options/setting_names.hpp"

#include <cctype>
#include <optional>
#include <span>
#include <utility>

namespace gpcomp::options {
namespace {

bool is_name_char(char c) { return std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '_'; }

using Setting = std::pair<const char*, const char*>;  // library field, setting
using Table = std::span<const Setting>;

// Replaces "<prefix><field>" by spell(its setting) for the fields in `settings`; a field runs to
// the first character that cannot be in a name ('.' of a nested field included, not a full stop),
// and one without a setting (FitOptions::rigid_body.chain) stays as it is.
std::string rename(std::string message, const std::string& prefix, Table settings,
                   const std::function<std::string(const std::string&)>& spell) {
  for (std::size_t at = message.find(prefix); at != std::string::npos; at = message.find(prefix, at)) {
    std::size_t end = at + prefix.size();
    while (end < message.size() && (is_name_char(message[end]) || message[end] == '.')) ++end;
    while (message[end - 1] == '.') --end;
    const std::string field = message.substr(at + prefix.size(), end - at - prefix.size());
    std::optional<std::string> setting;
    for (const auto& [from, to] : settings) {
      if (field == from) setting = to;
    }
    if (!setting) {
      at = end;
      continue;
    }
    const std::string shown = spell(*setting);
    message.replace(at, end - at, shown);
    at += shown.size();
  }
  return message;
}

// Replaces "<prefix><field>" by spell(field): the fields of a settings struct are its settings.
std::string rename_settings(std::string message, const std::string& prefix,
                            const std::function<std::string(const std::string&)>& spell) {
  for (std::size_t at = message.find(prefix); at != std::string::npos; at = message.find(prefix, at)) {
    std::size_t end = at + prefix.size();
    while (end < message.size() && is_name_char(message[end])) ++end;
    const std::string shown = spell(message.substr(at + prefix.size(), end - at - prefix.size()));
    message.replace(at, end - at, shown);
    at += shown.size();
  }
  return message;
}

// Each library field with a setting, and that setting's name (FitSettings, or a front end's own:
// kernel, threads, loo).
constexpr Setting kFitOptions[] = {
    {"objective", "objective"}, {"noise", "noise"}, {"method", "method"}, {"inducing", "inducing"}, {"inducing_init", "inducing_init"},
    {"subset", "subset"}, {"optimize_inducing", "optimize_inducing"}, {"block_rows", "block_rows"},
    {"optimizer.name", "optimizer"}, {"optimizer.max_iterations", "max_iters"}, {"restarts", "restarts"},
    {"seed", "seed"}, {"bounds", "bounds"}, {"priors", "prior"}, {"initial_values", "init"}, {"basis", "basis"},
    {"basis_prior", "basis_prior"}, {"basis_prior.sd", "basis_prior"}, {"kernel", "kernel"}, {"threads", "threads"},
    {"rigid_body.torque_offset", "torque_offset"},
};
constexpr Setting kCrossValidationOptions[] = {{"with_loo", "loo"}, {"threads", "threads"}};
// gp-residual's and gpcomp.residuals' settings (dynamics::ResidualLogOptions, UrdfChainOptions).
constexpr Setting kResidualLogOptions[] = {
    {"q", "q"}, {"dq", "dq"}, {"ddq", "ddq"}, {"tau", "tau"}, {"tau_scale", "tau_scale"}, {"time", "time"}, {"dt", "dt"}, {"run", "run"},
    {"lowpass_hz", "lowpass"}, {"max_gap", "max_gap"}, {"trim", "trim"}, {"features", "features"},
};
// The time-series fit's (train/series_fit.hpp), filled from SeriesSettings.
constexpr Setting kSeriesOptions[] = {{"spacing", "thin"}, {"select_blocks", "select"}, {"blocks", "select"}};
constexpr Setting kUrdfChainOptions[] = {{"base", "base"}, {"tip", "tip"}, {"gravity", "gravity"}};

}  // namespace

std::string with_setting_names(std::string message, const std::function<std::string(const std::string& setting)>& spell) {
  message = rename(std::move(message), "FitOptions::", kFitOptions, spell);
  message = rename(std::move(message), "CrossValidationOptions::", kCrossValidationOptions, spell);
  message = rename(std::move(message), "ResidualLogOptions::", kResidualLogOptions, spell);
  message = rename(std::move(message), "UrdfChainOptions::", kUrdfChainOptions, spell);
  message = rename(std::move(message), "ThinningOptions::", kSeriesOptions, spell);
  message = rename(std::move(message), "SeriesFitOptions::", kSeriesOptions, spell);
  message = rename(std::move(message), "SelectionOptions::", kSeriesOptions, spell);
  // The settings structs' fields are settings already: "FitSettings::max_iters" -> spell("max_iters").
  for (const std::string prefix : {"FitSettings::", "CvSettings::", "ChainSettings::", "ResidualSettings::", "TrackingSettings::",
                                   "SeriesSettings::", "BagSettings::"}) {
    message = rename_settings(std::move(message), prefix, spell);
  }
  return message;
}

}  // namespace gpcomp::options
