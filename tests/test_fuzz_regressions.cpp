// Inputs that crashed a parser, found by the fuzz targets (fuzz/) or while writing them, each
// now refused with a gpcomp::Error; and model files that pass their checksum but are
// inconsistent, refused with a message naming the member. The base models are the committed
// fuzz seeds (fuzz/seeds/fuzz_model_cbor/), so these tests also check that the seeds load.
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <span>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "gpcomp/options/parameter_values.hpp"
#include "gpcomp/runtime/error.hpp"
#include "gpcomp/runtime/kernel.hpp"
#include "gpcomp/runtime/model_io.hpp"
#include "gpcomp/runtime/sha256.hpp"
#include "test_support.hpp"

namespace {

using gpcomp::Error;
using gpcomp::ErrorCode;
using gpcomp::test_support::contains;
using gpcomp::test_support::error_message;
using nlohmann::json;

std::vector<std::uint8_t> seed_bytes(const std::string& name) {
  const std::string path = std::string(GPCOMP_SOURCE_DIR) + "/fuzz/seeds/fuzz_model_cbor/" + name;
  std::ifstream in(path, std::ios::binary);
  EXPECT_TRUE(in) << path;
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

json seed_document(const std::string& name) { return json::from_cbor(seed_bytes(name)); }

void with_fresh_checksum(json& document) {
  document.erase("checksum");
  const std::vector<std::uint8_t> cbor = json::to_cbor(document);
  document["checksum"] = {{"algorithm", "sha256"}, {"value", gpcomp::runtime::sha256_hex(std::span<const std::uint8_t>(cbor))}};
}

// The message of loading `document` once its checksum is made to match: what a crafted file gets.
std::string crafted_error(json document) {
  with_fresh_checksum(document);
  return error_message([&] { gpcomp::runtime::model_from_json(document, "crafted"); }, ErrorCode::bad_model);
}

json doubles(const std::vector<double>& values) {
  std::vector<std::uint8_t> bytes(8 * values.size());
  for (std::size_t i = 0; i < values.size(); ++i) std::memcpy(bytes.data() + 8 * i, &values[i], 8);  // little-endian machines
  return json::binary(std::move(bytes));
}

TEST(FuzzSeeds, LoadWithTheirChecksums) {
  for (const char* name : {"exact_v3.cbor", "sod_v3.cbor", "fitc_v3.cbor", "vfe_v3.cbor", "sod_v2.cbor"}) {
    const std::vector<std::uint8_t> bytes = seed_bytes(name);
    EXPECT_NO_THROW(gpcomp::runtime::model_from_bytes(bytes, gpcomp::runtime::ModelEncoding::cbor, name)) << name;
  }
}

// ModelLoadOptions::verify_checksum = false (fuzzing, tests) skips the comparison and lets the
// checksum be absent; every other check still runs.
TEST(ModelLoadOptions, WithoutChecksumVerificationEditedFilesLoadAndBadOnesStillFail) {
  json edited = seed_document("exact_v3.cbor");
  edited["outputs"][0]["target_mean"] = 7.5;
  gpcomp::runtime::ModelLoadOptions unchecked;
  unchecked.verify_checksum = false;
  EXPECT_TRUE(contains(error_message([&] { gpcomp::runtime::model_from_json(edited, "edited"); }, ErrorCode::bad_model),
                       "checksum mismatch"));
  EXPECT_EQ(gpcomp::runtime::model_from_json(edited, "edited", unchecked).outputs[0].target_mean, 7.5);
  edited.erase("checksum");
  EXPECT_TRUE(contains(error_message([&] { gpcomp::runtime::model_from_json(edited, "edited"); }, ErrorCode::bad_model),
                       "has no 'checksum'"));
  EXPECT_NO_THROW(gpcomp::runtime::model_from_json(edited, "edited", unchecked));
  edited["outputs"][0]["jitter"] = -1.0;
  EXPECT_EQ(error_message([&] { gpcomp::runtime::model_from_json(edited, "edited", unchecked); }, ErrorCode::bad_model),
            "edited: outputs[0].jitter is negative");
}

// rows x cols = 2^62 doubles, whose byte count 8 * 2^62 wraps to 0: an empty blob passed the size
// check, and allocating the matrix threw std::bad_alloc out of the loader.
// A CBOR text string that is not UTF-8 passes the parser; a check that printed it threw
// nlohmann's type_error out of the loader (fuzz_model_cbor at 90 s; the fuzzer's input).
TEST(FuzzRegression, TextThatIsNotUtf8IsABadModel) {
  const std::string path = std::string(GPCOMP_SOURCE_DIR) + "/fuzz/regressions/fuzz_model_cbor/string_not_utf8_type_error";
  std::ifstream in(path, std::ios::binary);
  ASSERT_TRUE(in) << path;
  const std::vector<std::uint8_t> bytes{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  gpcomp::runtime::ModelLoadOptions unchecked;
  unchecked.verify_checksum = false;
  const std::string message = error_message(
      [&] { gpcomp::runtime::model_from_bytes(bytes, gpcomp::runtime::ModelEncoding::cbor, "bad.cbor", unchecked); }, ErrorCode::bad_model);
  EXPECT_NE(message.find("bad.cbor"), std::string::npos) << message;
}

TEST(FuzzRegression, RowCountWhoseByteCountWrapsAroundIsRefused) {
  json document = seed_document("exact_v3.cbor");
  document["training_inputs"] = {{"rows", std::uint64_t{1} << 61}, {"cols", 2}, {"data", json::binary({})}};
  EXPECT_EQ(crafted_error(document),
            "crafted: training_inputs.data holds 0 bytes, expected 4611686018427387904 doubles (over 2^64 bytes)");
  document["training_inputs"]["rows"] = std::uint64_t{1} << 62;  // 2^63 doubles: not even an Eigen::Index
  EXPECT_EQ(crafted_error(document), "crafted: training_inputs.rows x cols is too large (4611686018427387904 x 2)");
  document["training_inputs"]["rows"] = std::uint64_t{1} << 63;
  EXPECT_EQ(crafted_error(document), "crafted: training_inputs.rows is too large");
}

// A million nested arrays: nlohmann-json's CBOR reader, and copying or encoding the document,
// recurse once per level and overflowed the stack.
TEST(FuzzRegression, DeeplyNestedModelFilesAreRefused) {
  const std::size_t depth = 1000000;
  const std::string text = R"({"format": "gpcomp-model", "version": 3, "x": )" + std::string(depth, '[') +
                           std::string(depth, ']') + "}";
  const std::vector<std::uint8_t> json_bytes(text.begin(), text.end());
  EXPECT_TRUE(contains(error_message([&] { gpcomp::runtime::model_from_bytes(json_bytes, gpcomp::runtime::ModelEncoding::json, "deep.json"); },
                                     ErrorCode::bad_model),
                       "deep.json: nested deeper than 64 levels"));
  std::vector<std::uint8_t> cbor_bytes(depth, 0x81);  // an array of one element, a million times
  cbor_bytes.push_back(0x01);
  EXPECT_TRUE(contains(error_message([&] { gpcomp::runtime::model_from_bytes(cbor_bytes, gpcomp::runtime::ModelEncoding::cbor, "deep.cbor"); },
                                     ErrorCode::bad_model),
                       "deep.cbor: nested deeper than 64 levels"));
  // 64 levels are still read (and then refused as not a model).
  const std::string shallow = std::string(64, '[') + std::string(64, ']');
  EXPECT_TRUE(contains(error_message([&] { gpcomp::runtime::model_from_bytes(std::vector<std::uint8_t>(shallow.begin(), shallow.end()),
                                                                    gpcomp::runtime::ModelEncoding::json, "shallow.json"); },
                                     ErrorCode::bad_model),
                       "top level is not an object"));
}

// A million '(': the recursive-descent parser overflowed the stack.
TEST(FuzzRegression, DeeplyNestedKernelSpecIsRefused) {
  const std::string deep = std::string(1000000, '(') + "se" + std::string(1000000, ')');
  EXPECT_TRUE(contains(error_message([&] { gpcomp::runtime::Kernel::parse(deep, 1); }, ErrorCode::bad_kernel_spec),
                       "parentheses nested too deep at position 65"));
  EXPECT_EQ(gpcomp::runtime::Kernel::parse(std::string(64, '(') + "se + linear" + std::string(64, ')'), 1).spec(), "se + linear");
  // The same spec inside a model file.
  json document = seed_document("exact_v3.cbor");
  document["outputs"][0]["kernel"] = deep.substr(999900, 200);  // 100 '(', "se", 98 ')'
  EXPECT_TRUE(contains(crafted_error(document), "crafted: outputs[0].kernel: kernel spec"));
}

// Many ARD terms over many inputs: the parser named every hyperparameter (d per term) before
// anything was checked, so a short spec could ask for gigabytes. Now at most 100000 in all.
TEST(FuzzRegression, KernelSpecsWithTooManyHyperparametersAreRefused) {
  std::string many = "se_ard";
  for (int t = 1; t < 200; ++t) many += " + se_ard";
  EXPECT_TRUE(contains(error_message([&] { gpcomp::runtime::Kernel::parse(many, 1000); }, ErrorCode::bad_kernel_spec),
                       "too many hyperparameters"));
  EXPECT_EQ(gpcomp::runtime::Kernel::parse(many, 10).parameter_count(), 200 * 11);  // small enough: parsed
}

// fuzz_fit_flags: a number beyond the range of a double in an --init JSON file made
// nlohmann-json throw out_of_range, which the parser did not catch (only parse_error).
TEST(FuzzRegression, InitJsonNumberOutOfRangeIsABadParameter) {
  const unsigned char found[] = {0x31, 0x31, 0x65, 0x37, 0x32, 0x37, 0x37, 0x31, 0x31, 0x39, 0xcd, 0x63, 0x4e,
                                 0x5c, 0x5c, 0x5c, 0x5c, 0x5c, 0x5c, 0x5c, 0x5c, 0x61, 0x73, 0x69, 0x67, 0x5f,
                                 0x76, 0x61, 0x72, 0x66, 0x66, 0xf0, 0x66, 0x69, 0x61, 0x6e, 0x10, 0x65, 0x37,
                                 0x32, 0x37, 0x37, 0x31, 0x31, 0x39, 0xcd, 0x63, 0x4e, 0x63, 0x4e};
  const std::string text(reinterpret_cast<const char*>(found), sizeof found);  // "11e7277119..."
  EXPECT_TRUE(contains(error_message([&] { gpcomp::options::parse_initial_values_json(text, "found.json"); }, ErrorCode::bad_parameter),
                       "FitSettings::init found.json: not valid JSON"));
  EXPECT_TRUE(contains(error_message([&] { gpcomp::options::parse_initial_values_json(R"({"noise_variance": 1e999})", "init.json"); },
                                     ErrorCode::bad_parameter),
                       "number overflow"));
  EXPECT_EQ(gpcomp::options::parse_initial_values_json(R"({"noise_variance": 0.5})", "init.json").at("noise_variance"), 0.5);
}

// Consistent in itself, checksum and all, but not a model: each refused naming the member.
TEST(ModelFileValues, InconsistentValuesWithAValidChecksumNameTheMember) {
  const json exact = seed_document("exact_v3.cbor");
  {
    json d = exact;
    d["inputs"] = json::array();
    EXPECT_EQ(crafted_error(d), "crafted: inputs is empty (a model needs at least one input)");
  }
  {
    json d = exact;
    d["input_standardization"]["scale"] = {2.0, 0.0};
    EXPECT_EQ(crafted_error(d), "crafted: input_standardization.scale[1] is not positive");
  }
  {
    json d = exact;
    d["training_inputs"] = {{"rows", 0}, {"cols", 2}, {"data", json::binary({})}};
    EXPECT_EQ(crafted_error(d), "crafted: training_inputs.rows is 0 (an exact model needs its training inputs)");
  }
  {
    json d = exact;
    d["outputs"][0]["target_scale"] = -3.0;
    EXPECT_EQ(crafted_error(d), "crafted: outputs[0].target_scale is not positive");
  }
  {
    json d = exact;
    d["outputs"][0]["jitter"] = -1e-9;
    EXPECT_EQ(crafted_error(d), "crafted: outputs[0].jitter is negative");
  }
  {
    json d = exact;
    d["outputs"][0]["cholesky"]["packed_lower"] = doubles({1.0, 0.25, 1.0, 0.0, -0.5, 0.0});
    EXPECT_EQ(crafted_error(d), "crafted: outputs[0].cholesky.packed_lower: diagonal entry 2 is not positive");
  }
  {
    json d = exact;
    d["outputs"][0]["cholesky"]["n"] = 2;
    EXPECT_EQ(crafted_error(d), "crafted: outputs[0].cholesky.n is 2, expected 3");
  }
  const json fitc = seed_document("fitc_v3.cbor");
  {
    json d = fitc;
    d["training_inputs"] = exact["training_inputs"];
    EXPECT_EQ(crafted_error(d), "crafted: training_inputs.rows is 3, but a fitc model stores inducing inputs instead (rows must be 0)");
  }
  {
    json d = fitc;
    d["outputs"][0]["inducing_inputs"] = {{"rows", 0}, {"cols", 2}, {"data", json::binary({})}};
    d["outputs"][0]["alpha"] = json::binary({});
    d["outputs"][0]["cholesky"] = nullptr;
    d["outputs"][0]["posterior_cholesky"] = nullptr;
    EXPECT_EQ(crafted_error(d), "crafted: outputs[0].inducing_inputs.rows is 0 (a fitc model needs inducing inputs)");
  }
  {
    json d = fitc;
    d["outputs"][0]["posterior_cholesky"] = nullptr;
    EXPECT_EQ(crafted_error(d), "crafted: outputs[0]: cholesky and posterior_cholesky must both be null or both be present");
  }
}

}  // namespace
