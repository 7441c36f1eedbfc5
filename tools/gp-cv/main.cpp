// gp-cv: ranks kernels by cross-validation. For each kernel, K-fold CV refits the hyperparameters
// on every training fold and scores the held-out fold (MSLL, SMSE, RMSE, NLPD per output); the
// kernel is also fitted on all the data (its LML, and with --loo the closed-form leave-one-out
// metrics at those hyperparameters). --out writes the winner's all-data model.
//
//   gp-cv --data FILE --inputs a,b --outputs r1,r2 --kernel se_ard --kernel matern52_ard --kernel "se_ard + linear"
//         [--folds K] [--scheme blocked|random] [--seed S] [--restarts R] [--threads T]
//         [--optimizer NAME] [--max-iters N] [--method auto|exact|sod|fitc|vfe] [--inducing M]
//         [--groups COLUMN] [--loo] [--out MODEL] [--report-dir DIR [--no-html]]
//         [--gnuplot PROGRAM] [--json] [--quiet] [--version]   (docs/reference/conventions.md)
//
// --report-dir DIR writes report.json (what --json prints) and report.html: one self-contained
// page with the ranking table and, per output, the kernels side by side in gnuplot plots inlined
// as SVG (CV MSLL and CV SMSE, mean +- sd per kernel; MSLL and SMSE of every held-out fold per
// kernel). The report machinery (gnuplot, inlining, the folder written whole or not at all) is
// gp-eval's, in tools/common/html_report.hpp; all plots are drawn before the folder is written.
//
// On a terminal, stderr shows the progress of the running fits (evaluations, LML), refreshed as the
// optimisers evaluate; nothing with --quiet or when stderr is not a terminal (a log).
//
//   mpirun -np K gp-cv ...   (built with GPCOMP_MPI: the (kernel, fold) fits spread over the K
//                             processes, each of which reads the whole file; process 0 prints and
//                             writes the same report and model as one process does)
#include <sys/ioctl.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "gpcomp/train/cross_validation.hpp"
#include "gpcomp/train/dataset.hpp"
#include "gpcomp/train/fit.hpp"
#include "gpcomp/train/metrics.hpp"
#include "gpcomp/runtime/error.hpp"
#include "gpcomp/table/table.hpp"
#include "gpcomp/runtime/model_io.hpp"
#include "gpcomp/runtime/sha256.hpp"
#include "gpcomp/runtime/version.hpp"
#include "gpcomp/train/threads.hpp"
#include "gpcomp/train/thinning.hpp"
#include "gpcomp/table/csv.hpp"

#include "common/bundled_data.hpp"
#include "common/cli_main.hpp"
#include "common/conventions.hpp"
#include "common/mpi_launch.hpp"
#include "common/fit_flags.hpp"
#include "common/html_report.hpp"

namespace {

using gpcomp::Error;
using gpcomp::ErrorCode;
using gpcomp::tools::MpiJob;
using nlohmann::json;

using gpcomp::tools::default_dataset;
namespace fs = std::filesystem;
namespace report = gpcomp::tools::report;

struct Arguments : gpcomp::options::CvSettings {  // kernels, folds, scheme, fit
  std::string data;
  std::string inputs = "q_1,dq_1,ddq_1";
  std::string outputs = "residual_1";
  int threads = 0;
  bool loo = false;
  std::string groups;  // run-label column: folds of whole runs
  gpcomp::options::SeriesSettings series;  // time, run, thin (select: gp-cv is the selection)
  std::string command_line;
  std::vector<std::string> kernel;  // --kernel, each a spec or a ';' list; none: CvSettings::kernels
  std::string out;                  // the best kernel's all-data model; empty: none
  std::string report_dir;           // empty: no report
  bool no_html = false;
  std::string gnuplot = "gnuplot";
  bool json_output = false;
  bool quiet = false;
};

std::string pm(const gpcomp::train::Spread& s) {
  std::ostringstream out;
  out << std::setprecision(4) << s.mean << " ± " << s.sd;
  return out.str();
}

std::string fold_label(int fold) { return fold < 0 ? std::string("all data") : "fold " + std::to_string(fold + 1); }

// ---------------------------------------------------------------- progress

// The progress line on a terminal: fits done, and per running fit its output, start, evaluations
// and current LML. cross_validate calls it one call at a time, from its worker threads.
class ProgressLine {
 public:
  void operator()(const gpcomp::train::CvProgress& p) {
    const auto now = Clock::now();
    const std::pair<int, int> key{p.kernel_index, p.fold};
    finished_ = p.finished;
    total_ = p.total;
    if (p.event == gpcomp::train::CvProgress::Event::fit_finished) {
      running_.erase(key);
    } else {
      Running& r = running_[key];
      r.kernel = p.kernel;
      r.fold = p.fold;
      r.fit = p.fit;
      // Every few evaluations from each thread: redraw at most ten times a second.
      if (now - last_draw_ < std::chrono::milliseconds(100)) return;
    }
    last_draw_ = now;
    draw(now);
  }

 private:
  using Clock = std::chrono::steady_clock;
  struct Running {
    std::string kernel;
    int fold = -1;
    gpcomp::train::FitProgress fit;
  };

  void draw(Clock::time_point now) {
    std::ostringstream line;
    line << finished_ << "/" << total_ << " fits done, " << std::fixed << std::setprecision(1)
         << std::chrono::duration<double>(now - begin_).count() << " s";
    line.unsetf(std::ios::floatfield);
    for (const auto& [key, r] : running_) {
      line << " | " << r.kernel << " " << fold_label(r.fold) << ": " << r.fit.output_name << " start "
           << r.fit.start + 1 << "/" << r.fit.starts << ", " << r.fit.evaluations << " evals, LML "
           << std::setprecision(6) << r.fit.log_marginal_likelihood;
    }
    std::string text = line.str();
    struct winsize size {};
    const std::size_t columns =
        ::ioctl(STDERR_FILENO, TIOCGWINSZ, &size) == 0 && size.ws_col > 10 ? size.ws_col : std::size_t{100};
    if (text.size() > columns - 1) text.resize(columns - 1);  // one line, or "\r" cannot redraw it
    std::fprintf(stderr, "\r\033[K%s", text.c_str());
    if (finished_ == total_) std::fputc('\n', stderr);
    std::fflush(stderr);
  }

  Clock::time_point begin_ = Clock::now();
  Clock::time_point last_draw_{};
  int finished_ = 0, total_ = 0;
  std::map<std::pair<int, int>, Running> running_;
};

// ---------------------------------------------------------------- summary

json summary_json(const Arguments& args, const std::string& data_path, const std::string& data_sha256,
                  const gpcomp::train::Dataset& data, const gpcomp::train::CrossValidationResult& cv, int processes,
                  int threads, const json& report_files, const json& time) {
  json ranked = gpcomp::train::cross_validation_to_json(cv);
  return {{"time", time}, {"tool", "gp-cv"}, {"version", gpcomp::version()}, {"data", data_path},
          {"data_sha256", data_sha256},
          {"rows", data.rows()}, {"inputs", data.input_names}, {"outputs", data.output_names},
          {"folds", args.folds}, {"fold_sizes", std::move(ranked["fold_sizes"])}, {"scheme", args.scheme},
          {"groups", args.groups.empty() ? json(nullptr) : json(args.groups)}, {"method", args.fit.method}, {"objective", args.fit.objective},
          {"seed", args.fit.seed}, {"restarts", args.fit.restarts}, {"optimizer", args.fit.optimizer},
          {"max_iters", args.fit.max_iters}, {"processes", processes}, {"threads", threads},
          {"best", ranked["best"]},
          {"exported", args.out.empty() ? json(nullptr) : json(args.out)},
          {"kernels", std::move(ranked["kernels"])}, {"report", report_files}};
}

void print_table(const Arguments& args, const std::string& data_path, const gpcomp::train::Dataset& data,
                 const gpcomp::train::CrossValidationResult& cv, const std::vector<std::size_t>& order,
                 const std::string& report_html) {
  const gpcomp::train::KernelCvResult& best = cv.kernels[static_cast<std::size_t>(cv.best)];
  std::cout << "gp-cv: " << data.rows() << " rows of " << data_path << ", " << args.folds << " " << args.scheme
            << " folds, " << args.fit.restarts << " restarts, " << args.fit.optimizer << "\n"
            << "ranked by CV MSLL (mean ± sd over folds, averaged over outputs; lower is better)\n\n";
  std::size_t width = 6;
  for (const auto& r : cv.kernels) width = std::max(width, r.kernel.size());
  std::cout << "  " << std::left << std::setw(static_cast<int>(width) + 2) << "kernel" << std::setw(22) << "CV MSLL"
            << std::setw(22) << "CV SMSE" << std::setw(14) << "LML (all)";
  if (args.loo) std::cout << std::setw(12) << "LOO MSLL" << "LOO SMSE";
  std::cout << '\n';
  for (std::size_t i : order) {
    const gpcomp::train::KernelCvResult& r = cv.kernels[i];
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
      for (const gpcomp::train::OutputCvSummary& o : cv.kernels[i].outputs) {
        std::cout << "  " << cv.kernels[i].kernel << " / " << o.name << ": MSLL " << pm(o.msll) << ", SMSE "
                  << pm(o.smse) << ", RMSE " << pm(o.rmse) << ", NLPD " << pm(o.nlpd) << '\n';
      }
    }
  }
  std::cout << "\nbest: " << best.kernel;
  if (!args.out.empty()) std::cout << " (fitted on all data -> " << args.out << ")";
  std::cout << '\n';
  if (!report_html.empty()) std::cout << "report: " << report_html << '\n';
}

// ---------------------------------------------------------------- plots

using report::OutputPlots;
using report::Plot;

// One colour per kernel, in ranking order, the same in every plot.
constexpr unsigned kernel_colours[] = {0x1f77b4, 0xd62728, 0x2ca02c, 0xff7f0e, 0x9467bd,
                                       0x8c564b, 0xe377c2, 0x7f7f7f, 0xbcbd22, 0x17becf};

std::string colour_hex(std::size_t rank) {
  char text[8];
  std::snprintf(text, sizeof text, "#%06x", kernel_colours[rank % std::size(kernel_colours)]);
  return text;
}

// A number for a gnuplot data file; '?' (set datafile missing) for NaN and infinities.
std::string datum(double value) { return std::isfinite(value) ? report::shortest(value) : std::string("?"); }

// The plots of one output: what draw_plots' stages share. `script` collects the gnuplot commands
// of every plot, run once at the end.
struct OutputPlotting {
  const gpcomp::train::CrossValidationResult& cv;
  const std::vector<std::size_t>& order;  // kernels in ranking order
  std::size_t output = 0;
  std::string name;   // the output's
  std::string stem;   // of its files: o<output>
  std::string xtics;  // gnuplot's kernel labels
  std::ostringstream& script;
  std::size_t kernels() const { return order.size(); }
  std::size_t folds() const { return cv.folds.size(); }
  const gpcomp::train::KernelCvResult& kernel(std::size_t rank) const { return cv.kernels[order[rank]]; }
};

// Kernel names on the x axis, best marked as in the table; slanted when they would not fit.
std::string kernel_xtics(const gpcomp::train::CrossValidationResult& cv, const std::vector<std::size_t>& order) {
  std::ostringstream xtics;
  std::size_t label_chars = 0;
  xtics << "set xtics (";
  for (std::size_t rank = 0; rank < order.size(); ++rank) {
    const std::size_t k = order[rank];
    std::string label = cv.kernels[k].kernel;
    if (k == static_cast<std::size_t>(cv.best)) label = std::string("* ").append(label);
    label_chars += label.size() + 2;
    xtics << (rank > 0 ? ", " : "") << report::gp_quote(label) << " " << rank;
  }
  xtics << ")" << (label_chars > 48 ? " rotate by 25 right" : "") << "\nset xtics nomirror\n";
  return xtics.str();
}

// <stem>_summary.dat: per kernel (ranking order) position, MSLL mean, sd, SMSE mean, sd, colour;
// <stem>_folds.dat: per fold its number, then per kernel its MSLL and SMSE on that fold.
void write_plot_data(const OutputPlotting& p, const fs::path& directory) {
  std::string summary;
  for (std::size_t rank = 0; rank < p.kernels(); ++rank) {
    const gpcomp::train::OutputCvSummary& s = p.kernel(rank).outputs[p.output];
    summary.append(std::to_string(rank)).append(" ").append(datum(s.msll.mean)).append(" ").append(datum(s.msll.sd));
    summary.append(" ").append(datum(s.smse.mean)).append(" ").append(datum(s.smse.sd)).append(" ");
    summary.append(std::to_string(kernel_colours[rank % std::size(kernel_colours)])).append("\n");
  }
  report::write_plain_file(directory / (p.stem + "_summary.dat"), summary);
  std::string per_fold;
  for (std::size_t f = 0; f < p.folds(); ++f) {
    per_fold.append(std::to_string(f + 1));
    for (std::size_t rank = 0; rank < p.kernels(); ++rank) {
      const gpcomp::train::OutputMetrics& m = p.kernel(rank).folds[f][p.output];
      per_fold.append(" ").append(datum(m.msll)).append(" ").append(datum(m.smse));
    }
    per_fold.append("\n");
  }
  report::write_plain_file(directory / (p.stem + "_folds.dat"), per_fold);
}

// Mean +- sd over folds per kernel, as bars with error bars; column 2: MSLL, 4: SMSE (of the
// summary file).
void add_bar_plot(const OutputPlotting& p, const char* metric, const char* what, int column, const std::string& caption,
                  OutputPlots& plots) {
  double lo = 0.0, hi = 0.0;
  bool any = false;
  for (std::size_t rank = 0; rank < p.kernels(); ++rank) {
    const gpcomp::train::OutputCvSummary& s = p.kernel(rank).outputs[p.output];
    const gpcomp::train::Spread& v = column == 2 ? s.msll : s.smse;
    if (!std::isfinite(v.mean)) continue;
    const double sd = std::isfinite(v.sd) ? v.sd : 0.0;
    lo = std::min(lo, v.mean - sd);
    hi = std::max(hi, v.mean + sd);
    any = true;
  }
  const std::string title = std::string(p.name).append(": CV ").append(metric).append(" per kernel (mean ± sd over ")
                                .append(std::to_string(p.folds())).append(" folds)");
  if (!any) {
    plots.notes.push_back(std::string("No plot '").append(title).append("': no kernel has a finite value."));
    return;
  }
  if (!(hi > lo)) hi = lo + 1.0;
  const double pad = 0.08 * (hi - lo);
  Plot plot{std::string(p.stem).append("_").append(metric).append(".svg"), title, caption};
  p.script << report::plot_start(plot, 540, 360)
           << "set datafile missing '?'\nset key off\nset xzeroaxis lt -1 lc rgb '#555555'\n"
           << "set ylabel " << report::gp_quote(std::string("CV ").append(metric).append(" ").append(what)) << "\n"
           << "set xrange [-0.6:" << p.kernels() - 1 << ".6]\n" << p.xtics
           << "set yrange [" << report::shortest(lo < 0.0 ? lo - pad : 0.0) << ":"
           << report::shortest(hi > 0.0 ? hi + pad : 0.0) << "]\n"
           << "set style fill solid 0.75 border lc rgb '#333333'\n"
           << "plot " << report::gp_quote(p.stem + "_summary.dat") << " using 1:" << column
           << ":(0.6):6 with boxes lc rgb variable notitle, '' using 1:" << column << ":" << column + 1
           << " with yerrorbars lc rgb '#222222' pt 7 ps 0.5 lw 1.2 notitle\n";
  plots.plots.push_back(plot);
}

// Every fold's value, one line per kernel; offset 0: MSLL, 1: SMSE (of the folds file).
void add_fold_plot(const OutputPlotting& p, const char* metric, int offset, const std::string& caption, OutputPlots& plots) {
  bool any = false;
  for (std::size_t rank = 0; rank < p.kernels(); ++rank) {
    for (std::size_t f = 0; f < p.folds(); ++f) {
      const gpcomp::train::OutputMetrics& m = p.kernel(rank).folds[f][p.output];
      any = any || std::isfinite(offset == 0 ? m.msll : m.smse);
    }
  }
  const std::string title = std::string(p.name).append(": ").append(metric).append(" per fold");
  if (!any) {
    plots.notes.push_back(std::string("No plot '").append(title).append("': no finite values."));
    return;
  }
  Plot plot{std::string(p.stem).append("_").append(metric).append("_folds.svg"), title, caption};
  p.script << report::plot_start(plot, 540, 360)
           << "set datafile missing '?'\nset key below horizontal\n"
           << "set ylabel " << report::gp_quote(std::string(metric).append(" of the held-out fold"))
           << "\nset xrange [0.7:" << p.folds() << ".3]\nset xtics 1 format 'fold %g'\n"
           << (offset == 0 ? "" : "set yrange [0:*]\n") << "plot ";
  for (std::size_t rank = 0; rank < p.kernels(); ++rank) {
    p.script << (rank > 0 ? ", " : "") << (rank == 0 ? report::gp_quote(p.stem + "_folds.dat") : std::string("''"))
             << " using 1:" << 2 + 2 * rank + static_cast<std::size_t>(offset) << " with linespoints pt "
             << 5 + 2 * (rank % 4) << " ps 0.8 lw 1.5 lc rgb '" << colour_hex(rank) << "' title "
             << report::gp_quote(p.kernel(rank).kernel);
  }
  p.script << "\n";
  plots.plots.push_back(plot);
}

// Writes the data files and one script that draws every plot, runs gnuplot, and returns the plots
// per output (their SVG files are in `directory`).
std::vector<OutputPlots> draw_plots(const gpcomp::train::CrossValidationResult& cv, const std::vector<std::size_t>& order,
                                    const std::vector<std::string>& output_names, const std::string& gnuplot,
                                    const fs::path& directory) {
  std::ostringstream script;
  script << report::plot_script_start(directory);
  const std::string xtics = kernel_xtics(cv, order);
  std::vector<OutputPlots> all;
  for (std::size_t o = 0; o < output_names.size(); ++o) {
    const OutputPlotting p{cv, order, o, output_names[o], std::string("o").append(std::to_string(o)), xtics, script};
    OutputPlots plots;
    plots.name = output_names[o];
    write_plot_data(p, directory);
    add_bar_plot(p, "MSLL", "(lower is better)", 2,
                 "Mean standardised log loss of the held-out folds per kernel: the bar is the mean over the folds, the "
                 "whisker one sample standard deviation. Below zero the kernel beats a normal with the training fold's "
                 "mean and variance; lower is better.",
                 plots);
    add_bar_plot(p, "SMSE", "(lower is better)", 4,
                 "Standardised mean squared error of the held-out folds per kernel (0 perfect, 1 predicting the "
                 "training mean): bar the mean over the folds, whisker one sample standard deviation.",
                 plots);
    add_fold_plot(p, "MSLL", 0,
                  "MSLL of every held-out fold, one line per kernel (colours as in the bars). Blocked folds are "
                  "contiguous stretches of the log, so a fold that is hard for every kernel is a part of the motion "
                  "unlike the rest.",
                  plots);
    add_fold_plot(p, "SMSE", 1, "SMSE of every held-out fold, one line per kernel.", plots);
    all.push_back(std::move(plots));
  }
  report::run_plot_script(gnuplot, directory, script.str());
  return all;
}

// ---------------------------------------------------------------- HTML

std::string make_html(const Arguments& args, const json& summary, const gpcomp::train::CrossValidationResult& cv,
                      const std::vector<std::size_t>& order, const std::vector<OutputPlots>& plots,
                      const fs::path& plot_dir) {
  using report::html_escape;
  const std::string data_path = summary.at("data").get<std::string>();
  const report::PageFrame frame{
      .tool = "gp-cv",
      .title = "kernels on " + fs::path(data_path).filename().string(),
      .heading = "GP kernels compared by cross-validation",
      .figure_basis = 520,  // the 540 px wide plots, two to a row
      .figure_max = 560,
      .tool_css = "tr.best td{font-weight:600;background:#f3f8ee}\n"
                  ".swatch{display:inline-block;width:0.8em;height:0.8em;margin-right:6px;border:1px solid #555;"
                  "vertical-align:-1px}\n"};
  const auto join = [](const json& names) {
    std::string text;
    for (const json& n : names) text.append(text.empty() ? "" : ", ").append(n.get<std::string>());
    return text;
  };
  std::string fold_sizes;
  for (const json& n : summary.at("fold_sizes")) fold_sizes.append(fold_sizes.empty() ? "" : ", ").append(n.dump());

  std::ostringstream h;
  h << "<h2>Data and folds</h2>\n<table class=\"info\">\n"
    << "<tr><th>data</th><td><code>" << html_escape(data_path) << "</code> (" << summary.at("rows").dump()
    << " rows, sha256 <code>" << html_escape(summary.at("data_sha256").get<std::string>().substr(0, 12))
    << "</code>)</td></tr>\n"
    << "<tr><th>inputs</th><td>" << html_escape(join(summary.at("inputs"))) << "</td></tr>\n"
    << "<tr><th>outputs</th><td>" << html_escape(join(summary.at("outputs"))) << " (one GP each)</td></tr>\n"
    << "<tr><th>folds</th><td>" << args.folds << " " << html_escape(args.scheme)
    << (args.scheme == "random" ? std::string(" (seed ").append(std::to_string(args.fit.seed)).append(")") : std::string())
    << ", held-out rows per fold: " << html_escape(fold_sizes) << "</td></tr>\n"
    << "<tr><th>fits</th><td>hyperparameters refitted on every training fold: " << html_escape(args.fit.optimizer) << ", "
    << args.fit.restarts << " restarts, at most " << args.fit.max_iters << " iterations per start</td></tr>\n"
    << report::tool_row("gp-cv") << "</table>\n";

  h << "<h2>Ranking</h2>\n<table class=\"ranking\">\n<tr><th>rank</th><th>kernel</th><th>CV MSLL (mean ± sd)</th>"
    << "<th>CV SMSE (mean ± sd)</th><th>LML (all data)</th>";
  if (args.loo) h << "<th>LOO MSLL</th><th>LOO SMSE</th>";
  h << "</tr>\n";
  for (std::size_t rank = 0; rank < order.size(); ++rank) {
    const gpcomp::train::KernelCvResult& r = cv.kernels[order[rank]];
    const bool best = order[rank] == static_cast<std::size_t>(cv.best);
    std::ostringstream lml;
    lml << std::fixed << std::setprecision(2) << r.log_marginal_likelihood;
    h << "<tr" << (best ? " class=\"best\"" : "") << "><td class=\"num\">" << rank + 1 << (best ? " *" : "")
      << "</td><td><span class=\"swatch\" style=\"background:" << colour_hex(rank) << "\"></span><code>"
      << html_escape(r.kernel) << "</code></td><td class=\"num\">" << html_escape(pm(r.msll))
      << "</td><td class=\"num\">" << html_escape(pm(r.smse)) << "</td><td class=\"num\">" << lml.str() << "</td>";
    if (args.loo) {
      h << "<td class=\"num\">" << html_escape(report::shortest(r.loo_msll)) << "</td><td class=\"num\">"
        << html_escape(report::shortest(r.loo_smse)) << "</td>";
    }
    h << "</tr>\n";
  }
  h << "</table>\n";
  if (cv.kernels.front().outputs.size() > 1) {
    h << "<h2>Per output</h2>\n<table class=\"per-output\">\n<tr><th>kernel</th><th>output</th><th>CV MSLL</th>"
      << "<th>CV SMSE</th><th>CV RMSE</th><th>CV NLPD</th></tr>\n";
    for (std::size_t i : order) {
      for (const gpcomp::train::OutputCvSummary& o : cv.kernels[i].outputs) {
        h << "<tr><td><code>" << html_escape(cv.kernels[i].kernel) << "</code></td><td>" << html_escape(o.name)
          << "</td><td class=\"num\">" << html_escape(pm(o.msll)) << "</td><td class=\"num\">" << html_escape(pm(o.smse))
          << "</td><td class=\"num\">" << html_escape(pm(o.rmse)) << "</td><td class=\"num\">" << html_escape(pm(o.nlpd))
          << "</td></tr>\n";
      }
    }
    h << "</table>\n";
  }
  h << "<p style=\"font-size:0.85em;color:#555\">Kernels are ranked by the mean over folds of the held-out MSLL "
       "(averaged over outputs), lowest first; the best is marked *. MSLL: mean negative log predictive density "
       "minus that of a normal with the training fold's mean and variance (negative is better). SMSE: MSE over the "
       "variance of the held-out targets. sd: sample standard deviation over the folds. LML (all data): log "
       "marginal likelihood of the fit on all rows, summed over outputs.</p>\n";

  return report::html_page(frame, h.str(), plots, plot_dir);
}

// ---------------------------------------------------------------- main

// ---------------------------------------------------------------- stages of a run
// run: prepare (data, folds, options) -> cross-validate (under mpirun, spread over the processes)
// -> summary -> plots and HTML -> the best model -> the report folder -> JSON or the table.

// The kernels of every --kernel (each a spec or a ';' list), or the default list.
std::string kernel_list(const Arguments& args) {
  if (args.kernel.empty()) return args.kernels;
  std::string list;
  for (const std::string& k : args.kernel) list.append(list.empty() ? "" : ";").append(k);
  return list;
}

// What the cross-validation starts from: the same on every process (each reads the whole file).
struct CvJob {
  int processes = 1;
  bool speaks = true;  // only the first process prints and writes
  bool write_report = false, write_html = false;
  std::string data_path, gnuplot, fitted_at, data_sha256;
  std::vector<std::string> kernels;
  gpcomp::train::Dataset data;
  std::vector<gpcomp::train::Fold> folds;
  gpcomp::train::FitOptions base;
  bool timed = false;  // the file had a time column
  gpcomp::train::Thinning thinning;
  double guard = 0.0;  // seconds: the folds' guard gap
};

// With the rows' times: thinned (train/thinning.hpp), and the longest residual autocorrelation
// time that reached the threshold, the guard gap of the folds (with a basis). The time is then dropped, so that
// the folds' fits do not measure it again.
double thin_by_time(const Arguments& args, CvJob& job, gpcomp::train::Dataset& runs) {
  job.timed = job.data.time.size() > 0;
  const auto measured = gpcomp::train::residual_autocorrelation(job.data, job.base);
  job.thinning = gpcomp::train::choose_thinning(job.data, job.base, gpcomp::options::thinning_options(args.series), measured);
  const double guard = gpcomp::train::guard_gap(measured, job.base);
  if (static_cast<Eigen::Index>(job.thinning.kept.size()) < job.data.rows()) {
    job.data = gpcomp::train::subset_rows(job.data, job.thinning.kept);
    if (runs.rows() > 0) runs = gpcomp::train::subset_rows(runs, job.thinning.kept);
  }
  return guard;
}

void load_job(const Arguments& args, CvJob& job) {
  if (job.write_html && job.speaks) job.gnuplot = report::require_gnuplot(args.gnuplot, "pass --no-html (report.json only)");
  job.fitted_at = gpcomp::tools::fixed_fitted_at();
  job.kernels = gpcomp::train::split_kernel_list(kernel_list(args));
  const gpcomp::train::FoldScheme scheme = gpcomp::train::fold_scheme_from_name(args.scheme);
  gpcomp::options::thinning_options(args.series);  // its usage errors before the file is read
  job.base = gpcomp::options::to_fit_options(args.fit);
  const gpcomp::train::TimeColumns time =
      gpcomp::options::time_columns(args.series, gpcomp::table::read_csv_header(job.data_path));
  job.data = gpcomp::train::load_dataset(job.data_path, gpcomp::train::split_names(args.inputs),
                                         gpcomp::train::split_names(args.outputs), time);
  if (job.speaks && !job.data.respelled.empty()) {
    std::cerr << gpcomp::table::spelling_note(job.data_path, job.data.respelled) << '\n';
  }
  if (!args.groups.empty() && scheme != gpcomp::train::FoldScheme::blocked) {
    throw Error(ErrorCode::usage, "--groups makes folds of whole runs; it takes no --scheme random");
  }
  gpcomp::train::Dataset runs;
  if (!args.groups.empty()) runs = gpcomp::train::load_dataset(job.data_path, {args.groups}, gpcomp::train::split_names(args.outputs));
  if (time.time.empty() && gpcomp::options::thinning_options(args.series).mode == gpcomp::train::ThinningOptions::Mode::spacing) {
    throw Error(ErrorCode::usage, "--thin SECONDS needs the rows' times: --time COLUMN (" + job.data_path + " has no column t)");
  }
  job.guard = thin_by_time(args, job, runs);
  if (args.groups.empty()) {
    job.folds = gpcomp::train::make_folds(job.data.rows(), args.folds, scheme, args.fit.seed);
  } else {
    job.folds = gpcomp::train::make_run_folds(runs.inputs.col(0), args.folds);
  }
  if (job.timed) {
    job.folds = gpcomp::train::guard_folds(std::move(job.folds), job.data.time,
                                           gpcomp::train::time_runs(job.data.time, job.data.run_labels), job.guard);
    job.data = gpcomp::train::rows_for_fit(std::move(job.data), job.base);
  }
  job.data_sha256 = gpcomp::runtime::sha256_file_hex(job.data_path);
}

gpcomp::train::CrossValidationOptions cv_options(const Arguments& args, bool speaks) {
  gpcomp::train::CrossValidationOptions options;
  options.threads = args.threads;
  options.with_loo = args.loo;
  // Like gp-fit: progress only for a person watching, never into a log.
  if (speaks && !args.quiet && ::isatty(STDERR_FILENO) == 1) {
    auto line = std::make_shared<ProgressLine>();
    options.progress = [line](const gpcomp::train::CvProgress& p) { (*line)(p); };
  }
  return options;
}

#ifdef GPCOMP_WITH_MPI
// Every process must have read the same file (one path may name different files on machines
// without a shared file system).
void check_same_data(const MpiJob& mpi, const std::string& data_sha256) {
  mpi.agree([&] {
    const std::vector<std::string> read = mpi.share(data_sha256);
    for (std::size_t r = 1; r < read.size(); ++r) {
      if (read[r] != read[0]) {
        throw Error(ErrorCode::usage, "process " + std::to_string(r) + " read other data than process 0 (sha256 " +
                                          read[r].substr(0, 12) + " against " + read[0].substr(0, 12) +
                                          "); give every process the same file");
      }
    }
  });
}
#endif

// Loads the job and cross-validates; under mpirun every step is agreed, so that an error is
// reported once and a failed task fails every process alike.
gpcomp::train::CrossValidationResult cross_validate(const Arguments& args, CvJob& job,
                                                    gpcomp::train::CrossValidationOptions& options, const MpiJob* mpi) {
  gpcomp::train::CrossValidationResult cv;
  const auto run_folds = [&] { cv = gpcomp::train::cross_validate(job.data, job.kernels, job.base, job.folds, options); };
#ifdef GPCOMP_WITH_MPI
  if (job.processes > 1) {
    mpi->agree([&] { load_job(args, job); });
    check_same_data(*mpi, job.data_sha256);
    // Cores shared by this machine's processes (the result does not depend on it).
    if (options.threads == 0) {
      options.threads = std::max(1, static_cast<int>(std::thread::hardware_concurrency()) / mpi->processes_on_this_machine());
    }
    options.split = mpi;
    mpi->agree(run_folds);
    return cv;
  }
#else
  (void)mpi;
#endif
  load_job(args, job);
  run_folds();
  return cv;
}

// The best kernel's all-data model with what only the tool knows (fit_gp wrote the rest).
void save_best_model(const Arguments& args, const CvJob& job, const gpcomp::train::KernelCvResult& best) {
  gpcomp::runtime::Model model = best.model;
  model.provenance.tool = std::string("gp-cv ").append(gpcomp::version());
  model.provenance.command_line = args.command_line;
  model.provenance.dataset.sha256 = job.data_sha256;
  model.provenance.cross_validation = {args.folds, args.scheme, best.msll.mean, best.smse.mean};
  if (!job.fitted_at.empty()) model.provenance.fitted_at = job.fitted_at;
  gpcomp::runtime::save_model(model, args.out);
}

// mpi: the job's processes under mpirun, else nullptr (one process, no MPI).
int run(const Arguments& args, const MpiJob* mpi) {
#ifndef GPCOMP_WITH_MPI
  // K copies would each fit every fold and write the same report: refuse.
  if (const int k = gpcomp::tools::launched_processes(); k > 1) {
    throw Error(ErrorCode::usage, "this gp-cv was built without MPI (cmake -DGPCOMP_MPI=ON) and would cross-validate " +
                                      std::to_string(k) + " times over under mpirun; run it as one process");
  }
#endif
  CvJob job;
  job.processes = mpi ? mpi->processes() : 1;
  job.speaks = gpcomp::tools::speaks(mpi);
  job.write_report = !args.report_dir.empty();
  job.write_html = job.write_report && !args.no_html;
  job.data_path = args.data.empty() ? default_dataset() : args.data;
  gpcomp::train::CrossValidationOptions options = cv_options(args, job.speaks);
  const gpcomp::train::CrossValidationResult cv = cross_validate(args, job, options, mpi);
  if (!job.speaks) return 0;
  const std::vector<std::size_t> order(cv.ranking.begin(), cv.ranking.end());

  const fs::path dir(args.report_dir);
  json report_files = nullptr;
  if (job.write_report) {
    std::vector<std::string> files = {(dir / "report.json").string()};
    if (job.write_html) files.push_back((dir / "report.html").string());
    report_files = {{"dir", dir.string()}, {"files", files}};
  }
  json time = nullptr;  // without a time column
  if (job.timed) {
    time = {{"thinning", {{"spacing", job.thinning.spacing}, {"rows", job.thinning.rows},
                          {"rows_kept", job.thinning.kept.size()}, {"reason", job.thinning.reason}}},
            {"guard", job.guard}};
  }
  const json summary = summary_json(args, job.data_path, job.data_sha256, job.data, cv, job.processes,
                                    gpcomp::train::resolve_threads(options.threads), report_files, time);

  // Everything that can fail slowly (gnuplot) happens before the first file is written.
  std::string html;
  if (job.write_html) {
    const report::TemporaryDirectory temporary("gp-cv");
    const std::vector<OutputPlots> plots = draw_plots(cv, order, job.data.output_names, job.gnuplot, temporary.path());
    html = make_html(args, summary, cv, order, plots, temporary.path());
  }
  if (!args.out.empty()) save_best_model(args, job, cv.kernels[static_cast<std::size_t>(cv.best)]);
  if (job.write_report) {
    std::vector<std::pair<std::string, std::string>> files = {{"report.json", summary.dump(2) + "\n"}};
    if (job.write_html) files.emplace_back("report.html", html);
    report::write_report_folder(dir, files);
  }

  if (args.json_output) {
    std::cout << summary.dump(2) << '\n';
  } else {
    if (job.timed) {
      std::cout << "gp-cv: rows kept " << job.thinning.kept.size() << " of " << job.thinning.rows << " (thinning: "
                << job.thinning.reason << "); folds guarded by " << std::setprecision(3) << job.guard << " s\n";
    }
    print_table(args, job.data_path, job.data, cv, order, job.write_html ? (dir / "report.html").string() : std::string());
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Arguments args;
  args.command_line = gpcomp::tools::command_line(argc, argv);
  const gpcomp::tools::LaunchedJob launched(&argc, &argv);  // MPI only when mpirun started us
  const MpiJob* mpi = launched.get();
  const bool speaks = gpcomp::tools::speaks(mpi);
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
  app.add_option("--kernel", args.kernel,
                 "A kernel spec to compare; give it once per kernel, or once with specs separated by ';' "
                 "(default: " + args.kernels + ")")
      ->allow_extra_args(false);
  gpcomp::tools::add_deprecated_alias(app, "gp-cv", "--kernels", "--kernel", args.kernel, speaks);
  app.add_option("--folds", args.folds, "Number of folds K (2 .. rows)")->capture_default_str();
  app.add_option("--scheme", args.scheme,
                 "blocked (contiguous rows; the default, because time-series neighbours leak across random "
                 "folds) or random (a seeded permutation)")
      ->capture_default_str()->check(CLI::IsMember({"blocked", "random"}));
  gpcomp::tools::add_fit_flags(app, args.fit);  // every fold is fitted with them, as gp-fit would
  gpcomp::tools::add_threads_option(app, args.threads, "the fits of every kernel and fold, concurrently");
  app.add_option("--groups", args.groups,
                 "Column of run labels (e.g. gp-residual's trajectory): folds of whole runs, no run split "
                 "between training and test");
  gpcomp::tools::add_series_flags(app, args.series, false);
  app.add_flag("--loo", args.loo,
               "Also report closed-form leave-one-out metrics at the all-data hyperparameters (R&W 5.4.2)");
  gpcomp::tools::add_out_option(app, args.out, "Write the best kernel's all-data model to this file (.json or .cbor)");
  gpcomp::tools::add_deprecated_alias(app, "gp-cv", "--export-best", "--out", args.out, speaks);
  CLI::Option* report_dir = gpcomp::tools::add_report_dir_option(
      app, args.report_dir,
      "Write report.json (what --json prints) and report.html (ranking table, the kernels side by side in plots) "
      "into this folder (default: no report)");
  app.add_flag("--no-html", args.no_html, "With --report-dir: write report.json but no report.html (no gnuplot needed)")
      ->needs(report_dir);
  report::add_gnuplot_option(app, args.gnuplot);
  gpcomp::tools::add_json_flag(app, args.json_output, "the ranking, as report.json");
  gpcomp::tools::add_quiet_flag(app, args.quiet, "the progress of the running fits on a terminal");
  return gpcomp::tools::run_job_command_line(app, "gp-cv", argc, argv, mpi, [&] { return run(args, mpi); });
}
