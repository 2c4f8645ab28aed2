#include "rigmpc/console/console_feed.hpp"

#include <algorithm>

namespace rigmpc {

ConsoleFeed::ConsoleFeed(int decimation, StatusListener* next) : decimation_(std::max(decimation, 1)), next_(next) {}

void ConsoleFeed::OnTick(long k, const TickRecord& r, long deadline_misses) noexcept {
  if (next_) next_->OnTick(k, r, deadline_misses);
  worst_solve_us_ = std::max(worst_solve_us_, r.solve_us);
  worst_late_us_ = std::max(worst_late_us_, r.late_us);
  if (k % decimation_ != 0) return;
  ConsoleSample s;
  s.record = r;
  s.record.solve_us = worst_solve_us_;
  s.record.late_us = worst_late_us_;
  s.deadline_misses = deadline_misses;
  worst_solve_us_ = worst_late_us_ = 0.0;
  if (!ring_.TryPush(s)) dropped_.fetch_add(1, std::memory_order_relaxed);
}

}  // namespace rigmpc
