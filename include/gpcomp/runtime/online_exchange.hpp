// The lock-free hand-over of a new online model (an OnlineGp or a LocalGp) from a background
// thread to the real-time loop.
//
// The loop owns the model it uses (online()). A background thread builds a replacement (from a
// refit, or a model file another process wrote) and publishes it; the loop takes it at the start
// of a step with accept(), one atomic exchange, and hands the old one back through a second
// atomic slot. The background thread frees it on its next publish() or collect(). publish()
// refuses while a published model still waits, so each slot holds at most one model and
// accept() never overwrites one: the loop never allocates, frees, locks or waits.
//
// accept(), online(): the loop thread only. publish(), collect(): one background thread at a
// time. waiting(), accepted(): any thread. Destroy it when neither thread uses it any more.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>

#include "gpcomp/runtime/local_gp.hpp"
#include "gpcomp/runtime/online_gp.hpp"

namespace gpcomp::runtime {

// Learner: OnlineGp or LocalGp (the two instantiations the library provides).
template <class Learner>
class Exchange {
 public:
  explicit Exchange(std::unique_ptr<Learner> first);
  ~Exchange();
  Exchange(const Exchange&) = delete;
  Exchange& operator=(const Exchange&) = delete;

  // Loop thread: swaps in a published model if there is one; true when it did.
  bool accept() noexcept;
  Learner& online() noexcept { return *current_; }
  const Learner& online() const noexcept { return *current_; }

  // Background thread: frees a model the loop gave back, then publishes `fresh` (taking it, and
  // returning true) unless a published model still waits (then `fresh` stays with the caller).
  bool publish(std::unique_ptr<Learner>& fresh);
  // Background thread: frees a model the loop gave back, if any.
  void collect() noexcept;

  bool waiting() const noexcept { return ready_.load(std::memory_order_acquire) != nullptr; }
  std::uint64_t accepted() const noexcept { return accepted_.load(std::memory_order_relaxed); }

 private:
  Learner* current_ = nullptr;
  std::atomic<Learner*> ready_{nullptr};
  std::atomic<Learner*> retired_{nullptr};
  std::atomic<std::uint64_t> accepted_{0};
};

extern template class Exchange<OnlineGp>;
extern template class Exchange<LocalGp>;
using OnlineExchange = Exchange<OnlineGp>;
using LocalExchange = Exchange<LocalGp>;

}  // namespace gpcomp::runtime

#ifndef GPCOMP_NO_DEPRECATED_NAMES
// The names before the move to gpcomp::runtime, kept so that consumers do not break.
namespace gpcomp {
using runtime::OnlineExchange;
using runtime::LocalExchange;
}  // namespace gpcomp
#endif
