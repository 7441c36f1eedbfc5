#include "gpcomp/runtime/model.hpp"

#include <cmath>

#include "gpcomp/runtime/error.hpp"

namespace gpcomp::runtime {

double OutputModel::noise_variance() const {
  return log_parameters.size() > 0 ? std::exp(log_parameters[log_parameters.size() - 1]) : 0.0;
}

double OutputModel::observation_noise_variance() const { return target_scale * target_scale * noise_variance(); }

bool Model::has_variance() const {
  for (const OutputModel& o : outputs) {
    if (o.cholesky.size() == 0) return false;
    if (sparse() && o.posterior_cholesky.size() == 0) return false;
  }
  return !outputs.empty();
}

Eigen::Index Model::basis_rows(std::size_t output) const {
  const OutputModel& o = outputs[output];
  return sparse() ? o.inducing_inputs.rows() : training_inputs.rows();
}

Eigen::Index Model::basis_size(std::size_t output) const {
  if (basis == BasisFamily::rbd) return static_cast<Eigen::Index>(outputs[output].basis_columns.size());
  return gpcomp::runtime::basis_size(basis, input_dim());
}

const char* method_name(ModelMethod method) {
  switch (method) {
    case ModelMethod::exact: return "exact";
    case ModelMethod::sod: return "sod";
    case ModelMethod::fitc: return "fitc";
    case ModelMethod::vfe: return "vfe";
  }
  return "exact";
}

std::optional<ModelMethod> model_method_from_name(std::string_view name) {
  for (ModelMethod m : {ModelMethod::exact, ModelMethod::sod, ModelMethod::fitc, ModelMethod::vfe}) {
    if (name == method_name(m)) return m;
  }
  return std::nullopt;
}

namespace {

[[noreturn]] void bad(const std::string& what) { throw Error(ErrorCode::bad_model, what); }

void check_factor(const Eigen::MatrixXd& factor, Eigen::Index n, const std::string& what) {
  if (factor.rows() != n || factor.cols() != n) bad(what + " has the wrong shape");
  for (Eigen::Index j = 0; j < n; ++j) {  // the lower triangle, column by column, without a copy
    if (!factor.col(j).tail(n - j).allFinite()) bad(what + " is not finite");
  }
  if ((factor.diagonal().array() <= 0.0).any()) bad(what + " has a non-positive diagonal");
}

// The rbd basis: a chain, input indices in range, columns within the regressor, positive scales.
void validate_rigid_body_basis(const Model& m) {
  const RigidBodyBasis& b = m.rigid_body;
  const auto n = b.chain.joints.size();
  if (const std::string problem = rigid_body_chain_problem(b.chain); !problem.empty()) bad("rbd basis: " + problem);
  if (b.coulomb_velocity.size() != static_cast<Eigen::Index>(n)) bad("the rbd basis needs one coulomb_velocity per joint");
  if (!b.coulomb_velocity.allFinite() || !(b.coulomb_velocity.array() > 0.0).all()) {
    bad("the rbd basis' coulomb_velocity is not finite and positive");
  }
  const auto in_range = [&](const std::vector<Eigen::Index>& inputs, const char* what) {
    if (inputs.size() != n) bad(std::string("the rbd basis needs one ") + what + " input per joint");
    for (Eigen::Index i : inputs) {
      if (i < 0 || i >= m.input_dim()) bad(std::string("the rbd basis' ") + what + " input index is out of range");
    }
  };
  in_range(b.q_inputs, "q");
  in_range(b.dq_inputs, "dq");
  in_range(b.ddq_inputs, "ddq");
  if (b.columns.size() != m.basis_names.size()) bad("the rbd basis has " + std::to_string(b.columns.size()) + " columns and " + std::to_string(m.basis_names.size()) + " names");
  if (b.column_scale.size() != static_cast<Eigen::Index>(b.columns.size())) bad("the rbd basis needs one column scale per column");
  if (!b.column_scale.allFinite() || (b.column_scale.array() <= 0.0).any()) bad("the rbd basis' column scales are not finite and positive");
  const Eigen::Index total = rigid_body_regressor_columns(b.chain);
  for (Eigen::Index c : b.columns) {
    if (c < 0 || c >= total) bad("an rbd basis column is not a column of the chain's regressor");
  }
}

}  // namespace

void validate_model(const Model& m) {
  const bool sparse = m.sparse();
  const Eigen::Index d = m.input_dim();
  if (d < 1) bad("model has no inputs");
  if (!sparse && m.training_rows() < 1) bad("model has no training inputs");
  if (sparse && m.training_rows() != 0) bad("a sparse model stores inducing inputs, not training inputs");
  if (static_cast<Eigen::Index>(m.input_names.size()) != d) {
    bad("model has " + std::to_string(m.input_names.size()) + " input names for " +
        std::to_string(d) + " inputs");
  }
  if (m.input_standardization.mean.size() != d || m.input_standardization.scale.size() != d) {
    bad("input standardisation does not match the input dimension");
  }
  if (!m.input_standardization.mean.allFinite() || !m.input_standardization.scale.allFinite() ||
      (m.input_standardization.scale.array() <= 0.0).any()) {
    bad("input standardisation is not finite and positive");
  }
  if (!m.training_inputs.allFinite()) bad("training inputs are not finite");
  if (m.outputs.empty()) bad("model has no outputs");
  if (m.training_region.recorded) {
    if (!std::isfinite(m.training_region.max_distance) || m.training_region.max_distance < 0.0) {
      bad("training region max_distance is not finite and non-negative");
    }
  }
  if (m.error_bound.recorded) {
    const ErrorBound& b = m.error_bound;
    if (!(b.confidence > 0.0 && b.confidence < 1.0)) bad("error bound confidence is not in (0, 1)");
    if (b.beta.size() != m.outputs.size() || b.offset.size() != m.outputs.size()) {
      bad("error bound has " + std::to_string(b.beta.size()) + " beta and " + std::to_string(b.offset.size()) +
          " offset values for " + std::to_string(m.outputs.size()) + " outputs");
    }
    for (std::size_t o = 0; o < b.beta.size(); ++o) {
      if (!(b.beta[o] >= 0.0) || !std::isfinite(b.beta[o]) || !(b.offset[o] >= 0.0) || !std::isfinite(b.offset[o])) {
        bad("error bound beta and offset must be finite and non-negative");
      }
    }
    if (!(b.grid_spacing >= 0.0) || !std::isfinite(b.grid_spacing)) bad("error bound grid spacing is not finite and non-negative");
    if (b.rows < 0) bad("error bound rows is negative");
    if (!m.has_variance()) bad("an error bound scales the predictive standard deviation; this model stores no variances");
    const bool boxed = b.domain_lower.size() != 0 || b.domain_upper.size() != 0;
    if (boxed && (b.domain_lower.size() != d || b.domain_upper.size() != d || !b.domain_lower.allFinite() ||
                  !b.domain_upper.allFinite() || (b.domain_lower.array() > b.domain_upper.array()).any())) {
      bad("error bound domain must be a finite box lower <= upper with one entry per input");
    }
  }
  const bool rbd = m.basis == BasisFamily::rbd;
  if (rbd) {
    validate_rigid_body_basis(m);
  } else if (static_cast<Eigen::Index>(m.basis_names.size()) != basis_size(m.basis, d)) {
    bad("model has " + std::to_string(m.basis_names.size()) + " basis column names for the " +
        std::to_string(basis_size(m.basis, d)) + " columns of basis '" + basis_family_name(m.basis) + "'");
  }
  for (std::size_t index = 0; index < m.outputs.size(); ++index) {
    const OutputModel& o = m.outputs[index];
    const Eigen::Index p = m.basis_size(index);
    const std::string where = "output '" + o.name + "': ";
    if (o.kernel.input_dim() != d) bad(where + "kernel input dimension differs from the model's");
    if (o.log_parameters.size() != o.kernel.parameter_count() + 1) {
      bad(where + "expected " + std::to_string(o.kernel.parameter_count() + 1) +
          " hyperparameters, found " + std::to_string(o.log_parameters.size()));
    }
    if (!o.log_parameters.allFinite()) bad(where + "hyperparameters are not finite");
    if ((o.inducing_inputs.rows() > 0) != sparse) {
      bad(where + (sparse ? "a " + std::string(method_name(m.method)) + " model needs inducing inputs for every output"
                          : std::string("inducing inputs belong to fitc and vfe models only")));
    }
    if (sparse) {
      if (o.inducing_inputs.cols() != d) bad(where + "inducing inputs have the wrong number of columns");
      if (!o.inducing_inputs.allFinite()) bad(where + "inducing inputs are not finite");
    }
    const Eigen::Index n = sparse ? o.inducing_inputs.rows() : m.training_rows();
    if (o.alpha.size() != n) bad(where + "alpha has the wrong length");
    if (!o.alpha.allFinite()) bad(where + "alpha is not finite");
    if (!std::isfinite(o.target_mean) || !std::isfinite(o.target_scale) || o.target_scale <= 0.0) {
      bad(where + "target standardisation is not finite and positive");
    }
    if (o.cholesky.size() != 0) check_factor(o.cholesky, n, where + "Cholesky factor");
    if (!sparse && o.posterior_cholesky.size() != 0) bad(where + "posterior_cholesky belongs to sparse models only");
    if (sparse && (o.cholesky.size() == 0) != (o.posterior_cholesky.size() == 0)) {
      bad(where + "a sparse model needs both Cholesky factors or neither");
    }
    if (o.posterior_cholesky.size() != 0) check_factor(o.posterior_cholesky, n, where + "posterior Cholesky factor");
    if (!std::isfinite(o.jitter) || o.jitter < 0.0) bad(where + "jitter is not finite and non-negative");
    if (o.basis_mean.size() != p) bad(where + "basis_mean has " + std::to_string(o.basis_mean.size()) + " entries, the basis " + std::to_string(p));
    if (!o.basis_mean.allFinite()) bad(where + "basis_mean is not finite");
    if (p > 0 && (o.basis_covariance.rows() != p || o.basis_covariance.cols() != p)) bad(where + "basis_covariance is not p x p");
    if (p == 0 && o.basis_covariance.size() != 0) bad(where + "basis_covariance without a basis");
    const bool with_solve = o.cholesky.size() != 0 && p > 0;
    if (with_solve != (o.basis_solve.size() != 0)) bad(where + "basis_solve goes with the Cholesky factor of a model with a basis");
    if (with_solve && (o.basis_solve.rows() != n || o.basis_solve.cols() != p)) bad(where + "basis_solve is not N x p");
    if (!o.basis_covariance.allFinite() || !o.basis_solve.allFinite()) bad(where + "basis posterior is not finite");
    if (rbd) {
      for (Eigen::Index c : o.basis_columns) {  // h divides by these: keep 1 / (s_k target_scale) finite
        if (c >= 0 && c < m.rigid_body.column_scale.size() &&
            !std::isnormal(m.rigid_body.column_scale[c] * o.target_scale)) {
          bad(where + "a basis column's scale times the target scale is not a normal number");
        }
      }
      const auto joints = static_cast<Eigen::Index>(m.rigid_body.chain.joints.size());
      if (o.basis_joint < 0 || o.basis_joint >= joints) bad(where + "basis_joint is not one of the chain's joints");
      for (std::size_t k = 0; k < o.basis_columns.size(); ++k) {
        const Eigen::Index c = o.basis_columns[k];
        if (c < 0 || c >= static_cast<Eigen::Index>(m.basis_names.size()) || (k > 0 && c <= o.basis_columns[k - 1])) {
          bad(where + "basis_columns must be increasing indices into the model's basis columns");
        }
      }
    } else if (!o.basis_columns.empty()) {
      bad(where + "basis_columns belong to rbd models only");
    }
  }
}

}  // namespace gpcomp::runtime
