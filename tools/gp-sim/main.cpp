// gp-sim: simulated robot data for gpcomp.
//
//   gp-sim generate pendulum|planar2 [--recipe consistent|notes] [--duration S] [--dt S]
//                   [--noise SD] [--seed N] [--out FILE]
//
// writes a residual-dynamics CSV (see gpcomp/sim/dataset_generation.hpp) to FILE, atomically, or to
// standard output. The file's first line, "# gp-sim generate ...", is the command that reproduces it
// with every option spelled out. Each subcommand has an add_*_command function that declares its
// options and a run_* function that carries it out, so that more subcommands slot in beside it.
#include <cmath>
#include <cstdint>
#include <iostream>
#include <string>
#include <string_view>

#include <CLI/CLI.hpp>

#include "gpcomp/runtime/atomic_file.hpp"
#include "gpcomp/runtime/error.hpp"
#include "gpcomp/sim/dataset_generation.hpp"

namespace {

using gpcomp::Error;
using gpcomp::ErrorCode;
namespace sim = gpcomp::sim;

// ---------------------------------------------------------------- generate

// A finite number > 0 (or >= 0), with a plain message; CLI11's own range checks print DBL_MAX.
CLI::Validator number_at_least_zero(bool allow_zero) {
  return CLI::Validator(
      [allow_zero](std::string& text) -> std::string {
        double value = 0.0;
        if (!CLI::detail::lexical_cast(text, value) || !std::isfinite(value) || value < 0.0 || (!allow_zero && value == 0.0)) {
          return "'" + text + "' is not a " + (allow_zero ? "non-negative" : "positive") + " number";
        }
        return {};
      },
      allow_zero ? "NONNEGATIVE" : "POSITIVE");
}

CLI::Validator non_negative_integer() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        if (text.empty() || text.find_first_not_of("0123456789") != std::string::npos) {
          return "'" + text + "' is not a non-negative integer";
        }
        return {};
      },
      "");
}

struct GenerateArguments {
  std::string plant;
  std::string recipe = "consistent";
  double duration = 0.0;
  double dt = 0.0;
  double noise = 0.0;
  std::uint64_t seed = 1;
  std::string out;
  // Set when given, so that the plant's defaults fill in the rest.
  CLI::Option* duration_option = nullptr;
  CLI::Option* dt_option = nullptr;
};

CLI::App* add_generate_command(CLI::App& app, GenerateArguments& args) {
  CLI::App* command =
      app.add_subcommand("generate", "Simulate a computed-torque controller and write a residual data set");
  command->add_option("plant", args.plant, "pendulum (1 DOF) or planar2 (2-link arm)")
      ->required()
      ->check(CLI::IsMember({"pendulum", "planar2"}));
  command->add_option("--recipe", args.recipe, "Labelling recipe: consistent (default) or notes")
      ->check(CLI::IsMember({"consistent", "notes"}));
  args.duration_option = command->add_option("--duration", args.duration, "Simulated time [s] (pendulum 5, planar2 10)")
                             ->check(number_at_least_zero(false));
  args.dt_option = command->add_option("--dt", args.dt, "Time step [s] (pendulum 0.01, planar2 0.005)")
                       ->check(number_at_least_zero(false));
  command->add_option("--noise", args.noise, "Standard deviation of Gaussian noise on the residuals [N m] (0)")
      ->check(number_at_least_zero(true));
  command->add_option("--seed", args.seed, "Seed of the noise generator (1)")->check(non_negative_integer());
  command->add_option("--out", args.out, "Output CSV file (default: standard output)");
  return command;
}

int run_generate(const GenerateArguments& args) {
  const sim::SimulatedPlant plant =
      args.plant == "planar2" ? sim::SimulatedPlant::planar2 : sim::SimulatedPlant::pendulum;
  sim::GenerationOptions options = sim::default_generation_options(plant);
  options.recipe = args.recipe == "notes" ? sim::LabelRecipe::notes : sim::LabelRecipe::consistent;
  if (args.duration_option->count() > 0) options.duration = args.duration;
  if (args.dt_option->count() > 0) options.dt = args.dt;
  options.noise = args.noise;
  options.seed = args.seed;

  const std::string csv = sim::generate_csv(options);
  if (args.out.empty()) {
    std::cout << csv << std::flush;
    if (!std::cout) throw Error(ErrorCode::io, "cannot write to standard output");
  } else {
    gpcomp::write_file_atomically(args.out, csv);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"gp-sim: simulated robot data for gpcomp"};
  app.require_subcommand(1);
  app.failure_message([](const CLI::App*, const CLI::Error& e) {
    return std::string("gp-sim: error: ") + e.what() + "\nRun with --help for more information.\n";
  });
  GenerateArguments generate_arguments;
  const CLI::App* generate = add_generate_command(app, generate_arguments);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help exits 0; every other command-line error has the usage code of the other tools.
    const int code = app.exit(e);
    return code == 0 ? 0 : static_cast<int>(ErrorCode::usage);
  }

  try {
    if (generate->parsed()) return run_generate(generate_arguments);
  } catch (const Error& e) {
    std::cerr << "gp-sim: error: " << e.what() << '\n';
    return e.exit_code();
  }
  return 0;
}
