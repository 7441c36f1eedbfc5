// gp-cv: ranks kernels by cross-validation. For each kernel, K-fold CV refits the hyperparameters
// on every training fold and scores the held-out fold (MSLL, SMSE, RMSE, NLPD per output); the
// kernel is also fitted on all the data (its LML, and with --loo the closed-form leave-one-out
// metrics at those hyperparameters). --export-best writes the winner's all-data model.
//
//   gp-cv --data FILE --inputs a,b --outputs r1,r2 --kernels "se_ard;matern52_ard;se_ard + linear"
//         [--folds K] [--scheme blocked|random] [--seed S] [--restarts R] [--threads T]
//         [--optimizer NAME] [--max-iters N] [--loo] [--export-best MODEL] [--json] [--quiet]
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <sstream>
#include <string>
#include <thread>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "gpcomp/cross_validation.hpp"
#include "gpcomp/dataset.hpp"
#include "gpcomp/fit.hpp"
#include "gpcomp/metrics.hpp"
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

struct Arguments {
  std::string data;
  std::string inputs = "q,dq,ddq";
  std::string outputs = "residual";
  std::string kernels = "se_ard;matern52_ard;se_ard + linear";
  int folds = 5;
  std::string scheme = "blocked";
  std::uint64_t seed = 0;
  int restarts = 1;
  int threads = 0;
  std::string optimizer = "nlopt:lbfgs";
  int max_iters = 1000;
  bool loo = false;
  std::string export_best;
  bool json_output = false;
  bool quiet = false;
};

json spread_json(const gpcomp::Spread& s) { return {{"mean", s.mean}, {"sd", s.sd}}; }

std::string pm(const gpcomp::Spread& s) {
  std::ostringstream out;
  out << std::setprecision(4) << s.mean << " ± " << s.sd;
  return out.str();
}

int run(const Arguments& args) {
  const std::string data_path = args.data.empty() ? default_dataset() : args.data;
  const std::vector<std::string> kernels = gpcomp::split_kernel_list(args.kernels);
  const gpcomp::FoldScheme scheme = gpcomp::fold_scheme_from_name(args.scheme);
  const gpcomp::Dataset data =
      gpcomp::load_dataset(data_path, gpcomp::split_names(args.inputs), gpcomp::split_names(args.outputs));
  const std::vector<gpcomp::Fold> folds = gpcomp::make_folds(data.rows(), args.folds, scheme, args.seed);

  gpcomp::FitOptions base;
  base.optimizer.name = args.optimizer;
  base.optimizer.max_iterations = args.max_iters;
  base.restarts = args.restarts;
  base.seed = args.seed;

  gpcomp::CrossValidationOptions options;
  options.threads = args.threads > 0 ? args.threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  options.with_loo = args.loo;
  const bool show_progress = !args.quiet && ::isatty(STDERR_FILENO) == 1;
  if (show_progress) {
    options.progress = [](const gpcomp::CvProgress& p) {
      std::fprintf(stderr, "\r\033[K%d/%d fits done (last: %s, %s)", p.finished, p.total, p.kernel.c_str(),
                   p.fold < 0 ? "all data" : ("fold " + std::to_string(p.fold + 1)).c_str());
      if (p.finished == p.total) std::fputc('\n', stderr);
      std::fflush(stderr);
    };
  }

  const gpcomp::CrossValidationResult cv = gpcomp::cross_validate(data, kernels, base, folds, options);
  const gpcomp::KernelCvResult& best = cv.kernels[static_cast<std::size_t>(cv.best)];

  if (!args.export_best.empty()) {
    gpcomp::Model model = best.model;
    model.provenance["dataset"] = {{"source", data_path},
                                   {"sha256", gpcomp::sha256_file_hex(data_path)},
                                   {"rows", data.rows()},
                                   {"inputs", data.input_names},
                                   {"outputs", data.output_names}};
    model.provenance["tool"] = std::string("gp-cv ").append(gpcomp::version());
    model.provenance["cross_validation"] = {{"folds", args.folds}, {"scheme", args.scheme},
                                            {"cv_msll", best.msll.mean}, {"cv_smse", best.smse.mean}};
    gpcomp::save_model(model, args.export_best);
  }

  // Ranking: by mean CV MSLL, lowest first (NaN last).
  std::vector<std::size_t> order(cv.kernels.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    const double x = cv.kernels[a].msll.mean, y = cv.kernels[b].msll.mean;
    if (std::isnan(x) != std::isnan(y)) return std::isnan(y);
    return x < y;
  });

  if (args.json_output) {
    json list = json::array();
    for (std::size_t rank = 0; rank < order.size(); ++rank) {
      const gpcomp::KernelCvResult& r = cv.kernels[order[rank]];
      json outputs = json::array();
      for (const gpcomp::OutputCvSummary& o : r.outputs) {
        outputs.push_back({{"name", o.name}, {"msll", spread_json(o.msll)}, {"smse", spread_json(o.smse)},
                           {"rmse", spread_json(o.rmse)}, {"nlpd", spread_json(o.nlpd)}});
      }
      json per_fold = json::array();
      for (const auto& fold : r.folds) {
        json metrics = json::array();
        for (const gpcomp::OutputMetrics& m : fold) metrics.push_back(gpcomp::metrics_to_json(m));
        per_fold.push_back(std::move(metrics));
      }
      json entry = {{"kernel", r.kernel},
                    {"rank", rank + 1},
                    {"best", order[rank] == static_cast<std::size_t>(cv.best)},
                    {"msll", spread_json(r.msll)},
                    {"smse", spread_json(r.smse)},
                    {"log_marginal_likelihood", r.log_marginal_likelihood},
                    {"outputs", std::move(outputs)},
                    {"folds", std::move(per_fold)}};
      if (args.loo) {
        json loo = json::array();
        for (const gpcomp::OutputMetrics& m : r.loo) loo.push_back(gpcomp::metrics_to_json(m));
        entry["loo"] = {{"msll", r.loo_msll}, {"smse", r.loo_smse}, {"outputs", std::move(loo)}};
      }
      list.push_back(std::move(entry));
    }
    json fold_sizes = json::array();
    for (const gpcomp::Fold& f : cv.folds) fold_sizes.push_back(f.test.size());
    const json summary = {{"tool", "gp-cv"}, {"version", gpcomp::version()}, {"data", data_path},
                          {"rows", data.rows()}, {"inputs", data.input_names}, {"outputs", data.output_names},
                          {"folds", args.folds}, {"fold_sizes", std::move(fold_sizes)}, {"scheme", args.scheme},
                          {"seed", args.seed}, {"restarts", args.restarts}, {"optimizer", args.optimizer},
                          {"threads", options.threads}, {"best", best.kernel},
                          {"exported", args.export_best.empty() ? json(nullptr) : json(args.export_best)},
                          {"kernels", std::move(list)}};
    std::cout << summary.dump(2) << '\n';
    return 0;
  }

  std::cout << "gp-cv: " << data.rows() << " rows of " << data_path << ", " << args.folds << " " << args.scheme
            << " folds, " << args.restarts << " restarts, " << args.optimizer << "\n"
            << "ranked by CV MSLL (mean ± sd over folds, averaged over outputs; lower is better)\n\n";
  std::size_t width = 6;
  for (const auto& r : cv.kernels) width = std::max(width, r.kernel.size());
  std::cout << "  " << std::left << std::setw(static_cast<int>(width) + 2) << "kernel" << std::setw(22) << "CV MSLL"
            << std::setw(22) << "CV SMSE" << std::setw(14) << "LML (all)";
  if (args.loo) std::cout << std::setw(12) << "LOO MSLL" << "LOO SMSE";
  std::cout << '\n';
  for (std::size_t i : order) {
    const gpcomp::KernelCvResult& r = cv.kernels[i];
    std::ostringstream lml;
    lml << std::fixed << std::setprecision(2) << r.log_marginal_likelihood;
    // "±" is two bytes and one column: pad by one more.
    std::cout << (i == static_cast<std::size_t>(cv.best) ? "* " : "  ") << std::setw(static_cast<int>(width) + 2)
              << r.kernel << std::setw(23) << pm(r.msll) << std::setw(23) << pm(r.smse) << std::setw(14) << lml.str();
    if (args.loo) {
      std::ostringstream loo;
      loo << std::left << std::setprecision(4) << std::setw(12) << r.loo_msll << r.loo_smse;
      std::cout << loo.str();
    }
    std::cout << '\n';
  }
  std::cout << std::right;
  if (data.output_dim() > 1) {
    std::cout << "\nper output (CV mean ± sd):\n";
    for (std::size_t i : order) {
      for (const gpcomp::OutputCvSummary& o : cv.kernels[i].outputs) {
        std::cout << "  " << cv.kernels[i].kernel << " / " << o.name << ": MSLL " << pm(o.msll) << ", SMSE "
                  << pm(o.smse) << ", RMSE " << pm(o.rmse) << ", NLPD " << pm(o.nlpd) << '\n';
      }
    }
  }
  std::cout << "\nbest: " << best.kernel;
  if (!args.export_best.empty()) std::cout << " (fitted on all data -> " << args.export_best << ")";
  std::cout << '\n';
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Arguments args;
  CLI::App app{"gp-cv: choose a GP kernel by cross-validation.\n"
               "For each kernel, K-fold CV refits the hyperparameters on each training fold and scores the\n"
               "held-out fold (MSLL, SMSE, RMSE, NLPD); the kernels are ranked by mean CV MSLL, with the\n"
               "LML of the all-data fit alongside.\n"
               "Folds are blocked (contiguous ranges of rows) by default: robot logs are time series, and\n"
               "random folds put near-duplicate neighbouring samples on both sides of the split, so they\n"
               "overstate accuracy on new trajectories. Use --scheme random only for shuffled, independent rows."};
  app.add_option("--data", args.data, "CSV file with a header row (default: the bundled datasets/pendulum.csv)");
  app.add_option("--inputs", args.inputs, "Input columns, comma-separated")->capture_default_str();
  app.add_option("--outputs", args.outputs, "Output columns, comma-separated; one GP each")->capture_default_str();
  app.add_option("--kernels", args.kernels, "Kernel specs to compare, separated by ';'")->capture_default_str();
  app.add_option("--folds", args.folds, "Number of folds K (2 .. rows)")->capture_default_str();
  app.add_option("--scheme", args.scheme,
                 "blocked (contiguous rows; the default, because time-series neighbours leak across random "
                 "folds) or random (a seeded permutation)")
      ->capture_default_str()->check(CLI::IsMember({"blocked", "random"}));
  app.add_option("--seed", args.seed, "Seed of the random folds and of the restart draws")->capture_default_str();
  app.add_option("--restarts", args.restarts, "Random restarts after the data-driven start, per fit")
      ->capture_default_str()->check(CLI::NonNegativeNumber);
  app.add_option("--threads", args.threads, "Threads over the (kernel, fold) fits (0: all cores)")
      ->capture_default_str()->check(CLI::NonNegativeNumber);
  app.add_option("--optimizer", args.optimizer,
                 "nlopt:lbfgs, nlopt:slsqp, nlopt:mma, nlopt:tnewton, nlopt:bobyqa, ceres:lbfgs, ceres:bfgs, none")
      ->capture_default_str();
  app.add_option("--max-iters", args.max_iters, "Iteration limit per start (NLopt: evaluations)")
      ->capture_default_str()->check(CLI::PositiveNumber);
  app.add_flag("--loo", args.loo,
               "Also report closed-form leave-one-out metrics at the all-data hyperparameters (R&W 5.4.2)");
  app.add_option("--export-best", args.export_best, "Write the best kernel's all-data model to this file");
  app.add_flag("--json", args.json_output, "Print one JSON object instead of the table");
  app.add_flag("--quiet", args.quiet, "No progress on stderr");
  return gpcomp::tools::run_command_line(app, "gp-cv", argc, argv, [&] { return run(args); });
}
