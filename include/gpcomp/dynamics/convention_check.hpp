// How much of a log's measured torque the nominal model explains, joint by joint, and which
// column mapping, sign, scale or time shift would explain more: a check that a log's conventions
// (column order, signs, units, filtering) match the URDF's before a GP learns the difference.
//
// For joint j, with y its measured torque and u_j the nominal model's (ResidualTable::torque,
// nominal_torque, over all rows):
//   r2            = 1 - sum (y - u_j)^2 / sum (y - mean y)^2      the nominal model as it is
//   gain, offset  : least squares y ~ gain u_j + offset, fit_r2 its R^2 (the squared correlation)
//   best_column   : of the measured columns k, the one whose least-squares fit y_k ~ a u_j + b has
//                   the highest R^2 (best_r2), with best_sign = sign(a), best_gain = |a|
//   shift         : the lag L (|L| <= max_shift samples, within runs) of the highest R^2 of
//                   y(t) ~ a u_j(t - L) + b, when it beats lag 0 by 0.01 (else 0); L > 0: the
//                   torque comes L samples after the motion
//   run_offsets   : mean(y - u_j) per run [N m]: a sensor bias, and whether it changes by run.
// "Clearly better" below means leaving at most unexplained_ratio (1/2) of the part 1 - R^2 that
// the other leaves. A joint is explained when its line fits (fit_r2 >= min_r2) with a gain
// between 0.5 and 2 and no other column fits it clearly better: a nominal model whose masses are
// off (a payload) still explains the torque, and the GP learns the difference, while a flipped
// sign, a unit, another column or no fit at all is a convention to check. The findings say in
// words what looks wrong, also where a shift fits clearly better, or (for an explained joint) the
// mean of y - u changes between runs by more than 0.2 standard deviations of y.
// When a joint is not explained, two kinds of mistake are looked for (ConventionReport::advice):
//   - torque columns in another order, sign or scale: each joint's best column where it fits
//     clearly better than its own (a joint whose best column another joint takes too keeps its
//     own), and the sign and scale of its line;
//   - whole joints in another order (the log's q, dq, ddq and tau of one joint belong to another
//     URDF joint): the nominal model evaluated with the joints permuted, found by a local search
//     from the given order (swaps of two joints and, up to 10 joints, pairs of such swaps, on 500
//     rows spread over the log) while more joints are explained, then more of the torque; the
//     order found is scored again on 2000 rows.
// The one that explains more joints (then more torque) is suggested, if it explains more joints
// than the log as it is.
// The advice names ResidualLogOptions::q, dq, ddq and tau (where the order changes) and
// tau_scale (the whole factors, the log's own included), so that a front end can spell them as
// its flags. Stateless, thread-safe.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "gpcomp/dynamics/nominal_model.hpp"
#include "gpcomp/dynamics/residual_log.hpp"

namespace gpcomp::dynamics {

struct ConventionCheckOptions {
  double min_r2 = 0.5;          // a joint's line must explain at least this much of its torque
  double unexplained_ratio = 0.5;  // "clearly better": leaves at most this share of the other's 1 - R^2
  Eigen::Index max_shift = 50;  // samples either way
};

struct JointConvention {
  std::string name;           // the URDF joint
  std::string torque_column;  // its measured column
  double r2 = 0.0, gain = 0.0, offset = 0.0, fit_r2 = 0.0;
  std::string best_column;
  Eigen::Index best_column_index = 0;
  int best_sign = 1;
  double best_gain = 0.0, best_r2 = 0.0;
  Eigen::Index shift = 0;  // samples
  double shift_seconds = 0.0, shift_r2 = 0.0;
  std::vector<double> run_offsets;
  bool explained = false;
  std::vector<std::string> findings;  // sentences, empty when nothing looks wrong
};

struct ConventionReport {
  std::vector<JointConvention> joints;
  bool explained = false;  // every joint explained
  // When a joint is not explained: the columns and factors (the log's tau_scale times the
  // suggested sign and scale) to try; empty otherwise. suggested_q (and dq, ddq when they were
  // logged) only when whole joints are suggested in another order.
  std::vector<std::string> suggested_q, suggested_dq, suggested_ddq, suggested_tau;
  std::vector<double> suggested_tau_scale;
  // With a suggestion, per row and joint: the measured torque and the nominal one under it (rows
  // x joints, as ResidualTable::torque), for plots of before and after; empty otherwise.
  Eigen::MatrixXd suggested_torque, suggested_nominal_torque;
  std::vector<std::string> advice;  // what to try, in words
};

// `log`: the options the table was built with (its columns and tau_scale), `model` the nominal
// model it was built with; the table's "t" column gives the shift in seconds. Throws usage for
// sizes that do not match the table.
ConventionReport check_conventions(const ResidualTable& table, const NominalModel& model, const ResidualLogOptions& log,
                                   const ConventionCheckOptions& options);

}  // namespace gpcomp::dynamics
