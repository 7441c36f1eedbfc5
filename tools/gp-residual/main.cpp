// gp-residual: a raw robot log and a URDF to the residual data set gp-fit consumes.
//
//   gp-residual --log LOG.csv --urdf ROBOT.urdf [--base L --tip L] [--gravity X,Y,Z]
//               --q q1,... [--dq dq1,...] [--ddq ddq1,...] --tau tau1,... (--time t | --dt S)
//               [--run COLUMN] [--differentiate central|savgol:W:P] [--lowpass HZ] [--max-gap F]
//               [--trim N] [--features q,dq,ddq] [--out RESIDUALS.csv] [--quiet]
//
// residual = tau - tau_nom(q, dq, ddq), with tau_nom from the URDF chain (KDL recursive
// Newton-Euler) and missing velocities and accelerations differentiated from the log (see
// gpcomp/dynamics/residual_log.hpp). The output's first line is "# gp-residual <the arguments>";
// it is written atomically, so a failed run leaves nothing behind.
#include <iostream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "gpcomp/train/csv.hpp"
#include "gpcomp/dynamics/nominal_model.hpp"
#include "gpcomp/dynamics/residual_log.hpp"
#include "gpcomp/runtime/atomic_file.hpp"
#include "gpcomp/runtime/error.hpp"
#include "gpcomp/sim/dataset_generation.hpp"

#include "common/cli_main.hpp"

namespace {

using gpcomp::Error;
using gpcomp::ErrorCode;
namespace dyn = gpcomp::dynamics;

struct Arguments {
  std::string log;
  std::string urdf;
  std::string base;
  std::string tip;
  std::vector<double> gravity = {0.0, 0.0, -9.81};
  std::vector<std::string> q, dq, ddq, tau;
  std::string time;
  double dt = 0.0;
  std::string run;
  std::string differentiate = "central";
  double lowpass = 0.0;
  double max_gap = 2.0;
  int trim = 0;
  std::string features = "q,dq,ddq";
  std::string out;
  bool quiet = false;
};

void add_options(CLI::App& app, Arguments& a) {
  app.add_option("--log", a.log, "Robot log (CSV with a header row)")->required();
  app.add_option("--urdf", a.urdf, "URDF of the robot: the nominal model")->required();
  app.add_option("--base", a.base, "Base link of the chain (default: the URDF's root link)");
  app.add_option("--tip", a.tip, "Tip link of the chain (default: the only leaf link)");
  app.add_option("--gravity", a.gravity, "Gravity vector in the base frame [m/s^2]")
      ->delimiter(',')
      ->expected(3)
      ->capture_default_str();
  app.add_option("--q", a.q, "Joint position columns, base to tip")->delimiter(',')->required();
  app.add_option("--dq", a.dq, "Joint velocity columns (default: differentiate q)")->delimiter(',');
  app.add_option("--ddq", a.ddq, "Joint acceleration columns (default: differentiate dq, or q twice)")->delimiter(',');
  app.add_option("--tau", a.tau, "Joint torque columns (measured or commanded) [N m]")->delimiter(',')->required();
  auto* time = app.add_option("--time", a.time, "Time column [s], strictly increasing inside a run");
  auto* dt = app.add_option("--dt", a.dt, "Fixed sample period [s] instead of a time column")->check(CLI::PositiveNumber);
  time->excludes(dt);
  dt->excludes(time);
  app.add_option("--run", a.run, "Column numbering the runs (trajectories) of the log; one block of rows each");
  app.add_option("--differentiate", a.differentiate,
                 "Derivatives of missing dq/ddq: central (3-point) or savgol:W:P (Savitzky-Golay, window W, order P)")
      ->capture_default_str();
  app.add_option("--lowpass", a.lowpass, "Zero-phase 2nd-order Butterworth low-pass of every logged signal [Hz]")
      ->check(CLI::PositiveNumber);
  app.add_option("--max-gap", a.max_gap, "A time step above F x the run's median step is an error")->capture_default_str();
  app.add_option("--trim", a.trim, "Leave out N rows at each end of every run (one-sided stencils, filter edges)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--features", a.features, "Input columns of the output: any of q,dq,ddq")->capture_default_str();
  app.add_option("--out", a.out, "Output CSV (default: standard output)");
  app.add_flag("--quiet", a.quiet, "No summary on stderr");
}

int run(const Arguments& a, const std::string& command) {
  if (a.time.empty() && !(a.dt > 0.0)) throw Error(ErrorCode::usage, "give the time column (--time COLUMN) or the sample period (--dt S)");
  dyn::UrdfChainOptions chain;
  chain.base = a.base;
  chain.tip = a.tip;
  chain.gravity = Eigen::Vector3d(a.gravity[0], a.gravity[1], a.gravity[2]);
  const auto model = dyn::UrdfChainModel::from_file(a.urdf, chain);

  dyn::ResidualLogOptions options;
  options.q = a.q;
  options.dq = a.dq;
  options.ddq = a.ddq;
  options.tau = a.tau;
  options.time = a.time;
  options.dt = a.dt;
  options.run = a.run;
  options.differentiation = dyn::DifferentiationMethod::parse(a.differentiate);
  options.lowpass_hz = a.lowpass;
  options.max_gap = a.max_gap;
  options.trim = a.trim;
  options.features = dyn::parse_features(a.features);

  // Column counts against the chain before the (possibly large) log is read.
  dyn::check_options(options, *model);
  dyn::LogColumns log;
  {
    gpcomp::train::CsvColumns csv = gpcomp::train::read_csv_columns(a.log, dyn::required_columns(options));
    log.path = std::move(csv.path);
    log.names = std::move(csv.names);
    log.values = std::move(csv.values);
    log.line_numbers = std::move(csv.line_numbers);
  }
  const dyn::ResidualTable table = dyn::build_residuals(log, options, *model);

  gpcomp::sim::DataTable out{table.column_names, table.values};
  const std::string csv = gpcomp::sim::format_csv(out, command);
  if (a.out.empty()) {
    std::cout << csv << std::flush;
    if (!std::cout) throw Error(ErrorCode::io, "cannot write to standard output");
  } else {
    gpcomp::write_file_atomically(a.out, csv);
  }
  if (!a.quiet) {
    std::cerr << "gp-residual: " << table.values.rows() << " rows" << (a.trim > 0 ? " (trimmed)" : "") << ", " << table.runs << " run" << (table.runs == 1 ? "" : "s")
              << ", " << model->dof() << (model->dof() == 1 ? " joint (" : " joints (") << model->base_link() << " -> " << model->tip_link() << ")";
    if (table.derived_dq || table.derived_ddq) {
      std::cerr << "; " << (table.derived_dq ? (table.derived_ddq ? "dq and ddq" : "dq") : "ddq") << " by "
                << options.differentiation.to_string();
    }
    if (options.lowpass_hz > 0.0) std::cerr << ", low-pass " << options.lowpass_hz << " Hz";
    std::cerr << (a.out.empty() ? "" : " -> " + a.out) << '\n';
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
