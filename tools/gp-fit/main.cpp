// gp-fit: fits one GP per output by maximising the log marginal likelihood (or the leave-one-out
// log predictive probability, --objective loo) and writes a frozen model file. With no arguments
// it fits the bundled pendulum dataset.
//
//   gp-fit [--data FILE] [--inputs a,b,c] [--outputs r1,r2] [--kernel SPEC] [--objective lml|loo]
//          [--method auto|exact|sod|fitc|vfe] [--inducing M] [--inducing-init kmeans|random]
//          [--subset random|greedy] [--optimize-inducing] [--block-rows B] [--optimizer NAME]
//          [--restarts R] [--seed S] [--threads T] [--max-iters N] [--bounds name=lo:hi,...]
//          [--prior name=lognormal:mu:sigma|gamma:k:rate,...] [--init FILE|name=value,...]
//          [--out MODEL] [--no-variance] [--json] [--quiet]
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>
#include <string>
#include <thread>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "gpcomp/dataset.hpp"
#include "gpcomp/fit.hpp"
#include "gpcomp/runtime/error.hpp"
#include "gpcomp/runtime/model_io.hpp"
#include "gpcomp/runtime/sha256.hpp"
#include "gpcomp/runtime/version.hpp"

#include "common/bundled_data.hpp"
#include "common/cli_main.hpp"

namespace {

using gpcomp::Error;
using gpcomp::ErrorCode;
using nlohmann::json;

using gpcomp::tools::default_dataset;

// "name=value,name=value" -> pairs; names are GP parameter names, which contain no ',' or '='.
std::vector<std::pair<std::string, std::string>> split_assignments(const std::string& text, const char* option) {
  std::vector<std::pair<std::string, std::string>> pairs;
  std::stringstream items(text);
  for (std::string item; std::getline(items, item, ',');) {
    const std::size_t eq = item.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == item.size()) {
      throw Error(ErrorCode::usage, std::string(option) + ": expected name=value, got '" + item + "'");
    }
    pairs.emplace_back(item.substr(0, eq), item.substr(eq + 1));
  }
  return pairs;
}

double parse_number(const std::string& text, const std::string& what) {
  double value = 0.0;
  std::size_t used = 0;
  try {
    value = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || !std::isfinite(value)) throw Error(ErrorCode::bad_parameter, what + ": '" + text + "' is not a number");
  return value;
}

std::map<std::string, gpcomp::ParameterBounds> parse_bounds(const std::string& text) {
  std::map<std::string, gpcomp::ParameterBounds> bounds;
  for (const auto& [name, range] : split_assignments(text, "--bounds")) {
    const std::size_t colon = range.find(':');
    if (colon == std::string::npos) throw Error(ErrorCode::bad_parameter, "--bounds " + name + ": expected lo:hi, got '" + range + "'");
    const double lo = parse_number(range.substr(0, colon), "--bounds " + name);
    const double hi = parse_number(range.substr(colon + 1), "--bounds " + name);
    if (!(lo > 0.0 && hi > lo)) throw Error(ErrorCode::bad_parameter, "--bounds " + name + ": need 0 < lo < hi, got " + range);
    bounds[name] = {lo, hi};
  }
  return bounds;
}

std::map<std::string, gpcomp::Prior> parse_priors(const std::string& text) {
  std::map<std::string, gpcomp::Prior> priors;
  for (const auto& [name, spec] : split_assignments(text, "--prior")) {
    try {
      priors[name] = gpcomp::parse_prior(spec);
    } catch (const Error& e) {
      throw Error(e.code(), "--prior " + name + ": " + e.what());
    }
  }
  return priors;
}

// name=value,... or a JSON file holding {"name": value, ...} (natural units).
std::map<std::string, double> parse_init(const std::string& text) {
  std::map<std::string, double> values;
  if (text.find('=') != std::string::npos) {
    for (const auto& [name, value] : split_assignments(text, "--init")) values[name] = parse_number(value, "--init " + name);
    return values;
  }
  std::ifstream in(text);
  if (!in) throw Error(ErrorCode::file_not_found, "--init " + text + ": cannot open file");
  json document;
  try {
    document = json::parse(in);
  } catch (const json::parse_error& e) {
    throw Error(ErrorCode::bad_parameter, "--init " + text + ": not valid JSON (" + e.what() + ")");
  }
  if (!document.is_object()) throw Error(ErrorCode::bad_parameter, "--init " + text + ": expected an object {\"name\": value}");
  for (const auto& [name, value] : document.items()) {
    if (!value.is_number()) throw Error(ErrorCode::bad_parameter, "--init " + text + ": '" + name + "' is not a number");
    values[name] = value.get<double>();
  }
  return values;
}

struct Arguments {
  std::string data;
  std::string inputs = "q,dq,ddq";
  std::string outputs = "residual";
  std::string kernel = "se_ard";
  std::string objective = "lml";
  std::string method = "auto";
  long inducing = 0;
  std::string inducing_init = "kmeans";
  std::string subset = "random";
  bool optimize_inducing = false;
  long block_rows = 256;
  std::string optimizer = "nlopt:lbfgs";
  int restarts = 3;
  std::uint64_t seed = 0;
  int threads = 0;
  int max_iters = 1000;
  std::string bounds, prior, init;
  std::string out = "model.json";
  bool no_variance = false;
  bool json_output = false;
  bool quiet = false;
};

json report_json(const gpcomp::OutputFitReport& r, const std::string& optimizer) {
  json hyper = json::object();
  for (std::size_t i = 0; i < r.parameter_names.size(); ++i) {
    hyper[r.parameter_names[i]] = std::exp(r.log_parameters[static_cast<Eigen::Index>(i)]);
  }
  json starts = json::array();
  for (const gpcomp::StartReport& s : r.starts) {
    starts.push_back({{"start", s.start}, {"ok", s.ok}, {"log_marginal_likelihood", s.log_marginal_likelihood},
                      {"loo_log_probability", s.loo_log_probability}, {"objective", s.objective}, {"iterations", s.iterations}, {"evaluations", s.evaluations},
                      {"stop_reason", s.stop_reason}});
  }
  return {{"name", r.output},
          {"hyperparameters", std::move(hyper)},
          {"log_marginal_likelihood", r.log_marginal_likelihood},
          {"loo_log_probability", r.loo_log_probability},
          {"log_prior", r.log_prior},
          {"iterations", r.iterations},
          {"evaluations", r.evaluations},
          {"optimizer", optimizer},
          {"stop_reason", r.stop_reason},
          {"hit_iteration_limit", r.hit_iteration_limit},
          {"bound_hits", r.bound_hits},
          {"jitter", r.jitter},
          {"fit_seconds", r.seconds},
          {"best_start", r.best_start},
          {"starts", std::move(starts)}};
}

int run(const Arguments& args) {
  const std::string data_path = args.data.empty() ? default_dataset() : args.data;
  const gpcomp::Dataset data =
      gpcomp::load_dataset(data_path, gpcomp::split_names(args.inputs), gpcomp::split_names(args.outputs));

  gpcomp::FitOptions options;
  options.kernel = args.kernel;
  options.objective = gpcomp::objective_from_name(args.objective);
  options.optimizer.name = args.optimizer;
  options.optimizer.max_iterations = args.max_iters;
  options.restarts = args.restarts;
  options.seed = args.seed;
  options.threads = args.threads > 0 ? args.threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  if (!args.bounds.empty()) options.bounds = parse_bounds(args.bounds);
  if (!args.prior.empty()) options.priors = parse_priors(args.prior);
  if (!args.init.empty()) options.initial_values = parse_init(args.init);
  options.keep_variance = !args.no_variance;
  options.method = gpcomp::method_from_name(args.method);
  options.inducing = args.inducing;
  options.inducing_init = gpcomp::inducing_init_from_name(args.inducing_init);
  options.subset = gpcomp::subset_from_name(args.subset);
  options.optimize_inducing = args.optimize_inducing;
  options.block_rows = args.block_rows;

  const bool show_progress = !args.quiet && ::isatty(STDERR_FILENO) == 1;
  if (show_progress) {
    const bool loo = options.objective == gpcomp::FitOptions::Objective::loo;
    options.progress = [loo](const gpcomp::FitProgress& p) {
      std::fprintf(stderr, "\r\033[K%s: start %d/%d, %d evaluations, %s %.6g, best %.6g, %.1f s", p.output_name.c_str(),
                   p.start + 1, p.starts, p.evaluations, loo ? "LOO" : "LML",
                   loo ? p.loo_log_probability : p.log_marginal_likelihood, p.best_objective, p.elapsed_seconds);
      if (p.event == gpcomp::FitProgress::Event::start_finished && p.start + 1 == p.starts) std::fputc('\n', stderr);
      std::fflush(stderr);
    };
  }

  const gpcomp::FitResult fit = gpcomp::fit_gp(data, options);
  if (!fit.method_reason.empty() && !args.json_output) std::cerr << "gp-fit: method " << fit.method_reason << '\n';
  gpcomp::Model model = fit.model;
  model.provenance["dataset"] = {{"source", data_path},
                                 {"sha256", gpcomp::sha256_file_hex(data_path)},
                                 {"rows", data.rows()},
                                 {"inputs", data.input_names},
                                 {"outputs", data.output_names}};
  model.provenance["tool"] = std::string("gp-fit ") + gpcomp::version();
  gpcomp::save_model(model, args.out);

  std::vector<std::string> warnings;
  for (const gpcomp::OutputFitReport& r : fit.outputs) {
    for (const std::string& hit : r.bound_hits) {
      warnings.push_back(r.output + ": " + hit + " bound reached; widen it with --bounds if that is not intended");
    }
    if (r.hit_iteration_limit) warnings.push_back(r.output + ": the optimiser stopped on its iteration limit (--max-iters)");
    if (r.jitter > 0.0) {
      std::ostringstream w;
      w << r.output << ": Cholesky needed a diagonal jitter of " << r.jitter;
      warnings.push_back(w.str());
    }
  }
  for (const std::string& w : warnings) std::cerr << "gp-fit: warning: " << w << '\n';

  if (args.json_output) {
    json outputs = json::array();
    for (const gpcomp::OutputFitReport& r : fit.outputs) outputs.push_back(report_json(r, options.optimizer.name));
    const json summary = {{"tool", "gp-fit"}, {"version", gpcomp::version()}, {"data", data_path},
                          {"rows", data.rows()}, {"inputs", data.input_names}, {"kernel", model.outputs[0].kernel.spec()},
                          {"objective", gpcomp::objective_name(options.objective)},
                          {"method", fit.method}, {"method_reason", fit.method_reason}, {"inducing", fit.inducing},
                          {"optimizer", options.optimizer.name}, {"restarts", options.restarts}, {"seed", options.seed},
                          {"threads", options.threads}, {"model", args.out}, {"seconds", fit.seconds},
                          {"outputs", std::move(outputs)}, {"warnings", warnings}};
    std::cout << summary.dump(2) << '\n';
  } else {
    const bool sparse = fit.method == "fitc" || fit.method == "vfe";
    std::cout << "gp-fit: " << data.rows() << " rows of " << data_path << ", kernel " << model.outputs[0].kernel.spec()
              << ", method " << fit.method;
    if (fit.inducing > 0) std::cout << (sparse ? " (M = " : " (subset of ") << fit.inducing << (sparse ? ")" : " rows)");
    std::cout << ", objective " << (sparse ? fit.method : gpcomp::objective_name(options.objective)) << ", "
              << options.optimizer.name << ", "
              << options.restarts << " restarts, " << std::fixed
              << std::setprecision(3) << fit.seconds << " s -> " << args.out << "\n";
    for (const gpcomp::OutputFitReport& r : fit.outputs) {
      std::cout << "\noutput " << r.output << ": " << (sparse ? (fit.method == "vfe" ? "VFE bound " : "FITC LML ") : "LML ")
                << std::setprecision(6) << r.log_marginal_likelihood;
      if (!sparse) std::cout << ", LOO " << r.loo_log_probability;
      std::cout << " (best of " << r.starts.size() << " starts: #" << r.best_start
                << "), " << r.iterations
                << " iterations, " << r.evaluations << " evaluations, " << std::setprecision(3) << r.seconds << " s\n"
                << "  stop: " << r.stop_reason << "\n";
      std::cout << "  " << std::left << std::setw(28) << "hyperparameter" << "value (standardised units)\n";
      for (std::size_t i = 0; i < r.parameter_names.size(); ++i) {
        std::cout << "  " << std::setw(28) << r.parameter_names[i] << std::scientific << std::setprecision(6)
                  << std::exp(r.log_parameters[static_cast<Eigen::Index>(i)]) << std::fixed << '\n';
      }
      std::cout << std::right;
    }
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Arguments args;
  CLI::App app{"gp-fit: fit Gaussian-process residual models by maximising the log marginal likelihood\n"
               "(or the leave-one-out log predictive probability, --objective loo).\n"
               "With no arguments, fits the bundled pendulum dataset (inputs q,dq,ddq, output residual)."};
  app.add_option("--data", args.data, "CSV file with a header row (default: the bundled datasets/pendulum.csv)");
  app.add_option("--inputs", args.inputs, "Input columns, comma-separated")->capture_default_str();
  app.add_option("--outputs", args.outputs, "Output columns, comma-separated; one GP each")->capture_default_str();
  app.add_option("--kernel", args.kernel, "Kernel spec, e.g. se_ard, 'matern52_ard + linear', 'se_ard * linear'")
      ->capture_default_str();
  app.add_option("--objective", args.objective,
                 "What to maximise: lml (log marginal likelihood) or loo (leave-one-out log predictive "
                 "probability, R&W 5.4.2; about twice the cost per evaluation). Reports give both")
      ->capture_default_str()->check(CLI::IsMember({"lml", "loo"}));
  app.add_option("--method", args.method,
                 "exact GP, sod (exact GP on --inducing rows), fitc or vfe (sparse, --inducing inducing inputs); "
                 "auto: exact up to 5000 rows, vfe beyond")
      ->capture_default_str();
  app.add_option("--inducing", args.inducing, "M: inducing inputs (fitc, vfe; default 512) or subset rows (sod; default 2000)");
  app.add_option("--inducing-init", args.inducing_init, "Inducing inputs from kmeans (k-means++ and Lloyd steps) or random rows")
      ->capture_default_str();
  app.add_option("--subset", args.subset, "sod rows: random, or greedy (farthest-point: covers the input region evenly)")
      ->capture_default_str();
  app.add_flag("--optimize-inducing", args.optimize_inducing, "fitc / vfe: optimise the inducing inputs with the hyperparameters");
  app.add_option("--block-rows", args.block_rows, "fitc / vfe: rows per block of the sufficient statistics")->capture_default_str();
  app.add_option("--optimizer", args.optimizer,
                 "nlopt:lbfgs, nlopt:slsqp, nlopt:mma, nlopt:tnewton, nlopt:bobyqa, ceres:lbfgs, ceres:bfgs, none")
      ->capture_default_str();
  app.add_option("--restarts", args.restarts, "Random restarts after the data-driven start")
      ->capture_default_str()->check(CLI::NonNegativeNumber);
  app.add_option("--seed", args.seed, "Seed of the restart draws")->capture_default_str();
  app.add_option("--threads", args.threads, "Threads for concurrent restarts (0: all cores)")
      ->capture_default_str()->check(CLI::NonNegativeNumber);
  app.add_option("--max-iters", args.max_iters, "Iteration limit per start (NLopt: evaluations)")
      ->capture_default_str()->check(CLI::PositiveNumber);
  app.add_option("--bounds", args.bounds, "Bounds in natural units: name=lo:hi,... (e.g. noise_variance=1e-6:1)");
  app.add_option("--prior", args.prior, "Priors (MAP): name=lognormal:MU:SIGMA or name=gamma:SHAPE:RATE,...");
  app.add_option("--init", args.init, "Initial values: name=value,... or a JSON file {\"name\": value}");
  app.add_option("--out", args.out, "Model file to write (.json, or .cbor for CBOR)")->capture_default_str();
  app.add_flag("--no-variance", args.no_variance, "Omit the Cholesky factors (the model then predicts means only)");
  app.add_flag("--json", args.json_output, "Print one JSON object instead of the summary table");
  app.add_flag("--quiet", args.quiet, "No progress on stderr");
  return gpcomp::tools::run_command_line(app, "gp-fit", argc, argv, [&] { return run(args); });
}
