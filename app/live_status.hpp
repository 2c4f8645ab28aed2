#pragma once
// The live one-line status of `rigmpc run`. The tick loop only copies its newest record into a
// seqlock (no lock, no allocation, no I/O on the real-time thread); a printer thread reads it
// every 100 ms and rewrites one terminal line.

#include <atomic>
#include <cstdio>
#include <thread>

#include "rigmpc/control/run_loop.hpp"

namespace rigmpc::app {

class LiveStatus final : public StatusListener {
 public:
  explicit LiveStatus(bool enabled);
  ~LiveStatus() override;
  LiveStatus(const LiveStatus&) = delete;
  LiveStatus& operator=(const LiveStatus&) = delete;

  void OnTick(long k, const TickRecord& r, long deadline_misses) noexcept override;
  /// Stops the printer and ends the line.
  void Finish();

 private:
  void PrintLoop();

  struct Snapshot {
    long k{};
    long misses{};
    TickRecord r;
  };
  bool enabled_;
  std::atomic<unsigned> seq_{0};
  Snapshot snap_{};
  std::atomic<bool> stop_{false};
  std::thread printer_;
};

}  // namespace rigmpc::app
