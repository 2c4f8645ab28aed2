#pragma once
// The safety supervisor: checks each measurement, limits each command, and owns the safe stop.
// Every path out of a run goes through the safe stop: commands ramp to zero, then the drives are
// disabled (and NMT stop is sent by the CAN plant's Stop()). A stop always ends: the ramp is at
// least kDriveRating / max_stop_time fast, whatever was commanded before it is zero and disabled
// after max_stop_time at the latest, and EndStopNow() (a signal during a stop) ends it at once.
// Commands are held to the hard limits (model/hard_limits.hpp) whatever limits the caller passes.
// All methods are real-time safe.

#include <cstdint>

#include "rigmpc/control/controller.hpp"
#include "rigmpc/model/emulator.hpp"
#include "rigmpc/model/hard_limits.hpp"
#include "rigmpc/model/plant.hpp"
#include "rigmpc/model/yaml_node.hpp"

namespace rigmpc {

struct SupervisorConfig {
  int bridge_ticks{5};           // missing/invalid samples bridged by the estimator's prediction
  double overspeed{7.5};         // |speed| at or above this stops the run [V]; <= max_sample_speed
  double max_sample_speed{10.0}; // a sample beyond this is invalid [V]; <= kTachometerRange
  double ramp_rate{50.0};        // command ramp to zero in a safe stop [V/s]
  // A safe stop ends within this [s] (<= kMaxStopTime): ramp_rate must take a full command
  // (kDriveRating) to zero in it, and a stop still under way after it is cut to zero.
  double max_stop_time{kMaxStopTime};
  // Fresh samples with exactly the same speed this many ticks in a row: a stuck sensor (the
  // tachometer's noise makes repeats rare: ~1 in 35 at 10 mV noise and 1 mV steps). 0 = off.
  int stuck_ticks{20};
  // Fresh samples beyond overspeed this many ticks in a row stop the run: one wild sample (a
  // spike) does not, a real overspeed (which grows at the shaft's ~2 s time constant) still stops
  // within 15 ms.
  int overspeed_ticks{3};
  // |r - y_hat| above tracking_error_limit for tracking_error_time stops the run: a stalled or
  // blocked shaft, a dead drive, a wrong sign. The longest normal excursion is a full reversal
  // (-6 -> 6 V, about 0.3 s). 0 = off.
  double tracking_error_limit{3.0};   // [V]
  double tracking_error_time{1.5};    // [s]
  // Either motor commanded at or above stall_command while |y_hat| <= stall_speed, for stall_time,
  // stops the run: a held shaft at any reference, which the tracking check misses where |r| is at
  // most its limit. The longest normal case is the brake overload that outlasts both motors for
  // 1 s (tests/faults). 0 = off.
  double stall_command{2.25};   // [V], at most kDriveRating
  double stall_speed{0.2};      // [V]
  double stall_time{1.5};       // [s]
};
SupervisorConfig ParseSupervisorConfig(const YamlNode& node);

enum class StopReason : std::uint8_t {
  kNone = 0,
  kScenarioEnd,
  kMeasurementLost,
  kOverspeed,
  kSensorFault,
  kControllerFault,
  kSignal,
  kRigFault,
  kTrackingError,
  kStall,
  kOperator,   // the operator's stop (the console's stop button): a safe stop, not a fault
};
const char* ToString(StopReason r) noexcept;
/// Whether a stop for this reason is a runtime fault (exit status 1).
constexpr bool IsFault(StopReason r) noexcept {
  return r != StopReason::kNone && r != StopReason::kScenarioEnd && r != StopReason::kOperator;
}

enum class SupervisorState : std::uint8_t { kRunning = 0, kBridging = 1, kStopping = 2, kStopped = 3 };

class Supervisor {
 public:
  /// `limits` beyond the drive rating are narrowed to it; a ramp_rate below the one max_stop_time
  /// needs is raised to it.
  Supervisor(const SupervisorConfig& config, const ControlLimits& limits, double ts);

  void Reset() noexcept;
  /// Whether the sample may be used for the estimator update. Counts consecutive bad samples and
  /// requests a stop once more than bridge_ticks are bad in a row, or on overspeed.
  bool AcceptSample(const PlantSample& s) noexcept;
  /// The tracking check on the estimate (after the estimator update): stops the run once
  /// |r - y_hat| has stayed above the limit for the configured time.
  void CheckTracking(double t, double r, double y_hat) noexcept;
  /// The stall check on the command held over the last tick and the estimate after it: stops the
  /// run once a full command has held the shaft still for stall_time.
  void CheckStall(double t, const RigCommand& applied, double y_hat) noexcept;
  /// Clamps the controller's command to the limits; a non-finite command or a fault status stops.
  void LimitCommand(ControlOutput& out) noexcept;
  /// Requests the safe stop (first reason wins); `detail` (printf format) says what was seen.
  void RequestStop(StopReason reason) noexcept;
  void RequestStop(StopReason reason, const char* detail_format, ...) noexcept
      __attribute__((format(printf, 3, 4)));
  /// During a stop: the previous command moved toward zero by one tick of the ramp. Once at zero,
  /// after max_stop_time or after EndStopNow(), the command is zero and disabled and the state
  /// becomes kStopped.
  RigCommand StopCommand(const RigCommand& previous) noexcept;
  /// Ends a stop in progress at its next StopCommand (a signal during a stop); no effect otherwise.
  void EndStopNow() noexcept;

  SupervisorState state() const noexcept { return state_; }
  StopReason reason() const noexcept { return reason_; }
  bool stopping() const noexcept { return state_ == SupervisorState::kStopping || state_ == SupervisorState::kStopped; }
  long bad_samples() const noexcept { return bad_samples_; }
  long clamped() const noexcept { return clamped_; }
  const ControlLimits& limits() const noexcept { return limits_; }
  const SupervisorConfig& config() const noexcept { return cfg_; }
  /// What the check that stopped the run saw, e.g. "|speed| 7.62 V > 7.5 V for 3 samples"; empty
  /// when the stop came with no detail.
  const char* detail() const noexcept { return detail_; }

 private:
  SupervisorConfig cfg_;
  ControlLimits limits_;
  double ts_;
  SupervisorState state_{SupervisorState::kRunning};
  StopReason reason_{StopReason::kNone};
  int consecutive_bad_{};
  int repeats_{};                // consecutive fresh samples equal to the previous one
  double last_speed_{};
  int overspeed_run_{};          // consecutive fresh samples beyond overspeed
  double off_track_since_{-1};   // time |r - y_hat| reached the limit, -1 when within
  double stalled_since_{-1};     // time the stall condition began, -1 when it does not hold
  double ramp_step_{};           // [V] per tick in a stop
  long stop_tick_limit_{};       // ticks after which a stop is cut to zero
  long stop_ticks_{};            // StopCommand calls in this stop
  bool end_now_{false};
  double t_{};                   // time of the last sample [s]
  char detail_[160]{};           // fixed storage: the hot path does not allocate
  long bad_samples_{};
  long clamped_{};
};

}  // namespace rigmpc
