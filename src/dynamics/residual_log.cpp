#include "gpcomp/dynamics/residual_log.hpp"

#include <algorithm>
#include <cmath>
#include <set>

#include "gpcomp/runtime/error.hpp"
#include "gpcomp/table/csv.hpp"

namespace gpcomp::dynamics {
namespace {

std::string number(double value) { return table::shortest_number(value); }

const char* feature_name(Feature f) {
  switch (f) {
    case Feature::q: return "q";
    case Feature::dq: return "dq";
    case Feature::ddq: return "ddq";
  }
  return "?";
}

std::string joined(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

double median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

struct Run {
  Eigen::Index begin = 0;
  Eigen::Index end = 0;  // one past the last row
};

}  // namespace

std::vector<Feature> parse_features(const std::string& text) {
  std::vector<Feature> features;
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = std::min(text.find(',', start), text.size());
    const std::string name = text.substr(start, comma - start);
    Feature f;
    if (name == "q") {
      f = Feature::q;
    } else if (name == "dq") {
      f = Feature::dq;
    } else if (name == "ddq") {
      f = Feature::ddq;
    } else {
      throw Error(ErrorCode::usage, "unknown feature '" + name + "' in '" + text + "' (expected q, dq, ddq)");
    }
    if (std::find(features.begin(), features.end(), f) != features.end()) {
      throw Error(ErrorCode::usage, "feature '" + name + "' is listed twice in '" + text + "'");
    }
    features.push_back(f);
    if (comma == text.size()) break;
    start = comma + 1;
  }
  return features;
}

std::vector<std::string> required_columns(const ResidualLogOptions& o) {
  std::vector<std::string> names;
  if (!o.time.empty()) names.push_back(o.time);
  if (!o.run.empty()) names.push_back(o.run);
  for (const auto* group : {&o.q, &o.dq, &o.ddq, &o.tau}) names.insert(names.end(), group->begin(), group->end());
  return names;
}

void check_log_options(const ResidualLogOptions& o) {
  if (o.time.empty() == !(o.dt > 0.0)) {
    throw Error(ErrorCode::usage, "give the time column (ResidualLogOptions::time) or the sample period "
                                  "(ResidualLogOptions::dt), one of the two");
  }
  if (!std::isfinite(o.dt)) throw Error(ErrorCode::usage, "ResidualLogOptions::dt must be finite");
  if (!(o.max_gap > 1.0)) throw Error(ErrorCode::usage, "ResidualLogOptions::max_gap must be above 1");
  if (o.features.empty()) throw Error(ErrorCode::usage, "no ResidualLogOptions::features chosen");
  if (o.trim < 0) throw Error(ErrorCode::usage, "ResidualLogOptions::trim must not be negative");
  if (o.lowpass_hz < 0.0 || !std::isfinite(o.lowpass_hz)) {
    throw Error(ErrorCode::usage, "ResidualLogOptions::lowpass_hz must be positive (or 0: no low-pass)");
  }
  for (const double scale : o.tau_scale) {
    if (!(scale != 0.0) || !std::isfinite(scale)) throw Error(ErrorCode::usage, "ResidualLogOptions::tau_scale must be finite and not 0");
  }
}

void check_options(const ResidualLogOptions& o, const NominalModel& model) {
  check_log_options(o);
  const int n = model.dof();
  const std::string joints = joined(model.joint_names());
  const auto check_count = [&](const std::vector<std::string>& columns, const char* option, bool optional) {
    if (optional && columns.empty()) return;
    if (static_cast<int>(columns.size()) != n) {
      throw Error(ErrorCode::usage, std::string(option) + " names " + std::to_string(columns.size()) + " column" +
                                        (columns.size() == 1 ? "" : "s") + " (" + joined(columns) + "), but the chain has " +
                                        std::to_string(n) + " joint" + (n == 1 ? "" : "s") + " (" + joints + ")");
    }
  };
  check_count(o.q, "ResidualLogOptions::q", false);
  check_count(o.dq, "ResidualLogOptions::dq", true);
  check_count(o.ddq, "ResidualLogOptions::ddq", true);
  check_count(o.tau, "ResidualLogOptions::tau", false);
  if (!o.tau_scale.empty() && static_cast<int>(o.tau_scale.size()) != n) {
    throw Error(ErrorCode::usage, "ResidualLogOptions::tau_scale has " + std::to_string(o.tau_scale.size()) + " values, but the chain has " +
                                      std::to_string(n) + " joint" + (n == 1 ? "" : "s") + " (" + joints + ")");
  }
}

namespace {

// Where each signal starts among the log's columns (required_columns' order); -1: not logged.
struct ColumnLayout {
  Eigen::Index time = -1, run = -1, q = 0, dq = -1, ddq = -1, tau = 0;
};

ColumnLayout column_layout(const ResidualLogOptions& o, int n) {
  ColumnLayout at;
  Eigen::Index column = 0;
  at.time = o.time.empty() ? -1 : column++;
  at.run = o.run.empty() ? -1 : column++;
  at.q = column;
  column += n;
  at.dq = o.dq.empty() ? -1 : column;
  column += o.dq.empty() ? 0 : n;
  at.ddq = o.ddq.empty() ? -1 : column;
  column += o.ddq.empty() ? 0 : n;
  at.tau = column;
  return at;
}

// "path:line" of a row, for the errors.
std::string line_of(const LogColumns& log, Eigen::Index row) {
  return log.path + ":" + std::to_string(log.line_numbers[static_cast<std::size_t>(row)]);
}

// "path:first-last" of a run, for the errors.
std::string lines_of(const LogColumns& log, const Run& run) {
  return log.path + ":" + std::to_string(log.line_numbers[static_cast<std::size_t>(run.begin)]) + "-" +
         std::to_string(log.line_numbers[static_cast<std::size_t>(run.end - 1)]);
}

// The log's runs: a new run where the run column changes (each run one block of rows) or,
// without one, where time drops to or below the run's first time.
std::vector<Run> split_runs(const LogColumns& log, const ColumnLayout& at, const ResidualLogOptions& o) {
  const Eigen::Index rows = log.values.rows();
  std::vector<Run> runs;
  Run current{0, 0};
  std::set<double> finished_ids;
  for (Eigen::Index r = 1; r <= rows; ++r) {
    bool split = r == rows;
    if (!split && at.run >= 0) {
      const double id = log.values(r, at.run), previous = log.values(r - 1, at.run);
      if (id != previous) {
        finished_ids.insert(previous);
        if (finished_ids.count(id) > 0) {
          throw Error(ErrorCode::bad_time, line_of(log, r) + ": run " + number(id) + " in column '" + o.run +
                                               "' comes back after other runs; each run must be one block of rows");
        }
        split = true;
      }
    } else if (!split && at.time >= 0) {
      const double t = log.values(r, at.time);
      split = t < log.values(r - 1, at.time) && t <= log.values(current.begin, at.time);
    }
    if (split) {
      current.end = r;
      runs.push_back(current);
      current = Run{r, r};
    }
  }
  return runs;
}

// The time of every row, and each run's median step (dt without a time column).
struct RunTimes {
  Eigen::VectorXd time;
  std::vector<double> step;
};

// Copies one run's logged times into `time`, checks that they increase without gaps, and
// returns the run's median step (dt for a run of one row).
double check_run_times(const LogColumns& log, Eigen::Index time_column, const ResidualLogOptions& o, const Run& run,
                       Eigen::VectorXd& time) {
  std::vector<double> steps;
  for (Eigen::Index r = run.begin; r < run.end; ++r) {
    time[r] = log.values(r, time_column);
    if (r == run.begin) continue;
    const double step = time[r] - time[r - 1];
    if (step == 0.0) {
      throw Error(ErrorCode::bad_time, line_of(log, r) + ": time " + number(time[r]) + " repeats the time of line " +
                                           std::to_string(log.line_numbers[static_cast<std::size_t>(r - 1)]) +
                                           " (time must be strictly increasing)");
    }
    if (step < 0.0) {
      throw Error(ErrorCode::bad_time, line_of(log, r) + ": time goes backwards, " + number(time[r]) + " after " +
                                           number(time[r - 1]) + " on line " +
                                           std::to_string(log.line_numbers[static_cast<std::size_t>(r - 1)]) +
                                           " (time must be strictly increasing; a new run starts only where it drops "
                                           "to or below the run's first time " + number(time[run.begin]) + ")");
    }
    steps.push_back(step);
  }
  if (steps.empty()) return o.dt;
  const double typical = median(steps);
  for (Eigen::Index r = run.begin + 1; r < run.end; ++r) {
    const double step = time[r] - time[r - 1];
    if (step > o.max_gap * typical) {
      throw Error(ErrorCode::bad_time, line_of(log, r) + ": gap in the log: " + number(step) + " s since line " +
                                           std::to_string(log.line_numbers[static_cast<std::size_t>(r - 1)]) + ", more than " +
                                           number(o.max_gap) + " x the run's median step " + number(typical) + " s");
    }
  }
  return typical;
}

RunTimes run_times(const LogColumns& log, const ColumnLayout& at, const ResidualLogOptions& o, const std::vector<Run>& runs) {
  RunTimes times{Eigen::VectorXd(log.values.rows()), std::vector<double>(runs.size(), o.dt)};
  for (std::size_t k = 0; k < runs.size(); ++k) {
    const Run& run = runs[k];
    if (at.time < 0) {
      for (Eigen::Index r = run.begin; r < run.end; ++r) times.time[r] = static_cast<double>(r - run.begin) * o.dt;
      continue;
    }
    times.step[k] = check_run_times(log, at.time, o, run, times.time);
  }
  return times;
}

// q, dq, ddq and tau for every row: logged (low-passed when asked) or differentiated run by run.
struct Signals {
  Eigen::MatrixXd q, dq, ddq, tau;
};

// Usage error where run k is too short for the trimming, the differentiation or the low-pass.
void check_run_length(const LogColumns& log, const ResidualLogOptions& o, const Run& run, std::size_t k,
                      bool differentiate_any) {
  const Eigen::Index length = run.end - run.begin;
  const int needed = std::max(differentiate_any ? o.differentiation.min_samples() : 1, o.lowpass_hz > 0.0 ? 2 : 1);
  if (length <= 2 * static_cast<Eigen::Index>(o.trim)) {
    throw Error(ErrorCode::too_few_rows, lines_of(log, run) + ": run " + std::to_string(k) + " has " + std::to_string(length) +
                                             " rows, nothing is left after trimming " + std::to_string(o.trim) +
                                             " at each end");
  }
  if (length < needed) {
    throw Error(ErrorCode::too_few_rows, lines_of(log, run) + ": run " + std::to_string(k) + " has " + std::to_string(length) +
                                             " row" + (length == 1 ? "" : "s") + ", " +
                                             (differentiate_any ? "differentiation " + o.differentiation.to_string()
                                                                : std::string("the low-pass")) +
                                             " needs at least " + std::to_string(needed));
  }
}

// One run's n logged columns from `first`, low-passed when asked (at the run's sample rate).
Eigen::MatrixXd logged_signal(const LogColumns& log, const ResidualLogOptions& o, const Run& run, double step,
                              Eigen::Index first, int n) {
  Eigen::MatrixXd b = log.values.block(run.begin, first, run.end - run.begin, n);
  if (o.lowpass_hz > 0.0) {
    const double rate = 1.0 / step;
    if (!(o.lowpass_hz < 0.5 * rate)) {
      throw Error(ErrorCode::usage, lines_of(log, run) + ": low-pass cutoff " + number(o.lowpass_hz) +
                                        " Hz is not below half the sample rate, " + number(0.5 * rate) + " Hz");
    }
    b = lowpass_zero_phase(b, rate, o.lowpass_hz);
  }
  return b;
}

Signals run_signals(const LogColumns& log, const ColumnLayout& at, const ResidualLogOptions& o, int n,
                    const std::vector<Run>& runs, const RunTimes& times) {
  const Eigen::Index rows = log.values.rows();
  const bool differentiate_any = o.dq.empty() || o.ddq.empty();
  Signals s{Eigen::MatrixXd(rows, n), Eigen::MatrixXd(rows, n), Eigen::MatrixXd(rows, n), Eigen::MatrixXd(rows, n)};
  for (std::size_t k = 0; k < runs.size(); ++k) {
    const Run& run = runs[k];
    const Eigen::Index length = run.end - run.begin;
    check_run_length(log, o, run, k, differentiate_any);
    const auto logged = [&](Eigen::Index first) { return logged_signal(log, o, run, times.step[k], first, n); };
    const Eigen::VectorXd t = times.time.segment(run.begin, length);
    s.q.middleRows(run.begin, length) = logged(at.q);
    s.tau.middleRows(run.begin, length) = logged(at.tau);
    for (std::size_t j = 0; j < o.tau_scale.size(); ++j) s.tau.col(static_cast<Eigen::Index>(j)).segment(run.begin, length) *= o.tau_scale[j];
    const Eigen::MatrixXd q_run = s.q.middleRows(run.begin, length);
    if (at.dq >= 0) {
      s.dq.middleRows(run.begin, length) = logged(at.dq);
    } else {
      s.dq.middleRows(run.begin, length) = differentiate(t, q_run, 1, o.differentiation);
    }
    if (at.ddq >= 0) {
      s.ddq.middleRows(run.begin, length) = logged(at.ddq);
    } else if (at.dq >= 0) {
      const Eigen::MatrixXd dq_run = s.dq.middleRows(run.begin, length);
      s.ddq.middleRows(run.begin, length) = differentiate(t, dq_run, 1, o.differentiation);
    } else {
      s.ddq.middleRows(run.begin, length) = differentiate(t, q_run, 2, o.differentiation);
    }
  }
  return s;
}

// The table's columns: "t", the features joint by joint, the residuals, and "trajectory" with
// several runs.
std::vector<std::string> table_columns(const ResidualLogOptions& o, const std::vector<std::string>& joints, bool several_runs) {
  std::vector<std::string> names{"t"};
  for (Feature f : o.features) {
    for (const auto& joint : joints) names.push_back(table::joint_column(feature_name(f), joint));
  }
  for (const auto& joint : joints) names.push_back(table::joint_column("residual", joint));
  if (several_runs) names.push_back("trajectory");
  return names;
}

// The rows left after trimming: time, features, tau minus the nominal model's torque, and the
// run; none of them may be NaN or infinite.
void fill_table(const LogColumns& log, const ResidualLogOptions& o, const NominalModel& model, const std::vector<Run>& runs,
                const RunTimes& times, const Signals& s, ResidualTable& result) {
  table::Table& table = result.table;
  const int n = model.dof();
  const Eigen::Index trim = o.trim;
  const Eigen::Index rows = log.values.rows() - 2 * trim * static_cast<Eigen::Index>(runs.size());
  table.values.resize(rows, static_cast<Eigen::Index>(table.column_names.size()));
  for (Eigen::MatrixXd* m : {&result.q, &result.dq, &result.ddq, &result.torque, &result.nominal_torque}) m->resize(rows, n);
  Eigen::VectorXd nominal(n);
  Eigen::Index out = 0;
  for (std::size_t k = 0; k < runs.size(); ++k) {
    result.run_begin.push_back(out);
    for (Eigen::Index r = runs[k].begin + trim; r < runs[k].end - trim; ++r, ++out) {
      model.inverse_dynamics(s.q.row(r).transpose(), s.dq.row(r).transpose(), s.ddq.row(r).transpose(), nominal);
      result.q.row(out) = s.q.row(r);
      result.dq.row(out) = s.dq.row(r);
      result.ddq.row(out) = s.ddq.row(r);
      result.torque.row(out) = s.tau.row(r);
      result.nominal_torque.row(out) = nominal.transpose();
      Eigen::Index c = 0;
      table.values(out, c++) = times.time[r];
      for (Feature f : o.features) {
        const Eigen::MatrixXd& source = f == Feature::q ? s.q : (f == Feature::dq ? s.dq : s.ddq);
        table.values.block(out, c, 1, n) = source.row(r);
        c += n;
      }
      table.values.block(out, c, 1, n) = s.tau.row(r) - nominal.transpose();
      c += n;
      if (runs.size() > 1) table.values(out, c) = static_cast<double>(k);
      // Finite logged values can still overflow in the filter, the derivatives or the model.
      for (Eigen::Index j = 0; j < c; ++j) {
        if (!std::isfinite(table.values(out, j))) {
          throw Error(ErrorCode::non_finite, line_of(log, r) + ": " + table.column_names[static_cast<std::size_t>(j)] +
                                                 " is not finite (" + number(table.values(out, j)) +
                                                 "): the log's values overflow the low-pass, the differentiation or the "
                                                 "nominal model");
        }
      }
    }
  }
}

}  // namespace

ResidualTable build_residuals(const LogColumns& log, const ResidualLogOptions& o, const NominalModel& model) {
  check_options(o, model);
  const int n = model.dof();
  const std::vector<std::string> expected = required_columns(o);
  if (log.column_names != expected) {
    throw Error(ErrorCode::usage, "build_residuals: the log's columns must be " + joined(expected));
  }
  const Eigen::Index rows = log.values.rows();
  if (static_cast<std::size_t>(rows) != log.line_numbers.size()) throw Error(ErrorCode::usage, "build_residuals: line numbers missing");
  if (rows == 0) throw Error(ErrorCode::too_few_rows, log.path + ": the log has no rows");

  const ColumnLayout at = column_layout(o, n);
  const std::vector<Run> runs = split_runs(log, at, o);
  const RunTimes times = run_times(log, at, o, runs);
  const Signals signals = run_signals(log, at, o, n, runs, times);
  ResidualTable result;
  result.runs = static_cast<int>(runs.size());
  result.derived_dq = o.dq.empty();
  result.derived_ddq = o.ddq.empty();
  result.table.column_names = table_columns(o, model.joint_names(), runs.size() > 1);
  fill_table(log, o, model, runs, times, signals, result);
  return result;
}

}  // namespace gpcomp::dynamics
