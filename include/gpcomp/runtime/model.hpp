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
// With explicit basis functions h (explicit_basis.hpp; every method), beta integrated
// out (R&W eq. 2.41 - 2.42), each output adds (p = basis_size(model, output) columns)
//   mean  += target_scale * h(z)^T basis_mean
//   var   += target_scale^2 * r^T basis_covariance r,   r = h(z) - basis_solve^T k(z, Z)
// where alpha = Ky^-1 (y - H basis_mean) and basis_solve = Ky^-1 H (N x p); for fitc and vfe, k
// runs over U, and alpha and basis_solve are those of sparse_gp.hpp (M rows).
// A Model is plain data; once built or loaded it is not modified, so threads may share one
// (through std::shared_ptr<const Model>). Predictor (predictor.hpp) holds the scratch memory.
// Provenance is plain data too: fit_gp fills it, the tools add what only they know (the file's
// hash, their name, the command line), and the model file (model_io.hpp) reads and writes it.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "gpcomp/runtime/error_bound.hpp"
#include "gpcomp/runtime/explicit_basis.hpp"
#include "gpcomp/runtime/kernel.hpp"

namespace gpcomp::runtime {

// How a model was fitted. sod is an exact GP on a subset of the rows; fitc and vfe are sparse.
enum class ModelMethod { exact, sod, fitc, vfe };

// "exact", "sod", "fitc", "vfe"; from_name gives nullopt for any other name.
const char* method_name(ModelMethod method);
std::optional<ModelMethod> model_method_from_name(std::string_view name);
// fitc and vfe: inducing inputs per output, no training inputs. The one definition of "sparse".
constexpr bool is_sparse(ModelMethod method) { return method == ModelMethod::fitc || method == ModelMethod::vfe; }

// Where a model came from. Empty strings and zero counts are "not recorded" (older files, or
// models built in code); NaN measures are "not defined" (no LOO for sparse GPs).
struct OutputProvenance {
  std::string name;
  double log_marginal_likelihood = 0.0;  // standardised data, at the best start (sparse: its objective)
  double loo_log_probability = 0.0;
  int best_start = 0;
  // A selection by held-out time blocks (train/model_selection.hpp): every candidate's score and
  // which one this output is. Empty: no selection.
  struct Candidate {
    std::string name;    // "basis alone", "basis + kernel", ...
    std::string kernel;  // canonical spec
    double nlpd = 0.0;   // mean held-out NLPD over the blocks
  };
  std::vector<Candidate> candidates;
  std::string chosen;  // the chosen candidate's name
  // Noise correlated in time, in the training covariance only (train/correlated_noise.hpp): its
  // variance s_c^2 (standardised units; part of the stored noise variance) and time scale l_c [s].
  // 0: white noise.
  double correlated_noise_variance = 0.0;
  double correlated_noise_time_scale = 0.0;
  // A per-run offset, in the training covariance only: its variance s_b^2 (standardised units;
  // part of the stored noise variance). 0: none.
  double run_offset_variance = 0.0;
  // Whether the training covariance held noise correlated between rows (either term above),
  // which the stored factor keeps and a window of new rows cannot extend.
  bool correlated_noise() const { return correlated_noise_time_scale > 0.0 || run_offset_variance > 0.0; }
};

struct Provenance {
  std::string tool;          // "gpcomp 0.1.0" from fit_gp; a tool puts its own name there
  std::string command_line;  // the tool's, when a tool wrote the model
  std::string fitted_at;     // UTC, ISO 8601
  std::string kernel;        // canonical spec
  std::string objective;     // lml | loo
  std::string optimizer;
  int restarts = 0;
  std::uint64_t seed = 0;
  struct Data {
    std::string source;  // CSV path, or "" when built in memory
    std::string sha256;  // of the file, when a tool read one
    Eigen::Index rows = 0;  // all rows (sod: before the subset was drawn)
    std::vector<std::string> inputs, outputs;
  } dataset;
  struct Inducing {  // fitc / vfe
    Eigen::Index count = 0;  // 0: none
    std::string initialisation;  // kmeans++ | random
    bool optimized = false;
  } inducing;
  struct Subset {  // sod
    Eigen::Index rows = 0;  // 0: none
    std::string selection;  // random | greedy
  } subset;
  struct Thinning {  // rows kept at least `spacing` apart in time (train/thinning.hpp)
    double spacing = 0.0;   // seconds; 0: every row kept
    Eigen::Index rows = 0;  // rows kept (dataset.rows: before)
  } thinning;
  struct Selection {  // the held-out blocks of a selection (train/model_selection.hpp)
    int blocks = 0;      // 0: none
    double guard = 0.0;  // seconds
  } selection;
  struct CrossValidation {  // gp-cv --export-best
    int folds = 0;  // 0: none
    std::string scheme;
    double cv_msll = 0.0, cv_smse = 0.0;
  } cross_validation;
  std::vector<OutputProvenance> outputs;
};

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
  // Explicit basis (Model::basis other than none): beta's posterior, standardised units.
  Eigen::VectorXd basis_mean;        // p
  Eigen::MatrixXd basis_covariance;  // p x p
  Eigen::MatrixXd basis_solve;       // Ky^-1 H, N x p, present with `cholesky`
  // rbd only: the joint whose torque this output models (0 .. n-1), and its basis columns as
  // indices into Model::basis_names (p of them, increasing).
  Eigen::Index basis_joint = 0;
  std::vector<Eigen::Index> basis_columns;

  double noise_variance() const;   // standardised units
  // target_scale^2 noise_variance(): the noise of a new observation in user units.
  double observation_noise_variance() const;
};

// Where the inputs were trained (for reports; prediction does not use it): the Euclidean
// distance of the standardised inputs z to the nearest input the model stores (its training
// rows; for fitc and vfe, every output's inducing inputs). A point is outside when that distance
// exceeds max_distance, the 95th percentile of the training rows' such distances at fit time
// (for exact and sod, to their nearest other row; train/training_region.hpp). recorded = false:
// not stored (older files).
struct TrainingRegion {
  bool recorded = false;
  double max_distance = 0.0;
};

struct Model {
  ModelMethod method = ModelMethod::exact;
  std::vector<std::string> input_names;
  Standardization input_standardization;
  Eigen::MatrixXd training_inputs;  // standardised, N x d, row i = training row i (0 x d when sparse)
  BasisFamily basis = BasisFamily::none;  // explicit basis of every output
  // Column names: constant and linear, the p columns in explicit_basis.hpp's order; rbd, every
  // column any output uses (RigidBodyBasis::columns, named as the regressor names them).
  std::vector<std::string> basis_names;
  RigidBodyBasis rigid_body;  // rbd only
  TrainingRegion training_region;
  ErrorBound error_bound;  // optional: recorded = false when none was computed
  std::vector<OutputModel> outputs;
  Provenance provenance;

  Eigen::Index input_dim() const { return training_inputs.cols(); }
  Eigen::Index output_dim() const { return static_cast<Eigen::Index>(outputs.size()); }
  Eigen::Index training_rows() const { return training_inputs.rows(); }
  bool has_variance() const;  // every output carries its Cholesky factor(s)
  bool sparse() const { return is_sparse(method); }
  // Rows k(z, .) runs over for one output: N for exact models, M for sparse ones.
  Eigen::Index basis_rows(std::size_t output) const;
  // p, the explicit basis columns of one output (0 without a basis).
  Eigen::Index basis_size(std::size_t output) const;
};

// Checks shapes, finiteness and the kernels against the input dimension; throws
// gpcomp::Error(bad_model) naming the first problem.
void validate_model(const Model& model);

}  // namespace gpcomp::runtime

#ifndef GPCOMP_NO_DEPRECATED_NAMES
// The names before the move to gpcomp::runtime, kept so that consumers do not break.
namespace gpcomp {
using runtime::ModelMethod;
using runtime::method_name;
using runtime::model_method_from_name;
using runtime::is_sparse;
using runtime::OutputProvenance;
using runtime::Provenance;
using runtime::Standardization;
using runtime::OutputModel;
using runtime::TrainingRegion;
using runtime::Model;
using runtime::validate_model;
}  // namespace gpcomp
#endif
