// A small deterministic parallel loop for the trainer's O(N^2) passes.
//
// Work is cut into a fixed number of chunks that does not depend on the thread count, and each
// chunk writes its own partial result, so sums reduced in chunk order are bit-identical whatever
// the number of threads.
#pragma once

#include <algorithm>
#include <atomic>
#include <thread>
#include <vector>

#include "gpcomp/train/threads.hpp"

namespace gpcomp::train::detail {

using gpcomp::train::resolve_threads;

// Calls body(chunk) for chunk = 0 .. chunks-1 on up to `threads` threads.
template <class Body>
void parallel_chunks(int chunks, int threads, Body&& body) {
  threads = std::min(resolve_threads(threads), chunks);
  if (threads <= 1) {
    for (int c = 0; c < chunks; ++c) body(c);
    return;
  }
  std::atomic<int> next{0};
  auto worker = [&] {
    for (int c = next.fetch_add(1); c < chunks; c = next.fetch_add(1)) body(c);
  };
  std::vector<std::thread> pool;
  pool.reserve(threads - 1);
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
}

// As parallel_chunks, with the index of the thread running the chunk (0 .. threads-1), for
// per-thread scratch memory. Returns the number of threads used.
template <class Body>
int parallel_chunks_with_thread(int chunks, int threads, Body&& body) {
  threads = std::max(1, std::min(resolve_threads(threads), chunks));
  if (threads == 1) {
    for (int c = 0; c < chunks; ++c) body(c, 0);
    return 1;
  }
  std::atomic<int> next{0};
  auto worker = [&](int thread) {
    for (int c = next.fetch_add(1); c < chunks; c = next.fetch_add(1)) body(c, thread);
  };
  std::vector<std::thread> pool;
  pool.reserve(threads - 1);
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker, t);
  worker(0);
  for (auto& t : pool) t.join();
  return threads;
}

// Splits the columns 0..n-1 of a lower-triangular pass (column j costs n - j) into `chunks`
// ranges of about equal work. Returns chunks + 1 boundaries.
inline std::vector<long> triangular_column_ranges(long n, int chunks) {
  std::vector<long> bounds(chunks + 1, n);
  bounds[0] = 0;
  const double total = 0.5 * static_cast<double>(n) * static_cast<double>(n + 1);
  long j = 0;
  double done = 0.0;
  for (int c = 1; c < chunks; ++c) {
    const double target = total * c / chunks;
    while (j < n && done + static_cast<double>(n - j) <= target) {
      done += static_cast<double>(n - j);
      ++j;
    }
    bounds[c] = j;
  }
  return bounds;
}

}  // namespace gpcomp::train::detail
