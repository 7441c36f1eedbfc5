#include "common/fit_flags.hpp"

#include <cerrno>
#include <cstdlib>
#include <ctime>

#include "common/fit_values.hpp"
#include "gpcomp/dynamics/nominal_model.hpp"
#include "gpcomp/runtime/error.hpp"

namespace gpcomp::tools {

void add_fit_flags(CLI::App& app, FitFlags& f) {
  app.add_option("--objective", f.objective,
                 "What to maximise: lml (log marginal likelihood) or loo (leave-one-out log predictive "
                 "probability, R&W 5.4.2; about twice the cost per evaluation). Reports give both")
      ->capture_default_str()->check(CLI::IsMember({"lml", "loo"}));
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
                 "ceres:bfgs, ceres:lbfgs, nlopt:lbfgs, nlopt:slsqp, nlopt:mma, nlopt:tnewton, nlopt:bobyqa, none")
      ->capture_default_str();
  app.add_option("--restarts", f.restarts, "Random restarts after the data-driven start, per fit")
      ->capture_default_str()->check(CLI::NonNegativeNumber);
  app.add_option("--seed", f.seed, "Seed of the restart draws and of the inducing inputs or subset (gp-cv: also of random folds)")
      ->capture_default_str();
  app.add_option("--max-iters", f.max_iters, "Iteration limit per start (NLopt: evaluations)")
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
  app.add_option("--base", f.base, "--basis rbd: base link of the chain (default: the URDF's root link)");
  app.add_option("--tip", f.tip, "--basis rbd: tip link of the chain (default: the only leaf link)");
  app.add_option("--gravity", f.gravity, "--basis rbd: gravity in the base frame [m/s^2]")
      ->delimiter(',')
      ->expected(3)
      ->capture_default_str();
  app.add_option("--coulomb-velocity", f.coulomb_velocity,
                 "--basis rbd: v_c of the Coulomb friction columns tanh(dq / v_c) [rad/s or m/s]")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--basis-inputs", f.basis_inputs,
                 "--basis rbd: the inputs of each joint, base to tip, as q=a,b;dq=c,d;ddq=e,f (default: by name, "
                 "q_<joint> or q1..qn, and likewise dq, ddq)");
  app.add_option("--basis-share", f.basis_share,
                 "--basis rbd: outputs (one set of inertial parameters for every output, integrated out jointly) "
                 "or none (one per output)")
      ->capture_default_str()
      ->check(CLI::IsMember({"outputs", "none"}));
  app.add_option("--init", f.init, "Initial values: name=value,... or a JSON file {\"name\": value}");
}

train::FitOptions to_fit_options(const FitFlags& f) {
  train::FitOptions o;
  o.objective = train::objective_from_name(f.objective);
  o.method = train::method_from_name(f.method);
  o.inducing = f.inducing;
  o.inducing_init = train::inducing_init_from_name(f.inducing_init);
  o.subset = train::subset_from_name(f.subset);
  o.optimize_inducing = f.optimize_inducing;
  o.block_rows = f.block_rows;
  o.optimizer.name = f.optimizer;
  o.optimizer.max_iterations = f.max_iters;
  o.restarts = f.restarts;
  o.seed = f.seed;
  if (!f.bounds.empty()) o.bounds = parse_bounds(f.bounds);
  if (!f.prior.empty()) o.priors = parse_priors(f.prior);
  if (!f.init.empty()) o.initial_values = parse_init(f.init);
  o.basis = train::parse_basis_family(f.basis);
  o.basis_prior = train::parse_basis_prior(f.basis_prior);
  const bool rbd = o.basis == BasisFamily::rbd;
  // CLI11 checks these on the command line; the Python package fills FitFlags without CLI11.
  if (f.basis_share != "none" && f.basis_share != "outputs") {
    throw Error(ErrorCode::usage, "--basis-share must be outputs or none, got '" + f.basis_share + "'");
  }
  if (f.gravity.size() != 3) throw Error(ErrorCode::usage, "--gravity needs 3 values, got " + std::to_string(f.gravity.size()));
  if (rbd && f.urdf.empty()) throw Error(ErrorCode::usage, "--basis rbd needs --urdf (the nominal model's URDF)");
  if (!rbd && (!f.urdf.empty() || !f.basis_inputs.empty())) {
    throw Error(ErrorCode::usage, std::string(f.urdf.empty() ? "--basis-inputs" : "--urdf") + " belongs to --basis rbd");
  }
  if (rbd) {
    dynamics::UrdfChainOptions chain;
    chain.base = f.base;
    chain.tip = f.tip;
    chain.gravity = Eigen::Vector3d(f.gravity[0], f.gravity[1], f.gravity[2]);
    o.rigid_body.chain = dynamics::UrdfChainModel::from_file(f.urdf, chain)->rigid_body_chain();
    o.rigid_body.coulomb_velocity = f.coulomb_velocity;
    o.rigid_body.share = f.basis_share == "none" ? train::RigidBodyBasisOptions::Share::none
                                                 : train::RigidBodyBasisOptions::Share::outputs;
    if (!f.basis_inputs.empty()) o.rigid_body.inputs = parse_basis_inputs(f.basis_inputs);
  }
  return o;
}

train::RigidBodyBasisOptions::Inputs parse_basis_inputs(const std::string& text) {
  train::RigidBodyBasisOptions::Inputs inputs;
  const auto fail = [&](const std::string& what) -> void {
    throw Error(ErrorCode::usage, "--basis-inputs '" + text + "': " + what + " (expected q=a,b;dq=c,d;ddq=e,f)");
  };
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t end = std::min(text.find(';', start), text.size());
    const std::string part = text.substr(start, end - start);
    const std::size_t equals = part.find('=');
    if (equals == std::string::npos) fail("'" + part + "' has no '='");
    const std::string kind = part.substr(0, equals);
    std::vector<std::string>* into = kind == "q" ? &inputs.q : kind == "dq" ? &inputs.dq : kind == "ddq" ? &inputs.ddq : nullptr;
    if (into == nullptr) fail("'" + kind + "' is not q, dq or ddq");
    if (!into->empty()) fail(kind + " is given twice");
    std::size_t at = equals + 1;
    while (at <= part.size()) {
      const std::size_t comma = std::min(part.find(',', at), part.size());
      const std::string name = part.substr(at, comma - at);
      if (name.empty()) fail("an empty column name in " + kind);
      into->push_back(name);
      at = comma + 1;
    }
    start = end + 1;
  }
  if (inputs.q.empty() || inputs.dq.empty() || inputs.ddq.empty()) fail("q, dq and ddq must all be given");
  return inputs;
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

std::string with_flag_names(std::string message) {
  // Longer names first, so that a field never matches inside another.
  static const std::pair<const char*, const char*> fields[] = {
      {"FitOptions::optimizer.max_iterations", "--max-iters"},
      {"FitOptions::optimizer.name", "--optimizer"},
      {"FitOptions::initial_values", "--init"},
      {"FitOptions::block_rows", "--block-rows"},
      {"FitOptions::basis_prior.sd", "--basis-prior"},
      {"FitOptions::objective", "--objective"},
      {"FitOptions::restarts", "--restarts"},
      {"FitOptions::inducing", "--inducing"},
      {"FitOptions::threads", "--threads"},
      {"FitOptions::method", "--method"},
      {"FitOptions::basis", "--basis"},
      {"FitOptions::bounds", "--bounds"},
      {"FitOptions::priors", "--prior"},
      {"FitOptions::kernel", "--kernel"},
      {"CrossValidationOptions::with_loo", "--loo"},
      {"CrossValidationOptions::threads", "--threads"},
  };
  for (const auto& [field, flag] : fields) {
    const std::string name(field);
    for (std::size_t at = message.find(name); at != std::string::npos; at = message.find(name, at)) {
      message.replace(at, name.size(), flag);
    }
  }
  return message;
}

int with_flag_names(const std::function<int()>& work) {
  try {
    return work();
  } catch (const Error& e) {
    throw Error(e.code(), with_flag_names(e.what()));
  }
}

}  // namespace gpcomp::tools
