#pragma once
// Scenario files (docs/design.md, "Scenario files"): a duration, a piecewise reference and a
// brake command. Each entry starts at t and lasts until the next: hold, ramp (from the value at its
// start, at a rate, to a target, then holds it) or sine. An open-loop scenario (key `open_loop`)
// gives the motor commands u1 and u2 in the same form instead of a reference: an experiment that
// no controller closes (control/open_loop.hpp).

#include <span>
#include <string>
#include <vector>

#include "rigmpc/model/fault_schedule.hpp"
#include "rigmpc/model/yaml_node.hpp"

namespace rigmpc {

struct Segment {
  enum class Kind { kHold, kRamp, kSine };
  Kind kind{Kind::kHold};
  double t{};             // start [s]
  double value{};         // hold: the value; ramp: the target
  double start_value{};   // ramp: the value at t (continuity with the previous segment)
  double rate{};          // ramp [V/s], > 0
  double offset{};        // sine
  double amplitude{};
  double freq_hz{};
};

/// A piecewise signal. Value() and Fill() do not allocate.
class Profile {
 public:
  Profile() = default;
  explicit Profile(std::vector<Segment> segments);  // sorted by t, first at t = 0

  double Value(double t) const noexcept;
  const std::vector<Segment>& segments() const noexcept { return segments_; }
  bool empty() const noexcept { return segments_.empty(); }

 private:
  std::vector<Segment> segments_;
};

struct Scenario {
  std::string name;       // file stem
  std::string description;
  double duration{};      // [s]
  Profile reference;      // speed reference [V]
  Profile brake;          // brake command [V]
  std::vector<Fault> faults;  // injected faults (model/fault_schedule.hpp); empty: none
  bool open_loop{false};  // u1 and u2 below drive the motors; the reference is 0 unless given
  Profile u1;             // open-loop motor commands [V]
  Profile u2;

  /// r(t0 + ts), ..., r(t0 + N ts) into out (N = out.size()); no allocation.
  void Preview(double t0, double ts, std::span<double> out) const noexcept;
  /// The number of ticks of the run, round(duration / ts).
  long Ticks(double ts) const noexcept;
};

/// What a scenario is checked against: the rig's sample time and speed limit (plant config).
struct ScenarioLimits {
  double ts{0.005};           // [s]: every sine stays below the Nyquist frequency 1 / (2 ts)
  double speed_limit{6.5};    // [V]: every reference stays within it (and within kSpeedLimit)
};

/// Reads a scenario file; errors name file, line, column and field. References keep within the
/// speed limit, brake commands within 5 V, sines below the Nyquist frequency.
Scenario LoadScenario(const std::string& path, const ScenarioLimits& limits = {});
Scenario ParseScenario(const YamlNode& root, const std::string& name, const ScenarioLimits& limits = {});

}  // namespace rigmpc
