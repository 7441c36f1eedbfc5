// The library's field names in a message, as the flags a user types: "FitOptions::restarts" ->
// "--restarts", "ResidualLogOptions::lowpass_hz" -> "--lowpass" (gpcomp/options/setting_names.hpp
// has the table). run_command_line passes every error through it, so only the tools know flags.
#pragma once

#include <algorithm>
#include <string>
#include <utility>

#include "gpcomp/options/setting_names.hpp"

namespace gpcomp::tools {

inline std::string with_flag_names(std::string message) {
  return options::with_setting_names(std::move(message), [](const std::string& setting) {
    std::string flag = "--" + setting;
    std::replace(flag.begin(), flag.end(), '_', '-');
    return flag;
  });
}

}  // namespace gpcomp::tools
