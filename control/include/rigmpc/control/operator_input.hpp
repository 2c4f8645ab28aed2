#pragma once
// What an operator changes while the loop runs (the live console): a single-value mailbox per
// field, written by the console's thread and read by the loop once per tick with relaxed atomic
// loads (lock-free on x86-64: no lock, no wait, no allocation on the hot path). The loop clamps
// every value to the limits again, whatever the writer checked.

#include <atomic>

namespace rigmpc {

struct OperatorInput {
  /// true: the reference and the brake are the operator's; false: the scenario's.
  std::atomic<bool> manual{false};
  /// The scenario's clock stands still (its reference and brake hold), the loop runs on.
  std::atomic<bool> paused{false};
  std::atomic<double> setpoint{0.0};  // [V], within +-speed_limit
  std::atomic<double> brake{0.0};     // [V], within [0, brake_limit]
  /// A safe stop (StopReason::kOperator); once set it stays set.
  std::atomic<bool> stop{false};
  // Set before the run, read-only while it runs.
  double speed_limit{6.5};
  double brake_limit{5.0};
};
static_assert(std::atomic<double>::is_always_lock_free, "the operator mailbox must be lock-free");

}  // namespace rigmpc
