// gp-eval: scores a frozen GP residual model on a test CSV file and writes a report.
//
//   gp-eval --model MODEL --data TEST.csv [--report-dir DIR] [--json] [--no-report] [--no-html]
//           [--gnuplot PROGRAM] [--error-bound calibrated:P|uniform:P [--out FILE]] [--quiet] [--version]
//           (docs/reference/conventions.md)
//
// The model is loaded through the runtime library and scored by gpcomp::train::evaluate
// (include/gpcomp/train/evaluation.hpp, shared with cross-validation): every row predicted with a
// Predictor asked for the variance of a noisy observation (what a measured residual scatters
// with), the metrics of include/gpcomp/train/metrics.hpp per output, with the training mean and
// variance stored in the model (target_mean, target_scale^2) as the trivial model of MSLL.
//
// The report folder (default reports/<model file stem>) receives report.json (what --json prints),
// predictions.csv and report.html: one self-contained page that needs no other file, network or
// script to show (a few lines of script only record, for the browser test, how many plots were
// laid out), with SVG plots drawn by gnuplot and inlined. gp-eval writes gnuplot scripts and data
// files into a temporary folder and runs gnuplot on them; it never draws itself. All plots are
// rendered before the first report file is written, and the folder is written whole or not at all
// (a new one) or file by file atomically (an existing one), so a failed run leaves an existing report
// as it was. The report machinery is shared with gp-cv: tools/common/html_report.hpp.
//
// Error bounds (gpcomp/runtime/error_bound.hpp, gpcomp/train/error_bound.hpp): the coverage on
// the test rows of the bound the model stores, of the uniform bound of Lederer et al. at 99 %
// where it applies, and of --error-bound's. --out writes the model with that bound
// attached (a calibrated bound calibrates on these rows: its coverage here is in-sample).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>
#include <cstdio>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>
#include <span>
#include <sstream>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "gpcomp/table/csv.hpp"
#include "gpcomp/train/dataset.hpp"
#include "gpcomp/train/error_bound.hpp"
#include "gpcomp/train/evaluation.hpp"
#include "gpcomp/train/metrics.hpp"
#include "gpcomp/runtime/error.hpp"
#include "gpcomp/runtime/model_io.hpp"
#include "gpcomp/runtime/sha256.hpp"
#include "gpcomp/runtime/version.hpp"

#include "common/cli_main.hpp"
#include "common/conventions.hpp"
#include "common/html_report.hpp"

namespace {

namespace fs = std::filesystem;
using gpcomp::Error;
using gpcomp::ErrorCode;
using nlohmann::json;
// The report machinery shared with gp-cv: gnuplot, the page frame, HTML escaping, the report folder.
using gpcomp::tools::report::gp_quote;
using gpcomp::tools::report::html_escape;
using gpcomp::tools::report::OutputPlots;
using gpcomp::tools::report::Plot;
using gpcomp::tools::report::plot_start;
using gpcomp::tools::report::require_gnuplot;
using gpcomp::tools::report::shortest;
using gpcomp::tools::report::TemporaryDirectory;
using gpcomp::tools::report::write_plain_file;
using gpcomp::tools::report::write_report_folder;

struct Arguments {
  std::string model;
  std::string data;
  std::string report_dir;  // empty: reports/<model stem>
  std::string gnuplot = "gnuplot";
  bool json_output = false;
  bool no_report = false;
  bool no_html = false;
  std::string error_bound;  // method:confidence
  std::string out;          // the model with that bound; empty: none
  bool quiet = false;
  int threads = 0;
  std::uint64_t seed = 0;
};

// ---------------------------------------------------------------- evaluation

struct Evaluation {
  std::shared_ptr<const gpcomp::runtime::Model> model;
  std::vector<std::size_t> lines;  // file line of each test row
  Eigen::MatrixXd inputs;          // M x d, raw units
  Eigen::MatrixXd targets;         // M x m
  Eigen::MatrixXd means;           // M x m
  Eigen::MatrixXd stds;            // M x m, or empty without variances
  std::vector<gpcomp::train::OutputMetrics> metrics;
  std::vector<std::string> notes;
  std::optional<gpcomp::train::RegionSplit> region;  // inside / outside the training region
  struct Bound {
    std::string label;  // stored | uniform | requested
    gpcomp::runtime::ErrorBound bound;
    std::vector<double> coverage;
  };
  std::vector<Bound> bounds;
};

std::string join(const std::vector<std::string>& items, const char* separator) {
  std::string text;
  for (const std::string& item : items) {
    if (!text.empty()) text.append(separator);
    text.append(item);
  }
  return text;
}

// Reads the model's columns from the test file (by name), then gpcomp::train::evaluate.
Evaluation evaluate(const std::string& model_path, const std::string& data_path, int threads) {
  Evaluation ev;
  ev.model = gpcomp::runtime::load_model(model_path);
  const gpcomp::runtime::Model& model = *ev.model;
  std::vector<std::string> output_names;
  for (const gpcomp::runtime::OutputModel& o : model.outputs) output_names.push_back(o.name);
  std::vector<std::string> wanted = model.input_names;
  wanted.insert(wanted.end(), output_names.begin(), output_names.end());

  gpcomp::table::CsvColumns columns;
  try {
    columns = gpcomp::table::read_csv_columns(data_path, wanted, 1);
  } catch (const Error& e) {
    if (e.code() != ErrorCode::missing_column) throw;
    std::string message(e.what());
    message.append(" (the model needs inputs ").append(join(model.input_names, ", "));
    message.append(" and outputs ").append(join(output_names, ", ")).append(")");
    throw Error(e.code(), message);
  }
  if (!columns.respelled.empty()) std::cerr << gpcomp::table::spelling_note(data_path, columns.respelled) << '\n';
  const Eigen::Index d = model.input_dim(), m = model.output_dim();
  ev.lines = columns.line_numbers;
  ev.inputs = columns.values.leftCols(d);
  ev.targets = columns.values.rightCols(m);
  gpcomp::train::ModelEvaluation scored =
      gpcomp::train::evaluate(ev.model, gpcomp::train::make_dataset(ev.inputs, ev.targets, model.input_names, output_names),
                              {}, threads);
  ev.means = std::move(scored.means);
  ev.stds = std::move(scored.stds);
  ev.metrics = std::move(scored.metrics);
  ev.notes = std::move(scored.notes);
  ev.region = std::move(scored.region);
  if (!ev.region) ev.notes.push_back("the model records no training region (fitted before it was stored): no inside / outside split");
  return ev;
}

// "calibrated:0.99" -> (method, confidence); a usage error names what was expected.
std::pair<gpcomp::runtime::ErrorBoundMethod, double> parse_error_bound(const std::string& text) {
  const std::size_t colon = text.find(':');
  const auto method = gpcomp::runtime::error_bound_method_from_name(text.substr(0, colon));
  double confidence = 0.0;
  std::size_t used = 0;
  bool number = false;
  if (colon != std::string::npos) {
    try {
      confidence = std::stod(text.substr(colon + 1), &used);
      number = used == text.size() - colon - 1;
    } catch (const std::exception&) {
    }
  }
  if (!method || !number || !(confidence > 0.0 && confidence < 1.0)) {
    throw Error(ErrorCode::usage, "--error-bound '" + text + "': expected calibrated:P or uniform:P with P in (0, 1), e.g. calibrated:0.99");
  }
  return {*method, confidence};
}

// The bounds gp-eval scores: the stored one, the uniform one at 99 % (when it applies and was not
// asked for) and the requested one.
void score_bounds(Evaluation& ev, const Arguments& args,
                  const std::optional<std::pair<gpcomp::runtime::ErrorBoundMethod, double>>& requested) {
  const gpcomp::runtime::Model& model = *ev.model;
  if (!model.has_variance()) return;
  const auto add = [&](const std::string& label, gpcomp::runtime::ErrorBound bound) {
    std::vector<double> coverage = gpcomp::train::error_bound_coverage(model, bound, ev.targets, ev.means, ev.stds);
    ev.bounds.push_back({label, std::move(bound), std::move(coverage)});
  };
  if (model.error_bound.recorded) add("stored", model.error_bound);
  if (!requested || requested->first != gpcomp::runtime::ErrorBoundMethod::uniform) {
    try {
      add("uniform", gpcomp::train::uniform_error_bound(model, 0.99));
    } catch (const Error& e) {
      if (e.code() != ErrorCode::usage) throw;
      ev.notes.push_back(e.what());
    }
  }
  if (requested) {
    add("requested", requested->first == gpcomp::runtime::ErrorBoundMethod::calibrated
                         ? gpcomp::train::calibrated_error_bound(model, ev.targets, ev.means, ev.stds, requested->second,
                                                                 args.data)
                         : gpcomp::train::uniform_error_bound(model, requested->second));
  }
}

// The model file's form of the bound, with its label and its coverage of the test rows.
json bound_json(const Evaluation::Bound& b) {
  json entry = gpcomp::runtime::error_bound_to_json(b.bound);
  entry["label"] = b.label;
  entry["coverage"] = b.coverage;
  return entry;
}

// "exact GP, 500 training rows" / "vfe, 512 inducing inputs": what the model's predictions cost.
std::string model_size_text(const gpcomp::runtime::Model& model) {
  if (model.sparse()) return std::string(gpcomp::runtime::method_name(model.method)) + ", " + std::to_string(model.basis_rows(0)) + " inducing inputs";
  return (model.method == gpcomp::runtime::ModelMethod::sod ? std::string("exact GP on a subset, ") : std::string("exact GP, ")) +
         std::to_string(model.training_rows()) + " training rows";
}

json summary_json(const Evaluation& ev, const std::string& model_path, const std::string& data_path,
                  const json& report) {
  const gpcomp::runtime::Model& model = *ev.model;
  json outputs = json::array();
  for (std::size_t o = 0; o < ev.metrics.size(); ++o) {
    json entry = gpcomp::train::metrics_to_json(ev.metrics[o]);
    const gpcomp::runtime::OutputModel& out = model.outputs[o];
    if (ev.region) {
      entry["inside_training_region"] = gpcomp::train::metrics_to_json(ev.region->inside[o]);
      entry["outside_training_region"] = gpcomp::train::metrics_to_json(ev.region->outside[o]);
    }
    entry["kernel"] = out.kernel.spec();
    entry["training_mean"] = out.target_mean;
    entry["training_variance"] = out.target_scale * out.target_scale;
    outputs.push_back(std::move(entry));
  }
  std::vector<std::string> output_names;
  for (const gpcomp::runtime::OutputModel& o : model.outputs) output_names.push_back(o.name);
  json region = nullptr;
  if (ev.region) {
    region["definition"] =
        "Euclidean distance of the standardised inputs to the nearest input the model stores (training rows, or "
        "inducing inputs); outside: beyond the 95th percentile of the training rows' such distances at fit time";
    region["max_distance"] = ev.region->max_distance;
    region["rows_outside"] = ev.region->rows_outside;
    region["share_outside"] =
        static_cast<double>(ev.region->rows_outside) / static_cast<double>(std::max<Eigen::Index>(1, ev.targets.rows()));
  }
  return {{"tool", "gp-eval"},
          {"version", gpcomp::version()},
          {"model", model_path},
          {"model_sha256", gpcomp::runtime::sha256_file_hex(model_path)},
          {"method", gpcomp::runtime::method_name(model.method)},
          {"training_rows", model.training_rows()},
          {"inducing_inputs", model.sparse() ? json(model.basis_rows(0)) : json(nullptr)},
          {"data", data_path},
          {"data_sha256", gpcomp::runtime::sha256_file_hex(data_path)},
          {"rows", ev.targets.rows()},
          {"inputs", model.input_names},
          {"outputs", output_names},
          {"has_variance", model.has_variance()},
          {"variance", model.has_variance() ? json("observation (latent + noise)") : json(nullptr)},
          {"training_region", region},
          {"error_bounds", [&] {
             json bounds = json::array();
             for (const Evaluation::Bound& b : ev.bounds) bounds.push_back(bound_json(b));
             return bounds;
           }()},
          {"metrics", std::move(outputs)},
          {"notes", ev.notes},
          {"report", report}};
}

// ---------------------------------------------------------------- text output

std::string number_text(double value, int precision = 6) {
  if (!std::isfinite(value)) return "n/a";
  std::ostringstream out;
  out << std::setprecision(precision) << value;
  return out.str();
}

std::string percent_text(double share) {
  if (!std::isfinite(share)) return "n/a";
  std::ostringstream out;
  out << std::fixed << std::setprecision(2) << 100.0 * share << " %";
  return out.str();
}

// One row per metric, one column per output: (label, value per output).
std::vector<std::pair<std::string, std::vector<std::string>>> metric_rows(const Evaluation& ev, bool calibration) {
  std::vector<std::pair<std::string, std::vector<std::string>>> rows;
  const auto add = [&](const std::string& label, auto value_of) {
    std::vector<std::string> values;
    for (const gpcomp::train::OutputMetrics& m : ev.metrics) values.push_back(value_of(m));
    rows.emplace_back(label, std::move(values));
  };
  using M = gpcomp::train::OutputMetrics;
  add("RMSE", [](const M& m) { return number_text(m.rmse); });
  add("MAE", [](const M& m) { return number_text(m.mae); });
  add("max |error|", [](const M& m) { return number_text(m.max_abs_error); });
  add("SMSE", [](const M& m) { return number_text(m.smse); });
  add("R^2", [](const M& m) { return number_text(m.r_squared); });
  add("explained vs zero", [](const M& m) { return percent_text(m.explained_vs_zero); });
  add("NLPD", [](const M& m) { return number_text(m.nlpd); });
  add("MSLL", [](const M& m) { return number_text(m.msll); });
  add("mean predictive std", [](const M& m) { return number_text(m.mean_std); });
  add("coverage 1 sigma (68.27 %)", [](const M& m) { return percent_text(m.coverage_1sigma); });
  add("coverage 2 sigma (95.45 %)", [](const M& m) { return percent_text(m.coverage_2sigma); });
  for (std::size_t k = 0; calibration && k < gpcomp::train::calibration_levels.size(); ++k) {
    std::ostringstream label;
    label << "calibration " << std::setw(2) << std::lround(100.0 * gpcomp::train::calibration_levels[k]) << " %";
    add(label.str(), [k](const M& m) { return m.has_std ? percent_text(m.calibration[k].empirical) : std::string("n/a"); });
  }
  add("test rows", [](const M& m) { return std::to_string(m.count); });
  add("test target std", [](const M& m) { return number_text(std::sqrt(m.target_variance)); });
  if (ev.region) {  // the same metrics on the rows inside and outside the training region
    const auto add_split = [&](const std::string& label, auto value_of) {
      for (int part = 0; part < 2; ++part) {
        std::vector<std::string> values;
        for (std::size_t o = 0; o < ev.metrics.size(); ++o) {
          const M& m = part == 0 ? ev.region->inside[o] : ev.region->outside[o];
          values.push_back(m.count == 0 ? std::string("n/a") : value_of(m));
        }
        rows.emplace_back(label + (part == 0 ? " inside" : " outside"), std::move(values));
      }
    };
    add_split("rows", [](const M& m) { return std::to_string(m.count); });
    add_split("RMSE", [](const M& m) { return number_text(m.rmse); });
    add_split("coverage 1 sigma", [](const M& m) { return percent_text(m.coverage_1sigma); });
    add_split("coverage 2 sigma", [](const M& m) { return percent_text(m.coverage_2sigma); });
  }
  return rows;
}

void print_table(const Evaluation& ev, const std::string& model_path, const std::string& data_path,
                 const std::string& report_html) {
  const gpcomp::runtime::Model& model = *ev.model;
  std::cout << "gp-eval: model " << model_path << " (" << model.outputs[0].kernel.spec() << ", "
            << model_size_text(model) << ") on " << data_path << ": " << ev.targets.rows() << " rows\n";
  if (model.has_variance()) std::cout << "predictive std: of a new observation (latent + noise variance)\n";
  for (const std::string& note : ev.notes) std::cout << "note: " << note << '\n';
  if (ev.region) {
    std::cout << "training region: " << ev.region->rows_outside << " of " << ev.targets.rows()
              << " test rows outside it (standardised distance to the nearest stored input beyond the training rows' 95th percentile, "
              << number_text(ev.region->max_distance, 4) << ")\n";
  }
  const auto rows = metric_rows(ev, true);
  std::size_t label_width = 0;
  for (const auto& [label, values] : rows) label_width = std::max(label_width, label.size());
  std::vector<std::size_t> widths;
  for (const gpcomp::train::OutputMetrics& m : ev.metrics) widths.push_back(std::max<std::size_t>(14, m.name.size() + 2));
  std::cout << '\n' << std::left << std::setw(static_cast<int>(label_width)) << "metric" << std::right;
  for (std::size_t o = 0; o < ev.metrics.size(); ++o) {
    std::cout << std::setw(static_cast<int>(widths[o])) << ev.metrics[o].name;
  }
  std::cout << '\n';
  for (const auto& [label, values] : rows) {
    std::cout << std::left << std::setw(static_cast<int>(label_width)) << label << std::right;
    for (std::size_t o = 0; o < values.size(); ++o) std::cout << std::setw(static_cast<int>(widths[o])) << values[o];
    std::cout << '\n';
  }
  if (!ev.bounds.empty()) {
    std::cout << "\nerror bounds |y - mean| <= beta sigma + offset: beta, offset and the share of test rows inside, per output\n";
    for (const Evaluation::Bound& b : ev.bounds) {
      std::cout << "  " << std::left << std::setw(10) << b.label << std::right << gpcomp::runtime::error_bound_method_name(b.bound.method)
                << ' ' << percent_text(b.bound.confidence) << " (sigma "
                << gpcomp::runtime::variance_kind_name(b.bound.variance) << "):";
      for (std::size_t o = 0; o < b.coverage.size(); ++o) {
        std::cout << "  " << ev.metrics[o].name << " beta " << number_text(b.bound.beta[o], 4) << ", offset "
                  << number_text(b.bound.offset[o], 3) << ", " << percent_text(b.coverage[o]);
      }
      std::cout << '\n';
    }
    std::cout << "  (a latent bound is of the noise-free function: against noisy labels it covers less where the noise exceeds it)\n";
  }
  if (!report_html.empty()) std::cout << "\nreport: " << report_html << '\n';
}

// ---------------------------------------------------------------- files

std::string predictions_csv(const Evaluation& ev) {
  const gpcomp::runtime::Model& model = *ev.model;
  std::string text = "row,line";
  for (const std::string& name : model.input_names) text.append(",").append(name);
  for (const gpcomp::runtime::OutputModel& o : model.outputs) {
    text.append(",").append(o.name).append(",").append(o.name).append("_mean");
    if (ev.stds.size() > 0) text.append(",").append(o.name).append("_std");
  }
  text.append("\n");
  for (Eigen::Index i = 0; i < ev.targets.rows(); ++i) {
    text.append(std::to_string(i)).append(",").append(std::to_string(ev.lines[static_cast<std::size_t>(i)]));
    for (Eigen::Index k = 0; k < ev.inputs.cols(); ++k) text.append(",").append(shortest(ev.inputs(i, k)));
    for (Eigen::Index o = 0; o < ev.targets.cols(); ++o) {
      text.append(",").append(shortest(ev.targets(i, o))).append(",").append(shortest(ev.means(i, o)));
      if (ev.stds.size() > 0) text.append(",").append(shortest(ev.stds(i, o)));
    }
    text.append("\n");
  }
  return text;
}

// ---------------------------------------------------------------- plots

// Writes the data files and one script that draws every plot, runs gnuplot, and returns the plots
// per output (their SVG files are in `directory`).
std::vector<OutputPlots> draw_plots(const Evaluation& ev, const std::string& gnuplot, const fs::path& directory) {
  const bool with_std = ev.stds.size() > 0;
  std::ostringstream script;
  script << gpcomp::tools::report::plot_script_start(directory);
  std::vector<OutputPlots> all;
  for (std::size_t o = 0; o < ev.metrics.size(); ++o) {
    const gpcomp::train::OutputMetrics& m = ev.metrics[o];
    const std::string name = m.name;
    const std::string stem = std::string("o").append(std::to_string(o));
    const Eigen::Index col = static_cast<Eigen::Index>(o);
    const Eigen::Index rows = ev.targets.rows();

    // Data: index, measured, mean, std.
    std::string data;
    double lo = std::min(ev.targets.col(col).minCoeff(), ev.means.col(col).minCoeff());
    double hi = std::max(ev.targets.col(col).maxCoeff(), ev.means.col(col).maxCoeff());
    const Eigen::VectorXd error = ev.targets.col(col) - ev.means.col(col);
    for (Eigen::Index i = 0; i < rows; ++i) {
      data.append(std::to_string(i)).append(" ").append(shortest(ev.targets(i, col))).append(" ");
      data.append(shortest(ev.means(i, col))).append(" ").append(with_std ? shortest(ev.stds(i, col)) : "0").append("\n");
    }
    write_plain_file(directory / (stem + ".dat"), data);
    OutputPlots plots;
    plots.name = name;

    // (a) prediction with 2-sigma band against the measurement, over the sample index.
    Plot series{stem + "_series.svg",
                name + (with_std ? ": prediction and 2-sigma band vs measured" : ": prediction vs measured"),
                with_std ? "GP mean (red) with the band mean \u00b1 2 std of a new observation (blue) and the measured "
                           "residual (black), per test row in file order."
                         : "GP mean (red) and measured residual (black), per test row in file order; the model has "
                           "no variances, so there is no band.",
                true};
    script << plot_start(series, 1100, 380)
           << "set xlabel 'test sample index'\nset ylabel " << gp_quote(name) << "\n"
           << "set key outside right top vertical\nset xrange [0:" << std::max<Eigen::Index>(rows - 1, 1) << "]\n"
           << "plot ";
    if (with_std) {
      script << gp_quote(stem + ".dat")
             << " using 1:($3-2*$4):($3+2*$4) with filledcurves fc rgb '#9ecae1' fs solid 0.6 noborder"
                " title 'mean +- 2 std', ";
    }
    script << gp_quote(stem + ".dat") << " using 1:2 with lines lc rgb '#222222' lw 0.8 title 'measured', "
           << "'' using 1:3 with lines lc rgb '#d62728' lw 1.2 title 'GP mean'\n";
    plots.plots.push_back(series);

    // (b) parity: predicted against measured, on equal axes.
    if (!(hi > lo)) {
      lo -= 1.0;
      hi += 1.0;
    }
    const double pad = 0.04 * (hi - lo);
    Plot parity{stem + "_parity.svg", name + ": parity, predicted vs measured",
                "Each test row at (measured, predicted); on the dashed line y = x the prediction is exact.", false};
    script << plot_start(parity, 380, 380)
           << "set size square\nset xlabel 'measured'\nset ylabel 'predicted'\nset key top left\n"
           << "set xrange [" << shortest(lo - pad) << ":" << shortest(hi + pad) << "]\n"
           << "set yrange [" << shortest(lo - pad) << ":" << shortest(hi + pad) << "]\n"
           << "plot x with lines lc rgb '#888888' dt 2 title 'y = x', " << gp_quote(stem + ".dat")
           << " using 2:3 with points pt 7 ps 0.3 lc rgb '#1f77b4' title 'test rows'\n";
    plots.plots.push_back(parity);

    // (c) error histogram with the normal of the same RMS for comparison.
    const double e_lo = error.minCoeff(), e_hi = error.maxCoeff();
    const double bins = std::clamp(std::round(std::sqrt(static_cast<double>(rows))), 5.0, 60.0);
    const double width = e_hi > e_lo ? (e_hi - e_lo) / bins : 1.0;
    Plot histogram{stem + "_histogram.svg", name + ": error histogram (measured - predicted)",
                   "Counts of the error in bins; the red curve is a normal with the same RMS (the RMSE).", false};
    script << plot_start(histogram, 380, 380)
           << "set xlabel 'error'\nset ylabel 'count'\nset key top right\nset samples 300\n"
           << "set style fill solid 0.6 border lc rgb '#1f4e79'\n"
           << "w = " << shortest(width) << "\nn = " << rows << "\nr = " << shortest(m.rmse) << "\n"
           << "set boxwidth w\n"
           << "set xrange [" << shortest(e_lo - width) << ":" << shortest(e_hi + width) << "]\n"
           << "plot " << gp_quote(stem + ".dat")
           << " using (w*floor(($2-$3)/w)+w/2):(1.0) smooth frequency with boxes lc rgb '#1f77b4' title 'test rows'";
    if (m.rmse > 0.0) {
      script << ", n*w*exp(-0.5*(x/r)**2)/(r*sqrt(2*pi)) with lines lc rgb '#d62728' lw 1.5 title 'normal, sd = RMSE'";
    }
    script << "\n";
    plots.plots.push_back(histogram);

    // (d) calibration curve.
    if (m.has_std) {
      std::string cal;
      for (const gpcomp::train::CalibrationPoint& c : m.calibration) {
        cal.append(shortest(c.nominal)).append(" ").append(shortest(c.empirical)).append("\n");
      }
      write_plain_file(directory / (stem + "_calibration.dat"), cal);
      Plot calibration{stem + "_calibration.svg", name + ": calibration, empirical vs nominal coverage",
                       "Share of test rows inside the central predictive interval of each nominal level; below the "
                       "diagonal the intervals are too narrow (overconfident), above it too wide.",
                       false};
      script << plot_start(calibration, 380, 380)
             << "set size square\nset xlabel 'nominal level'\nset ylabel 'empirical coverage'\nset key top left\n"
             << "set xrange [0:1]\nset yrange [0:1]\n"
             << "plot x with lines lc rgb '#888888' dt 2 title 'calibrated', " << gp_quote(stem + "_calibration.dat")
             << " using 1:2 with linespoints pt 7 ps 0.7 lc rgb '#d62728' title 'model'\n";
      plots.plots.push_back(calibration);
    } else {
      plots.notes.push_back("No calibration curve: the model has no variances.");
    }
    all.push_back(std::move(plots));
  }
  gpcomp::tools::report::run_plot_script(gnuplot, directory, script.str());
  return all;
}

// ---------------------------------------------------------------- HTML

std::string make_html(const Evaluation& ev, const json& summary, const std::vector<OutputPlots>& plots,
                      const fs::path& plot_dir) {
  const gpcomp::runtime::Model& model = *ev.model;
  const std::string model_path = summary.at("model").get<std::string>();
  const std::string data_path = summary.at("data").get<std::string>();
  const gpcomp::tools::report::PageFrame frame{
      .tool = "gp-eval",
      .title = fs::path(model_path).filename().string() + " on " + fs::path(data_path).filename().string(),
      .heading = "GP residual model evaluation",
      .figure_basis = 360,  // the 380 px square plots, three to a row
      .figure_max = 380,
      .tool_css = ".summary{display:flex;flex-wrap:wrap;column-gap:32px}.summary h2{margin-top:12px}\n"};

  std::ostringstream h;
  for (const std::string& note : ev.notes) h << "<p class=\"note\">Note: " << html_escape(note) << "</p>\n";
  h << "<div class=\"summary\">\n<div>\n<h2>Model and test data</h2>\n"
    << "<table class=\"info\">\n"
    << "<tr><th>model</th><td><code>" << html_escape(model_path) << "</code> (" << html_escape(model_size_text(model))
    << ", sha256 <code>" << html_escape(summary.at("model_sha256").get<std::string>().substr(0, 12))
    << "</code>)</td></tr>\n"
    << "<tr><th>test data</th><td><code>" << html_escape(data_path) << "</code> (" << ev.targets.rows()
    << " rows, sha256 <code>" << html_escape(summary.at("data_sha256").get<std::string>().substr(0, 12))
    << "</code>)</td></tr>\n"
    << "<tr><th>inputs</th><td>" << html_escape(join(model.input_names, ", ")) << "</td></tr>\n";
  for (const gpcomp::runtime::OutputModel& o : model.outputs) {
    h << "<tr><th>output " << html_escape(o.name) << "</th><td>kernel <code>" << html_escape(o.kernel.spec())
      << "</code>, training mean " << html_escape(number_text(o.target_mean)) << ", std "
      << html_escape(number_text(o.target_scale)) << "</td></tr>\n";
  }
  h << "<tr><th>predictive std</th><td>"
    << (model.has_variance() ? "of a new observation (latent + noise variance)" : "none (mean-only model)")
    << "</td></tr>\n"
    << gpcomp::tools::report::tool_row("gp-eval") << "</table>\n</div>\n";

  h << "<div>\n<h2>Metrics</h2>\n<table class=\"metrics\">\n<tr><th>metric</th>";
  for (const gpcomp::train::OutputMetrics& m : ev.metrics) h << "<th>" << html_escape(m.name) << "</th>";
  h << "</tr>\n";
  for (const auto& [label, values] : metric_rows(ev, false)) {
    h << "<tr><th>" << html_escape(label) << "</th>";
    for (const std::string& v : values) h << "<td class=\"num\">" << html_escape(v) << "</td>";
    h << "</tr>\n";
  }
  h << "</table>\n</div>\n</div>\n";
  if (model.has_variance()) {
    h << "<h2>Calibration</h2>\n<table class=\"calibration\">\n<tr><th>coverage at nominal level</th>";
    for (double p : gpcomp::train::calibration_levels) h << "<th>" << std::lround(100.0 * p) << " %</th>";
    h << "</tr>\n";
    for (const gpcomp::train::OutputMetrics& m : ev.metrics) {
      h << "<tr><th>" << html_escape(m.name) << "</th>";
      for (const gpcomp::train::CalibrationPoint& c : m.calibration) {
        h << "<td class=\"num\">" << html_escape(percent_text(c.empirical)) << "</td>";
      }
      h << "</tr>\n";
    }
    h << "</table>\n";
  }
  h
    << "<p style=\"font-size:0.85em;color:#555\">SMSE: MSE over the variance of the test targets (0 perfect, 1 "
       "predicting their mean). Explained vs zero: 1 - sum e<sup>2</sup> / sum y<sup>2</sup>, the share of the "
       "residual removed compared with no compensation. NLPD: mean negative log predictive density (nats). MSLL: NLPD "
       "minus that of a normal with the training mean and variance (negative is better). Coverage and calibration: "
       "share of rows inside central predictive intervals, against the nominal level.</p>\n";

  return gpcomp::tools::report::html_page(frame, h.str(), plots, plot_dir);
}

// ---------------------------------------------------------------- main

int run(const Arguments& args) {
  const bool write_report = !args.no_report;
  const bool write_html = write_report && !args.no_html;
  std::string gnuplot;
  if (write_html) {
    gnuplot = require_gnuplot(args.gnuplot, "pass --no-html (report.json and predictions.csv only) or --no-report");
  }

  if (!args.out.empty() && args.error_bound.empty()) {
    throw Error(ErrorCode::usage, "--out writes the model with the bound of --error-bound; give --error-bound");
  }
  std::optional<std::pair<gpcomp::runtime::ErrorBoundMethod, double>> requested;
  if (!args.error_bound.empty()) requested = parse_error_bound(args.error_bound);
  Evaluation ev = evaluate(args.model, args.data, args.threads);
  score_bounds(ev, args, requested);
  if (!args.error_bound.empty() && ev.bounds.empty()) {
    throw Error(ErrorCode::usage, args.model + ": --error-bound needs a model with variances");
  }

  json report = nullptr;
  fs::path dir;
  if (write_report) {
    dir = args.report_dir.empty() ? fs::path("reports") / fs::path(args.model).stem() : fs::path(args.report_dir);
    std::vector<std::string> files = {(dir / "report.json").string(), (dir / "predictions.csv").string()};
    if (write_html) files.push_back((dir / "report.html").string());
    report = {{"dir", dir.string()}, {"files", files}};
  }
  const json summary = summary_json(ev, args.model, args.data, report);

  // Everything that can fail slowly (the plots) happens before the first file is written; then
  // the model (checked as it is serialised, written atomically), then the report folder.
  std::string html;
  if (write_html) {
    const TemporaryDirectory temporary("gp-eval");
    const std::vector<OutputPlots> plots = draw_plots(ev, gnuplot, temporary.path());
    html = make_html(ev, summary, plots, temporary.path());
  }
  if (!args.out.empty()) {
    gpcomp::runtime::Model bounded = *ev.model;
    bounded.error_bound = ev.bounds.back().bound;
    gpcomp::runtime::save_model(bounded, args.out);
  }
  if (write_report) {
    std::vector<std::pair<std::string, std::string>> files = {{"predictions.csv", predictions_csv(ev)},
                                                              {"report.json", summary.dump(2) + "\n"}};
    if (write_html) files.emplace_back("report.html", std::move(html));
    write_report_folder(dir, files);
  }

  if (args.json_output) {
    std::cout << summary.dump(2) << '\n';
  } else {
    print_table(ev, args.model, args.data, write_html ? (dir / "report.html").string() : std::string());
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Arguments args;
  CLI::App app{"gp-eval: score a GP residual model on a test CSV file (accuracy, calibration) and write a report.\n"
               "Columns are matched by name against the model's inputs and outputs; other columns are ignored.\n"
               "Predictive standard deviations are those of a new observation (latent + noise variance)."};
  app.add_option("--model", args.model, "Model file written by gp-fit (.json or .cbor)")->required();
  app.add_option("--data", args.data, "Test CSV file with the model's input and output columns")->required();
  gpcomp::tools::add_report_dir_option(
      app, args.report_dir, "Folder for report.json, predictions.csv and report.html (default: reports/<model file stem>)");
  gpcomp::tools::add_json_flag(app, args.json_output, "the contents of report.json");
  app.add_flag("--no-report", args.no_report, "Write no report folder, only print the metrics");
  app.add_flag("--no-html", args.no_html, "Write report.json and predictions.csv but no report.html (no gnuplot needed)");
  gpcomp::tools::report::add_gnuplot_option(app, args.gnuplot);
  app.add_option("--error-bound", args.error_bound,
                 "Compute an error bound |y - mean| <= beta sigma + offset and report its coverage: calibrated:P (beta the "
                 "P-quantile of |error| / sigma on these rows) or uniform:P (Lederer et al. 2019, exact se / matern52 models)");
  gpcomp::tools::add_out_option(app, args.out, "Write the model with the --error-bound bound stored in it (.json or .cbor)");
  gpcomp::tools::add_deprecated_alias(app, "gp-eval", "--model-out", "--out", args.out);
  gpcomp::tools::add_quiet_flag(app, args.quiet, "gp-eval prints its table on stdout, nothing else on stderr");
  gpcomp::tools::add_threads_option(app, args.threads, "the batch prediction's; the results do not depend on them");
  gpcomp::tools::add_seed_option(app, args.seed, "gp-eval draws nothing at random; taken for a uniform command line");
  return gpcomp::tools::run_command_line(app, "gp-eval", argc, argv, [&] { return run(args); });
}
