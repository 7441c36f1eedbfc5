#include "gpcomp/runtime/online_exchange.hpp"

#include <utility>

#include "gpcomp/runtime/error.hpp"

namespace gpcomp::runtime {

OnlineExchange::OnlineExchange(std::unique_ptr<OnlineGp> first) {
  if (!first) throw Error(ErrorCode::usage, "online exchange: no first model");
  current_ = first.release();
}

OnlineExchange::~OnlineExchange() {
  delete current_;
  delete ready_.exchange(nullptr);
  delete retired_.exchange(nullptr);
}

bool OnlineExchange::accept() noexcept {
  OnlineGp* fresh = ready_.load(std::memory_order_acquire);
  if (fresh == nullptr) return false;
  // Retire first, clear the ready slot last: the background thread publishes again only once it
  // sees the ready slot empty, and by then the retired model is visible to its collect().
  retired_.store(current_, std::memory_order_release);
  current_ = fresh;
  ready_.store(nullptr, std::memory_order_release);
  accepted_.fetch_add(1, std::memory_order_relaxed);
  return true;
}

void OnlineExchange::collect() noexcept { delete retired_.exchange(nullptr, std::memory_order_acq_rel); }

bool OnlineExchange::publish(std::unique_ptr<OnlineGp>& fresh) {
  if (!fresh) return false;
  // Check first: with no model waiting the loop has finished its last accept (it clears the
  // ready slot after retiring), and cannot retire another until it takes `fresh`, so the retired
  // slot, once collected, stays empty until then.
  if (waiting()) return false;
  collect();
  ready_.store(fresh.release(), std::memory_order_release);
  return true;
}

}  // namespace gpcomp::runtime
