// The frozen model file: exact round trips (JSON and CBOR), and rejection of damaged files.
#include <cmath>
#include <cstring>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <random>
#include <span>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "gpcomp/train/dataset.hpp"
#include "gpcomp/train/fit.hpp"
#include "gpcomp/runtime/base64.hpp"
#include "gpcomp/runtime/error.hpp"
#include "gpcomp/runtime/model_io.hpp"
#include "gpcomp/runtime/predictor.hpp"
#include "gpcomp/runtime/sha256.hpp"

namespace {

using gpcomp::Error;
using gpcomp::ErrorCode;
namespace fs = std::filesystem;

gpcomp::runtime::Model fitted_model(bool keep_variance = true,
                           gpcomp::runtime::ModelMethod method = gpcomp::runtime::ModelMethod::exact) {
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::MatrixXd x(30, 3), y(30, 2);
  for (int i = 0; i < 30; ++i) {
    for (int k = 0; k < 3; ++k) x(i, k) = u(rng) * (k + 1);
    y(i, 0) = std::sin(x(i, 0)) + 0.1 * x(i, 2) + 0.01 * u(rng);
    y(i, 1) = x(i, 1) * x(i, 0) + 0.01 * u(rng);
  }
  gpcomp::train::FitOptions options;
  options.kernel = "matern52_ard + linear";
  options.keep_variance = keep_variance;
  options.method = method;
  options.inducing = 12;
  return gpcomp::train::fit_gp(gpcomp::train::make_dataset(x, y, {"q", "dq", "ddq"}, {"r1", "r2"}), options).model;
}

class ModelFile : public ::testing::Test {
 protected:
  void SetUp() override {
    directory_ = fs::temp_directory_path() / ("gpcomp_model_io_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + "_" +
                                              ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(directory_);
    fs::create_directories(directory_);
  }
  void TearDown() override { fs::remove_all(directory_); }
  std::string path(const std::string& name) const { return (directory_ / name).string(); }

  static std::string read(const std::string& p) {
    std::ifstream in(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  }
  static void write(const std::string& p, const std::string& bytes) {
    std::ofstream out(p, std::ios::binary | std::ios::trunc);
    out << bytes;
  }
  static std::string load_error(const std::string& p, ErrorCode expected) {
    try {
      gpcomp::runtime::load_model(p);
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), expected) << e.what();
      return e.what();
    }
    ADD_FAILURE() << p << " loaded";
    return {};
  }

  fs::path directory_;
};

void expect_identical_predictions(const gpcomp::runtime::Model& a, const gpcomp::runtime::Model& b) {
  gpcomp::runtime::Predictor pa(std::make_shared<const gpcomp::runtime::Model>(a)), pb(std::make_shared<const gpcomp::runtime::Model>(b));
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  for (int t = 0; t < 50; ++t) {
    const double x[3] = {u(rng), u(rng), u(rng)};
    double ma[2], mb[2], va[2], vb[2];
    ASSERT_EQ(pa.predict(x, ma, va), gpcomp::runtime::PredictStatus::ok);
    ASSERT_EQ(pb.predict(x, mb, vb), gpcomp::runtime::PredictStatus::ok);
    for (int o = 0; o < 2; ++o) {
      EXPECT_EQ(ma[o], mb[o]);  // bit for bit
      EXPECT_EQ(va[o], vb[o]);
    }
  }
}

TEST_F(ModelFile, JsonAndCborRoundTripsPredictExactlyTheSame) {
  const gpcomp::runtime::Model model = fitted_model();
  for (const char* name : {"model.json", "model.cbor"}) {
    gpcomp::runtime::save_model(model, path(name));
    const auto loaded = gpcomp::runtime::load_model(path(name));
    EXPECT_EQ(loaded->input_names, model.input_names);
    ASSERT_EQ(loaded->outputs.size(), 2u);
    EXPECT_EQ(loaded->outputs[1].name, "r2");
    EXPECT_EQ(loaded->outputs[0].kernel.spec(), "matern52_ard + linear");
    EXPECT_TRUE((loaded->training_inputs.array() == model.training_inputs.array()).all());
    EXPECT_TRUE((loaded->outputs[0].cholesky.array() == model.outputs[0].cholesky.array()).all());
    expect_identical_predictions(model, *loaded);
  }
  const std::string text = read(path("model.json"));
  EXPECT_NE(text.find("\"format\": \"gpcomp-model\""), std::string::npos);
  EXPECT_NE(text.find("\"version\": 3"), std::string::npos);
  EXPECT_NE(text.find("\"f64le_base64\": \"", text.find("\"alpha\"")), std::string::npos);
  EXPECT_NE(text.find("\"method\": \"exact\""), std::string::npos);
}

// Recomputes the checksum of a document edited in memory (as a writer of the format would).
void with_fresh_checksum(nlohmann::json& document) {
  document.erase("checksum");
  const std::vector<std::uint8_t> cbor = nlohmann::json::to_cbor(document);
  document["checksum"] = {{"algorithm", "sha256"},
                          {"value", gpcomp::runtime::sha256_hex(std::span<const std::uint8_t>(cbor.data(), cbor.size()))}};
}

// Every blob of little-endian doubles as an array of numbers: the form of versions 1 and 2.
void blobs_to_numbers(nlohmann::json& value) {
  if (value.is_binary()) {
    const std::vector<std::uint8_t>& bytes = value.get_binary();
    std::vector<double> numbers(bytes.size() / 8);
    if (!bytes.empty()) std::memcpy(numbers.data(), bytes.data(), bytes.size());  // little-endian test machines
    value = numbers;
  } else if (value.is_array() || value.is_object()) {
    for (auto& item : value) blobs_to_numbers(item);
  }
}

// Version 2 files (arrays as numbers) still load and predict what the model did.
TEST_F(ModelFile, VersionTwoFilesStillLoad) {
  const gpcomp::runtime::Model model = fitted_model(true, gpcomp::runtime::ModelMethod::vfe);
  nlohmann::json document = gpcomp::runtime::model_to_json(model);
  blobs_to_numbers(document);
  document["version"] = 2;
  with_fresh_checksum(document);
  write(path("v2.json"), document.dump(1));
  const auto loaded = gpcomp::runtime::load_model(path("v2.json"));
  EXPECT_EQ(loaded->method, gpcomp::runtime::ModelMethod::vfe);
  expect_identical_predictions(model, *loaded);
}

// The large arrays are binary: CBOR within 1.1x the raw doubles, JSON within base64's 4/3, and
// the JSON file and its CBOR twin carry the same checksum.
TEST_F(ModelFile, LargeArraysAreStoredAsBinary) {
  const Eigen::Index n = 400, d = 3;
  std::mt19937_64 rng(5);
  std::normal_distribution<double> normal;
  gpcomp::runtime::Model model;
  for (Eigen::Index k = 0; k < d; ++k) model.input_names.push_back("x" + std::to_string(k));
  model.input_standardization.mean = Eigen::VectorXd::Zero(d);
  model.input_standardization.scale = Eigen::VectorXd::Ones(d);
  model.training_inputs = Eigen::MatrixXd::NullaryExpr(n, d, [&] { return normal(rng); });
  for (const char* name : {"r1", "r2"}) {
    gpcomp::runtime::OutputModel out;
    out.name = name;
    out.kernel = gpcomp::runtime::Kernel::parse("se_ard", static_cast<int>(d));
    out.log_parameters = Eigen::VectorXd::Zero(d + 2);
    out.alpha = Eigen::VectorXd::NullaryExpr(n, [&] { return normal(rng); });
    out.cholesky = Eigen::MatrixXd::NullaryExpr(n, n, [&] { return normal(rng); }).triangularView<Eigen::Lower>();
    out.cholesky.diagonal() = out.cholesky.diagonal().cwiseAbs().array() + 1.0;
    model.outputs.push_back(out);
  }
  const double raw = 8.0 * static_cast<double>(n * d + 2 * (n + n * (n + 1) / 2));
  gpcomp::runtime::save_model(model, path("big.cbor"));
  gpcomp::runtime::save_model(model, path("big.json"));
  EXPECT_LE(static_cast<double>(fs::file_size(path("big.cbor"))), 1.1 * raw);
  EXPECT_LE(static_cast<double>(fs::file_size(path("big.json"))), 4.0 / 3.0 * raw + 8192.0);
  const auto from_json = gpcomp::runtime::load_model(path("big.json"));
  const auto from_cbor = gpcomp::runtime::load_model(path("big.cbor"));
  EXPECT_TRUE((from_json->outputs[1].cholesky.array() == model.outputs[1].cholesky.array()).all());
  EXPECT_TRUE((from_cbor->outputs[1].cholesky.array() == model.outputs[1].cholesky.array()).all());
  EXPECT_TRUE((from_cbor->training_inputs.array() == model.training_inputs.array()).all());
  const auto checksum = [](const nlohmann::json& document) { return document.at("checksum").at("value"); };
  EXPECT_EQ(checksum(nlohmann::json::parse(read(path("big.json")))), checksum(nlohmann::json::from_cbor(read(path("big.cbor")))));
}

TEST_F(ModelFile, BadBase64NamesTheMember) {
  gpcomp::runtime::save_model(fitted_model(), path("good.json"));
  std::string text = read(path("good.json"));
  const std::size_t at = text.find("\"f64le_base64\": \"", text.find("\"alpha\"")) + 20;
  text[at] = '*';
  write(path("bad.json"), text);
  EXPECT_NE(load_error(path("bad.json"), ErrorCode::bad_model).find("outputs[0].alpha.f64le_base64 is not valid base64"),
            std::string::npos);
}

TEST(Base64, MatchesTheRfcVectorsAndRejectsNonCanonicalText) {
  const auto bytes = [](std::string_view s) { return std::vector<std::uint8_t>(s.begin(), s.end()); };
  const std::vector<std::pair<std::string, std::string>> vectors{
      {"", ""}, {"f", "Zg=="}, {"fo", "Zm8="}, {"foo", "Zm9v"}, {"foob", "Zm9vYg=="}, {"fooba", "Zm9vYmE="},
      {"foobar", "Zm9vYmFy"}};
  for (const auto& [plain, encoded] : vectors) {
    EXPECT_EQ(gpcomp::runtime::base64_encode(bytes(plain)), encoded);
    const auto decoded = gpcomp::runtime::base64_decode(encoded);
    ASSERT_TRUE(decoded.has_value()) << encoded;
    EXPECT_EQ(*decoded, bytes(plain));
  }
  std::vector<std::uint8_t> all(256);
  for (int i = 0; i < 256; ++i) all[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(i);
  EXPECT_EQ(gpcomp::runtime::base64_decode(gpcomp::runtime::base64_encode(all)), all);
  for (const char* bad : {"Zg=", "Zh==", "Zm9=v", "Z===", "Zm 9", "Zm9v=", "====", "Zm9*"}) {
    EXPECT_FALSE(gpcomp::runtime::base64_decode(bad).has_value()) << bad;
  }
}

// A version 1 file (before sparse models: no "method") still loads, as an exact model.
TEST_F(ModelFile, VersionOneFilesStillLoad) {
  const gpcomp::runtime::Model model = fitted_model();
  nlohmann::json document = gpcomp::runtime::model_to_json(model);
  blobs_to_numbers(document);
  document.erase("checksum");
  document.erase("method");
  document["version"] = 1;
  const std::vector<std::uint8_t> cbor = nlohmann::json::to_cbor(document);
  document["checksum"] = {{"algorithm", "sha256"},
                          {"value", gpcomp::runtime::sha256_hex(std::span<const std::uint8_t>(cbor.data(), cbor.size()))}};
  write(path("v1.json"), document.dump(1));
  const auto loaded = gpcomp::runtime::load_model(path("v1.json"));
  EXPECT_EQ(loaded->method, gpcomp::runtime::ModelMethod::exact);
  expect_identical_predictions(model, *loaded);
}

// Sparse models carry their method, inducing inputs and both factors, and no training inputs.
TEST_F(ModelFile, SparseModelsRoundTrip) {
  for (const auto method : {gpcomp::runtime::ModelMethod::vfe, gpcomp::runtime::ModelMethod::fitc,
                            gpcomp::runtime::ModelMethod::sod}) {
    const gpcomp::runtime::Model model = fitted_model(true, method);
    const std::string name = gpcomp::runtime::method_name(method);
    SCOPED_TRACE(name);
    for (const std::string& file : {name + ".json", name + ".cbor"}) {
      gpcomp::runtime::save_model(model, path(file));
      const auto loaded = gpcomp::runtime::load_model(path(file));
      EXPECT_EQ(loaded->method, method);
      ASSERT_TRUE(loaded->has_variance());
      if (method == gpcomp::runtime::ModelMethod::sod) {
        EXPECT_EQ(loaded->training_rows(), 12);
      } else {
        EXPECT_EQ(loaded->training_rows(), 0);
        EXPECT_EQ(loaded->outputs[1].inducing_inputs.rows(), 12);
        EXPECT_TRUE((loaded->outputs[1].posterior_cholesky.array() == model.outputs[1].posterior_cholesky.array()).all());
      }
      expect_identical_predictions(model, *loaded);
    }
  }
  // The shape checks know the method: a vfe model whose output lost its inducing inputs.
  gpcomp::runtime::Model broken = fitted_model(true, gpcomp::runtime::ModelMethod::vfe);
  broken.outputs[0].inducing_inputs.resize(0, 3);
  try {
    gpcomp::runtime::validate_model(broken);
    ADD_FAILURE() << "validate_model accepted a vfe output without inducing inputs";
  } catch (const gpcomp::Error& e) {
    EXPECT_NE(std::string(e.what()).find("needs inducing inputs"), std::string::npos) << e.what();
  }
}

TEST_F(ModelFile, WithoutVarianceTheFactorIsOmitted) {
  const gpcomp::runtime::Model model = fitted_model(false);
  gpcomp::runtime::save_model(model, path("mean_only.json"));
  const auto loaded = gpcomp::runtime::load_model(path("mean_only.json"));
  EXPECT_FALSE(loaded->has_variance());
  gpcomp::runtime::Predictor predictor(loaded);
  const double x[3] = {0.1, 0.2, 0.3};
  double mean[2], variance[2];
  EXPECT_EQ(predictor.predict(x, mean, nullptr), gpcomp::runtime::PredictStatus::ok);
  EXPECT_EQ(predictor.predict(x, mean, variance), gpcomp::runtime::PredictStatus::no_variance);
  EXPECT_LT(fs::file_size(path("mean_only.json")), 20000u);
}

TEST_F(ModelFile, DamagedFilesAreRejected) {
  gpcomp::runtime::save_model(fitted_model(), path("good.json"));
  gpcomp::runtime::save_model(fitted_model(), path("good.cbor"));
  const std::string json_text = read(path("good.json"));
  const std::string cbor = read(path("good.cbor"));

  write(path("truncated.json"), json_text.substr(0, json_text.size() / 2));
  EXPECT_NE(load_error(path("truncated.json"), ErrorCode::bad_model).find("not a valid JSON"), std::string::npos);
  write(path("truncated.cbor"), cbor.substr(0, cbor.size() - 100));
  load_error(path("truncated.cbor"), ErrorCode::bad_model);

  std::string wrong_version = json_text;
  wrong_version.replace(wrong_version.find("\"version\": 3"), 12, "\"version\": 6");
  write(path("v6.json"), wrong_version);
  EXPECT_NE(load_error(path("v6.json"), ErrorCode::bad_model).find("unsupported model version 6 (this build reads versions 1 to 5)"),
            std::string::npos);

  // One changed character of alpha's bytes, and one flipped bit in the CBOR payload.
  std::string edited = json_text;
  const std::size_t at = edited.find("\"f64le_base64\": \"", edited.find("\"alpha\"")) + 20;
  edited[at] = edited[at] == 'A' ? 'B' : 'A';
  write(path("edited.json"), edited);
  EXPECT_NE(load_error(path("edited.json"), ErrorCode::bad_model).find("checksum mismatch"), std::string::npos);
  std::string flipped = cbor;
  flipped[flipped.size() / 2] = static_cast<char>(flipped[flipped.size() / 2] ^ 0x04);
  write(path("flipped.cbor"), flipped);
  load_error(path("flipped.cbor"), ErrorCode::bad_model);

  write(path("other.json"), "{\"format\": \"something-else\", \"version\": 1}");
  EXPECT_NE(load_error(path("other.json"), ErrorCode::bad_model).find("not a gpcomp model"), std::string::npos);
  write(path("empty.json"), "");
  load_error(path("empty.json"), ErrorCode::bad_model);
  load_error(path("missing.json"), ErrorCode::file_not_found);
}

TEST_F(ModelFile, ShapeErrorsAreCaughtEvenWithAValidChecksum) {
  // Rewrite a model with a wrong-length alpha and a fresh checksum: validation still refuses it.
  // Both forms of an array: a blob of 29 doubles, and (as version 2 wrote) 29 numbers.
  std::vector<std::pair<nlohmann::json, std::string>> short_alphas{
      {nlohmann::json::binary(std::vector<std::uint8_t>(8 * 29)),
       "crafted: outputs[0].alpha holds 232 bytes, expected 30 doubles (240 bytes)"},
      {nlohmann::json(std::vector<double>(29, 0.5)), "crafted: outputs[0].alpha has 29 entries, expected 30"}};
  std::vector<double> with_nan(30, 0.5);
  with_nan[3] = std::numeric_limits<double>::quiet_NaN();
  std::vector<std::uint8_t> nan_bytes(8 * with_nan.size());
  std::memcpy(nan_bytes.data(), with_nan.data(), nan_bytes.size());  // little-endian test machines
  short_alphas.push_back({nlohmann::json::binary(nan_bytes), "crafted: outputs[0].alpha[3] is not finite"});
  for (const auto& [alpha, message] : short_alphas) {
    nlohmann::json document = gpcomp::runtime::model_to_json(fitted_model());
    document["outputs"][0]["alpha"] = alpha;
    with_fresh_checksum(document);
    try {
      gpcomp::runtime::model_from_json(document, "crafted");
      ADD_FAILURE() << "accepted";
    } catch (const Error& e) {
      EXPECT_EQ(std::string(e.what()), message);
    }
  }
}

TEST_F(ModelFile, AFailedSaveLeavesNoFileAndKeepsTheOldOne) {
  const gpcomp::runtime::Model model = fitted_model();
  EXPECT_THROW(gpcomp::runtime::save_model(model, path("no/such/dir/model.json")), Error);
  EXPECT_FALSE(fs::exists(path("no")));

  gpcomp::runtime::save_model(model, path("keep.json"));
  const std::string before = read(path("keep.json"));
  gpcomp::runtime::Model broken = model;
  broken.outputs[0].alpha[3] = std::nan("");
  EXPECT_THROW(gpcomp::runtime::save_model(broken, path("keep.json")), Error);
  EXPECT_EQ(read(path("keep.json")), before);
  for (const auto& entry : fs::directory_iterator(directory_)) {
    EXPECT_EQ(entry.path().filename().string().find(".tmp"), std::string::npos) << entry.path();
  }
}

// Provenance is a plain struct that fit_gp fills once and the model file carries whole.
TEST_F(ModelFile, ProvenanceRoundTrips) {
  gpcomp::runtime::Model model = fitted_model(true, gpcomp::runtime::ModelMethod::vfe);
  gpcomp::runtime::Provenance& p = model.provenance;
  EXPECT_EQ(p.kernel, "matern52_ard + linear");
  EXPECT_EQ(p.objective, "lml");
  EXPECT_EQ(p.dataset.rows, 30);
  EXPECT_EQ(p.dataset.inputs, (std::vector<std::string>{"q", "dq", "ddq"}));
  EXPECT_EQ(p.inducing.count, 12);
  EXPECT_EQ(p.inducing.initialisation, "kmeans++");
  EXPECT_EQ(p.subset.rows, 0);
  ASSERT_EQ(p.outputs.size(), 2u);
  EXPECT_TRUE(std::isnan(p.outputs[0].loo_log_probability));  // no LOO for sparse GPs
  EXPECT_FALSE(p.fitted_at.empty());
  // What a tool adds.
  p.tool = "gp-cv test";
  p.command_line = "gp-cv --export-best x.json";
  p.dataset.sha256 = "abc";
  p.cross_validation = {5, "blocked", -1.5, 0.25};
  for (const std::string file : {"p.json", "p.cbor"}) {
    gpcomp::runtime::save_model(model, path(file));
    const gpcomp::runtime::Provenance q = gpcomp::runtime::load_model(path(file))->provenance;
    EXPECT_EQ(q.tool, p.tool);
    EXPECT_EQ(q.command_line, p.command_line);
    EXPECT_EQ(q.fitted_at, p.fitted_at);
    EXPECT_EQ(q.kernel, p.kernel);
    EXPECT_EQ(q.optimizer, p.optimizer);
    EXPECT_EQ(q.restarts, p.restarts);
    EXPECT_EQ(q.seed, p.seed);
    EXPECT_EQ(q.dataset.sha256, "abc");
    EXPECT_EQ(q.dataset.rows, 30);
    EXPECT_EQ(q.dataset.outputs, p.dataset.outputs);
    EXPECT_EQ(q.inducing.count, 12);
    EXPECT_EQ(q.inducing.optimized, false);
    EXPECT_EQ(q.cross_validation.folds, 5);
    EXPECT_EQ(q.cross_validation.scheme, "blocked");
    EXPECT_EQ(q.cross_validation.cv_msll, -1.5);
    ASSERT_EQ(q.outputs.size(), 2u);
    EXPECT_EQ(q.outputs[1].name, "r2");
    EXPECT_EQ(q.outputs[1].log_marginal_likelihood, p.outputs[1].log_marginal_likelihood);
    EXPECT_EQ(q.outputs[1].best_start, p.outputs[1].best_start);
    EXPECT_TRUE(std::isnan(q.outputs[1].loo_log_probability));  // null in the file
  }
}

// A version 1 file with free-form provenance (tests/data) loads: method exact (the enum), the
// provenance members it knows, the others skipped.
TEST(ModelFileV1, FreeFormProvenanceLoads) {
  const auto model = gpcomp::runtime::load_model(std::string(GPCOMP_TEST_DATA_DIR) + "/c_api_model.json");
  EXPECT_EQ(model->method, gpcomp::runtime::ModelMethod::exact);
  EXPECT_FALSE(model->sparse());
  EXPECT_EQ(model->provenance.tool, "bench_predict --write-fixture");
  EXPECT_EQ(model->provenance.dataset.rows, 0);  // its "rows" is not under "dataset"
}

std::string sha256_of(std::string_view text, gpcomp::runtime::Sha256::Implementation implementation) {
  gpcomp::runtime::Sha256 hasher(implementation);
  hasher.update(text);
  return hasher.hex_digest();
}

class Sha256Known : public ::testing::TestWithParam<gpcomp::runtime::Sha256::Implementation> {};

TEST_P(Sha256Known, KnownAnswers) {
  // FIPS 180-4 examples, through the SHA extensions where the CPU has them and the plain rounds.
  const auto implementation = GetParam();
  EXPECT_EQ(sha256_of("", implementation), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(sha256_of("abc", implementation), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(sha256_of("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq", implementation),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  // Fed in uneven pieces, a million 'a's.
  gpcomp::runtime::Sha256 hasher(implementation);
  const std::string piece(977, 'a');
  std::size_t fed = 0;
  while (fed + piece.size() <= 1000000) {
    hasher.update(piece);
    fed += piece.size();
  }
  hasher.update(std::string(1000000 - fed, 'a'));
  EXPECT_EQ(hasher.hex_digest(), "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

INSTANTIATE_TEST_SUITE_P(Sha256, Sha256Known,
                         ::testing::Values(gpcomp::runtime::Sha256::Implementation::fastest, gpcomp::runtime::Sha256::Implementation::portable));

TEST(Sha256, FastestAndPortableAgreeOnRandomBytesOfEveryLengthMod64) {
  std::mt19937_64 rng(11);
  std::string bytes(70000, '\0');
  for (char& c : bytes) c = static_cast<char>(rng() & 0xff);
  for (std::size_t length : {0, 1, 55, 56, 63, 64, 65, 119, 127, 128, 129, 4096, 65537, 70000}) {
    const std::string_view part(bytes.data(), length);
    EXPECT_EQ(sha256_of(part, gpcomp::runtime::Sha256::Implementation::fastest), sha256_of(part, gpcomp::runtime::Sha256::Implementation::portable))
        << length << " bytes";
  }
}

}  // namespace
