// gp-residual: a raw robot log and a URDF to the residual data set gp-fit consumes.
//
//   gp-residual --log LOG.csv --urdf ROBOT.urdf [--base L --tip L] [--gravity X,Y,Z]
//               --q q1,... [--dq dq1,...] [--ddq ddq1,...] --tau tau1,... (--time t | --dt S)
//               [--run COLUMN] [--differentiate central|savgol:W:P] [--lowpass HZ] [--max-gap F]
//               [--trim N] [--features q,dq,ddq] [--out RESIDUALS.csv] [--quiet] [--json] [--version]
//               (docs/cli.md)
//
// residual = tau - tau_nom(q, dq, ddq), with tau_nom from the URDF chain (KDL recursive
// Newton-Euler) and missing velocities and accelerations differentiated from the log (see
// gpcomp/dynamics/residual_log.hpp). The output's first line is "# gp-residual <the arguments>";
// it is written atomically, so a failed run leaves nothing behind.
#include <cstdint>
#include <iostream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "gpcomp/dynamics/nominal_model.hpp"
#include "gpcomp/dynamics/residual_log.hpp"
#include "gpcomp/options/residual_settings.hpp"
#include "gpcomp/runtime/error.hpp"
#include "gpcomp/runtime/version.hpp"
#include "gpcomp/table/csv.hpp"

#include "common/chain_flags.hpp"
#include "common/cli_main.hpp"
#include "common/conventions.hpp"

namespace {

namespace dyn = gpcomp::dynamics;

struct Arguments {
  std::string log;
  std::string urdf;
  gpcomp::options::ResidualSettings settings;
  std::string out;
  bool quiet = false;
  bool json = false;
  int threads = 0;
  std::uint64_t seed = 0;
};

void add_options(CLI::App& app, Arguments& a) {
  gpcomp::options::ResidualSettings& s = a.settings;
  app.add_option("--log", a.log, "Robot log (CSV with a header row)")->required();
  app.add_option("--urdf", a.urdf, "URDF of the robot: the nominal model")->required();
  gpcomp::tools::add_chain_flags(app, s.chain);
  app.add_option("--q", s.q, "Joint position columns, base to tip")->delimiter(',')->required();
  app.add_option("--dq", s.dq, "Joint velocity columns (default: differentiate q)")->delimiter(',');
  app.add_option("--ddq", s.ddq, "Joint acceleration columns (default: differentiate dq, or q twice)")->delimiter(',');
  app.add_option("--tau", s.tau, "Joint torque columns (measured or commanded) [N m]")->delimiter(',')->required();
  auto* time = app.add_option("--time", s.time, "Time column [s], strictly increasing inside a run");
  auto* dt = app.add_option("--dt", s.dt, "Fixed sample period [s] instead of a time column")->check(CLI::PositiveNumber);
  time->excludes(dt);
  dt->excludes(time);
  app.add_option("--run", s.run, "Column numbering the runs (trajectories) of the log; one block of rows each");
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
  gpcomp::tools::add_out_option(app, a.out, "Residual data set to write (default: standard output)");
  gpcomp::tools::add_quiet_flag(app, a.quiet, "the summary line");
  gpcomp::tools::add_json_flag(app, a.json, "the summary; needs --out, as the data would share stdout");
  gpcomp::tools::add_threads_option(app, a.threads, "gp-residual works on one thread; taken for a uniform command line");
  gpcomp::tools::add_seed_option(app, a.seed, "gp-residual draws nothing at random; taken for a uniform command line");
}

// What gp-residual did, for --json (stdout) or the summary line (stderr).
nlohmann::json summary_json(const Arguments& a, const dyn::ResidualTable& table, const dyn::UrdfChainModel& model,
                            const dyn::ResidualLogOptions& options) {
  nlohmann::json derived = nlohmann::json::array();
  if (table.derived_dq) derived.push_back("dq");
  if (table.derived_ddq) derived.push_back("ddq");
  return {{"tool", "gp-residual"},
          {"version", gpcomp::version()},
          {"log", a.log},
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
          {"out", a.out}};
}

void print_summary(const Arguments& a, const dyn::ResidualTable& table, const dyn::UrdfChainModel& model,
                   const dyn::ResidualLogOptions& options) {
  std::cerr << "gp-residual: " << table.table.rows() << " rows" << (options.trim > 0 ? " (trimmed)" : "") << ", " << table.runs
            << " run" << (table.runs == 1 ? "" : "s") << ", " << model.dof() << (model.dof() == 1 ? " joint (" : " joints (")
            << model.base_link() << " -> " << model.tip_link() << ")";
  if (table.derived_dq || table.derived_ddq) {
    std::cerr << "; " << (table.derived_dq ? (table.derived_ddq ? "dq and ddq" : "dq") : "ddq") << " by "
              << options.differentiation.to_string();
  }
  if (options.lowpass_hz > 0.0) std::cerr << ", low-pass " << options.lowpass_hz << " Hz";
  std::cerr << (a.out.empty() ? "" : " -> " + a.out) << '\n';
}

int run(const Arguments& a, const std::string& command) {
  gpcomp::tools::require_out_for_json(a.json, a.out);
  const dyn::ResidualLogOptions options = gpcomp::options::to_residual_log_options(a.settings);
  const auto model = dyn::UrdfChainModel::from_file(a.urdf, gpcomp::options::to_urdf_chain_options(a.settings.chain));

  // Column counts against the chain before the (possibly large) log is read.
  dyn::check_options(options, *model);
  const dyn::LogColumns log = gpcomp::table::read_csv_columns(a.log, dyn::required_columns(options));
  if (!a.quiet && !log.respelled.empty()) std::cerr << gpcomp::table::spelling_note(log.path, log.respelled) << '\n';
  const dyn::ResidualTable table = dyn::build_residuals(log, options, *model);

  gpcomp::tools::write_out(a.out, gpcomp::table::format_csv(table.table, command));
  if (a.json) {
    std::cout << summary_json(a, table, *model, options).dump(2) << '\n';
  } else if (!a.quiet) {
    print_summary(a, table, *model, options);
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
