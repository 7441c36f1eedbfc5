// Reading a ROS 2 bag of JointState messages: the storage alone (read_bag) and the whole way to
// gp-residual's table (read_joint_state_log: read, CDR decode, joints by name, columns). The bag
// is the file named by GPCOMP_BENCH_BAG; tools/bench/bag_read.sh writes one of 100,000 messages of
// 7 joints with an independent writer (npm's @mcap/core) and runs this. Reports messages/s.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <string>

#include "gpcomp/bag/bag.hpp"
#include "gpcomp/bag/joint_state_log.hpp"

namespace {

const char* bag_path() { return std::getenv("GPCOMP_BENCH_BAG"); }

void BM_ReadBag(benchmark::State& state) {
  if (bag_path() == nullptr) return state.SkipWithError("set GPCOMP_BENCH_BAG to a bag (tools/bench/bag_read.sh makes one)");
  std::size_t messages = 0;
  for (auto _ : state) {
    const gpcomp::bag::BagMessages bag = gpcomp::bag::read_bag(bag_path(), {"/joint_states"});
    messages = bag.messages.size();
    benchmark::DoNotOptimize(bag.data.data());
  }
  state.counters["messages"] = static_cast<double>(messages);
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * messages));
}
BENCHMARK(BM_ReadBag)->Unit(benchmark::kMillisecond);

void BM_ReadJointStateLog(benchmark::State& state) {
  if (bag_path() == nullptr) return state.SkipWithError("set GPCOMP_BENCH_BAG to a bag (tools/bench/bag_read.sh makes one)");
  Eigen::Index rows = 0;
  for (auto _ : state) {
    const gpcomp::bag::JointStateLog log = gpcomp::bag::read_joint_state_log(bag_path(), gpcomp::bag::JointStateLogOptions{});
    rows = log.table.rows();
    benchmark::DoNotOptimize(log.table.values.data());
  }
  state.counters["rows"] = static_cast<double>(rows);
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * rows);
}
BENCHMARK(BM_ReadJointStateLog)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
