#pragma once
// The report's identification experiments as open-loop scenarios (model/scenario.hpp), so that they
// run on any plant through the tick loop like every other run (control/open_loop.hpp), and the
// readings and fits of their logs:
// - the static characteristic (figure 1.1): a sweep of commands on one motor, the steady speed read
//   once from rest and once from motion, so that the stiction hysteresis shows;
// - the step experiment (section 1.3, figure 1.2): saturate, lower the command to the operating
//   point, wait until the speed settles, step by a small amount; the log is then fitted
//   (identify.hpp).

#include <array>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "rigmpc/model/identify.hpp"
#include "rigmpc/model/identify_log.hpp"
#include "rigmpc/model/scenario.hpp"

namespace rigmpc {

struct StepExperiment {
  int motor{1};                  // 1 or 2
  int direction{+1};             // +1 or -1: the sign of every command (and of the speed)
  double saturate_command{2.0};  // |u| that breaks the stiction and saturates the speed [V]
  double saturate_time{3.0};     // [s]
  double op_command{1.13};       // |u| of the operating point [V]
  double settle_time{12.0};      // time at the operating point before the step [s]
  double step{0.13};             // step of |u|: > 0 away from zero [V]
  double response_time{14.0};    // time after the step [s]

  /// "G1+", ...
  std::string name() const;
  /// The signed command of the operating point and after the step.
  double u0() const { return direction * op_command; }
  double u1() const { return direction * (op_command + step); }
  double t_step() const { return saturate_time + settle_time; }
  double duration() const { return saturate_time + settle_time + response_time; }
};

/// The report's experiments: G1+ as section 1.3 (1.13 V, +0.13 V); G1-, G2+ and G2- from section
/// 1.5's operating points (-1.1, 1.1, -1.1 V) with steps of 0.1 V away from zero (the report does not
/// give their size; 0.1 V keeps G2- clear of the saturation). In the order G1+, G1-, G2+, G2-.
std::array<StepExperiment, 4> ReportStepExperiments();
/// The validation of section 1.4: from 1.2 V on motor 1 a downward step of 0.05 V.
StepExperiment ReportValidationExperiment();

/// The experiment as an open-loop scenario named after the model ("step_G1p"); the other motor and
/// the brake at zero. Throws std::invalid_argument for a motor other than 1, 2 or a direction other
/// than +-1.
Scenario StepExperimentScenario(const StepExperiment& experiment);
/// Why a step experiment's log gives no model: the shaft stalled at the operating point (inside the
/// dead zone: raise op_command), or the step's answer fits no first-order response (an operating
/// point at the speed's limit: lower it).
struct StepExperimentError : std::runtime_error {
  enum class Kind { kStalled, kNoResponse };
  StepExperimentError(Kind k, const std::string& what) : std::runtime_error(what), kind(k) {}
  Kind kind;
};

/// The fit of the experiment's step in its log (the log of StepExperimentScenario on a plant, from
/// rest); throws StepExperimentError if the plant did not settle into a usable operating point: a
/// stall, a step answer the fit does not resolve (under 5 x its residual, or a time constant outside
/// 10 ticks .. half the response window), or an operating speed past kUsableSpeedShare of
/// `speed_limit`, where the back-EMF flattens the drive's gain.
IdentifiedStep FitStepExperiment(const IdentLog& log, const StepExperiment& experiment, double ts,
                                 double speed_limit = std::numeric_limits<double>::infinity());
inline constexpr double kUsableSpeedShare = 0.85;

/// The checks of FitStepExperiment on a step found anywhere (IdentifySteps on a log): throws
/// StepExperimentError, its message starting with `what`, when the fit is not a model of the shaft.
/// response_s: how long the step was held.
void CheckIdentifiedStep(const IdentifiedStep& step, double response_s, double ts, double speed_limit,
                         const std::string& what);

struct StaticExperiment {
  int motor{1};
  double command_max{2.5};       // the sweep covers [-command_max, command_max] [V]
  double command_step{0.05};     // [V]
  double rest_time{8.0};         // "from rest": zero command before each point, long enough for the
                                 // shaft to coast to rest from saturation [s]
  double settle_time{12.0};      // at each command before the speed is read [s]
  double average_time{1.0};      // the speed is the mean over the last average_time [s]
  double kick_command{2.0};      // "from motion": |u| held before each point [V]
  double kick_time{3.0};         // [s]

  /// The commands of the sweep, by increasing value.
  std::vector<double> commands() const;
  /// One point: rest, from rest, kick, from motion [s].
  double point_time() const { return rest_time + 2 * settle_time + kick_time; }
  double duration() const { return point_time() * static_cast<double>(commands().size()); }
};

struct StaticPoint {
  double command{};
  double speed_from_rest{};      // steady speed when the command is applied to the shaft at rest
  double speed_from_motion{};    // ... when applied to the shaft moving (saturated) the same way
};

struct StaticCharacteristic {
  int motor{1};
  std::vector<StaticPoint> points;   // by increasing command
  // Derived: the smallest |u| that frees the shaft from rest (stiction breakaway) and the smallest
  // |u| that keeps it moving once it moves, per sign; NaN when the sweep never sees it.
  double breakaway_positive{};
  double breakaway_negative{};
  double hold_positive{};
  double hold_negative{};
  double max_speed{};                // the largest steady speed of the sweep (saturation) [V]
  double min_speed{};                // the most negative one [V]
  double moving_speed{0.1};          // |speed| above which a point counts as moving [V]
};

/// The sweep as an open-loop scenario ("static_motor1"); throws std::invalid_argument for a bad
/// sweep or motor.
Scenario StaticExperimentScenario(const StaticExperiment& experiment);
/// The characteristic read from the sweep's log: each reading is the mean speed over the last
/// average_time of its hold (NaN when the log has no sample there).
StaticCharacteristic ReadStaticCharacteristic(const IdentLog& log, const StaticExperiment& experiment);

}  // namespace rigmpc
