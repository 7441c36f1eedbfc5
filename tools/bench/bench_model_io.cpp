// Loading a model file: an exact model of 2000 rows, 6 inputs and 2 outputs with their Cholesky
// factors (about 4 million doubles, 32 MB raw), written once as JSON and as CBOR, then read back
// by gpcomp::runtime::load_model (parse, checksum, validation). Counters: the file's size and its ratio to
// the raw doubles.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <random>
#include <string>

#include "gpcomp/runtime/model_io.hpp"

namespace {

constexpr Eigen::Index kRows = 2000, kInputs = 6;

gpcomp::runtime::Model make_model() {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> normal;
  const auto random = [&] { return normal(rng); };
  gpcomp::runtime::Model model;
  for (Eigen::Index k = 0; k < kInputs; ++k) model.input_names.push_back(std::string("x").append(std::to_string(k)));
  model.input_standardization.mean = Eigen::VectorXd::Zero(kInputs);
  model.input_standardization.scale = Eigen::VectorXd::Ones(kInputs);
  model.training_inputs = Eigen::MatrixXd::NullaryExpr(kRows, kInputs, random);
  for (const char* name : {"residual1", "residual2"}) {
    gpcomp::runtime::OutputModel out;
    out.name = name;
    out.kernel = gpcomp::runtime::Kernel::parse("se_ard", static_cast<int>(kInputs));
    out.log_parameters = Eigen::VectorXd::Zero(kInputs + 2);
    out.alpha = Eigen::VectorXd::NullaryExpr(kRows, random);
    out.cholesky = Eigen::MatrixXd::NullaryExpr(kRows, kRows, random).triangularView<Eigen::Lower>();
    out.cholesky.diagonal() = out.cholesky.diagonal().cwiseAbs().array() + 1.0;
    model.outputs.push_back(out);
  }
  return model;
}

const std::string& model_file(const std::string& extension) {
  static const gpcomp::runtime::Model model = make_model();
  static std::string json_path, cbor_path;
  std::string& path = extension == ".cbor" ? cbor_path : json_path;
  if (path.empty()) {
    std::string name = "gpcomp_bench_model";  // append(): GCC 12 warns falsely (-Wrestrict) on operator+
    name.append(extension);
    path = (std::filesystem::temp_directory_path() / name).string();
    gpcomp::runtime::save_model(model, path);
  }
  return path;
}

void load(benchmark::State& state, const std::string& extension) {
  const std::string& path = model_file(extension);
  for (auto _ : state) benchmark::DoNotOptimize(gpcomp::runtime::load_model(path));
  const double raw = 8.0 * static_cast<double>(kRows * kInputs + 2 * (kRows + kRows * (kRows + 1) / 2));
  const double size = static_cast<double>(std::filesystem::file_size(path));
  state.counters["file_MB"] = size / 1e6;
  state.counters["size_over_raw"] = size / raw;
}

void BM_LoadJson(benchmark::State& state) { load(state, ".json"); }
void BM_LoadCbor(benchmark::State& state) { load(state, ".cbor"); }
BENCHMARK(BM_LoadJson)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_LoadCbor)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
