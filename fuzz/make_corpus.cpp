// Writes the model seeds of fuzz_model_json and fuzz_model_cbor: small models (2 inputs, 3 rows
// or inducing inputs) of each method, with and without variance, in versions 3 (JSON and CBOR),
// 2 and 1 (arrays of numbers, as they wrote), and models with explicit basis functions
// (version 4: constant and linear; version 5: rbd with a one-joint chain), and one with an error bound.
// Usage: make_corpus <seeds folder> (fuzz/seeds).
// The models are made up, not fitted: a seed needs to be valid, not meaningful.
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "gpcomp/runtime/model_io.hpp"
#include "gpcomp/runtime/sha256.hpp"

namespace {

using nlohmann::json;

gpcomp::runtime::Model small_model(gpcomp::runtime::ModelMethod method, const std::string& spec, bool variance) {
  gpcomp::runtime::Model m;
  m.method = method;
  m.input_names = {"q", "dq"};
  m.input_standardization.mean = Eigen::Vector2d(0.5, -1.0);
  m.input_standardization.scale = Eigen::Vector2d(2.0, 0.25);
  Eigen::MatrixXd z(3, 2);
  z << -1.0, 0.5, 0.0, 1.0, 1.5, -0.5;
  if (!gpcomp::runtime::is_sparse(method)) m.training_inputs = z;
  else m.training_inputs.resize(0, 2);
  gpcomp::runtime::OutputModel o;
  o.name = "tau";
  o.kernel = gpcomp::runtime::Kernel::parse(spec, 2);
  o.log_parameters = Eigen::VectorXd::LinSpaced(o.kernel.parameter_count() + 1, -0.5, 0.5);
  o.target_mean = 0.25;
  o.target_scale = 3.0;
  o.alpha = Eigen::Vector3d(0.5, -1.0, 2.0);
  o.jitter = 1e-8;
  o.log_marginal_likelihood = -4.5;
  Eigen::MatrixXd factor = Eigen::MatrixXd::Identity(3, 3);
  factor(1, 0) = 0.25;
  factor(2, 1) = -0.5;
  if (variance) o.cholesky = factor;
  if (gpcomp::runtime::is_sparse(method)) {
    o.inducing_inputs = z;
    if (variance) o.posterior_cholesky = 1.5 * factor;
  }
  m.outputs.push_back(o);
  m.basis_names.clear();
  m.provenance.tool = "make_corpus";
  m.provenance.kernel = o.kernel.spec();
  m.provenance.dataset.rows = 3;
  m.provenance.outputs.push_back({"tau", -4.5, -5.0, 0});
  return m;
}

// The same model with explicit basis functions h(z) (p columns) and a made-up beta posterior.
gpcomp::runtime::Model with_basis(gpcomp::runtime::Model m, gpcomp::runtime::BasisFamily family) {
  m.basis = family;
  const Eigen::Index p = gpcomp::runtime::basis_size(family, 2);
  m.basis_names = family == gpcomp::runtime::BasisFamily::linear ? std::vector<std::string>{"1", "q", "dq"} : std::vector<std::string>{"1"};
  for (gpcomp::runtime::OutputModel& o : m.outputs) {
    o.basis_mean = Eigen::VectorXd::LinSpaced(p, -0.5, 0.75);
    o.basis_covariance = 0.1 * Eigen::MatrixXd::Identity(p, p);
    if (o.cholesky.size() != 0) o.basis_solve = Eigen::MatrixXd::Constant(3, p, 0.125);
  }
  return m;
}

void blobs_to_numbers(json& value) {
  if (value.is_binary()) {
    const std::vector<std::uint8_t>& bytes = value.get_binary();
    std::vector<double> numbers(bytes.size() / 8);
    if (!bytes.empty()) std::memcpy(numbers.data(), bytes.data(), bytes.size());  // little-endian machines
    value = numbers;
  } else if (value.is_array() || value.is_object()) {
    for (auto& item : value) blobs_to_numbers(item);
  }
}

void write_old_version(const gpcomp::runtime::Model& model, int version, const std::string& path) {
  json document = gpcomp::runtime::model_to_json(model);
  document.erase("checksum");
  blobs_to_numbers(document);
  document["version"] = version;
  if (version == 1) document.erase("method");
  const std::vector<std::uint8_t> cbor = json::to_cbor(document);
  document["checksum"] = {{"algorithm", "sha256"}, {"value", gpcomp::runtime::sha256_hex(std::span<const std::uint8_t>(cbor))}};
  std::ofstream out(path, std::ios::binary);
  if (path.ends_with(".cbor")) {
    const std::vector<std::uint8_t> bytes = json::to_cbor(document);
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  } else {
    out << document.dump(1) << '\n';
  }
}

}  // namespace
// The same model with the rbd basis of a one-joint chain reading q from input 0 and dq and ddq
// from input 1 (valid indices, not physics): three regressor columns, a made-up posterior.
gpcomp::runtime::Model with_rigid_body_basis(gpcomp::runtime::Model m) {
  m.basis = gpcomp::runtime::BasisFamily::rbd;
  gpcomp::runtime::RigidBodyJoint joint;
  joint.name = "joint1";
  joint.translation = Eigen::Vector3d(0.0, 0.0, 0.1);
  joint.axis = Eigen::Vector3d(0.0, -1.0, 0.0);
  m.rigid_body.chain.joints = {joint};
  m.rigid_body.coulomb_velocity = Eigen::VectorXd::Constant(1, 0.02);
  m.rigid_body.q_inputs = {0};
  m.rigid_body.dq_inputs = {1};
  m.rigid_body.ddq_inputs = {1};
  m.rigid_body.columns = {1, 7, 11};
  m.rigid_body.column_scale = Eigen::Vector3d(2.0, 0.5, 1.0);
  m.basis_names = {"mcx_joint1", "Iyy_joint1", "fc_joint1"};
  for (gpcomp::runtime::OutputModel& o : m.outputs) {
    o.basis_joint = 0;
    o.basis_columns = {0, 1, 2};
    o.basis_mean = Eigen::Vector3d(0.25, -0.5, 0.75);
    o.basis_covariance = 0.1 * Eigen::MatrixXd::Identity(3, 3);
    if (o.cholesky.size() != 0) o.basis_solve = Eigen::MatrixXd::Constant(3, 3, 0.125);
  }
  return m;
}

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: make_corpus <seeds folder> (fuzz/seeds)\n");
    return 2;
  }
  const std::filesystem::path json_dir = std::filesystem::path(argv[1]) / "fuzz_model_json";
  const std::filesystem::path cbor_dir = std::filesystem::path(argv[1]) / "fuzz_model_cbor";
  std::filesystem::create_directories(json_dir);
  std::filesystem::create_directories(cbor_dir);
  using gpcomp::runtime::ModelMethod;
  const gpcomp::runtime::Model exact = small_model(ModelMethod::exact, "se_ard + linear", true);
  const gpcomp::runtime::Model mean_only = small_model(ModelMethod::exact, "matern52 * rq", false);
  const gpcomp::runtime::Model sod = small_model(ModelMethod::sod, "matern12_ard", true);
  const gpcomp::runtime::Model fitc = small_model(ModelMethod::fitc, "se + matern32_ard", true);
  const gpcomp::runtime::Model vfe = small_model(ModelMethod::vfe, "(se + linear) * matern32", false);
  gpcomp::runtime::save_model(exact, (json_dir / "exact_v3.json").string());
  gpcomp::runtime::save_model(mean_only, (json_dir / "mean_only_v3.json").string());
  gpcomp::runtime::save_model(fitc, (json_dir / "fitc_v3.json").string());
  write_old_version(vfe, 2, (json_dir / "vfe_v2.json").string());
  write_old_version(exact, 1, (json_dir / "exact_v1.json").string());
  gpcomp::runtime::save_model(exact, (cbor_dir / "exact_v3.cbor").string());
  gpcomp::runtime::save_model(sod, (cbor_dir / "sod_v3.cbor").string());
  gpcomp::runtime::save_model(fitc, (cbor_dir / "fitc_v3.cbor").string());
  gpcomp::runtime::save_model(vfe, (cbor_dir / "vfe_v3.cbor").string());
  write_old_version(sod, 2, (cbor_dir / "sod_v2.cbor").string());
  gpcomp::runtime::save_model(with_basis(exact, gpcomp::runtime::BasisFamily::linear), (json_dir / "exact_linear_basis_v4.json").string());
  gpcomp::runtime::save_model(with_basis(mean_only, gpcomp::runtime::BasisFamily::constant), (json_dir / "mean_only_constant_basis_v4.json").string());
  gpcomp::runtime::save_model(with_basis(sod, gpcomp::runtime::BasisFamily::linear), (cbor_dir / "sod_linear_basis_v4.cbor").string());
  gpcomp::runtime::save_model(with_rigid_body_basis(exact), (json_dir / "exact_rbd_basis_v5.json").string());
  gpcomp::runtime::save_model(with_rigid_body_basis(fitc), (cbor_dir / "fitc_rbd_basis_v5.cbor").string());
  gpcomp::runtime::Model bounded = exact;  // an error bound (error_bound.hpp)
  bounded.error_bound.recorded = true;
  bounded.error_bound.confidence = 0.99;
  bounded.error_bound.beta = {2.5};
  bounded.error_bound.offset = {0.01};
  bounded.error_bound.source = "held_out.csv";
  bounded.error_bound.rows = 200;
  gpcomp::runtime::save_model(bounded, (json_dir / "exact_error_bound_v3.json").string());
  gpcomp::runtime::save_model(bounded, (cbor_dir / "exact_error_bound_v3.cbor").string());
  return 0;
}
