// gp-sim: simulated robot data for gpcomp.
//
//   gp-sim generate pendulum|planar2 [--recipe consistent|notes] [--duration S] [--dt S]
//                   [--noise SD] [--seed N] [--record-every N] [--raw-log [--position-noise SD]]
//                   [--urdf NOMINAL.urdf] [--out FILE] [--json] [--quiet] [--threads N]
//   gp-sim chain [--links 7 | --urdf ROBOT.urdf] [--rows 44484] [--rate 100] [--noise 0.01] [--noise-correlation TAU] [--ripple A] [--seed 0] [--out FILE]
//                [--urdf-out NOMINAL.urdf]
//   gp-sim track pendulum|planar2 [--model FILE] [--urdf NOMINAL.urdf] [--query auto|commanded|desired]
//                [--policy full|confidence|schedule] [--gain-ceiling KP] [--gain-rate R] [--certificate]
//                [--amplitude A] [--duration S] [--dt S] [--json] [--trace FILE]
//                [--payload-change T:KG] [--amplitude-schedule T:S,...]
//                [--online [window:C|sparse][,local:NBAR[:MAXPOINTS]]|off] [--online-trigger ...]
//                [--online-forgetting L] [--retrain-every S] [--threads N] [--seed S] [--quiet]
//   gp-sim --version   (the flags every tool shares: docs/reference/conventions.md)
//
// --urdf replaces the controller's analytic nominal model with a URDF chain (gpcomp_dynamics: KDL,
// root link to the only leaf, gravity (0, 0, -9.81)); the simulated plant stays analytic.
//
// writes a residual-dynamics CSV (see gpcomp/sim/dataset_generation.hpp) to FILE, atomically, or to
// standard output. The file's first line, "# gp-sim generate ...", is the command that reproduces it
// with every option spelled out. Each subcommand has an add_*_command function that declares its
// options and a run_* function that carries it out, so that more subcommands slot in beside it.
#include <chrono>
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
#include <optional>
#include <span>
#include <sstream>
#include <vector>

#include <nlohmann/json.hpp>

#include <CLI/CLI.hpp>

#include "gpcomp/dynamics/nominal_model.hpp"
#include "gpcomp/options/tracking_settings.hpp"
#include "gpcomp/runtime/atomic_file.hpp"
#include "gpcomp/runtime/error.hpp"
#include "gpcomp/runtime/model_io.hpp"
#include "gpcomp/runtime/local_gp.hpp"
#include "gpcomp/runtime/online_exchange.hpp"
#include "gpcomp/runtime/online_gp.hpp"
#include "gpcomp/train/online_retraining.hpp"
#include "gpcomp/runtime/predictor.hpp"
#include "gpcomp/sim/closed_loop.hpp"
#include "gpcomp/sim/dataset_generation.hpp"
#include "gpcomp/sim/tracking_certificate.hpp"
#include "gpcomp/table/csv.hpp"
#include "gpcomp/runtime/error_bound.hpp"
#include "gpcomp/runtime/version.hpp"
#include "gpcomp/train/dataset.hpp"

#include "chain_dataset.hpp"
#include "generation_command.hpp"
#include "common/cli_main.hpp"
#include "common/conventions.hpp"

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

// The flags of the subcommands that write a data set (generate, chain): --out and the shared ones.
// Both simulate on one thread and print nothing on stderr but errors.
void add_data_set_flags(CLI::App& command, std::string& out, bool& quiet, bool& json, int& threads) {
  gpcomp::tools::add_out_option(command, out, "Data set to write, atomically (default: standard output)");
  gpcomp::tools::add_quiet_flag(command, quiet, "this subcommand prints nothing else on stderr");
  gpcomp::tools::add_json_flag(command, json, "what was written: rows, columns, file; needs --out");
  gpcomp::tools::add_threads_option(command, threads, "the simulation runs on one thread; taken for a uniform command line");
}

nlohmann::json data_set_json(const char* subcommand, const std::string& command, Eigen::Index rows,
                             const std::vector<std::string>& columns, const std::string& out) {
  return {{"tool", "gp-sim"}, {"subcommand", subcommand}, {"version", gpcomp::version()}, {"command", command},
          {"rows", rows},     {"columns", columns},       {"out", out}};
}

struct GenerateArguments {
  std::string plant;
  std::string recipe = "consistent";
  double duration = 0.0;
  double dt = 0.0;
  double noise = 0.0;
  std::uint64_t seed = 0;
  std::string out;
  bool quiet = false;
  bool json = false;
  int threads = 0;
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
  gpcomp::tools::add_seed_option(*command, args.seed, "the noise on the residuals, torques and positions")
      ->check(non_negative_integer());
  args.record_every_option =
      command->add_option("--record-every", args.record_every, "planar2: keep one control step in N as a row (4)")
          ->check(CLI::PositiveNumber);
  command->add_flag("--raw-log", args.raw_log,
                    "Write a raw robot log instead: t, q*, tau* only (--noise is then torque-sensor noise)");
  command->add_option("--position-noise", args.position_noise, "With --raw-log: encoder noise on q* [rad] (0)")
      ->check(number_at_least_zero(true));
  command->add_option("--urdf", args.urdf, "Nominal model of the controller from this URDF (default: the analytic one)");
  add_data_set_flags(*command, args.out, args.quiet, args.json, args.threads);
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
  std::string command = gpcomp::tools::generation_command(options);
  if (!args.urdf.empty()) {
    options.nominal = gpcomp::options::urdf_inverse_dynamics(args.urdf, plant == sim::SimulatedPlant::planar2 ? 2 : 1, args.plant);
    command.append(" --urdf ").append(args.urdf);
  }

  gpcomp::tools::require_out_for_json(args.json, args.out);
  const gpcomp::table::Table table = sim::generate_dataset(options);
  gpcomp::tools::write_out(args.out, gpcomp::table::format_csv(table, command));
  if (args.json) {
    std::cout << data_set_json("generate", command, table.values.rows(), table.column_names, args.out).dump(2) << '\n';
  }
  return 0;
}

// ---------------------------------------------------------------- track

struct TrackArguments {
  gpcomp::options::TrackingSettings settings;
  bool json = false;
  std::string trace;
  bool quiet = false;
  int threads = 0;
  std::uint64_t seed = 0;
};

CLI::App* add_track_command(CLI::App& app, TrackArguments& args) {
  CLI::App* command = app.add_subcommand(
      "track", "Simulate computed-torque tracking: nominal model, nominal + GP residual, and the true model");
  command->add_option("plant", args.settings.plant, "pendulum (1 DOF) or planar2 (2-link arm)")
      ->required()
      ->check(CLI::IsMember({"pendulum", "planar2"}));
  command->add_option("--model", args.settings.model, "gpcomp model file of the residual (without it: nominal and true only)");
  command->add_option("--urdf", args.settings.urdf, "Nominal model of the controller from this URDF (default: the analytic one)");
  command->add_option("--query", args.settings.query,
                      "Acceleration the GP is asked at: commanded (v, for consistent labels), desired (ddq_d, for "
                      "notes labels), or auto (desired if the model's input is named ddq_des*) (auto)")
      ->check(CLI::IsMember({"auto", "commanded", "desired"}));
  command->add_option("--policy", args.settings.policy,
                      "Compensation: full (add the mean), confidence (weight it by 1 - var/prior), or schedule (full, with "
                      "kp, kd raised by the GP's variance between the scenario's gains and --gain-ceiling, compared with "
                      "fixed gains at the same peak gain and at the same RMS feedback torque) (full)")
      ->check(CLI::IsMember({"full", "confidence", "schedule"}));
  command->add_option("--gain-ceiling", args.settings.gain_ceiling, "--policy schedule: the largest kp (default 4 x the scenario's kp)")
      ->check(number_at_least_zero(false));
  command->add_option("--gain-rate", args.settings.gain_rate, "--policy schedule: the most kp may rise per second (600; the stability condition at kp = 100, kd = 20 allows 686)")
      ->check(number_at_least_zero(false));
  command->add_flag("--certificate", args.settings.certificate,
                    "Certify each GP controller's tracking error from the error bound stored in the model (gp-eval "
                    "--error-bound ... --out): the predicted bounds on |e| and |de|, the entry time, and whether "
                    "the measured error stayed inside");
  command->add_option("--amplitude", args.settings.amplitude,
                      "Reference amplitude (pendulum: rad, 0.3; planar2: scale of the sines, 1)")
      ->check(number_at_least_zero(false));
  command->add_option("--duration", args.settings.duration, "Simulated time [s] (pendulum 3, planar2 10)")
      ->check(number_at_least_zero(false));
  command->add_option("--dt", args.settings.dt, "Control period [s] (0.002)")->check(number_at_least_zero(false));
  gpcomp::tools::add_json_flag(*command, args.json, "the report: per controller its errors, feedback and certificate");
  gpcomp::tools::add_quiet_flag(*command, args.quiet, "track prints its table on stdout, nothing else on stderr");
  gpcomp::tools::add_threads_option(*command, args.threads, "the refits of --retrain-every");
  gpcomp::tools::add_seed_option(*command, args.seed, "the refits of --retrain-every; the simulation itself draws nothing");
  command->add_option("--trace", args.trace, "Write a CSV trace of every run (one block of columns per controller)");
  command->add_option("--payload-change", args.settings.payload_change,
                      "T:KG: from time T [s] on, the true plant carries KG kg more at the tool");
  command->add_option("--amplitude-schedule", args.settings.amplitude_schedule,
                      "T:S,T:S,...: scale the reference's sines by S from time T [s] on (the first T 0), each change "
                      "blended over 1 s; the report gives each controller's gap closed per segment");
  command->add_option("--online", args.settings.online,
                      "window:C adds an online GP controller (an exact or sod model's window of C points, updated every "
                      "step), sparse: the same for a vfe or fitc model (its statistics, fixed inducing inputs), "
                      "local:NBAR[:MAXPOINTS]: local GP experts of at most NBAR points each, MAXPOINTS in all (20 NBAR), "
                      "which keep the regions the robot left; window:C or sparse and local:... together, comma-separated, "
                      "run both; off: none (off)");
  command->add_option("--retrain-every", args.settings.retrain_every,
                      "With --online: also run the online GP with its hyperparameters refitted every S seconds of "
                      "simulated time on the points it has seen (the newest C), swapped in at the next step")
      ->check(number_at_least_zero(false));
  command->add_option("--online-forgetting", args.settings.online_forgetting,
                      "Forgetting factor per add on the prior of the basis coefficients, in (0, 1] (1)")
      ->check(CLI::Range(0.0, 1.0));
  command->add_option("--online-trigger", args.settings.online_trigger,
                      "When the online GP (and the local experts) add a point: always, error:KAPPA (|y - mu| > KAPPA sigma), variance:RATIO "
                      "(var > RATIO prior var) (always)");
  return command;
}

double percentile(std::vector<double> values, double p) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  return values[static_cast<std::size_t>(p * static_cast<double>(values.size() - 1) + 0.5)];
}

// The prior variance per output at x, for the confidence weight (Predictor::prior_variance); ones,
// unused, where the policy needs none (no predictor).
bool prior_variance_or_ones(gpcomp::runtime::Predictor* predictor, const Eigen::VectorXd& x, Eigen::VectorXd& prior) {
  if (predictor == nullptr) {
    prior.setOnes();
    return true;
  }
  return predictor->prior_variance(x.data(), prior.data()) == gpcomp::runtime::PredictStatus::ok;
}

// The runtime predictor as the closed loop's residual model.
sim::ResidualModel residual_model(std::shared_ptr<const gpcomp::runtime::Model> model, bool want_prior) {
  auto predictor = std::make_shared<gpcomp::runtime::Predictor>(model, gpcomp::runtime::VarianceKind::latent);
  const bool variance = model->has_variance();
  return [predictor, want_prior, variance](const Eigen::VectorXd& x, Eigen::VectorXd& mean, Eigen::VectorXd& var,
                                            Eigen::VectorXd& prior) {
    if (predictor->predict(x.data(), mean.data(), variance ? var.data() : nullptr) != gpcomp::runtime::PredictStatus::ok) {
      return false;
    }
    if (!variance) var.setZero();
    return prior_variance_or_ones(want_prior ? predictor.get() : nullptr, x, prior);
  };
}

// An online learner (OnlineGp or LocalGp) as the closed loop's residual model and learner (one
// object, shared). It keeps the model's hyperparameters, so its prior is the model's.
template <class Learner>
struct LearningController {
  std::shared_ptr<Learner> learner_model;
  sim::ResidualModel model;
  sim::ResidualLearner learner;
};

template <class Learner, class Options>
LearningController<Learner> learning_controller(std::shared_ptr<const gpcomp::runtime::Model> model, const Options& options,
                                                bool want_prior) {
  LearningController<Learner> c;
  c.learner_model = std::make_shared<Learner>(model, options);
  auto online = c.learner_model;
  std::shared_ptr<gpcomp::runtime::Predictor> priors;
  if (want_prior) priors = std::make_shared<gpcomp::runtime::Predictor>(model);
  c.model = [online, priors](const Eigen::VectorXd& x, Eigen::VectorXd& mean, Eigen::VectorXd& var,
                             Eigen::VectorXd& prior) {
    if (online->predict(x.data(), mean.data(), var.data()) != gpcomp::runtime::PredictStatus::ok) return false;
    return prior_variance_or_ones(priors.get(), x, prior);
  };
  c.learner = [online](const Eigen::VectorXd& x, const Eigen::VectorXd& residual) { online->add(x.data(), residual.data()); };
  return c;
}

// The online GP with retraining in simulated time: every `every` seconds the hyperparameters are
// refitted (fit_gp, one start from the data) on the newest points it has seen, and the new model
// goes through an OnlineExchange, as a background thread would hand it over; the loop accepts it
// at its next step. The refit runs between two steps (a simulation can pause; a robot's loop
// would not, see Retrainer), and its time is reported apart from the step times.
constexpr std::size_t kRetrainEvery = 4;  // the refit keeps every 4th step's point (as planar2.csv's rows)

struct RetrainingController {
  std::shared_ptr<gpcomp::runtime::OnlineExchange> exchange;
  sim::ResidualModel model;
  sim::ResidualLearner learner;
  std::shared_ptr<int> refits = std::make_shared<int>(0);
  std::shared_ptr<double> refit_seconds = std::make_shared<double>(0.0);
  std::shared_ptr<std::string> failure = std::make_shared<std::string>();
};

RetrainingController retraining_controller(std::shared_ptr<const gpcomp::runtime::Model> model,
                                           const gpcomp::runtime::OnlineOptions& options, double every, double dt,
                                           Eigen::Index rows, bool want_prior, int threads, std::uint64_t seed) {
  for (const gpcomp::runtime::OutputModel& o : model->outputs) {
    if (o.kernel.spec() != model->outputs.front().kernel.spec()) {
      throw Error(ErrorCode::usage, "--retrain-every refits every output with one kernel; this model's outputs have '" +
                                        model->outputs.front().kernel.spec() + "' and '" + o.kernel.spec() + "'");
    }
  }
  RetrainingController c;
  c.exchange = std::make_shared<gpcomp::runtime::OnlineExchange>(std::make_unique<gpcomp::runtime::OnlineGp>(model, options));
  gpcomp::train::FitOptions fit;
  fit.method = model->method;
  if (model->sparse()) fit.inducing = model->outputs.front().inducing_inputs.rows();
  fit.kernel = model->outputs.front().kernel.spec();
  fit.restarts = 0;
  fit.threads = threads;
  fit.seed = seed;
  struct Held {
    Eigen::MatrixXd x, y;
    Eigen::Index count = 0, next = 0;
    std::size_t steps = 0;
    double next_refit = 0.0;
  };
  auto held = std::make_shared<Held>();
  held->x.resize(rows, model->input_dim());
  held->y.resize(rows, model->output_dim());
  held->next_refit = every;
  auto exchange = c.exchange;
  // The prior follows the model in use: a refit's Predictor waits with it and is taken with it.
  struct PriorPredictors {
    std::shared_ptr<gpcomp::runtime::Predictor> current, waiting;
  };
  auto priors = std::make_shared<PriorPredictors>();
  if (want_prior) priors->current = std::make_shared<gpcomp::runtime::Predictor>(model);
  c.model = [exchange, priors](const Eigen::VectorXd& x, Eigen::VectorXd& mean, Eigen::VectorXd& var,
                               Eigen::VectorXd& prior) {
    if (exchange->accept() && priors->current) priors->current = std::move(priors->waiting);
    if (exchange->online().predict(x.data(), mean.data(), var.data()) != gpcomp::runtime::PredictStatus::ok) return false;
    return prior_variance_or_ones(priors->current.get(), x, prior);
  };
  auto refits = c.refits;
  auto refit_seconds = c.refit_seconds;
  auto failure = c.failure;
  c.learner = [=](const Eigen::VectorXd& x, const Eigen::VectorXd& residual) {
    exchange->online().add(x.data(), residual.data());
    if (held->steps % kRetrainEvery == 0) {
      held->x.row(held->next) = x.transpose();
      held->y.row(held->next) = residual.transpose();
      held->next = (held->next + 1) % rows;
      held->count = std::min(held->count + 1, rows);
    }
    ++held->steps;
    if (static_cast<double>(held->steps) * dt + 1e-12 < held->next_refit) return;
    held->next_refit += every;
    const auto begin = std::chrono::steady_clock::now();
    Eigen::MatrixXd x_rows(held->count, held->x.cols()), y_rows(held->count, held->y.cols());
    const Eigen::Index start = (held->next - held->count + rows) % rows;
    for (Eigen::Index i = 0; i < held->count; ++i) {
      x_rows.row(i) = held->x.row((start + i) % rows);
      y_rows.row(i) = held->y.row((start + i) % rows);
    }
    try {
      const auto refitted = gpcomp::train::refit_model(exchange->online().model(), x_rows, y_rows, fit);
      auto fresh = std::make_unique<gpcomp::runtime::OnlineGp>(refitted, exchange->online().options());
      auto fresh_priors = priors->current ? std::make_shared<gpcomp::runtime::Predictor>(refitted) : nullptr;
      if (exchange->publish(fresh)) {
        ++*refits;
        priors->waiting = std::move(fresh_priors);
      }
    } catch (const std::exception& e) {
      *failure = e.what();
    }
    *refit_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
  };
  return c;
}

// ---------------------------------------------------------------- certificate and gain schedule

// delta(t) of the model's stored bound (runtime/error_bound.hpp) from the loop's query, mean,
// latent variance and weight.
decltype(sim::TrackingOptions::error_bound) bound_evaluator(const std::shared_ptr<const gpcomp::runtime::Model>& model) {
  return [model](const Eigen::VectorXd& x, const Eigen::VectorXd& mean, const Eigen::VectorXd& variance,
                 const Eigen::VectorXd& weight) {
    const auto span = [](const Eigen::VectorXd& v) { return std::span<const double>(v.data(), static_cast<std::size_t>(v.size())); };
    return sim::TrackingOptions::BoundAtStep{gpcomp::runtime::compensation_error_bound(*model, span(mean), span(variance), span(weight)),
                                             gpcomp::runtime::error_bound_covers(model->error_bound, span(x))};
  };
}

nlohmann::json finite_or_null(double value) { return std::isfinite(value) ? nlohmann::json(value) : nlohmann::json(nullptr); }

// A run's certificate. `caveats` are what the caller knows beyond the run (the bound's kind, an
// online model); the certificate adds its own (certify_tracking).
nlohmann::json certificate_json(const sim::TrackingOptions& options, const sim::TrackingRun& run, const sim::TrackingRun& floor,
                                const nlohmann::json& a_priori, std::vector<std::string> caveats) {
  sim::TrackingCertificateReport r;
  try {
    r = sim::certify_tracking(options, run, &floor);
  } catch (const Error& e) {
    if (e.code() != ErrorCode::usage) throw;
    return {{"applies", false}, {"reason", e.what()}};
  }
  const sim::TrackingCertificate& c = r.certificate;
  caveats.insert(caveats.end(), r.caveats.begin(), r.caveats.end());
  // The pointwise bound's RMS after entry, against the model-driven part's.
  double bound_squared = 0.0;
  std::size_t count = 0;
  for (std::size_t k = 0; k < r.pointwise.error.size(); ++k) {
    if (static_cast<double>(k) * options.dt < c.entry_time) continue;  // as check_certificate
    bound_squared += r.pointwise.error[k] * r.pointwise.error[k];
    ++count;
  }
  const double pointwise_rms = count > 0 ? std::sqrt(bound_squared / static_cast<double>(count)) : 0.0;
  const sim::CertificateCheck& k = r.check;
  return {{"applies", true},
          {"of", "e - e_floor, the model-driven part of the error (e_floor: the true model's run)"},
          {"guarantee", caveats.empty()},
          {"caveats", caveats},
          {"inertia_min", r.inertia.min},
          {"inertia_max", r.inertia.max},
          {"true_inertia_min", r.true_inertia_min},
          {"delta_max", r.delta_max},
          {"delta_mean", r.delta_mean},
          {"disturbance", c.disturbance},
          {"error_bound", c.error_bound},
          {"velocity_bound", c.velocity_bound},
          {"entry_time", finite_or_null(c.entry_time)},
          {"error_bound_after_entry", c.error_bound_after_entry},
          {"velocity_bound_after_entry", c.velocity_bound_after_entry},
          {"holds", k.holds},
          {"checked_steps", k.checked_steps},
          {"vacuous", k.checked_steps == 0},
          {"first_violation", finite_or_null(k.first_violation)},
          {"violations", k.violations},
          {"model_part_rms", k.measured_rms},
          {"model_part_max", k.measured_max},
          {"tightness", finite_or_null(k.tightness)},
          {"loose", !(k.tightness <= 100.0)},
          {"pointwise_holds", k.pointwise_holds},
          {"pointwise_violations", k.pointwise_violations},
          {"pointwise_tightness", finite_or_null(k.measured_rms > 0.0 ? pointwise_rms / k.measured_rms : NAN)},
          {"error_rms", r.error_rms},
          {"error_max", r.error_max},
          {"floor_max", r.floor_max},
          {"a_priori", a_priori}};
}

void print_certificates(const nlohmann::json& report) {
  for (const auto& [name, c] : report["controllers"].items()) {
    if (!c.contains("certificate") || !c["certificate"].contains("a_priori") || c["certificate"]["a_priori"].is_null()) continue;
    const nlohmann::json& a = c["certificate"]["a_priori"];
    std::cout << "\nbefore the robot moves (delta along the reference): delta max " << std::setprecision(4)
              << a["delta_max"].get<double>() << " N m, m_min " << a["inertia_min"].get<double>() << ", bound |e| <= "
              << a["error_bound_after_entry"].get<double>() << " rad, |de| <= " << a["velocity_bound_after_entry"].get<double>()
              << " rad/s after t = " << (a["entry_time"].is_null() ? std::string("inf") : std::to_string(a["entry_time"].get<double>()))
              << " s\n";
    break;
  }
  std::cout << "\ncertificate from the model's error bound, of the model-driven part e - e_floor of the error (e_floor: the\n"
               "true model's, the sampled loop's own), |.|_2 over the joints after the entry time; tightness: bound / its rms\n"
            << std::left << std::setw(30) << "controller" << std::right << std::setw(11) << "delta max" << std::setw(10)
            << "entry [s]" << std::setw(11) << "bound" << std::setw(11) << "part max" << std::setw(11) << "part rms"
            << std::setw(11) << "|e| max" << std::setw(11) << "floor max" << std::setw(11) << "tightness" << std::setw(11)
            << "pointwise" << "  holds\n";
  for (const auto& [name, c] : report["controllers"].items()) {
    if (!c.contains("certificate")) continue;
    const nlohmann::json& k = c["certificate"];
    if (!k["applies"].get<bool>()) {
      std::cout << std::left << std::setw(30) << name << std::right << "  n/a: " << k["reason"].get<std::string>() << '\n';
      continue;
    }
    const auto number = [](const nlohmann::json& v, int precision) {
      std::ostringstream out;
      if (v.is_null()) return std::string("inf");
      out << std::setprecision(precision) << v.get<double>();
      return out.str();
    };
    std::cout << std::left << std::setw(30) << name << std::right << std::setw(11) << number(k["delta_max"], 4) << std::setw(10)
              << number(k["entry_time"], 3) << std::setw(11) << number(k["error_bound_after_entry"], 4) << std::setw(11)
              << number(k["model_part_max"], 4) << std::setw(11) << number(k["model_part_rms"], 4) << std::setw(11)
              << number(k["error_max"], 4) << std::setw(11) << number(k["floor_max"], 3) << std::setw(11)
              << number(k["tightness"], 4) << std::setw(11) << number(k["pointwise_tightness"], 4) << "  "
              << (k["holds"].get<bool>() ? "yes" : "NO, first left at t = " + number(k["first_violation"], 4) + " s (" +
                                                       std::to_string(k["violations"].get<int>()) + " steps)")
              << (k["pointwise_holds"].get<bool>() ? "" : ", pointwise bound left at " + std::to_string(k["pointwise_violations"].get<int>()) + " steps")
              << (k["vacuous"].get<bool>() ? " (vacuous: no step after the entry time)" : "")
              << (k["loose"].get<bool>() ? " (loose: > 100x)" : "") << '\n';
    for (const auto& caveat : k["caveats"]) std::cout << std::string(32, ' ') << "empirical only: " << caveat.get<std::string>() << '\n';
  }
}

// The certificate before the robot moves (delta along the reference), for the frozen model.
nlohmann::json reference_certificate_json(const sim::TrackingOptions& options, const sim::ResidualModel& model) {
  const sim::ReferenceCertificate r = sim::certify_reference(options, model);
  return {{"delta_max", r.delta_max},
          {"delta_mean", r.delta_mean},
          {"inertia_min", r.inertia.min},
          {"error_bound_after_entry", r.certificate.error_bound_after_entry},
          {"velocity_bound_after_entry", r.certificate.velocity_bound_after_entry},
          {"entry_time", finite_or_null(r.certificate.entry_time)},
          {"outside_bound_domain", r.outside_bound_domain}};
}

// A controller's run and the name it is reported under; runs are looked up by name.
struct NamedRun {
  std::string name;
  sim::TrackingRun run;
  bool frozen_model = false;  // the frozen model's own run: its predictor time is reported
  bool learns = false;        // an online controller: its model changes as it runs
};

constexpr const char* kScheduleName = "nominal+gp+schedule";
constexpr const char* kPeakName = "nominal+gp fixed at peak";

struct ScheduleComparison {
  double ceiling = 0.0, peak_kp = 0.0, mean_kp = 0.0;
  std::string effort_name = "nominal+gp fixed same effort";
  double effort_kp = 0.0;
  bool effort_matched = false;
  nlohmann::json scan = nlohmann::json::array();  // fixed kp -> feedback RMS, error RMS
};

// Runs the scheduled controller and the two fixed-gain ones it is compared with (appended to runs):
// fixed at the schedule's peak kp, and fixed at the kp whose RMS feedback torque equals the
// schedule's (a log scan of kp in [floor / 4, 2 ceiling], then bisection on the bracketing pair).
// Fixed gains keep the floor's damping ratio: kd = kd_floor sqrt(kp / kp_floor).
ScheduleComparison compare_schedule(const sim::TrackingOptions& options, const sim::TrackingOptions::GainSchedule& gains,
                                    const sim::ResidualModel& model, std::vector<NamedRun>& runs) {
  ScheduleComparison c;
  c.ceiling = gains.kp_ceiling;
  sim::TrackingOptions scheduled = options;
  scheduled.schedule = gains;
  sim::TrackingRun run = sim::simulate_tracking(scheduled, sim::Controller::gp, model);
  c.peak_kp = *std::max_element(run.kp.begin(), run.kp.end());
  double sum = 0.0;
  for (double k : run.kp) sum += k;
  c.mean_kp = sum / static_cast<double>(run.kp.size());
  const double target = run.feedback_rms;
  runs.push_back({kScheduleName, std::move(run)});
  const auto fixed = [&](double kp) {
    sim::TrackingOptions o = options;
    o.gains = sim::scheduled_gains(gains, kp);
    return sim::simulate_tracking(o, sim::Controller::gp, model);
  };
  const auto error_rms = [](const sim::TrackingRun& r) {
    double total = 0.0;
    for (const sim::JointErrors& e : r.joints) total += e.rms * e.rms;
    return std::sqrt(total);
  };
  runs.push_back({kPeakName, fixed(c.peak_kp)});
  constexpr int kScan = 12;
  std::vector<std::pair<double, double>> efforts;  // kp, feedback RMS - target
  const double low = gains.floor.kp / 4.0, high = 2.0 * gains.kp_ceiling;
  for (int i = 0; i < kScan; ++i) {
    const double kp = low * std::pow(high / low, static_cast<double>(i) / (kScan - 1));
    const sim::TrackingRun r = fixed(kp);
    efforts.emplace_back(kp, r.feedback_rms - target);
    c.scan.push_back({{"kp", kp}, {"feedback_rms", r.feedback_rms}, {"error_rms", error_rms(r)}});
  }
  std::size_t best = 0;
  for (std::size_t i = 0; i < efforts.size(); ++i) {
    if (std::abs(efforts[i].second) < std::abs(efforts[best].second)) best = i;
  }
  c.effort_kp = efforts[best].first;
  for (std::size_t i = 0; i + 1 < efforts.size(); ++i) {
    if ((efforts[i].second <= 0.0) == (efforts[i + 1].second <= 0.0)) continue;
    double a = efforts[i].first, b = efforts[i + 1].first, fa = efforts[i].second;
    for (int it = 0; it < 12; ++it) {
      const double mid = std::sqrt(a * b);
      const double fm = fixed(mid).feedback_rms - target;
      if ((fm <= 0.0) == (fa <= 0.0)) {
        a = mid;
        fa = fm;
      } else {
        b = mid;
      }
    }
    c.effort_kp = std::sqrt(a * b);
    c.effort_matched = true;
    break;
  }
  runs.push_back({c.effort_name, fixed(c.effort_kp)});
  return c;
}

void print_schedule(const nlohmann::json& report, const std::string& schedule_name) {
  const nlohmann::json& controllers = report["controllers"];
  const nlohmann::json& g = controllers[schedule_name]["gain_schedule"];
  const nlohmann::json& cmp = report["schedule_comparison"];
  std::cout << "\ngain schedule: kp in [" << g["kp_floor"].get<double>() << ", " << g["kp_ceiling"].get<double>()
            << "] by the variance ratio, rise <= " << g["rate"].get<double>() << " /s: peak kp " << std::setprecision(4)
            << g["kp_peak"].get<double>() << ", mean " << g["kp_mean"].get<double>() << "; stability condition (Q > 0 at every step) "
            << (g["stability_condition_holds"].get<bool>() ? "holds" : "FAILS") << ", min eig " << g["min_eigenvalue"].get<double>()
            << "\n" << std::left << std::setw(32) << "controller" << std::right << std::setw(10) << "kp" << std::setw(15)
            << "feedback rms" << std::setw(14) << "error rms";
  const std::size_t joints = controllers[schedule_name]["torque_peak"].size();
  for (std::size_t j = 0; j < joints; ++j) std::cout << std::setw(12) << ("|tau" + std::to_string(j + 1) + "| max");
  std::cout << '\n';
  const auto row = [&](const std::string& name, const std::string& kp) {
    const nlohmann::json& c = controllers[name];
    double squared = 0.0;
    for (const auto& joint : c["joints"]) squared += joint["rms"].get<double>() * joint["rms"].get<double>();
    std::cout << std::left << std::setw(32) << name << std::right << std::setw(10) << kp << std::setw(15) << std::setprecision(4)
              << c["feedback_rms"].get<double>() << std::setw(14) << std::sqrt(squared);
    for (const auto& peak : c["torque_peak"]) std::cout << std::setw(12) << peak.get<double>();
    std::cout << '\n';
  };
  const auto text = [](double v) { std::ostringstream o; o << std::setprecision(4) << v; return o.str(); };
  row("nominal+gp", text(report["kp"].get<double>()));
  row(schedule_name, "varies");
  row(cmp["same_peak_gain"]["controller"].get<std::string>(), text(cmp["same_peak_gain"]["kp"].get<double>()));
  row(cmp["same_feedback_effort"]["controller"].get<std::string>(), text(cmp["same_feedback_effort"]["kp"].get<double>()));
  if (!cmp["same_feedback_effort"]["matched"].get<bool>()) {
    std::cout << "note: no fixed kp in the scan matched the schedule's feedback RMS; the closest is shown\n";
  }
}

// ---------------------------------------------------------------- track: the stages
// run_track: parse the arguments -> run the named controllers -> trace -> JSON report -> the text
// printed from the JSON.

constexpr const char* kOnlineName = "nominal+online_gp";
constexpr const char* kRetrainName = "nominal+online_gp+retrain";
constexpr const char* kLocalName = "nominal+local_gp";

// The scenario the arguments describe, checked before anything runs (gpcomp/options/tracking_settings.hpp).
using TrackSetup = gpcomp::options::TrackingPlan;
using gpcomp::options::OnlineMode;

// The controllers' runs, in report order, and what the report says about the model ones.
struct TrackRuns {
  std::vector<NamedRun> runs;
  std::shared_ptr<const gpcomp::runtime::Model> model;  // --model, or null
  std::string query = "none";
  nlohmann::json a_priori = nullptr;  // --certificate: before the robot moves
  std::shared_ptr<gpcomp::runtime::OnlineGp> online;
  std::shared_ptr<gpcomp::runtime::LocalGp> local;
  std::unique_ptr<RetrainingController> retraining;
  std::optional<ScheduleComparison> comparison;

  const NamedRun* find(std::string_view name) const {
    for (const NamedRun& r : runs) {
      if (r.name == name) return &r;
    }
    return nullptr;
  }
};

// Loads the model and checks it against the plant and the options; sets the query it is asked at.
std::shared_ptr<const gpcomp::runtime::Model> load_track_model(const TrackArguments& args, TrackSetup& t, TrackRuns& r) {
  std::shared_ptr<const gpcomp::runtime::Model> model = gpcomp::runtime::load_model(args.settings.model);
  gpcomp::options::check_tracking_model(args.settings, *model, t);
  r.query = t.options.query == sim::ResidualQuery::desired ? "desired" : "commanded";
  return model;
}

// The frozen model's controller, and the online and retraining ones it starts.
void run_model_controllers(const TrackArguments& args, TrackSetup& t, TrackRuns& r) {
  r.model = load_track_model(args, t, r);
  if (args.settings.certificate) {
    t.options.error_bound = bound_evaluator(r.model);
    r.a_priori = reference_certificate_json(t.options, residual_model(r.model, false));
  }
  const bool want_prior = t.options.policy == sim::CompensationPolicy::confidence || t.schedule;
  NamedRun frozen{sim::controller_name(sim::Controller::gp),
                  sim::simulate_tracking(t.options, sim::Controller::gp, residual_model(r.model, want_prior))};
  frozen.frozen_model = true;
  r.runs.push_back(std::move(frozen));
  if (t.local_experts) {
    const auto c = learning_controller<gpcomp::runtime::LocalGp>(r.model, t.local_options, want_prior);
    r.local = c.learner_model;
    r.runs.push_back({kLocalName, sim::simulate_tracking(t.options, sim::Controller::gp, c.model, c.learner), false, true});
  }
  if (t.online == OnlineMode::off) return;
  const auto c = learning_controller<gpcomp::runtime::OnlineGp>(r.model, t.online_options, want_prior);
  r.online = c.learner_model;
  r.runs.push_back({kOnlineName, sim::simulate_tracking(t.options, sim::Controller::gp, c.model, c.learner), false, true});
  if (!(args.settings.retrain_every > 0.0)) return;
  const Eigen::Index rows = t.online == OnlineMode::window ? t.online_options.capacity : 2000;
  r.retraining = std::make_unique<RetrainingController>(retraining_controller(
      r.model, t.online_options, args.settings.retrain_every, t.options.dt, rows, want_prior, args.threads, args.seed));
  r.runs.push_back({kRetrainName,
                    sim::simulate_tracking(t.options, sim::Controller::gp, r.retraining->model, r.retraining->learner),
                    false, true});
}

// --policy schedule: the scheduled controller and the fixed-gain ones it is compared with.
void run_schedule(const TrackSetup& t, TrackRuns& r) {
  r.comparison = compare_schedule(t.options, t.gains, residual_model(r.model, true), r.runs);
}

// Nominal first, the true model (the floor) last, the model's controllers between.
TrackRuns run_controllers(const TrackArguments& args, TrackSetup& t) {
  TrackRuns r;
  r.runs.push_back({sim::controller_name(sim::Controller::nominal), sim::simulate_tracking(t.options, sim::Controller::nominal)});
  if (!args.settings.model.empty()) run_model_controllers(args, t, r);
  if (t.schedule) run_schedule(t, r);
  r.runs.push_back({sim::controller_name(sim::Controller::true_model), sim::simulate_tracking(t.options, sim::Controller::true_model)});
  return r;
}

// One time column, then each run's columns prefixed with its name.
void write_trace(const std::string& path, const std::vector<NamedRun>& runs) {
  std::ostringstream csv;
  csv << std::setprecision(10);
  for (std::size_t r = 0; r < runs.size(); ++r) {
    for (std::size_t c = 0; c < runs[r].run.trace_columns.size(); ++c) {
      if (r > 0 && c == 0) continue;
      csv << (r == 0 && c == 0 ? "" : ",") << (c == 0 ? "" : runs[r].name + ".") << runs[r].run.trace_columns[c];
    }
  }
  csv << '\n';
  for (Eigen::Index k = 0; k < runs.front().run.trace.rows(); ++k) {
    for (std::size_t r = 0; r < runs.size(); ++r) {
      const Eigen::MatrixXd& trace = runs[r].run.trace;
      for (Eigen::Index c = (r == 0 ? 0 : 1); c < trace.cols(); ++c) csv << (r == 0 && c == 0 ? "" : ",") << trace(k, c);
    }
    csv << '\n';
  }
  gpcomp::runtime::write_file_atomically(path, csv.str());
}

nlohmann::json step_seconds_json(const std::vector<double>& seconds) {
  return {{"median", percentile(seconds, 0.5)}, {"p99", percentile(seconds, 0.99)}, {"max", percentile(seconds, 1.0)}};
}

// --certificate: the run's certificate, or why none applies.
nlohmann::json run_certificate_json(const TrackSetup& t, const TrackRuns& r, const NamedRun& named, const sim::TrackingRun& floor) {
  const sim::TrackingRun& run = named.run;
  if (run.controller != sim::Controller::gp) {
    return {{"applies", false},
            {"reason", run.controller == sim::Controller::nominal ? "no residual model: nothing bounds the residual"
                                                                  : "the true model: no residual error (its run is the floor)"}};
  }
  if (run.kp.front() != t.options.gains.kp || run.kd.front() != t.options.gains.kd) {
    return {{"applies", false}, {"reason", "a comparison run at other gains than the scenario's (whose floor run it would need)"}};
  }
  std::vector<std::string> caveats;
  if (r.model->error_bound.method == gpcomp::runtime::ErrorBoundMethod::calibrated) caveats.push_back("a calibrated bound is per point, not a guarantee");
  if (named.name == kLocalName) {
    caveats.push_back("the frozen model's beta times the local experts' mixture sigma: it holds where each expert's bound "
                      "holds at that beta (the mixture's error is at most beta times its sigma), but beta was derived for "
                      "the model's training rows, and the experts hold the points of the run");
  } else if (named.learns) {
    caveats.push_back("the bound is the frozen model's; this controller's model changes online");
  }
  return certificate_json(t.options, run, floor, r.a_priori, caveats);
}

// One controller's entry of the report: errors per joint, feedback and torque, and what applies.
nlohmann::json controller_json(const TrackArguments& args, const TrackSetup& t, const TrackRuns& r, const NamedRun& named) {
  const sim::TrackingRun& run = named.run;
  const sim::TrackingRun& nominal = r.runs.front().run;
  const sim::TrackingRun& floor = r.runs.back().run;
  nlohmann::json per_joint = nlohmann::json::array();
  nlohmann::json closed = nlohmann::json::array();
  for (std::size_t j = 0; j < run.joints.size(); ++j) {
    const sim::JointErrors& e = run.joints[j];
    nlohmann::json joint = {{"rms", e.rms}, {"max", e.max}, {"final", e.final}, {"steady_rms", e.steady_rms}};
    if (t.changes) {
      joint["after_change_rms"] = e.after_change_rms;
      joint["settled_rms"] = e.settled_rms;
      closed.push_back(sim::gap_closed_after_change(nominal.joints[j], e, floor.joints[j]));
    }
    per_joint.push_back(joint);
  }
  nlohmann::json c = {{"joints", per_joint}};
  c["feedback_rms"] = run.feedback_rms;
  c["feedback_peak"] = run.feedback_peak;
  c["torque_peak"] = run.torque_peak;
  if (args.settings.certificate) c["certificate"] = run_certificate_json(t, r, named, floor);
  if (t.schedule && named.name == kScheduleName) {
    const sim::GainScheduleCheck check = sim::check_gain_schedule(run, t.options.dt);
    c["gain_schedule"] = {
        {"kp_floor", t.options.gains.kp}, {"kd_floor", t.options.gains.kd}, {"kp_ceiling", r.comparison->ceiling},
        {"kp_peak", r.comparison->peak_kp}, {"kp_mean", r.comparison->mean_kp}, {"rate", args.settings.gain_rate},
        {"stability_condition_holds", check.holds}, {"epsilon", check.epsilon},
        {"min_eigenvalue", check.min_eigenvalue}, {"max_rise", check.max_rise}, {"violations", check.violations}};
  }
  if (t.changes) c["gap_closed_after_change"] = closed;
  if (!t.segment_starts.empty()) {
    const Eigen::MatrixXd by_segment = sim::gap_closed_by_segment(nominal, run, floor, t.segment_starts);
    const Eigen::MatrixXd rms = sim::segment_rms(run, t.segment_starts);
    nlohmann::json segments = nlohmann::json::array(), rms_segments = nlohmann::json::array();
    for (Eigen::Index i = 0; i < by_segment.rows(); ++i) {
      const Eigen::RowVectorXd closed_row = by_segment.row(i), row = rms.row(i);
      segments.push_back(std::vector<double>(closed_row.data(), closed_row.data() + closed_row.size()));
      rms_segments.push_back(std::vector<double>(row.data(), row.data() + row.size()));
    }
    c["gap_closed_by_segment"] = segments;
    c["rms_by_segment"] = rms_segments;
  }
  if (named.frozen_model || named.learns) c["step_seconds"] = step_seconds_json(run.model_seconds);
  return c;
}

// Every controller by name, with the online and retraining controllers' own entries.
nlohmann::json controllers_json(const TrackArguments& args, const TrackSetup& t, const TrackRuns& r) {
  nlohmann::json controllers = nlohmann::json::object();
  for (const NamedRun& named : r.runs) controllers[named.name] = controller_json(args, t, r, named);
  if (r.online) {
    const bool window = t.online == OnlineMode::window;
    controllers[kOnlineName]["online"] = {
        {"mode", window ? "window" : "sparse"}, {"capacity", window ? t.online_options.capacity : 0},
        {"forgetting", t.online_options.forgetting}, {"trigger", args.settings.online_trigger}, {"added", r.online->added()},
        {"skipped", r.online->skipped()}, {"rejected", r.online->rejected()},
        {"basis_failures", r.online->basis_failures()}, {"window", r.online->size()}};
  }
  if (r.local) {
    const gpcomp::runtime::LocalGp& l = *r.local;
    controllers[kLocalName]["local"] = {
        {"expert_size", t.local_options.expert_size}, {"max_points", t.local_options.max_points},
        {"blend", t.local_options.blend}, {"precision_weights", t.local_options.precision_weights},
        {"overlap", t.local_options.overlap}, {"trigger", args.settings.online_trigger}, {"experts", l.experts()},
        {"points", l.size()}, {"added", l.added()}, {"skipped", l.skipped()}, {"rejected", l.rejected()},
        {"dropped", l.dropped()}, {"splits", l.splits()}, {"pool_bytes", l.pool_bytes()}, {"kept_bytes", l.kept_bytes()}};
  }
  if (r.retraining) {
    controllers[kRetrainName]["retraining"] = {{"every", args.settings.retrain_every}, {"refits", *r.retraining->refits},
                                               {"refit_seconds", *r.retraining->refit_seconds},
                                               {"failure", *r.retraining->failure}};
  }
  return controllers;
}

nlohmann::json track_report(const TrackArguments& args, const TrackSetup& t, const TrackRuns& r) {
  const sim::TrackingOptions& o = t.options;
  nlohmann::json report;
  report["plant"] = args.settings.plant;
  report["reference_amplitude"] = t.amplitude;
  report["duration"] = o.duration;
  report["dt"] = o.dt;
  report["kp"] = o.gains.kp;
  report["kd"] = o.gains.kd;
  report["steady_after"] = o.steady_after;
  report["model"] = args.settings.model;
  report["nominal_model"] = args.settings.urdf.empty() ? std::string("analytic") : args.settings.urdf;
  report["query"] = r.query;
  report["policy"] = t.schedule ? std::string("schedule") : std::string(sim::policy_name(o.policy));
  if (t.changes) {
    report["payload_change"] = {{"time", o.payload_change.time}, {"mass", o.payload_change.mass}, {"settle_time", o.settle_time}};
  }
  if (!t.segment_starts.empty()) {
    report["amplitude_schedule"] = {{"starts", o.reference.schedule.starts}, {"scales", o.reference.schedule.scales},
                                    {"ramp", o.reference.schedule.ramp}};
  }
  report["controllers"] = controllers_json(args, t, r);
  if (r.comparison) {
    const ScheduleComparison& c = *r.comparison;
    report["schedule_comparison"] = {
        {"same_peak_gain", {{"controller", kPeakName}, {"kp", c.peak_kp}}},
        {"same_feedback_effort", {{"controller", c.effort_name}, {"kp", c.effort_kp}, {"matched", c.effort_matched}}},
        {"effort_scan", c.scan}};
  }
  if (const NamedRun* gp = r.find(sim::controller_name(sim::Controller::gp))) {
    const sim::TrackingRun& nominal = r.runs.front().run;
    const sim::TrackingRun& floor = r.runs.back().run;
    nlohmann::json gap = nlohmann::json::array();
    for (std::size_t j = 0; j < gp->run.joints.size(); ++j) {
      gap.push_back(sim::steady_gap_closed(nominal.joints[j], gp->run.joints[j], floor.joints[j]));
    }
    report["steady_gap_closed"] = gap;
    report["predictor_seconds"] = {{"median", percentile(gp->run.model_seconds, 0.5)},
                                   {"max", percentile(gp->run.model_seconds, 1.0)}};
    report["model_failures"] = gp->run.model_failures;
  }
  return report;
}

// ---------------------------------------------------------------- track: text from the report

// The scenario line and the error table, one row per controller (in the order they ran) and joint.
void print_error_table(const nlohmann::json& report, const std::vector<NamedRun>& runs) {
  const bool changes = report.contains("payload_change");
  const bool gp = report.contains("steady_gap_closed");
  std::cout << "gp-sim track " << report["plant"].get<std::string>() << ": " << report["duration"].get<double>()
            << " s at dt = " << report["dt"].get<double>() << ", kp = " << report["kp"].get<double>()
            << ", kd = " << report["kd"].get<double>() << ", reference amplitude "
            << report["reference_amplitude"].get<double>() << ", nominal model " << report["nominal_model"].get<std::string>();
  if (gp) {
    std::cout << ", model " << report["model"].get<std::string>() << " (query " << report["query"].get<std::string>()
              << ", policy " << report["policy"].get<std::string>() << ")";
  }
  if (changes) {
    std::cout << ", payload +" << report["payload_change"]["mass"].get<double>() << " kg at t = "
              << report["payload_change"]["time"].get<double>() << " s";
  }
  std::cout << "\n\n" << std::left << std::setw(19) << "controller" << std::setw(7) << "joint" << std::right
            << std::setw(12) << "rms [rad]" << std::setw(12) << "max" << std::setw(12) << "final" << std::setw(14)
            << "rms t>=1 s";
  if (changes) std::cout << std::setw(16) << "rms [T, T+2)" << std::setw(14) << "rms >= T+2" << std::setw(10) << "closed";
  std::cout << '\n';
  for (const NamedRun& run : runs) {
    const std::string& name = run.name;
    const nlohmann::json& c = report["controllers"][name];
    const nlohmann::json& joints = c["joints"];
    for (std::size_t j = 0; j < joints.size(); ++j) {
      const nlohmann::json& e = joints[j];
      std::cout << std::left << std::setw(19) << name << std::setw(7) << (j + 1) << std::right << std::scientific
                << std::setprecision(3) << std::setw(12) << e["rms"].get<double>() << std::setw(12) << e["max"].get<double>()
                << std::setw(12) << e["final"].get<double>() << std::setw(14) << e["steady_rms"].get<double>();
      if (changes) {
        std::cout << std::setw(16) << e["after_change_rms"].get<double>() << std::setw(14) << e["settled_rms"].get<double>()
                  << std::fixed << std::setprecision(1) << std::setw(8)
                  << 100.0 * c["gap_closed_after_change"][j].get<double>() << " %";
      }
      std::cout << std::defaultfloat << '\n';
    }
  }
}

// --amplitude-schedule: each model controller's gap closed per segment of the schedule, per joint.
void print_segments(const nlohmann::json& report, const std::vector<NamedRun>& runs) {
  if (!report.contains("amplitude_schedule")) return;
  const std::vector<double> starts = report["amplitude_schedule"]["starts"].get<std::vector<double>>();
  const std::vector<double> scales = report["amplitude_schedule"]["scales"].get<std::vector<double>>();
  std::cout << "\ngap closed by segment of the amplitude schedule (joint 1 / 2 / ...):\n" << std::left << std::setw(28) << "controller";
  for (std::size_t i = 0; i < starts.size(); ++i) {
    std::ostringstream head;
    head << "t >= " << starts[i] << " s, x" << scales[i];
    std::cout << std::setw(24) << head.str();
  }
  std::cout << '\n';
  for (const NamedRun& run : runs) {
    if (run.run.controller != sim::Controller::gp) continue;
    std::cout << std::left << std::setw(28) << run.name;
    for (const auto& segment : report["controllers"][run.name]["gap_closed_by_segment"]) {
      std::ostringstream cell;
      cell << std::fixed << std::setprecision(1);
      for (std::size_t j = 0; j < segment.size(); ++j) cell << (j > 0 ? " / " : "") << 100.0 * segment[j].get<double>() << " %";
      std::cout << std::setw(24) << cell.str();
    }
    std::cout << '\n';
  }
  std::cout << std::right;
}

// The online and retraining controllers' lines, and the frozen model's gap closed and step time.
void print_model_lines(const nlohmann::json& report) {
  const nlohmann::json& controllers = report["controllers"];
  if (controllers.contains(kOnlineName)) {
    const nlohmann::json& c = controllers[kOnlineName];
    const nlohmann::json& o = c["online"];
    const std::string mode = o["mode"] == "window" ? "window " + std::to_string(o["capacity"].get<long long>()) : std::string("sparse");
    std::cout << std::setprecision(6) << "\nonline GP: " << mode << ", trigger " << o["trigger"].get<std::string>()
              << ", forgetting " << o["forgetting"].get<double>() << ": " << o["added"].get<long long>() << " points added, "
              << o["skipped"].get<long long>() << " skipped, " << o["rejected"].get<long long>()
              << " rejected; predict + add per step: median " << std::setprecision(3)
              << 1e6 * c["step_seconds"]["median"].get<double>() << " us, p99 " << 1e6 * c["step_seconds"]["p99"].get<double>()
              << " us\n";
  }
  if (controllers.contains(kLocalName)) {
    const nlohmann::json& c = controllers[kLocalName];
    const nlohmann::json& l = c["local"];
    std::cout << std::setprecision(6) << (controllers.contains(kOnlineName) ? "" : "\n") << "local GP: experts of "
              << l["expert_size"].get<long long>() << " points, " << l["max_points"].get<long long>() << " in all, trigger "
              << l["trigger"].get<std::string>() << ": " << l["experts"].get<long long>() << " experts hold "
              << l["points"].get<long long>() << " points; " << l["added"].get<long long>() << " added, "
              << l["skipped"].get<long long>() << " skipped, " << l["rejected"].get<long long>() << " rejected, "
              << l["dropped"].get<long long>() << " dropped; predict + add per step: median " << std::setprecision(3)
              << 1e6 * c["step_seconds"]["median"].get<double>() << " us, p99 " << 1e6 * c["step_seconds"]["p99"].get<double>()
              << " us\n";
  }
  if (controllers.contains(kRetrainName)) {
    const nlohmann::json& t = controllers[kRetrainName]["retraining"];
    const std::string failure = t["failure"].get<std::string>();
    std::cout << "retraining every " << t["every"].get<double>() << " s: " << t["refits"].get<int>() << " refits, "
              << t["refit_seconds"].get<double>() << " s in all" << (failure.empty() ? std::string() : "; last failure: " + failure)
              << '\n';
  }
  if (report.contains("steady_gap_closed")) {
    std::cout << "\nsteady-state gap closed:";
    for (const auto& g : report["steady_gap_closed"]) std::cout << ' ' << std::fixed << std::setprecision(2) << 100.0 * g.get<double>() << " %";
    std::cout << std::defaultfloat << "\npredictor time per step: median " << std::setprecision(3)
              << 1e6 * report["predictor_seconds"]["median"].get<double>() << " us, max "
              << 1e6 * report["predictor_seconds"]["max"].get<double>() << " us\n";
  }
}

int run_track(const TrackArguments& args) {
  TrackSetup setup = gpcomp::options::plan_tracking(args.settings);
  const TrackRuns runs = run_controllers(args, setup);
  if (!args.trace.empty()) write_trace(args.trace, runs.runs);
  const nlohmann::json report = track_report(args, setup, runs);
  if (args.json) {
    std::cout << report.dump(2) << '\n';
    return 0;
  }
  print_error_table(report, runs.runs);
  print_segments(report, runs.runs);
  if (args.settings.certificate) print_certificates(report);
  if (runs.comparison) print_schedule(report, kScheduleName);
  print_model_lines(report);
  return 0;
}

// ---------------------------------------------------------------- chain

struct ChainArguments {
  gpcomp::tools::ChainDatasetOptions options;
  std::string out;
  std::string urdf_out;
  bool quiet = false;
  bool json = false;
  int threads = 0;
};

CLI::App* add_chain_command(CLI::App& app, ChainArguments& args) {
  CLI::App* command = app.add_subcommand(
      "chain", "Write a large synthetic residual data set of an n-link planar chain (URDF + KDL; see chain_dataset.hpp)");
  command->add_option("--links", args.options.links, "Number of links")->capture_default_str()->check(CLI::Range(1, 20));
  command->add_option("--rows", args.options.rows, "Rows (samples of the trajectory)")->capture_default_str()->check(CLI::PositiveNumber);
  command->add_option("--rate", args.options.rate, "Sampling rate [Hz]")->capture_default_str()->check(number_at_least_zero(false));
  command->add_option("--noise", args.options.noise, "Residual noise standard deviation [N m]")->capture_default_str()->check(number_at_least_zero(true));
  command->add_option("--noise-correlation", args.options.noise_correlation,
                      "Correlation time TAU of the noise [s]: correlation exp(-|t - t'| / TAU), as in a densely logged "
                      "robot's residual; 0: white")
      ->capture_default_str()
      ->check(number_at_least_zero(true));
  command->add_option("--ripple", args.options.ripple,
                      "Amplitude A of a torque A sin(3 q_i) on every joint [N m], which the nominal model's rigid-body "
                      "and friction terms cannot hold (a gear's ripple); 0: none")
      ->capture_default_str()
      ->check(number_at_least_zero(true));
  gpcomp::tools::add_seed_option(*command, args.options.seed, "the trajectory and the noise")->check(non_negative_integer());
  command->add_option("--urdf", args.options.urdf,
                      "This robot instead of the planar chain: its URDF (root to the only leaf), 8 % heavier and tilted 2 deg in truth")
      ->excludes(command->get_option("--links"));
  add_data_set_flags(*command, args.out, args.quiet, args.json, args.threads);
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
          << (o.noise_correlation > 0.0 ? " --noise-correlation " + gpcomp::table::shortest_number(o.noise_correlation) : std::string())
          << (o.ripple > 0.0 ? " --ripple " + gpcomp::table::shortest_number(o.ripple) : std::string())
          << " --seed " << o.seed;
  gpcomp::tools::require_out_for_json(args.json, args.out);
  const std::string csv = gpcomp::tools::chain_dataset_csv(o, command.str());
  // Both texts are made before either file is written; each file is written atomically.
  const std::string urdf = args.urdf_out.empty() ? std::string() : nominal_chain_urdf(o);
  if (!args.urdf_out.empty()) gpcomp::runtime::write_file_atomically(args.urdf_out, urdf);
  gpcomp::tools::write_out(args.out, csv);
  if (args.json) {
    const std::size_t header = csv.find('\n') + 1;  // after the command line
    const std::string names = csv.substr(header, csv.find('\n', header) - header);
    std::cout << data_set_json("chain", command.str(), static_cast<Eigen::Index>(o.rows), gpcomp::train::split_names(names),
                               args.out).dump(2) << '\n';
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
