#include "common/fit_flags.hpp"

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <ctime>

#include "common/chain_flags.hpp"
#include "gpcomp/runtime/error.hpp"

#include "common/conventions.hpp"

namespace gpcomp::tools {

void add_series_flags(CLI::App& app, options::SeriesSettings& s, bool with_select) {
  app.add_option("--time", s.time,
                 "Time column [s] (auto: t when the file has one; none: no time). With a time the fit measures each "
                 "output's residual autocorrelation time, thins the rows by it and holds out time blocks (one process only)")
      ->capture_default_str();
  app.add_option("--run", s.run, "Column numbering the runs of the rows (a time that goes back or jumps starts one too)");
  app.add_option("--thin", s.thin,
                 "Keep rows at least this far apart in time within each run: auto (the shortest time over the outputs at "
                 "which the autocorrelation of the residual the basis alone leaves crosses 0.1; without a basis, every row), none, or SECONDS")
      ->capture_default_str();
  if (!with_select) return;
  app.add_option("--select", s.select,
                 "Choose each output's model by its NLPD on K held-out time blocks, each with a guard gap of the "
                 "autocorrelation time, then refit the choice on every row kept: blocked:K or none. Candidates: the basis "
                 "alone and the basis + the kernel, and with --noise ou the basis + the kernel with correlated noise "
                 "(without a basis, or with --kernel none, there is one)")
      ->capture_default_str();
}

void add_fit_flags(CLI::App& app, options::FitSettings& f) {
  app.add_option("--objective", f.objective,
                 "What to maximise: lml (log marginal likelihood) or loo (leave-one-out log predictive "
                 "probability, R&W 5.4.2; about twice the cost per evaluation). Reports give both")
      ->capture_default_str()->check(CLI::IsMember({"lml", "loo"}));
  app.add_option("--noise", f.noise,
                 "The noise model: white (i.i.d.), or ou, which adds noise correlated in time over the rows' times "
                 "(--time; within each run): s_c^2 exp(-|t - t'| / l_c), fitted with the hyperparameters and left out at "
                 "prediction. Exact method only. With --select, the basis + the kernel with it is one more candidate, "
                 "kept where its held-out blocks score best")
      ->capture_default_str()->check(CLI::IsMember({"white", "ou"}));
  app.add_option("--method", f.method,
                 "exact GP, sod (exact GP on --inducing rows), fitc or vfe (sparse, --inducing inducing inputs); "
                 "auto: exact up to 5000 rows, vfe beyond")
      ->capture_default_str();
  app.add_option("--inducing", f.inducing, "M: inducing inputs (fitc, vfe; default 512) or subset rows (sod; default 2000)");
  app.add_option("--inducing-init", f.inducing_init, "Inducing inputs from kmeans (k-means++ and Lloyd steps) or random rows")
      ->capture_default_str();
  app.add_option("--subset", f.subset, "sod rows: random, or greedy (farthest-point: covers the input region evenly)")
      ->capture_default_str();
  app.add_flag("--optimize-inducing", f.optimize_inducing, "fitc / vfe: optimise the inducing inputs with the hyperparameters");
  app.add_option("--block-rows", f.block_rows, "fitc / vfe: rows per block of the sufficient statistics")->capture_default_str();
  app.add_option("--optimizer", f.optimizer,
                 std::string("auto (nlopt:lbfgs and ceres:bfgs from each start, the better end kept; nlopt:lbfgs alone above ")
                     .append(std::to_string(train::FitOptions{}.auto_optimizer_pair_rows))
                     .append(" rows), ceres:bfgs, ceres:lbfgs, nlopt:lbfgs, nlopt:slsqp, nlopt:mma, nlopt:tnewton, nlopt:bobyqa, none"))
      ->capture_default_str();
  app.add_option("--restarts", f.restarts, "Random restarts after the data-driven start, per fit")
      ->capture_default_str()->check(CLI::NonNegativeNumber);
  add_seed_option(app, f.seed, "restart draws, inducing inputs or subset rows; gp-cv: also random folds");
  app.add_option("--max-iters", f.max_iters, "Iteration limit per start and optimiser (auto: each of its two; NLopt: evaluations)")
      ->capture_default_str()->check(CLI::PositiveNumber);
  app.add_option("--bounds", f.bounds, "Bounds in natural units: name=lo:hi,... (e.g. noise_variance=1e-6:1)");
  app.add_option("--prior", f.prior, "Priors (MAP): name=lognormal:MU:SIGMA or name=gamma:SHAPE:RATE,...");
  app.add_option("--basis", f.basis,
                 "Explicit basis functions h^T beta beside the GP, beta integrated out (every method): none, "
                 "constant, linear ([1, z]), rbd (the joint-torque regressor of --urdf: 10 inertial parameters per "
                 "link and viscous and Coulomb friction per joint, reduced to the identifiable ones)")
      ->capture_default_str();
  app.add_option("--basis-prior", f.basis_prior,
                 "Prior of beta, standardised units: normal:SD (beta ~ N(0, SD^2 I)) or vague (the flat limit)")
      ->capture_default_str();
  app.add_option("--urdf", f.urdf, "--basis rbd: the nominal URDF (the one gp-residual labelled the data with)");
  add_chain_flags(app, f.chain, "--basis rbd: ");
  app.add_option("--coulomb-velocity", f.coulomb_velocity,
                 "--basis rbd: v_c of the Coulomb friction columns tanh(dq / v_c) [rad/s or m/s]: learn (each "
                 "joint's by the marginal likelihood, from 0.01), learn:V0 (from V0), shared or shared:V0 (one for "
                 "every joint), or a fixed V")
      ->capture_default_str();
  app.add_option("--torque-offset", f.torque_offset,
                 "--basis rbd: joint (a constant torque column per joint, the sensor's offset, in N m), run (that "
                 "column, the mean over runs, and an offset per run around it, fitted as a random effect with the "
                 "exact method: needs --run or --time) or none")
      ->capture_default_str();
  app.add_option("--basis-inputs", f.basis_inputs,
                 "--basis rbd: the inputs of each joint, base to tip, as q=a,b;dq=c,d;ddq=e,f (default: by name, "
                 "q_<joint> or q_1..q_n, and likewise dq, ddq)");
  app.add_option("--basis-share", f.basis_share,
                 "--basis rbd: outputs (one set of inertial parameters for every output, integrated out jointly) "
                 "or none (one per output)")
      ->capture_default_str()
      ->check(CLI::IsMember({"outputs", "none"}));
  app.add_option("--init", f.init, "Initial values: name=value,... or a JSON file {\"name\": value}");
}

std::string fixed_fitted_at() {
  const char* epoch = std::getenv("SOURCE_DATE_EPOCH");
  if (!epoch || !*epoch) return "";
  char* end = nullptr;
  errno = 0;
  const long long seconds = std::strtoll(epoch, &end, 10);
  if (*end != '\0' || seconds < 0 || errno != 0) {
    throw Error(ErrorCode::usage, std::string("SOURCE_DATE_EPOCH must be whole seconds since 1970, got '") + epoch + "'");
  }
  return train::utc_timestamp(static_cast<std::time_t>(seconds));
}

}  // namespace gpcomp::tools
