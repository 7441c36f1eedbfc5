// A frozen GP model: everything prediction needs, and nothing of the training machinery.
//
// One independent GP per output, all sharing the training inputs and their standardisation:
//   z      = (x - input_mean) / input_scale                      (elementwise)
//   mean   = target_mean + target_scale * k(z, Z)^T alpha          alpha = Ky^-1 y_standardised
//   var    = target_scale^2 * (k(z, z) - v^T v),  v = L^-1 k(z, Z) L L^T = Ky = K + (noise + jitter) I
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
  Eigen::VectorXd alpha;           // Ky^-1 y_standardised, one entry per training row
  Eigen::MatrixXd cholesky;        // lower factor of Ky (N x N); empty when variances are off
  double jitter = 0.0;             // added to the diagonal on top of the noise variance
  double log_marginal_likelihood = 0.0;

  double noise_variance() const;   // standardised units
};

struct Model {
  std::vector<std::string> input_names;
  Standardization input_standardization;
  Eigen::MatrixXd training_inputs;  // standardised, N x d, row i = training row i
  std::vector<OutputModel> outputs;
  nlohmann::json provenance = nlohmann::json::object();  // where the model came from

  Eigen::Index input_dim() const { return training_inputs.cols(); }
  Eigen::Index output_dim() const { return static_cast<Eigen::Index>(outputs.size()); }
  Eigen::Index training_rows() const { return training_inputs.rows(); }
  bool has_variance() const;  // every output carries its Cholesky factor
};

// Checks shapes, finiteness and the kernels against the input dimension; throws
// gpcomp::Error(bad_model) naming the first problem.
void validate_model(const Model& model);

}  // namespace gpcomp
