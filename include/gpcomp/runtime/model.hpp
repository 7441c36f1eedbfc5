// A frozen GP model: everything prediction needs, and nothing of the training machinery.
//
// One independent GP per output, all sharing the input standardisation
//   z      = (x - input_mean) / input_scale                      (elementwise)
// Exact models (method "exact", or "sod": an exact GP on a subset of the data) share the
// training inputs Z (N x d):
//   mean   = target_mean + target_scale * k(z, Z)^T alpha          alpha = Ky^-1 y_standardised
//   var    = target_scale^2 * (k(z, z) - v^T v),  v = L^-1 k(z, Z), L L^T = Ky = K + (noise + jitter) I
// Sparse models (method "fitc" or "vfe", see sparse_gp.hpp) give every output its own inducing
// inputs U (M x d) instead, and store no training inputs:
//   mean   = target_mean + target_scale * k(z, U)^T alpha          alpha: M entries
//   var    = target_scale^2 * (k(z, z) - |v|^2 + |Lb^-1 v|^2),   v = Lu^-1 k(z, U)
// with Lu Lu^T = K(U, U) + jitter I (`cholesky`) and Lb Lb^T = I + Lu^-1 Kuf G^-1 Kfu Lu^-T
// (`posterior_cholesky`, well conditioned: eigenvalues >= 1): mean O(M d), variance O(M^2),
// whatever the number of training rows.
// A Model is plain data; once built or loaded it is not modified, so threads may share one
// (through std::shared_ptr<const Model>). Predictor (predictor.hpp) holds the scratch memory.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "gpcomp/runtime/kernel.hpp"

namespace gpcomp {

// z = (x - mean) / scale, per input.
struct Standardization {
  Eigen::VectorXd mean;
  Eigen::VectorXd scale;
};

struct OutputModel {
  std::string name;
  Kernel kernel;
  Eigen::VectorXd log_parameters;  // the kernel's, then log noise_variance (standardised units)
  double target_mean = 0.0;        // y = target_mean + target_scale * f
  double target_scale = 1.0;
  Eigen::VectorXd alpha;           // Ky^-1 y_standardised, one entry per training row (sparse: per inducing input)
  Eigen::MatrixXd cholesky;        // lower factor of Ky (N x N; sparse: Lu, M x M); empty when variances are off
  Eigen::MatrixXd inducing_inputs;     // sparse only: U, standardised, M x d; empty for exact models
  Eigen::MatrixXd posterior_cholesky;  // sparse only: Lb (M x M), present with `cholesky`
  double jitter = 0.0;             // added to the diagonal on top of the noise variance
  double log_marginal_likelihood = 0.0;

  double noise_variance() const;   // standardised units
  bool sparse() const { return inducing_inputs.rows() > 0; }
};

struct Model {
  std::string method = "exact";  // exact | sod | fitc | vfe
  std::vector<std::string> input_names;
  Standardization input_standardization;
  Eigen::MatrixXd training_inputs;  // standardised, N x d, row i = training row i (0 x d when sparse)
  std::vector<OutputModel> outputs;
  nlohmann::json provenance = nlohmann::json::object();  // where the model came from

  Eigen::Index input_dim() const { return training_inputs.cols(); }
  Eigen::Index output_dim() const { return static_cast<Eigen::Index>(outputs.size()); }
  Eigen::Index training_rows() const { return training_inputs.rows(); }
  bool has_variance() const;  // every output carries its Cholesky factor(s)
  bool sparse() const { return method == "fitc" || method == "vfe"; }
  // Rows k(z, .) runs over for one output: N for exact models, M for sparse ones.
  Eigen::Index basis_rows(std::size_t output) const;
};

// The method names a model file may carry.
bool is_model_method(const std::string& method);

// Checks shapes, finiteness and the kernels against the input dimension; throws
// gpcomp::Error(bad_model) naming the first problem.
void validate_model(const Model& model);

}  // namespace gpcomp
