#pragma once
// The tick loop (docs/design.md, "One tick"):
//   read measurement -> supervisor checks it -> estimator update -> controller computes u from the
//   estimate and the reference preview -> supervisor limits u -> write u -> push a log record.
// Clocks: realtime (absolute 5 ms deadlines, clock_nanosleep on CLOCK_MONOTONIC), lockstep (the plant
// paces the loop: each Read waits for the plant's reply to SYNC k) and fast (no waiting at all).

#include <atomic>
#include <string>
#include <vector>

#include "rigmpc/control/controller.hpp"
#include "rigmpc/control/operator_input.hpp"
#include "rigmpc/control/supervisor.hpp"
#include "rigmpc/estimator/speed_estimator.hpp"
#include "rigmpc/model/plant.hpp"
#include "rigmpc/model/record_sink.hpp"
#include "rigmpc/model/scenario.hpp"
#include "rigmpc/model/tick_record.hpp"

namespace rigmpc {

class RigEmulator;

enum class ClockMode { kRealtime, kLockstep, kFast };
/// "realtime", "lockstep", "fast"; throws std::invalid_argument otherwise.
ClockMode ParseClockMode(const std::string& s);

// RecordSink (where each tick's record goes) is in rigmpc/model/record_sink.hpp.

/// Keeps every record in memory; reserve() first so that Push never allocates.
class VectorSink final : public RecordSink {
 public:
  explicit VectorSink(std::size_t capacity) { records_.reserve(capacity); }
  void Push(const TickRecord& r) noexcept override {
    if (records_.size() < records_.capacity()) records_.push_back(r);
    else ++dropped_;
  }
  const std::vector<TickRecord>& records() const noexcept { return records_; }
  long dropped() const noexcept { return dropped_; }

 private:
  std::vector<TickRecord> records_;
  long dropped_{};
};

/// Receives a copy of the newest record from the loop thread for a live status line; optional.
class StatusListener {
 public:
  virtual ~StatusListener() = default;
  virtual void OnTick(long k, const TickRecord& r, long deadline_misses) noexcept = 0;
};

struct LoopOptions {
  ClockMode clock{ClockMode::kFast};
  double ts{0.005};
  /// Signals counted by a handler (SIGINT, SIGTERM): one while running starts the safe stop, one
  /// during a stop (for any reason, a signal's included) ends it at once.
  const std::atomic<int>* signals{nullptr};
  /// A stop request set by a handler: as the first signal (it starts the safe stop, or ends one
  /// already under way). Use `signals` to let a second signal end the stop it started.
  const std::atomic<bool>* stop_request{nullptr};
  StatusListener* status{nullptr};
  /// The operator's setpoint, brake, pause and stop (the live console); optional.
  const OperatorInput* operator_input{nullptr};
  /// The emulator's true speed for the log (in-process runs only).
  const RigEmulator* truth{nullptr};
};

struct LoopResult {
  long ticks{};                // ticks run (scenario and safe-stop ramp)
  long deadline_misses{};
  StopReason reason{StopReason::kNone};
  std::string message;         // what stopped the run, for the user
};

/// Runs `scenario` to its end or to a safe stop. Calls plant.Start() first and plant.Stop() on every
/// exit path. The controller and estimator are reset from the first valid sample.
LoopResult RunLoop(Plant& plant, SpeedEstimator& estimator, Controller& controller, Supervisor& supervisor,
                   const Scenario& scenario, const LoopOptions& options, RecordSink& sink);

/// Asks for memory locking, SCHED_FIFO and CPU affinity; returns the warnings for what was refused.
std::vector<std::string> RequestRealtime(int cpu, int priority);

}  // namespace rigmpc
