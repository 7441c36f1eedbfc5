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
//   mpirun -np K gp-fit --method vfe|fitc ...   (built with GPCOMP_MPI: the rows split over K
//          processes, the same model file as one process writes)
#include <sys/resource.h>
#include <unistd.h>

#include <chrono>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <ctime>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <optional>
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
#include "common/mpi_launch.hpp"

namespace {

using gpcomp::Error;
using gpcomp::ErrorCode;
using gpcomp::tools::MpiJob;
using nlohmann::json;

using gpcomp::tools::default_dataset;

struct Arguments {
  std::string data;
  std::string inputs = "q,dq,ddq";
  std::string outputs = "residual";
  std::string kernel = "se_ard";
  gpcomp::options::FitSettings fit;  // restarts 3
  int threads = 0;
  std::string out = "model.json";
  std::string command_line;
  bool no_variance = false;
  bool json_output = false;
  bool quiet = false;
};


double peak_memory_mib() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;  // kilobytes on Linux
}

// mpi: the job's processes under mpirun, else nullptr (one process, no MPI).
int run(const Arguments& args, const MpiJob* mpi) {
#ifndef GPCOMP_WITH_MPI
  if (const int k = gpcomp::tools::launched_processes(); k > 1) {
    throw Error(ErrorCode::usage, "this gp-fit was built without MPI (cmake -DGPCOMP_MPI=ON) and would run " +
                                      std::to_string(k) + " whole fits under mpirun; run it as one process");
  }
#endif
  const gpcomp::train::RowSplit& split = [&]() -> const gpcomp::train::RowSplit& {
#ifdef GPCOMP_WITH_MPI
    if (mpi) return *mpi;
#endif
    return gpcomp::train::single_process();
  }();
  const int processes = split.processes();
  const bool speaks = split.process() == 0;  // only the first process prints and writes
  const std::string data_path = args.data.empty() ? default_dataset() : args.data;
  std::string fitted_at;
  gpcomp::train::FitOptions options;
  const auto setup = [&] {
    fitted_at = gpcomp::tools::fixed_fitted_at();
    options = gpcomp::options::to_fit_options(args.fit);
    options.kernel = args.kernel;
    options.threads = args.threads;
    options.keep_variance = !args.no_variance;
    gpcomp::train::check_split_options(options, processes);  // before any file is read
  };
  const auto inputs = gpcomp::train::split_names(args.inputs), outputs = gpcomp::train::split_names(args.outputs);
  gpcomp::train::Dataset data;
#ifdef GPCOMP_WITH_MPI
  if (mpi) {
    mpi->agree(setup);  // the same on every process; agreed, so it is reported once
  } else {
    setup();
  }
  if (processes > 1) {
    // Cores shared by this machine's processes (the result does not depend on it).
    if (options.threads == 0) {
      options.threads = std::max(1, static_cast<int>(std::thread::hardware_concurrency()) / mpi->processes_on_this_machine());
    }
    data = gpcomp::tools::read_split_dataset(data_path, inputs, outputs, options.block_rows, *mpi);
  } else {
    data = gpcomp::train::load_dataset(data_path, inputs, outputs);
  }
#else
  setup();
  data = gpcomp::train::load_dataset(data_path, inputs, outputs);
#endif

  const bool show_progress = speaks && !args.quiet && ::isatty(STDERR_FILENO) == 1;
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

  gpcomp::train::FitResult fit;
#ifdef GPCOMP_WITH_MPI
  if (processes > 1) {
    fit = gpcomp::train::fit_gp(data, options, split);
  } else {
    fit = gpcomp::train::fit_gp(data, options);
  }
  const std::uint64_t bytes = mpi ? mpi->group_sum_bytes() : 0, all_bytes = mpi ? mpi->bytes_moved() : 0;
  std::vector<double> memory(static_cast<std::size_t>(processes));
  const double mine = peak_memory_mib();
  if (mpi) {
    MPI_Gather(&mine, 1, MPI_DOUBLE, memory.data(), 1, MPI_DOUBLE, 0, mpi->comm());
  } else {
    memory[0] = mine;
  }
#else
  (void)mpi;
  fit = gpcomp::train::fit_gp(data, options);
  const std::uint64_t bytes = 0, all_bytes = 0;
  const std::vector<double> memory{peak_memory_mib()};
#endif
  if (!speaks) return 0;
  long long evaluations = 0;
  for (const gpcomp::train::OutputFitReport& r : fit.outputs) evaluations += r.evaluations;
  const double bytes_per_evaluation = evaluations > 0 ? static_cast<double>(bytes) / static_cast<double>(evaluations) : 0.0;
  if (!fit.method_reason.empty() && !args.json_output) std::cerr << "gp-fit: method " << fit.method_reason << '\n';
  if (processes > 1 && !args.json_output) {
    std::cerr << "gp-fit: " << processes << " processes; peak memory per process";
    for (const double m : memory) std::cerr << ' ' << std::fixed << std::setprecision(0) << m;
    std::cerr << " MiB; process 0 moved " << std::setprecision(3) << bytes_per_evaluation / 1048576.0
              << " MiB per objective evaluation in group sums, " << static_cast<double>(all_bytes) / 1048576.0
              << " MiB in all\n";
  }
  gpcomp::Model model = fit.model;
  // What only the tool knows; fit_gp wrote the rest.
  model.provenance.tool = std::string("gp-fit ") + gpcomp::version();
  model.provenance.command_line = args.command_line;
  model.provenance.dataset.sha256 = gpcomp::sha256_file_hex(data_path);
  if (!fitted_at.empty()) model.provenance.fitted_at = fitted_at;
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
    summary["processes"] = processes;
    summary["peak_memory_mib"] = memory;
    if (processes > 1) {
      summary["bytes_per_evaluation"] = bytes_per_evaluation;  // process 0's, in group sums
      summary["bytes_moved"] = all_bytes;                      // process 0's, everything
    }
    summary["model"] = args.out;
    summary["warnings"] = warnings;
    std::cout << summary.dump(2) << '\n';
  } else {
    const bool sparse = gpcomp::is_sparse(fit.method);
    const std::string method = gpcomp::method_name(fit.method);
    std::cout << "gp-fit: " << model.provenance.dataset.rows << " rows of " << data_path << ", kernel " << model.outputs[0].kernel.spec()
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
  const gpcomp::tools::LaunchedJob launched(&argc, &argv);  // MPI only when mpirun started us
  const MpiJob* mpi = launched.get();
  const auto run_job = [&] { return gpcomp::tools::run_in_this_job("gp-fit", mpi, [&] { return run(args, mpi); }); };
  return gpcomp::tools::run_command_line(
      app, "gp-fit", argc, argv, [&] { return gpcomp::tools::with_flag_names(run_job); }, !mpi || mpi->process() == 0);
}
