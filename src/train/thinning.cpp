#include "gpcomp/train/thinning.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <sstream>

#include <Eigen/QR>

#include "detail/golden_section.hpp"
#include "gpcomp/runtime/error.hpp"
#include "gpcomp/train/basis.hpp"
#include "gpcomp/train/rigid_body_basis.hpp"
#include "gpcomp/train/standardization.hpp"

namespace gpcomp::train {
using runtime::BasisEvaluator;
using runtime::BasisFamily;

namespace {

// What the basis alone leaves of y: least squares, rank-revealing (dependent columns get zero).
Eigen::VectorXd least_squares_residual(const Eigen::MatrixXd& h, const Eigen::VectorXd& y) {
  return y - h * h.colPivHouseholderQr().solve(y);
}

// With a learned v_c (shared or not), the basis alone of each output is fitted with its own:
// column k of h is the Coulomb column (coulomb_basis_column), and log v_c minimises the
// residual's sum of squares (a grid of 24 over its box, then golden sections around the best).
Eigen::VectorXd residual_with_learned_coulomb(Eigen::MatrixXd h, Eigen::Index k, const Eigen::VectorXd& velocity,
                                              const CoulombVelocityBounds& bounds, const Eigen::VectorXd& y) {
  Eigen::VectorXd column;
  const auto squares = [&](double log_velocity) {
    coulomb_basis_column(velocity, log_velocity, 1.0, column);
    h.col(k) = column;
    return least_squares_residual(h, y).squaredNorm();
  };
  constexpr int kGrid = 24;
  const double lo = std::log(bounds.lower), hi = std::log(bounds.upper), step = (hi - lo) / (kGrid - 1);
  int best = 0;
  double best_value = std::numeric_limits<double>::infinity();
  for (int g = 0; g < kGrid; ++g) {
    const double value = squares(lo + step * g);
    if (value < best_value) best = g, best_value = value;
  }
  const double a = lo + step * std::max(best - 1, 0), b = lo + step * std::min(best + 1, kGrid - 1);
  squares(detail::golden_section_minimum(squares, a, b, 1e-3));  // h holds the column at the minimum
  return least_squares_residual(h, y);
}

}  // namespace

std::vector<std::optional<AutocorrelationTime>> residual_autocorrelation(const Dataset& data, const FitOptions& options) {
  std::vector<std::optional<AutocorrelationTime>> measured(static_cast<std::size_t>(data.output_dim()));
  if (data.time.size() == 0 || data.rows() == 0) return measured;
  const TimeRuns runs = time_runs(data.time, data.run_labels);
  const Eigen::MatrixXd z = standardize(data.inputs, fit_standardization(data.inputs));
  const bool rbd = options.basis == BasisFamily::rbd;
  RigidBodyBasisPlan plan;
  if (rbd) plan = plan_rigid_body_basis(options.rigid_body, data.input_names, data.output_names, data.inputs, options.seed);
  BasisEvaluator evaluator(options.basis, &plan.basis, z.cols());
  for (std::size_t o = 0; o < measured.size(); ++o) {
    const Eigen::VectorXd y = data.outputs.col(static_cast<Eigen::Index>(o));
    Eigen::VectorXd residual = y.array() - y.mean();
    if (options.basis != BasisFamily::none) {
      const Eigen::Index joint = rbd ? plan.output_joint[o] : 0;
      const std::vector<Eigen::Index> columns = rbd ? plan.output_columns[o] : std::vector<Eigen::Index>{};
      const Eigen::Index p = rbd ? static_cast<Eigen::Index>(columns.size()) : basis_size(options.basis, z.cols());
      const Eigen::MatrixXd h = basis_matrix(evaluator, p, joint, columns, 1.0, data.inputs, z);
      const Eigen::Index k = rbd ? coulomb_column_position(plan, o, columns) : -1;
      if (k >= 0 && options.rigid_body.coulomb != RigidBodyBasisOptions::CoulombVelocity::fixed) {
        const Eigen::VectorXd velocity = data.inputs.col(plan.basis.dq_inputs[static_cast<std::size_t>(joint)]);
        residual = residual_with_learned_coulomb(h, k, velocity, coulomb_velocity_bounds(options.rigid_body.coulomb_velocity, velocity), y);
      } else {
        residual = least_squares_residual(h, y);
      }
    }
    measured[o] = autocorrelation_time(residual, runs);
  }
  return measured;
}

double guard_gap(const std::vector<std::optional<AutocorrelationTime>>& measured, const FitOptions& options) {
  double guard = 0.0;
  if (options.basis == BasisFamily::none) return guard;
  for (const auto& m : measured) {
    if (m && m->reached) guard = std::max(guard, m->seconds);
  }
  return guard;
}

namespace {

std::vector<Eigen::Index> every_row(Eigen::Index rows) {
  std::vector<Eigen::Index> all(static_cast<std::size_t>(rows));
  std::iota(all.begin(), all.end(), Eigen::Index{0});
  return all;
}

std::string seconds_text(double seconds) {
  std::ostringstream text;
  text.precision(3);
  text << seconds << " s";
  return text.str();
}

}  // namespace

Thinning choose_thinning(const Dataset& data, const FitOptions& options, const ThinningOptions& thinning,
                         const std::vector<std::optional<AutocorrelationTime>>& measured) {
  using Mode = ThinningOptions::Mode;
  Thinning out;
  out.rows = data.rows();
  if (thinning.mode == Mode::spacing) {
    if (!(thinning.spacing > 0.0 && std::isfinite(thinning.spacing))) {
      throw Error(ErrorCode::usage, "ThinningOptions::spacing must be positive and finite (seconds)");
    }
    if (data.time.size() == 0) throw Error(ErrorCode::usage, "ThinningOptions::spacing needs the rows' times (a time column)");
    out.spacing = thinning.spacing;
    out.reason = "as given";
  } else if (thinning.mode == Mode::none) {
    out.reason = "not thinned (as asked)";
  } else if (data.time.size() == 0) {
    out.reason = "not thinned: no time column";
  } else if (options.basis == runtime::BasisFamily::none) {
    out.reason = "not thinned: without a basis the residual is the signal itself, whose autocorrelation is not the noise's "
                 "(give a spacing to thin)";
  } else {
    std::string shortest;
    for (std::size_t o = 0; o < measured.size(); ++o) {
      if (!measured[o] || !measured[o]->reached) continue;
      const double crossing = crossing_time(*measured[o]);
      if (shortest.empty() || crossing < out.spacing) {
        out.spacing = crossing;
        shortest = data.output_names[o];
      }
    }
    out.reason = !shortest.empty() ? "the shortest residual autocorrelation time (" + shortest + ")"
                                   : "not thinned: no output's residual autocorrelation fell below the threshold";
  }
  if (out.spacing > 0.0) {
    const TimeRuns runs = time_runs(data.time, data.run_labels);
    out.kept = thin_rows(data.time, runs, out.spacing);
    out.reason = seconds_text(out.spacing) + ", " + out.reason;
  } else {
    out.kept = every_row(data.rows());
  }
  return out;
}

}  // namespace gpcomp::train
