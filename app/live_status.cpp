#include "live_status.hpp"

#include <chrono>
#include <cmath>

namespace rigmpc::app {

LiveStatus::LiveStatus(bool enabled) : enabled_(enabled) {
  if (enabled_) printer_ = std::thread([this] { PrintLoop(); });
}

LiveStatus::~LiveStatus() { Finish(); }

void LiveStatus::OnTick(long k, const TickRecord& r, long deadline_misses) noexcept {
  // Seqlock writer: odd while writing.
  const unsigned s = seq_.load(std::memory_order_relaxed);
  seq_.store(s + 1, std::memory_order_relaxed);
  std::atomic_thread_fence(std::memory_order_release);
  snap_.k = k;
  snap_.misses = deadline_misses;
  snap_.r = r;
  std::atomic_thread_fence(std::memory_order_release);
  seq_.store(s + 2, std::memory_order_release);
}

void LiveStatus::PrintLoop() {
  while (!stop_.load()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    Snapshot s;
    unsigned before = 0, after = 0;
    int tries = 0;
    do {
      before = seq_.load(std::memory_order_acquire);
      std::atomic_thread_fence(std::memory_order_acquire);
      s = snap_;
      std::atomic_thread_fence(std::memory_order_acquire);
      after = seq_.load(std::memory_order_acquire);
    } while ((before != after || (before & 1u)) && ++tries < 100);
    if (before == 0) continue;
    std::fprintf(stderr, "\r t %6.2f s  r %6.2f  y %6.2f  u1 %5.2f  u2 %5.2f  solve %6.1f us  misses %ld   ", s.r.t,
                 s.r.r, std::isnan(s.r.y) ? s.r.y_hat : s.r.y, s.r.u1, s.r.u2, s.r.solve_us, s.misses);
    std::fflush(stderr);
  }
}

void LiveStatus::Finish() {
  if (!enabled_ || stop_.exchange(true)) return;
  if (printer_.joinable()) printer_.join();
  std::fprintf(stderr, "\n");
}

}  // namespace rigmpc::app
