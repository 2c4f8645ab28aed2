#pragma once
// The loop's side of the live console: a StatusListener that keeps every `decimation`-th tick (with
// the worst compute and lateness of the ticks it skipped) in a lock-free single-producer ring. The
// loop thread only copies a record into the ring; when the ring is full the sample is dropped and
// counted, never waited for. The console server's pump thread is the ring's only consumer.

#include <atomic>
#include <cstdint>

#include "rigmpc/control/run_loop.hpp"
#include "rigmpc/io/run_log.hpp"

namespace rigmpc {

struct ConsoleSample {
  TickRecord record;      // the tick's record; solve_us and late_us are the window's worst
  long deadline_misses{};
};

class ConsoleFeed final : public StatusListener {
 public:
  /// decimation 4 at Ts = 5 ms: 50 samples per second, what a browser draws. `next` (optional)
  /// receives every tick, e.g. the terminal's status line.
  explicit ConsoleFeed(int decimation = 4, StatusListener* next = nullptr);
  void OnTick(long k, const TickRecord& r, long deadline_misses) noexcept override;
  /// The consumer's side (one thread only).
  bool Pop(ConsoleSample& out) noexcept { return ring_.TryPop(out); }
  long dropped() const noexcept { return dropped_.load(std::memory_order_relaxed); }

 private:
  int decimation_;
  StatusListener* next_;
  SpscRing<ConsoleSample> ring_{1024};
  double worst_solve_us_{};
  double worst_late_us_{};
  std::atomic<long> dropped_{0};
};

}  // namespace rigmpc
