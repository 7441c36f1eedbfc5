// Slow-rate retraining behind a real-time loop: a background thread refits the hyperparameters on
// the points the loop hands it and publishes a new OnlineGp, which the loop swaps in with one
// atomic pointer exchange (OnlineExchange, online_exchange.hpp).
//
// The loop thread (real-time: no allocation, no free, no lock, no wait in any of its calls):
//   accept()        at the start of a step: if a new model was published, it becomes online()
//                   (exchange of an atomic pointer); the old one goes back to the background
//                   thread, which frees it
//   online()        the OnlineGp to predict with and add to in this step
//   offer(x, y)     hands the step's observation to the background thread through a bounded
//                   single-producer single-consumer queue of preallocated records; false (and
//                   counted in dropped()) when it is full
// The background thread (not real-time) drains the queue into the newest max_rows points, and
// every `period` seconds, or when the drift test fires (the mean of z^2 = (y - mu)^2 / var_obs
// over the last drift_window points, under the last published model, exceeds drift_threshold),
// or on request(), refits with fit_gp (FitOptions as given: method, kernel, basis, restarts) on
// them, builds the new OnlineGp (window = those rows, then the points that arrived during the
// fit), and publishes it. It publishes only when the loop has taken the previous one, so at most
// one model waits and at most one waits to be freed. A refit that fails (too few rows, a
// numerical failure) is counted and the loop keeps its model; after any refit the drift test
// starts over. Points the loop offers after the new model was built and before it accepts it
// reach the background thread's store (and later refits) but not that model's window.
//
// accept, online, offer: loop thread only. The counters and request(): any thread. The
// destructor stops and joins the background thread (call it outside the loop).
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <Eigen/Core>

#include "gpcomp/runtime/model.hpp"
#include "gpcomp/runtime/online_exchange.hpp"
#include "gpcomp/runtime/online_gp.hpp"
#include "gpcomp/train/fit.hpp"

namespace gpcomp::train {

struct RetrainingOptions {
  double period = 5.0;                 // [s] between refits (steady clock)
  Eigen::Index queue_capacity = 4096;  // records in flight from the loop
  Eigen::Index max_rows = 500;         // the newest points a refit uses (at most online.capacity)
  Eigen::Index min_rows = 20;          // fewer held: no refit
  double drift_threshold = 0.0;        // > 0: refit early when mean z^2 exceeds it
  Eigen::Index drift_window = 200;
  FitOptions fit;                      // how to refit
  runtime::OnlineOptions online;       // of every published model
};

// The refit itself, for the Retrainer and for callers that retrain in their own time (gp-sim
// retrains in simulated time): fit_gp on rows x (raw inputs) and y (raw outputs), named as in
// `like` (the model being replaced). Throws what fit_gp throws.
std::shared_ptr<const runtime::Model> refit_model(const runtime::Model& like, const Eigen::Ref<const Eigen::MatrixXd>& x,
                                                  const Eigen::Ref<const Eigen::MatrixXd>& y, const FitOptions& options);

class Retrainer {
 public:
  // Builds the first OnlineGp from `initial` and starts the background thread. Throws
  // gpcomp::Error(usage) for bad options (period <= 0, capacities < 1, max_rows > capacity).
  Retrainer(std::shared_ptr<const runtime::Model> initial, RetrainingOptions options);
  ~Retrainer();
  Retrainer(const Retrainer&) = delete;
  Retrainer& operator=(const Retrainer&) = delete;

  // Loop thread.
  bool accept() noexcept { return exchange_.accept(); }
  runtime::OnlineGp& online() noexcept { return exchange_.online(); }
  bool offer(const double* x, const double* y) noexcept;

  // Any thread.
  void request() noexcept { requested_.store(true, std::memory_order_relaxed); }
  std::uint64_t published() const noexcept { return published_.load(std::memory_order_relaxed); }
  std::uint64_t accepted() const noexcept { return exchange_.accepted(); }
  std::uint64_t dropped() const noexcept { return dropped_.load(std::memory_order_relaxed); }
  std::uint64_t failed_refits() const noexcept { return failed_.load(std::memory_order_relaxed); }
  std::uint64_t drift_refits() const noexcept { return drift_refits_.load(std::memory_order_relaxed); }
  // The last refit's failure message ("" if none). Not for the loop thread (it locks).
  std::string last_failure() const;

 private:
  void run();
  void drain(runtime::OnlineGp* also_add_to);
  bool refit();
  void fail(const std::string& why);

  RetrainingOptions options_;
  std::shared_ptr<const runtime::Model> latest_;  // background thread: the last published model
  Eigen::Index input_dim_ = 0, output_dim_ = 0;
  runtime::OnlineExchange exchange_;
  // The queue: record r at records_[r % capacity * stride], written by the loop.
  std::vector<double> records_;
  Eigen::Index stride_ = 0;
  alignas(64) std::atomic<std::uint64_t> head_{0};  // next record to read (background)
  alignas(64) std::atomic<std::uint64_t> tail_{0};  // next record to write (loop)
  // Background thread: the newest points (a ring of max_rows), drift statistic.
  Eigen::MatrixXd held_x_, held_y_;
  Eigen::Index held_ = 0, held_next_ = 0;
  std::vector<double> drift_z2_;
  std::size_t drift_next_ = 0, drift_count_ = 0;
  std::unique_ptr<runtime::Predictor> drift_predictor_;
  std::atomic<bool> stop_{false}, requested_{false};
  std::atomic<std::uint64_t> published_{0}, dropped_{0}, failed_{0}, drift_refits_{0};
  mutable std::mutex failure_mutex_;
  std::string last_failure_;
  std::thread thread_;
};

}  // namespace gpcomp::train
