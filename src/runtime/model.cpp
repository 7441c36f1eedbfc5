#include "gpcomp/runtime/model.hpp"

#include <cmath>

#include "gpcomp/runtime/error.hpp"

namespace gpcomp {

double OutputModel::noise_variance() const {
  return log_parameters.size() > 0 ? std::exp(log_parameters[log_parameters.size() - 1]) : 0.0;
}

bool Model::has_variance() const {
  for (const OutputModel& o : outputs) {
    if (o.cholesky.size() == 0) return false;
  }
  return !outputs.empty();
}

namespace {

[[noreturn]] void bad(const std::string& what) { throw Error(ErrorCode::bad_model, what); }

}  // namespace

void validate_model(const Model& m) {
  const Eigen::Index n = m.training_rows();
  const Eigen::Index d = m.input_dim();
  if (n < 1 || d < 1) bad("model has no training inputs");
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
  for (const OutputModel& o : m.outputs) {
    const std::string where = "output '" + o.name + "': ";
    if (o.kernel.input_dim() != d) bad(where + "kernel input dimension differs from the model's");
    if (o.log_parameters.size() != o.kernel.parameter_count() + 1) {
      bad(where + "expected " + std::to_string(o.kernel.parameter_count() + 1) +
          " hyperparameters, found " + std::to_string(o.log_parameters.size()));
    }
    if (!o.log_parameters.allFinite()) bad(where + "hyperparameters are not finite");
    if (o.alpha.size() != n) bad(where + "alpha has the wrong length");
    if (!o.alpha.allFinite()) bad(where + "alpha is not finite");
    if (!std::isfinite(o.target_mean) || !std::isfinite(o.target_scale) || o.target_scale <= 0.0) {
      bad(where + "target standardisation is not finite and positive");
    }
    if (o.cholesky.size() != 0) {
      if (o.cholesky.rows() != n || o.cholesky.cols() != n) bad(where + "Cholesky factor has the wrong shape");
      const Eigen::MatrixXd lower = o.cholesky.triangularView<Eigen::Lower>();
      if (!lower.allFinite()) bad(where + "Cholesky factor is not finite");
      if ((o.cholesky.diagonal().array() <= 0.0).any()) bad(where + "Cholesky factor has a non-positive diagonal");
    }
    if (!std::isfinite(o.jitter) || o.jitter < 0.0) bad(where + "jitter is not finite and non-negative");
  }
}

}  // namespace gpcomp
