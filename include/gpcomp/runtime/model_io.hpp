// The frozen model file: a Model (model.hpp) as JSON, or as CBOR when the path ends in ".cbor".
//
// Schema, versions 3 to 5 (one JSON object; CBOR holds the same object):
//   format "gpcomp-model", version 3 (4 with a basis, 5 with the rbd basis), method "exact" | "sod" | "fitc" | "vfe"
//   inputs [names]; input_standardization {mean: [d], scale: [d]}
//   training_inputs {rows: N, cols: d, data: <f64>[N*d, row-major, standardised]}   (N = 0 if sparse)
//   versions 4 and 5: basis "constant" | "linear" | "rbd", basis_columns [p names]
//     rbd only: rigid_body {joints [{name, type "revolute" | "prismatic", rotation [9, row-major],
//               translation [3], axis [3]}], gravity [3], coulomb_velocity [n] (one
//               number for every joint in older files), q_inputs [n],
//               dq_inputs [n], ddq_inputs [n] (input indices), columns [P] (regressor columns),
//               column_scale [P]}   (RigidBodyBasis, explicit_basis.hpp)
//   training_region? {definition: "nearest_input", max_distance}   (TrainingRegion, model.hpp)
//   outputs [{name, kernel (spec), parameter_names [p+1], log_parameters [p+1] (noise last),
//             hyperparameters {name: natural value} (for reading only; log_parameters rule),
//             target_mean, target_scale, alpha <f64>[N or M], jitter, log_marginal_likelihood,
//             cholesky: null | {n, packed_lower: <f64>[n(n+1)/2, row by row: L00, L10 L11, ...]},
//             sparse models only: inducing_inputs {rows: M, cols: d, data: <f64>[M*d]},
//                                 posterior_cholesky: null | {n: M, packed_lower}},
//             versions 4 and 5: basis {mean [p], covariance {rows: p, cols: p, data},
//                                    solve: null | {rows: N (sparse: M), cols: p, data},
//                                    rbd only: joint (0 .. n-1), columns [p] (into basis_columns)}]
//   (log_marginal_likelihood of a sparse output is its objective: the VFE bound or FITC LML.)
//   provenance {tool, command_line?, fitted_at, kernel, objective, optimizer, restarts, seed, method,
//               dataset {source, rows, sha256?, inputs?, outputs?}, outputs [{name,
//               log_marginal_likelihood, loo_log_probability, best_start, selection? {candidates
//               [{name, kernel, nlpd}], chosen}, correlated_noise? {variance, time_scale},
//               run_offset? {variance}}], inducing? {count, initialisation, optimized},
//               subset? {rows, selection}, thinning? {spacing, rows}, selection? {blocks, guard},
//               cross_validation? {folds, scheme, cv_msll, cv_smse}}: Provenance (model.hpp). Reading takes the members it
//               knows and skips others (older files wrote it free-form).
//   checksum {algorithm: "sha256", value: hex}
// Arrays marked <f64> are little-endian IEEE doubles: a CBOR byte string, and in JSON text an
// object {"f64le_base64": "<RFC 4648 base64>"} (8 bytes a double, 10.7 characters in base64,
// against about 20 as decimal text). Versions 1 and 2 wrote them as arrays of numbers; both
// forms are read.
// The checksum is the SHA-256 of the CBOR encoding of the whole object without its "checksum"
// member (nlohmann-json orders keys, so the encoding is canonical). Doubles are written so that
// they read back bit for bit: a loaded model predicts exactly what the saved one did.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>

#include <nlohmann/json.hpp>

#include "gpcomp/runtime/model.hpp"

namespace gpcomp::runtime {

inline constexpr const char* model_format_name = "gpcomp-model";
// Version 3 stores the large arrays as binary; versions 1 (exact models, no "method") and 2
// (arrays of numbers) still load. Version 4 adds explicit basis functions ("basis" and each
// output's "basis" posterior); version 5 gives the rbd basis one Coulomb velocity per joint and
// its torque offset columns. Each model is written with the oldest version that holds it, so
// that older builds read it: 3 without a basis, 4 with the constant or linear one, 5 with rbd,
// which builds before it refuse instead of misreading.
inline constexpr int model_format_version = 5;
inline constexpr int model_format_version_with_basis = 4;
inline constexpr int model_format_version_without_basis = 3;

// How a model file is read. The defaults are what every real loader wants.
struct ModelLoadOptions {
  // For fuzzing and tests only: false skips the comparison of checksum.value with the payload
  // (and lets the checksum member be absent), so that edited files reach the checks behind it.
  // Everything else is still checked: such a file is refused only where it is inconsistent.
  bool verify_checksum = true;
};

// The encodings of a model file: JSON text, or CBOR.
enum class ModelEncoding { json, cbor };

nlohmann::json model_to_json(const Model& model);
// The model file's `error_bound` member (model.error_bound); gp-eval reports bounds in this form.
nlohmann::json error_bound_to_json(const ErrorBound& bound);
// Validates format, version, checksum, shapes and finiteness; throws gpcomp::Error(bad_model)
// with `source` (a path, say) at the front of the message, naming the member at fault.
Model model_from_json(const nlohmann::json& document, const std::string& source = "model",
                      const ModelLoadOptions& options = {});
// A model file's bytes, parsed and checked as load_model does once it has read the file.
// Throws gpcomp::Error(bad_model).
Model model_from_bytes(std::span<const std::uint8_t> bytes, ModelEncoding encoding,
                       const std::string& source = "model", const ModelLoadOptions& options = {});

// A model file's bytes, as save_model writes them (JSON text, or CBOR); model_from_bytes reads
// them back.
std::string model_to_bytes(const Model& model, ModelEncoding encoding);

// Writes atomically: a temporary file beside `path` is written, flushed and renamed over it, so
// a failure never leaves a partial file and never clobbers an existing one. Throws Error(io).
void save_model(const Model& model, const std::string& path);
// Reads a model file (JSON, or CBOR for ".cbor"); throws gpcomp::Error (file_not_found, bad_model).
std::shared_ptr<const Model> load_model(const std::string& path, const ModelLoadOptions& options = {});

}  // namespace gpcomp::runtime

#ifndef GPCOMP_NO_DEPRECATED_NAMES
// The names before the move to gpcomp::runtime, kept so that consumers do not break.
namespace gpcomp {
using runtime::model_format_name;
using runtime::model_format_version;
using runtime::model_format_version_with_basis;
using runtime::model_format_version_without_basis;
using runtime::ModelLoadOptions;
using runtime::ModelEncoding;
using runtime::model_to_json;
using runtime::error_bound_to_json;
using runtime::model_from_json;
using runtime::model_from_bytes;
using runtime::model_to_bytes;
using runtime::save_model;
using runtime::load_model;
}  // namespace gpcomp
#endif
