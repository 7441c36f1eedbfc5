#include "gpcomp/runtime/online_exchange.hpp"

#include <utility>

#include "gpcomp/runtime/error.hpp"

namespace gpcomp::runtime {

template <class Learner>
Exchange<Learner>::Exchange(std::unique_ptr<Learner> first) {
  if (!first) throw Error(ErrorCode::usage, "online exchange: no first model");
  current_ = first.release();
}

template <class Learner>
Exchange<Learner>::~Exchange() {
  delete current_;
  delete ready_.exchange(nullptr);
  delete retired_.exchange(nullptr);
}

template <class Learner>
bool Exchange<Learner>::accept() noexcept {
  Learner* fresh = ready_.load(std::memory_order_acquire);
  if (fresh == nullptr) return false;
  // Retire first, clear the ready slot last: the background thread publishes again only once it
  // sees the ready slot empty, and by then the retired model is visible to its collect().
  retired_.store(current_, std::memory_order_release);
  current_ = fresh;
  ready_.store(nullptr, std::memory_order_release);
  accepted_.fetch_add(1, std::memory_order_relaxed);
  return true;
}

template <class Learner>
void Exchange<Learner>::collect() noexcept { delete retired_.exchange(nullptr, std::memory_order_acq_rel); }

template <class Learner>
bool Exchange<Learner>::publish(std::unique_ptr<Learner>& fresh) {
  if (!fresh) return false;
  // Check first: with no model waiting the loop has finished its last accept (it clears the
  // ready slot after retiring), and cannot retire another until it takes `fresh`, so the retired
  // slot, once collected, stays empty until then.
  if (waiting()) return false;
  collect();
  ready_.store(fresh.release(), std::memory_order_release);
  return true;
}

template class Exchange<OnlineGp>;
template class Exchange<LocalGp>;

}  // namespace gpcomp::runtime
