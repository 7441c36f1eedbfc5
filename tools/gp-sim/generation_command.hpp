// The gp-sim command that reproduces a generated data set, every option spelled out and no
// output destination: "gp-sim generate pendulum --recipe consistent --duration 5 --dt 0.01
// --noise 0 --seed 1" (and " --record-every N" when N > 1, " --raw-log --position-noise SD" for
// a raw log). gp-sim writes it as the data set's first line; the nominal model (--urdf) is the
// caller's to add. Numbers in their shortest form that reads back the same double.
#pragma once

#include <charconv>
#include <string>

#include "gpcomp/runtime/error.hpp"
#include "gpcomp/sim/dataset_generation.hpp"

namespace gpcomp::tools {

inline std::string generation_command(const sim::GenerationOptions& options) {
  std::string command = "gp-sim generate ";
  const auto number = [&](double value) {
    char buffer[32];  // any double's shortest form fits ("-2.2250738585072014e-308" is 24)
    const auto [end, error] = std::to_chars(buffer, buffer + sizeof buffer, value);
    if (error != std::errc()) throw Error(ErrorCode::io, "cannot format a number");
    command.append(buffer, end);
  };
  command.append(sim::plant_name(options.plant)).append(" --recipe ").append(sim::recipe_name(options.recipe));
  command.append(" --duration ");
  number(options.duration);
  command.append(" --dt ");
  number(options.dt);
  command.append(" --noise ");
  number(options.noise);
  command.append(" --seed ").append(std::to_string(options.seed));
  if (options.record_every != 1) command.append(" --record-every ").append(std::to_string(options.record_every));
  if (options.raw_log) {
    command.append(" --raw-log --position-noise ");
    number(options.position_noise);
  }
  return command;
}

}  // namespace gpcomp::tools
