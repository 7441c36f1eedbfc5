#include "gpcomp/runtime/model_io.hpp"

#include <cmath>
#include <fstream>
#include <iterator>
#include <vector>

#include "gpcomp/runtime/atomic_file.hpp"
#include "gpcomp/runtime/error.hpp"
#include "gpcomp/runtime/sha256.hpp"

namespace gpcomp {
namespace {

using nlohmann::json;

bool ends_with_cbor(const std::string& path) {
  return path.size() >= 5 && path.compare(path.size() - 5, 5, ".cbor") == 0;
}

std::string payload_checksum(const json& document_without_checksum) {
  const std::vector<std::uint8_t> bytes = json::to_cbor(document_without_checksum);
  return sha256_hex(std::span<const std::uint8_t>(bytes.data(), bytes.size()));
}

json vector_to_json(const Eigen::VectorXd& v) { return json(std::vector<double>(v.data(), v.data() + v.size())); }

// Reading: every accessor names the member it wanted, so a bad file says what is wrong where.
class Reader {
 public:
  explicit Reader(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void fail(const std::string& what) const { throw Error(ErrorCode::bad_model, source_ + ": " + what); }

  const json& member(const json& object, const char* key, const std::string& where) const {
    if (!object.is_object()) fail(where + " is not an object");
    const auto it = object.find(key);
    if (it == object.end()) fail(where + " has no '" + key + "'");
    return *it;
  }
  double number(const json& value, const std::string& what) const {
    if (!value.is_number()) fail(what + " is not a number");
    const double x = value.get<double>();
    if (!std::isfinite(x)) fail(what + " is not finite");
    return x;
  }
  std::string string(const json& value, const std::string& what) const {
    if (!value.is_string()) fail(what + " is not a string");
    return value.get<std::string>();
  }
  Eigen::VectorXd numbers(const json& value, const std::string& what, std::size_t expected) const {
    if (!value.is_array()) fail(what + " is not an array");
    if (value.size() != expected) {
      fail(what + " has " + std::to_string(value.size()) + " entries, expected " + std::to_string(expected));
    }
    Eigen::VectorXd v(static_cast<Eigen::Index>(expected));
    for (std::size_t i = 0; i < expected; ++i) {
      v[static_cast<Eigen::Index>(i)] = number(value[i], what + "[" + std::to_string(i) + "]");
    }
    return v;
  }
  std::vector<std::string> strings(const json& value, const std::string& what) const {
    if (!value.is_array()) fail(what + " is not an array");
    std::vector<std::string> out;
    for (std::size_t i = 0; i < value.size(); ++i) out.push_back(string(value[i], what + "[" + std::to_string(i) + "]"));
    return out;
  }
  std::size_t count(const json& value, const std::string& what) const {
    if (!value.is_number_unsigned() && !(value.is_number_integer() && value.get<long long>() >= 0)) {
      fail(what + " is not a non-negative integer");
    }
    return value.get<std::size_t>();
  }

 private:
  std::string source_;
};

}  // namespace

json model_to_json(const Model& model) {
  validate_model(model);
  const Eigen::Index n = model.training_rows(), d = model.input_dim();
  json document;
  document["format"] = model_format_name;
  document["version"] = model_format_version;
  document["inputs"] = model.input_names;
  document["input_standardization"] = {{"mean", vector_to_json(model.input_standardization.mean)},
                                       {"scale", vector_to_json(model.input_standardization.scale)}};
  std::vector<double> inputs;
  inputs.reserve(static_cast<std::size_t>(n * d));
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index k = 0; k < d; ++k) inputs.push_back(model.training_inputs(i, k));
  }
  document["training_inputs"] = {{"rows", n}, {"cols", d}, {"data", std::move(inputs)}};
  json outputs = json::array();
  for (const OutputModel& o : model.outputs) {
    json out;
    out["name"] = o.name;
    out["kernel"] = o.kernel.spec();
    const std::vector<std::string> names = gp_parameter_names(o.kernel);
    out["parameter_names"] = names;
    out["log_parameters"] = vector_to_json(o.log_parameters);
    json natural = json::object();
    for (std::size_t p = 0; p < names.size(); ++p) natural[names[p]] = std::exp(o.log_parameters[static_cast<Eigen::Index>(p)]);
    out["hyperparameters"] = std::move(natural);
    out["target_mean"] = o.target_mean;
    out["target_scale"] = o.target_scale;
    out["alpha"] = vector_to_json(o.alpha);
    out["jitter"] = o.jitter;
    out["log_marginal_likelihood"] = o.log_marginal_likelihood;
    if (o.cholesky.size() == 0) {
      out["cholesky"] = nullptr;
    } else {
      std::vector<double> packed;
      packed.reserve(static_cast<std::size_t>(n * (n + 1) / 2));
      for (Eigen::Index i = 0; i < n; ++i) {
        for (Eigen::Index j = 0; j <= i; ++j) packed.push_back(o.cholesky(i, j));
      }
      out["cholesky"] = {{"n", n}, {"packed_lower", std::move(packed)}};
    }
    outputs.push_back(std::move(out));
  }
  document["outputs"] = std::move(outputs);
  document["provenance"] = model.provenance;
  document["checksum"] = {{"algorithm", "sha256"}, {"value", payload_checksum(document)}};
  return document;
}

Model model_from_json(const json& document, const std::string& source) {
  const Reader r(source);
  if (!document.is_object()) r.fail("not a gpcomp model (top level is not an object)");
  const auto format = document.find("format");
  if (format == document.end() || !format->is_string() || format->get<std::string>() != model_format_name) {
    r.fail(std::string("not a gpcomp model (\"format\" is not \"") + model_format_name + "\")");
  }
  const json& version = r.member(document, "version", "the model");
  if (!version.is_number_integer() || version.get<long long>() != model_format_version) {
    r.fail("unsupported model version " + version.dump() + " (this build reads version " +
           std::to_string(model_format_version) + ")");
  }
  const json& checksum = r.member(document, "checksum", "the model");
  const std::string algorithm = r.string(r.member(checksum, "algorithm", "checksum"), "checksum.algorithm");
  if (algorithm != "sha256") r.fail("unknown checksum algorithm '" + algorithm + "'");
  const std::string expected = r.string(r.member(checksum, "value", "checksum"), "checksum.value");
  json payload = document;
  payload.erase("checksum");
  const std::string actual = payload_checksum(payload);
  if (actual != expected) r.fail("checksum mismatch: the file is corrupt or was edited (stored " + expected + ", computed " + actual + ")");

  Model model;
  model.input_names = r.strings(r.member(document, "inputs", "the model"), "inputs");
  const std::size_t d = model.input_names.size();
  const json& standardization = r.member(document, "input_standardization", "the model");
  model.input_standardization.mean = r.numbers(r.member(standardization, "mean", "input_standardization"), "input_standardization.mean", d);
  model.input_standardization.scale = r.numbers(r.member(standardization, "scale", "input_standardization"), "input_standardization.scale", d);
  const json& training = r.member(document, "training_inputs", "the model");
  const std::size_t n = r.count(r.member(training, "rows", "training_inputs"), "training_inputs.rows");
  const std::size_t cols = r.count(r.member(training, "cols", "training_inputs"), "training_inputs.cols");
  if (cols != d) r.fail("training_inputs.cols is " + std::to_string(cols) + " but there are " + std::to_string(d) + " inputs");
  const Eigen::VectorXd flat = r.numbers(r.member(training, "data", "training_inputs"), "training_inputs.data", n * d);
  model.training_inputs.resize(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(d));
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t k = 0; k < d; ++k) model.training_inputs(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(k)) = flat[static_cast<Eigen::Index>(i * d + k)];
  }
  const json& outputs = r.member(document, "outputs", "the model");
  if (!outputs.is_array() || outputs.empty()) r.fail("outputs is not a non-empty array");
  for (std::size_t o = 0; o < outputs.size(); ++o) {
    const json& out = outputs[o];
    const std::string where = "outputs[" + std::to_string(o) + "]";
    OutputModel m;
    m.name = r.string(r.member(out, "name", where), where + ".name");
    const std::string spec = r.string(r.member(out, "kernel", where), where + ".kernel");
    try {
      m.kernel = Kernel::parse(spec, static_cast<int>(d));
    } catch (const Error& e) {
      r.fail(where + ".kernel: " + e.what());
    }
    const std::size_t p = static_cast<std::size_t>(m.kernel.parameter_count()) + 1;
    m.log_parameters = r.numbers(r.member(out, "log_parameters", where), where + ".log_parameters", p);
    m.target_mean = r.number(r.member(out, "target_mean", where), where + ".target_mean");
    m.target_scale = r.number(r.member(out, "target_scale", where), where + ".target_scale");
    m.alpha = r.numbers(r.member(out, "alpha", where), where + ".alpha", n);
    m.jitter = r.number(r.member(out, "jitter", where), where + ".jitter");
    m.log_marginal_likelihood = r.number(r.member(out, "log_marginal_likelihood", where), where + ".log_marginal_likelihood");
    const json& cholesky = r.member(out, "cholesky", where);
    if (!cholesky.is_null()) {
      const std::size_t cn = r.count(r.member(cholesky, "n", where + ".cholesky"), where + ".cholesky.n");
      if (cn != n) r.fail(where + ".cholesky.n is " + std::to_string(cn) + ", expected " + std::to_string(n));
      const Eigen::VectorXd packed = r.numbers(r.member(cholesky, "packed_lower", where + ".cholesky"), where + ".cholesky.packed_lower", n * (n + 1) / 2);
      m.cholesky = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(n));
      Eigen::Index at = 0;
      for (Eigen::Index i = 0; i < static_cast<Eigen::Index>(n); ++i) {
        for (Eigen::Index j = 0; j <= i; ++j) m.cholesky(i, j) = packed[at++];
      }
    }
    model.outputs.push_back(std::move(m));
  }
  const auto provenance = document.find("provenance");
  if (provenance != document.end()) model.provenance = *provenance;
  try {
    validate_model(model);
  } catch (const Error& e) {
    r.fail(e.what());
  }
  return model;
}

void save_model(const Model& model, const std::string& path) {
  const json document = model_to_json(model);
  std::vector<std::uint8_t> bytes;
  if (ends_with_cbor(path)) {
    bytes = json::to_cbor(document);
  } else {
    const std::string text = document.dump(1) + "\n";
    bytes.assign(text.begin(), text.end());
  }
  write_file_atomically(path, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

std::shared_ptr<const Model> load_model(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(ErrorCode::file_not_found, path + ": cannot open model file");
  const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (bytes.empty()) throw Error(ErrorCode::bad_model, path + ": empty model file");
  json document;
  try {
    document = ends_with_cbor(path) ? json::from_cbor(bytes) : json::parse(bytes.begin(), bytes.end());
  } catch (const json::exception& e) {
    throw Error(ErrorCode::bad_model, path + ": not a valid " + (ends_with_cbor(path) ? "CBOR" : "JSON") +
                                          " model file (" + e.what() + ")");
  }
  return std::make_shared<const Model>(model_from_json(document, path));
}

}  // namespace gpcomp
