// A raw robot log (joint positions, maybe velocities and accelerations, measured or commanded
// torques) to the residual data set gp-fit consumes:
//
//   residual = tau - tau_nom(q, dq, ddq),   tau_nom from a NominalModel (e.g. a URDF chain)
//
// Steps, per run (segment) of the log:
//   1. time: a time column (strictly increasing inside a run) or a fixed step dt;
//   2. optional zero-phase low-pass of every logged signal (q, dq, ddq, tau) with the same filter;
//   3. missing dq = d/dt q; missing ddq = d/dt dq when dq was logged, else d2/dt2 q (one filter
//      pass on the positions, not two);
//   4. the residual at every sample;
//   5. optionally `trim` rows left out at both ends of every run: there the stencils are one-sided
//      and the low-pass's odd reflection flattens the curvature, so ddq is least accurate.
//
// Runs: with a run column, each block of equal values is one run (a value may not come back after
// another); with a time column and no run column, a new run starts where the time drops back to or
// below the current run's first time (a logger restarted). Any other decrease, a repeated time, or
// a step longer than max_gap times the run's median step is an error that names the file line.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "gpcomp/dynamics/differentiation.hpp"
#include "gpcomp/dynamics/nominal_model.hpp"
#include "gpcomp/table/csv.hpp"
#include "gpcomp/table/table.hpp"

namespace gpcomp::dynamics {

// The log's columns as read (by gpcomp::table::read_csv_columns): values(i, j) is column
// column_names[j] of data row i, which is line line_numbers[i] of the file `path`.
using LogColumns = table::CsvColumns;

enum class Feature { q, dq, ddq };

struct ResidualLogOptions {
  std::vector<std::string> q, dq, ddq, tau;  // column names, one per joint; dq and ddq may be empty
  std::vector<double> tau_scale;             // per joint, multiplies the logged tau (a sign, units); empty: 1
  std::string time;                          // time column, or empty with dt > 0
  double dt = 0.0;                           // [s], used when time is empty
  std::string run;                           // optional run (trajectory) column
  DifferentiationMethod differentiation;
  double lowpass_hz = 0.0;  // 0: no low-pass
  double max_gap = 2.0;     // a step above max_gap x the run's median step is a gap
  int trim = 0;             // rows left out of the output at each end of every run
  std::vector<Feature> features = {Feature::q, Feature::dq, Feature::ddq};
};

// Parses "q,dq,ddq" (any non-empty subset, no repeats). Throws gpcomp::Error (usage).
std::vector<Feature> parse_features(const std::string& text);

// Every column a log must have for these options, in the order of LogColumns::column_names that
// build_residuals expects: time (if any), run (if any), q, dq, ddq, tau.
std::vector<std::string> required_columns(const ResidualLogOptions& options);

// Throws gpcomp::Error (usage) when an option is out of range: neither or both of time and dt, a
// non-finite dt, max_gap <= 1, no features, a negative trim or low-pass cutoff, a tau_scale that
// is zero or not finite.
void check_log_options(const ResidualLogOptions& options);

// check_log_options, then the column counts against the model's joints. build_residuals calls it
// first.
void check_options(const ResidualLogOptions& options, const NominalModel& model);

// The residual data set (table) and what build_residuals found out making it.
struct ResidualTable {
  // Columns "t", the features ("q_<joint>", "dq_<joint>", "ddq_<joint>", joint by joint within
  // a feature, <joint> the URDF joint's name), "residual_<joint>", and "trajectory" (0, 1, ... by
  // run) when there are several runs.
  table::Table table;
  int runs = 0;
  bool derived_dq = false;
  bool derived_ddq = false;
  // Per row of the table and joint: the motion and the measured torque as used (logged or
  // derived, low-passed, tau times tau_scale) and the nominal model's torque, so residual =
  // torque - nominal_torque. run_begin: each run's first row. For the convention check.
  Eigen::MatrixXd q, dq, ddq, torque, nominal_torque;
  std::vector<Eigen::Index> run_begin;
};

// Throws gpcomp::Error: usage (column counts that do not match the model's joints, bad options),
// bad_time (a repeated or decreasing time, a gap), too_few_rows (a run too short for the
// differentiation), non_finite (finite logged values that overflow in the filter, the derivatives
// or the model: no row of the table is ever NaN or infinite), with "path:line: " where a row is
// at fault.
ResidualTable build_residuals(const LogColumns& log, const ResidualLogOptions& options, const NominalModel& model);

}  // namespace gpcomp::dynamics
