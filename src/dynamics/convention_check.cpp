#include "gpcomp/dynamics/convention_check.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "gpcomp/runtime/error.hpp"

namespace gpcomp::dynamics {
namespace {

// The least-squares line y ~ a u + b over pairs, and its R^2 (the squared correlation).
struct Line {
  double a = 0.0, b = 0.0, r2 = 0.0;
};

class LineSums {
 public:
  void add(double u, double y) {
    ++n_;
    su_ += u;
    sy_ += y;
    suu_ += u * u;
    syy_ += y * y;
    suy_ += u * y;
  }
  Line line() const {
    Line out;
    if (n_ < 2) return out;
    const double n = static_cast<double>(n_);
    const double vu = suu_ - su_ * su_ / n, vy = syy_ - sy_ * sy_ / n, c = suy_ - su_ * sy_ / n;
    if (vu > 0.0) out.a = c / vu;
    out.b = (sy_ - out.a * su_) / n;
    if (vu > 0.0 && vy > 0.0) out.r2 = std::clamp(c * c / (vu * vy), 0.0, 1.0);
    return out;
  }

 private:
  long n_ = 0;
  double su_ = 0.0, sy_ = 0.0, suu_ = 0.0, syy_ = 0.0, suy_ = 0.0;
};

Line fit(const Eigen::Ref<const Eigen::VectorXd>& u, const Eigen::Ref<const Eigen::VectorXd>& y) {
  LineSums sums;
  for (Eigen::Index i = 0; i < u.size(); ++i) sums.add(u[i], y[i]);
  return sums.line();
}

// y(t) against u(t - lag), pairs inside one run only.
Line fit_lagged(const Eigen::Ref<const Eigen::VectorXd>& u, const Eigen::Ref<const Eigen::VectorXd>& y,
                const std::vector<Eigen::Index>& run_begin, Eigen::Index lag) {
  LineSums sums;
  for (std::size_t k = 0; k < run_begin.size(); ++k) {
    const Eigen::Index begin = run_begin[k], end = k + 1 < run_begin.size() ? run_begin[k + 1] : y.size();
    for (Eigen::Index r = std::max(begin, begin + lag); r < std::min(end, end + lag); ++r) sums.add(u[r - lag], y[r]);
  }
  return sums.line();
}

// Whether R^2 `better` leaves at most `ratio` of the part that R^2 `worse` leaves unexplained.
bool clearly_better(double better, double worse, double ratio) { return 1.0 - better <= ratio * (1.0 - worse) && better > worse; }

std::string format(const char* pattern, double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, pattern, value);
  return buffer;
}

// 3 significant digits, for scales a user types.
double round3(double x) {
  if (x == 0.0) return 0.0;
  const double p = std::pow(10.0, 2.0 - std::floor(std::log10(std::abs(x))));
  return std::round(x * p) / p;
}

// A gain within 15 % of 1000 (mN m logged) or of 1/1000 (kN m): the unit factor, else 0. The one
// rule of the hint and of the suggested factor.
double unit_gain(double magnitude) {
  if (std::abs(magnitude / 1000.0 - 1.0) < 0.15) return 1000.0;
  if (std::abs(magnitude * 1000.0 - 1.0) < 0.15) return 0.001;
  return 0.0;
}

// What a gain far from 1 suggests, or "".
std::string scale_hint(double gain) {
  const double g = std::abs(gain);
  if (g >= 0.5 && g <= 2.0) return "";
  const std::string times = "the measured torque is about " + format("%.3g", g) + " times the nominal one: ";
  const double unit = unit_gain(g);
  if (unit == 1000.0) return times + "mN m rather than N m?";
  if (unit == 0.001) return times + "kN m, or the nominal model's masses 1000 times too large?";
  return times + "a gear ratio or a motor constant (motor currents, or torques on the motor side)?";
}

void describe(JointConvention& jc, const ConventionCheckOptions& o) {
  if (jc.fit_r2 < o.min_r2) {
    jc.findings.push_back("the nominal model explains little of " + jc.torque_column + " (R^2 " + format("%.2f", jc.fit_r2) + " with gain and offset fitted)");
  }
  const bool other_column = jc.best_column != jc.torque_column && clearly_better(jc.best_r2, jc.fit_r2, o.unexplained_ratio);
  if (other_column) {
    jc.findings.push_back(jc.best_column + " explains it better (R^2 " + format("%.2f", jc.best_r2) + (jc.best_sign < 0 ? ", with the sign flipped" : "") +
                          "): are the torque columns in another order than the URDF's joints?");
  } else if (jc.gain < 0.0 && jc.fit_r2 >= o.min_r2) {
    jc.findings.push_back(jc.torque_column + " follows the nominal torque with the sign flipped (gain " + format("%.3g", jc.gain) + ", R^2 " +
                          format("%.2f", jc.fit_r2) + "): the opposite sign convention?");
  }
  const double gain = other_column ? jc.best_gain : std::abs(jc.gain);
  if ((other_column ? jc.best_r2 : jc.fit_r2) >= o.min_r2) {
    if (const std::string hint = scale_hint(gain); !hint.empty()) jc.findings.push_back(hint);
  }
  if (jc.shift != 0 && clearly_better(jc.shift_r2, jc.fit_r2, o.unexplained_ratio)) {
    jc.findings.push_back("the torque fits best " + format("%.3g", jc.shift_seconds * 1000.0) + " ms " + (jc.shift > 0 ? "after" : "before") +
                          " the motion (R^2 " + format("%.2f", jc.fit_r2) + " -> " + format("%.2f", jc.shift_r2) +
                          "): a filtered or delayed torque signal, or clocks that differ?");
  }
}

JointConvention check_joint(const ResidualTable& t, Eigen::Index j, const std::vector<std::string>& joints,
                            const std::vector<std::string>& columns, const ConventionCheckOptions& o, double step) {
  JointConvention jc;
  jc.name = joints[static_cast<std::size_t>(j)];
  jc.torque_column = columns[static_cast<std::size_t>(j)];
  const Eigen::VectorXd y = t.torque.col(j), u = t.nominal_torque.col(j);
  const double spread = (y.array() - y.mean()).square().sum();
  jc.r2 = spread > 0.0 ? 1.0 - (y - u).squaredNorm() / spread : 0.0;
  const Line own = fit(u, y);
  jc.gain = own.a;
  jc.offset = own.b;
  jc.fit_r2 = own.r2;
  jc.best_column = jc.torque_column;
  jc.best_column_index = j;
  jc.best_r2 = -1.0;
  for (Eigen::Index k = 0; k < t.torque.cols(); ++k) {
    const Line line = fit(u, t.torque.col(k));
    if (line.r2 > jc.best_r2 + 1e-12 || (k == j && line.r2 >= jc.best_r2 - 1e-12)) {
      jc.best_r2 = line.r2;
      jc.best_column_index = k;
      jc.best_column = columns[static_cast<std::size_t>(k)];
      jc.best_sign = line.a < 0.0 ? -1 : 1;
      jc.best_gain = std::abs(line.a);
    }
  }
  // A line of a plausible gain that fits is a nominal model off in its masses (a payload), which
  // the GP learns; a sign, a scale far from 1, another column that fits clearly better or no fit
  // at all is a convention to check.
  jc.explained = jc.fit_r2 >= o.min_r2 && jc.gain >= 0.5 && jc.gain <= 2.0 &&
                 !(jc.best_column_index != j && clearly_better(jc.best_r2, jc.fit_r2, o.unexplained_ratio));
  // A lag counts only where it explains clearly more (0.01 in R^2): a smooth torque is
  // explained almost as well a sample or two off.
  double lagged_r2 = own.r2;
  Eigen::Index lagged = 0;
  for (Eigen::Index lag = -o.max_shift; lag <= o.max_shift; ++lag) {
    const Line line = fit_lagged(u, y, t.run_begin, lag);
    if (line.r2 > lagged_r2 + 1e-9) {
      lagged_r2 = line.r2;
      lagged = lag;
    }
  }
  jc.shift_r2 = lagged_r2 >= own.r2 + 0.01 ? lagged_r2 : own.r2;
  jc.shift = lagged_r2 >= own.r2 + 0.01 ? lagged : 0;
  jc.shift_seconds = static_cast<double>(jc.shift) * step;
  for (std::size_t k = 0; k < t.run_begin.size(); ++k) {
    const Eigen::Index begin = t.run_begin[k], end = k + 1 < t.run_begin.size() ? t.run_begin[k + 1] : y.size();
    jc.run_offsets.push_back(end > begin ? (y - u).segment(begin, end - begin).mean() : 0.0);
  }
  describe(jc, o);
  const auto [low, high] = std::minmax_element(jc.run_offsets.begin(), jc.run_offsets.end());
  const double std_y = std::sqrt(spread / std::max<double>(1.0, static_cast<double>(y.size() - 1)));
  if (jc.explained && jc.run_offsets.size() > 1 && *high - *low > 0.2 * std_y) {
    jc.findings.push_back("the mean of torque - nominal changes between runs, from " + format("%.3g", *low) + " to " + format("%.3g", *high) +
                          " N m: a sensor bias that drifts, or a payload that changes?");
  }
  return jc;
}

// An order of the log's columns (order[j]: the log's joint or torque column for URDF joint j),
// with the factor on each joint's torque and the sum of the joints' fit R^2 it reaches.
struct Suggestion {
  std::vector<Eigen::Index> order;
  std::vector<double> scale;  // on top of the table's torques
  double score = 0.0;         // the sum of the joints' R^2
  Eigen::Index explained = 0; // joints whose line reaches min_r2 (its sign and scale then fixed)

  bool is_permutation() const {
    std::vector<Eigen::Index> sorted = order;
    std::sort(sorted.begin(), sorted.end());
    return std::adjacent_find(sorted.begin(), sorted.end()) == sorted.end();
  }
  // More joints explained, then more of the torque.
  bool beats(const Suggestion& other) const {
    return explained != other.explained ? explained > other.explained : score > other.score + 1e-9;
  }
};

// The sign and the scale that a joint's line suggests: -1 for a negative gain, 1/|gain| for one
// far from 1, when the line explains the torque at all.
double suggested_factor(const Line& line, const ConventionCheckOptions& o) {
  if (line.r2 < o.min_r2) return 1.0;
  const double magnitude = std::abs(line.a);
  const double sign = line.a < 0.0 ? -1.0 : 1.0;
  if (magnitude >= 0.5 && magnitude <= 2.0) return sign;
  // Near 1000 or 1/1000 it is a unit: the exact factor.
  if (const double unit = unit_gain(magnitude); unit != 0.0) return sign / unit;
  return sign / round3(magnitude);
}

// Torque columns in another order: each joint's best column.
// Torque columns in another order: each joint's best column, where it fits clearly better than
// the joint's own; where two joints would take one column, those that could keep their own do.
Suggestion torque_suggestion(const ResidualTable& t, const ConventionReport& report, const ConventionCheckOptions& o) {
  Suggestion out;
  const Eigen::Index n = static_cast<Eigen::Index>(report.joints.size());
  for (Eigen::Index j = 0; j < n; ++j) {
    const JointConvention& jc = report.joints[static_cast<std::size_t>(j)];
    const bool other = jc.best_column_index != j && clearly_better(jc.best_r2, jc.fit_r2, o.unexplained_ratio);
    out.order.push_back(other ? jc.best_column_index : j);
  }
  for (Eigen::Index j = 0; j < n; ++j) {
    const Eigen::Index column = out.order[static_cast<std::size_t>(j)];
    if (column != j && std::count(out.order.begin(), out.order.end(), column) > 1) out.order[static_cast<std::size_t>(j)] = j;
  }
  for (Eigen::Index j = 0; j < n; ++j) {
    const Line line = fit(t.nominal_torque.col(j), t.torque.col(out.order[static_cast<std::size_t>(j)]));
    out.scale.push_back(suggested_factor(line, o));
    out.score += line.r2;
    out.explained += line.r2 >= o.min_r2;
  }
  return out;
}

// The nominal model's torques at row r with URDF joint j moved as the log's joint order[j].
class ReorderedNominal {
 public:
  ReorderedNominal(const ResidualTable& t, const NominalModel& model)
      : t_(t), model_(model), q_(t.q.cols()), dq_(t.q.cols()), ddq_(t.q.cols()), u_(t.q.cols()) {}
  const Eigen::VectorXd& at(Eigen::Index r, const std::vector<Eigen::Index>& order) {
    for (Eigen::Index j = 0; j < q_.size(); ++j) {
      const Eigen::Index from = order[static_cast<std::size_t>(j)];
      q_[j] = t_.q(r, from);
      dq_[j] = t_.dq(r, from);
      ddq_[j] = t_.ddq(r, from);
    }
    model_.inverse_dynamics(q_, dq_, ddq_, u_);
    return u_;
  }

 private:
  const ResidualTable& t_;
  const NominalModel& model_;
  Eigen::VectorXd q_, dq_, ddq_, u_;
};

// Whole joints in another order: the nominal model at the permuted motion against the permuted
// torques, on `rows`; each joint's line into `lines`.
double joint_order_score(const ResidualTable& t, const NominalModel& model, const std::vector<Eigen::Index>& rows,
                         const std::vector<Eigen::Index>& order, std::vector<Line>& lines) {
  const Eigen::Index n = t.torque.cols();
  ReorderedNominal nominal(t, model);
  std::vector<LineSums> sums(static_cast<std::size_t>(n));
  for (const Eigen::Index r : rows) {
    const Eigen::VectorXd& u = nominal.at(r, order);
    for (Eigen::Index j = 0; j < n; ++j) sums[static_cast<std::size_t>(j)].add(u[j], t.torque(r, order[static_cast<std::size_t>(j)]));
  }
  double score = 0.0;
  lines.clear();
  for (const LineSums& s : sums) {
    lines.push_back(s.line());
    score += lines.back().r2;
  }
  return score;
}

// Rows spread evenly over the table, at most `count`.
std::vector<Eigen::Index> spread_rows(Eigen::Index total, Eigen::Index count) {
  std::vector<Eigen::Index> rows;
  const Eigen::Index m = std::min(total, count);
  for (Eigen::Index k = 0; k < m; ++k) rows.push_back(k * total / m);
  return rows;
}

Suggestion evaluate_order(const ResidualTable& t, const NominalModel& model, const std::vector<Eigen::Index>& rows,
                          const std::vector<Eigen::Index>& order, const ConventionCheckOptions& o) {
  Suggestion out;
  out.order = order;
  std::vector<Line> lines;
  out.score = joint_order_score(t, model, rows, order, lines);
  for (const Line& line : lines) {
    out.scale.push_back(suggested_factor(line, o));
    out.explained += line.r2 >= o.min_r2;
  }
  return out;
}

// A local search over orders of whole joints from the given one: each step takes the best of
// every swap of two joints and (up to 10 joints) every pair of disjoint swaps, on 500 rows, while
// it explains more; the result is scored again on 2000 rows.
Suggestion joint_suggestion(const ResidualTable& t, const NominalModel& model, const ConventionCheckOptions& o) {
  const Eigen::Index n = t.torque.cols();
  const std::vector<Eigen::Index> search_rows = spread_rows(t.torque.rows(), 500);
  std::vector<Eigen::Index> start;
  for (Eigen::Index j = 0; j < n; ++j) start.push_back(j);
  Suggestion best = evaluate_order(t, model, search_rows, start, o);
  std::vector<std::pair<Eigen::Index, Eigen::Index>> swaps;
  for (Eigen::Index a = 0; a < n; ++a) {
    for (Eigen::Index b = a + 1; b < n; ++b) swaps.emplace_back(a, b);
  }
  const auto apply = [](std::vector<Eigen::Index> order, std::pair<Eigen::Index, Eigen::Index> swap) {
    std::swap(order[static_cast<std::size_t>(swap.first)], order[static_cast<std::size_t>(swap.second)]);
    return order;
  };
  for (Eigen::Index step = 0; step < n; ++step) {
    Suggestion next = best;
    for (std::size_t u = 0; u < swaps.size(); ++u) {
      const std::vector<Eigen::Index> once = apply(best.order, swaps[u]);
      if (Suggestion trial = evaluate_order(t, model, search_rows, once, o); trial.beats(next)) next = std::move(trial);
      if (n > 10) continue;
      for (std::size_t v = u + 1; v < swaps.size(); ++v) {
        const auto [a, b] = swaps[u];
        const auto [c, d] = swaps[v];
        if (a == c || a == d || b == c || b == d) continue;
        if (Suggestion trial = evaluate_order(t, model, search_rows, apply(once, swaps[v]), o); trial.beats(next)) next = std::move(trial);
      }
    }
    if (next.order == best.order) break;
    best = std::move(next);
  }
  return evaluate_order(t, model, spread_rows(t.torque.rows(), 2000), best.order, o);
}

std::string column_list(const std::vector<std::string>& columns, const std::vector<Eigen::Index>& order, std::vector<std::string>& out) {
  std::string text;
  for (std::size_t j = 0; j < order.size(); ++j) {
    out.push_back(columns[static_cast<std::size_t>(order[j])]);
    if (j > 0) text += ',';
    text += out.back();
  }
  return text;
}

// The measured and the nominal torques of every row under the chosen suggestion.
void suggested_torques(const ResidualTable& t, const NominalModel& model, const Suggestion& chosen, bool whole_joints,
                       ConventionReport& report) {
  const Eigen::Index rows = t.torque.rows(), n = t.torque.cols();
  report.suggested_torque.resize(rows, n);
  for (Eigen::Index j = 0; j < n; ++j) {
    report.suggested_torque.col(j) = chosen.scale[static_cast<std::size_t>(j)] * t.torque.col(chosen.order[static_cast<std::size_t>(j)]);
  }
  if (!whole_joints) {
    report.suggested_nominal_torque = t.nominal_torque;
    return;
  }
  report.suggested_nominal_torque.resize(rows, n);
  ReorderedNominal nominal(t, model);
  for (Eigen::Index r = 0; r < rows; ++r) report.suggested_nominal_torque.row(r) = nominal.at(r, chosen.order).transpose();
}

// The better of the two suggestions, as columns, factors and one line of advice, when some joint
// is not explained.
void advise(ConventionReport& report, const ResidualTable& t, const NominalModel& model, const ResidualLogOptions& log,
            const ConventionCheckOptions& o) {
  if (report.explained) return;
  const Eigen::Index n = t.torque.cols();
  // The log as it is, then the two kinds of mistake: the one that explains more joints (then
  // more of the torque) is suggested, if it explains more than the log as it is.
  Suggestion current;
  for (Eigen::Index j = 0; j < n; ++j) current.order.push_back(j);
  for (const JointConvention& jc : report.joints) {
    current.explained += jc.explained;
    current.score += jc.fit_r2;
  }
  const Suggestion torque = torque_suggestion(t, report, o);
  const Suggestion joints = joint_suggestion(t, model, o);
  const bool whole_joints = joints.order != current.order && (!torque.is_permutation() || joints.beats(torque));
  const Suggestion& chosen = whole_joints ? joints : torque;
  if (!chosen.is_permutation()) {
    report.advice.push_back("two joints fit best to the same torque column, and no order of whole joints explains more: check "
                            "the columns against the URDF's joints");
    return;
  }
  if (!chosen.beats(current) || chosen.explained == current.explained) {
    report.advice.push_back("no other order, sign or scale of the columns explains more joints: check the URDF (masses, "
                            "frames, gravity) and what the torque columns hold (filtered, compensated, commanded)");
    return;
  }
  std::string advice = whole_joints ? "the log's joints look like another order of the URDF's: try" : "try";
  if (whole_joints) {
    advice += " ResidualLogOptions::q " + column_list(log.q, chosen.order, report.suggested_q);
    if (!log.dq.empty()) advice += " ResidualLogOptions::dq " + column_list(log.dq, chosen.order, report.suggested_dq);
    if (!log.ddq.empty()) advice += " ResidualLogOptions::ddq " + column_list(log.ddq, chosen.order, report.suggested_ddq);
  }
  // The torque columns only where their order changes; the factors whenever any is not 1 or the
  // log has factors already (they are the whole of them, on top of what the table carries).
  const std::string tau = column_list(log.tau, chosen.order, report.suggested_tau);
  if (chosen.order != current.order) advice += " ResidualLogOptions::tau " + tau;
  std::string factors;
  for (std::size_t j = 0; j < chosen.order.size(); ++j) {
    const double existing = log.tau_scale.empty() ? 1.0 : log.tau_scale[static_cast<std::size_t>(chosen.order[j])];
    report.suggested_tau_scale.push_back(chosen.scale[j] * existing);
    if (j > 0) factors += ',';
    factors += format("%.6g", report.suggested_tau_scale.back());
  }
  const bool any_factor = std::any_of(report.suggested_tau_scale.begin(), report.suggested_tau_scale.end(), [](double s) { return s != 1.0; });
  if (any_factor || !log.tau_scale.empty()) advice += " ResidualLogOptions::tau_scale " + factors;
  report.advice.push_back(advice);
  suggested_torques(t, model, chosen, whole_joints, report);
}

}  // namespace

ConventionReport check_conventions(const ResidualTable& t, const NominalModel& model, const ResidualLogOptions& log,
                                   const ConventionCheckOptions& o) {
  const Eigen::Index n = t.torque.cols();
  const std::vector<std::string>& joints = model.joint_names();
  const std::vector<std::string>& columns = log.tau;
  if (static_cast<Eigen::Index>(joints.size()) != n || static_cast<Eigen::Index>(columns.size()) != n ||
      (!log.tau_scale.empty() && static_cast<Eigen::Index>(log.tau_scale.size()) != n) ||
      t.nominal_torque.cols() != n || t.nominal_torque.rows() != t.torque.rows() || t.run_begin.empty() || t.q.cols() != n ||
      t.q.rows() != t.torque.rows() || t.dq.rows() != t.torque.rows() || t.ddq.rows() != t.torque.rows()) {
    throw Error(ErrorCode::usage, "check_conventions: joints, torque columns and the residual table do not match");
  }
  if (!(o.min_r2 <= 1.0) || !(o.unexplained_ratio > 0.0 && o.unexplained_ratio <= 1.0) || o.max_shift < 0) {
    throw Error(ErrorCode::usage, "check_conventions: min_r2 must be at most 1, unexplained_ratio in (0, 1], max_shift not negative");
  }
  // The median time step, for the shift in seconds.
  double step = 0.0;
  if (const auto time = t.table.index_of("t"); time && t.table.rows() > 1) {
    std::vector<double> steps;
    const Eigen::VectorXd tc = t.table.values.col(static_cast<Eigen::Index>(*time));
    for (Eigen::Index i = 1; i < tc.size(); ++i) {
      if (tc[i] > tc[i - 1]) steps.push_back(tc[i] - tc[i - 1]);
    }
    if (!steps.empty()) {
      std::nth_element(steps.begin(), steps.begin() + static_cast<std::ptrdiff_t>(steps.size() / 2), steps.end());
      step = steps[steps.size() / 2];
    }
  }
  ConventionReport report;
  for (Eigen::Index j = 0; j < n; ++j) report.joints.push_back(check_joint(t, j, joints, columns, o, step));
  report.explained = std::all_of(report.joints.begin(), report.joints.end(), [](const JointConvention& jc) { return jc.explained; });
  advise(report, t, model, log, o);
  return report;
}

}  // namespace gpcomp::dynamics
