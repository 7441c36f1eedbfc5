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

#include "gpcomp/train/dataset.hpp"
#include "gpcomp/train/fit.hpp"
#include "gpcomp/train/fit_report.hpp"
#include "gpcomp/runtime/error.hpp"
#include "gpcomp/runtime/model_io.hpp"
#include "gpcomp/runtime/sha256.hpp"
#include "gpcomp/runtime/version.hpp"
#include "gpcomp/train/threads.hpp"

#include "common/bundled_data.hpp"
#include "common/cli_main.hpp"
#include "common/fit_flags.hpp"

namespace {

using gpcomp::Error;
using gpcomp::ErrorCode;
using nlohmann::json;

using gpcomp::tools::default_dataset;

struct Arguments {
  std::string data;
  std::string inputs = "q,dq,ddq";
  std::string outputs = "residual";
  std::string kernel = "se_ard";
  gpcomp::tools::FitFlags fit;  // restarts 3
  int threads = 0;
  std::string out = "model.json";
  std::string command_line;
  bool no_variance = false;
  bool json_output = false;
  bool quiet = false;
};

int run(const Arguments& args) {
  const std::string data_path = args.data.empty() ? default_dataset() : args.data;
  const gpcomp::train::Dataset data =
      gpcomp::train::load_dataset(data_path, gpcomp::train::split_names(args.inputs), gpcomp::train::split_names(args.outputs));

  gpcomp::train::FitOptions options = gpcomp::tools::to_fit_options(args.fit);
  options.kernel = args.kernel;
  options.threads = args.threads;
  options.keep_variance = !args.no_variance;

  const bool show_progress = !args.quiet && ::isatty(STDERR_FILENO) == 1;
  if (show_progress) {
    const bool loo = options.objective == gpcomp::train::FitOptions::Objective::loo;
    options.progress = [loo](const gpcomp::train::FitProgress& p) {
      std::fprintf(stderr, "\r\033[K%s: start %d/%d, %d evaluations, %s %.6g, best %.6g, %.1f s", p.output_name.c_str(),
                   p.start + 1, p.starts, p.evaluations, loo ? "LOO" : "LML",
                   loo ? p.loo_log_probability : p.log_marginal_likelihood, p.best_objective, p.elapsed_seconds);
      if (p.event == gpcomp::train::FitProgress::Event::start_finished && p.start + 1 == p.starts) std::fputc('\n', stderr);
      std::fflush(stderr);
    };
  }

  const gpcomp::train::FitResult fit = gpcomp::train::fit_gp(data, options);
  if (!fit.method_reason.empty() && !args.json_output) std::cerr << "gp-fit: method " << fit.method_reason << '\n';
  gpcomp::Model model = fit.model;
  // What only the tool knows; fit_gp wrote the rest.
  model.provenance.tool = std::string("gp-fit ") + gpcomp::version();
  model.provenance.command_line = args.command_line;
  model.provenance.dataset.sha256 = gpcomp::sha256_file_hex(data_path);
  gpcomp::save_model(model, args.out);

  std::vector<std::string> warnings = gpcomp::train::fit_warnings(fit);
  for (std::string& w : warnings) w = gpcomp::tools::with_flag_names(w);
  for (const std::string& w : warnings) std::cerr << "gp-fit: warning: " << w << '\n';

  if (args.json_output) {
    json summary = gpcomp::train::fit_report_to_json(fit, options);
    summary["tool"] = "gp-fit";
    summary["version"] = gpcomp::version();
    summary["data"] = data_path;
    summary["threads"] = gpcomp::train::resolve_threads(options.threads);
    summary["model"] = args.out;
    summary["warnings"] = warnings;
    std::cout << summary.dump(2) << '\n';
  } else {
    const bool sparse = gpcomp::is_sparse(fit.method);
    const std::string method = gpcomp::method_name(fit.method);
    std::cout << "gp-fit: " << data.rows() << " rows of " << data_path << ", kernel " << model.outputs[0].kernel.spec()
              << ", method " << method;
    if (fit.inducing > 0) std::cout << (sparse ? " (M = " : " (subset of ") << fit.inducing << (sparse ? ")" : " rows)");
    std::cout << ", objective " << (sparse ? method : std::string(gpcomp::train::objective_name(options.objective))) << ", "
              << options.optimizer.name << ", "
              << options.restarts << " restarts, " << std::fixed
              << std::setprecision(3) << fit.seconds << " s -> " << args.out << "\n";
    for (const gpcomp::train::OutputFitReport& r : fit.outputs) {
      std::cout << "\noutput " << r.output << ": " << (sparse ? (fit.method == gpcomp::ModelMethod::vfe ? "VFE bound " : "FITC LML ") : "LML ")
                << std::setprecision(6) << r.log_marginal_likelihood;
      if (!sparse && std::isfinite(r.loo_log_probability)) std::cout << ", LOO " << r.loo_log_probability;
      std::cout << " (best of " << r.starts.size() << " starts: #" << r.best_start
                << "), " << r.iterations
                << " iterations, " << r.evaluations << " evaluations, " << std::setprecision(3) << r.seconds << " s\n"
                << "  stop: " << r.stop_reason << "\n";
      const auto list = [](const std::vector<std::string>& names) {
        std::string text;
        for (const std::string& n : names) text.append(text.empty() ? "" : ", ").append(n);
        return text;
      };
      if (!r.inputs_without_effect.empty()) {
        std::cout << "  inputs with no effect on " << r.output << " (ARD switched them off): " << list(r.inputs_without_effect) << '\n';
      }
      if (!r.inputs_nearly_linear.empty()) {
        std::cout << "  inputs acting nearly linearly on " << r.output << " (length scale on or near its upper bound, large signal variance): "
                  << list(r.inputs_nearly_linear) << "; a '+ linear' kernel term models that directly\n";
      }
      std::cout << "  " << std::left << std::setw(28) << "hyperparameter" << "value (standardised units)\n";
      for (std::size_t i = 0; i < r.parameter_names.size(); ++i) {
        std::cout << "  " << std::setw(28) << r.parameter_names[i] << std::scientific << std::setprecision(6)
                  << std::exp(r.log_parameters[static_cast<Eigen::Index>(i)]) << std::fixed << '\n';
      }
      if (!r.basis_names.empty()) {
        std::cout << "  " << std::setw(28) << "basis column" << "beta mean +- sd (" << r.basis_units << " units"
                  << (r.basis_units == "physical" ? ": correction to the base parameter)\n" : ")\n");
        for (std::size_t i = 0; i < r.basis_names.size(); ++i) {
          const auto k = static_cast<Eigen::Index>(i);
          std::cout << "  " << std::setw(28) << r.basis_names[i] << std::scientific << std::setprecision(4)
                    << r.basis_mean[k] << " +- " << r.basis_sd[k] << std::fixed << '\n';
        }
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
  gpcomp::tools::add_fit_flags(app, args.fit);
  app.add_option("--threads", args.threads, "Threads for concurrent restarts (0: all cores)")
      ->capture_default_str()->check(CLI::NonNegativeNumber);
  app.add_option("--out", args.out, "Model file to write (.json, or .cbor for CBOR)")->capture_default_str();
  app.add_flag("--no-variance", args.no_variance, "Omit the Cholesky factors (the model then predicts means only)");
  app.add_flag("--json", args.json_output, "Print one JSON object instead of the summary table");
  app.add_flag("--quiet", args.quiet, "No progress on stderr");
  args.command_line = gpcomp::tools::command_line(argc, argv);
  return gpcomp::tools::run_command_line(app, "gp-fit", argc, argv,
                                         [&] { return gpcomp::tools::with_flag_names([&] { return run(args); }); });
}
