// Throughput of read_csv_columns on a robot-log-sized file: 1,000,000 rows x 10 numeric columns
// (about 100 MB), all columns requested. The file is written once, deterministically, to the
// system temp directory and removed at exit. Reports rows/s and bytes/s.
#include <benchmark/benchmark.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "gpcomp/table/csv.hpp"

namespace {

constexpr int kRows = 1'000'000;
constexpr int kColumns = 10;

// Values i*0.001 + j printed with 8 significant digits, like a logger would.
class LogFile {
 public:
  LogFile() : path_((std::filesystem::temp_directory_path() / "gpcomp_bench_csv_1M_x10.csv").string()) {
    std::FILE* file = std::fopen(path_.c_str(), "w");
    if (file == nullptr) throw std::runtime_error("cannot write " + path_);
    for (int j = 0; j < kColumns; ++j) std::fprintf(file, "%sc%d", j ? "," : "", j);
    std::fputc('\n', file);
    for (int i = 0; i < kRows; ++i) {
      for (int j = 0; j < kColumns; ++j) std::fprintf(file, "%s%.8g", j ? "," : "", i * 0.001 + j);
      std::fputc('\n', file);
    }
    std::fclose(file);
    for (int j = 0; j < kColumns; ++j) names_.push_back(std::string("c").append(std::to_string(j)));
  }
  ~LogFile() { std::filesystem::remove(path_); }
  LogFile(const LogFile&) = delete;
  LogFile& operator=(const LogFile&) = delete;

  const std::string& path() const { return path_; }
  const std::vector<std::string>& names() const { return names_; }

 private:
  std::string path_;
  std::vector<std::string> names_;
};

const LogFile& log_file() {
  static const LogFile file;  // written on first use, so `--benchmark_list_tests` stays instant
  return file;
}

void BM_ReadCsvColumns_1Mx10(benchmark::State& state) {
  const LogFile& file = log_file();
  const auto bytes = static_cast<std::int64_t>(std::filesystem::file_size(file.path()));
  for (auto _ : state) {
    gpcomp::table::CsvColumns columns = gpcomp::table::read_csv_columns(file.path(), file.names());
    benchmark::DoNotOptimize(columns.values.data());
    if (columns.values.rows() != kRows) state.SkipWithError("wrong row count");
  }
  state.counters["rows/s"] = benchmark::Counter(static_cast<double>(kRows) * state.iterations(),
                                                benchmark::Counter::kIsRate);
  state.SetBytesProcessed(bytes * state.iterations());
}
BENCHMARK(BM_ReadCsvColumns_1Mx10)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);

}  // namespace

BENCHMARK_MAIN();
