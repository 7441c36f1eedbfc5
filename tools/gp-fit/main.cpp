// gp-fit: fits one GP per output by maximising the log marginal likelihood (or the leave-one-out
// log predictive probability, --objective loo) and writes a frozen model file. With no arguments
// it fits the bundled pendulum dataset.
//
//   gp-fit [--data FILE] [--inputs a,b,c] [--outputs r1,r2] [--time auto|none|COL] [--run COL]
//          [--thin auto|none|SECONDS] [--select blocked:K|none]
//          [--kernel SPEC] [--objective lml|loo]
//          [--method auto|exact|sod|fitc|vfe] [--inducing M] [--inducing-init kmeans|random]
//          [--subset random|greedy] [--optimize-inducing] [--block-rows B] [--optimizer NAME]
//          [--restarts R] [--seed S] [--threads T] [--max-iters N] [--bounds name=lo:hi,...]
//          [--prior name=lognormal:mu:sigma|gamma:k:rate,...] [--init FILE|name=value,...]
//          [--out MODEL] [--no-variance] [--json] [--quiet] [--version]   (docs/reference/conventions.md)
//   mpirun -np K gp-fit --method vfe|fitc ...   (built with GPCOMP_MPI: the rows split over K
//          processes, the same model file as one process writes)
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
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
#include "gpcomp/train/series_fit.hpp"
#include "gpcomp/options/series_settings.hpp"
#include "gpcomp/runtime/error.hpp"
#include "gpcomp/table/csv.hpp"
#include "gpcomp/table/table.hpp"
#include "gpcomp/runtime/model_io.hpp"
#include "gpcomp/runtime/sha256.hpp"
#include "gpcomp/runtime/version.hpp"
#include "gpcomp/train/threads.hpp"

#include "common/bundled_data.hpp"
#include "common/cli_main.hpp"
#include "common/conventions.hpp"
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
  std::string inputs = "q_1,dq_1,ddq_1";
  std::string outputs = "residual_1";
  gpcomp::options::SeriesSettings series;  // time, run, thin, select
  std::string kernel = "se_ard";
  gpcomp::options::FitSettings fit;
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

// ---------------------------------------------------------------- stages of a fit
// run: prepare (options, data) -> fit (and what the processes used) -> save the model -> the JSON
// summary or the text one.

// What the fit starts from: the same on every process.
struct FitJob {
  const gpcomp::train::RowSplit* split = nullptr;
  int processes = 1;
  bool speaks = true;  // only the first process prints and writes
  std::string data_path;
  std::string fitted_at;
  gpcomp::train::FitOptions options;
  gpcomp::train::SeriesFitOptions series;
  gpcomp::train::Dataset data;
};

// What the fit gives beside the model: the cost of the processes' exchange and their memory.
struct FitOutcome {
  gpcomp::train::FitResult fit;
  gpcomp::train::SeriesFitResult series;  // one process: the thinning and selection (series.fit is moved to fit)
  std::uint64_t group_sum_bytes = 0;  // process 0's, in group sums
  std::uint64_t all_bytes = 0;        // process 0's, everything
  std::vector<double> peak_memory_mib;  // per process
  double bytes_per_evaluation = 0.0;
};

const gpcomp::train::RowSplit& row_split(const MpiJob* mpi) {
#ifdef GPCOMP_WITH_MPI
  if (mpi) return *mpi;
#else
  (void)mpi;
#endif
  return gpcomp::train::single_process();
}

// Options and data; under mpirun, agreed (an error is reported once) and the rows split.
FitJob prepare(const Arguments& args, const MpiJob* mpi) {
#ifndef GPCOMP_WITH_MPI
  if (const int k = gpcomp::tools::launched_processes(); k > 1) {
    throw Error(ErrorCode::usage, "this gp-fit was built without MPI (cmake -DGPCOMP_MPI=ON) and would run " +
                                      std::to_string(k) + " whole fits under mpirun; run it as one process");
  }
#endif
  FitJob job;
  job.split = &row_split(mpi);
  job.processes = job.split->processes();
  job.speaks = job.split->process() == 0;
  job.data_path = args.data.empty() ? default_dataset() : args.data;
  const auto setup = [&] {
    job.fitted_at = gpcomp::tools::fixed_fitted_at();
    job.options = gpcomp::options::to_fit_options(args.fit);
    job.options.kernel = args.kernel;
    job.options.threads = args.threads;
    job.options.keep_variance = !args.no_variance;
    job.series = gpcomp::options::to_series_fit_options(args.series);
    gpcomp::train::check_split_options(job.options, job.processes);  // before any file is read
    if (job.processes > 1 && job.series.thinning.mode == gpcomp::train::ThinningOptions::Mode::spacing) {
      throw Error(ErrorCode::usage, "--thin SECONDS needs the rows' times, which one process holds only: run it as one process");
    }
  };
  const auto inputs = gpcomp::train::split_names(args.inputs), outputs = gpcomp::train::split_names(args.outputs);
#ifdef GPCOMP_WITH_MPI
  if (mpi) {
    mpi->agree(setup);
  } else {
    setup();
  }
  if (job.processes > 1) {
    // Cores shared by this machine's processes (the result does not depend on it).
    if (job.options.threads == 0) {
      job.options.threads =
          std::max(1, static_cast<int>(std::thread::hardware_concurrency()) / mpi->processes_on_this_machine());
    }
    job.data = gpcomp::tools::read_split_dataset(job.data_path, inputs, outputs, job.options.block_rows, *mpi);
    return job;
  }
#endif
  setup();
  const gpcomp::train::TimeColumns time =
      gpcomp::options::time_columns(args.series, gpcomp::table::read_csv_header(job.data_path));
  job.data = gpcomp::train::load_dataset(job.data_path, inputs, outputs, time);
  return job;
}

// On a terminal only, and not with --quiet: never into a log.
void show_progress(gpcomp::train::FitOptions& options) {
  const bool loo = options.objective == gpcomp::train::FitOptions::Objective::loo;
  options.progress = [loo](const gpcomp::train::FitProgress& p) {
    std::fprintf(stderr, "\r\033[K%s: start %d/%d, %d evaluations, %s %.6g, best %.6g, %.1f s", p.output_name.c_str(),
                 p.start + 1, p.starts, p.evaluations, loo ? "LOO" : "LML",
                 loo ? p.loo_log_probability : p.log_marginal_likelihood, p.best_objective, p.elapsed_seconds);
    if (p.event == gpcomp::train::FitProgress::Event::start_finished && p.start + 1 == p.starts) std::fputc('\n', stderr);
    std::fflush(stderr);
  };
}

FitOutcome fit(const FitJob& job, const MpiJob* mpi) {
  FitOutcome outcome;
#ifdef GPCOMP_WITH_MPI
  if (job.processes > 1) {
    outcome.fit = gpcomp::train::fit_gp(job.data, job.options, *job.split);
  } else {
    outcome.series = gpcomp::train::fit_series(job.data, job.options, job.series);
    outcome.fit = std::move(outcome.series.fit);
  }
  if (mpi) {
    outcome.group_sum_bytes = mpi->group_sum_bytes();
    outcome.all_bytes = mpi->bytes_moved();
  }
  outcome.peak_memory_mib.resize(static_cast<std::size_t>(job.processes));
  const double mine = peak_memory_mib();
  if (mpi) {
    MPI_Gather(&mine, 1, MPI_DOUBLE, outcome.peak_memory_mib.data(), 1, MPI_DOUBLE, 0, mpi->comm());
  } else {
    outcome.peak_memory_mib[0] = mine;
  }
#else
  (void)mpi;
  outcome.series = gpcomp::train::fit_series(job.data, job.options, job.series);
  outcome.fit = std::move(outcome.series.fit);
  outcome.peak_memory_mib = {peak_memory_mib()};
#endif
  long long evaluations = 0;
  for (const gpcomp::train::OutputFitReport& r : outcome.fit.outputs) evaluations += r.evaluations;
  if (evaluations > 0) {
    outcome.bytes_per_evaluation = static_cast<double>(outcome.group_sum_bytes) / static_cast<double>(evaluations);
  }
  return outcome;
}

// The fitted model with what only the tool knows (fit_gp wrote the rest), saved to --out.
gpcomp::runtime::Model save_fitted_model(const Arguments& args, const FitJob& job, const FitOutcome& outcome) {
  gpcomp::runtime::Model model = outcome.fit.model;
  model.provenance.tool = std::string("gp-fit ") + gpcomp::version();
  model.provenance.command_line = args.command_line;
  model.provenance.dataset.sha256 = gpcomp::runtime::sha256_file_hex(job.data_path);
  if (!job.fitted_at.empty()) model.provenance.fitted_at = job.fitted_at;
  gpcomp::runtime::save_model(model, args.out);
  return model;
}

// The method note and, under mpirun, the processes' memory and exchange (stderr).
void print_notes(const FitJob& job, const FitOutcome& outcome) {
  if (!outcome.fit.method_reason.empty()) std::cerr << "gp-fit: method " << outcome.fit.method_reason << '\n';
  if (job.processes <= 1) return;
  std::cerr << "gp-fit: " << job.processes << " processes; peak memory per process";
  for (const double m : outcome.peak_memory_mib) std::cerr << ' ' << std::fixed << std::setprecision(0) << m;
  std::cerr << " MiB; process 0 moved " << std::setprecision(3) << outcome.bytes_per_evaluation / 1048576.0
            << " MiB per objective evaluation in group sums, " << static_cast<double>(outcome.all_bytes) / 1048576.0
            << " MiB in all\n";
}

json summary_json(const Arguments& args, const FitJob& job, const FitOutcome& outcome,
                  const std::vector<std::string>& warnings) {
  gpcomp::train::SeriesFitResult series = outcome.series;
  series.fit = outcome.fit;
  json summary = gpcomp::train::series_report_to_json(series, job.options);
  summary["tool"] = "gp-fit";
  summary["version"] = gpcomp::version();
  summary["data"] = job.data_path;
  summary["threads"] = gpcomp::train::resolve_threads(job.options.threads);
  summary["processes"] = job.processes;
  summary["peak_memory_mib"] = outcome.peak_memory_mib;
  if (job.processes > 1) {
    summary["bytes_per_evaluation"] = outcome.bytes_per_evaluation;
    summary["bytes_moved"] = outcome.all_bytes;
  }
  summary["model"] = args.out;
  summary["warnings"] = warnings;
  return summary;
}

std::string comma_list(const std::vector<std::string>& names) {
  std::string text;
  for (const std::string& n : names) text.append(text.empty() ? "" : ", ").append(n);
  return text;
}

// One output's block of the text summary: objective, starts, hyperparameters, basis.
void print_output(const gpcomp::train::FitResult& fit, const gpcomp::train::OutputFitReport& r,
                  const gpcomp::train::OutputSelection* selection) {
  const bool sparse = gpcomp::runtime::is_sparse(fit.method);
  std::cout << "\noutput " << r.output << ": " << (sparse ? (fit.method == gpcomp::runtime::ModelMethod::vfe ? "VFE bound " : "FITC LML ") : "LML ")
            << std::setprecision(6) << r.log_marginal_likelihood;
  if (!sparse && std::isfinite(r.loo_log_probability)) std::cout << ", LOO " << r.loo_log_probability;
  std::cout << " (best of " << r.starts.size() << " starts: #" << r.best_start << "), " << r.iterations << " iterations, "
            << r.evaluations << " evaluations, " << std::setprecision(3) << r.seconds << " s\n"
            << "  stop: " << r.stop_reason << "\n";
  if (const auto& a = r.residual_autocorrelation) {
    // The lag where the residual the basis alone leaves stops being correlated with itself.
    std::cout << "  residual autocorrelation time: " << (a->reached ? "" : "over ") << std::setprecision(3) << a->seconds
              << " s (" << a->steps << " rows)\n";
  }
  if (selection) {
    std::cout << "  held-out NLPD:";
    for (std::size_t c = 0; c < selection->candidates.size(); ++c) {
      const gpcomp::train::CandidateScore& score = selection->candidates[c];
      std::cout << (c ? ", " : " ") << score.name << " " << std::setprecision(4) << score.nlpd << " (SMSE " << score.smse << ")";
    }
    std::cout << " -> " << selection->candidates[selection->chosen].name << '\n';
  }
  if (!r.inputs_without_effect.empty()) {
    std::cout << "  inputs with no effect on " << r.output << " (ARD switched them off): " << comma_list(r.inputs_without_effect) << '\n';
  }
  if (!r.inputs_nearly_linear.empty()) {
    std::cout << "  inputs acting nearly linearly on " << r.output << " (length scale on or near its upper bound, large signal variance): "
              << comma_list(r.inputs_nearly_linear) << "; a '+ linear' kernel term models that directly\n";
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
      std::cout << "  " << std::setw(28) << r.basis_names[i] << std::scientific << std::setprecision(4) << r.basis_mean[k]
                << " +- " << r.basis_sd[k] << std::fixed << '\n';
    }
  }
  if (std::isfinite(r.coulomb_velocity)) {
    std::cout << "  " << std::setw(28) << "Coulomb velocity v_c" << std::scientific << std::setprecision(4)
              << r.coulomb_velocity << std::fixed << (r.coulomb_velocity_learned ? " (learned)\n" : " (fixed)\n");
  }
  if (std::isfinite(r.run_offset_sd)) {
    std::cout << "  " << std::setw(28) << "offset sd between runs" << std::scientific << std::setprecision(4) << r.run_offset_sd
              << std::fixed << " (output units, around the tau0 column)\n";
  }
  std::cout << std::right;
}

void print_summary(const Arguments& args, const FitJob& job, const FitOutcome& outcome, const gpcomp::runtime::Model& model) {
  const gpcomp::train::FitResult& fit = outcome.fit;
  const bool sparse = gpcomp::runtime::is_sparse(fit.method);
  const std::string method = gpcomp::runtime::method_name(fit.method);
  std::cout << "gp-fit: " << model.provenance.dataset.rows << " rows of " << job.data_path << ", kernel "
            << gpcomp::runtime::Kernel::parse(job.options.kernel, static_cast<int>(model.input_dim())).spec() << ", method " << method;
  if (fit.inducing > 0) std::cout << (sparse ? " (M = " : " (subset of ") << fit.inducing << (sparse ? ")" : " rows)");
  std::cout << ", objective " << (sparse ? method : std::string(gpcomp::train::objective_name(job.options.objective))) << ", "
            << job.options.optimizer.name << ", " << job.options.restarts << " restarts, " << std::fixed
            << std::setprecision(3) << fit.seconds << " s -> " << args.out << "\n";
  const gpcomp::train::SeriesFitResult& series = outcome.series;
  if (job.processes == 1 && job.data.time.size() > 0) {
    std::cout << "rows kept: " << series.thinning.kept.size() << " of " << series.thinning.rows << " (thinning: "
              << series.thinning.reason << ")\n";
    if (series.selection.blocks > 0) {
      std::cout << "selection: per output, by held-out NLPD on " << series.selection.blocks << " time blocks, guard gap "
                << std::setprecision(3) << series.selection.guard << " s\n";
    } else {
      std::cout << series.selection_note << '\n';
    }
  }
  for (std::size_t o = 0; o < fit.outputs.size(); ++o) {
    print_output(fit, fit.outputs[o], series.selection.blocks > 0 ? &series.selection.outputs[o] : nullptr);
  }
}

// mpi: the job's processes under mpirun, else nullptr (one process, no MPI).
int run(const Arguments& args, const MpiJob* mpi) {
  FitJob job = prepare(args, mpi);
  if (job.speaks && !job.data.respelled.empty()) {
    std::cerr << gpcomp::table::spelling_note(job.data_path, job.data.respelled) << '\n';
  }
  if (job.speaks && !args.quiet && ::isatty(STDERR_FILENO) == 1) show_progress(job.options);
  const FitOutcome outcome = fit(job, mpi);
  if (!job.speaks) return 0;
  if (!args.json_output) print_notes(job, outcome);
  const gpcomp::runtime::Model model = save_fitted_model(args, job, outcome);

  std::vector<std::string> warnings = gpcomp::train::fit_warnings(outcome.fit);
  for (std::string& w : warnings) w = gpcomp::tools::with_flag_names(w);
  for (const std::string& w : warnings) std::cerr << "gp-fit: warning: " << w << '\n';

  if (args.json_output) {
    std::cout << summary_json(args, job, outcome, warnings).dump(2) << '\n';
  } else {
    print_summary(args, job, outcome, model);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Arguments args;
  args.command_line = gpcomp::tools::command_line(argc, argv);
  const gpcomp::tools::LaunchedJob launched(&argc, &argv);  // MPI only when mpirun started us
  const MpiJob* mpi = launched.get();
  CLI::App app{"gp-fit: fit Gaussian-process residual models by maximising the log marginal likelihood\n"
               "(or the leave-one-out log predictive probability, --objective loo).\n"
               "With no arguments, fits the bundled pendulum dataset (inputs q_1,dq_1,ddq_1, output residual_1)."};
  app.add_option("--data", args.data, "CSV file with a header row (default: the bundled datasets/pendulum.csv)");
  app.add_option("--inputs", args.inputs, "Input columns, comma-separated")->capture_default_str();
  app.add_option("--outputs", args.outputs, "Output columns, comma-separated; one GP each")->capture_default_str();
  gpcomp::tools::add_series_flags(app, args.series, true);
  app.add_option("--kernel", args.kernel, "Kernel spec, e.g. se_ard, 'matern52_ard + linear', 'se_ard * linear'")
      ->capture_default_str();
  gpcomp::tools::add_fit_flags(app, args.fit);
  gpcomp::tools::add_threads_option(app, args.threads,
                                    "exact fits: the starts' optimiser runs concurrently; sparse fits: each evaluation's row blocks");
  gpcomp::tools::add_out_option(app, args.out, "Model file to write (.json, or .cbor for CBOR)")->capture_default_str();
  app.add_flag("--no-variance", args.no_variance, "Omit the Cholesky factors (the model then predicts means only)");
  gpcomp::tools::add_json_flag(app, args.json_output, "the fit report");
  gpcomp::tools::add_quiet_flag(app, args.quiet, "the progress of the optimisers on a terminal");
  return gpcomp::tools::run_job_command_line(app, "gp-fit", argc, argv, mpi, [&] { return run(args, mpi); });
}
