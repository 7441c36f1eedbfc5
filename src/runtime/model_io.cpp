#include "gpcomp/runtime/model_io.hpp"

#include <algorithm>
#include <bit>
#include <cstring>
#include <cmath>
#include <fstream>
#include <ostream>
#include <sstream>
#include <streambuf>
#include <iterator>
#include <limits>
#include <memory>
#include <optional>
#include <type_traits>
#include <utility>
#include <vector>

#include "gpcomp/runtime/atomic_file.hpp"
#include "gpcomp/runtime/base64.hpp"
#include "gpcomp/runtime/error.hpp"
#include "gpcomp/runtime/sha256.hpp"

namespace gpcomp::runtime {
namespace {

using nlohmann::json;

bool ends_with_cbor(const std::string& path) {
  return path.size() >= 5 && path.compare(path.size() - 5, 5, ".cbor") == 0;
}

// A stream buffer that hashes what is written to it. nlohmann-json's vector output appends a
// byte at a time, which costs more than the hash for the megabytes of a model's factors; its
// stream output hands over byte strings whole.
class HashingBuffer : public std::streambuf {
 public:
  std::string hex_digest() { return hasher_.hex_digest(); }

 protected:
  int_type overflow(int_type c) override {
    if (c != traits_type::eof()) {
      const char byte = traits_type::to_char_type(c);
      hasher_.update(std::string_view(&byte, 1));
    }
    return traits_type::not_eof(c);
  }
  std::streamsize xsputn(const char* s, std::streamsize n) override {
    hasher_.update(std::string_view(s, static_cast<std::size_t>(n)));
    return n;
  }

 private:
  Sha256 hasher_;
};

// SHA-256 of the CBOR encoding, streamed: the encoding is never held in memory.
std::string payload_checksum(const json& document_without_checksum) {
  HashingBuffer buffer;
  std::ostream stream(&buffer);
  json::to_cbor(document_without_checksum, stream);
  return buffer.hex_digest();
}

json vector_to_json(const Eigen::VectorXd& v) { return json(std::vector<double>(v.data(), v.data() + v.size())); }

// The large arrays (version 3: training and inducing inputs, alpha, the Cholesky factors) are
// little-endian IEEE doubles: a CBOR byte string, in JSON text an object {"f64le_base64": "..."}.
// The checksum is taken over the byte strings, so a JSON file and its CBOR twin share it.
constexpr const char* kBlobKey = "f64le_base64";

std::uint64_t little_endian(std::uint64_t bits) {
  if constexpr (std::endian::native == std::endian::big) {
    std::uint64_t swapped = 0;
    for (int b = 0; b < 8; ++b) swapped |= ((bits >> (8 * b)) & 0xffu) << (8 * (7 - b));
    return swapped;
  }
  return bits;
}

json doubles_blob(std::span<const double> values) {
  std::vector<std::uint8_t> bytes(values.size() * 8);
  for (std::size_t i = 0; i < values.size(); ++i) {
    const std::uint64_t bits = little_endian(std::bit_cast<std::uint64_t>(values[i]));
    std::memcpy(bytes.data() + 8 * i, &bits, 8);
  }
  return json::binary(std::move(bytes));
}


// JSON text has no byte strings: blobs become base64 objects on writing, and back on reading
// (before the checksum is verified). Returns false, with the member's path, on bad base64.
json blobs_to_text(const json& value) {
  if (value.is_binary()) return {{kBlobKey, base64_encode(value.get_binary())}};
  if (!value.is_array() && !value.is_object()) return value;
  json copy = value;
  for (auto& item : copy) item = blobs_to_text(item);
  return copy;
}

bool blobs_from_text(json& value, std::string& path) {
  if (value.is_object() && value.size() == 1 && value.contains(kBlobKey) && value[kBlobKey].is_string()) {
    std::optional<std::vector<std::uint8_t>> bytes = base64_decode(value[kBlobKey].get_ref<const std::string&>());
    if (!bytes) return false;
    value = json::binary(std::move(*bytes));
    return true;
  }
  if (value.is_object()) {
    for (auto it = value.begin(); it != value.end(); ++it) {
      const std::size_t at = path.size();
      path.append(path.empty() ? "" : ".").append(it.key());
      if (!blobs_from_text(it.value(), path)) return false;
      path.resize(at);
    }
  } else if (value.is_array()) {
    for (std::size_t i = 0; i < value.size(); ++i) {
      const std::size_t at = path.size();
      path.append("[").append(std::to_string(i)).append("]");
      if (!blobs_from_text(value[i], path)) return false;
      path.resize(at);
    }
  }
  return true;
}

// nlohmann-json's own DOM builder, with a limit on nesting. Its CBOR reader recurses once per
// level, and so do copying and encoding a json value: a file of a million '[' (or CBOR 0x81)
// bytes would overflow the stack. Returning false from start_* ends the parse without an error.
constexpr std::size_t kMaxNesting = 64;

class BoundedDomParser : public nlohmann::detail::json_sax_dom_parser<json> {
 public:
  using Base = nlohmann::detail::json_sax_dom_parser<json>;
  explicit BoundedDomParser(json& result) : Base(result, /*allow_exceptions=*/true) {}

  bool start_object(std::size_t elements) { return enter() && Base::start_object(elements); }
  bool start_array(std::size_t elements) { return enter() && Base::start_array(elements); }
  bool end_object() { --depth_; return Base::end_object(); }
  bool end_array() { --depth_; return Base::end_array(); }

 private:
  bool enter() { return ++depth_ <= kMaxNesting; }
  std::size_t depth_ = 0;
};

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
  // An array of numbers (versions 1 and 2, and small arrays), or a blob of little-endian doubles:
  // calls store(i, x) for each of the `expected` finite values, in order, so that large arrays go
  // straight to where they belong.
  // Callers call check_count first (before allocating for the values: the counts come from the file).
  template <typename Store>
  void for_each_number(const json& value, const std::string& what, std::size_t expected, Store&& store) const {
    if (value.is_binary()) {
      const std::vector<std::uint8_t>& bytes = value.get_binary();
      for (std::size_t i = 0; i < expected; ++i) {
        std::uint64_t bits = 0;
        std::memcpy(&bits, bytes.data() + 8 * i, 8);
        const double x = std::bit_cast<double>(little_endian(bits));
        if (!std::isfinite(x)) fail(what + "[" + std::to_string(i) + "] is not finite");
        store(i, x);
      }
      return;
    }
    for (std::size_t i = 0; i < expected; ++i) store(i, number(value[i], what + "[" + std::to_string(i) + "]"));
  }
  // That `value` is a blob or an array of `expected` numbers (their values are not looked at).
  void check_count(const json& value, const std::string& what, std::size_t expected) const {
    if (value.is_binary()) {
      // Compared by division: 8 * expected wraps around for a crafted count.
      const std::size_t bytes = value.get_binary().size();
      if (bytes % 8 != 0 || bytes / 8 != expected) {
        const bool addressable = expected <= std::numeric_limits<std::size_t>::max() / 8;
        fail(what + " holds " + std::to_string(bytes) + " bytes, expected " + std::to_string(expected) +
             " doubles (" + (addressable ? std::to_string(8 * expected) : std::string("over 2^64")) + " bytes)");
      }
      return;
    }
    if (!value.is_array()) fail(what + " is not an array");
    if (value.size() != expected) {
      fail(what + " has " + std::to_string(value.size()) + " entries, expected " + std::to_string(expected));
    }
  }
  Eigen::VectorXd numbers(const json& value, const std::string& what, std::size_t expected) const {
    check_count(value, what, expected);
    Eigen::VectorXd v(static_cast<Eigen::Index>(expected));
    for_each_number(value, what, expected, [&](std::size_t i, double x) { v[static_cast<Eigen::Index>(i)] = x; });
    return v;
  }
  std::vector<std::string> strings(const json& value, const std::string& what) const {
    if (!value.is_array()) fail(what + " is not an array");
    std::vector<std::string> out;
    for (std::size_t i = 0; i < value.size(); ++i) out.push_back(string(value[i], what + "[" + std::to_string(i) + "]"));
    return out;
  }
  // A row or column count: also an Eigen::Index, so at most its largest value.
  std::size_t count(const json& value, const std::string& what) const {
    if (!value.is_number_unsigned() && !(value.is_number_integer() && value.get<long long>() >= 0)) {
      fail(what + " is not a non-negative integer");
    }
    const auto n = value.get<std::uint64_t>();
    if (n > static_cast<std::uint64_t>(std::numeric_limits<Eigen::Index>::max())) fail(what + " is too large");
    return static_cast<std::size_t>(n);
  }
  // a * b, refused (naming `what`) where it would overflow an Eigen::Index.
  std::size_t product(std::size_t a, std::size_t b, const std::string& what) const {
    constexpr auto largest = static_cast<std::size_t>(std::numeric_limits<Eigen::Index>::max());
    if (a != 0 && b > largest / a) fail(what + " is too large (" + std::to_string(a) + " x " + std::to_string(b) + ")");
    return a * b;
  }

 private:
  std::string source_;
};

json matrix_to_json(const Eigen::MatrixXd& m) {
  std::vector<double> data;
  data.reserve(static_cast<std::size_t>(m.size()));
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    for (Eigen::Index k = 0; k < m.cols(); ++k) data.push_back(m(i, k));
  }
  return {{"rows", m.rows()}, {"cols", m.cols()}, {"data", doubles_blob(data)}};
}

json factor_to_json(const Eigen::MatrixXd& factor) {
  if (factor.size() == 0) return nullptr;
  const Eigen::Index n = factor.rows();
  std::vector<double> packed;
  packed.reserve(static_cast<std::size_t>(n * (n + 1) / 2));
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = 0; j <= i; ++j) packed.push_back(factor(i, j));
  }
  return {{"n", n}, {"packed_lower", doubles_blob(packed)}};
}

// cols: what the columns must number; `of` says what they are, for the message.
Eigen::MatrixXd matrix_from_json(const Reader& r, const json& value, const std::string& what, std::size_t cols,
                                 const char* of = "inputs") {
  const std::size_t rows = r.count(r.member(value, "rows", what), what + ".rows");
  const std::size_t c = r.count(r.member(value, "cols", what), what + ".cols");
  if (c != cols) r.fail(what + ".cols is " + std::to_string(c) + " but there are " + std::to_string(cols) + " " + of);
  const std::size_t count = r.product(rows, cols, what + ".rows x cols");
  const json& data = r.member(value, "data", what);
  r.check_count(data, what + ".data", count);  // before allocating what the file claims
  Eigen::MatrixXd m(static_cast<Eigen::Index>(rows), static_cast<Eigen::Index>(cols));
  if (cols == 0) return m;
  r.for_each_number(data, what + ".data", count, [&](std::size_t i, double x) {
    m(static_cast<Eigen::Index>(i / cols), static_cast<Eigen::Index>(i % cols)) = x;  // row-major in the file
  });
  return m;
}

Eigen::MatrixXd factor_from_json(const Reader& r, const json& value, const std::string& what, std::size_t n) {
  if (value.is_null()) return {};
  const std::size_t cn = r.count(r.member(value, "n", what), what + ".n");
  if (cn != n) r.fail(what + ".n is " + std::to_string(cn) + ", expected " + std::to_string(n));
  const std::size_t packed_count = r.product(n, n + 1, what + ".n") / 2;
  const json& packed = r.member(value, "packed_lower", what);
  r.check_count(packed, what + ".packed_lower", packed_count);  // before allocating n x n
  Eigen::MatrixXd m(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(n));
  m.triangularView<Eigen::StrictlyUpper>().setZero();
  Eigen::Index i = 0, j = 0;  // packed row by row: (0,0), (1,0), (1,1), (2,0), ...
  r.for_each_number(packed, what + ".packed_lower", packed_count, [&](std::size_t, double x) {
    m(i, j) = x;
    if (++j > i) {
      ++i;
      j = 0;
    }
  });
  for (Eigen::Index k = 0; k < m.rows(); ++k) {
    if (!(m(k, k) > 0.0)) r.fail(what + ".packed_lower: diagonal entry " + std::to_string(k) + " is not positive");
  }
  return m;
}

// JSON has no NaN or infinity (nlohmann writes null): store null in every encoding, so that the
// checksum of a JSON file's payload equals that of its CBOR twin.
json without_non_finite(const json& value) {
  if (value.is_number_float()) return std::isfinite(value.get<double>()) ? value : json(nullptr);
  if (value.is_array() || value.is_object()) {
    json copy = value;
    for (auto& item : copy) item = without_non_finite(item);
    return copy;
  }
  return value;
}

json provenance_to_json(const Provenance& p, ModelMethod method) {
  json outputs = json::array();
  for (const OutputProvenance& o : p.outputs) {
    json item = {{"name", o.name},
                 {"log_marginal_likelihood", o.log_marginal_likelihood},
                 {"loo_log_probability", o.loo_log_probability},
                 {"best_start", o.best_start}};
    if (!o.candidates.empty()) {
      json candidates = json::array();
      for (const OutputProvenance::Candidate& c : o.candidates) {
        candidates.push_back({{"name", c.name}, {"kernel", c.kernel}, {"nlpd", c.nlpd}});
      }
      item["selection"] = {{"candidates", std::move(candidates)}, {"chosen", o.chosen}};
    }
    if (o.correlated_noise_time_scale > 0.0) {
      item["correlated_noise"] = {{"variance", o.correlated_noise_variance}, {"time_scale", o.correlated_noise_time_scale}};
    }
    if (o.run_offset_variance > 0.0) item["run_offset"] = {{"variance", o.run_offset_variance}};
    outputs.push_back(std::move(item));
  }
  json dataset = {{"source", p.dataset.source}, {"rows", p.dataset.rows}};
  if (!p.dataset.sha256.empty()) dataset["sha256"] = p.dataset.sha256;
  if (!p.dataset.inputs.empty()) dataset["inputs"] = p.dataset.inputs;
  if (!p.dataset.outputs.empty()) dataset["outputs"] = p.dataset.outputs;
  json out = {{"tool", p.tool},         {"fitted_at", p.fitted_at}, {"kernel", p.kernel},
              {"objective", p.objective}, {"optimizer", p.optimizer}, {"restarts", p.restarts},
              {"seed", p.seed},           {"dataset", std::move(dataset)}, {"method", method_name(method)},
              {"outputs", std::move(outputs)}};
  if (!p.command_line.empty()) out["command_line"] = p.command_line;
  if (p.inducing.count > 0) {
    out["inducing"] = {{"count", p.inducing.count}, {"initialisation", p.inducing.initialisation},
                       {"optimized", p.inducing.optimized}};
  }
  if (p.subset.rows > 0) out["subset"] = {{"rows", p.subset.rows}, {"selection", p.subset.selection}};
  if (p.thinning.spacing > 0.0) out["thinning"] = {{"spacing", p.thinning.spacing}, {"rows", p.thinning.rows}};
  if (p.selection.blocks > 0) out["selection"] = {{"blocks", p.selection.blocks}, {"guard", p.selection.guard}};
  if (p.cross_validation.folds > 0) {
    out["cross_validation"] = {{"folds", p.cross_validation.folds}, {"scheme", p.cross_validation.scheme},
                               {"cv_msll", p.cross_validation.cv_msll}, {"cv_smse", p.cross_validation.cv_smse}};
  }
  return out;
}

// Provenance is informational and was free-form before it had a schema: read what is there and
// has the expected type, skip the rest (the checksum already vouches for the file).
template <class T>
void read_if(const json& object, const char* key, T& value) {
  if (!object.is_object()) return;
  const auto it = object.find(key);
  if (it == object.end()) return;
  if constexpr (std::is_same_v<T, std::string>) {
    if (it->is_string()) value = it->get<std::string>();
  } else if constexpr (std::is_same_v<T, bool>) {
    if (it->is_boolean()) value = it->get<bool>();
  } else if constexpr (std::is_floating_point_v<T>) {
    if (it->is_number()) value = it->get<T>();
    if (it->is_null()) value = std::numeric_limits<T>::quiet_NaN();  // NaN is written as null
  } else if constexpr (std::is_same_v<T, std::vector<std::string>>) {
    if (it->is_array() && std::all_of(it->begin(), it->end(), [](const json& v) { return v.is_string(); })) {
      value = it->get<std::vector<std::string>>();
    }
  } else {
    // Integers that do not fit T are skipped like any other malformed member.
    if (it->is_number_unsigned()) {
      const auto v = it->get<unsigned long long>();
      if (std::in_range<T>(v)) value = static_cast<T>(v);
    } else if (it->is_number_integer()) {
      const auto v = it->get<long long>();
      if (std::in_range<T>(v)) value = static_cast<T>(v);
    }
  }
}

Provenance provenance_from_json(const json& j) {
  Provenance p;
  read_if(j, "tool", p.tool);
  read_if(j, "command_line", p.command_line);
  read_if(j, "fitted_at", p.fitted_at);
  read_if(j, "kernel", p.kernel);
  read_if(j, "objective", p.objective);
  read_if(j, "optimizer", p.optimizer);
  read_if(j, "restarts", p.restarts);
  read_if(j, "seed", p.seed);
  if (const auto d = j.find("dataset"); d != j.end()) {
    read_if(*d, "source", p.dataset.source);
    read_if(*d, "sha256", p.dataset.sha256);
    read_if(*d, "rows", p.dataset.rows);
    read_if(*d, "inputs", p.dataset.inputs);
    read_if(*d, "outputs", p.dataset.outputs);
  }
  if (const auto i = j.find("inducing"); i != j.end()) {
    read_if(*i, "count", p.inducing.count);
    read_if(*i, "initialisation", p.inducing.initialisation);
    read_if(*i, "optimized", p.inducing.optimized);
  }
  if (const auto s = j.find("subset"); s != j.end()) {
    read_if(*s, "rows", p.subset.rows);
    read_if(*s, "selection", p.subset.selection);
  }
  if (const auto t = j.find("thinning"); t != j.end()) {
    read_if(*t, "spacing", p.thinning.spacing);
    read_if(*t, "rows", p.thinning.rows);
  }
  if (const auto s = j.find("selection"); s != j.end()) {
    read_if(*s, "blocks", p.selection.blocks);
    read_if(*s, "guard", p.selection.guard);
  }
  if (const auto c = j.find("cross_validation"); c != j.end()) {
    read_if(*c, "folds", p.cross_validation.folds);
    read_if(*c, "scheme", p.cross_validation.scheme);
    read_if(*c, "cv_msll", p.cross_validation.cv_msll);
    read_if(*c, "cv_smse", p.cross_validation.cv_smse);
  }
  if (const auto o = j.find("outputs"); o != j.end() && o->is_array()) {
    for (const json& item : *o) {
      OutputProvenance op;
      read_if(item, "name", op.name);
      read_if(item, "log_marginal_likelihood", op.log_marginal_likelihood);
      read_if(item, "loo_log_probability", op.loo_log_probability);
      read_if(item, "best_start", op.best_start);
      if (const auto sel = item.find("selection"); sel != item.end() && sel->is_object()) {
        read_if(*sel, "chosen", op.chosen);
        if (const auto cs = sel->find("candidates"); cs != sel->end() && cs->is_array()) {
          for (const json& c : *cs) {
            OutputProvenance::Candidate candidate;
            read_if(c, "name", candidate.name);
            read_if(c, "kernel", candidate.kernel);
            read_if(c, "nlpd", candidate.nlpd);
            op.candidates.push_back(std::move(candidate));
          }
        }
      }
      if (const auto cn = item.find("correlated_noise"); cn != item.end() && cn->is_object()) {
        read_if(*cn, "variance", op.correlated_noise_variance);
        read_if(*cn, "time_scale", op.correlated_noise_time_scale);
      }
      if (const auto ro = item.find("run_offset"); ro != item.end() && ro->is_object()) read_if(*ro, "variance", op.run_offset_variance);
      p.outputs.push_back(std::move(op));
    }
  }
  return p;
}

json rigid_body_to_json(const RigidBodyBasis& b) {
  json joints = json::array();
  for (const RigidBodyJoint& j : b.chain.joints) {
    const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> rotation = j.rotation;
    joints.push_back({{"name", j.name},
                      {"type", j.type == RigidBodyJoint::Type::revolute ? "revolute" : "prismatic"},
                      {"rotation", std::vector<double>(rotation.data(), rotation.data() + 9)},
                      {"translation", vector_to_json(j.translation)},
                      {"axis", vector_to_json(j.axis)}});
  }
  return {{"joints", std::move(joints)},
          {"gravity", vector_to_json(b.chain.gravity)},
          {"coulomb_velocity", vector_to_json(b.coulomb_velocity)},
          {"q_inputs", b.q_inputs},
          {"dq_inputs", b.dq_inputs},
          {"ddq_inputs", b.ddq_inputs},
          {"columns", b.columns},
          {"column_scale", vector_to_json(b.column_scale)}};
}

std::vector<Eigen::Index> indices_from_json(const Reader& r, const json& value, const std::string& what) {
  if (!value.is_array()) r.fail(what + " is not an array");
  std::vector<Eigen::Index> out;
  for (std::size_t i = 0; i < value.size(); ++i) {
    out.push_back(static_cast<Eigen::Index>(r.count(value[i], what + "[" + std::to_string(i) + "]")));
  }
  return out;
}

RigidBodyBasis rigid_body_from_json(const Reader& r, const json& value) {
  const std::string where = "rigid_body";
  RigidBodyBasis b;
  const json& joints = r.member(value, "joints", where);
  if (!joints.is_array() || joints.empty()) r.fail(where + ".joints is not a non-empty array");
  if (joints.size() > static_cast<std::size_t>(kMaxRigidBodyJoints)) {
    r.fail(where + ".joints has " + std::to_string(joints.size()) + " entries, more than " +
           std::to_string(kMaxRigidBodyJoints));
  }
  for (std::size_t i = 0; i < joints.size(); ++i) {
    const std::string at = where + ".joints[" + std::to_string(i) + "]";
    RigidBodyJoint j;
    j.name = r.string(r.member(joints[i], "name", at), at + ".name");
    const std::string type = r.string(r.member(joints[i], "type", at), at + ".type");
    if (type != "revolute" && type != "prismatic") r.fail(at + ".type '" + type + "' is unknown (expected revolute or prismatic)");
    j.type = type == "revolute" ? RigidBodyJoint::Type::revolute : RigidBodyJoint::Type::prismatic;
    const Eigen::VectorXd rotation = r.numbers(r.member(joints[i], "rotation", at), at + ".rotation", 9);
    j.rotation = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(rotation.data());
    j.translation = r.numbers(r.member(joints[i], "translation", at), at + ".translation", 3);
    j.axis = r.numbers(r.member(joints[i], "axis", at), at + ".axis", 3);
    b.chain.joints.push_back(std::move(j));
  }
  b.chain.gravity = r.numbers(r.member(value, "gravity", where), where + ".gravity", 3);
  // One number for every joint in files written before v_c was learned per joint.
  const json& coulomb = r.member(value, "coulomb_velocity", where);
  b.coulomb_velocity = coulomb.is_array()
                           ? r.numbers(coulomb, where + ".coulomb_velocity", b.chain.joints.size())
                           : Eigen::VectorXd::Constant(static_cast<Eigen::Index>(b.chain.joints.size()),
                                                       r.number(coulomb, where + ".coulomb_velocity"));
  b.q_inputs = indices_from_json(r, r.member(value, "q_inputs", where), where + ".q_inputs");
  b.dq_inputs = indices_from_json(r, r.member(value, "dq_inputs", where), where + ".dq_inputs");
  b.ddq_inputs = indices_from_json(r, r.member(value, "ddq_inputs", where), where + ".ddq_inputs");
  b.columns = indices_from_json(r, r.member(value, "columns", where), where + ".columns");
  b.column_scale = r.numbers(r.member(value, "column_scale", where), where + ".column_scale", b.columns.size());
  return b;
}


ErrorBound error_bound_from_json(const Reader& r, const json& value, std::size_t outputs, std::size_t inputs) {
  const std::string where = "error_bound";
  ErrorBound b;
  b.recorded = true;
  const std::string method = r.string(r.member(value, "method", where), where + ".method");
  const auto family = error_bound_method_from_name(method);
  if (!family) r.fail(where + ".method '" + method + "' is unknown (expected calibrated or uniform)");
  b.method = *family;
  b.confidence = r.number(r.member(value, "confidence", where), where + ".confidence");
  const std::string variance = r.string(r.member(value, "variance", where), where + ".variance");
  const auto kind = variance_kind_from_name(variance);
  if (!kind) r.fail(where + ".variance '" + variance + "' is unknown (expected latent or observation)");
  b.variance = *kind;
  const Eigen::VectorXd beta = r.numbers(r.member(value, "beta", where), where + ".beta", outputs);
  const Eigen::VectorXd offset = r.numbers(r.member(value, "offset", where), where + ".offset", outputs);
  b.beta.assign(beta.data(), beta.data() + beta.size());
  b.offset.assign(offset.data(), offset.data() + offset.size());
  b.source = r.string(r.member(value, "source", where), where + ".source");
  b.rows = static_cast<Eigen::Index>(r.count(r.member(value, "rows", where), where + ".rows"));
  b.grid_spacing = r.number(r.member(value, "grid_spacing", where), where + ".grid_spacing");
  const json& domain = r.member(value, "domain", where);
  if (!domain.is_null()) {
    b.domain_lower = r.numbers(r.member(domain, "lower", where + ".domain"), where + ".domain.lower", inputs);
    b.domain_upper = r.numbers(r.member(domain, "upper", where + ".domain"), where + ".domain.upper", inputs);
  }
  return b;
}

}  // namespace

json error_bound_to_json(const ErrorBound& b) {
  return {{"method", error_bound_method_name(b.method)},
          {"confidence", b.confidence},
          {"variance", variance_kind_name(b.variance)},
          {"beta", b.beta},
          {"offset", b.offset},
          {"domain", b.domain_lower.size() == 0 ? json(nullptr)
                                                : json{{"lower", vector_to_json(b.domain_lower)},
                                                       {"upper", vector_to_json(b.domain_upper)}}},
          {"source", b.source},
          {"rows", b.rows},
          {"grid_spacing", b.grid_spacing}};
}

json model_to_json(const Model& model) {
  validate_model(model);
  json document;
  document["format"] = model_format_name;
  const bool with_basis = model.basis != BasisFamily::none;
  document["version"] = model.basis == BasisFamily::rbd ? model_format_version
                        : with_basis                     ? model_format_version_with_basis
                                                         : model_format_version_without_basis;
  document["method"] = method_name(model.method);
  if (with_basis) {
    document["basis"] = basis_family_name(model.basis);
    document["basis_columns"] = model.basis_names;
    if (model.basis == BasisFamily::rbd) document["rigid_body"] = rigid_body_to_json(model.rigid_body);
  }
  document["inputs"] = model.input_names;
  document["input_standardization"] = {{"mean", vector_to_json(model.input_standardization.mean)},
                                       {"scale", vector_to_json(model.input_standardization.scale)}};
  document["training_inputs"] = matrix_to_json(model.training_inputs);
  if (model.training_region.recorded) {  // informational: older readers may ignore it
    document["training_region"] = {{"definition", "nearest_input"}, {"max_distance", model.training_region.max_distance}};
  }
  if (model.error_bound.recorded) document["error_bound"] = error_bound_to_json(model.error_bound);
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
    out["alpha"] = doubles_blob(std::span<const double>(o.alpha.data(), static_cast<std::size_t>(o.alpha.size())));
    out["jitter"] = o.jitter;
    out["log_marginal_likelihood"] = o.log_marginal_likelihood;
    out["cholesky"] = factor_to_json(o.cholesky);
    if (model.sparse()) {
      out["inducing_inputs"] = matrix_to_json(o.inducing_inputs);
      out["posterior_cholesky"] = factor_to_json(o.posterior_cholesky);
    }
    if (with_basis) {
      out["basis"] = {{"mean", vector_to_json(o.basis_mean)},
                      {"covariance", matrix_to_json(o.basis_covariance)},
                      {"solve", o.basis_solve.size() != 0 ? matrix_to_json(o.basis_solve) : json(nullptr)}};
      if (model.basis == BasisFamily::rbd) {
        out["basis"]["joint"] = o.basis_joint;
        out["basis"]["columns"] = o.basis_columns;
      }
    }
    outputs.push_back(std::move(out));
  }
  document["outputs"] = std::move(outputs);
  document["provenance"] = without_non_finite(provenance_to_json(model.provenance, model.method));
  document["checksum"] = {{"algorithm", "sha256"}, {"value", payload_checksum(document)}};
  return document;
}

namespace {

// A document's payload (the document without its checksum entry, blobs decoded) and its format
// version, once the format, the version and, when asked for, the checksum are checked.
struct Payload {
  json members;
  long long version = 0;
};

Payload verified_payload(json document, const Reader& r, const ModelLoadOptions& options) {
  if (!document.is_object()) r.fail("not a gpcomp model (top level is not an object)");
  const auto format = document.find("format");
  if (format == document.end() || !format->is_string() || format->get<std::string>() != model_format_name) {
    r.fail(std::string("not a gpcomp model (\"format\" is not \"") + model_format_name + "\")");
  }
  const json& version = r.member(document, "version", "the model");
  if (!version.is_number_integer() || version.get<long long>() < 1 || version.get<long long>() > model_format_version) {
    r.fail("unsupported model version " + version.dump() + " (this build reads versions 1 to " +
           std::to_string(model_format_version) + ")");
  }
  const long long format_version = version.get<long long>();
  // Without verification (fuzzing, tests) the checksum may be absent; when present it is read.
  std::string expected;
  if (options.verify_checksum || document.contains("checksum")) {
    const json& checksum = r.member(document, "checksum", "the model");
    const std::string algorithm = r.string(r.member(checksum, "algorithm", "checksum"), "checksum.algorithm");
    if (algorithm != "sha256") r.fail("unknown checksum algorithm '" + algorithm + "'");
    expected = r.string(r.member(checksum, "value", "checksum"), "checksum.value");
  }
  json payload = std::move(document);  // the checksum covers the document without its own entry
  payload.erase("checksum");
  std::string blob_member;
  if (!blobs_from_text(payload, blob_member)) r.fail(blob_member + "." + kBlobKey + " is not valid base64");
  if (options.verify_checksum) {
    const std::string actual = payload_checksum(payload);
    if (actual != expected) r.fail("checksum mismatch: the file is corrupt or was edited (stored " + expected + ", computed " + actual + ")");
  }
  return {std::move(payload), format_version};
}

// The method, the input names and their standardization.
void read_inputs(const Reader& r, const Payload& payload, Model& model) {
  if (payload.version >= 2) {
    const std::string method = r.string(r.member(payload.members, "method", "the model"), "method");
    const std::optional<ModelMethod> known = model_method_from_name(method);
    if (!known) r.fail("unknown method '" + method + "' (expected exact, sod, fitc or vfe)");
    model.method = *known;
  }
  model.input_names = r.strings(r.member(payload.members, "inputs", "the model"), "inputs");
  const std::size_t d = model.input_names.size();
  if (d == 0) r.fail("inputs is empty (a model needs at least one input)");
  // The shapes and values validate_model requires are checked here first, by member name, so
  // that a file which is consistent in itself but wrong says where; validate_model stays the net.
  const json& standardization = r.member(payload.members, "input_standardization", "the model");
  model.input_standardization.mean = r.numbers(r.member(standardization, "mean", "input_standardization"), "input_standardization.mean", d);
  model.input_standardization.scale = r.numbers(r.member(standardization, "scale", "input_standardization"), "input_standardization.scale", d);
  for (std::size_t k = 0; k < d; ++k) {
    if (!(model.input_standardization.scale[static_cast<Eigen::Index>(k)] > 0.0)) {
      r.fail("input_standardization.scale[" + std::to_string(k) + "] is not positive");
    }
  }
}

// The basis family and its column names (version 4 on); returns the number of basis columns
// an output has without the rigid-body basis, whose outputs each name their own.
std::size_t read_basis(const Reader& r, const Payload& payload, Model& model) {
  if (payload.version >= 4 && payload.members.contains("basis")) {
    const std::string basis = r.string(r.member(payload.members, "basis", "the model"), "basis");
    const std::optional<BasisFamily> family = basis_family_from_name(basis);
    if (!family) r.fail("unknown basis '" + basis + "' (expected none, constant, linear or rbd)");
    model.basis = *family;
    model.basis_names = r.strings(r.member(payload.members, "basis_columns", "the model"), "basis_columns");
    if (model.basis == BasisFamily::rbd) model.rigid_body = rigid_body_from_json(r, r.member(payload.members, "rigid_body", "the model"));
  }
  const auto input_basis = static_cast<std::size_t>(basis_size(model.basis, static_cast<Eigen::Index>(model.input_names.size())));
  if (model.basis != BasisFamily::rbd && model.basis_names.size() != input_basis) {
    r.fail("basis_columns has " + std::to_string(model.basis_names.size()) + " names, basis '" +
           basis_family_name(model.basis) + "' has " + std::to_string(input_basis) + " columns");
  }
  return input_basis;
}

// The training inputs (none for a sparse model) and the recorded training region.
void read_training_inputs(const Reader& r, const Payload& payload, Model& model) {
  const std::size_t d = model.input_names.size();
  model.training_inputs = matrix_from_json(r, r.member(payload.members, "training_inputs", "the model"), "training_inputs", d);
  const auto n_training = static_cast<std::size_t>(model.training_inputs.rows());
  if (!model.sparse() && n_training == 0) r.fail("training_inputs.rows is 0 (an exact model needs its training inputs)");
  if (model.sparse() && n_training != 0) {
    r.fail("training_inputs.rows is " + std::to_string(n_training) + ", but a " + method_name(model.method) +
           " model stores inducing inputs instead (rows must be 0)");
  }
  if (const auto region = payload.members.find("training_region"); region != payload.members.end()) {
    const std::string definition = r.string(r.member(*region, "definition", "training_region"), "training_region.definition");
    if (definition != "nearest_input") r.fail("training_region.definition '" + definition + "' is unknown (expected nearest_input)");
    model.training_region.recorded = true;
    model.training_region.max_distance =
        r.number(r.member(*region, "max_distance", "training_region"), "training_region.max_distance");
    if (!(model.training_region.max_distance >= 0.0)) r.fail("training_region.max_distance is negative");
  }
}

// One output's basis posterior: for the rigid-body basis its joint and columns, then, with any
// basis column, beta's mean and covariance and (with the factors) S.
void read_output_basis(const Reader& r, const json& out, const std::string& where, bool rbd, std::size_t input_basis,
                       std::size_t n, OutputModel& m) {
  m.basis_mean.resize(0);
  std::size_t p_basis = input_basis;
  if (rbd) {
    const json& basis = r.member(out, "basis", where);
    m.basis_joint = static_cast<Eigen::Index>(r.count(r.member(basis, "joint", where + ".basis"), where + ".basis.joint"));
    m.basis_columns = indices_from_json(r, r.member(basis, "columns", where + ".basis"), where + ".basis.columns");
    p_basis = m.basis_columns.size();
  }
  if (p_basis == 0) return;
  const json& basis = r.member(out, "basis", where);
  m.basis_mean = r.numbers(r.member(basis, "mean", where + ".basis"), where + ".basis.mean", p_basis);
  m.basis_covariance = matrix_from_json(r, r.member(basis, "covariance", where + ".basis"), where + ".basis.covariance",
                                        p_basis, "basis columns");
  if (static_cast<std::size_t>(m.basis_covariance.rows()) != p_basis) r.fail(where + ".basis.covariance.rows is not the basis size");
  const json& solve = r.member(basis, "solve", where + ".basis");
  if (solve.is_null() != (m.cholesky.size() == 0)) r.fail(where + ".basis.solve must be present exactly when cholesky is");
  if (!solve.is_null()) {
    m.basis_solve = matrix_from_json(r, solve, where + ".basis.solve", p_basis, "basis columns");
    if (static_cast<std::size_t>(m.basis_solve.rows()) != n) r.fail(where + ".basis.solve.rows is not the training rows");
  }
}

// Output o: its kernel and hyperparameters, target scaling, alpha and factors (over the
// training rows, or a sparse model's own inducing inputs), and its basis posterior.
OutputModel read_output(const Reader& r, const json& out, std::size_t o, const Model& model, std::size_t input_basis) {
  const std::size_t d = model.input_names.size();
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
  if (!(m.target_scale > 0.0)) r.fail(where + ".target_scale is not positive");
  auto n = static_cast<std::size_t>(model.training_inputs.rows());
  if (model.sparse()) {
    m.inducing_inputs = matrix_from_json(r, r.member(out, "inducing_inputs", where), where + ".inducing_inputs", d);
    n = static_cast<std::size_t>(m.inducing_inputs.rows());
    if (n == 0) {
      r.fail(where + ".inducing_inputs.rows is 0 (a " + method_name(model.method) + " model needs inducing inputs)");
    }
    m.posterior_cholesky = factor_from_json(r, r.member(out, "posterior_cholesky", where), where + ".posterior_cholesky", n);
  }
  m.alpha = r.numbers(r.member(out, "alpha", where), where + ".alpha", n);
  m.jitter = r.number(r.member(out, "jitter", where), where + ".jitter");
  if (m.jitter < 0.0) r.fail(where + ".jitter is negative");
  m.log_marginal_likelihood = r.number(r.member(out, "log_marginal_likelihood", where), where + ".log_marginal_likelihood");
  m.cholesky = factor_from_json(r, r.member(out, "cholesky", where), where + ".cholesky", n);
  if (model.sparse() && (m.cholesky.size() == 0) != (m.posterior_cholesky.size() == 0)) {
    r.fail(where + ": cholesky and posterior_cholesky must both be null or both be present");
  }
  read_output_basis(r, out, where, model.basis == BasisFamily::rbd, input_basis, n, m);
  return m;
}

// model_from_json's work, on a document it may consume (load_model's: no copy of the arrays).
Model model_from_document(json document, const std::string& source, const ModelLoadOptions& options) {
  const Reader r(source);
  const Payload payload = verified_payload(std::move(document), r, options);
  Model model;
  read_inputs(r, payload, model);
  const std::size_t input_basis = read_basis(r, payload, model);
  read_training_inputs(r, payload, model);
  const json& outputs = r.member(payload.members, "outputs", "the model");
  if (!outputs.is_array() || outputs.empty()) r.fail("outputs is not a non-empty array");
  for (std::size_t o = 0; o < outputs.size(); ++o) model.outputs.push_back(read_output(r, outputs[o], o, model, input_basis));
  if (const auto bound = payload.members.find("error_bound"); bound != payload.members.end()) {
    model.error_bound = error_bound_from_json(r, *bound, outputs.size(), model.input_names.size());
  }
  const auto provenance = payload.members.find("provenance");
  if (provenance != payload.members.end() && provenance->is_object()) model.provenance = provenance_from_json(*provenance);
  try {
    validate_model(model);
  } catch (const Error& e) {
    r.fail(e.what());
  }
  return model;
}

// A model file's bytes as a document, nesting bounded (BoundedDomParser).
json parse_document(std::span<const std::uint8_t> bytes, ModelEncoding encoding, const std::string& source) {
  const bool cbor = encoding == ModelEncoding::cbor;
  if (bytes.empty()) throw Error(ErrorCode::bad_model, source + ": empty model file");
  json document;
  try {
    BoundedDomParser parser(document);
    const bool parsed = cbor ? json::sax_parse(bytes.begin(), bytes.end(), &parser, json::input_format_t::cbor)
                             : json::sax_parse(bytes.begin(), bytes.end(), &parser);
    if (!parsed) {
      throw Error(ErrorCode::bad_model, source + ": nested deeper than " + std::to_string(kMaxNesting) +
                                            " levels (a model file nests about 5): not a model file");
    }
  } catch (const json::exception& e) {
    throw Error(ErrorCode::bad_model, source + ": not a valid " + (cbor ? "CBOR" : "JSON") + " model file (" + e.what() + ")");
  }
  return document;
}

// model_from_document, with any JSON library error as bad_model: a CBOR text string that is not
// UTF-8 parses, and fails only when a check prints it (nlohmann's type_error 316).
Model checked_model_from_document(json document, const std::string& source, const ModelLoadOptions& options) {
  try {
    return model_from_document(std::move(document), source, options);
  } catch (const json::exception& e) {
    throw Error(ErrorCode::bad_model, source + ": not a valid model file (" + e.what() + ")");
  }
}

}  // namespace

Model model_from_json(const json& document, const std::string& source, const ModelLoadOptions& options) {
  return checked_model_from_document(document, source, options);
}

Model model_from_bytes(std::span<const std::uint8_t> bytes, ModelEncoding encoding, const std::string& source,
                       const ModelLoadOptions& options) {
  return checked_model_from_document(parse_document(bytes, encoding, source), source, options);
}

std::string model_to_bytes(const Model& model, ModelEncoding encoding) {
  const json document = model_to_json(model);
  if (encoding == ModelEncoding::cbor) {
    std::ostringstream stream;  // byte strings are written whole (see HashingBuffer)
    json::to_cbor(document, stream);
    return std::move(stream).str();
  }
  return blobs_to_text(document).dump(1) + '\n';
}

void save_model(const Model& model, const std::string& path) {
  write_file_atomically(path, model_to_bytes(model, ends_with_cbor(path) ? ModelEncoding::cbor : ModelEncoding::json));
}

std::shared_ptr<const Model> load_model(const std::string& path, const ModelLoadOptions& options) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(ErrorCode::file_not_found, path + ": cannot open model file");
  // One read of the whole file (an istreambuf_iterator copy costs a call a byte), into a buffer
  // that is not zeroed first, and freed as soon as it is parsed.
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  in.seekg(0, std::ios::beg);
  if (size <= 0) throw Error(ErrorCode::bad_model, path + ": empty model file");
  auto bytes = std::make_unique_for_overwrite<std::uint8_t[]>(static_cast<std::size_t>(size));
  if (!in.read(reinterpret_cast<char*>(bytes.get()), static_cast<std::streamsize>(size))) {
    throw Error(ErrorCode::io, path + ": cannot read model file");
  }
  json document = parse_document(std::span<const std::uint8_t>(bytes.get(), static_cast<std::size_t>(size)),
                                 ends_with_cbor(path) ? ModelEncoding::cbor : ModelEncoding::json, path);
  bytes.reset();
  return std::make_shared<const Model>(model_from_document(std::move(document), path, options));
}

}  // namespace gpcomp::runtime
