// The gp-sim command that reproduces a generated data set, every option spelled out and no
// output destination: "gp-sim generate pendulum --recipe consistent --duration 5 --dt 0.01
// --noise 0 --seed 1" (and " --record-every N" when N > 1, " --raw-log --position-noise SD" for
// a raw log). gp-sim writes it as the data set's first line; the nominal model (--urdf) is the
// caller's to add. Numbers in their shortest form that reads back the same double.
#pragma once

#include <string>

#include "gpcomp/sim/dataset_generation.hpp"
#include "gpcomp/table/csv.hpp"

namespace gpcomp::tools {

inline std::string generation_command(const sim::GenerationOptions& options) {
  std::string command = "gp-sim generate ";
  const auto number = [&](double value) { table::append_number(command, value); };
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
