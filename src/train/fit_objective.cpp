#include "detail/fit_objective.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "gpcomp/runtime/error.hpp"
#include "gpcomp/train/exact_gp.hpp"
#include "gpcomp/train/rigid_body_basis.hpp"
#include "gpcomp/train/sparse_gp.hpp"

namespace gpcomp::train::detail {
using runtime::ModelMethod;
using runtime::OutputModel;
using runtime::method_name;

namespace {

constexpr double nan = std::numeric_limits<double>::quiet_NaN();

class ExactObjective final : public FitObjective {
 public:
  ExactObjective(const FitParameters& parameters, const Eigen::MatrixXd& z, const Eigen::VectorXd& y,
                 FitOptions::Objective objective, const JitterPolicy& jitter, const Eigen::MatrixXd& h,
                 const BasisPrior& basis_prior, const CoulombColumn& coulomb)
      : loo_(objective == FitOptions::Objective::loo), coulomb_(coulomb),
        gp_(parameters.kernel, z, y, options(jitter, basis_prior, parameters.correlated_noise), h) {
    names = parameters.names;
    lower = parameters.lower;
    upper = parameters.upper;
    if (coulomb_.learned()) {
      if (loo_) throw Error(ErrorCode::usage, "the Coulomb velocity is learned with objective lml only");
      if (coulomb_.column >= gp_.basis_columns() || coulomb_.velocity.size() != gp_.rows()) {
        throw Error(ErrorCode::bad_parameter, "exact objective: the Coulomb column does not fit the basis");
      }
      lower.conservativeResize(lower.size() + 1);
      upper.conservativeResize(upper.size() + 1);
      lower[lower.size() - 1] = coulomb_.lower;
      upper[upper.size() - 1] = coulomb_.upper;
    }
  }

  Eigen::VectorXd initial_point(const Eigen::VectorXd& theta0) const override {
    if (!coulomb_.learned() || theta0.size() == lower.size()) return theta0;
    Eigen::VectorXd x0(lower.size());
    x0 << theta0, coulomb_.initial;
    return x0;
  }

  std::unique_ptr<FitObjective> clone() const override { return std::unique_ptr<FitObjective>(new ExactObjective(*this)); }
  bool concurrent_starts() const override { return true; }

  bool evaluate(const Eigen::VectorXd& x, double& value, Eigen::VectorXd* gradient) override {
    const auto theta = at(x);
    LmlEvaluation e = loo_ ? gp_.loo_log_probability(theta, gradient != nullptr)
                           : gp_.log_marginal_likelihood(theta, gradient != nullptr);
    if (!e.ok) return false;
    value = e.value;
    if (gradient == nullptr) return true;
    *gradient = std::move(e.gradient);
    if (coulomb_.learned()) {
      Eigen::VectorXd column, derivative;
      coulomb_basis_column(coulomb_.velocity, x[x.size() - 1], coulomb_.target_scale, column, &derivative);
      const double d = gp_.basis_gradient().col(coulomb_.column).dot(derivative);
      if (!std::isfinite(d)) return false;
      gradient->conservativeResize(x.size());
      (*gradient)[x.size() - 1] = d;
    }
    return true;
  }

  int progress_every() const override { return 5; }
  void describe(double value, FitProgress& event) const override {
    if (!loo_) {
      event.log_marginal_likelihood = value;
      return;
    }
    event.log_marginal_likelihood = nan;
    event.loo_log_probability = value;
  }

  // Both measures at every start's optimum: one extra evaluation of each, against the
  // optimiser's tens to hundreds.
  FitMeasures at_optimum(const OptimizationResult& opt, double) override {
    if (!opt.ok) return {};
    FitMeasures m;
    const auto theta = at(opt.x);
    m.log_marginal_likelihood = gp_.log_marginal_likelihood(theta, false).value;
    m.loo_log_probability = nan;  // NaN (null in JSON) if only the LML can be evaluated
    if (gp_.basis_columns() == 0) {  // no closed-form LOO with a basis yet
      const LmlEvaluation loo = gp_.loo_log_probability(theta, false);
      if (loo.ok) m.loo_log_probability = loo.value;
    }
    return m;
  }

  OutputModel freeze(const Eigen::VectorXd& x, bool keep_variance, FitMeasures&) override {
    const auto theta = at(x);
    ExactPosterior posterior = gp_.posterior(theta);
    OutputModel out;
    out.kernel = gp_.kernel();
    // The predictor's parameters: the kernel's, then the noise of a new observation, which with
    // correlated noise is s_n^2 + s_c^2 + s_b^2 (correlated_noise.hpp).
    const Eigen::Index noise = gp_.kernel().parameter_count();
    out.log_parameters = theta.head(noise + 1);
    if (const auto& c = gp_.options().correlated_noise) {
      out.log_parameters[noise] =
          std::log(std::exp(theta[noise]) +
                   correlated_noise_values(*c, theta.segment(noise + 1, c->parameter_count())).new_observation_variance());
    }
    out.alpha = std::move(posterior.alpha);
    if (keep_variance) out.cholesky = std::move(posterior.cholesky);
    out.jitter = posterior.jitter;
    out.log_marginal_likelihood = posterior.log_marginal_likelihood;
    out.basis_mean = std::move(posterior.basis.mean);
    out.basis_covariance = std::move(posterior.basis.covariance);
    if (keep_variance) out.basis_solve = std::move(posterior.basis_solve);
    return out;
  }

  BasisEvidence basis_evidence(const Eigen::VectorXd& x) override { return gp_.basis_evidence(at(x)); }

  std::string failure_text() const override {
    return std::string("the ") + (loo_ ? "leave-one-out log probability" : "marginal likelihood") +
           " could not be evaluated at any start (the kernel matrix is not positive definite even with jitter)";
  }

 private:
  static ExactGpOptions options(const JitterPolicy& jitter, const BasisPrior& basis_prior,
                                std::shared_ptr<const CorrelatedNoise> correlated_noise) {
    ExactGpOptions o;
    o.jitter = jitter;
    o.basis_prior = basis_prior;
    o.correlated_noise = std::move(correlated_noise);
    o.threads = 1;  // starts run concurrently instead
    return o;
  }
  // theta from x, after setting the Coulomb column to x's v_c when it is learned.
  Eigen::Ref<const Eigen::VectorXd> at(const Eigen::VectorXd& x) {
    if (!coulomb_.learned()) return x;
    gp_.set_basis_column(coulomb_.column, coulomb_.values(x[x.size() - 1]));
    return x.head(parameter_count());
  }
  // A clone starts with fresh workspaces: ExactGp's are scratch, never part of a result.
  ExactObjective(const ExactObjective& other)
      : FitObjective(other), loo_(other.loo_), coulomb_(other.coulomb_),
        gp_(other.gp_.kernel(), other.gp_.inputs(), other.gp_.targets(), other.gp_.options(), other.gp_.basis()) {}

  bool loo_;
  CoulombColumn coulomb_;
  ExactGp gp_;
};

class SparseObjective final : public FitObjective {
 public:
  SparseObjective(const FitParameters& parameters, const Eigen::MatrixXd& z, const Eigen::VectorXd& y,
                  const SparseObjectiveSetup& setup)
      : method_(setup.method), initial_inducing_(setup.inducing), optimize_inducing_(setup.optimize_inducing),
        gp_(parameters.kernel, z, y, setup.inducing, options(setup), setup.basis) {
    names = parameters.names;
    const Eigen::Index p = parameter_count(), m = initial_inducing_.rows();
    const Eigen::Index extra = optimize_inducing_ ? initial_inducing_.size() : 0;
    lower.resize(p + extra);
    upper.resize(p + extra);
    lower.head(p) = parameters.lower;
    upper.head(p) = parameters.upper;
    // Inducing inputs may move up to half the data's range beyond it, per input.
    for (Eigen::Index k = 0; k < (optimize_inducing_ ? z.cols() : 0); ++k) {
      const double lo = setup.input_low[k], hi = setup.input_high[k];
      const double margin = 0.5 * std::max(hi - lo, 1e-3);
      lower.segment(p + k * m, m).setConstant(lo - margin);
      upper.segment(p + k * m, m).setConstant(hi + margin);
    }
  }

  // Never called: sparse starts run one after the other on this objective.
  std::unique_ptr<FitObjective> clone() const override { return std::make_unique<SparseObjective>(*this); }
  bool concurrent_starts() const override { return false; }

  Eigen::VectorXd initial_point(const Eigen::VectorXd& theta0) const override {
    if (theta0.size() == lower.size()) return theta0;
    Eigen::VectorXd x0(lower.size());
    x0.head(parameter_count()) = theta0;
    if (optimize_inducing_) {
      x0.tail(initial_inducing_.size()) = Eigen::Map<const Eigen::VectorXd>(initial_inducing_.data(), initial_inducing_.size());
    }
    return x0;
  }

  bool evaluate(const Eigen::VectorXd& x, double& value, Eigen::VectorXd* gradient) override {
    const Eigen::Index p = parameter_count();
    const Eigen::VectorXd theta = x.head(p);
    if (optimize_inducing_) gp_.set_inducing(inducing_of(x));
    const SparseEvaluation e = gp_.objective(theta, gradient != nullptr, optimize_inducing_ && gradient != nullptr);
    if (!e.ok) return false;
    value = e.value;
    if (gradient != nullptr) {
      gradient->resize(x.size());
      gradient->head(p) = e.gradient;
      if (optimize_inducing_) {
        gradient->tail(x.size() - p) = Eigen::Map<const Eigen::VectorXd>(e.inducing_gradient.data(), x.size() - p);
      }
    }
    return true;
  }

  // The sparse objective (VFE bound, FITC LML) stands in for the LML; no LOO for sparse GPs.
  FitMeasures at_optimum(const OptimizationResult& opt, double log_prior) override {
    return {opt.ok ? -opt.value - log_prior : 0.0, nan};
  }

  OutputModel freeze(const Eigen::VectorXd& x, bool keep_variance, FitMeasures& reported) override {
    const Eigen::VectorXd theta = x.head(parameter_count());
    gp_.set_inducing(inducing_of(x));
    SparsePosterior posterior = gp_.posterior(theta);
    OutputModel out;
    out.kernel = gp_.kernel();
    out.log_parameters = theta;
    out.inducing_inputs = gp_.inducing();
    out.alpha = std::move(posterior.alpha);
    if (keep_variance) {
      out.cholesky = std::move(posterior.inducing_cholesky);
      out.posterior_cholesky = std::move(posterior.posterior_cholesky);
    }
    out.jitter = posterior.jitter;
    out.log_marginal_likelihood = posterior.objective;
    out.basis_mean = std::move(posterior.basis.mean);
    out.basis_covariance = std::move(posterior.basis.covariance);
    if (keep_variance) out.basis_solve = std::move(posterior.basis_solve);
    reported = {posterior.objective, nan};
    return out;
  }

  BasisEvidence basis_evidence(const Eigen::VectorXd& theta) override {
    return gp_.basis_evidence(theta.head(parameter_count()));
  }

  std::string failure_text() const override {
    return std::string("the ") + method_name(method_) +
           " objective could not be evaluated at any start (K(U, U) is not positive definite even with jitter)";
  }

 private:
  static SparseGpOptions options(const SparseObjectiveSetup& setup) {
    SparseGpOptions o;
    o.method = setup.method;
    o.jitter = setup.jitter;
    o.threads = setup.threads;
    o.block_rows = setup.block_rows;
    o.basis_prior = setup.basis_prior;
    o.split = setup.split;
    return o;
  }
  Eigen::MatrixXd inducing_of(const Eigen::VectorXd& x) const {
    if (!optimize_inducing_) return initial_inducing_;
    return Eigen::Map<const Eigen::MatrixXd>(x.data() + parameter_count(), initial_inducing_.rows(), initial_inducing_.cols());
  }

  ModelMethod method_;
  Eigen::MatrixXd initial_inducing_;
  bool optimize_inducing_;
  SparseGp gp_;
};

}  // namespace

Eigen::VectorXd CoulombColumn::values(double log_velocity) const {
  Eigen::VectorXd h;
  coulomb_basis_column(velocity, log_velocity, target_scale, h);
  return h;
}

std::unique_ptr<FitObjective> make_exact_objective(const FitParameters& parameters, const Eigen::MatrixXd& z,
                                                   const Eigen::VectorXd& y, FitOptions::Objective objective,
                                                   const JitterPolicy& jitter, const Eigen::MatrixXd& h,
                                                   const BasisPrior& basis_prior, const CoulombColumn& coulomb) {
  return std::make_unique<ExactObjective>(parameters, z, y, objective, jitter, h, basis_prior, coulomb);
}

std::unique_ptr<FitObjective> make_sparse_objective(const FitParameters& parameters, const Eigen::MatrixXd& z,
                                                    const Eigen::VectorXd& y, const SparseObjectiveSetup& setup) {
  return std::make_unique<SparseObjective>(parameters, z, y, setup);
}

}  // namespace gpcomp::train::detail
