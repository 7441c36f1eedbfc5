// What fit_gp maximises for one output, behind one interface: the exact LML, the exact LOO log
// predictive probability, and the FITC and VFE objectives (fit_objective.cpp).
//
// The variables x are the GP's log-parameters theta (kernel, then log noise: `names`, p of them),
// then any extra ones (the inducing inputs when they are optimised, or an rbd output's log v_c),
// boxed by `lower`/`upper`.
// evaluate() gives F(x) without priors; fit.cpp adds the priors on theta, negates for the
// minimiser, runs the starts (one multi-start driver) and builds the report. freeze() turns the
// winner into the OutputModel the runtime predicts with.
//
// Threads: an objective is used by one thread at a time. When concurrent_starts() is true, the
// driver gives every thread its own clone() and each evaluation is single-threaded (results do
// not depend on the thread count); otherwise starts run one after the other and each evaluation
// uses the threads it was built with (sparse objectives, over fixed row groups).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "gpcomp/train/correlated_noise.hpp"
#include "gpcomp/train/fit.hpp"
#include "gpcomp/runtime/model.hpp"

namespace gpcomp::train::detail {

// What every method shares: the kernel, its parameter names, log bounds and priors.
struct FitParameters {
  runtime::Kernel kernel;
  // FitOptions::Noise::ornstein_uhlenbeck: the training rows' times; its two parameters follow
  // the noise's in `names` (exact_gp.hpp). Null: white noise.
  std::shared_ptr<const CorrelatedNoise> correlated_noise;
  std::vector<std::string> names;
  Eigen::VectorXd lower, upper;
  std::vector<Prior> priors;
};

// The LML and LOO log probability the report gives at a point (NaN where not defined).
struct FitMeasures {
  double log_marginal_likelihood = 0.0;
  double loo_log_probability = 0.0;
};

class FitObjective {
 public:
  virtual ~FitObjective() = default;

  std::vector<std::string> names;  // the p GP parameters (gp_parameter_names)
  Eigen::VectorXd lower, upper;    // over all variables, log space for theta

  Eigen::Index parameter_count() const { return static_cast<Eigen::Index>(names.size()); }

  // A copy for another thread.
  virtual std::unique_ptr<FitObjective> clone() const = 0;
  virtual bool concurrent_starts() const = 0;
  // x0 from a start theta0 (appends the extra variables' initial values; a theta0 that already
  // has them is taken as it is).
  virtual Eigen::VectorXd initial_point(const Eigen::VectorXd& theta0) const { return theta0; }
  // F(x) and, with gradient != nullptr, dF/dx (resized to x's size). False if F cannot be
  // evaluated there (factorisation failed); never throws for numerical trouble.
  virtual bool evaluate(const Eigen::VectorXd& x, double& value, Eigen::VectorXd* gradient) = 0;
  // Report every this many evaluations (the exact ones are fast and concurrent).
  virtual int progress_every() const { return 1; }
  // Puts an evaluation's F into a progress event.
  virtual void describe(double value, FitProgress& event) const { event.log_marginal_likelihood = value; }
  // The measures at a start's optimum; `log_prior` is the priors' sum at its theta (0 if !opt.ok).
  virtual FitMeasures at_optimum(const OptimizationResult& opt, double log_prior) = 0;
  // The frozen output at x (name and target standardisation are the caller's). `reported`
  // holds the winner's at_optimum() measures; an objective may replace them with the
  // posterior's own value. Throws gpcomp::Error(numerical) if x cannot be factorised.
  virtual runtime::OutputModel freeze(const Eigen::VectorXd& x, bool keep_variance, FitMeasures& reported) = 0;
  // Why no start could be evaluated, for the error message.
  virtual std::string failure_text() const = 0;
  // What this output's data say about the basis coefficients at x (basis.hpp), for the basis
  // shared across outputs. Throws gpcomp::Error(numerical) if x cannot be factorised.
  virtual BasisEvidence basis_evidence(const Eigen::VectorXd& x) = 0;
};

// An rbd output's Coulomb column at unit RMS over its joint's velocities v
// (coulomb_basis_column, rigid_body_basis.hpp), with log v_c one more variable after theta,
// boxed by lower/upper.
struct CoulombColumn {
  Eigen::Index column = -1;        // in H; -1: v_c is fixed
  Eigen::Index model_column = -1;  // in the model's basis columns (whose scale it sets)
  Eigen::VectorXd velocity;        // v per row [rad/s or m/s]
  double target_scale = 1.0;
  double initial = 0.0, lower = 0.0, upper = 0.0;  // log v_c

  bool learned() const { return column >= 0; }
  Eigen::VectorXd values(double log_velocity) const;  // the column at v_c = exp(log_velocity)
};

// Exact GP (objective lml or loo) of one output on the standardised inputs z and targets y,
// with the explicit basis columns h (N x p, none when p = 0) under basis_prior; with a learned
// Coulomb column, dF/dlog v_c = sum_i (dLML/dH)_ik dh_ik/dlog v_c (exact_gp.hpp).
std::unique_ptr<FitObjective> make_exact_objective(const FitParameters& parameters, const Eigen::MatrixXd& z,
                                                   const Eigen::VectorXd& y, FitOptions::Objective objective,
                                                   const JitterPolicy& jitter, const Eigen::MatrixXd& h,
                                                   const BasisPrior& basis_prior, const CoulombColumn& coulomb = {});

// FITC or VFE of one output; with optimize_inducing the inducing inputs are variables too, each
// boxed within half the data's range beyond it.
struct SparseObjectiveSetup {
  runtime::ModelMethod method = runtime::ModelMethod::vfe;
  Eigen::MatrixXd inducing;  // initial U, standardised, M x d
  bool optimize_inducing = false;
  int threads = 1;
  Eigen::Index block_rows = 256;
  JitterPolicy jitter;
  Eigen::MatrixXd basis;   // explicit basis columns H (N x p), none when p = 0
  BasisPrior basis_prior;
  const RowSplit* split = nullptr;      // not owned; nullptr: one process
  Eigen::VectorXd input_low, input_high;  // of z over every process (the inducing inputs' box)
};
std::unique_ptr<FitObjective> make_sparse_objective(const FitParameters& parameters, const Eigen::MatrixXd& z,
                                                    const Eigen::VectorXd& y, const SparseObjectiveSetup& setup);

}  // namespace gpcomp::train::detail
