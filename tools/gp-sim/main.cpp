// gp-sim: simulated robot data for gpcomp.
//
//   gp-sim generate pendulum|planar2 [--recipe consistent|notes] [--duration S] [--dt S]
//                   [--noise SD] [--seed N] [--record-every N] [--raw-log [--position-noise SD]]
//                   [--urdf NOMINAL.urdf] [--out FILE]
//   gp-sim chain [--links 7 | --urdf ROBOT.urdf] [--rows 44484] [--rate 100] [--noise 0.01] [--seed 1] [--out FILE]
//                [--urdf-out NOMINAL.urdf]
//   gp-sim track pendulum|planar2 [--model FILE] [--urdf NOMINAL.urdf] [--query auto|commanded|desired]
//                [--policy full|confidence] [--amplitude A] [--duration S] [--dt S] [--json] [--trace FILE]
//
// --urdf replaces the controller's analytic nominal model with a URDF chain (gpcomp_dynamics: KDL,
// root link to the only leaf, gravity (0, 0, -9.81)); the simulated plant stays analytic.
//
// writes a residual-dynamics CSV (see gpcomp/sim/dataset_generation.hpp) to FILE, atomically, or to
// standard output. The file's first line, "# gp-sim generate ...", is the command that reproduces it
// with every option spelled out. Each subcommand has an add_*_command function that declares its
// options and a run_* function that carries it out, so that more subcommands slot in beside it.
#include <cmath>
#include <cstdint>
#include <fstream>
#include <iostream>
#include <iterator>
#include <string>
#include <string_view>
#include <algorithm>
#include <iomanip>
#include <memory>
#include <sstream>
#include <vector>

#include <nlohmann/json.hpp>

#include <CLI/CLI.hpp>

#include "gpcomp/dynamics/nominal_model.hpp"
#include "gpcomp/runtime/atomic_file.hpp"
#include "gpcomp/runtime/error.hpp"
#include "gpcomp/runtime/model_io.hpp"
#include "gpcomp/runtime/predictor.hpp"
#include "gpcomp/sim/closed_loop.hpp"
#include "gpcomp/sim/dataset_generation.hpp"

#include "chain_dataset.hpp"
#include "common/cli_main.hpp"

namespace {

using gpcomp::Error;
using gpcomp::ErrorCode;
namespace sim = gpcomp::sim;

// The URDF chain as the simulator's nominal inverse dynamics; checks the joint count.
sim::InverseDynamics urdf_nominal(const std::string& path, int joints, const std::string& plant) {
  std::shared_ptr<const gpcomp::dynamics::UrdfChainModel> model = gpcomp::dynamics::UrdfChainModel::from_file(path);
  if (model->dof() != joints) {
    throw Error(ErrorCode::bad_model, path + ": the " + plant + " needs a chain of " + std::to_string(joints) +
                                          " joints, this one has " + std::to_string(model->dof()));
  }
  return [model](const Eigen::VectorXd& q, const Eigen::VectorXd& dq, const Eigen::VectorXd& ddq) {
    return model->inverse_dynamics(q, dq, ddq);
  };
}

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
  int record_every = 1;
  CLI::Option* record_every_option = nullptr;
  bool raw_log = false;
  double position_noise = 0.0;
  std::string urdf;
};

CLI::App* add_generate_command(CLI::App& app, GenerateArguments& args) {
  CLI::App* command =
      app.add_subcommand("generate", "Simulate a computed-torque controller and write a residual data set");
  command->add_option("plant", args.plant, "pendulum (1 DOF) or planar2 (2-link arm)")
      ->required()
      ->check(CLI::IsMember({"pendulum", "planar2"}));
  command->add_option("--recipe", args.recipe, "Labelling recipe: consistent (default) or notes")
      ->check(CLI::IsMember({"consistent", "notes"}));
  args.duration_option = command->add_option("--duration", args.duration, "Simulated time [s] (pendulum 5, planar2 40)")
                             ->check(number_at_least_zero(false));
  args.dt_option = command->add_option("--dt", args.dt, "Time step [s] (pendulum 0.01, planar2 0.005)")
                       ->check(number_at_least_zero(false));
  command->add_option("--noise", args.noise, "Standard deviation of Gaussian noise on the residuals [N m] (0)")
      ->check(number_at_least_zero(true));
  command->add_option("--seed", args.seed, "Seed of the noise generator (1)")->check(non_negative_integer());
  args.record_every_option =
      command->add_option("--record-every", args.record_every, "planar2: keep one control step in N as a row (4)")
          ->check(CLI::PositiveNumber);
  command->add_flag("--raw-log", args.raw_log,
                    "Write a raw robot log instead: t, q*, tau* only (--noise is then torque-sensor noise)");
  command->add_option("--position-noise", args.position_noise, "With --raw-log: encoder noise on q* [rad] (0)")
      ->check(number_at_least_zero(true));
  command->add_option("--urdf", args.urdf, "Nominal model of the controller from this URDF (default: the analytic one)");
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
  if (args.record_every_option->count() > 0) options.record_every = args.record_every;
  options.noise = args.noise;
  options.seed = args.seed;
  options.raw_log = args.raw_log;
  options.position_noise = args.position_noise;
  std::string command = sim::generation_command(options);
  if (!args.urdf.empty()) {
    options.nominal = urdf_nominal(args.urdf, plant == sim::SimulatedPlant::planar2 ? 2 : 1, args.plant);
    command.append(" --urdf ").append(args.urdf);
  }

  const std::string csv = sim::format_csv(sim::generate_dataset(options), command);
  if (args.out.empty()) {
    std::cout << csv << std::flush;
    if (!std::cout) throw Error(ErrorCode::io, "cannot write to standard output");
  } else {
    gpcomp::write_file_atomically(args.out, csv);
  }
  return 0;
}

// ---------------------------------------------------------------- track

struct TrackArguments {
  std::string plant;
  std::string model;
  std::string query = "auto";
  std::string policy = "full";
  double amplitude = 0.0;
  double duration = 0.0;
  double dt = 0.0;
  bool json = false;
  std::string trace;
  std::string urdf;
  CLI::Option* amplitude_option = nullptr;
  CLI::Option* duration_option = nullptr;
  CLI::Option* dt_option = nullptr;
};

CLI::App* add_track_command(CLI::App& app, TrackArguments& args) {
  CLI::App* command = app.add_subcommand(
      "track", "Simulate computed-torque tracking: nominal model, nominal + GP residual, and the true model");
  command->add_option("plant", args.plant, "pendulum (1 DOF) or planar2 (2-link arm)")
      ->required()
      ->check(CLI::IsMember({"pendulum", "planar2"}));
  command->add_option("--model", args.model, "gpcomp model file of the residual (without it: nominal and true only)");
  command->add_option("--urdf", args.urdf, "Nominal model of the controller from this URDF (default: the analytic one)");
  command->add_option("--query", args.query,
                      "Acceleration the GP is asked at: commanded (v, for consistent labels), desired (ddq_d, for "
                      "notes labels), or auto (desired if the model's input is named ddq_des*) (auto)")
      ->check(CLI::IsMember({"auto", "commanded", "desired"}));
  command->add_option("--policy", args.policy, "Compensation: full (add the mean) or confidence (weight it by 1 - var/prior) (full)")
      ->check(CLI::IsMember({"full", "confidence"}));
  args.amplitude_option = command->add_option("--amplitude", args.amplitude,
                                              "Reference amplitude (pendulum: rad, 0.3; planar2: scale of the sines, 1)")
                              ->check(number_at_least_zero(false));
  args.duration_option = command->add_option("--duration", args.duration, "Simulated time [s] (pendulum 3, planar2 10)")
                             ->check(number_at_least_zero(false));
  args.dt_option = command->add_option("--dt", args.dt, "Control period [s] (0.002)")->check(number_at_least_zero(false));
  command->add_flag("--json", args.json, "Print one JSON object instead of the table");
  command->add_option("--trace", args.trace, "Write a CSV trace of every run (one block of columns per controller)");
  return command;
}

double percentile(std::vector<double> values, double p) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  return values[static_cast<std::size_t>(p * static_cast<double>(values.size() - 1) + 0.5)];
}

// The runtime predictor as the closed loop's residual model.
sim::ResidualModel residual_model(std::shared_ptr<const gpcomp::Model> model, bool want_prior) {
  auto predictor = std::make_shared<gpcomp::Predictor>(model, gpcomp::VarianceKind::latent);
  const bool variance = model->has_variance();
  return [predictor, model, want_prior, variance](const Eigen::VectorXd& x, Eigen::VectorXd& mean,
                                                   Eigen::VectorXd& var, Eigen::VectorXd& prior) {
    if (predictor->predict(x.data(), mean.data(), variance ? var.data() : nullptr) != gpcomp::PredictStatus::ok) {
      return false;
    }
    if (!variance) var.setZero();
    prior.setOnes();
    if (want_prior) {
      // k(z, z) in user units, for the confidence weight.
      const Eigen::VectorXd z = (x - model->input_standardization.mean).cwiseQuotient(model->input_standardization.scale);
      for (Eigen::Index o = 0; o < mean.size(); ++o) {
        const gpcomp::OutputModel& out = model->outputs[static_cast<std::size_t>(o)];
        prior[o] = out.target_scale * out.target_scale * out.kernel.evaluate(out.log_parameters.data(), z.data(), z.data());
      }
    }
    return true;
  };
}

int run_track(const TrackArguments& args) {
  const bool pendulum = args.plant == "pendulum";
  const double amplitude = args.amplitude_option->count() > 0 ? args.amplitude : (pendulum ? 0.3 : 1.0);
  sim::TrackingOptions options = pendulum ? sim::pendulum_tracking(amplitude) : sim::planar2_tracking(amplitude);
  if (args.duration_option->count() > 0) options.duration = args.duration;
  if (args.dt_option->count() > 0) options.dt = args.dt;
  options.policy = args.policy == "confidence" ? sim::CompensationPolicy::confidence : sim::CompensationPolicy::full;
  const int joints = pendulum ? 1 : 2;
  if (!args.urdf.empty()) options.nominal = urdf_nominal(args.urdf, joints, args.plant);

  std::vector<sim::TrackingRun> runs;
  runs.push_back(sim::simulate_tracking(options, sim::Controller::nominal));
  std::string query = "none";
  if (!args.model.empty()) {
    const std::shared_ptr<const gpcomp::Model> model = gpcomp::load_model(args.model);
    if (model->input_dim() != 3 * joints || model->output_dim() != joints) {
      throw Error(ErrorCode::bad_model, args.model + ": a " + args.plant + " residual model needs " +
                                            std::to_string(3 * joints) + " inputs and " + std::to_string(joints) +
                                            " outputs, this one has " + std::to_string(model->input_dim()) + " and " +
                                            std::to_string(model->output_dim()));
    }
    if (options.policy == sim::CompensationPolicy::confidence && !model->has_variance()) {
      throw Error(ErrorCode::bad_model, args.model + ": --policy confidence needs variances (fitted without --no-variance)");
    }
    const std::string& acceleration_name = model->input_names[static_cast<std::size_t>(2 * joints)];
    const bool desired = args.query == "desired" || (args.query == "auto" && acceleration_name.rfind("ddq_des", 0) == 0);
    options.query = desired ? sim::ResidualQuery::desired : sim::ResidualQuery::commanded;
    query = desired ? "desired" : "commanded";
    runs.push_back(sim::simulate_tracking(options, sim::Controller::gp,
                                          residual_model(model, options.policy == sim::CompensationPolicy::confidence)));
  }
  runs.push_back(sim::simulate_tracking(options, sim::Controller::true_model));

  const sim::TrackingRun& nominal = runs.front();
  const sim::TrackingRun& floor = runs.back();
  const sim::TrackingRun* gp = runs.size() == 3 ? &runs[1] : nullptr;

  if (!args.trace.empty()) {
    std::ostringstream csv;
    csv << std::setprecision(10);
    for (std::size_t r = 0; r < runs.size(); ++r) {
      for (std::size_t c = 0; c < runs[r].trace_columns.size(); ++c) {
        if (r > 0 && c == 0) continue;  // one time column
        csv << (r == 0 && c == 0 ? "" : ",") << (c == 0 ? "" : std::string(sim::controller_name(runs[r].controller)) + ".")
            << runs[r].trace_columns[c];
      }
    }
    csv << '\n';
    for (Eigen::Index k = 0; k < nominal.trace.rows(); ++k) {
      for (std::size_t r = 0; r < runs.size(); ++r) {
        for (Eigen::Index c = (r == 0 ? 0 : 1); c < runs[r].trace.cols(); ++c) csv << (r == 0 && c == 0 ? "" : ",") << runs[r].trace(k, c);
      }
      csv << '\n';
    }
    gpcomp::write_file_atomically(args.trace, csv.str());
  }

  nlohmann::json report;
  report["plant"] = args.plant;
  report["reference_amplitude"] = amplitude;
  report["duration"] = options.duration;
  report["dt"] = options.dt;
  report["kp"] = options.gains.kp;
  report["kd"] = options.gains.kd;
  report["steady_after"] = options.steady_after;
  report["model"] = args.model;
  report["nominal_model"] = args.urdf.empty() ? std::string("analytic") : args.urdf;
  report["query"] = query;
  report["policy"] = sim::policy_name(options.policy);
  nlohmann::json controllers = nlohmann::json::object();
  for (const sim::TrackingRun& run : runs) {
    nlohmann::json per_joint = nlohmann::json::array();
    for (const sim::JointErrors& e : run.joints) {
      per_joint.push_back({{"rms", e.rms}, {"max", e.max}, {"final", e.final}, {"steady_rms", e.steady_rms}});
    }
    controllers[sim::controller_name(run.controller)] = {{"joints", per_joint}};
  }
  report["controllers"] = controllers;
  if (gp != nullptr) {
    nlohmann::json gap = nlohmann::json::array();
    for (int j = 0; j < joints; ++j) {
      gap.push_back(sim::steady_gap_closed(nominal.joints[static_cast<std::size_t>(j)], gp->joints[static_cast<std::size_t>(j)],
                                           floor.joints[static_cast<std::size_t>(j)]));
    }
    report["steady_gap_closed"] = gap;
    report["predictor_seconds"] = {{"median", percentile(gp->model_seconds, 0.5)},
                                   {"max", percentile(gp->model_seconds, 1.0)}};
    report["model_failures"] = gp->model_failures;
  }
  if (args.json) {
    std::cout << report.dump(2) << '\n';
    return 0;
  }
  std::cout << "gp-sim track " << args.plant << ": " << options.duration << " s at dt = " << options.dt << ", kp = "
            << options.gains.kp << ", kd = " << options.gains.kd << ", reference amplitude " << amplitude
            << ", nominal model " << (args.urdf.empty() ? std::string("analytic") : args.urdf);
  if (gp != nullptr) std::cout << ", model " << args.model << " (query " << query << ", policy " << report["policy"].get<std::string>() << ")";
  std::cout << "\n\n" << std::left << std::setw(13) << "controller" << std::setw(7) << "joint" << std::right
            << std::setw(12) << "rms [rad]" << std::setw(12) << "max" << std::setw(12) << "final" << std::setw(14)
            << "rms t>=1 s" << '\n';
  for (const sim::TrackingRun& run : runs) {
    for (int j = 0; j < joints; ++j) {
      const sim::JointErrors& e = run.joints[static_cast<std::size_t>(j)];
      std::cout << std::left << std::setw(13) << sim::controller_name(run.controller) << std::setw(7) << (j + 1)
                << std::right << std::scientific << std::setprecision(3) << std::setw(12) << e.rms << std::setw(12)
                << e.max << std::setw(12) << e.final << std::setw(14) << e.steady_rms << std::defaultfloat << '\n';
    }
  }
  if (gp != nullptr) {
    std::cout << "\nsteady-state gap closed:";
    for (const auto& g : report["steady_gap_closed"]) std::cout << ' ' << std::fixed << std::setprecision(2) << 100.0 * g.get<double>() << " %";
    std::cout << std::defaultfloat << "\npredictor time per step: median " << std::setprecision(3)
              << 1e6 * report["predictor_seconds"]["median"].get<double>() << " us, max "
              << 1e6 * report["predictor_seconds"]["max"].get<double>() << " us\n";
  }
  return 0;
}

// ---------------------------------------------------------------- chain

struct ChainArguments {
  gpcomp::tools::ChainDatasetOptions options;
  std::string out;
  std::string urdf_out;
};

CLI::App* add_chain_command(CLI::App& app, ChainArguments& args) {
  CLI::App* command = app.add_subcommand(
      "chain", "Write a large synthetic residual data set of an n-link planar chain (URDF + KDL; see chain_dataset.hpp)");
  command->add_option("--links", args.options.links, "Number of links")->capture_default_str()->check(CLI::Range(1, 20));
  command->add_option("--rows", args.options.rows, "Rows (samples of the trajectory)")->capture_default_str()->check(CLI::PositiveNumber);
  command->add_option("--rate", args.options.rate, "Sampling rate [Hz]")->capture_default_str()->check(number_at_least_zero(false));
  command->add_option("--noise", args.options.noise, "Residual noise standard deviation [N m]")->capture_default_str()->check(number_at_least_zero(true));
  command->add_option("--seed", args.options.seed, "Seed of the trajectory and the noise")->capture_default_str()->check(non_negative_integer());
  command->add_option("--urdf", args.options.urdf,
                      "This robot instead of the planar chain: its URDF (root to the only leaf), 8 % heavier and tilted 2 deg in truth")
      ->excludes(command->get_option("--links"));
  command->add_option("--out", args.out, "Output CSV file (default: standard output)");
  command->add_option("--urdf-out", args.urdf_out,
                      "Also write the nominal model's URDF here (the planar chain's: gravity is (0, -9.81, 0), "
                      "which a URDF cannot say; with --urdf, a copy of that file)");
  return command;
}

// The nominal URDF text of the chain dataset: the planar chain's, with a comment on gravity, or
// the --urdf file's own text.
std::string nominal_chain_urdf(const gpcomp::tools::ChainDatasetOptions& o) {
  if (o.urdf.empty()) {
    std::string text = gpcomp::tools::chain_urdf(o.links, false);
    const std::string comment = "<!-- gp-sim chain --links " + std::to_string(o.links) +
                                ": the nominal model. Gravity is (0, -9.81, 0) m/s^2 (a vertical plane), "
                                "not URDF's usual (0, 0, -9.81): pass --gravity 0,-9.81,0 to the tools. -->\n";
    text.insert(text.find('\n') + 1, comment);
    return text;
  }
  std::ifstream in(o.urdf, std::ios::binary);
  if (!in) throw Error(ErrorCode::file_not_found, o.urdf + ": cannot open URDF file");
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

int run_chain(const ChainArguments& args) {
  const auto& o = args.options;
  std::ostringstream command;
  command << "gp-sim chain " << (o.urdf.empty() ? "--links " + std::to_string(o.links) : "--urdf " + o.urdf) << " --rows " << o.rows << " --rate " << o.rate << " --noise " << o.noise
          << " --seed " << o.seed;
  const std::string csv = gpcomp::tools::chain_dataset_csv(o, command.str());
  // Both texts are made before either file is written; each file is written atomically.
  const std::string urdf = args.urdf_out.empty() ? std::string() : nominal_chain_urdf(o);
  if (!args.urdf_out.empty()) gpcomp::write_file_atomically(args.urdf_out, urdf);
  if (args.out.empty()) {
    std::cout << csv;
  } else {
    gpcomp::write_file_atomically(args.out, csv);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"gp-sim: simulated robot data for gpcomp"};
  app.require_subcommand(1);
  GenerateArguments generate_arguments;
  const CLI::App* generate = add_generate_command(app, generate_arguments);
  TrackArguments track_arguments;
  const CLI::App* track = add_track_command(app, track_arguments);
  ChainArguments chain_arguments;
  const CLI::App* chain = add_chain_command(app, chain_arguments);

  return gpcomp::tools::run_command_line(app, "gp-sim", argc, argv, [&] {
    if (generate->parsed()) return run_generate(generate_arguments);
    if (track->parsed()) return run_track(track_arguments);
    if (chain->parsed()) return run_chain(chain_arguments);
    return 0;
  });
}
