#pragma once
// Fault injection schedules: the `faults:` key of a scenario file (docs/robustness.md).
//
//   faults:
//     - {t: 2.0, duration: 0.02, kind: dropout}             # no sample for 4 ticks
//     - {t: 3.0, duration: 0.005, kind: spike, magnitude: 2.0}
//     - {t: 4.0, kind: no_reply}                             # duration 0: until the end of the run
//
// Each entry is active for t <= time < t + duration (duration 0 or absent: to the end of the run).
// What `magnitude` means depends on the kind (FaultSpec below); io/fault_plant.hpp applies them to
// any plant. Entries may overlap.

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "rigmpc/model/yaml_node.hpp"

namespace rigmpc {

enum class FaultKind : std::uint8_t {
  // Sensor faults (on the sample the plant returns):
  kDropout,        // no sample (SampleStatus::kMissing)
  kNaN,            // the speed reads NaN (status still kFresh: the supervisor must catch it)
  kStuck,          // the speed holds the value it had when the fault began
  kSpike,          // magnitude [V] added to the speed
  kNoise,          // Gaussian noise of std magnitude [V] added to the speed
  kLost,           // each sample is lost with probability magnitude (0..1]
  kDelayed,        // the sample of magnitude ticks ago is returned (as fresh)
  kDuplicated,     // with probability magnitude, the previous tick's sample again (as fresh)
  // Link faults:
  kNoReply,        // the rig stops answering: every sample missing
  kHeartbeatLoss,  // samples keep coming, but the rig's heartbeat stops: fault() after magnitude [s]
  kBusOff,         // the bus goes off: no samples, fault() after magnitude [s]
  // Actuator and plant faults (on the command the plant receives):
  kMotorDead,      // motor magnitude (1 or 2) stops responding: its command is replaced by 0
  kBrakeOverload,  // the brake command becomes magnitude [V] (beyond what both motors can hold)
  kGainError,      // both motor commands scaled by (1 + magnitude): -0.3 is a plant gain 30 % low
};
inline constexpr int kFaultKinds = 14;

/// The YAML name of a kind ("dropout", "nan", ...).
const char* ToString(FaultKind k) noexcept;
std::optional<FaultKind> ParseFaultKind(const std::string& name);

struct Fault {
  double t{};          // start [s]
  double duration{};   // [s]; 0 = until the end of the run
  FaultKind kind{FaultKind::kDropout};
  double magnitude{};  // per kind; DefaultMagnitude(kind) when absent

  bool ActiveAt(double time) const noexcept {
    return time >= t && (duration <= 0.0 || time < t + duration);
  }
};

/// The magnitude an entry without one gets: spike 2 V, noise 0.1 V, lost 0.5, delayed 2 ticks, duplicated 0.5,
/// heartbeat_loss and bus_off 0.3 s, motor_dead 2, brake_overload 5 V, gain_error -0.3; else 0.
double DefaultMagnitude(FaultKind k) noexcept;

/// Reads a `faults:` list; every entry is {t, duration?, kind, magnitude?}. Errors name file,
/// line, column and field (unknown kind, magnitude out of its kind's range, ...).
std::vector<Fault> ParseFaultSchedule(const YamlNode& list);

}  // namespace rigmpc
