#pragma once
// Every controller on every plant of a family and every requirement scenario (`rigmpc robustness`,
// the robustness tests): the closed-loop claims measured on plants the controllers were not tuned
// for. The runs are independent and go in parallel over `jobs` threads; each thread reads its own
// copy of the rig config.
//
// Per plant and controller, over all scenarios (a metric that does not exist is NaN):
//   settling_s     worst settling of any step (inf: a step did not settle)
//   overshoot_pct  worst overshoot; overshoot_ok when every step's is <= max(2 %, 0.025 V)
//   rms_noise      worst steady RMS(y - r) over the plant's tachometer noise (with its 1 mV rounding);
//                  no limit cycle when <= 1.5
//   recovery_s     worst brake recovery (inf: did not recover), peak_dev the worst peak |y - r|
//   gain_db, phase_deg   the 4 Hz sine furthest from 0 dB / 0 deg (signed)
//   u_tv           worst steady total variation of u [V/s]
//   motor2_headroom  worst motor-2 share in steady windows where |u1| < 2.3 V (R5)
// and the requirements R1 (every step < 0.5 s), overshoot, no_limit_cycle, R3 (recovery <= 0.15 s),
// R4 (|gain| <= 1 dB and |phase| <= 10 deg), R5 (motor2_headroom <= 0.5 %). A run that ends in a safe
// stop fails every requirement.

#include <atomic>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "rigmpc/control/metrics.hpp"
#include "rigmpc/control/run_loop.hpp"
#include "rigmpc/model/plant_family.hpp"
#include "rigmpc/model/rig_config.hpp"
#include "rigmpc/model/scenario.hpp"

namespace rigmpc {

struct RobustnessOptions {
  std::string rig_config{"config/rig.yaml"};
  std::vector<ConfigOverride> overrides;
  std::vector<std::string> controllers{"mpc", "pi", "lqi"};
  std::vector<std::string> scenarios;   // files
  int jobs{1};
  // A known transport delay: every plant gets this many more ticks of command delay and the rig
  // config states it (plant.command_delay_ticks), so the controllers predict through it.
  int stated_delay_ticks{0};
  // An unknown one: this many more ticks on every plant that the config does not state.
  int unstated_delay_ticks{0};
  // A warm start: before the scenarios, each controller runs this scenario file on each plant, and
  // every scenario then starts from what its estimator learnt there (SpeedEstimator::learnt(), as
  // `rigmpc run --learnt` carries it from run to run). Empty: every run starts from the config.
  std::string warm_scenario;
  std::atomic<long>* ticks_done{nullptr};  // progress: emulated ticks finished so far (optional)
};

struct RobustnessRun {
  std::size_t plant{};
  std::string controller;
  std::string scenario;
  RunMetrics metrics;
  StopReason stop{StopReason::kScenarioEnd};
  long disturbance_changes{0};  // steps of d the estimator's step detector took (brakes, or false ones)
};

/// The names of RobustnessVerdict::metrics and ::pass, in report order.
const std::vector<std::string>& RobustnessMetricNames();
const std::vector<std::string>& RequirementNames();

struct RobustnessVerdict {
  std::size_t plant{};
  std::string controller;
  std::map<std::string, double> metrics;
  std::map<std::string, bool> pass;
  std::string stop;  // the first safe stop's reason, empty when every run reached its end
};

struct RobustnessResult {
  std::vector<Scenario> scenarios;
  std::vector<RobustnessRun> runs;          // plant-major, then controller, then scenario
  std::vector<RobustnessVerdict> verdicts;  // plant-major, then controller
  long ticks{};                             // emulated, warm-ups included
};

/// Total emulated ticks the run will take (for a progress bar).
long RobustnessTicks(const PlantFamily& family, const RobustnessOptions& options);
/// Runs everything; throws what the config and scenario loaders throw.
RobustnessResult RunRobustness(const PlantFamily& family, const RobustnessOptions& options);

/// A step keeps the overshoot bound: max(2 % of the step, 0.025 V); a step without an overshoot (NaN)
/// does not.
bool WithinOvershootBound(const StepMetric& s) noexcept;

/// One plant's and controller's verdict from its runs.
RobustnessVerdict Judge(std::size_t plant, const std::string& controller, const EmulatorConfig& emulator,
                        const std::vector<const RobustnessRun*>& runs);

/// Per controller: the fraction of plants that pass each requirement, and the median and the worst
/// (largest, or largest |.| for gain and phase) of each metric over the plants.
struct ControllerSummary {
  std::map<std::string, double> pass_rate;
  std::map<std::string, double> median;
  std::map<std::string, double> worst;
};
std::map<std::string, ControllerSummary> Summarize(const RobustnessResult& result);

}  // namespace rigmpc
