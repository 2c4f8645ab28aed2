#pragma once
// A progress bar on stderr for runs that take a while (identification on a rig or over UDP). The
// tick loop only stores the tick and the speed in atomics (no lock, no allocation, no I/O on the
// real-time thread); a printer thread redraws one line every 100 ms while stderr is a terminal.

#include <atomic>
#include <string>
#include <thread>

#include "rigmpc/control/run_loop.hpp"

namespace rigmpc::app {

class ProgressBar final : public StatusListener {
 public:
  /// `label` leads the line; `ticks` is the run's length.
  ProgressBar(std::string label, long ticks, double ts);
  ~ProgressBar() override;
  ProgressBar(const ProgressBar&) = delete;
  ProgressBar& operator=(const ProgressBar&) = delete;

  void OnTick(long k, const TickRecord& r, long deadline_misses) noexcept override;
  /// Stops the printer and clears the line.
  void Finish();

 private:
  void PrintLoop();
  void Draw(long k, double y) const;

  std::string label_;
  long ticks_;
  double ts_;
  bool enabled_;
  std::atomic<long> k_{-1};
  std::atomic<double> y_{0.0};
  std::atomic<bool> stop_{false};
  std::thread printer_;
};

}  // namespace rigmpc::app
