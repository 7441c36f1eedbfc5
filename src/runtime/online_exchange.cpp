#include "gpcomp/runtime/online_exchange.hpp"

#include <utility>

#include "gpcomp/runtime/error.hpp"

namespace gpcomp {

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
  OnlineGp* fresh = ready_.exchange(nullptr, std::memory_order_acq_rel);
  if (fresh == nullptr) return false;
  // publish() emptied this slot before it published `fresh`, and nothing else fills it.
  retired_.store(current_, std::memory_order_release);
  current_ = fresh;
  accepted_.fetch_add(1, std::memory_order_relaxed);
  return true;
}

void OnlineExchange::collect() noexcept { delete retired_.exchange(nullptr, std::memory_order_acq_rel); }

bool OnlineExchange::publish(std::unique_ptr<OnlineGp>& fresh) {
  if (!fresh) return false;
  // Check first: while no model waits the loop cannot retire one (and only this thread
  // publishes), so the retired slot, once collected, stays empty until the loop takes `fresh`.
  if (waiting()) return false;
  collect();
  ready_.store(fresh.release(), std::memory_order_release);
  return true;
}

}  // namespace gpcomp
