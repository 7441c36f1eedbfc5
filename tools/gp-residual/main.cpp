// gp-residual: a raw robot log and a URDF to the residual data set gp-fit consumes.
//
//   gp-residual --log LOG.csv --urdf ROBOT.urdf [--base L --tip L] [--gravity X,Y,Z]
//               --q q1,... [--dq dq1,...] [--ddq ddq1,...] --tau tau1,... [--tau-scale S,...] (--time t | --dt S)
//               [--run COLUMN] [--differentiate central|savgol:W:P] [--lowpass HZ] [--max-gap F]
//               [--trim N] [--features q,dq,ddq] [--out RESIDUALS.csv] [--quiet] [--json] [--version]
//   gp-residual --bag BAG --urdf ROBOT.urdf [--topic T ...] [--time-source header|receive] [the same
//               filter, trim and feature flags]: joints found by the URDF's names
//   gp-residual --bag BAG [--topic T ...] [--time-source ...] --out LOG.csv: the bag's table
//   gp-residual (--log ... | --bag ...) --urdf ROBOT.urdf --check [--json] [--strict] [--min-r2 R]
//               [--report-dir DIR]: the convention check alone (it is in every summary too)
//               (docs/reference/conventions.md)
//
// residual = tau - tau_nom(q, dq, ddq), with tau_nom from the URDF chain (KDL recursive
// Newton-Euler) and missing velocities and accelerations differentiated from the log (see
// gpcomp/dynamics/residual_log.hpp). The output's first line is "# gp-residual <the arguments>";
// it is written atomically, so a failed run leaves nothing behind.
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "gpcomp/bag/joint_state_log.hpp"
#include "gpcomp/dynamics/convention_check.hpp"
#include "gpcomp/dynamics/nominal_model.hpp"
#include "gpcomp/dynamics/residual_log.hpp"
#include "gpcomp/options/residual_settings.hpp"
#include "gpcomp/runtime/error.hpp"
#include "gpcomp/runtime/version.hpp"
#include "gpcomp/table/csv.hpp"

#include "common/chain_flags.hpp"
#include "common/cli_main.hpp"
#include "common/conventions.hpp"
#include "common/flag_names.hpp"
#include "common/html_report.hpp"
#include "check_report.hpp"

namespace {

namespace dyn = gpcomp::dynamics;

struct Arguments {
  std::string log;
  std::string bag;
  std::string urdf;
  gpcomp::options::ResidualSettings settings;
  gpcomp::options::BagSettings bag_settings;
  gpcomp::dynamics::ConventionCheckOptions check;
  bool check_only = false;
  bool strict = false;
  std::string report_dir;
  std::string gnuplot = "gnuplot";
  std::string out;
  bool quiet = false;
  bool json = false;
  int threads = 0;
  std::uint64_t seed = 0;
};

void add_options(CLI::App& app, Arguments& a) {
  gpcomp::options::ResidualSettings& s = a.settings;
  auto* log = app.add_option("--log", a.log, "Robot log (CSV with a header row)");
  auto* bag = app.add_option("--bag", a.bag, "ROS 2 bag instead of --log: a bag folder (metadata.yaml), a .db3 or an .mcap file");
  app.add_option("--topic", a.bag_settings.topic,
                 "sensor_msgs/msg/JointState topics of the bag; several merge, the first that carries a quantity gives it")
      ->delimiter(',')
      ->capture_default_str();
  app.add_option("--time-source", a.bag_settings.time_source, "Time of a bag's message: header (its stamp) or receive (the recorder's)")
      ->capture_default_str();
  log->excludes(bag);
  bag->excludes(log);
  app.add_option("--urdf", a.urdf, "URDF of the robot: the nominal model (required, except to export a bag's table)");
  gpcomp::tools::add_chain_flags(app, s.chain);
  std::vector<CLI::Option*> columns;
  columns.push_back(app.add_option("--q", s.q, "Joint position columns, base to tip")->delimiter(','));
  columns.push_back(app.add_option("--dq", s.dq, "Joint velocity columns (default: differentiate q)")->delimiter(','));
  columns.push_back(app.add_option("--ddq", s.ddq, "Joint acceleration columns (default: differentiate dq, or q twice)")->delimiter(','));
  columns.push_back(app.add_option("--tau", s.tau, "Joint torque columns (measured or commanded) [N m]")->delimiter(','));
  app.add_option("--tau-scale", s.tau_scale, "Per joint, a factor on the logged torque: a sign (-1) or units (0.001)")->delimiter(',');
  auto* time = app.add_option("--time", s.time, "Time column [s], strictly increasing inside a run");
  auto* dt = app.add_option("--dt", s.dt, "Fixed sample period [s] instead of a time column")->check(CLI::PositiveNumber);
  time->excludes(dt);
  dt->excludes(time);
  columns.push_back(time);
  columns.push_back(dt);
  columns.push_back(app.add_option("--run", s.run, "Column numbering the runs (trajectories) of the log; one block of rows each"));
  for (CLI::Option* column : columns) bag->excludes(column);  // a bag's columns come from its joint names
  auto* check = app.add_flag("--check", a.check_only,
                             "Only check the log's conventions against the URDF (R^2 per joint, other orders, signs, scales, shifts); "
                             "write no data set");
  app.add_flag("--strict", a.strict, "Exit 18, writing no data set, when the check finds a joint's torque not explained");
  app.add_option("--min-r2", a.check.min_r2, "The R^2 a joint's fitted line must reach for its torque to count as explained")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  gpcomp::tools::add_report_dir_option(app, a.report_dir,
                                       "Folder for the check's report: check.json and report.html (measured against nominal torque per "
                                       "joint, before and after the suggested mapping)");
  gpcomp::tools::report::add_gnuplot_option(app, a.gnuplot);
  app.add_option("--differentiate", s.differentiate,
                 "Derivatives of missing dq/ddq: central (3-point) or savgol:W:P (Savitzky-Golay, window W, order P)")
      ->capture_default_str();
  app.add_option("--lowpass", s.lowpass, "Zero-phase 2nd-order Butterworth low-pass of every logged signal [Hz]")
      ->check(CLI::PositiveNumber);
  app.add_option("--max-gap", s.max_gap, "A time step above F x the run's median step is an error")->capture_default_str();
  app.add_option("--trim", s.trim, "Leave out N rows at each end of every run (one-sided stencils, filter edges)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--features", s.features, "Input columns of the output: any of q,dq,ddq")->capture_default_str();
  gpcomp::tools::add_out_option(app, a.out, "Residual data set to write (default: standard output)")->excludes(check);
  gpcomp::tools::add_quiet_flag(app, a.quiet, "the summary line");
  gpcomp::tools::add_json_flag(app, a.json, "the summary; needs --out, as the data would share stdout");
  gpcomp::tools::add_threads_option(app, a.threads, "gp-residual works on one thread; taken for a uniform command line");
  gpcomp::tools::add_seed_option(app, a.seed, "gp-residual draws nothing at random; taken for a uniform command line");
}


nlohmann::json bag_json(const Arguments& a, const gpcomp::bag::JointStateLog& log) {
  return {{"path", a.bag},
          {"topics", a.bag_settings.topic},
          {"time_source", a.bag_settings.time_source},
          {"start_time_ns", log.start_ns},
          {"velocity", log.velocity},
          {"other_joints", log.other_joints}};
}

// The convention check as JSON: `joints` with each joint's figures, for scripts to act on.
nlohmann::json check_json(const dyn::ConventionReport& report, const dyn::ConventionCheckOptions& options) {
  nlohmann::json joints = nlohmann::json::array();
  for (const dyn::JointConvention& j : report.joints) {
    joints.push_back({{"name", j.name},
                      {"torque_column", j.torque_column},
                      {"r2", j.r2},
                      {"gain", j.gain},
                      {"offset", j.offset},
                      {"fit_r2", j.fit_r2},
                      {"best_column", j.best_column},
                      {"best_sign", j.best_sign},
                      {"best_gain", j.best_gain},
                      {"best_r2", j.best_r2},
                      {"shift_s", j.shift_seconds},
                      {"shift_r2", j.shift_r2},
                      {"run_offsets", j.run_offsets},
                      {"explained", j.explained},
                      {"findings", j.findings}});
  }
  nlohmann::json advice = nlohmann::json::array();
  for (const std::string& line : report.advice) advice.push_back(gpcomp::tools::with_flag_names(line));
  return {{"joints", joints},
          {"explained", report.explained},
          {"min_r2", options.min_r2},
          {"suggested_q", report.suggested_q},
          {"suggested_dq", report.suggested_dq},
          {"suggested_ddq", report.suggested_ddq},
          {"suggested_tau", report.suggested_tau},
          {"suggested_tau_scale", report.suggested_tau_scale},
          {"advice", advice}};
}

// A bag's columns come from its joint names, so an order of columns is tried on its exported table.
void add_bag_note(const dyn::ConventionReport& report, std::vector<std::string>& lines) {
  if (report.suggested_tau.empty()) return;
  bool reordered = false;
  for (std::size_t j = 0; j < report.suggested_tau.size(); ++j) reordered = reordered || report.suggested_tau[j] != report.joints[j].torque_column;
  if (reordered) {
    lines.push_back("check: with --bag, export the table first (--bag BAG --out log.csv, no --urdf), then try the columns on --log log.csv");
  }
}

// The check in words: one line when nothing looks wrong, else a line per joint with findings
// and the advice.
std::vector<std::string> check_lines(const dyn::ConventionReport& report, bool from_bag) {
  std::vector<std::string> lines;
  double r2_low = 1.0, r2_high = 0.0, gain_low = 1e300, gain_high = -1e300;
  for (const dyn::JointConvention& j : report.joints) {
    r2_low = std::min(r2_low, j.fit_r2);
    r2_high = std::max(r2_high, j.fit_r2);
    gain_low = std::min(gain_low, j.gain);
    gain_high = std::max(gain_high, j.gain);
    if (j.findings.empty()) continue;
    std::string line = "check: " + j.name + ": ";
    for (std::size_t k = 0; k < j.findings.size(); ++k) {
      if (k > 0) line += "; ";
      line += j.findings[k];
    }
    lines.push_back(line);
  }
  if (lines.empty()) {
    char range[128];
    if (report.joints.size() == 1) {
      std::snprintf(range, sizeof range, "R^2 %.3f, gain %.3g", r2_low, gain_low);
    } else {
      std::snprintf(range, sizeof range, "R^2 %.3f to %.3f, gain %.3g to %.3g", r2_low, r2_high, gain_low, gain_high);
    }
    lines.push_back(std::string("check: the nominal model explains every joint's torque (") + range + ")");
  }
  for (const std::string& advice : report.advice) lines.push_back("check: " + gpcomp::tools::with_flag_names(advice));
  if (from_bag) add_bag_note(report, lines);
  return lines;
}

// gp-residual --check: the table of figures and the words, on stdout.
void print_check(const dyn::ConventionReport& report, bool from_bag) {
  std::printf("%-16s %-16s %8s %8s %9s %8s  %-16s %4s %8s %8s %9s\n", "joint", "torque_column", "r2", "gain", "offset", "fit_r2", "best_column",
              "sign", "best_r2", "best_gain", "shift_ms");
  for (const dyn::JointConvention& j : report.joints) {
    std::printf("%-16s %-16s %8.3f %8.3g %9.3g %8.3f  %-16s %4d %8.3f %8.3g %9.3g\n", j.name.c_str(), j.torque_column.c_str(), j.r2, j.gain, j.offset,
                j.fit_r2, j.best_column.c_str(), j.best_sign, j.best_r2, j.best_gain, j.shift_seconds * 1000.0);
  }
  for (const std::string& line : check_lines(report, from_bag)) std::printf("%s\n", line.c_str());
}

// What gp-residual did, for --json (stdout) or the summary line (stderr).
nlohmann::json summary_json(const Arguments& a, const gpcomp::bag::JointStateLog* bag_log, const dyn::ResidualTable& table,
                            const dyn::UrdfChainModel& model, const dyn::ResidualLogOptions& options, const dyn::ConventionReport& check) {
  nlohmann::json derived = nlohmann::json::array();
  if (table.derived_dq) derived.push_back("dq");
  if (table.derived_ddq) derived.push_back("ddq");
  return {{"tool", "gp-residual"},
          {"version", gpcomp::version()},
          {"log", bag_log ? nlohmann::json(nullptr) : nlohmann::json(a.log)},
          {"bag", bag_log ? bag_json(a, *bag_log) : nlohmann::json(nullptr)},
          {"urdf", a.urdf},
          {"rows", table.table.rows()},
          {"runs", table.runs},
          {"joints", model.dof()},
          {"base", model.base_link()},
          {"tip", model.tip_link()},
          {"derived", derived},
          {"differentiation", derived.empty() ? nlohmann::json(nullptr) : nlohmann::json(options.differentiation.to_string())},
          {"lowpass_hz", options.lowpass_hz > 0.0 ? nlohmann::json(options.lowpass_hz) : nlohmann::json(nullptr)},
          {"columns", table.table.column_names},
          {"check", check_json(check, a.check)},
          {"out", a.out}};
}

std::string bag_note(const gpcomp::bag::JointStateLog& log) {
  if (log.other_joints.empty()) return "";
  std::string joints;
  for (const std::string& j : log.other_joints) joints += (joints.empty() ? "" : ", ") + j;
  return "; not in the chain: " + joints;
}

void print_summary(const Arguments& a, const gpcomp::bag::JointStateLog* bag_log, const dyn::ResidualTable& table, const dyn::UrdfChainModel& model,
                   const dyn::ResidualLogOptions& options, const dyn::ConventionReport& check) {
  std::cerr << "gp-residual: " << table.table.rows() << " rows" << (options.trim > 0 ? " (trimmed)" : "") << ", " << table.runs
            << " run" << (table.runs == 1 ? "" : "s") << ", " << model.dof() << (model.dof() == 1 ? " joint (" : " joints (")
            << model.base_link() << " -> " << model.tip_link() << ")";
  if (table.derived_dq || table.derived_ddq) {
    std::cerr << "; " << (table.derived_dq ? (table.derived_ddq ? "dq and ddq" : "dq") : "ddq") << " by "
              << options.differentiation.to_string();
  }
  if (options.lowpass_hz > 0.0) std::cerr << ", low-pass " << options.lowpass_hz << " Hz";
  if (bag_log) std::cerr << "; time: " << a.bag_settings.time_source << bag_note(*bag_log);
  std::cerr << (a.out.empty() ? "" : " -> " + a.out) << '\n';
  for (const std::string& line : check_lines(check, bag_log != nullptr)) std::cerr << "gp-residual: " << line << '\n';
}

// gp-residual --bag BAG without --urdf: the bag's table, every joint, as CSV.
int export_bag(const Arguments& a, const std::string& command) {
  if (a.json) throw gpcomp::Error(gpcomp::ErrorCode::usage, "--json summarises residuals: give --urdf, or leave out --json to export the bag");
  if (a.strict || !a.report_dir.empty() || !a.settings.tau_scale.empty()) {
    throw gpcomp::Error(gpcomp::ErrorCode::usage, "--strict, --report-dir and --tau-scale need the nominal model: give --urdf");
  }
  const gpcomp::bag::JointStateLog log =
      gpcomp::bag::read_joint_state_log(a.bag, gpcomp::options::to_joint_state_log_options(a.bag_settings, {}));
  gpcomp::tools::write_out(a.out, gpcomp::table::format_csv(log.table, command));
  if (!a.quiet) {
    std::cerr << "gp-residual: " << log.table.rows() << " rows, " << log.joints.size() << " joints"
              << (log.velocity ? "" : " (no velocities)") << " from " << a.bag << "; time: " << a.bag_settings.time_source << ", t = 0 at "
              << log.start_ns << " ns" << (a.out.empty() ? "" : " -> " + a.out) << '\n';
  }
  return 0;
}

int run(const Arguments& a, const std::string& command) {
  if (!a.check_only) gpcomp::tools::require_out_for_json(a.json, a.out);
  if (a.log.empty() && a.bag.empty()) throw gpcomp::Error(gpcomp::ErrorCode::usage, "give the log: --log LOG.csv or --bag BAG");
  if (a.urdf.empty()) {
    if (a.check_only) throw gpcomp::Error(gpcomp::ErrorCode::usage, "--check compares the log with a nominal model: give --urdf");
    if (a.bag.empty()) throw gpcomp::Error(gpcomp::ErrorCode::usage, "--urdf is required (only --bag runs without it, to export the bag's table)");
    return export_bag(a, command);
  }
  if (a.bag.empty() && (a.settings.q.empty() || a.settings.tau.empty())) {
    throw gpcomp::Error(gpcomp::ErrorCode::usage, "--q and --tau are required with --log");
  }
  const auto model = dyn::UrdfChainModel::from_file(a.urdf, gpcomp::options::to_urdf_chain_options(a.settings.chain));
  gpcomp::options::ResidualSettings settings = a.settings;
  std::optional<gpcomp::bag::JointStateLog> bag;
  if (!a.bag.empty()) {
    bag = gpcomp::bag::read_joint_state_log(a.bag, gpcomp::options::to_joint_state_log_options(a.bag_settings, model->joint_names()));
    gpcomp::options::use_bag_columns(settings, *bag);
  }
  const dyn::ResidualLogOptions options = gpcomp::options::to_residual_log_options(settings);
  // Column counts against the chain before the (possibly large) log is read.
  dyn::check_options(options, *model);
  dyn::LogColumns log;
  if (bag) {
    log = gpcomp::bag::select_columns(*bag, dyn::required_columns(options));
  } else {
    log = gpcomp::table::read_csv_columns(a.log, dyn::required_columns(options));
    if (!a.quiet && !log.respelled.empty()) std::cerr << gpcomp::table::spelling_note(log.path, log.respelled) << '\n';
  }
  const dyn::ResidualTable table = dyn::build_residuals(log, options, *model);
  const dyn::ConventionReport check = dyn::check_conventions(table, *model, options, a.check);
  if (!a.report_dir.empty()) {
    const std::string gnuplot = gpcomp::tools::report::require_gnuplot(a.gnuplot, "leave out --report-dir");
    gpcomp::tools::write_check_report(a.report_dir, check_json(check, a.check), check, table, bag ? a.bag : a.log, gnuplot);
  }
  if (a.check_only) {
    if (a.json) {
      std::cout << check_json(check, a.check).dump(2) << '\n';
    } else {
      print_check(check, bag.has_value());
    }
  } else if (a.strict && !check.explained) {
    for (const std::string& line : check_lines(check, bag.has_value())) std::cerr << "gp-residual: " << line << '\n';
  }
  if (a.strict && !check.explained) {
    throw gpcomp::Error(gpcomp::ErrorCode::unexplained, "the check finds a joint's torque not explained (see its lines above; --strict): no data set written");
  }
  if (a.check_only) return 0;

  gpcomp::tools::write_out(a.out, gpcomp::table::format_csv(table.table, command));
  const gpcomp::bag::JointStateLog* bag_log = bag ? &*bag : nullptr;  // null for a CSV log
  if (a.json) {
    std::cout << summary_json(a, bag_log, table, *model, options, check).dump(2) << '\n';
  } else if (!a.quiet) {
    print_summary(a, bag_log, table, *model, options, check);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"gp-residual: residual data sets from robot logs and a URDF nominal model"};
  Arguments arguments;
  add_options(app, arguments);
  std::string command = "gp-residual";
  for (int i = 1; i < argc; ++i) command.append(" ").append(argv[i]);
  return gpcomp::tools::run_command_line(app, "gp-residual", argc, argv, [&] { return run(arguments, command); });
}
